/* End to end: headcald against headcal sim, each a real process that tells its readiness
 * over its own notify socket (READY=1), in the network namespace ctest makes. The daemon must
 * recover the sim's true head offset within 3 of its own predicted sigmas, in both motion
 * modes and both measuring modes; results survive a restart; SIGTERM mid-cycle ends in a safe
 * abort and STOPPING=1. Processes are stopped by PID. */
#include <check.h>
#include "../harness_suite.h"
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <json-c/json.h>
#include <lcm/lcm.h>
#include <lcmtypes/headcal_cycle_status_t.h>
#include <lcmtypes/headcal_move_request_t.h>
#include <lcmtypes/headcal_move_status_t.h>

#include <headcal/hc_daemon_cfg.h>
#include <headcal/hc_kin.h>
#include "hc_store.h"

#include "../harness.h"

struct cell {
	char dir[128];
	char dconf[256], sconf[256], truth[256], state[256];
	struct harness_proc sim, daemon;
};

/* Write text to path with every "from" replaced by "to" (pairs, NULL-terminated). */
static void write_edited(const char *path, const char *text, const char *const *subst)
{
	char *cur = strdup(text);
	FILE *f;
	int i;

	for (i = 0; subst[i]; i += 2) {
		char *at = strstr(cur, subst[i]), *next;
		ck_assert_msg(at != NULL, "'%s' not in the example", subst[i]);
		next = malloc(strlen(cur) + strlen(subst[i + 1]) + 1);
		memcpy(next, cur, (size_t)(at - cur));
		strcpy(next + (at - cur), subst[i + 1]);
		strcat(next, at + strlen(subst[i]));
		free(cur);
		cur = next;
	}
	f = fopen(path, "w");
	ck_assert_ptr_nonnull(f);
	fputs(cur, f);
	fclose(f);
	free(cur);
}

/* The example cell (examples/cell.conf: the daemon's sections and the sim's) in a private
 * directory, in the motion and measuring modes asked. */
static void make_cell_named(struct cell *c, const char *motion, const char *mode, const char *robot,
			    int port)
{
	char src[512], bus[256], state_line[400], bus_line[300], truth_line[300];
	char motion_line[64], mode_line[64], name_line[64], port_x[32], port_y[32];
	char *text;

	snprintf(c->dir, sizeof(c->dir), "/tmp/hc-e2e-XXXXXX");
	ck_assert_ptr_nonnull(mkdtemp(c->dir));
	snprintf(bus, sizeof(bus), "%s/bus", c->dir);
	ck_assert_int_eq(mkdir(bus, 0700), 0);
	snprintf(c->state, sizeof(c->state), "%s/state", c->dir);
	snprintf(c->dconf, sizeof(c->dconf), "%s/cell.conf", c->dir);
	snprintf(c->sconf, sizeof(c->sconf), "%s", c->dconf);
	snprintf(c->truth, sizeof(c->truth), "%s/truth.json", c->dir);
	snprintf(src, sizeof(src), "%s/examples/cell.conf", getenv("HEADCAL_SOURCE_DIR"));
	text = harness_slurp(src, NULL);
	snprintf(bus_line, sizeof(bus_line), "bus = %s", bus);
	/* a shared 2-core test host can stall any process for a second or two: the production
	 * limits (500 ms stall, 200 ms encoder grace) would turn that into a fault here */
	snprintf(state_line, sizeof(state_line),
		 "state_dir = %s\nstall_ms = 5000\nencoder_grace_ms = 3000", c->state);
	snprintf(truth_line, sizeof(truth_line), "truth_file = %s", c->truth);
	snprintf(motion_line, sizeof(motion_line), "[motion]\nmode = %s", motion);
	snprintf(mode_line, sizeof(mode_line), "[cycle]\nmode = %s", mode);
	snprintf(name_line, sizeof(name_line), "name = %s", robot);
	snprintf(port_x, sizeof(port_x), "port = %d", port);
	snprintf(port_y, sizeof(port_y), "port = %d", port + 1);
	{
		const char *const subst[] = {
		    "bus = /tmp/headcal-cell/can", bus_line, "state_dir = /tmp/headcal-cell/state",
		    state_line, "truth_file = /tmp/headcal-cell/truth.json", truth_line,
		    "[motion]\nmode = lcm", motion_line, "[cycle]\nmode = hold", mode_line,
		    "name = cell1", name_line, "port = 15020", port_x, "port = 15021", port_y,
		    /* q3's node as encoders ship: the daemon configures it */
		    "[sim joint q3]\n",
		    "[sim joint q3]\nencoder_heartbeat_ms = 0\n"
		    "encoder_tpdo_type = 254\nencoder_event_timer_ms = 100\n",
		    NULL};
		write_edited(c->dconf, text, subst);
	}
	free(text);
	/* its own link key, and a control socket for the test's group: the CLI finds both in
	 * the config */
	harness_trust(c->dconf, c->dir, NULL, 0);
}

