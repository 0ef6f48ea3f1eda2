/* The operator's client when headcald goes away under it: `headcal start --wait` follows a
 * calibration of the simulated cell, headcald is killed (SIGKILL) while the robot moves and
 * started again on the same state, as systemd's Restart= does; the client must notice within
 * a few seconds, say that the daemon went away and restarted and what became of the
 * calibration, and exit 75 (headcal(1)), and so must `headcal watch` following the same
 * calibration over LCM; nothing is stored, and the new instance's first calibration retracts
 * the probes before it moves. Then `headcal verify` killed the same way
 * with no restart: exit 75, "no headcald listens", nothing stored. The harness makes its own
 * network namespace, like tests/e2e. */
#include <check.h>
#include "../harness_suite.h"
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <json-c/json.h>

#include <headcal/hc_config.h>
#include "hc_sim_session.h"
#include "hc_store.h"

#include "../harness.h"

/* The cell's motion sped up as in test_sigkill.c: a calibration takes a few seconds. */
static const struct hc_cfg_override fast[] = {
    {"sim", "speed_deg_s", "3600"},    {"sim", "accel_deg_s2", "100000"},
    {"sim", "speed_mm_s", "2000"},     {"sim", "accel_mm_s2", "100000"},
    {"sim", "settle_tau_s", "0.01"},   {"cycle", "settle_time_s", "0.05"},
    {"cycle", "repeats", "2"},	       {"can", "heartbeat_timeout_ms", "5000"},
    {"can", "sdo_timeout_ms", "3000"},
};
#define NFAST ((int)(sizeof(fast) / sizeof(fast[0])))

/* The exit status headcal(1) gives a client whose daemon went away (src/cli/hc_cli.h). */
#define EXIT_DAEMON_GONE 75

/* How long the client may take to notice, counted from the kill: its wait for a new
 * instance (5 s) and a margin for two shared cores.
 * That 5 s (RESTART_WAIT_MS, src/cli/cli_control.c) stays a constant of the client: it is
 * what an operator waits under systemd (RestartSec=2 s, then the start-up to the socket),
 * and no test-only knob changes it. The test gives the new instance more room than systemd
 * does instead: it starts it at once after the kill (no RestartSec), and the client's 5 s
 * run from the moment it notices, which is after the kill; the new instance listens before
 * its CAN start-up, well inside that. The test prints when the new instance was ready (an
 * upper bound of when it listened), and says so when the client missed it. */
#define NOTICE_S 10.0

