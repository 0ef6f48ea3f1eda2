/* LCM publishing off the event loop: each message is flattened into a preallocated ring slot,
 * and a publisher thread encodes and sends it (hc_lcmpub.h). */
#define _GNU_SOURCE /* pthread_setname_np */
#include "hc_lcmpub.h"

#include <errno.h>
#include <lcm/lcm.h>
#include <lcmtypes/headcal_cycle_status_t.h>
#include <lcmtypes/headcal_joint_state_t.h>
#include <lcmtypes/headcal_move_request_t.h>
#include <lcmtypes/headcal_move_status_t.h>
#include <lcmtypes/headcal_plan_t.h>
#include <lcmtypes/headcal_result_t.h>
#include <lcmtypes/headcal_sensor_reading_t.h>
#include <stdalign.h>
#include <stdio.h>
#include <poll.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <unistd.h>

struct slot {
	char channel[HC_LCMPUB_CHANNEL_MAX];
	const struct hc_lcmpub_type *type;
	void *msg; /* the flattened copy, at the start of buf */
	uint8_t *buf;
	unsigned ring_head; /* urgent: the ring's head when it was published */
};

/* ---- flattening: a bump area inside the slot ---- */
struct hc_lcmpub_bump {
	uint8_t *at, *end;
	int rc; /* the first error; later steps do nothing */
};

static void *bump(struct hc_lcmpub_bump *b, size_t n, size_t align)
{
	uintptr_t a = ((uintptr_t)b->at + align - 1) & ~(uintptr_t)(align - 1);

	if (b->rc)
		return NULL;
	if (a > (uintptr_t)b->end || n > (size_t)((uintptr_t)b->end - a)) {
		b->rc = -EMSGSIZE;
		return NULL;
	}
	b->at = (uint8_t *)a + n;
	return (void *)a;
}

static void *dup_arr(struct hc_lcmpub_bump *b, const void *src, long count, size_t elem)
{
	void *c;

	if (b->rc)
		return NULL;
	if (count < 0 || (count > 0 && !src)) {
		b->rc = -EINVAL;
		return NULL;
	}
	if (count == 0)
		return NULL; /* the encoder does not look */
	c = bump(b, (size_t)count * elem, alignof(max_align_t));
	if (c)
		memcpy(c, src, (size_t)count * elem);
	return c;
}

static char *dup_str(struct hc_lcmpub_bump *b, const char *s)
{
	size_t n;
	char *c;

	if (b->rc || !s)
		return (char *)s; /* NULL stays NULL, as the caller had it */
	n = strlen(s) + 1;
	c = bump(b, n, 1);
	if (c)
		memcpy(c, s, n);
	return c;
}

/* field = a copy in the slot of field[0 .. count-1] (typed: the assignment checks it) */
#define ARR(b, field, count) ((field) = dup_arr((b), (field), (count), sizeof(*(field))))
#define STR(b, field)	     ((field) = dup_str((b), (field)))
#define STRS(b, field, count)                                                                      \
	do {                                                                                       \
		long k_;                                                                           \
		ARR(b, field, count);                                                              \
		for (k_ = 0; !(b)->rc && k_ < (count); k_++)                                       \
			STR(b, (field)[k_]);                                                       \
	} while (0)

static int flat_cycle_status(struct hc_lcmpub_bump *b, void *dst)
{
	headcal_cycle_status_t *m = dst;
	STR(b, m->robot);
	STR(b, m->state_name);
	STRS(b, m->joint_name, m->num_joints);
	ARR(b, m->target, m->num_joints);
	STR(b, m->message);
	STR(b, m->warning);
	STRS(b, m->counter_name, m->num_counters);
	ARR(b, m->counter, m->num_counters);
	STR(b, m->drift);
	return b->rc;
}

static int flat_joint_state(struct hc_lcmpub_bump *b, void *dst)
{
	headcal_joint_state_t *m = dst;
	STR(b, m->robot);
	STRS(b, m->name, m->num_joints);
	ARR(b, m->position, m->num_joints);
	ARR(b, m->velocity, m->num_joints);
	ARR(b, m->valid, m->num_joints);
	return b->rc;
}

