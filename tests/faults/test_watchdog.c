/* The watchdog when the acquisition thread stalls. headcald runs against headcal sim,
 * each a real process telling its readiness on its own notify socket; the daemon gets
 * WATCHDOG_USEC and WATCHDOG_PID as systemd gives them with WatchdogSec=, and the test reads
 * its notify socket as systemd would. WATCHDOG=1 must come regularly; then, with a
 * calibration running, the test stops the acquisition thread, and only that thread, with
 * ptrace (PTRACE_SEIZE + PTRACE_INTERRUPT on its thread id: the thread is really not scheduled,
 * as when it is starved or stuck, while the main loop runs on). Within [daemon] stall_ms the
 * daemon must log the stall, stop sending WATCHDOG=1 and fault the calibration
 * (FAULT_ENCODER, "the acquisition thread stalled" on LCM). When the thread runs again
 * (PTRACE_DETACH) the daemon must log that, WATCHDOG=1 must come again and the daemon must
 * accept a new calibration (aborted at once). Before that, a connect flood on the control
 * socket for longer than WatchdogSec=, with a name service that takes 50 ms a lookup
 * (tests/faults/slow_nss.c, preloaded), must not keep the loop from feeding the watchdog.
 * Processes are stopped by PID; the work directory goes unless HEADCAL_KEEP is set. */
#include <check.h>
#include "../harness_suite.h"
#include <dirent.h>
#include <errno.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ptrace.h>
#include <sys/stat.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <lcm/lcm.h>
#include <lcmtypes/headcal_cycle_status_t.h>

#include <headcal/hc_config.h>
#include <headcal/hc_daemon_cfg.h>
#include "hc_control.h"
#include "hc_sim_session.h"

#include "../harness.h"

#define WATCHDOG_USEC 1000000 /* WatchdogSec=1: the daemon feeds every 0.5 s */
#define STALL_MS      2000    /* [daemon] stall_ms here */
#define STALL_S	      (STALL_MS / 1000.0)
#define HOLD_S	      (STALL_S + 3.0) /* how long the thread is kept stopped */
#define MAX_FEEDS     4096

static struct harness_proc sim, dmn;
static char dir[64], control[300];

/* the times the daemon's WATCHDOG=1 came in (monotonic s), written by the reader only */
static double feeds[MAX_FEEDS];
static atomic_int n_feeds;

/* The daemon's notify datagrams, on the harness's reader thread. */
static void on_daemon_notify(struct harness_proc *p, const char *buf, void *user)
{
	int n = atomic_load(&n_feeds);

	(void)p;
	(void)user;
	if (strstr(buf, "WATCHDOG=1") && n < MAX_FEEDS) {
		feeds[n] = harness_now_s();
		atomic_store(&n_feeds, n + 1);
	}
}

static int log_has(const char *path, const char *what)
{
	FILE *f = fopen(path, "r");
	char line[1024];
	int found = 0;

	if (!f)
		return 0;
	while (!found && fgets(line, sizeof(line), f))
		found = strstr(line, what) != NULL;
	fclose(f);
	return found;
}

/* WATCHDOG=1 in [t0, t1): their number, and the longest gap between t0, them and t1. */
static int feeds_in(double t0, double t1, double *max_gap)
{
	int i, n = atomic_load(&n_feeds), count = 0;
	double last = t0;

	*max_gap = 0;
	for (i = 0; i < n; i++) {
		if (feeds[i] < t0 || feeds[i] >= t1)
			continue;
		if (feeds[i] - last > *max_gap)
			*max_gap = feeds[i] - last;
		last = feeds[i];
		count++;
	}
	if (t1 - last > *max_gap)
		*max_gap = t1 - last;
	return count;
}

static double first_feed_after(double t)
{
	int i, n = atomic_load(&n_feeds);

	for (i = 0; i < n; i++)
		if (feeds[i] >= t)
			return feeds[i];
	return -1;
}

/* ---- the thread stopped from outside ---- */

/* The thread id of the daemon's acquisition thread (named headcal-acq), or 0. */
static pid_t acq_tid(pid_t pid)
{
	char path[320], comm[64];
	struct dirent *e;
	pid_t tid = 0;
	DIR *d;

	snprintf(path, sizeof(path), "/proc/%ld/task", (long)pid);
	d = opendir(path);
	if (!d)
		return 0;
	while (!tid && (e = readdir(d))) {
		FILE *f;

		if (e->d_name[0] == '.')
			continue;
		snprintf(path, sizeof(path), "/proc/%ld/task/%s/comm", (long)pid, e->d_name);
		f = fopen(path, "r");
		if (!f)
			continue;
		if (fgets(comm, sizeof(comm), f) && !strcmp(comm, "headcal-acq\n"))
			tid = (pid_t)atol(e->d_name);
		fclose(f);
	}
	closedir(d);
	return tid;
}

