/* The reconfiguration thread (hc_co_reconf.h): it watches the acquisition master's reboot
 * marks every RECONF_POLL_MS, runs start-up's SDO transfers for a rebooted node on its own
 * endpoint and master, and queues the outcome for the event loop. */
#define _GNU_SOURCE
#include "hc_co_reconf.h"
#include "hc_clock.h"

#include <errno.h>
#include <poll.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <unistd.h>

#define MS	       1000000LL
#define RECONF_POLL_MS 20
#define QUEUE_LEN      16

struct hc_co_reconf {
	struct hc_canopen *rt; /* the acquisition thread's master: only its reboot marks */
	struct hc_canopen *co; /* ours, for the SDO transfers */
	struct hc_can *can;
	int n;
	int configure[HC_CAN_MAX_ENCODERS];
	int64_t retry_at[HC_CAN_MAX_ENCODERS];
	pthread_t thread;
	int running;
	int stop_fd, out_fd;
	pthread_mutex_t lock; /* the queue: this thread and the event loop's */
	struct hc_co_reconf_result q[QUEUE_LEN];
	int head, len;
};

struct hc_co_reconf *hc_co_reconf_create(const struct hc_can_cfg *cfg, const struct hc_can_opts *o,
					 struct hc_canopen *rt, struct hc_error *err)
{
	struct can_filter f[HC_CAN_MAX_ENCODERS];
	struct hc_co_reconf *r;
	struct hc_can_opts own = *o;
	int i, nf = 0;

	for (i = 0; i < cfg->n_encoders; i++)
		if (cfg->enc[i].kind == HC_ENC_CANOPEN && cfg->enc[i].configure) {
			f[nf].can_id = HC_CO_SDO_TX(cfg->enc[i].node_id);
			f[nf].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
			nf++;
		}
	if (!nf)
		return NULL;
	r = calloc(1, sizeof(*r));
	if (!r) {
		hc_error_set(err, -ENOMEM, "CANopen reconfiguration: out of memory");
		return NULL;
	}
	r->stop_fd = r->out_fd = -1;
	pthread_mutex_init(&r->lock, NULL);
	r->rt = rt;
	r->n = cfg->n_encoders;
	for (i = 0; i < r->n; i++)
		r->configure[i] = cfg->enc[i].kind == HC_ENC_CANOPEN && cfg->enc[i].configure;
	own.err_mask = 0; /* the acquisition endpoint reports the bus */
	own.recv_own = 0;
	r->co = hc_canopen_create(cfg, err);
	if (!r->co)
		goto fail;
	r->can = hc_can_open(&own, f, nf, err);
	if (!r->can)
		goto fail;
	r->stop_fd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
	r->out_fd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
	if (r->stop_fd < 0 || r->out_fd < 0) {
		hc_error_set(err, -errno, "CANopen reconfiguration: eventfd: %s", strerror(errno));
		goto fail;
	}
	hc_canopen_set_cancel_fd(r->co, r->stop_fd); /* a stop ends the attempt in progress */
	return r;
fail:
	if (!err->code)
		hc_error_set(err, -EIO, "CANopen reconfiguration: could not open its endpoint");
	hc_co_reconf_destroy(r);
	return NULL;
}

static void post(struct hc_co_reconf *r, const struct hc_co_reconf_result *res)
{
	uint64_t one = 1;
	ssize_t w;

	pthread_mutex_lock(&r->lock);
	if (r->len == QUEUE_LEN) {
		r->head = (r->head + 1) % QUEUE_LEN;
		r->len--;
	}
	r->q[(r->head + r->len) % QUEUE_LEN] = *res;
	r->len++;
	pthread_mutex_unlock(&r->lock);
	w = write(r->out_fd, &one, sizeof(one));
	(void)w; /* at the counter's limit it is readable anyway */
}

static void drain(struct hc_co_reconf *r)
{
	struct hc_can_rx rx;

	while (hc_can_recv(r->can, &rx) == 1)
		hc_canopen_rx(r->co, &rx, hc_clock_mono_ns());
}