/* Start `headcal CMD [--wait] --config CONF` in the background, its output in dir/NAME.log. */
static void client_start(struct harness_proc *c, struct hc_session *s, const char *name,
			 const char *cmd)
{
	char exe[512], conf[512];
	char *argv[] = {exe, (char *)cmd, "--config", conf, NULL, NULL, NULL};
	int fd;

	/* watch: the calibration that runs next, with a generous bound of its own */
	if (!strcmp(cmd, "watch")) {
		argv[4] = "--timeout";
		argv[5] = "60";
	}

	if (!strcmp(cmd, "start"))
		argv[4] = "--wait";
	snprintf(exe, sizeof(exe), "%s", harness_bin("headcal"));
	snprintf(conf, sizeof(conf), "%s", hc_session_path(s, "config"));
	harness_open(c, hc_session_path(s, "dir"), name, 0);
	fd = open(c->log, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
	ck_assert_msg(fd >= 0, "%s: %s", c->log, strerror(errno));
	close(fd);
	harness_start(c, argv, NULL);
}

/* Wait until the client's output holds what (its progress lines): 1; 0 when it exited
 * first or timeout_s passed. */
static int wait_output(struct harness_proc *c, const char *what, double timeout_s)
{
	double t0 = harness_now_s();

	while (harness_now_s() - t0 < timeout_s) {
		struct timespec ts = {0, 20 * 1000000L};
		char *log = harness_slurp(c->log, NULL);
		int found = strstr(log, what) != NULL;
		free(log);
		if (found)
			return 1;
		if (harness_reap(c))
			return 0;
		nanosleep(&ts, NULL);
	}
	return 0;
}

/* The state directory's results: every one a whole result (hc_store_read_file), the count of
 * those that are not in *bad and of the store's temporary files in *tmp. */
static int results(struct hc_session *s, int *bad, int *tmp)
{
	DIR *d = opendir(hc_session_path(s, "state"));
	struct dirent *e;
	int n = 0;

	*bad = *tmp = 0;
	ck_assert_ptr_nonnull(d);
	while ((e = readdir(d))) {
		size_t len = strlen(e->d_name);
		struct hc_error err = {0};
		json_object *o;

		if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
			continue;
		if (e->d_name[0] == '.') {
			(*tmp)++;
			continue;
		}
		if (len < 6 || strcmp(e->d_name + len - 5, ".json"))
			continue;
		o = hc_store_read_file(dirfd(d), e->d_name, &err);
		if (!o) {
			fprintf(stderr, "client_restart: %s: %s\n", e->d_name, err.msg);
			(*bad)++;
			continue;
		}
		json_object_put(o);
		n++;
	}
	closedir(d);
	return n;
}

/* Kill the daemon once the client, and the watcher w too when there is one, report the robot
 * moving: a watcher that has not seen a busy status yet when the daemon goes cannot tell a
 * restart from a daemon that never started a cycle (under load its first status can come
 * after the client's). The time of the kill. */
static double kill_daemon_mid_cycle(struct hc_session *s, struct harness_proc *c,
				    struct harness_proc *w)
{
	pid_t pid = hc_session_pid(s, 1);

	ck_assert_int_gt(pid, 0);
	ck_assert_msg(wait_output(c, "moving", 120), "the client never reported the robot moving");
	ck_assert_msg(!w || wait_output(w, "moving", 30), "headcal watch never saw the robot move");
	ck_assert_msg(!harness_reap(c), "the calibration ended before the kill");
	ck_assert_int_eq(kill(pid, SIGKILL), 0);
	return harness_now_s();
}

/* The client's exit, within NOTICE_S of the kill: its output (free it). */
static char *client_exit(struct harness_proc *c, double t_kill, const char *what)
{
	double took;
	char *out;
	int st;

	/* before the fix the client is still waiting here (or exits 1): a bounded wait */
	ck_assert_msg(harness_wait_exit(c, 30), "%s: the client still waits 30 s after the kill",
		      what);
	took = harness_now_s() - t_kill;
	st = c->proc.status;
	out = harness_slurp(c->log, NULL);
	fprintf(stderr, "client_restart: %s: the client exited %.1f s after the kill, status %d\n",
		what, took, WIFEXITED(st) ? WEXITSTATUS(st) : -1);
	ck_assert_msg(WIFEXITED(st) && WEXITSTATUS(st) == EXIT_DAEMON_GONE,
		      "%s: exit status %d, want %d\n%s", what, WIFEXITED(st) ? WEXITSTATUS(st) : -1,
		      EXIT_DAEMON_GONE, out);
	ck_assert_msg(took < NOTICE_S, "%s: the client took %.1f s to notice\n%s", what, took, out);
	return out;
}

START_TEST(client_of_a_killed_daemon)
{
	char work[256], want[128], *out, *p;
	struct hc_session *s = harness_session("headcal-client-restart", fast, NFAST, NULL, 0,
					       600000, work, sizeof(work));
	struct harness_proc c = {0}, v = {0}, w = {0};
	struct hc_error err = {0};
	pid_t old = hc_session_pid(s, 1);
	int bad, tmp, rc;
	double t_kill, t_ready;

	/* headcal start --wait and headcal watch; the daemon killed while the robot moves, then
	 * started again */
	client_start(&w, s, "watch", "watch");
	client_start(&c, s, "start1", "start");
	t_kill = kill_daemon_mid_cycle(s, &c, &w);
	ck_assert_msg(hc_session_restart_daemon(s, &err) == 0, "restart: %s", err.msg);
	/* the client waits RESTART_WAIT_MS (5 s) for a new instance from the moment it notices;
	 * the new one listens before its CAN start-up, and it is ready by now: an upper bound of
	 * the time it took, which the client's 5 s must cover */
	t_ready = harness_now_s() - t_kill;
	fprintf(stderr, "client_restart: the new instance was ready %.1f s after the kill\n",
		t_ready);
	out = client_exit(&c, t_kill, "start --wait, restarted");
	fprintf(stderr, "%s", out);
	snprintf(want, sizeof(want),
		 "headcald (pid %d) went away (killed, crashed or stopped) during the "
		 "calibration",
		 (int)old);
	ck_assert_msg(strstr(out, want), "no '%s' in\n%s", want, out);
	snprintf(want, sizeof(want), "headcald restarted (pid %d now)", (int)hc_session_pid(s, 1));
	ck_assert_msg(strstr(out, want),
		      "no '%s' (the new instance was ready %.1f s after the kill) in\n%s", want,
		      t_ready, out);
	ck_assert_msg(strstr(out, "the calibration did not finish: nothing of it is stored "
				  "half-way"),
		      "%s", out);
	ck_assert_msg(strstr(out, "the next start retracts every probe"), "%s", out);
	free(out);
	harness_close(&c);
	out = client_exit(&w, t_kill, "watch, restarted");
	fprintf(stderr, "%s", out);
	ck_assert_msg(strstr(out, "headcald restarted during the calibration"), "%s", out);
	free(out);
	harness_close(&w);
	/* nothing stored, whole or half; the new instance removed any temporary file */
	ck_assert_int_eq(results(s, &bad, &tmp), 0);
	ck_assert_int_eq(bad, 0);
	ck_assert_int_eq(tmp, 0);

	/* the new instance's first calibration retracts the probes before the robot moves */
	client_start(&c, s, "start2", "start");
	ck_assert_msg(harness_wait_exit(&c, 120), "the second calibration did not end");
	out = harness_slurp(c.log, NULL);
	rc = c.proc.status;
	ck_assert_msg(WIFEXITED(rc) && WEXITSTATUS(rc) == 0, "second calibration:\n%s", out);
	p = strstr(out, "retracting");
	ck_assert_msg(p && strstr(out, "moving") && p < strstr(out, "moving"),
		      "no retraction before the first move:\n%s", out);
	free(out);
	harness_close(&c);
	ck_assert_int_eq(results(s, &bad, &tmp), 1);

	/* headcal verify, the daemon killed while the robot moves and not started again */
	client_start(&v, s, "verify", "verify");
	t_kill = kill_daemon_mid_cycle(s, &v, NULL);
	out = client_exit(&v, t_kill, "verify, not restarted");
	fprintf(stderr, "%s", out);
	ck_assert_msg(strstr(out, "went away (killed, crashed or stopped) during the check"), "%s",
		      out);
	ck_assert_msg(strstr(out, "no headcald listens on"), "%s", out);
	ck_assert_msg(strstr(out, "the check did not finish"), "%s", out);
	ck_assert_msg(strstr(out, "headcal verify"), "%s", out);
	free(out);
	harness_close(&v);
	ck_assert_int_eq(results(s, &bad, &tmp), 1);
	ck_assert_int_eq(bad, 0);

	hc_session_stop(s);
	harness_remove_dir(work);
}
END_TEST

int main(void)
{
	struct hc_error err = {0};
	Suite *su = suite_create("client_restart");
	TCase *tc = tcase_create("client_restart");

	if (hc_sim_private_net(&err) < 0) {
		fprintf(stderr, "client_restart: %s\n", err.msg);
		return EXIT_FAILURE;
	}
	tcase_set_timeout(tc, 280);
	tcase_add_test(tc, client_of_a_killed_daemon);
	suite_add_tcase(su, tc);
	return harness_run_suite(su);
}