/* Stop that one thread: seized, then interrupted into a ptrace stop; the other threads of
 * the process run on. */
static void stall_thread(pid_t tid)
{
	int st;

	ck_assert_msg(ptrace(PTRACE_SEIZE, tid, NULL, NULL) == 0,
		      "PTRACE_SEIZE of thread %ld: %s (the test stops the acquisition thread "
		      "with ptrace: it needs CAP_SYS_PTRACE or ptrace_scope 0 for its own child)",
		      (long)tid, strerror(errno));
	ck_assert_msg(ptrace(PTRACE_INTERRUPT, tid, NULL, NULL) == 0, "PTRACE_INTERRUPT: %s",
		      strerror(errno));
	for (;;) {
		ck_assert_msg(waitpid(tid, &st, __WALL) == tid, "waitpid(thread %ld): %s",
			      (long)tid, strerror(errno));
		ck_assert_msg(WIFSTOPPED(st), "thread %ld did not stop (status 0x%x)", (long)tid,
			      st);
		if (st >> 16 == PTRACE_EVENT_STOP)
			return;
		/* a signal on its way to the thread: deliver it, then stop it again */
		ck_assert_int_eq(ptrace(PTRACE_CONT, tid, NULL, (void *)(long)WSTOPSIG(st)), 0);
		ck_assert_int_eq(ptrace(PTRACE_INTERRUPT, tid, NULL, NULL), 0);
	}
}

static void release_thread(pid_t tid)
{
	ck_assert_msg(ptrace(PTRACE_DETACH, tid, NULL, NULL) == 0, "PTRACE_DETACH: %s",
		      strerror(errno));
}

/* ---- a connect flood on the control socket ---- */

#define FLOOD_S	      3.0  /* longer than WatchdogSec here */
#define SLOW_NSS_MS   "50" /* each user-name lookup (tests/faults/slow_nss.c) */
#define FLOOD_WORKERS 4

struct flood {
	pid_t pid[FLOOD_WORKERS];
	int pipe[2];
};

/* Processes that connect to path and close, in a loop, for FLOOD_S (as any operator can). */
static void flood_start(struct flood *f, const char *path)
{
	int k;

	ck_assert_int_eq(pipe(f->pipe), 0);
	for (k = 0; k < FLOOD_WORKERS; k++) {
		f->pid[k] = fork();
		ck_assert_int_ge(f->pid[k], 0);
		if (f->pid[k] == 0) {
			double end = harness_now_s() + FLOOD_S;
			long n = 0;
			while (harness_now_s() < end) {
				int fd = hc_control_connect(path);
				if (fd >= 0) {
					n++;
					close(fd);
				}
			}
			if (write(f->pipe[1], &n, sizeof(n)) != sizeof(n))
				_exit(1);
			_exit(0);
		}
	}
	close(f->pipe[1]);
}

/* The connections the workers made. */
static long flood_wait(struct flood *f)
{
	long total = 0, n;
	int k, st;

	for (k = 0; k < FLOOD_WORKERS; k++)
		ck_assert_int_eq(waitpid(f->pid[k], &st, 0), f->pid[k]);
	while (read(f->pipe[0], &n, sizeof(n)) == sizeof(n))
		total += n;
	close(f->pipe[0]);
	return total;
}

/* ---- LCM ---- */

struct watch {
	const char *robot;
	int64_t request_id;
	int accepted, busy, idle_after_busy;
	int fault;
	double fault_t;
	char fault_msg[256];
};

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const headcal_cycle_status_t *m,
		      void *user)
{
	struct watch *w = user;
	const char *msg = m->message ? m->message : "";

	(void)rb;
	(void)ch;
	if (strcmp(m->robot, w->robot) || m->request_id != w->request_id)
		return;
	if (!strncmp(msg, "rejected:", 9)) {
		snprintf(w->fault_msg, sizeof(w->fault_msg), "%s", msg);
		w->fault = -1;
		return;
	}
	if (!strncmp(msg, "accepted:", 9)) {
		w->accepted = 1;
		return;
	}
	if (m->state != HEADCAL_CYCLE_STATUS_T_STATE_IDLE) {
		w->busy = 1;
		if (m->state != HEADCAL_CYCLE_STATUS_T_STATE_FAULT)
			return;
	} else if (!w->busy) {
		return;
	} else {
		w->idle_after_busy = 1;
	}
	if (m->fault != HEADCAL_CYCLE_STATUS_T_FAULT_NONE && !w->fault) {
		w->fault = m->fault;
		w->fault_t = harness_now_s();
		snprintf(w->fault_msg, sizeof(w->fault_msg), "%s", msg);
	}
}

