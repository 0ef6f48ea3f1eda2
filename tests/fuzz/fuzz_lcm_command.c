/* libFuzzer: LCM messages the daemon receives: headcal_command_t (first input byte even) and
 * headcal_move_status_t (odd), the rest being the datagram's payload.
 *
 * Default: the checked decode (src/lcm_check.c) that a subscriber uses instead of the
 * generated stub. Properties: a message the check passes decodes with LCM's generated
 * decoder to exactly its length and re-encodes to the same bytes, its strings terminated;
 * one it refuses leaves nothing allocated (LeakSanitizer would say).
 *
 * HEADCAL_FUZZ_RAW_LCM=1: the generated decoder alone, called as its subscription stub calls
 * it (memset, _decode, no cleanup on failure). It crashes within seconds (a string length
 * <= 0, an array count < 0) and leaks on truncated messages: the reason for the check. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "hc_lcm_check.h"

static int raw = -1;

#define ROUNDTRIP(type, decode_checked, buf, len)                                                  \
	do {                                                                                       \
		type m;                                                                            \
		static const type zero_;                                                           \
		int n, e;                                                                          \
		uint8_t *out;                                                                      \
		memset(&m, 0, sizeof(m));                                                          \
		if (raw) {                                                                         \
			if (type##_decode(buf, 0, (int)(len), &m) >= 0)                            \
				type##_decode_cleanup(&m);                                         \
			break;                                                                     \
		}                                                                                  \
		if (decode_checked(buf, len, &m) < 0) {                                            \
			if (memcmp(&m, &zero_, sizeof(m)))                                         \
				abort();                                                           \
			break;                                                                     \
		}                                                                                  \
		e = type##_encoded_size(&m);                                                       \
		out = malloc((size_t)e);                                                           \
		n = type##_encode(out, 0, e, &m);                                                  \
		if (n != (int)(len) || e != n || memcmp(out, buf, (size_t)e))                      \
			abort();                                                                   \
		free(out);                                                                         \
		type##_decode_cleanup(&m);                                                         \
	} while (0)

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	if (raw < 0)
		raw =
		    getenv("HEADCAL_FUZZ_RAW_LCM") && !strcmp(getenv("HEADCAL_FUZZ_RAW_LCM"), "1");
	if (size < 1)
		return 0;
	if (data[0] & 1)
		ROUNDTRIP(headcal_move_status_t, hc_lcm_decode_move_status, data + 1, size - 1);
	else
		ROUNDTRIP(headcal_command_t, hc_lcm_decode_command, data + 1, size - 1);
	return 0;
}
