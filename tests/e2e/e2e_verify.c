/* End to end: headcal verify against the running headcald and the simulated cell, and
 * headcal history on what they stored. A calibration, then a check at its stations (exit 0,
 * stored and published as kind "verify", every quantity within k combined sigma, k = 3.37 for
 * a false alarm rate of 0.3 % for the check's four quantities together), then the
 * sensor gauge_x's zero moved 30 um in the daemon's config (a knocked sensor, as the daemon
 * sees it) and a second check of x alone (exit 4, registration_x out of tolerance, the head
 * offset's x component within), which history and headcal status flag as drift; a check
 * before any calibration, and one after the planner's margin changed the stations, are
 * refused. The harness puts itself in a private network namespace. */
#include <check.h>
#include "../harness_suite.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <json-c/json.h>

#include <headcal/hc_config.h>
#include "hc_history.h"
#include "hc_sim_session.h"
#include "hc_store.h"

#include "../harness.h"

static const struct hc_cfg_override fast[] = {
    {"sim", "speed_deg_s", "360"},
    {"sim", "accel_deg_s2", "3000"},
    {"cycle", "repeats", "2"},
    {"can", "heartbeat_timeout_ms", "5000"},
};
#define NFAST ((int)(sizeof(fast) / sizeof(fast[0])))

/* headcal ARGS --config CONF, output to dir/NAME.out: its exit status. */
static int cli(struct hc_session *s, const char *name, const char *a1, const char *a2,
	       const char *a3)
{
	char exe[512], conf[512], log[512];
	char *argv[] = {exe, (char *)a1, "--config", conf, (char *)a2, (char *)a3, NULL};

	snprintf(exe, sizeof(exe), "%s", harness_bin("headcal"));
	snprintf(conf, sizeof(conf), "%s", hc_session_path(s, "config"));
	snprintf(log, sizeof(log), "%s/%s.out", hc_session_path(s, "dir"), name);
	unlink(log);
	return harness_run(argv, log, 120);
}

static char *out_of(struct hc_session *s, const char *name)
{
	char log[512];
	snprintf(log, sizeof(log), "%s/%s.out", hc_session_path(s, "dir"), name);
	return harness_slurp(log, NULL);
}

/* The newest stored result. */
static json_object *newest(struct hc_session *s)
{
	struct hc_error err = {0};
	struct hc_store *st = hc_store_open(hc_session_path(s, "state"), &err);
	json_object *o;

	ck_assert_msg(st != NULL, "%s", err.msg);
	o = hc_store_load(st, "latest", &err);
	ck_assert_msg(o != NULL, "%s", err.msg);
	hc_store_close(st);
	return o;
}

static json_object *quantity(json_object *res, const char *name)
{
	json_object *vf, *qs;
	size_t i;

	ck_assert(json_object_object_get_ex(res, "verify", &vf));
	ck_assert(json_object_object_get_ex(vf, "quantities", &qs));
	for (i = 0; i < json_object_array_length(qs); i++) {
		json_object *q = json_object_array_get_idx(qs, i);
		if (!strcmp(harness_json_str(q, "name"), name))
			return q;
	}
	ck_abort_msg("no quantity %s in the check", name);
	return NULL;
}

