/* The acquisition thread (cyclictest's loop shape): absolute deadlines, SYNC, TPDOs until the
 * window closes, then one seqlock publication. Everything it touches is allocated by
 * hc_acq_create. */
#define _GNU_SOURCE
#include "hc_acq.h"
#include "hc_clock.h"

#include <errno.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#define NS	       1000000000LL
#define HIST_BINS      20000 /* 1 us bins: wake-up latency up to 20 ms */
#define STACK_PREFAULT (64 * 1024)
#define ACQ_STACK      (256 * 1024)

struct hc_acq {
	struct hc_acq_cfg cfg;
	struct hc_can *can;
	struct hc_canopen *co;
	pthread_t thread;
	int running;
	atomic_int stop;
	int efd;
	/* seqlock: odd while the writer is inside */
	atomic_uint_fast64_t seq;
	struct hc_acq_snapshot snap;
	struct hc_acq_snapshot work; /* built here, then copied under the seqlock */
	/* timing, written by the thread only */
	_Atomic uint64_t *hist;
	_Atomic uint64_t cycles, overruns, over_range, max_ns;
};

static void bump(_Atomic uint64_t *c)
{
	atomic_store_explicit(c, atomic_load_explicit(c, memory_order_relaxed) + 1,
			      memory_order_relaxed);
}

void hc_acq_cfg_from_can(struct hc_acq_cfg *cfg, const struct hc_can_cfg *can)
{
	memset(cfg, 0, sizeof(*cfg));
	cfg->send_sync = can->sync_period_ms > 0;
	cfg->period_ns = (int64_t)((can->sync_period_ms > 0 ? can->sync_period_ms : 10) * 1e6);
	cfg->rx_window_pct = can->rx_window_pct;
	cfg->rt_priority = can->rt_priority;
	cfg->cpu = can->cpu;
	cfg->lock_memory = 1;
}

struct hc_acq *hc_acq_create(const struct hc_acq_cfg *cfg, struct hc_can *can,
			     struct hc_canopen *co, struct hc_error *err)
{
	struct hc_acq *a;

	if (cfg->period_ns < 50000 || cfg->period_ns > 10 * NS) {
		hc_error_set(err, -EINVAL, "acquisition: period %lld ns out of [50 us, 10 s]",
			     (long long)cfg->period_ns);
		return NULL;
	}
	if (cfg->rt_priority < 0 || cfg->rt_priority > 99) {
		hc_error_set(err, -EINVAL, "acquisition: rt_priority %d out of [0, 99]",
			     cfg->rt_priority);
		return NULL;
	}
	a = calloc(1, sizeof(*a));
	if (!a) {
		hc_error_set(err, -ENOMEM, "acquisition: out of memory");
		return NULL;
	}
	a->cfg = *cfg;
	if (a->cfg.rx_window_pct <= 0 || a->cfg.rx_window_pct > 95)
		a->cfg.rx_window_pct = 80;
	a->can = can;
	a->co = co;
	a->efd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
	a->hist = calloc(HIST_BINS, sizeof(*a->hist));
	if (a->efd < 0 || !a->hist) {
		hc_error_set(err, -errno, "acquisition: eventfd/histogram: %s", strerror(errno));
		hc_acq_destroy(a);
		return NULL;
	}
	memset((void *)a->hist, 0, HIST_BINS * sizeof(*a->hist)); /* touch the pages now */
	return a;
}

static void publish(struct hc_acq *a, uint32_t sync, int64_t sync_mono)
{
	struct hc_acq_snapshot *w = &a->work;
	uint_fast64_t s = atomic_load_explicit(&a->seq, memory_order_relaxed);
	int i;

	w->seq = s / 2 + 1;
	w->sync = sync;
	w->sync_mono_ns = sync_mono;
	w->n_joints = hc_canopen_joint_count(a->co);
	for (i = 0; i < w->n_joints; i++) {
		w->joint_index[i] = hc_canopen_joint_index(a->co, i);
		hc_canopen_joint(a->co, i, &w->joint[i]);
	}
	hc_can_get_stats(a->can, &w->can);
	hc_canopen_bus(a->co, &w->bus);
	w->overruns = atomic_load_explicit(&a->overruns, memory_order_relaxed);
	w->pub_mono_ns = hc_clock_mono_ns();

	atomic_store_explicit(&a->seq, s + 1, memory_order_relaxed);
	atomic_thread_fence(memory_order_release);
	memcpy(&a->snap, w, sizeof(*w));
	atomic_store_explicit(&a->seq, s + 2, memory_order_release);
	{
		uint64_t one = 1;
		ssize_t n = write(a->efd, &one, sizeof(one)); /* EAGAIN at the limit: fine */
		(void)n;
	}
}

