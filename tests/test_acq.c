/* The acquisition thread over a local bus against emulated CiA 406 encoders: exact positions
 * per SYNC, velocities, heartbeat loss within its timeout, no heap allocation on the thread
 * (malloc and friends are interposed in this binary and count calls made while the thread's
 * loop runs), and a clear report when real-time rights are missing. */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <linux/capability.h>

#include "hc_acq.h"
#include "hc_can.h"
#include "hc_canopen.h"
#include "hc_canopen_node.h"

#include "can_node_thread.h"
#include "hc_clock.h"

#define MS 1000000LL

/* ---- allocation counting ----
 * Normally malloc and friends are interposed here and forward to glibc's own entry points.
 * Under AddressSanitizer (which owns malloc) its allocator hooks count instead. */
static __thread volatile int counting; /* volatile: malloc is known not to read it */
static atomic_long counted;

static void count(void)
{
	if (counting)
		atomic_fetch_add(&counted, 1);
}

#if defined(__SANITIZE_ADDRESS__)
#define HC_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HC_ASAN 1
#endif
#endif

#ifdef HC_ASAN
/* from <sanitizer/allocator_interface.h>, which GCC's packages do not ship */
int __sanitizer_install_malloc_and_free_hooks(void (*m)(const volatile void *, size_t),
					      void (*f)(const volatile void *));

static void on_malloc(const volatile void *p, size_t n)
{
	(void)p;
	(void)n;
	count();
}

static void on_free(const volatile void *p)
{
	if (p)
		count();
}

__attribute__((constructor)) static void install_hooks(void)
{
	__sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}
#else
extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void __libc_free(void *);
extern void *__libc_memalign(size_t, size_t);

void *malloc(size_t n)
{
	count();
	return __libc_malloc(n);
}

void *calloc(size_t n, size_t m)
{
	count();
	return __libc_calloc(n, m);
}

void *realloc(void *p, size_t n)
{
	count();
	return __libc_realloc(p, n);
}

void free(void *p)
{
	if (p)
		count();
	__libc_free(p);
}

void *memalign(size_t a, size_t n)
{
	count();
	return __libc_memalign(a, n);
}

void *aligned_alloc(size_t a, size_t n)
{
	count();
	return __libc_memalign(a, n);
}

int posix_memalign(void **out, size_t a, size_t n)
{
	count();
	*out = __libc_memalign(a, n);
	return *out ? 0 : ENOMEM;
}
#endif

static atomic_int hook_enter, hook_leave;

static void rt_hook(void *ctx, int entering)
{
	(void)ctx;
	counting = entering;
	atomic_fetch_add(entering ? &hook_enter : &hook_leave, 1);
}

/* ---- the cell: q2 single-turn 4096 on node 2, q3 8192 x 16 turns direction -1 on node 3 */

static uint32_t q2_counts(uint32_t sync)
{
	return 1000 + 3 * sync;
}

static uint32_t q3_counts(uint32_t sync)
{
	return 50000 + 101 * sync;
}

struct cell {
	char *bus;
	struct hc_can *can;
	struct hc_canopen *co;
	struct hc_acq *acq;
	struct node_thread nt;
	uint32_t fault_at_sync;	    /* node 3 stops its heartbeat at this SYNC (0: never) */
	_Atomic int64_t fault_mono; /* when it did */
};

static void on_sync(void *ctx, struct hc_co_node *n, uint32_t sync)
{
	struct cell *c = ctx;

	if (hc_co_node_id(n) == 2)
		hc_co_node_set_position(n, q2_counts(sync));
	else
		hc_co_node_set_position(n, q3_counts(sync));
	if (hc_co_node_id(n) == 3 && c->fault_at_sync && sync == c->fault_at_sync) {
		hc_co_node_set_faults(n, HC_NODE_FAULT_NO_HEARTBEAT);
		atomic_store(&c->fault_mono, hc_clock_mono_ns());
	}
}

static struct hc_co_node *node(int id, uint32_t res, uint32_t range)
{
	struct hc_co_node_cfg nc = {
	    .node_id = id, .tpdo = 1, .resolution = res, .range = range, .heartbeat_ms = 20};
	struct hc_co_node *n = hc_co_node_create(&nc);

