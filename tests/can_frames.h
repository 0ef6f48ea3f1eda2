/* Test helper: frames written as candump -L / cansend text ("182#00100000", "080#",
 * "20000080#0000000000000000" is an error frame when its id has CAN_ERR_FLAG). Header-only so
 * every CAN test can use it; not part of the library. */
#ifndef TESTS_CAN_FRAMES_H
#define TESTS_CAN_FRAMES_H

#include <ctype.h>
#include <stdlib.h>
#include <string.h>

#include <check.h>

#include <linux/can.h>

static inline int hexval(int c)
{
	return isdigit(c) ? c - '0' : tolower(c) - 'a' + 10;
}

/* Parse "ID#HEX" (3 hex digits: standard id; 8: extended or error id; "R" after # = RTR). */
static inline struct can_frame frame_of(const char *s)
{
	struct can_frame f;
	const char *hash = strchr(s, '#');
	char *end;
	size_t idlen = (size_t)(hash - s);
	const char *d;

	memset(&f, 0, sizeof(f));
	f.can_id = (canid_t)strtoul(s, &end, 16);
	if (idlen == 8 && !(f.can_id & CAN_ERR_FLAG))
		f.can_id |= CAN_EFF_FLAG;
	d = hash + 1;
	if (*d == 'R') {
		f.can_id |= CAN_RTR_FLAG;
		return f;
	}
	while (d[0] && d[1] && f.can_dlc < 8) {
		if (d[0] == '.') {
			d++;
			continue;
		}
		f.data[f.can_dlc++] = (uint8_t)(hexval(d[0]) << 4 | hexval(d[1]));
		d += 2;
	}
	return f;
}

/* Assert that f equals the recorded frame rec. */
static inline void expect_frame(const struct can_frame *f, const char *rec)
{
	struct can_frame w = frame_of(rec);

	ck_assert_msg(f->can_id == w.can_id && f->can_dlc == w.can_dlc &&
			      !memcmp(f->data, w.data, w.can_dlc),
		      "frame %03X dlc %d differs from %s", f->can_id, f->can_dlc, rec);
}

#endif
