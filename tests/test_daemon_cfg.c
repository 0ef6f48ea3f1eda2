/* The daemon's own modules: [daemon]/[lcm] config, LCM URL and channel names, the logger's
 * levels and rate limit, and the LCM publisher ring (through LCM's in-process memq://). */
#include <check.h>
#include <errno.h>
#include <fcntl.h>
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <headcal/hc_daemon.h>
#include <headcal/hc_lcmpub.h>
#include <headcal/hc_log.h>
#include <lcmtypes/headcal_move_status_t.h>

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

static int ms_enc(void *b, int o, int m, const void *p)
{
	return headcal_move_status_t_encode(b, o, m, (const headcal_move_status_t *)p);
}
static int ms_sz(const void *p)
{
	return headcal_move_status_t_encoded_size((const headcal_move_status_t *)p);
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
	sub = headcal_move_status_t_subscribe(hc_lcmpub_lcm(p), "MS", on_ms, &g);
	for (i = 1; i <= 200; i++) {
		m.seq = i;
		/* a full ring refuses (counted); wait for the thread to drain it and retry */
		for (tries = 0; tries < 100000; tries++) {
			int rc = hc_lcmpub_publish(p, "MS", ms_enc, ms_sz, &m);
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

int main(void)
{
	Suite *s = suite_create("daemon_cfg");
	TCase *tc = tcase_create("core");
	SRunner *sr;
	int failed;

	tcase_add_test(tc, config);
	tcase_add_test(tc, channels);
	tcase_add_test(tc, logging);
	tcase_add_test(tc, publisher_ring);
	suite_add_tcase(s, tc);
	sr = srunner_create(s);
	srunner_run_all(sr, CK_ENV);
	failed = srunner_ntests_failed(sr);
	srunner_free(sr);
	return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
