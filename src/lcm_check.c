/* Checks an LCM message's bytes against its type's wire layout before lcm-gen's decoder sees
 * them, so a malformed datagram is refused instead of crashing or leaking (hc_lcm_check.h). */
#include "hc_lcm_check.h"

#include <errno.h>
#include <limits.h>
#include <stdint.h>
#include <string.h>

static int32_t get_be32(const unsigned char *p)
{
	return (int32_t)((uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 |
			 (uint32_t)p[3]);
}

static int check_string(const unsigned char *p, size_t len, size_t *at)
{
	int32_t n;

	if (len - *at < 4)
		return -EBADMSG;
	n = get_be32(p + *at);
	*at += 4;
	if (n < 1 || (size_t)n > len - *at || p[*at + (size_t)n - 1] != '\0' ||
	    memchr(p + *at, '\0', (size_t)n - 1))
		return -EBADMSG;
	*at += (size_t)n;
	return 0;
}

int hc_lcm_check(const char *layout, const void *buf, size_t len)
{
	const unsigned char *p = buf;
	size_t at = 0;
	long count = -1, k;

	if (!layout || (!buf && len))
		return -EINVAL;
	if (len > INT_MAX) /* the decoder counts in int */
		return -EBADMSG;
	for (; *layout; layout++) {
		size_t need;

		switch (*layout) {
		case 'h':
		case 'q':
		case 'd':
			need = 8;
			break;
		case 'i':
			need = 4;
			break;
		case 'w':
			need = 2;
			break;
		case 'b':
			need = 1;
			break;
		case 'n':
		case 'N':
			need = *layout == 'n' ? 1 : 4;
			if (len - at < need)
				return -EBADMSG;
			count = need == 1 ? (signed char)p[at] : get_be32(p + at);
			if (count < 0)
				return -EBADMSG;
			at += need;
			continue;
		case 'a':
		case 'D':
		case 'Q':
			if (count < 0)
				return -EINVAL;
			need = (size_t)count * (*layout == 'a' ? 1 : 8);
			break;
		case 's':
			if (check_string(p, len, &at) < 0)
				return -EBADMSG;
			continue;
		case 'S':
			if (count < 0)
				return -EINVAL;
			for (k = 0; k < count; k++)
				if (check_string(p, len, &at) < 0)
					return -EBADMSG;
			continue;
		default:
			return -EINVAL;
		}
		if (len - at < need)
			return -EBADMSG;
		at += need;
	}
	return at == len ? 0 : -EBADMSG;
}

/* Check against the layout, then decode into m (zeroed first); after the check only the
 * fingerprint can fail, before anything is allocated. One definition per type. */
#define CHECKED_DECODE(fn, T, layout)                                                              \
	int fn(const void *buf, size_t len, T *m)                                                  \
	{                                                                                          \
		int rc;                                                                            \
                                                                                                   \
		memset(m, 0, sizeof(*m));                                                          \
		rc = hc_lcm_check(layout, buf, len);                                               \
		if (rc < 0)                                                                        \
			return rc;                                                                 \
		if (T##_decode(buf, 0, (int)len, m) != (int)len) {                                 \
			T##_decode_cleanup(m);                                                     \
			memset(m, 0, sizeof(*m));                                                  \
			return -EBADMSG;                                                           \
		}                                                                                  \
		return 0;                                                                          \
	}

CHECKED_DECODE(hc_lcm_decode_command, headcal_command_t, HC_LCM_LAYOUT_COMMAND)
CHECKED_DECODE(hc_lcm_decode_move_status, headcal_move_status_t, HC_LCM_LAYOUT_MOVE_STATUS)
CHECKED_DECODE(hc_lcm_decode_move_request, headcal_move_request_t, HC_LCM_LAYOUT_MOVE_REQUEST)
CHECKED_DECODE(hc_lcm_decode_cycle_status, headcal_cycle_status_t, HC_LCM_LAYOUT_CYCLE_STATUS)
