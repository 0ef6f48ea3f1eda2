/* The daemon's own modules: [daemon]/[lcm] config, LCM URL and channel names, the logger's
 * levels and rate limit, and the LCM publisher ring (through LCM's in-process memq://). */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <fcntl.h>
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <headcal/hc_daemon_cfg.h>
#include "hc_lcmpub.h"
#include "hc_log.h"
#include <lcmtypes/headcal_move_request_t.h>
#include <lcmtypes/headcal_move_status_t.h>
#include <lcmtypes/headcal_result_t.h>

static int parse(const char *text, struct hc_daemon_cfg *cfg, struct hc_error *err)
{
	struct hc_ini *ini;
	int rc;

	hc_error_clear(err);
	ini = hc_ini_parse("d.conf", text, strlen(text), err);
	ck_assert_ptr_nonnull(ini);
	rc = hc_daemon_cfg_parse(ini, cfg, err);
	if (rc == 0)
		rc = hc_ini_check_all_used(ini, err);
	hc_ini_destroy(ini);
	return rc;
}

START_TEST(config)
{
	struct hc_daemon_cfg cfg;
	struct hc_error err;
	char url[320];

	ck_assert_int_eq(parse("", &cfg, &err), 0);
	ck_assert_str_eq(cfg.state_dir, "/var/lib/headcal");
	ck_assert_int_eq(cfg.log_level, 6);
	ck_assert_double_eq(cfg.joints_hz, 50);
	ck_assert_double_eq(cfg.status_hz, 10);
	ck_assert(!cfg.lcm_ttl_given);
	unsetenv("LCM_DEFAULT_URL");
	hc_daemon_lcm_url(&cfg, url, sizeof(url));
	ck_assert_str_eq(url, "udpm://239.255.76.67:7667");
	setenv("LCM_DEFAULT_URL", "udpm://239.255.76.1:7000", 1);
	hc_daemon_lcm_url(&cfg, url, sizeof(url));
	ck_assert_str_eq(url, "udpm://239.255.76.1:7000");

	ck_assert_int_eq(
	    parse("[daemon]\nstate_dir = /srv/hc\nlog_level = debug\n"
		  "[lcm]\nurl = udpm://239.255.76.67:7667?recv_buf_size=1000000\nttl = 1\n",
		  &cfg, &err),
	    0);
	ck_assert_int_eq(cfg.log_level, 7);
	hc_daemon_lcm_url(&cfg, url, sizeof(url));
	ck_assert_str_eq(url, "udpm://239.255.76.67:7667?recv_buf_size=1000000&ttl=1");
	ck_assert_int_eq(parse("[lcm]\nttl = 0\n", &cfg, &err), 0);
	hc_daemon_lcm_url(&cfg, url, sizeof(url));
	ck_assert_str_eq(url, "udpm://239.255.76.1:7000?ttl=0");

	ck_assert_int_lt(parse("[daemon]\nstate_dir = var/lib\n", &cfg, &err), 0);
	ck_assert_str_eq(err.msg, "d.conf:2: [daemon] state_dir must be an absolute path");
	ck_assert_int_lt(parse("[lcm]\nttl = 300\n", &cfg, &err), 0);
	ck_assert_str_eq(err.msg, "d.conf:2: [lcm] ttl = 300 is out of range [0, 255]");
	ck_assert_int_lt(parse("[daemon]\n\njoints_hz = fast\n", &cfg, &err), 0);
	ck_assert_str_eq(err.msg, "d.conf:3: [daemon] joints_hz: 'fast' is not a finite number");
	ck_assert_int_lt(parse("[lcm]\nchannel = X\n", &cfg, &err), 0);
	ck_assert_str_eq(err.msg, "d.conf:2: [lcm] unknown key 'channel'");
}
END_TEST

START_TEST(channels)
{
	char ch[96];

	hc_channel(ch, sizeof(ch), "scara1", "STATUS");
	ck_assert_str_eq(ch, "HEADCAL_SCARA1_STATUS");
	hc_channel(ch, sizeof(ch), "cell-2_b", "MOVE_REQUEST");
	ck_assert_str_eq(ch, "HEADCAL_CELL_2_B_MOVE_REQUEST");
}
END_TEST