static void make_cell(struct cell *c, const char *motion, const char *mode)
{
	make_cell_named(c, motion, mode, "cell1", 15020);
}

static void start_sim(struct cell *c)
{
	char exe[512];
	char *argv[] = {exe, "sim", "--config", c->sconf, "--truth", c->truth, NULL};

	snprintf(exe, sizeof(exe), "%s", harness_bin("headcal"));
	if (!c->sim.notify_path[0])
		harness_open(&c->sim, c->dir, "sim", 1);
	harness_start(&c->sim, argv, NULL);
	ck_assert_msg(harness_wait_ready(&c->sim, 30), "the sim did not get ready; see %s",
		      c->sim.log);
}

static void start_daemon(struct cell *c)
{
	char exe[512];
	char *argv[] = {exe, "--config", c->dconf, NULL};
	const char *const env[] = {"WATCHDOG_USEC=400000", NULL}; /* as systemd gives WatchdogSec */

	snprintf(exe, sizeof(exe), "%s", harness_bin("headcald"));
	if (!c->daemon.notify_path[0])
		harness_open(&c->daemon, c->dir, "headcald", 1);
	harness_start(&c->daemon, argv, env);
	ck_assert_msg(harness_wait_ready(&c->daemon, 60), "headcald did not get ready; see %s",
		      c->daemon.log);
}

static int run_cli(struct cell *c, double timeout_s, const char *a1, const char *a2, const char *a3,
		   const char *a4)
{
	char exe[512], log[300];
	char *argv[] = {exe,	    (char *)a1, "--config", c->dconf,
			(char *)a2, (char *)a3, (char *)a4, NULL};

	snprintf(exe, sizeof(exe), "%s", harness_bin("headcal"));
	snprintf(log, sizeof(log), "%s/cli.log", c->dir);
	return harness_run(argv, log, timeout_s);
}

static void cleanup(struct cell *c)
{
	if (c->daemon.proc.pid > 0)
		harness_stop(&c->daemon, 20);
	if (c->sim.proc.pid > 0)
		harness_stop(&c->sim, 10);
	harness_close(&c->daemon);
	harness_close(&c->sim);
	harness_remove_dir(c->dir);
}

static double jnum(struct json_object *o, const char *a, const char *b)
{
	struct json_object *v;

	ck_assert_msg(json_object_object_get_ex(o, a, &v), "no %s", a);
	if (b)
		ck_assert_msg(json_object_object_get_ex(v, b, &v), "no %s.%s", a, b);
	return json_object_get_double(v);
}

/* The stored result against the sim's truth: t within 3 predicted sigmas. */
static void check_result(struct cell *c, int expect_results)
{
	struct hc_store_entry e[8];
	struct hc_error err;
	struct hc_store *s;
	struct json_object *r, *t;
	double tx, ty, sx, sy, txt, tyt;

	hc_error_clear(&err);
	s = hc_store_open(c->state, &err);
	ck_assert_msg(s != NULL, "%s", err.msg);
	ck_assert_int_eq(hc_store_list(s, e, 8, NULL, NULL, &err), expect_results);
	r = hc_store_load(s, "latest", &err);
	ck_assert_msg(r != NULL, "%s", err.msg);
	t = json_object_from_file(c->truth);
	ck_assert_ptr_nonnull(t);
	tx = jnum(r, "offset", "tx_m");
	ty = jnum(r, "offset", "ty_m");
	sx = jnum(r, "offset", "tx_sigma_m");
	sy = jnum(r, "offset", "ty_sigma_m");
	{
		struct json_object *h;
		ck_assert(json_object_object_get_ex(t, "head_offset_m", &h));
		txt = json_object_get_double(json_object_array_get_idx(h, 0));
		tyt = json_object_get_double(json_object_array_get_idx(h, 1));
	}
	{
		/* the result names the encoders it was measured with (1018h) */
		struct json_object *a, *e, *v;
		ck_assert(json_object_object_get_ex(r, "encoders", &a));
		ck_assert_int_ge(json_object_array_length(a), 3);
		e = json_object_array_get_idx(a, 0);
		ck_assert(json_object_object_get_ex(e, "serial", &v));
		ck_assert_msg(!strncmp(json_object_get_string(v), "0x4843", 6), "serial %s",
			      json_object_get_string(v));
		ck_assert(json_object_object_get_ex(e, "device_type", &v));
		ck_assert_str_eq(json_object_get_string(v) + 6, "0196");
	}
	fprintf(stderr, "tx %.7f (true %.7f, sigma %.2g), ty %.7f (true %.7f, sigma %.2g)\n", tx,
		txt, sx, ty, tyt, sy);
	ck_assert_msg(sx > 0 && sx < 20e-6 && sy > 0 && sy < 20e-6, "sigmas %g %g", sx, sy);
	ck_assert_msg(fabs(tx - txt) <= 3 * sx, "tx %.7f m, true %.7f m, 3 sigma %.3g m", tx, txt,
		      3 * sx);
	ck_assert_msg(fabs(ty - tyt) <= 3 * sy, "ty %.7f m, true %.7f m, 3 sigma %.3g m", ty, tyt,
		      3 * sy);
	json_object_put(r);
	json_object_put(t);
	hc_store_close(s);
}