static int flat_move_request(struct hc_lcmpub_bump *b, void *dst)
{
	headcal_move_request_t *m = dst;
	STR(b, m->robot);
	STRS(b, m->joint_name, m->num_joints);
	ARR(b, m->target, m->num_joints);
	ARR(b, m->tag, m->tag_len);
	return b->rc;
}

static int flat_move_status(struct hc_lcmpub_bump *b, void *dst)
{
	headcal_move_status_t *m = dst;
	STR(b, m->robot);
	STR(b, m->message);
	ARR(b, m->tag, m->tag_len);
	return b->rc;
}

static int flat_sensor_reading(struct hc_lcmpub_bump *b, void *dst)
{
	headcal_sensor_reading_t *m = dst;
	STR(b, m->robot);
	STR(b, m->sensor_id);
	return b->rc;
}

static int flat_plan(struct hc_lcmpub_bump *b, void *dst)
{
	headcal_plan_t *m = dst;
	int32_t i;

	STR(b, m->robot);
	ARR(b, m->axes, m->num_axes);
	for (i = 0; !b->rc && i < m->num_axes; i++) {
		headcal_plan_axis_t *a = &m->axes[i];
		STR(b, a->note);
		STRS(b, a->joint_name, a->num_joints);
		ARR(b, a->q, a->num_joints);
		ARR(b, a->curve_station, a->num_curve);
		ARR(b, a->curve_error, a->num_curve);
	}
	return b->rc;
}

static int flat_result(struct hc_lcmpub_bump *b, void *dst)
{
	headcal_result_t *m = dst;
	int32_t i;

	STR(b, m->robot);
	STR(b, m->id);
	STR(b, m->message);
	STR(b, m->frame_note);
	STR(b, m->requested_by);
	ARR(b, m->axes, m->num_axes);
	for (i = 0; !b->rc && i < m->num_axes; i++) {
		headcal_result_axis_t *a = &m->axes[i];
		STR(b, a->sensor_id);
		STRS(b, a->joint_name, a->num_joints);
		ARR(b, a->q, a->num_joints);
		ARR(b, a->s1, a->num_repeats);
		ARR(b, a->s2, a->num_repeats);
		ARR(b, a->raw1, a->num_repeats);
		ARR(b, a->raw2, a->num_repeats);
		ARR(b, a->theta1, a->num_repeats);
		ARR(b, a->theta2, a->num_repeats);
	}
	STR(b, m->kind);
	STR(b, m->reference_id);
	STRS(b, m->checked_name, m->num_checked);
	ARR(b, m->difference, m->num_checked);
	ARR(b, m->tolerance, m->num_checked);
	return b->rc;
}