	ck_assert_ptr_nonnull(n);
	return n;
}

static void cell_start(struct cell *c, struct hc_acq_cfg *acfg, struct hc_acq_rt *rt)
{
	struct hc_can_cfg cc;
	struct hc_can_opts o = {.backend = HC_CAN_LOCAL};
	struct hc_error err = {0};
	struct can_filter f[32];
	int n;

	memset(&cc, 0, sizeof(cc));
	cc.present = 1;
	cc.backend = HC_CAN_LOCAL;
	cc.sync_period_ms = (double)acfg->period_ns / 1e6;
	cc.heartbeat_timeout_ms = 100;
	cc.sdo_timeout_ms = 2000;
	cc.nmt_start = 1;
	cc.n_encoders = 2;
	hc_encoder_canopen_defaults(&cc.enc[0], "q2", 2, 4096, 1);
	cc.enc[0].joint_index = 1;
	cc.enc[0].min = -140 * M_PI / 180;
	cc.enc[0].max = 140 * M_PI / 180;
	hc_encoder_canopen_defaults(&cc.enc[1], "q3", 3, 8192, 16);
	cc.enc[1].joint_index = 2;
	cc.enc[1].direction = -1;
	cc.enc[1].heartbeat_timeout_ms = 60;
	/* start-up writes the nodes' heartbeat (1017h): the 20 ms the nodes are made with */
	cc.enc[0].heartbeat_ms = cc.enc[1].heartbeat_ms = 20;

	c->bus = make_bus();
	c->co = hc_canopen_create(&cc, &err);
	ck_assert_msg(c->co != NULL, "%s", err.msg);
	n = hc_canopen_filters(c->co, f, 32);
	snprintf(o.name, sizeof(o.name), "%s", c->bus);
	c->can = hc_can_open(&o, f, n, &err);
	ck_assert_msg(c->can != NULL, "%s", err.msg);
	c->nt.node[0] = node(2, 4096, 4096);
	c->nt.node[1] = node(3, 8192, 8192 * 16);
	c->nt.n = 2;
	c->nt.on_sync = on_sync;
	c->nt.ctx = c;
	node_thread_start(&c->nt, c->bus);
	ck_assert_msg(hc_canopen_startup(c->co, c->can, &err) == 0, "%s", err.msg);
	c->acq = hc_acq_create(acfg, c->can, c->co, &err);
	ck_assert_msg(c->acq != NULL, "%s", err.msg);
	ck_assert_msg(hc_acq_start(c->acq, rt, &err) == 0, "%s", err.msg);
}

static void cell_stop(struct cell *c)
{
	hc_acq_stop(c->acq);
	ck_assert_int_eq(node_thread_stop(&c->nt), 0);
	hc_acq_destroy(c->acq);
	hc_can_close(c->can);
	hc_canopen_destroy(c->co);
	remove_bus(c->bus);
}

/* Wait for the next publication (the eventfd), up to timeout_ms. */
static int next_snapshot(struct cell *c, struct hc_acq_snapshot *s, int timeout_ms)
{
	struct pollfd p = {.fd = hc_acq_eventfd(c->acq), .events = POLLIN};
	uint64_t v;

	if (poll(&p, 1, timeout_ms) != 1)
		return -ETIMEDOUT;
	if (read(p.fd, &v, sizeof(v)) != sizeof(v))
		return -EIO;
	return hc_acq_snapshot(c->acq, s);
}

static struct hc_acq_cfg acq_cfg(void)
{
	struct hc_acq_cfg a = {.period_ns = 5 * MS,
			       .rx_window_pct = 80,
			       .rt_priority = 0,
			       .cpu = -1,
			       .lock_memory = 0,
			       .send_sync = 1,
			       .rt_hook = rt_hook};
	return a;
}

START_TEST(counting_works)
{
	void *volatile p; /* volatile: the compiler may not elide the pair */

	atomic_store(&counted, 0);
	counting = 1;
	p = malloc(32);
	free(p);
	counting = 0;
	ck_assert_int_eq(atomic_load(&counted), 2);
}
END_TEST

