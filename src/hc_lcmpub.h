/* The LCM publisher: a single-producer/single-consumer ring of preallocated slots and a
 * thread that encodes and sends them on its own lcm_t. The producer (the event loop) only
 * copies a message into the next slot: the struct, then the strings and arrays it points to,
 * into the slot's own bytes with the pointers re-aimed there (the type's flatten step), so the
 * caller may overwrite or free its message as soon as hc_lcmpub_publish() returns, nothing
 * allocates per message and the loop neither encodes nor blocks in a send. The thread runs the
 * generated _encode() on that copy into its own preallocated buffer and calls lcm_publish().
 * A full ring drops the message and counts it.
 *
 * One message must never be dropped: the stop request (a move request with no joints). It has
 * a mailbox of its own beside the ring (hc_lcmpub_publish_urgent), which a full ring cannot
 * refuse and which the thread sends before anything in the ring. */
#ifndef HC_LCMPUB_H
#define HC_LCMPUB_H

#include <stddef.h>
#include <stdint.h>

#include <headcal/hc_error.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_LCMPUB_SLOT_BYTES   65536 /* the copy of one message; also the encode buffer */
#define HC_LCMPUB_CHANNEL_MAX  96
#define HC_LCMPUB_URGENT_BYTES 4096 /* the copy of the urgent message (a stop request) */

struct hc_lcmpub;
struct hc_lcmpub_bump; /* the free part of a slot, for a type's flatten step */

/* How to copy and encode one generated LCM type. The types headcal publishes are below. */
struct hc_lcmpub_type {
	const char *name;
	size_t size; /* sizeof the generated struct */
	/* Re-aim the pointers of dst (a byte copy of the caller's message) at copies of what
	 * they point to, taken from the slot. 0, -EMSGSIZE (the slot is full) or -EINVAL. */
	int (*flatten)(struct hc_lcmpub_bump *b, void *dst);
	int (*encoded_size)(const void *msg);
	int (*encode)(void *buf, int offset, int maxlen, const void *msg);
};

extern const struct hc_lcmpub_type hc_lcmpub_cycle_status, hc_lcmpub_joint_state,
    hc_lcmpub_move_request, hc_lcmpub_move_status, hc_lcmpub_sensor_reading, hc_lcmpub_plan,
    hc_lcmpub_result;

/* Open the URL with slots preallocated slots; nothing is sent until hc_lcmpub_start() (what is
 * published before is queued). NULL with err. Init only. */
struct hc_lcmpub *hc_lcmpub_create(const char *url, int slots, struct hc_error *err);
/* As hc_lcmpub_create(), with slots of slot_bytes each instead of HC_LCMPUB_SLOT_BYTES (at
 * least HC_LCMPUB_URGENT_BYTES, a multiple of 64): the largest message the caller will
 * publish, flattened (a larger one is refused with -EMSGSIZE). With memory locked the ring is
 * resident in full: size it for what is published. NULL with err. Init only. */
struct hc_lcmpub *hc_lcmpub_create_sized(const char *url, int slots, size_t slot_bytes,
					 struct hc_error *err);
/* Start the thread that encodes and sends. 0 or -EAGAIN with err. Init only. */
int hc_lcmpub_start(struct hc_lcmpub *p, struct hc_error *err);
/* Send what is queued (up to one second; nothing when never started), stop the thread.
 * Accepts NULL. */
void hc_lcmpub_destroy(struct hc_lcmpub *p);

/* Copy msg (of type t) into the next slot and queue it for channel; msg is the caller's again
 * on return. 0; -ENOBUFS when the ring is full (counted as dropped), -EMSGSIZE when the copy
 * does not fit a slot, -EINVAL for a negative array count or a NULL array with a count.
 * No allocation, no encoding: producer thread only (one producer), real-time safe. */
int hc_lcmpub_publish(struct hc_lcmpub *p, const char *channel, const struct hc_lcmpub_type *t,
		      const void *msg);

/* The stop request: copy msg into the urgent mailbox, which the thread sends before anything
 * waiting in the ring. A full ring does not refuse it; a second one before the first went out
 * replaces it (only the latest stop is sent). The messages for the same channel queued in the
 * ring before it are not sent (a stop abandons the moves asked before it; counted as
 * superseded); those queued after it go out after it. 0; -EMSGSIZE when the copy does not fit
 * HC_LCMPUB_URGENT_BYTES, -EINVAL as hc_lcmpub_publish(). No allocation, no encoding: the
 * producer thread only (the one that calls hc_lcmpub_publish), real-time safe. */
int hc_lcmpub_publish_urgent(struct hc_lcmpub *p, const char *channel,
			     const struct hc_lcmpub_type *t, const void *msg);

/* The publisher's own lcm_t (tests subscribe on it with the memq:// provider). */
struct _lcm_t;
struct _lcm_t *hc_lcmpub_lcm(struct hc_lcmpub *p);

/* failed: lcm_publish() refused it, or its encoding did not fit the encode buffer.
 * urgent: urgent messages sent (failed ones count in failed); superseded: ring messages not
 * sent because an urgent one for their channel came after them; replaced: urgent messages
 * replaced by a later one before they went out. */
struct hc_lcmpub_stats {
	uint64_t queued, sent, dropped, failed;
	uint64_t urgent, superseded, replaced;
};
void hc_lcmpub_get_stats(const struct hc_lcmpub *p, struct hc_lcmpub_stats *out);

#ifdef __cplusplus
}
#endif
#endif
