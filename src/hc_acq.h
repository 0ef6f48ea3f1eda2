/* The real-time acquisition thread: SYNC on absolute deadlines (clock_nanosleep TIMER_ABSTIME,
 * next += period), the TPDOs received with a deadline, and a consistent joint snapshot
 * published through a seqlock for any other thread to read. After hc_acq_start() the thread
 * makes no heap allocation, takes no lock, does not log and blocks only in clock_nanosleep and
 * poll with a deadline (tests/test_acq.c counts allocations on it).
 *
 * Real-time setup (SCHED_FIFO at rt_priority, mlockall, CPU affinity) is tried at start; what
 * the process lacks is reported once to the caller, which logs it; the thread runs anyway. */
#ifndef HC_ACQ_H
#define HC_ACQ_H

#include <stdint.h>

#include "hc_can.h"
#include "hc_canopen.h"
#include <headcal/hc_error.h>

#ifdef __cplusplus
extern "C" {
#endif

struct hc_acq_cfg {
	int64_t period_ns; /* SYNC period */
	int rx_window_pct; /* wait for TPDOs up to this share of the period (default 80) */
	int rt_priority;   /* SCHED_FIFO 1..99; 0: stay SCHED_OTHER */
	int cpu;	   /* pin to this CPU; -1: no affinity */
	int lock_memory;   /* mlockall(MCL_CURRENT|MCL_FUTURE) at start */
	int send_sync;	   /* 1: produce SYNC; 0: only receive (raw, free-running encoders) */
	/* Called on the thread when the real-time loop starts (entering 1) and ends (0): tests
	 * use it to count allocations made by the loop. May be NULL. */
	void (*rt_hook)(void *ctx, int entering);
	void *hook_ctx;
};

/* Fill cfg from the [can] config (period, priority, cpu, window). Any thread. */
void hc_acq_cfg_from_can(struct hc_acq_cfg *cfg, const struct hc_can_cfg *can);

/* What the real-time setup got. */
struct hc_acq_rt {
	int sched;    /* 0 ok (or not asked), else the negative errno of pthread_setschedparam */
	int mlock;    /* 0 ok (or not asked), else negative errno of mlockall */
	int affinity; /* 0 ok (or not asked), else negative errno of pthread_setaffinity_np */
	char msg[HC_ERROR_MSG_MAX]; /* empty when all is well; else one line naming what lacks */
};

struct hc_acq_snapshot {
	uint64_t seq;	      /* publication number, 1, 2, ... */
	uint32_t sync;	      /* counter of the latest SYNC */
	int64_t sync_mono_ns; /* when it went out (CLOCK_MONOTONIC) */
	int64_t pub_mono_ns;  /* when this snapshot was published */
	int n_joints;
	int joint_index[HC_CAN_MAX_ENCODERS]; /* robot joint index of each entry */
	struct hc_joint_state joint[HC_CAN_MAX_ENCODERS];
	struct hc_can_stats can;
	struct hc_canopen_bus bus;
	uint64_t overruns; /* cycles that started after their next deadline */
};

struct hc_acq_timing {
	uint64_t cycles;
	uint64_t overruns;
	/* wake-up latency (actual wake minus deadline), as cyclictest measures it, us */
	double p50_us, p99_us, p999_us, max_us;
	uint64_t over_range; /* samples beyond the histogram (counted in max only) */
};

struct hc_acq;

/* Preallocate everything for the loop. The thread owns can and co between start and stop.
 * NULL on error. Init only. */
struct hc_acq *hc_acq_create(const struct hc_acq_cfg *cfg, struct hc_can *can,
			     struct hc_canopen *co, struct hc_error *err);
/* Start the thread. 0, or negative errno when the thread could not start (err says why); rt
 * (may be NULL) says what real-time right was lacking. Init only. */
int hc_acq_start(struct hc_acq *acq, struct hc_acq_rt *rt, struct hc_error *err);
/* Stop the thread and wait for it (within one period). Any non-real-time thread. */
void hc_acq_stop(struct hc_acq *acq);
/* Accepts NULL; stops first. */
void hc_acq_destroy(struct hc_acq *acq);

/* Copy the latest snapshot: 0, or -EAGAIN before the first. Lock-free; any thread. */
int hc_acq_snapshot(const struct hc_acq *acq, struct hc_acq_snapshot *out);
/* An eventfd that becomes readable after each publication (read it to reset): a daemon's
 * poll loop waits on it. Any thread. */
int hc_acq_eventfd(const struct hc_acq *acq);
/* Timing statistics from the preallocated histogram. Any thread. */
void hc_acq_get_timing(const struct hc_acq *acq, struct hc_acq_timing *out);

#ifdef __cplusplus
}
#endif
#endif