START_TEST(exact_positions_no_allocation)
{
	struct cell c = {0};
	struct hc_acq_cfg a = acq_cfg();
	struct hc_acq_rt rt;
	struct hc_acq_snapshot s, prev = {0};
	struct hc_acq_timing tm;
	int exact = 0, snaps = 0, nvel = 0;
	uint64_t last_seq = 0;
	int64_t deadline;

	atomic_store(&counted, 0);
	cell_start(&c, &a, &rt);
	ck_assert_str_eq(rt.msg, ""); /* nothing asked, nothing lacking */
	deadline = hc_clock_mono_ns() + 60000 * MS;
	while (exact < 150 && hc_clock_mono_ns() < deadline) {
		int i;
		if (next_snapshot(&c, &s, 5000) < 0)
			continue;
		snaps++;
		ck_assert_uint_gt(s.seq, last_seq);
		last_seq = s.seq;
		ck_assert_int_eq(s.n_joints, 2);
		ck_assert_int_eq(s.joint_index[0], 1);
		for (i = 0; i < 2; i++) {
			const struct hc_joint_state *j = &s.joint[i], *pj = &prev.joint[i];
			uint32_t want;
			double pos;
			if (!(j->flags & HC_JS_FRESH) || j->sync != s.sync)
				continue;
			/* the node set its position for this SYNC: decoded exactly */
			want = i == 0 ? q2_counts(j->sync) : q3_counts(j->sync);
			pos = i == 0 ? want / 4096.0 * 2 * M_PI : -(want / 8192.0) * 2 * M_PI;
			ck_assert_msg(j->raw == want, "joint %d sync %u raw %lld want %u", i,
				      j->sync, (long long)j->raw, want);
			ck_assert_double_eq_tol(j->pos, pos, 1e-12);
			ck_assert_int_eq(j->nmt_state, HC_NMT_OPERATIONAL);
			/* valid while the heartbeat holds (a loaded host may stall the node) */
			ck_assert_int_eq(!!(j->flags & HC_JS_VALID),
					 !!(j->flags & HC_JS_HEARTBEAT));
			if (i == 0)
				exact++;
			/* velocity: the position step over the time between the two SYNCs */
			if (prev.seq && (pj->flags & HC_JS_FRESH) && pj->sync == prev.sync &&
			    j->sync == pj->sync + 1) {
				double dt = (double)(s.sync_mono_ns - prev.sync_mono_ns) * 1e-9;
				ck_assert_double_eq_tol(j->vel, (j->pos - pj->pos) / dt,
							1e-9 * fabs(j->vel) + 1e-12);
				nvel++;
			}
		}
		prev = s;
	}
	hc_acq_get_timing(c.acq, &tm);
	cell_stop(&c);
	ck_assert_int_ge(exact, 150);
	ck_assert_int_ge(nvel, 50);
	ck_assert_int_eq(atomic_load(&hook_enter), 1);
	ck_assert_int_eq(atomic_load(&hook_leave), 1);
	ck_assert_msg(atomic_load(&counted) == 0, "%ld heap calls on the real-time thread",
		      atomic_load(&counted));
	ck_assert_uint_ge(tm.cycles, (uint64_t)snaps);
	ck_assert(tm.p50_us <= tm.p99_us && tm.p99_us <= tm.p999_us && tm.p999_us <= tm.max_us + 1);
}
END_TEST