static void record_latency(struct hc_acq *a, int64_t lat)
{
	int64_t us = lat / 1000;

	if (lat < 0)
		us = 0;
	if (us >= HIST_BINS)
		bump(&a->over_range);
	else
		bump(&a->hist[us]);
	if ((uint64_t)lat > atomic_load_explicit(&a->max_ns, memory_order_relaxed) && lat > 0)
		atomic_store_explicit(&a->max_ns, (uint64_t)lat, memory_order_relaxed);
	bump(&a->cycles);
}

static void prefault_stack(void)
{
	volatile char buf[STACK_PREFAULT];
	size_t i;

	for (i = 0; i < sizeof(buf); i += 4096)
		buf[i] = 0;
}

static void *rt_main(void *arg)
{
	struct hc_acq *a = arg;
	int64_t period = a->cfg.period_ns;
	int64_t window = period * a->cfg.rx_window_pct / 100;
	int64_t next, sync_mono = 0;
	uint32_t sync = 0;

	prefault_stack();
	if (a->cfg.rt_hook)
		a->cfg.rt_hook(a->cfg.hook_ctx, 1);
	next = hc_clock_mono_ns() + period;
	while (!atomic_load_explicit(&a->stop, memory_order_relaxed)) {
		struct timespec t = hc_clock_ns_ts(next);
		struct hc_can_rx rx;
		struct can_frame f;
		int64_t wake, deadline;

		while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, NULL) == EINTR)
			;
		wake = hc_clock_mono_ns();
		record_latency(a, wake - next);
		sync++;
		sync_mono = wake;
		if (a->cfg.send_sync) {
			struct timespec rt;
			clock_gettime(CLOCK_REALTIME, &rt);
			hc_canopen_sync_sent(a->co, sync, wake, hc_clock_ts_ns(&rt));
			hc_co_sync_frame(&f);
			hc_can_send(a->can, &f);
		}
		deadline = next + window;
		for (;;) {
			struct pollfd pfd = {.fd = hc_can_fd(a->can), .events = POLLIN};
			int64_t left;

			while (hc_can_recv(a->can, &rx) == 1)
				hc_canopen_rx(a->co, &rx, hc_clock_mono_ns());
			if (a->cfg.send_sync && hc_canopen_all_fresh(a->co))
				break;
			left = deadline - hc_clock_mono_ns();
			if (left <= 0)
				break;
			t = hc_clock_ns_ts(left);
			ppoll(&pfd, pfd.fd >= 0 ? 1 : 0, &t, NULL);
		}
		while (hc_canopen_next_tx(a->co, &f))
			hc_can_send(a->can, &f);
		hc_can_flush(a->can);
		hc_canopen_tick(a->co, hc_clock_mono_ns());
		publish(a, sync, sync_mono);

		next += period;
		wake = hc_clock_mono_ns();
		if (next <= wake) {
			bump(&a->overruns);
			while (next <= wake)
				next += period;
		}
	}
	if (a->cfg.rt_hook)
		a->cfg.rt_hook(a->cfg.hook_ctx, 0);
	return NULL;
}