/* Run fn with stderr going to a file; return what it wrote. */
static char *capture(void (*fn)(void))
{
	char path[] = "/tmp/test_log.XXXXXX", *buf;
	int fd = mkstemp(path), saved = dup(STDERR_FILENO);
	long n;
	FILE *f;

	ck_assert_int_ge(fd, 0);
	fflush(stderr);
	dup2(fd, STDERR_FILENO);
	fn();
	fflush(stderr);
	dup2(saved, STDERR_FILENO);
	close(saved);
	f = fdopen(fd, "r");
	fseek(f, 0, SEEK_END);
	n = ftell(f);
	rewind(f);
	buf = calloc(1, (size_t)n + 1);
	ck_assert_int_eq(fread(buf, 1, (size_t)n, f), (size_t)n);
	fclose(f);
	unlink(path);
	return buf;
}

static void log_levels(void)
{
	hc_log_set_level(HC_LOG_NOTICE);
	hc_log(HC_LOG_ERR, "bad %d", 1);
	hc_log(HC_LOG_INFO, "dropped");
	hc_log(HC_LOG_NOTICE, "kept");
}

static void log_limited(void)
{
	struct hc_ratelimit rl = {.interval_ns = 3600000000000LL, .burst = 3};
	int i;

	hc_log_set_level(HC_LOG_INFO);
	for (i = 0; i < 100; i++)
		hc_log_limited(&rl, HC_LOG_WARNING, "fault %d", i);
	ck_assert_uint_eq(rl.suppressed, 97);
}

START_TEST(logging)
{
	char *out = capture(log_levels);
	ck_assert_str_eq(out, "<3>bad 1\n<5>kept\n");
	free(out);
	out = capture(log_limited);
	ck_assert_str_eq(out, "<4>fault 0\n<4>fault 1\n<4>fault 2\n");
	free(out);
	ck_assert_int_eq(hc_log_level_parse("warning"), 4);
	ck_assert_int_eq(hc_log_level_parse("loud"), -1);
}
END_TEST

struct got {
	int n;
	int64_t last_seq;
	int in_order;
};

static void on_ms(const lcm_recv_buf_t *rb, const char *ch, const headcal_move_status_t *m,
		  void *user)
{
	struct got *g = user;
	(void)rb;
	(void)ch;
	if (m->seq != g->last_seq + 1)
		g->in_order = 0;
	g->last_seq = m->seq;
	g->n++;
}

START_TEST(publisher_ring)
{
	struct hc_error err;
	struct hc_lcmpub *p;
	struct hc_lcmpub_stats st;
	struct got g = {.in_order = 1};
	headcal_move_status_t m = {.robot = "scara1", .message = ""};
	headcal_move_status_t_subscription_t *sub;
	int i, sent = 0, tries;

	hc_error_clear(&err);
	p = hc_lcmpub_create("memq://", 8, &err);
	ck_assert_msg(p != NULL, "%s", err.msg);
	ck_assert_int_eq(hc_lcmpub_start(p, &err), 0);
	sub = headcal_move_status_t_subscribe(hc_lcmpub_lcm(p), "MS", on_ms, &g);
	for (i = 1; i <= 200; i++) {
		m.seq = i;
		/* a full ring refuses (counted); wait for the thread to drain it and retry */
		for (tries = 0; tries < 100000; tries++) {
			int rc = hc_lcmpub_publish(p, "MS", &hc_lcmpub_move_status, &m);
			if (rc == 0)
				break;
			ck_assert_int_eq(rc, -ENOBUFS);
			lcm_handle_timeout(hc_lcmpub_lcm(p), 1);
		}
		sent++;
	}
	for (tries = 0; g.n < sent && tries < 1000; tries++)
		lcm_handle_timeout(hc_lcmpub_lcm(p), 10);
	ck_assert_int_eq(g.n, 200);
	ck_assert(g.in_order);
	hc_lcmpub_get_stats(p, &st);
	ck_assert_uint_eq(st.sent, 200);
	ck_assert_uint_eq(st.queued, 200);
	ck_assert_uint_eq(st.failed, 0);
	headcal_move_status_t_unsubscribe(hc_lcmpub_lcm(p), sub);
	hc_lcmpub_destroy(p);
	hc_lcmpub_destroy(NULL);
}
END_TEST