#define LCMPUB_TYPE(var, T, flat)                                                                  \
	static int var##_sz(const void *m)                                                         \
	{                                                                                          \
		return T##_encoded_size((const T *)m);                                             \
	}                                                                                          \
	static int var##_enc(void *buf, int off, int max, const void *m)                           \
	{                                                                                          \
		return T##_encode(buf, off, max, (const T *)m);                                    \
	}                                                                                          \
	const struct hc_lcmpub_type var = {#T, sizeof(T), flat, var##_sz, var##_enc};
LCMPUB_TYPE(hc_lcmpub_cycle_status, headcal_cycle_status_t, flat_cycle_status)
LCMPUB_TYPE(hc_lcmpub_joint_state, headcal_joint_state_t, flat_joint_state)
LCMPUB_TYPE(hc_lcmpub_move_request, headcal_move_request_t, flat_move_request)
LCMPUB_TYPE(hc_lcmpub_move_status, headcal_move_status_t, flat_move_status)
LCMPUB_TYPE(hc_lcmpub_sensor_reading, headcal_sensor_reading_t, flat_sensor_reading)
LCMPUB_TYPE(hc_lcmpub_plan, headcal_plan_t, flat_plan)
LCMPUB_TYPE(hc_lcmpub_result, headcal_result_t, flat_result)

struct hc_lcmpub {
	lcm_t *lcm;
	int n;
	size_t slot_bytes; /* each slot's copy area */
	size_t enc_bytes;  /* the encode buffer: a slot's and the urgent mailbox's encoding */
	struct slot *slot;
	uint8_t *mem;
	uint8_t *enc;	  /* the thread's encode buffer */
	atomic_uint head; /* written by the producer */
	atomic_uint tail; /* written by the thread */
	int wake_fd;
	atomic_int stop;
	pthread_t th;
	int started;
	atomic_ullong queued, sent, dropped, failed, urgent, superseded, replaced;
	/* The urgent mailbox: a triple buffer. The producer fills urg[back] and swaps it with
	 * the middle one, marking it fresh; the thread swaps a fresh middle with urg[front] and
	 * sends that. Neither waits for the other, and the latest message is never lost. */
	struct slot urg[3];
	uint8_t *urg_mem;
	unsigned urg_back;   /* the producer's */
	unsigned urg_front;  /* the thread's */
	atomic_uint urg_mid; /* index | URG_FRESH */
	/* the thread's: ring messages for this channel before this head are superseded */
	char skip_channel[HC_LCMPUB_CHANNEL_MAX];
	unsigned skip_before;
	int skipping;
};

#define URG_FRESH 4u

/* Encode and send one slot; count it. The publisher thread. */
static void send_slot(struct hc_lcmpub *p, const struct slot *s, atomic_ullong *ok)
{
	int len = s->type->encoded_size(s->msg);

	if (len < 0 || (size_t)len > p->enc_bytes ||
	    s->type->encode(p->enc, 0, (int)p->enc_bytes, s->msg) != len ||
	    lcm_publish(p->lcm, s->channel, p->enc, (unsigned)len) < 0)
		atomic_fetch_add(&p->failed, 1);
	else
		atomic_fetch_add(ok, 1);
}

/* Send the urgent message if a fresh one waits. 1 when one was taken. The publisher thread. */
static int send_urgent(struct hc_lcmpub *p)
{
	const struct slot *s;
	unsigned mid;

	if (!(atomic_load_explicit(&p->urg_mid, memory_order_relaxed) & URG_FRESH))
		return 0;
	mid = atomic_exchange_explicit(&p->urg_mid, p->urg_front, memory_order_acq_rel);
	p->urg_front = mid & 3u;
	s = &p->urg[p->urg_front];
	send_slot(p, s, &p->urgent);
	snprintf(p->skip_channel, sizeof(p->skip_channel), "%s", s->channel);
	p->skip_before = s->ring_head;
	p->skipping = 1;
	return 1;
}

static void *pub_main(void *arg)
{
	struct hc_lcmpub *p = arg;

	for (;;) {
		unsigned tail, head;
		uint64_t v;

		send_urgent(p); /* before anything in the ring, at every turn */
		tail = atomic_load_explicit(&p->tail, memory_order_relaxed);
		head = atomic_load_explicit(&p->head, memory_order_acquire);
		if (tail != head) {
			struct slot *s = &p->slot[tail % (unsigned)p->n];

			if (p->skipping && (int)(tail - p->skip_before) >= 0)
				p->skipping = 0;
			if (p->skipping && !strcmp(s->channel, p->skip_channel))
				atomic_fetch_add(&p->superseded, 1);
			else
				send_slot(p, s, &p->sent);
			atomic_store_explicit(&p->tail, tail + 1, memory_order_release);
			continue;
		}
		if (atomic_load(&p->stop)) {
			if (send_urgent(p)) /* one published just before the stop */
				continue;
			break;
		}
		{
			struct pollfd pfd = {.fd = p->wake_fd, .events = POLLIN};
			if (poll(&pfd, 1, 1000) > 0 && read(p->wake_fd, &v, sizeof(v)) < 0)
				continue;
		}
	}
	return NULL;
}

struct hc_lcmpub *hc_lcmpub_create(const char *url, int slots, struct hc_error *err)
{
	return hc_lcmpub_create_sized(url, slots, HC_LCMPUB_SLOT_BYTES, err);
}

struct hc_lcmpub *hc_lcmpub_create_sized(const char *url, int slots, size_t slot_bytes,
					 struct hc_error *err)
{
	struct hc_lcmpub *p;
	int i;

	if (slots < 1 || slot_bytes < HC_LCMPUB_URGENT_BYTES || slot_bytes % 64 ||
	    slot_bytes > (size_t)INT32_MAX / 2) {
		hc_error_set(err, -EINVAL,
			     "LCM ring: %d slots of %zu bytes (at least %d, a "
			     "multiple of 64)",
			     slots, slot_bytes, HC_LCMPUB_URGENT_BYTES);
		return NULL;
	}
	p = calloc(1, sizeof(*p));
	if (!p) {
		hc_error_set(err, -ENOMEM, "out of memory");
		return NULL;
	}
	p->wake_fd = -1;
	p->n = slots;
	p->slot_bytes = slot_bytes;
	/* an encoding is at most the flattened copy plus the type's 8-byte hash: a page more
	 * covers that with room */
	p->enc_bytes = slot_bytes + 4096;
	p->slot = calloc((size_t)slots, sizeof(*p->slot));
	p->mem = malloc((size_t)slots * slot_bytes); /* aligned for any type */
	p->enc = malloc(p->enc_bytes);
	if (!p->slot || !p->mem || !p->enc) {
		hc_error_set(err, -ENOMEM, "out of memory for %d LCM slots", slots);
		goto fail;
	}
	memset(p->mem, 0, (size_t)slots * slot_bytes); /* touch it now */
	memset(p->enc, 0, p->enc_bytes);
	for (i = 0; i < slots; i++)
		p->slot[i].buf = p->mem + (size_t)i * slot_bytes;
	p->urg_mem = calloc(3, HC_LCMPUB_URGENT_BYTES); /* calloc touches it */
	if (!p->urg_mem) {
		hc_error_set(err, -ENOMEM, "out of memory for the urgent LCM mailbox");
		goto fail;
	}
	for (i = 0; i < 3; i++)
		p->urg[i].buf = p->urg_mem + (size_t)i * HC_LCMPUB_URGENT_BYTES;
	p->urg_back = 0;
	p->urg_front = 1;
	atomic_init(&p->urg_mid, 2u);
	p->lcm = lcm_create(url);
	if (!p->lcm) {
		hc_error_set(err, -EIO, "cannot open LCM at %s (a multicast route missing?)", url);
		goto fail;
	}
	p->wake_fd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
	if (p->wake_fd < 0) {
		hc_error_set(err, -errno, "eventfd: %s", strerror(errno));
		goto fail;
	}
	return p;
fail:
	hc_lcmpub_destroy(p);
	return NULL;
}

int hc_lcmpub_start(struct hc_lcmpub *p, struct hc_error *err)
{
	pthread_attr_t attr;
	int rc;

	if (p->started)
		return 0;
	rc = pthread_attr_init(&attr);
	if (!rc) {
		/* small: with mlockall the default 8 MiB would all be locked resident */
		pthread_attr_setstacksize(&attr, 256 * 1024);
		rc = pthread_create(&p->th, &attr, pub_main, p);
		pthread_attr_destroy(&attr);
	}
	if (rc)
		return hc_error_set(err, -rc, "cannot start the LCM publisher thread: %s",
				    strerror(rc));
	pthread_setname_np(p->th, "headcal-pub"); /* ps, top, and tests that hold it */
	p->started = 1;
	return 0;
}

void hc_lcmpub_destroy(struct hc_lcmpub *p)
{
	if (!p)
		return;
	if (p->started) {
		uint64_t one = 1;
		atomic_store(&p->stop, 1);
		if (write(p->wake_fd, &one, sizeof(one)) < 0) {
			/* the thread wakes within a second anyway */
		}
		pthread_join(p->th, NULL);
	}
	if (p->wake_fd >= 0)
		close(p->wake_fd);
	if (p->lcm)
		lcm_destroy(p->lcm);
	free(p->mem);
	free(p->urg_mem);
	free(p->enc);
	free(p->slot);
	free(p);
}

/* Copy msg (of type t, for channel) into slot s of size bytes. 0, -EMSGSIZE or -EINVAL. */
static int fill_slot(struct slot *s, size_t size, const char *channel,
		     const struct hc_lcmpub_type *t, const void *msg)
{
	struct hc_lcmpub_bump b = {.at = s->buf, .end = s->buf + size};
	int rc;

	s->msg = bump(&b, t->size, alignof(max_align_t));
	if (!s->msg)
		return -EMSGSIZE;
	memcpy(s->msg, msg, t->size);
	rc = t->flatten(&b, s->msg);
	if (rc < 0)
		return rc;
	s->type = t;
	snprintf(s->channel, sizeof(s->channel), "%s", channel);
	return 0;
}

static void wake(struct hc_lcmpub *p)
{
	uint64_t one = 1;

	if (write(p->wake_fd, &one, sizeof(one)) < 0) {
		/* EAGAIN: the counter is already non-zero, the thread will look */
	}
}

int hc_lcmpub_publish(struct hc_lcmpub *p, const char *channel, const struct hc_lcmpub_type *t,
		      const void *msg)
{
	unsigned head = atomic_load_explicit(&p->head, memory_order_relaxed);
	unsigned tail = atomic_load_explicit(&p->tail, memory_order_acquire);
	int rc;

	if (head - tail >= (unsigned)p->n) {
		atomic_fetch_add(&p->dropped, 1);
		return -ENOBUFS;
	}
	rc = fill_slot(&p->slot[head % (unsigned)p->n], p->slot_bytes, channel, t, msg);
	if (rc < 0)
		return rc;
	atomic_store_explicit(&p->head, head + 1, memory_order_release);
	atomic_fetch_add(&p->queued, 1);
	wake(p);
	return 0;
}

int hc_lcmpub_publish_urgent(struct hc_lcmpub *p, const char *channel,
			     const struct hc_lcmpub_type *t, const void *msg)
{
	struct slot *s = &p->urg[p->urg_back];
	unsigned mid;
	int rc;

	rc = fill_slot(s, HC_LCMPUB_URGENT_BYTES, channel, t, msg);
	if (rc < 0)
		return rc;
	/* the ring messages published so far come before it */
	s->ring_head = atomic_load_explicit(&p->head, memory_order_relaxed);
	mid = atomic_exchange_explicit(&p->urg_mid, p->urg_back | URG_FRESH, memory_order_acq_rel);
	if (mid & URG_FRESH)
		atomic_fetch_add(&p->replaced, 1);
	p->urg_back = mid & 3u;
	atomic_fetch_add(&p->queued, 1);
	wake(p);
	return 0;
}

void hc_lcmpub_get_stats(const struct hc_lcmpub *p, struct hc_lcmpub_stats *out)
{
	out->queued = atomic_load(&((struct hc_lcmpub *)p)->queued);
	out->sent = atomic_load(&((struct hc_lcmpub *)p)->sent);
	out->dropped = atomic_load(&((struct hc_lcmpub *)p)->dropped);
	out->failed = atomic_load(&((struct hc_lcmpub *)p)->failed);
	out->urgent = atomic_load(&((struct hc_lcmpub *)p)->urgent);
	out->superseded = atomic_load(&((struct hc_lcmpub *)p)->superseded);
	out->replaced = atomic_load(&((struct hc_lcmpub *)p)->replaced);
}

lcm_t *hc_lcmpub_lcm(struct hc_lcmpub *p)
{
	return p->lcm;
}