START_TEST(heartbeat_loss_within_timeout)
{
	struct cell c = {.fault_at_sync = 40};
	struct hc_acq_cfg a = acq_cfg();
	struct hc_acq_snapshot s;
	int64_t deadline, detected = 0, fault;
	int seen_ok = 0;

	cell_start(&c, &a, NULL);
	deadline = hc_clock_mono_ns() + 60000 * MS;
	while (!detected && hc_clock_mono_ns() < deadline) {
		if (next_snapshot(&c, &s, 5000) < 0)
			continue;
		if (s.joint[1].flags & HC_JS_HEARTBEAT) {
			seen_ok = 1;
			continue;
		}
		if (seen_ok && atomic_load(&c.fault_mono))
			detected = s.pub_mono_ns;
	}
	fault = atomic_load(&c.fault_mono);
	ck_assert_int_eq(s.joint[1].hb_losses, 1);
	ck_assert(!(s.joint[1].flags & HC_JS_VALID));
	ck_assert(s.joint[0].flags & HC_JS_HEARTBEAT); /* the other node is fine */
	cell_stop(&c);
	ck_assert_msg(detected, "heartbeat loss never detected");
	/* the last heartbeat came at most one heartbeat period (20 ms) before the fault; the
	 * master flags it 60 ms after that, seen at the next publication (5 ms). The fault's time
	 * and the node's heartbeat timer are read on different threads: 2 ms of slack below (a
	 * loaded package build saw 39.9 ms) */
	ck_assert_msg(detected - fault >= (60 - 20 - 2) * MS &&
			  detected - fault <= (60 + 5 + 50) * MS,
		      "detected %.1f ms after the fault", (detected - fault) / 1e6);
}
END_TEST

static void drop_rt_rights(void)
{
	struct __user_cap_header_struct h = {.version = _LINUX_CAPABILITY_VERSION_3};
	struct __user_cap_data_struct d[2];
	struct rlimit zero = {0, 0}, small = {65536, 65536};

	ck_assert_int_eq(syscall(SYS_capget, &h, d), 0);
	d[0].effective &= ~((1u << CAP_SYS_NICE) | (1u << CAP_IPC_LOCK));
	d[0].permitted &= ~((1u << CAP_SYS_NICE) | (1u << CAP_IPC_LOCK));
	d[0].inheritable &= ~((1u << CAP_SYS_NICE) | (1u << CAP_IPC_LOCK));
	ck_assert_int_eq(syscall(SYS_capset, &h, d), 0);
	ck_assert_int_eq(setrlimit(RLIMIT_RTPRIO, &zero), 0);
	ck_assert_int_eq(setrlimit(RLIMIT_MEMLOCK, &small), 0);
}

START_TEST(missing_rt_rights_reported_and_runs)
{
	struct cell c = {0};
	struct hc_acq_cfg a = acq_cfg();
	struct hc_acq_rt rt;
	struct hc_acq_snapshot s;
	int got = 0;
	int64_t deadline;

	drop_rt_rights(); /* this test runs in its own process (CK_FORK) */
	a.rt_priority = 50;
	a.lock_memory = 1;
	cell_start(&c, &a, &rt);
	ck_assert_int_eq(rt.sched, -EPERM);
	ck_assert_msg(strstr(rt.msg, "no real-time scheduling (SCHED_FIFO priority 50: "
				     "Operation not permitted") &&
			  strstr(rt.msg, "runs anyway"),
		      "%s", rt.msg);
#ifndef HC_ASAN /* AddressSanitizer turns mlockall into a no-op that succeeds */
	ck_assert_int_ne(rt.mlock, 0);
	ck_assert_msg(strstr(rt.msg, "memory not locked (mlockall: "), "%s", rt.msg);
#endif
	deadline = hc_clock_mono_ns() + 60000 * MS;
	while (got < 10 && hc_clock_mono_ns() < deadline)
		if (next_snapshot(&c, &s, 5000) == 0 && (s.joint[0].flags & HC_JS_FRESH))
			got++;
	cell_stop(&c);
	ck_assert_int_ge(got, 10);
}
END_TEST

static Suite *suite(void)
{
	Suite *s = suite_create("acq");
	TCase *t = tcase_create("thread");

	tcase_add_test(t, counting_works);
	tcase_add_test(t, exact_positions_no_allocation);
	tcase_add_test(t, heartbeat_loss_within_timeout);
	tcase_add_test(t, missing_rt_rights_reported_and_runs);
	tcase_set_timeout(t, 120);
	suite_add_tcase(s, t);
	return s;
}

int main(void)
{
	return harness_run_suite(suite());
}