int hc_acq_start(struct hc_acq *a, struct hc_acq_rt *rt, struct hc_error *err)
{
	struct hc_acq_rt r = {0};
	pthread_attr_t attr;
	size_t at = 0;
	int rc;

	if (a->running)
		return hc_error_set(err, -EALREADY, "acquisition: already running");
	if (a->cfg.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) < 0)
		r.mlock = -errno;
	atomic_store(&a->stop, 0);
	/* a small stack: with mlockall the default 8 MiB would all be locked resident */
	pthread_attr_init(&attr);
	pthread_attr_setstacksize(&attr, ACQ_STACK);
	rc = pthread_create(&a->thread, &attr, rt_main, a);
	pthread_attr_destroy(&attr);
	if (rc)
		return hc_error_set(err, -rc, "acquisition: pthread_create: %s", strerror(rc));
	a->running = 1;
	pthread_setname_np(a->thread, "headcal-acq");
	if (a->cfg.rt_priority > 0) {
		struct sched_param sp = {.sched_priority = a->cfg.rt_priority};
		rc = pthread_setschedparam(a->thread, SCHED_FIFO, &sp);
		if (rc)
			r.sched = -rc;
	}
	if (a->cfg.cpu >= 0) {
		cpu_set_t set;
		CPU_ZERO(&set);
		if (a->cfg.cpu >= CPU_SETSIZE) {
			r.affinity = -EINVAL;
		} else {
			CPU_SET(a->cfg.cpu, &set);
			rc = pthread_setaffinity_np(a->thread, sizeof(set), &set);
			if (rc)
				r.affinity = -rc;
		}
	}
	if (r.sched)
		at += (size_t)snprintf(r.msg + at, sizeof(r.msg) - at,
				       "no real-time scheduling (SCHED_FIFO priority %d: %s; grant "
				       "CAP_SYS_NICE or an RLIMIT_RTPRIO of %d, e.g. "
				       "LimitRTPRIO=%d in the unit)",
				       a->cfg.rt_priority, strerror(-r.sched), a->cfg.rt_priority,
				       a->cfg.rt_priority);
	if (r.mlock && at < sizeof(r.msg))
		at += (size_t)snprintf(r.msg + at, sizeof(r.msg) - at,
				       "%smemory not locked (mlockall: %s; raise RLIMIT_MEMLOCK, "
				       "e.g. LimitMEMLOCK=infinity, or grant CAP_IPC_LOCK)",
				       at ? "; " : "", strerror(-r.mlock));
	if (r.affinity && at < sizeof(r.msg))
		at +=
		    (size_t)snprintf(r.msg + at, sizeof(r.msg) - at, "%snot pinned to CPU %d (%s)",
				     at ? "; " : "", a->cfg.cpu, strerror(-r.affinity));
	if (at && at < sizeof(r.msg))
		snprintf(r.msg + at, sizeof(r.msg) - at,
			 "; the acquisition thread runs anyway, with weaker timing");
	if (rt)
		*rt = r;
	return 0;
}

void hc_acq_stop(struct hc_acq *a)
{
	if (!a || !a->running)
		return;
	atomic_store(&a->stop, 1);
	pthread_join(a->thread, NULL);
	a->running = 0;
}

void hc_acq_destroy(struct hc_acq *a)
{
	if (!a)
		return;
	hc_acq_stop(a);
	if (a->efd >= 0)
		close(a->efd);
	free((void *)a->hist);
	free(a);
}

int hc_acq_snapshot(const struct hc_acq *a, struct hc_acq_snapshot *out)
{
	struct hc_acq *m = (struct hc_acq *)a;
	uint_fast64_t s1, s2;

	for (;;) {
		s1 = atomic_load_explicit(&m->seq, memory_order_acquire);
		if (s1 == 0)
			return -EAGAIN;
		if (s1 & 1) {
			sched_yield();
			continue;
		}
		memcpy(out, &m->snap, sizeof(*out));
		atomic_thread_fence(memory_order_acquire);
		s2 = atomic_load_explicit(&m->seq, memory_order_relaxed);
		if (s1 == s2)
			return 0;
	}
}

int hc_acq_eventfd(const struct hc_acq *a)
{
	return a->efd;
}

static double percentile(const struct hc_acq *a, uint64_t total, double p)
{
	uint64_t want = (uint64_t)(p * (double)total), sum = 0;
	int i;

	if (want >= total)
		want = total - 1;
	for (i = 0; i < HIST_BINS; i++) {
		sum += atomic_load_explicit(&a->hist[i], memory_order_relaxed);
		if (sum > want)
			return i + 0.5; /* bin centre, us */
	}
	return (double)atomic_load_explicit(&a->max_ns, memory_order_relaxed) / 1000.0;
}

void hc_acq_get_timing(const struct hc_acq *a, struct hc_acq_timing *out)
{
	uint64_t total = atomic_load_explicit(&a->cycles, memory_order_relaxed);

	memset(out, 0, sizeof(*out));
	out->cycles = total;
	out->overruns = atomic_load_explicit(&a->overruns, memory_order_relaxed);
	out->over_range = atomic_load_explicit(&a->over_range, memory_order_relaxed);
	out->max_us = (double)atomic_load_explicit(&a->max_ns, memory_order_relaxed) / 1000.0;
	if (!total)
		return;
	out->p50_us = percentile(a, total, 0.50);
	out->p99_us = percentile(a, total, 0.99);
	out->p999_us = percentile(a, total, 0.999);
}