static void lcm_calibration(const char *mode)
{
	struct cell c;

	memset(&c, 0, sizeof(c));
	make_cell(&c, "lcm", mode);
	start_sim(&c);
	start_daemon(&c);
	ck_assert_int_eq(run_cli(&c, 240, "start", "--wait", NULL, NULL), 0);
	check_result(&c, 1);
	/* the watchdog was fed while the loop and the acquisition thread ran */
	ck_assert_int_gt(atomic_load(&c.daemon.watchdog), 5);
	/* a restart keeps the result, and the next calibration works */
	ck_assert_int_eq(harness_stop(&c.daemon, 20), 0);
	start_daemon(&c);
	ck_assert_int_eq(run_cli(&c, 10, "show", "latest", NULL, NULL), 0);
	ck_assert_int_eq(run_cli(&c, 240, "start", "--wait", "--axes", "x"), 0);
	{
		struct hc_store_entry e[4];
		struct hc_store *s = hc_store_open(c.state, NULL);
		ck_assert_int_eq(hc_store_list(s, e, 4, NULL, NULL, NULL), 2);
		hc_store_close(s);
	}
	cleanup(&c);
}

START_TEST(lcm_hold)
{
	lcm_calibration("hold");
}
END_TEST

START_TEST(lcm_reapproach)
{
	lcm_calibration("reapproach");
}
END_TEST

/* The operator: jog the sim's robot to the targets the daemon publishes, then confirm. The
 * jogs go to the sim's controller signed, with the nonce it announces (docs/security.md). */
struct operator
{
	lcm_t *lcm;
	char ch_req[96];
	struct harness_link link;
	int waiting;
	double target[8];
	int n;
	char robot[64];
};

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const headcal_cycle_status_t *m,
		      void *user)
{
	struct operator* o = user;
	int j;

	(void)rb;
	(void)ch;
	if (m->message &&
	    (!strncmp(m->message, "accepted:", 9) || !strncmp(m->message, "rejected:", 9)))
		return;
	o->waiting = m->state == HEADCAL_CYCLE_STATUS_T_STATE_WAIT_CONFIRM && m->num_joints > 0;
	if (!o->waiting)
		return;
	for (j = 0; j < m->num_joints && j < 8; j++)
		o->target[j] = m->target[j];
	o->n = m->num_joints;
}

/* The controller's statuses: its nonce (announcements and the answers to the jogs). */
static void on_move_status(const lcm_recv_buf_t *rb, const char *ch, const headcal_move_status_t *m,
			   void *user)
{
	struct operator* o = user;

	(void)rb;
	(void)ch;
	if (!strcmp(m->robot, o->robot))
		harness_link_heard(&o->link, m, o->link.seq);
}

/* 1 sent; 0 when the controller has not announced its nonce yet. */
static int jog(struct operator* o)
{
	char *names[8] = {"q1", "q2", "q3", "q4", "", "", "", ""};
	headcal_move_request_t m = {
	    .robot = o->robot, .num_joints = o->n, .joint_name = names, .target = o->target};

	if (!harness_link_sign(&o->link, &m))
		return 0;
	headcal_move_request_t_publish(o->lcm, o->ch_req, &m);
	return 1;
}