/* The publisher copies a message: the caller's strings and arrays may change the moment
 * hc_lcmpub_publish() returns, and what goes out is what was passed (a result with nested
 * axes, string arrays and every array type). */
struct got_result {
	int n;
	int ok;
	char why[200];
};

static void on_result(const lcm_recv_buf_t *rb, const char *ch, const headcal_result_t *m,
		      void *user)
{
	struct got_result *g = user;
	int k = g->n++;
	int32_t i, j;

	(void)rb;
	(void)ch;
#define EXPECT(c)                                                                                  \
	do {                                                                                       \
		if (!(c) && g->ok) {                                                               \
			g->ok = 0;                                                                 \
			snprintf(g->why, sizeof(g->why), "message %d: %s", k, #c);                 \
		}                                                                                  \
	} while (0)
	EXPECT(m->request_id == k);
	EXPECT(!strcmp(m->robot, "scara1"));
	EXPECT(!strcmp(m->message, k % 2 ? "odd" : "even"));
	EXPECT(m->num_axes == 2);
	for (i = 0; i < m->num_axes && i < 2; i++) {
		const headcal_result_axis_t *a = &m->axes[i];
		EXPECT(!strcmp(a->sensor_id, i ? "gauge_y" : "gauge_x"));
		EXPECT(a->num_joints == 3 && a->num_repeats == 4);
		for (j = 0; j < a->num_joints && j < 3; j++) {
			char name[8];
			snprintf(name, sizeof(name), "q%d", (int)j + 1);
			EXPECT(!strcmp(a->joint_name[j], name));
			EXPECT(a->q[j] == k + 0.25 * j);
		}
		for (j = 0; j < a->num_repeats && j < 4; j++) {
			EXPECT(a->s1[j] == k * 1e-3 + j && a->s2[j] == -a->s1[j]);
			EXPECT(a->raw1[j] == (int64_t)k * 1000000000LL + j &&
			       a->raw2[j] == -a->raw1[j]);
			EXPECT(a->theta1[j] == 0.5 * j && a->theta2[j] == 0.5 * j + 3.0);
		}
	}
#undef EXPECT
}

#define NMSG 8

START_TEST(publisher_copies_the_message)
{
	struct hc_error err;
	struct hc_lcmpub *p;
	struct hc_lcmpub_stats st;
	struct got_result g = {.ok = 1};
	headcal_result_t_subscription_t *sub;
	/* the caller's storage, reused and scribbled over after every publish */
	char robot[16], message[16], sensor[2][16], jn[2][3][8];
	char *jnp[2][3];
	double q[2][3], s1[2][4], s2[2][4], t1[2][4], t2[2][4];
	int64_t r1[2][4], r2[2][4];
	headcal_result_axis_t axes[2];
	headcal_result_t m;
	int k, i, j, tries;

	hc_error_clear(&err);
	/* not started: the ring holds every copy until the thread runs, after the wrecking */
	p = hc_lcmpub_create("memq://", NMSG, &err);
	ck_assert_msg(p != NULL, "%s", err.msg);
	sub = headcal_result_t_subscribe(hc_lcmpub_lcm(p), "RES", on_result, &g);
	for (k = 0; k <= NMSG; k++) {
		memset(&m, 0, sizeof(m));
		snprintf(robot, sizeof(robot), "scara1");
		snprintf(message, sizeof(message), "%s", k % 2 ? "odd" : "even");
		m.request_id = k;
		m.robot = robot;
		m.id = (char *)"";
		m.message = message;
		m.frame_note = (char *)"";
		m.requested_by = (char *)"alice";
		m.kind = (char *)"calibration";
		m.reference_id = (char *)"";
		m.num_axes = 2;
		m.axes = axes;
		for (i = 0; i < 2; i++) {
			headcal_result_axis_t *a = &axes[i];
			memset(a, 0, sizeof(*a));
			snprintf(sensor[i], sizeof(sensor[i]), "%s", i ? "gauge_y" : "gauge_x");
			a->sensor_id = sensor[i];
			a->num_joints = 3;
			a->num_repeats = 4;
			for (j = 0; j < 3; j++) {
				snprintf(jn[i][j], sizeof(jn[i][j]), "q%d", j + 1);
				jnp[i][j] = jn[i][j];
				q[i][j] = k + 0.25 * j;
			}
			for (j = 0; j < 4; j++) {
				s1[i][j] = k * 1e-3 + j;
				s2[i][j] = -s1[i][j];
				r1[i][j] = (int64_t)k * 1000000000LL + j;
				r2[i][j] = -r1[i][j];
				t1[i][j] = 0.5 * j;
				t2[i][j] = 0.5 * j + 3.0;
			}
			a->joint_name = jnp[i];
			a->q = q[i];
			a->s1 = s1[i];
			a->s2 = s2[i];
			a->raw1 = r1[i];
			a->raw2 = r2[i];
			a->theta1 = t1[i];
			a->theta2 = t2[i];
		}
		/* the one beyond the ring is refused and counted */
		ck_assert_int_eq(hc_lcmpub_publish(p, "RES", &hc_lcmpub_result, &m),
				 k < NMSG ? 0 : -ENOBUFS);
		/* the caller's message is its own again: wreck all of it */
		memset(robot, 'X', sizeof(robot) - 1);
		memset(message, 'X', sizeof(message) - 1);
		memset(sensor, 'X', sizeof(sensor));
		memset(jn, 'X', sizeof(jn));
		memset(jnp, 0, sizeof(jnp));
		memset(q, 0xff, sizeof(q));
		memset(s1, 0xff, sizeof(s1));
		memset(s2, 0xff, sizeof(s2));
		memset(r1, 0xff, sizeof(r1));
		memset(r2, 0xff, sizeof(r2));
		memset(t1, 0xff, sizeof(t1));
		memset(t2, 0xff, sizeof(t2));
		memset(axes, 0xff, sizeof(axes));
		memset(&m, 0xff, sizeof(m));
	}
	hc_lcmpub_get_stats(p, &st);
	ck_assert_uint_eq(st.sent, 0);
	ck_assert_uint_eq(st.dropped, 1);
	ck_assert_int_eq(hc_lcmpub_start(p, &err), 0);
	for (tries = 0; g.n < NMSG && tries < 1000; tries++)
		lcm_handle_timeout(hc_lcmpub_lcm(p), 10);
	ck_assert_int_eq(g.n, NMSG);
	ck_assert_msg(g.ok, "%s", g.why);
	/* memq:// delivers inside the publisher thread's send: the last message can be here
	 * before that thread has counted it sent */
	for (tries = 0; tries < 1000; tries++) {
		hc_lcmpub_get_stats(p, &st);
		if (st.sent == NMSG)
			break;
		usleep(1000);
	}
	ck_assert_uint_eq(st.sent, NMSG);
	ck_assert_uint_eq(st.queued, NMSG);
	ck_assert_uint_eq(st.failed, 0);
	headcal_result_t_unsubscribe(hc_lcmpub_lcm(p), sub);
	hc_lcmpub_destroy(p);
}
END_TEST

/* What does not fit a slot, or does not describe its arrays, is refused before it is queued. */
START_TEST(publisher_refuses_what_it_cannot_copy)
{
	struct hc_error err;
	struct hc_lcmpub *p;
	struct hc_lcmpub_stats st;
	static char big[HC_LCMPUB_SLOT_BYTES + 16];
	headcal_move_status_t m = {.robot = "scara1", .message = ""};
	headcal_result_t r = {.robot = "scara1", .id = "", .message = "", .frame_note = ""};

	hc_error_clear(&err);
	p = hc_lcmpub_create("memq://", 4, &err);
	ck_assert_msg(p != NULL, "%s", err.msg);
	ck_assert_int_eq(hc_lcmpub_start(p, &err), 0);
	memset(big, 'a', sizeof(big) - 1);
	m.message = big;
	ck_assert_int_eq(hc_lcmpub_publish(p, "MS", &hc_lcmpub_move_status, &m), -EMSGSIZE);
	r.num_axes = 2; /* and no array */
	ck_assert_int_eq(hc_lcmpub_publish(p, "RES", &hc_lcmpub_result, &r), -EINVAL);
	r.num_axes = -1;
	ck_assert_int_eq(hc_lcmpub_publish(p, "RES", &hc_lcmpub_result, &r), -EINVAL);
	hc_lcmpub_get_stats(p, &st);
	ck_assert_uint_eq(st.queued, 0);
	/* the ring is still whole: a good message goes out */
	m.message = "fine";
	ck_assert_int_eq(hc_lcmpub_publish(p, "MS", &hc_lcmpub_move_status, &m), 0);
	hc_lcmpub_destroy(p); /* sends what is queued */
}
END_TEST

/* The stop request has a mailbox of its own: a full ring cannot refuse it, it goes out before
 * everything waiting in the ring, the moves queued before it on its channel never go out (the
 * stop abandoned them), messages on other channels and moves asked after it still do. */
struct got_log {
	int n;
	char log[512];
};

static void log_add(struct got_log *g, const char *what)
{
	size_t n = strlen(g->log);

	g->n++;
	snprintf(g->log + n, sizeof(g->log) - n, "%s%s", n ? " " : "", what);
}

static void on_mr(const lcm_recv_buf_t *rb, const char *ch, const headcal_move_request_t *m,
		  void *user)
{
	char buf[32];

	(void)rb;
	(void)ch;
	snprintf(buf, sizeof(buf), "%s%lld", m->num_joints ? "move" : "stop", (long long)m->seq);
	log_add(user, buf);
}

static void on_ms_log(const lcm_recv_buf_t *rb, const char *ch, const headcal_move_status_t *m,
		      void *user)
{
	char buf[32];

	(void)rb;
	(void)ch;
	snprintf(buf, sizeof(buf), "status%lld", (long long)m->seq);
	log_add(user, buf);
}

static void drain(struct hc_lcmpub *p, struct got_log *g, int want)
{
	int tries;

	for (tries = 0; g->n < want && tries < 500; tries++)
		lcm_handle_timeout(hc_lcmpub_lcm(p), 10);
	/* and nothing more comes */
	for (tries = 0; tries < 5; tries++)
		lcm_handle_timeout(hc_lcmpub_lcm(p), 10);
}

START_TEST(publisher_stop_goes_out_on_a_full_ring)
{
	struct hc_error err;
	struct hc_lcmpub *p;
	struct hc_lcmpub_stats st;
	struct got_log g = {0};
	char *names[2] = {"q1", "q2"};
	double q[2] = {0.1, 0.2};
	headcal_move_request_t mv = {
	    .robot = "scara1", .num_joints = 2, .joint_name = names, .target = q};
	headcal_move_request_t stop = {.robot = "scara1"};
	headcal_move_status_t ms = {.robot = "scara1", .message = ""};
	headcal_move_request_t_subscription_t *s1;
	headcal_move_status_t_subscription_t *s2;
	static char big[HC_LCMPUB_URGENT_BYTES];
	int i;

	hc_error_clear(&err);
	p = hc_lcmpub_create("memq://", 4, &err); /* not started: nothing drains the ring */
	ck_assert_msg(p != NULL, "%s", err.msg);
	s1 = headcal_move_request_t_subscribe(hc_lcmpub_lcm(p), "MR", on_mr, &g);
	s2 = headcal_move_status_t_subscribe(hc_lcmpub_lcm(p), "MS", on_ms_log, &g);
	ms.seq = 1;
	ck_assert_int_eq(hc_lcmpub_publish(p, "MS", &hc_lcmpub_move_status, &ms), 0);
	for (i = 1; i <= 3; i++) {
		mv.seq = i;
		ck_assert_int_eq(hc_lcmpub_publish(p, "MR", &hc_lcmpub_move_request, &mv), 0);
	}
	mv.seq = 4;
	ck_assert_int_eq(hc_lcmpub_publish(p, "MR", &hc_lcmpub_move_request, &mv), -ENOBUFS);
	/* the ring is full; the stop is taken all the same */
	stop.seq = 3;
	ck_assert_int_eq(hc_lcmpub_publish_urgent(p, "MR", &hc_lcmpub_move_request, &stop), 0);
	/* the caller's message is its own again at once */
	stop.seq = 99;
	ck_assert_int_eq(hc_lcmpub_start(p, &err), 0);
	drain(p, &g, 2);
	ck_assert_str_eq(g.log, "stop3 status1");
	hc_lcmpub_get_stats(p, &st);
	ck_assert_uint_eq(st.urgent, 1);
	ck_assert_uint_eq(st.superseded, 3);
	ck_assert_uint_eq(st.dropped, 1);
	ck_assert_uint_eq(st.sent, 1);
	ck_assert_uint_eq(st.failed, 0);

	/* moves asked after a stop go out after it */
	g.n = 0;
	g.log[0] = '\0';
	stop.seq = 5;
	ck_assert_int_eq(hc_lcmpub_publish_urgent(p, "MR", &hc_lcmpub_move_request, &stop), 0);
	mv.seq = 6;
	ck_assert_int_eq(hc_lcmpub_publish(p, "MR", &hc_lcmpub_move_request, &mv), 0);
	drain(p, &g, 2);
	ck_assert_str_eq(g.log, "stop5 move6");

	/* too big for the mailbox: refused, and the mailbox still works */
	memset(big, 'r', sizeof(big) - 1);
	stop.robot = big;
	ck_assert_int_eq(hc_lcmpub_publish_urgent(p, "MR", &hc_lcmpub_move_request, &stop),
			 -EMSGSIZE);
	stop.robot = "scara1";
	stop.seq = 7;
	ck_assert_int_eq(hc_lcmpub_publish_urgent(p, "MR", &hc_lcmpub_move_request, &stop), 0);
	g.n = 0;
	g.log[0] = '\0';
	drain(p, &g, 1);
	ck_assert_str_eq(g.log, "stop7");
	headcal_move_request_t_unsubscribe(hc_lcmpub_lcm(p), s1);
	headcal_move_status_t_unsubscribe(hc_lcmpub_lcm(p), s2);
	hc_lcmpub_destroy(p);
}
END_TEST

/* Two stops before the thread looks: the latest goes out, once; one published right before
 * destroy still goes out. */
START_TEST(publisher_latest_stop_wins)
{
	struct hc_error err;
	struct hc_lcmpub *p;
	struct hc_lcmpub_stats st;
	struct got_log g = {0};
	headcal_move_request_t stop = {.robot = "scara1"};
	headcal_move_request_t_subscription_t *s1;
	int i;

	hc_error_clear(&err);
	p = hc_lcmpub_create("memq://", 2, &err);
	ck_assert_msg(p != NULL, "%s", err.msg);
	s1 = headcal_move_request_t_subscribe(hc_lcmpub_lcm(p), "MR", on_mr, &g);
	for (i = 1; i <= 3; i++) {
		stop.seq = i;
		ck_assert_int_eq(hc_lcmpub_publish_urgent(p, "MR", &hc_lcmpub_move_request, &stop),
				 0);
	}
	ck_assert_int_eq(hc_lcmpub_start(p, &err), 0);
	drain(p, &g, 1);
	ck_assert_str_eq(g.log, "stop3");
	hc_lcmpub_get_stats(p, &st);
	ck_assert_uint_eq(st.replaced, 2);
	ck_assert_uint_eq(st.urgent, 1);
	/* many, as fast as they come: every one is sent or replaced, the last one is sent */
	for (i = 10; i < 2010; i++) {
		stop.seq = i;
		ck_assert_int_eq(hc_lcmpub_publish_urgent(p, "MR", &hc_lcmpub_move_request, &stop),
				 0);
	}
	g.n = 0;
	g.log[0] = '\0';
	for (i = 0; i < 5000 && !strstr(g.log, "stop2009"); i++) {
		lcm_handle_timeout(hc_lcmpub_lcm(p), 10);
		if (strlen(g.log) > 400) /* keep the tail */
			memmove(g.log, g.log + 300, strlen(g.log + 300) + 1);
	}
	ck_assert_msg(strstr(g.log, "stop2009") != NULL, "%s", g.log);
	hc_lcmpub_get_stats(p, &st);
	ck_assert_uint_eq(st.urgent + st.replaced, 2003);
	headcal_move_request_t_unsubscribe(hc_lcmpub_lcm(p), s1);
	hc_lcmpub_destroy(p);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("daemon_cfg");
	TCase *tc = tcase_create("core");

	tcase_add_test(tc, config);
	tcase_add_test(tc, channels);
	tcase_add_test(tc, logging);
	tcase_add_test(tc, publisher_ring);
	tcase_add_test(tc, publisher_copies_the_message);
	tcase_add_test(tc, publisher_refuses_what_it_cannot_copy);
	tcase_add_test(tc, publisher_stop_goes_out_on_a_full_ring);
	tcase_add_test(tc, publisher_latest_stop_wins);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
