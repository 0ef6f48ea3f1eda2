/* The LCM publisher: a single-producer/single-consumer ring of preallocated slots and a
 * thread that sends them with lcm_publish() on its own lcm_t. The producer (the event loop)
 * encodes a message straight into a slot with the generated _encode() function, so nothing
 * allocates per message and the loop never blocks in a send; a full ring drops the message
 * and counts it. */
#ifndef HC_LCMPUB_H
#define HC_LCMPUB_H

#include <stddef.h>
#include <stdint.h>

#include <headcal/hc_error.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_LCMPUB_SLOT_BYTES  65536
#define HC_LCMPUB_CHANNEL_MAX 96

struct hc_lcmpub;

/* Open the URL and start the thread with slots preallocated slots. NULL with err. Init only. */
struct hc_lcmpub *hc_lcmpub_create(const char *url, int slots, struct hc_error *err);
/* Send what is queued (up to one second), stop the thread. Accepts NULL. */
void hc_lcmpub_destroy(struct hc_lcmpub *p);

/* The encode step of a generated type, e.g. (hc_lcmpub_encode_fn)headcal_status_t_encode. */
typedef int (*hc_lcmpub_encode_fn)(void *buf, int offset, int maxlen, const void *msg);
typedef int (*hc_lcmpub_size_fn)(const void *msg);

/* Encode msg into the next slot and queue it for channel. 0; -ENOBUFS when the ring is full
 * (counted), -EMSGSIZE when the message does not fit a slot. Producer thread only. */
int hc_lcmpub_publish(struct hc_lcmpub *p, const char *channel, hc_lcmpub_encode_fn encode,
		      hc_lcmpub_size_fn size, const void *msg);

/* The publisher's own lcm_t (tests subscribe on it with the memq:// provider). */
struct _lcm_t;
struct _lcm_t *hc_lcmpub_lcm(struct hc_lcmpub *p);

struct hc_lcmpub_stats {
	uint64_t queued, sent, dropped, failed;
};
void hc_lcmpub_get_stats(const struct hc_lcmpub *p, struct hc_lcmpub_stats *out);

#ifdef __cplusplus
}
#endif
#endif