START_TEST(verify_pass_then_out_of_tolerance)
{
	struct hc_session *s =
	    harness_session("headcal-e2e-verify", fast, NFAST, NULL, 0, 600000, NULL, 0);
	struct hc_session_run run = {.mode = -1};
	struct hc_error err = {0};
	json_object *cal, *chk, *vf, *x, *hist;
	const char *names[] = {"tx", "ty", "registration_x", "registration_y"};
	char conf[512], tmp[560], *out;
	double t0 = harness_now_s(), t_check;
	int rc, i;

	/* nothing to check yet */
	rc = cli(s, "verify0", "verify", NULL, NULL);
	out = out_of(s, "verify0");
	ck_assert_msg(rc == 1 && strstr(out, "no calibration"), "exit %d\n%s", rc, out);
	free(out);

	cal = hc_session_calibrate(s, &run, &err);
	ck_assert_msg(cal != NULL, "%s (logs in %s)", err.msg, hc_session_path(s, "dir"));
	ck_assert_str_eq(harness_json_str(cal, "kind"), "calibration");

	/* a check: one pair per axis at the same stations, within tolerance */
	t_check = harness_now_s();
	rc = cli(s, "verify1", "verify", NULL, NULL);
	out = out_of(s, "verify1");
	ck_assert_msg(rc == 0, "headcal verify: exit %d\n%s", rc, out);
	ck_assert_ptr_nonnull(strstr(out, "passed"));
	ck_assert_msg(strstr(out, "3.37 combined sigma each: a false alarm rate of 0.3 %"), "%s",
		      out);
	free(out);
	fprintf(stderr, "e2e_verify: calibration %.1f s, check %.1f s\n", t_check - t0,
		harness_now_s() - t_check);
	chk = newest(s);
	ck_assert_str_eq(harness_json_str(chk, "kind"), "verify");
	ck_assert(json_object_object_get_ex(chk, "verify", &vf));
	ck_assert_str_eq(harness_json_str(vf, "reference"), harness_json_str(cal, "id"));
	ck_assert(json_object_object_get_ex(vf, "passed", &x) && json_object_get_boolean(x));
	ck_assert_double_eq_tol(harness_json_num(vf, "sigma_k", NULL),
				hc_hist_sidak_k(HC_VERIFY_FALSE_ALARM, 4), 1e-9);
	ck_assert_double_eq_tol(harness_json_num(vf, "false_alarm_rate", NULL), 0.003, 1e-12);
	for (i = 0; i < 4; i++) {
		json_object *q = quantity(chk, names[i]);
		double d = harness_json_num(q, "difference_m", NULL);
		double t = harness_json_num(q, "tolerance_m", NULL);
		/* the tolerance is 3.37 combined sigma: a few um, not zero, not huge */
		ck_assert_msg(t > 0 && t < 30e-6, "%s tolerance %.3f um", names[i], t * 1e6);
		ck_assert_msg(fabs(d) <= t, "%s differs %.3f um", names[i], d * 1e6);
	}
	/* the check's readings: one pair per axis (the [verify] default), as the calibration's
	 * mode and stations */
	ck_assert(json_object_object_get_ex(chk, "axes", &x));
	ck_assert_int_eq(json_object_array_length(x), 2);
	for (i = 0; i < 2; i++) {
		json_object *a = json_object_array_get_idx(x, (size_t)i), *rd, *ca, *cax;
		ck_assert(json_object_object_get_ex(a, "readings", &rd));
		ck_assert_int_eq(json_object_array_length(rd), 1);
		ck_assert(json_object_object_get_ex(cal, "axes", &ca));
		cax = json_object_array_get_idx(ca, (size_t)i);
		ck_assert_double_eq_tol(harness_json_num(a, "station_m", NULL),
					harness_json_num(cax, "station_m", NULL), 1e-9);
	}
	ck_assert_str_eq(harness_json_str(chk, "mode"), harness_json_str(cal, "mode"));
	json_object_put(chk);

	/* the x gauge's zero is 30 um off in the daemon's config now: the check must see it */
	snprintf(conf, sizeof(conf), "%s", hc_session_path(s, "config"));
	snprintf(tmp, sizeof(tmp), "%s.new", conf);
	{
		const struct hc_cfg_override knock[] = {{"sensor gauge_x", "offset_m", "-0.00597"}};
		ck_assert_msg(hc_cfg_rewrite(conf, tmp, knock, 1, &err) == 0, "%s", err.msg);
		ck_assert_int_eq(rename(tmp, conf), 0);
	}
	ck_assert_msg(hc_session_restart_daemon(s, &err) == 0, "%s", err.msg);
	rc = cli(s, "verify2", "verify", "--axes", "x");
	out = out_of(s, "verify2");
	ck_assert_msg(rc == 4, "headcal verify after the knock: exit %d, want 4\n%s", rc, out);
	ck_assert_ptr_nonnull(strstr(out, "OUT OF TOLERANCE"));
	free(out);
	chk = newest(s);
	ck_assert_str_eq(harness_json_str(chk, "kind"), "verify");
	x = quantity(chk, "registration_x");
	/* readings 30 um higher put the sensor's zero (axis - half-sum) 30 um lower */
	ck_assert_msg(fabs(harness_json_num(x, "difference_m", NULL) + 30e-6) < 6e-6,
		      "registration_x moved %.3f um, want -30",
		      harness_json_num(x, "difference_m", NULL) * 1e6);
	ck_assert(json_object_object_get_ex(x, "within", &vf) && !json_object_get_boolean(vf));
	/* x alone: the head offset's component along x, compared with the calibration's */
	ck_assert(json_object_object_get_ex(quantity(chk, "offset_x"), "within", &vf) &&
		  json_object_get_boolean(vf));
	ck_assert(json_object_object_get_ex(chk, "verify", &vf) &&
		  json_object_array_length(json_object_object_get(vf, "quantities")) == 2);
	json_object_put(chk);

	/* history: three results, the last flagged; headcal status says so too */
	rc = cli(s, "history", "history", "--json", NULL);
	out = out_of(s, "history");
	ck_assert_msg(rc == 0, "headcal history: exit %d\n%s", rc, out);
	hist = json_tokener_parse(out);
	ck_assert_msg(hist != NULL, "not JSON: %s", out);
	free(out);
	ck_assert(json_object_object_get_ex(hist, "results", &x));
	ck_assert_int_eq(json_object_array_length(x), 3);
	{
		json_object *last = json_object_array_get_idx(x, 2), *dr;
		ck_assert(json_object_object_get_ex(last, "drift", &dr));
		ck_assert_int_ge(json_object_array_length(dr), 1);
		ck_assert_str_eq(json_object_get_string(json_object_array_get_idx(dr, 0)),
				 "registration_x");
	}
	json_object_put(hist);
	rc = cli(s, "status", "status", NULL, NULL);
	out = out_of(s, "status");
	ck_assert_msg(rc == 0 && strstr(out, "drift:    registration_x"),
		      "headcal status: exit %d\n%s", rc, out);
	free(out);

	/* another singularity margin moves the stations: a check there is refused */
	{
		const struct hc_cfg_override margin[] = {
		    {"planner", "singularity_margin_deg", "8"}};
		ck_assert_msg(hc_cfg_rewrite(conf, tmp, margin, 1, &err) == 0, "%s", err.msg);
		ck_assert_int_eq(rename(tmp, conf), 0);
	}
	ck_assert_msg(hc_session_restart_daemon(s, &err) == 0, "%s", err.msg);
	rc = cli(s, "verify3", "verify", NULL, NULL);
	out = out_of(s, "verify3");
	ck_assert_msg(rc == 1 && strstr(out, "run a full calibration"), "exit %d\n%s", rc, out);
	free(out);
	/* the restarted daemon read the drift back from the store */
	rc = cli(s, "status2", "status", NULL, NULL);
	out = out_of(s, "status2");
	ck_assert_msg(rc == 0 && strstr(out, "drift:    registration_x"),
		      "headcal status after a restart: exit %d\n%s", rc, out);
	free(out);
	json_object_put(cal);
	hc_session_stop(s);
	fprintf(stderr, "e2e_verify: %.1f s in all\n", harness_now_s() - t0);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("e2e_verify");
	TCase *tc = tcase_create("verify");
	struct hc_error err = {0};

	if (hc_sim_private_net(&err) < 0) {
		fprintf(stderr, "e2e_verify: %s\n", err.msg);
		return EXIT_FAILURE;
	}
	tcase_add_test(tc, verify_pass_then_out_of_tolerance);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