START_TEST(manual_hold)
{
	struct cell c;
	struct operator o;
	headcal_cycle_status_t_subscription_t *sub;
	headcal_move_status_t_subscription_t *sub_move;
	double t0;
	int confirms = 0, done = 0;
	double jogged[8] = {0};
	struct harness_proc watch;
	char exe[512];

	memset(&c, 0, sizeof(c));
	memset(&o, 0, sizeof(o));
	make_cell(&c, "manual", "hold");
	start_sim(&c);
	start_daemon(&c);
	o.lcm = lcm_create(NULL);
	ck_assert_ptr_nonnull(o.lcm);
	snprintf(o.robot, sizeof(o.robot), "cell1");
	hc_channel(o.ch_req, sizeof(o.ch_req), "cell1", "MOVE_REQUEST");
	{
		char ch[96];
		hc_channel(ch, sizeof(ch), "cell1", "STATUS");
		sub = headcal_cycle_status_t_subscribe(o.lcm, ch, on_status, &o);
		hc_channel(ch, sizeof(ch), "cell1", "MOVE_STATUS");
		sub_move = headcal_move_status_t_subscribe(o.lcm, ch, on_move_status, &o);
	}
	{
		char key[300];
		snprintf(key, sizeof(key), "%s/link.key", c.dir);
		harness_link_open(&o.link, key, "cell1");
	}
	ck_assert_int_eq(run_cli(&c, 10, "confirm", NULL, NULL, NULL), 1); /* nothing pending */
	ck_assert_int_eq(run_cli(&c, 10, "start", NULL, NULL, NULL), 0);
	{
		char *argv[] = {exe, "watch", "--config", c.dconf, NULL};
		snprintf(exe, sizeof(exe), "%s", harness_bin("headcal"));
		harness_open(&watch, c.dir, "watch", 0);
		harness_start(&watch, argv, NULL);
	}
	t0 = harness_now_s();
	while (!done && harness_now_s() - t0 < 240) {
		int st;
		lcm_handle_timeout(o.lcm, 100);
		/* jog to the latest target; once there, confirm (a refusal, the robot still on
		 * its way or overshooting, is answered by trying again) */
		if (o.waiting && memcmp(jogged, o.target, sizeof(jogged))) {
			if (jog(&o))
				memcpy(jogged, o.target, sizeof(jogged));
		} else if (o.waiting && run_cli(&c, 10, "confirm", NULL, NULL, NULL) == 0) {
			confirms++;
			o.waiting = 0;
		}
		if (harness_reap(&watch)) {
			st = watch.proc.status;
			ck_assert_msg(WIFEXITED(st) && WEXITSTATUS(st) == 0,
				      "the calibration failed; see %s", c.daemon.log);
			done = 1;
		}
	}
	ck_assert(done);
	/* per axis: approach, station, 5 turns, depart */
	ck_assert_int_eq(confirms, 16);
	check_result(&c, 1);
	headcal_cycle_status_t_unsubscribe(o.lcm, sub);
	headcal_move_status_t_unsubscribe(o.lcm, sub_move);
	lcm_destroy(o.lcm);
	cleanup(&c);
}
END_TEST

static void on_state(const lcm_recv_buf_t *rb, const char *ch, const headcal_cycle_status_t *m,
		     void *user)
{
	int *state = user;

	(void)rb;
	(void)ch;
	if (!m->message ||
	    (strncmp(m->message, "accepted:", 9) && strncmp(m->message, "rejected:", 9)))
		*state = m->state;
}