/* One attempt for encoder i; -ECANCELED when a stop ended it, else 0. */
static int attempt(struct hc_co_reconf *r, int i, uint32_t boot)
{
	struct hc_co_reconf_result res = {.encoder = i, .boot = boot};
	struct hc_error err = {0};
	struct hc_co_identity was;
	int64_t t0 = hc_clock_mono_ns();

	/* what start-up read, before the acquisition thread ran: not written since */
	hc_canopen_identity(r->rt, i, &was);
	res.rc = hc_canopen_reconfigure(r->co, r->can, i, &was, &err);
	res.took_ns = hc_clock_mono_ns() - t0;
	if (res.rc == -ECANCELED)
		return res.rc; /* stopped: reconf_main sees it next */
	if (res.rc < 0) {
		snprintf(res.msg, sizeof(res.msg), "%s", err.msg);
		r->retry_at[i] = hc_clock_mono_ns() + HC_CO_RECONF_RETRY_MS * MS;
	} else {
		hc_canopen_identity(r->co, i, &res.id);
		hc_canopen_reconf_done(r->rt, i, boot);
		r->retry_at[i] = 0;
	}
	post(r, &res);
	return 0;
}

static void *reconf_main(void *arg)
{
	struct hc_co_reconf *r = arg;

	for (;;) {
		/* not woken by the bus: on the local backend every frame on it reaches every
		 * endpoint, and what waits between transfers is only drained */
		struct pollfd p = {.fd = r->stop_fd, .events = POLLIN};
		uint64_t v;
		int i;

		if (poll(&p, 1, RECONF_POLL_MS) < 0 && errno != EINTR)
			break;
		if (read(r->stop_fd, &v, sizeof(v)) == sizeof(v))
			break;
		drain(r);
		for (i = 0; i < r->n; i++) {
			uint32_t boot;
			if (r->configure[i] && hc_canopen_reconf_pending(r->rt, i, &boot) &&
			    hc_clock_mono_ns() >= r->retry_at[i] && attempt(r, i, boot) < 0)
				break;
		}
	}
	return NULL;
}

int hc_co_reconf_start(struct hc_co_reconf *r, struct hc_error *err)
{
	pthread_attr_t attr;
	int rc;

	if (r->running)
		return hc_error_set(err, -EALREADY, "CANopen reconfiguration: already running");
	/* a small stack, as the acquisition thread's: with mlockall all of it is resident */
	pthread_attr_init(&attr);
	pthread_attr_setstacksize(&attr, 256 * 1024);
	rc = pthread_create(&r->thread, &attr, reconf_main, r);
	pthread_attr_destroy(&attr);
	if (rc)
		return hc_error_set(err, -rc, "CANopen reconfiguration: pthread_create: %s",
				    strerror(rc));
	pthread_setname_np(r->thread, "headcal-reconf");
	r->running = 1;
	return 0;
}

void hc_co_reconf_stop(struct hc_co_reconf *r)
{
	uint64_t one = 1;
	ssize_t w;

	if (!r || !r->running)
		return;
	w = write(r->stop_fd, &one, sizeof(one));
	(void)w;
	pthread_join(r->thread, NULL);
	r->running = 0;
}

void hc_co_reconf_destroy(struct hc_co_reconf *r)
{
	if (!r)
		return;
	hc_co_reconf_stop(r);
	hc_can_close(r->can);
	hc_canopen_destroy(r->co);
	if (r->stop_fd >= 0)
		close(r->stop_fd);
	if (r->out_fd >= 0)
		close(r->out_fd);
	pthread_mutex_destroy(&r->lock);
	free(r);
}

int hc_co_reconf_fd(const struct hc_co_reconf *r)
{
	return r->out_fd;
}

int hc_co_reconf_result(struct hc_co_reconf *r, struct hc_co_reconf_result *out)
{
	uint64_t v;
	int got = 0;

	pthread_mutex_lock(&r->lock);
	if (r->len) {
		*out = r->q[r->head];
		r->head = (r->head + 1) % QUEUE_LEN;
		r->len--;
		got = 1;
	}
	if (!r->len && read(r->out_fd, &v, sizeof(v)) < 0)
		v = 0; /* EAGAIN: not readable already */
	pthread_mutex_unlock(&r->lock);
	return got;
}
