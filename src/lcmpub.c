#include <headcal/hc_lcmpub.h>

#include <errno.h>
#include <lcm/lcm.h>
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
	int len;
	uint8_t *buf;
};

struct hc_lcmpub {
	lcm_t *lcm;
	int n;
	struct slot *slot;
	uint8_t *mem;
	atomic_uint head; /* written by the producer */
	atomic_uint tail; /* written by the thread */
	int wake_fd;
	atomic_int stop;
	pthread_t th;
	int started;
	atomic_ullong queued, sent, dropped, failed;
};

static void *pub_main(void *arg)
{
	struct hc_lcmpub *p = arg;

	for (;;) {
		unsigned tail = atomic_load_explicit(&p->tail, memory_order_relaxed);
		unsigned head = atomic_load_explicit(&p->head, memory_order_acquire);
		uint64_t v;

		if (tail != head) {
			struct slot *s = &p->slot[tail % (unsigned)p->n];
			if (lcm_publish(p->lcm, s->channel, s->buf, (unsigned)s->len) < 0)
				atomic_fetch_add(&p->failed, 1);
			else
				atomic_fetch_add(&p->sent, 1);
			atomic_store_explicit(&p->tail, tail + 1, memory_order_release);
			continue;
		}
		if (atomic_load(&p->stop))
			break;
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
	struct hc_lcmpub *p = calloc(1, sizeof(*p));
	int i;

	if (!p) {
		hc_error_set(err, -ENOMEM, "out of memory");
		return NULL;
	}
	p->wake_fd = -1;
	p->n = slots;
	p->slot = calloc((size_t)slots, sizeof(*p->slot));
	p->mem = malloc((size_t)slots * HC_LCMPUB_SLOT_BYTES);
	if (!p->slot || !p->mem) {
		hc_error_set(err, -ENOMEM, "out of memory for %d LCM slots", slots);
		goto fail;
	}
	memset(p->mem, 0, (size_t)slots * HC_LCMPUB_SLOT_BYTES); /* touch it now */
	for (i = 0; i < slots; i++)
		p->slot[i].buf = p->mem + (size_t)i * HC_LCMPUB_SLOT_BYTES;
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
	if (pthread_create(&p->th, NULL, pub_main, p) != 0) {
		hc_error_set(err, -EAGAIN, "cannot start the LCM publisher thread");
		goto fail;
	}
	p->started = 1;
	return p;
fail:
	hc_lcmpub_destroy(p);
	return NULL;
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
	free(p->slot);
	free(p);
}

int hc_lcmpub_publish(struct hc_lcmpub *p, const char *channel, hc_lcmpub_encode_fn encode,
		      hc_lcmpub_size_fn size, const void *msg)
{
	unsigned head = atomic_load_explicit(&p->head, memory_order_relaxed);
	unsigned tail = atomic_load_explicit(&p->tail, memory_order_acquire);
	struct slot *s;
	uint64_t one = 1;
	int len;

	if (head - tail >= (unsigned)p->n) {
		atomic_fetch_add(&p->dropped, 1);
		return -ENOBUFS;
	}
	len = size(msg);
	if (len < 0 || len > HC_LCMPUB_SLOT_BYTES)
		return -EMSGSIZE;
	s = &p->slot[head % (unsigned)p->n];
	if (encode(s->buf, 0, HC_LCMPUB_SLOT_BYTES, msg) < 0)
		return -EMSGSIZE;
	s->len = len;
	snprintf(s->channel, sizeof(s->channel), "%s", channel);
	atomic_store_explicit(&p->head, head + 1, memory_order_release);
	atomic_fetch_add(&p->queued, 1);
	if (write(p->wake_fd, &one, sizeof(one)) < 0) {
		/* EAGAIN: the counter is already non-zero, the thread will look */
	}
	return 0;
}

void hc_lcmpub_get_stats(const struct hc_lcmpub *p, struct hc_lcmpub_stats *out)
{
	out->queued = atomic_load(&((struct hc_lcmpub *)p)->queued);
	out->sent = atomic_load(&((struct hc_lcmpub *)p)->sent);
	out->dropped = atomic_load(&((struct hc_lcmpub *)p)->dropped);
	out->failed = atomic_load(&((struct hc_lcmpub *)p)->failed);
}

lcm_t *hc_lcmpub_lcm(struct hc_lcmpub *p)
{
	return p->lcm;
}