START_TEST(sigterm_mid_cycle)
{
	struct cell c;
	lcm_t *l;
	headcal_cycle_status_t_subscription_t *sub;
	char ch[96];
	int state = -1;
	double t0;

	memset(&c, 0, sizeof(c));
	make_cell(&c, "lcm", "hold");
	start_sim(&c);
	start_daemon(&c);
	l = lcm_create(NULL);
	ck_assert_ptr_nonnull(l);
	hc_channel(ch, sizeof(ch), "cell1", "STATUS");
	sub = headcal_cycle_status_t_subscribe(l, ch, on_state, &state);
	/* SIGHUP when idle reloads */
	kill(c.daemon.proc.pid, SIGHUP);
	ck_assert_int_eq(run_cli(&c, 10, "status", NULL, NULL, NULL), 0);
	ck_assert_int_eq(run_cli(&c, 10, "start", NULL, NULL, NULL), 0);
	/* mid-cycle it is refused with a log line */
	kill(c.daemon.proc.pid, SIGHUP);
	/* a second start while running is refused */
	ck_assert_int_eq(run_cli(&c, 10, "start", NULL, NULL, NULL), 1);
	ck_assert_int_eq(run_cli(&c, 10, "status", NULL, NULL, NULL), 0);
	/* stop it with the probe out: a safe abort (probe back), STOPPING=1, exit 0 */
	t0 = harness_now_s();
	while (state != HEADCAL_CYCLE_STATUS_T_STATE_READING && harness_now_s() - t0 < 60)
		lcm_handle_timeout(l, 100);
	ck_assert_int_eq(state, HEADCAL_CYCLE_STATUS_T_STATE_READING);
	kill(c.daemon.proc.pid, SIGTERM);
	{
		int st;
		ck_assert_msg(harness_wait_stopping(&c.daemon, 30), "no STOPPING=1; see %s",
			      c.daemon.log);
		ck_assert(harness_wait_exit(&c.daemon, 240));
		st = c.daemon.proc.status;
		ck_assert(WIFEXITED(st) && WEXITSTATUS(st) == 0);
	}
	headcal_cycle_status_t_unsubscribe(l, sub);
	lcm_destroy(l);
	{
		char *log = harness_slurp(c.daemon.log, NULL);
		ck_assert_msg(strstr(log, "aborting the calibration safely") != NULL, "%s", log);
		ck_assert_msg(strstr(log, "calibration stopped (aborted)") != NULL, "%s", log);
		ck_assert_msg(strstr(log, "probe retraction") == NULL, "%s", log);
		ck_assert_msg(strstr(log, "SIGHUP: configuration reloaded") != NULL, "%s", log);
		ck_assert_msg(strstr(log, "SIGHUP: a calibration is running") != NULL, "%s", log);
		free(log);
	}
	/* nothing was stored; the daemon starts clean and calibrates */
	start_daemon(&c);
	ck_assert_int_eq(run_cli(&c, 10, "abort", NULL, NULL, NULL), 1); /* nothing runs */
	ck_assert_int_eq(run_cli(&c, 240, "start", "--wait", NULL, NULL), 0);
	check_result(&c, 1);
	cleanup(&c);
}
END_TEST

/* Two cells (two robot names) on one LCM network calibrate at the same time: each daemon
 * takes only its own robot's commands, move status and sensors. */
START_TEST(two_cells)
{
	struct cell a, b;
	char exe[512];
	struct harness_proc pa, pb;
	int sa, sb;

	memset(&a, 0, sizeof(a));
	memset(&b, 0, sizeof(b));
	make_cell_named(&a, "lcm", "hold", "cell1", 15020);
	make_cell_named(&b, "lcm", "hold", "cell2", 15030);
	start_sim(&a);
	start_sim(&b);
	start_daemon(&a);
	start_daemon(&b);
	snprintf(exe, sizeof(exe), "%s", harness_bin("headcal"));
	harness_open(&pa, a.dir, "cli", 0);
	harness_open(&pb, b.dir, "cli", 0);
	{
		char *argv_a[] = {exe, "start", "--config", a.dconf, "--wait", NULL};
		char *argv_b[] = {exe, "start", "--config", b.dconf, "--wait", NULL};
		harness_start(&pa, argv_a, NULL);
		harness_start(&pb, argv_b, NULL);
	}
	ck_assert(harness_wait_exit(&pa, 300));
	ck_assert(harness_wait_exit(&pb, 300));
	sa = pa.proc.status;
	sb = pb.proc.status;
	ck_assert_msg(WIFEXITED(sa) && WEXITSTATUS(sa) == 0, "cell1 failed; see %s", a.daemon.log);
	ck_assert_msg(WIFEXITED(sb) && WEXITSTATUS(sb) == 0, "cell2 failed; see %s", b.daemon.log);
	check_result(&a, 1);
	check_result(&b, 1);
	{
		/* each daemon made its own moves only: 2 x 8 move requests ("move N (seq S):",
		 * the cycle's move number and the one on the wire) */
		char *log = harness_slurp(a.daemon.log, NULL);
		ck_assert_ptr_nonnull(strstr(log, "move 16 (seq "));
		ck_assert_ptr_null(strstr(log, "move 17 (seq "));
		free(log);
	}
	cleanup(&a);
	cleanup(&b);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("daemon_e2e");
	TCase *tc = tcase_create("e2e");

	tcase_set_timeout(tc, 300);
	if (getenv("HEADCAL_E2E_ONLY")) { /* one test, by name, for debugging */
		const char *only = getenv("HEADCAL_E2E_ONLY");
		if (!strcmp(only, "two_cells"))
			tcase_add_test(tc, two_cells);
		if (!strcmp(only, "sigterm_mid_cycle"))
			tcase_add_test(tc, sigterm_mid_cycle);
	} else {
		tcase_add_test(tc, lcm_hold);
		tcase_add_test(tc, lcm_reapproach);
		tcase_add_test(tc, manual_hold);
		tcase_add_test(tc, sigterm_mid_cycle);
		tcase_add_test(tc, two_cells);
	}
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