/* Handle LCM for t seconds, or until done(w) says so; 1 when it did. */
static int pump(lcm_t *lcm, double t, struct watch *w, int (*done)(const struct watch *))
{
	double end = harness_now_s() + t;

	while (harness_now_s() < end) {
		if (done && done(w))
			return 1;
		lcm_handle_timeout(lcm, 50);
	}
	return done ? done(w) : 1;
}

static int running(const struct watch *w)
{
	return w->accepted && w->busy;
}

static int ended(const struct watch *w)
{
	return w->fault != 0 && w->idle_after_busy;
}

/* A start on the control socket, then its cycle followed on LCM (under the daemon's request
 * id, from the answer) until it runs. */
static void start_cycle(lcm_t *lcm, struct watch *w)
{
	const struct hc_control_request q = {.command = HC_CONTROL_START};
	char msg[256];

	ck_assert_msg(harness_control(control, &q, msg, sizeof(msg), &w->request_id) == 1,
		      "the start was rejected: %s", msg);
	w->accepted = 1;
	ck_assert_msg(pump(lcm, 30, w, running), "no calibration running 30 s after START; see %s",
		      dmn.log);
}

START_TEST(watchdog_stops_while_acq_stalls)
{
	char src[512], conf[160], state[160], truth[160], bus[160], exe[512], d_exe[512];
	char url[320], ch_status[128], stall_ms[16];
	const char *srcdir = getenv("HEADCAL_SOURCE_DIR");
	struct hc_config *cfg = calloc(1, sizeof(*cfg));
	struct hc_error err = {0};
	struct watch w = {0}, w2 = {0};
	double t_ready, t_stall, t_rel, gap, t_resumed, t;
	int n, rc;
	pid_t tid;
	lcm_t *lcm;
	headcal_cycle_status_t_subscription_t *sub1, *sub2;

	snprintf(dir, sizeof(dir), "/tmp/headcal-wd-XXXXXX");
	ck_assert_ptr_nonnull(mkdtemp(dir));
	snprintf(src, sizeof(src), "%s/examples/cell.conf", srcdir ? srcdir : HEADCAL_SOURCE_DIR);
	snprintf(conf, sizeof(conf), "%s/cell.conf", dir);
	snprintf(state, sizeof(state), "%s/state", dir);
	snprintf(truth, sizeof(truth), "%s/truth.json", dir);
	snprintf(bus, sizeof(bus), "%s/can", dir);
	snprintf(stall_ms, sizeof(stall_ms), "%d", STALL_MS);
	{
		/* the stall limit a little above the production 500 ms so that a loaded 2-core
		 * test host does not trip it before the test stops the thread */
		const struct hc_cfg_override ov[] = {
		    {"can", "bus", bus},
		    {"daemon", "state_dir", state},
		    {"daemon", "stall_ms", stall_ms},
		    {"sim", "truth_file", truth},
		};
		ck_assert_msg(hc_cfg_rewrite(src, conf, ov, 4, &err) == 0, "%s", err.msg);
	}
	harness_trust(conf, dir, control, sizeof(control));
	ck_assert_msg(hc_config_load(conf, cfg, &err) == 0, "%s", err.msg);
	hc_daemon_lcm_url(&cfg->daemon, url, sizeof(url));
	hc_channel(ch_status, sizeof(ch_status), cfg->robot.name, "STATUS");
	lcm = lcm_create(url);
	ck_assert_msg(lcm != NULL, "cannot join LCM at %s", url);
	w.robot = w2.robot = cfg->robot.name;
	w.request_id = w2.request_id = -1; /* until the daemon names them */
	sub1 = headcal_cycle_status_t_subscribe(lcm, ch_status, on_status, &w);
	sub2 = headcal_cycle_status_t_subscribe(lcm, ch_status, on_status, &w2);

	harness_open(&sim, dir, "sim", 1);
	harness_open(&dmn, dir, "headcald", 1);
	dmn.on_notify = on_daemon_notify;
	snprintf(exe, sizeof(exe), "%s", harness_bin("headcal"));
	snprintf(d_exe, sizeof(d_exe), "%s", harness_bin("headcald"));
	{
		char *argv[] = {exe, "sim", "--config", conf, NULL};
		const char *const env[] = {"WATCHDOG_USEC", "WATCHDOG_PID", NULL};
		harness_start(&sim, argv, env);
		ck_assert_msg(harness_wait_ready(&sim, 60), "the sim did not get ready; see %s",
			      sim.log);
	}
	{
		/* as systemd sets them for a unit with WatchdogSec= */
		char *argv[] = {d_exe, "--config", conf, NULL};
		char usec[40], preload[600], asan[1024];
		const char *slow = getenv("HEADCAL_SLOW_NSS"), *ao = getenv("ASAN_OPTIONS");
		/* user names from a slow name service (50 ms a lookup, as a loaded LDAP): the
		 * connect flood below makes the daemon ask for them. A sanitized headcald wants
		 * its ASan runtime first among the libraries: the preloaded module, built without
		 * it, comes first, which ASan allows once told (scripts/sanitize) */
		const char *const env[] = {usec, preload, "HEADCAL_SLOW_NSS_MS=" SLOW_NSS_MS, asan,
					   NULL};
		snprintf(asan, sizeof(asan), "ASAN_OPTIONS=%s%sverify_asan_link_order=0",
			 ao ? ao : "", ao && *ao ? ":" : "");
		ck_assert_msg(slow != NULL,
			      "HEADCAL_SLOW_NSS: the slow_nss module (ctest sets it)");
		snprintf(usec, sizeof(usec), "WATCHDOG_USEC=%d", WATCHDOG_USEC);
		snprintf(preload, sizeof(preload), "LD_PRELOAD=%s", slow);
		harness_start(&dmn, argv, env);
		ck_assert_msg(harness_wait_ready(&dmn, 60), "headcald did not get ready; see %s",
			      dmn.log);
	}
	t_ready = harness_now_s();

	/* fed regularly while the acquisition thread runs: every 0.5 s, within WatchdogSec */
	pump(lcm, 3.5, NULL, NULL);
	n = feeds_in(t_ready + 0.5, t_ready + 3.5, &gap);
	fprintf(stderr, "watchdog: %d WATCHDOG=1 in 3 s while running, longest gap %.3f s\n", n,
		gap);
	ck_assert_msg(n >= 4, "only %d WATCHDOG=1 in 3 s (WATCHDOG_USEC=%d: one every 0.5 s)", n,
		      WATCHDOG_USEC);
	ck_assert_msg(gap < WATCHDOG_USEC / 1e6,
		      "a %.3f s gap between WATCHDOG=1: systemd would "
		      "have killed the daemon",
		      gap);

	/* a connect flood on the control socket for longer than WatchdogSec: the loop still
	 * gets its turns (a bounded number of accepts each), the watchdog is fed */
	{
		struct flood f;
		double t0 = harness_now_s();
		long conns;
		flood_start(&f, control);
		pump(lcm, FLOOD_S, NULL, NULL);
		conns = flood_wait(&f);
		n = feeds_in(t0, t0 + FLOOD_S, &gap);
		fprintf(stderr,
			"watchdog: %ld connects in %.1f s on the control socket; %d WATCHDOG=1 "
			"meanwhile, longest gap %.3f s\n",
			conns, FLOOD_S, n, gap);
		ck_assert_msg(gap < WATCHDOG_USEC / 1e6,
			      "a %.3f s gap between WATCHDOG=1 during a connect flood: systemd "
			      "would have killed the daemon",
			      gap);
		ck_assert_msg(conns >= 100, "the flood made only %ld connections", conns);
		ck_assert_msg(dmn.proc.pid > 0 && kill(dmn.proc.pid, 0) == 0,
			      "headcald is gone after the flood; see %s", dmn.log);
	}

	/* a calibration runs; then its acquisition thread stops */
	start_cycle(lcm, &w);
	tid = acq_tid(dmn.proc.pid);
	ck_assert_msg(tid > 0, "no thread named headcal-acq in headcald (PID %ld)",
		      (long)dmn.proc.pid);
	ck_assert_msg(!log_has(dmn.log, "the acquisition thread has published nothing"),
		      "a stall was logged before the test stopped the thread; see %s", dmn.log);
	stall_thread(tid);
	t_stall = harness_now_s();
	pump(lcm, HOLD_S, &w, NULL);
	t_rel = harness_now_s();
	release_thread(tid);

	/* the daemon noticed within stall_ms (plus a tick), said so, faulted the calibration */
	ck_assert_msg(w.fault > 0,
		      "no fault on LCM after the acquisition thread stopped for "
		      "%.1f s (stall_ms %d); see %s",
		      t_rel - t_stall, STALL_MS, dmn.log);
	fprintf(stderr, "watchdog: fault %d \"%s\" %.3f s after the thread stopped\n", w.fault,
		w.fault_msg, w.fault_t - t_stall);
	ck_assert_int_eq(w.fault, HEADCAL_CYCLE_STATUS_T_FAULT_ENCODER);
	ck_assert_msg(strstr(w.fault_msg, "acquisition thread stalled"), "fault message: %s",
		      w.fault_msg);
	ck_assert_msg(w.fault_t - t_stall >= STALL_S - 0.1 && w.fault_t - t_stall < STALL_S + 1.5,
		      "faulted %.3f s after the thread stopped, stall_ms %d", w.fault_t - t_stall,
		      STALL_MS);
	ck_assert_msg(log_has(dmn.log, "the acquisition thread has published nothing for"),
		      "the stall is not in %s", dmn.log);
	/* fed until the stall was noticed, then not at all while the thread stayed stopped */
	n = feeds_in(t_stall, t_stall + STALL_S - 0.1, &gap);
	fprintf(stderr, "watchdog: %d WATCHDOG=1 in the first %.1f s of the stall\n", n,
		STALL_S - 0.1);
	ck_assert_msg(n >= 1, "no WATCHDOG=1 in the %.1f s before the stall could be noticed",
		      STALL_S - 0.1);
	n = feeds_in(t_stall + STALL_S + 0.3, t_rel, &gap);
	fprintf(stderr, "watchdog: %d WATCHDOG=1 from %.1f s into the stall to its end at %.1f s\n",
		n, STALL_S + 0.3, t_rel - t_stall);
	ck_assert_msg(n == 0, "%d WATCHDOG=1 while the acquisition thread was stopped", n);

	/* the thread runs again: fed again, and the daemon calibrates again */
	pump(lcm, 3, NULL, NULL);
	t_resumed = first_feed_after(t_rel);
	ck_assert_msg(t_resumed > 0, "no WATCHDOG=1 in the 3 s after the thread ran again");
	fprintf(stderr, "watchdog: fed again %.3f s after the thread ran again\n",
		t_resumed - t_rel);
	ck_assert_msg(t_resumed - t_rel < 1.5, "fed again only %.3f s after the thread ran again",
		      t_resumed - t_rel);
	ck_assert_msg(log_has(dmn.log, "the acquisition thread publishes again after"),
		      "the end of the stall is not in %s", dmn.log);
	t = harness_now_s();
	n = feeds_in(t - 2.5, t, &gap);
	ck_assert_msg(n >= 3 && gap < WATCHDOG_USEC / 1e6,
		      "after the stall: %d WATCHDOG=1 in 2.5 s, longest gap %.3f s", n, gap);
	start_cycle(lcm, &w2);
	{
		const struct hc_control_request q = {.command = HC_CONTROL_ABORT};
		char msg[256];
		ck_assert_msg(harness_control(control, &q, msg, sizeof(msg), NULL) == 1,
			      "the abort was rejected: %s", msg);
	}
	ck_assert_msg(pump(lcm, 30, &w2, ended), "the second calibration did not end on ABORT");
	ck_assert_int_eq(w2.fault, HEADCAL_CYCLE_STATUS_T_FAULT_ABORTED);

	rc = harness_stop(&dmn, 30);
	ck_assert_msg(rc == 0, "headcald exited %d on SIGTERM; see %s", rc, dmn.log);
	ck_assert(atomic_load(&dmn.stopping));
	harness_stop(&sim, 10);
	/* the generated stubs' subscriptions are freed only by their unsubscribe */
	headcal_cycle_status_t_unsubscribe(lcm, sub1);
	headcal_cycle_status_t_unsubscribe(lcm, sub2);
	lcm_destroy(lcm);
	free(cfg);
	harness_close(&sim);
	harness_close(&dmn);
	harness_remove_dir(dir);
}
END_TEST

int main(void)
{
	struct hc_error err = {0};
	Suite *su = suite_create("watchdog");
	TCase *tc = tcase_create("watchdog");

	if (hc_sim_private_net(&err) < 0) {
		fprintf(stderr, "watchdog: %s\n", err.msg);
		return EXIT_FAILURE;
	}
	tcase_set_timeout(tc, 240);
	tcase_add_test(tc, watchdog_stops_while_acq_stalls);
	suite_add_tcase(su, tc);
	return harness_run_suite(su);
}
