/* Checking an LCM message's bytes before LCM's generated C decoder sees them.
 *
 * lcm-gen's C decoder (lcm_coretypes.h, LCM 1.4/1.5) trusts the lengths on the wire: a string
 * length <= 0 makes it memcpy through a failed malloc (a crash: one datagram on the LCM
 * network stops the daemon), a string without its final NUL is handed on unterminated (every
 * strcmp on it reads past the buffer), a negative array count does the same as a negative
 * string length, and a message that ends early leaks what was decoded before (the
 * generated subscription stub never calls _decode_cleanup on failure, and prints a line to
 * stderr for every bad message). tests/fuzz/fuzz_lcm_command shows each.
 *
 * hc_lcm_check() walks the wire format of a type, described by a layout string, and refuses
 * all of that; hc_lcm_decode_command() and hc_lcm_decode_move_status() check and then decode,
 * so a message either decodes whole (free it with the type's _decode_cleanup) or leaves
 * nothing allocated. A subscriber uses them from a raw lcm_subscribe() handler instead of the
 * generated _subscribe() (HC_LCM_CHECKED_HANDLER below makes one); the CLI, headcal sim and
 * the session harness receive cycle status, move requests and move status that way. Real-time
 * safe (no allocation) except the decode functions, which allocate like the generated decoder; any
 * thread. */
#ifndef HC_LCM_CHECK_H
#define HC_LCM_CHECK_H

#include <stddef.h>

#include <lcm/lcm.h>
#include <lcmtypes/headcal_command_t.h>
#include <lcmtypes/headcal_cycle_status_t.h>
#include <lcmtypes/headcal_move_request_t.h>
#include <lcmtypes/headcal_move_status_t.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Layout letters, in field order: 'h' the 8-byte type fingerprint (its value is the
 * decoder's to check), 'q' int64, 'i' int32, 'w' int16, 'b' int8, 'd' double, 's' string
 * (int32 length counting the NUL, then the bytes: 1 <= length, the last byte NUL and no NUL
 * before it), 'n' / 'N' an int8 / int32 array count (must be >= 0), then 'a' an int8 array,
 * 'D' a double array, 'Q' an int64 array, 'S' a string array, each of the last count.
 * test_lcm_check checks each layout against lcm-gen's encoder; a change to the .lcm file must
 * change it here too. */
#define HC_LCM_LAYOUT_COMMAND	   "hqsqbibna"		     /* lcmtypes/command_t.lcm */
#define HC_LCM_LAYOUT_MOVE_STATUS  "hqsqqqbsna"		     /* lcmtypes/move_status_t.lcm */
#define HC_LCM_LAYOUT_MOVE_REQUEST "hqsqqqNSDna"	     /* lcmtypes/move_request_t.lcm */
#define HC_LCM_LAYOUT_CYCLE_STATUS "hqsqbsiidbibdNSDswsNSQs" /* lcmtypes/cycle_status_t.lcm */

/* 0 when buf holds exactly one message of that layout; -EBADMSG (too short, a bad length,
 * an unterminated string, trailing bytes) or -EINVAL (a bad layout) otherwise. */
int hc_lcm_check(const char *layout, const void *buf, size_t len);

/* Check, then decode into m (zeroed first). 0: m holds the message (release it with
 * headcal_command_t_decode_cleanup); negative errno: nothing is allocated, m is zeroed. */
int hc_lcm_decode_command(const void *buf, size_t len, headcal_command_t *m);
int hc_lcm_decode_move_status(const void *buf, size_t len, headcal_move_status_t *m);
int hc_lcm_decode_move_request(const void *buf, size_t len, headcal_move_request_t *m);
int hc_lcm_decode_cycle_status(const void *buf, size_t len, headcal_cycle_status_t *m);

/* A raw lcm_subscribe() handler `name` that checks and decodes a T with decode (one of the
 * above), calls handler(rbuf, channel, &msg, user) as the generated stub would, and releases
 * the message; a malformed one is counted in *bad_counter (a long, or NULL) and dropped:
 *   HC_LCM_CHECKED_HANDLER(on_status_raw, headcal_cycle_status_t,
 *                          hc_lcm_decode_cycle_status, on_status, NULL)
 *   lcm_subscribe(lcm, channel, on_status_raw, user);  ...  lcm_unsubscribe(lcm, sub); */
#define HC_LCM_CHECKED_HANDLER(name, T, decode, handler, bad_counter)                              \
	static void name(const lcm_recv_buf_t *rbuf_, const char *channel_, void *user_)           \
	{                                                                                          \
		T m_;                                                                              \
		long *bad_ = (bad_counter);                                                        \
		if ((decode)(rbuf_->data, rbuf_->data_size, &m_) < 0) {                            \
			if (bad_)                                                                  \
				(*bad_)++;                                                         \
			return;                                                                    \
		}                                                                                  \
		handler(rbuf_, channel_, &m_, user_);                                              \
		T##_decode_cleanup(&m_);                                                           \
	}

#ifdef __cplusplus
}
#endif
#endif
