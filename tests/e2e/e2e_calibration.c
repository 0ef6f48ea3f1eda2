/* End to end: the real headcald against the real simulated cell, both started as processes
 * and waited for by their ready signals, stopped by PID. The daemon must recover the cell's
 * true head offset and sensor zeros within 3 of its own predicted sigmas, in both motion modes
 * (lcm; manual, where this test is the operator: it jogs the robot through its controller to
 * the published target and confirms) and both measuring modes; its results must survive a
 * restart; two cells with two robot names on one LCM network must calibrate at the same time
 * without cross-talk; the six-joint arm's cell (examples/arm6-cell.conf) calibrates the same way
 * in every mode. The harness puts itself in a private network namespace first. */
#include <check.h>
#include "../harness_suite.h"
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <json-c/json.h>

#include <headcal/hc_config.h>
#include "hc_sim_session.h"
#include "hc_store.h"

#include "../harness.h"

/* Quicker than the demo's robot: the test waits for every move. */
static const struct hc_cfg_override fast[] = {
    {"sim", "speed_deg_s", "360"},
    {"sim", "accel_deg_s2", "3000"},
    {"cycle", "repeats", "2"},
    /* a loaded test host can hold a process off the CPU for a second: no false heartbeat
     * losses */
    {"can", "heartbeat_timeout_ms", "5000"},
    {"can", "sdo_timeout_ms", "3000"},
};
#define NFAST ((int)(sizeof(fast) / sizeof(fast[0])))

static struct hc_session *start_of(const char *example, const char *tag,
				   const struct hc_cfg_override *extra, int n)
{
	char name[64];

	snprintf(name, sizeof(name), "headcal-e2e-%s", tag);
	/* generous: the VM runs 10 to 20 times slower */
	return harness_session_of(example, name, fast, NFAST, extra, n, 600000, NULL, 0);
}

static struct hc_session *start(const char *tag, const struct hc_cfg_override *extra, int n)
{
	return start_of("cell.conf", tag, extra, n);
}

/* The result agrees with the truth within 3 predicted sigma: head offset and sensor zeros. */
static void check_against_truth(json_object *res, const struct hc_sim_truth *t)
{
	json_object *axes;
	int i, k, zeros = 0;
	double tx = harness_json_num(res, "offset", "tx_m"),
	       ty = harness_json_num(res, "offset", "ty_m");
	double sx = harness_json_num(res, "offset", "tx_sigma_m"),
	       sy = harness_json_num(res, "offset", "ty_sigma_m");

	ck_assert_str_eq(harness_json_str(res, "robot"), t->robot);
	ck_assert(sx > 0 && sx < 20e-6 && sy > 0 && sy < 20e-6); /* a prediction, and a tight one */
	ck_assert_msg(fabs(tx - t->head[0]) <= 3 * sx, "tx %.3f um from the truth, sigma %.3f um",
		      (tx - t->head[0]) * 1e6, sx * 1e6);
	ck_assert_msg(fabs(ty - t->head[1]) <= 3 * sy, "ty %.3f um from the truth, sigma %.3f um",
		      (ty - t->head[1]) * 1e6, sy * 1e6);
	ck_assert(json_object_object_get_ex(res, "axes", &axes));
	for (i = 0; i < (int)json_object_array_length(axes); i++) {
		json_object *a = json_object_array_get_idx(axes, (size_t)i);
		for (k = 0; k < t->n_sensors; k++)
			if (!strcmp(t->sensor[k].name, harness_json_str(a, "sensor"))) {
				double z = harness_json_num(a, "sensor_zero_m", NULL);
				double sz = harness_json_num(a, "sensor_zero_sigma_m", NULL);
				ck_assert_msg(fabs(z - t->sensor[k].zero_nominal) <= 3 * sz,
					      "%s zero %.3f um from the truth, sigma %.3f um",
					      t->sensor[k].name,
					      (z - t->sensor[k].zero_nominal) * 1e6, sz * 1e6);
				zeros++;
			}
	}
	ck_assert_int_eq(zeros, 2);
}

static void calibrate_of(const char *example, const char *tag, const char *motion, int mode)
{
	struct hc_cfg_override ov[] = {{"motion", "mode", motion}};
	struct hc_session *s = start_of(example, tag, ov, 1);
	struct hc_session_run run = {.mode = mode, .operator_jogs = !strcmp(motion, "manual")};
	struct hc_error err = {0};
	json_object *res = hc_session_calibrate(s, &run, &err);

	ck_assert_msg(res != NULL, "%s (logs in %s)", err.msg, hc_session_path(s, "dir"));
	ck_assert_str_eq(harness_json_str(res, "mode"),
			 mode == HC_EVAL_HOLD ? "hold" : "reapproach");
	ck_assert_str_eq(harness_json_str(res, "motion"), motion);
	check_against_truth(res, hc_session_truth(s));
	json_object_put(res);
	hc_session_stop(s);
}

static void calibrate(const char *tag, const char *motion, int mode)
{
	calibrate_of("cell.conf", tag, motion, mode);
}

START_TEST(lcm_hold)
{
	calibrate("lcm-hold", "lcm", HC_EVAL_HOLD);
}
END_TEST

START_TEST(lcm_reapproach)
{
	calibrate("lcm-reapproach", "lcm", HC_EVAL_REAPPROACH);
}
END_TEST

START_TEST(manual_hold)
{
	calibrate("manual-hold", "manual", HC_EVAL_HOLD);
}
END_TEST

START_TEST(manual_reapproach)
{
	calibrate("manual-reapproach", "manual", HC_EVAL_REAPPROACH);
}
END_TEST

/* The six-joint arm's cell (examples/arm6-cell.conf): the same calibration of a DH chain, its
 * stations at the base end of their branches (approached from further out), the turn its
 * sixth joint's, its flange facing down. */
START_TEST(arm6_lcm_hold)
{
	calibrate_of("arm6-cell.conf", "arm6-lcm-hold", "lcm", HC_EVAL_HOLD);
}
END_TEST

START_TEST(arm6_lcm_reapproach)
{
	calibrate_of("arm6-cell.conf", "arm6-lcm-reapproach", "lcm", HC_EVAL_REAPPROACH);
}
END_TEST

START_TEST(arm6_manual_hold)
{
	calibrate_of("arm6-cell.conf", "arm6-manual-hold", "manual", HC_EVAL_HOLD);
}
END_TEST

START_TEST(arm6_manual_reapproach)
{
	calibrate_of("arm6-cell.conf", "arm6-manual-reapproach", "manual", HC_EVAL_REAPPROACH);
}
END_TEST

START_TEST(vcan_hold)
{
	struct hc_cfg_override ov[] = {
	    {"can", "backend", "socketcan"}, {"can", "bus", NULL}, {"can", "interface", "vcan0"}};
	struct hc_session *s = start("vcan", ov, 3);
	struct hc_session_run run = {.mode = HC_EVAL_HOLD, .timeout_s = 1100};
	struct hc_error err = {0};
	json_object *res;

	ck_assert_int_eq(hc_session_config(s)->can.backend, HC_CAN_SOCKETCAN);
	res = hc_session_calibrate(s, &run, &err);
	ck_assert_msg(res != NULL, "%s (logs in %s)", err.msg, hc_session_path(s, "dir"));
	check_against_truth(res, hc_session_truth(s));
	json_object_put(res);
	hc_session_stop(s);
}
END_TEST

START_TEST(restart)
{
	struct hc_session *s = start("restart", NULL, 0);
	struct hc_session_run run = {.mode = -1};
	struct hc_error err = {0};
	json_object *first = hc_session_calibrate(s, &run, &err), *again, *second;
	struct hc_store *store;
	struct hc_store_entry e[8];
	char before[8192];

	ck_assert_msg(first != NULL, "%s", err.msg);
	snprintf(before, sizeof(before), "%s", json_object_to_json_string(first));
	ck_assert_msg(hc_session_restart_daemon(s, &err) == 0, "%s", err.msg);
	/* the restarted daemon calibrates again; both results are there, the first unchanged */
	second = hc_session_calibrate(s, &run, &err);
	ck_assert_msg(second != NULL, "%s", err.msg);
	check_against_truth(second, hc_session_truth(s));
	store = hc_store_open(hc_session_path(s, "state"), &err);
	ck_assert_msg(store != NULL, "%s", err.msg);
	ck_assert_int_eq(hc_store_list(store, e, 8, NULL, NULL, &err), 2);
	ck_assert_str_eq(e[0].id, harness_json_str(first, "id"));
	ck_assert_str_eq(e[1].id, harness_json_str(second, "id"));
	again = hc_store_load(store, e[0].id, &err);
	ck_assert_ptr_nonnull(again);
	ck_assert_str_eq(json_object_to_json_string(again), before);
	json_object_put(again);
	hc_store_close(store);
	json_object_put(first);
	json_object_put(second);
	hc_session_stop(s);
}
END_TEST

struct job {
	struct hc_session *s;
	json_object *res;
	struct hc_error err;
};

static void *run_job(void *arg)
{
	struct job *j = arg;
	struct hc_session_run run = {.mode = -1};

	j->res = hc_session_calibrate(j->s, &run, &j->err);
	return NULL;
}

START_TEST(two_cells)
{
	/* the second cell: another robot name (other channels), other ports, another truth */
	struct hc_cfg_override ov2[] = {
	    {"robot", "name", "cell2"},	      {"modbus gw_x", "port", "15030"},
	    {"modbus gw_y", "port", "15031"}, {"sim", "seed", "2"},
	    {"sim", "head_x_mm", "3.950"},    {"sim", "head_y_mm", "2.530"},
	};
	struct job j[2] = {{.s = start("cell1", NULL, 0)},
			   {.s = start("cell2", ov2, (int)(sizeof(ov2) / sizeof(ov2[0])))}};
	pthread_t th[2];
	int i;

	for (i = 0; i < 2; i++)
		ck_assert_int_eq(pthread_create(&th[i], NULL, run_job, &j[i]), 0);
	for (i = 0; i < 2; i++)
		pthread_join(th[i], NULL);
	for (i = 0; i < 2; i++) {
		ck_assert_msg(j[i].res != NULL, "cell %d: %s", i + 1, j[i].err.msg);
		check_against_truth(j[i].res, hc_session_truth(j[i].s));
	}
	/* the truths differ by far more than the uncertainty: each found its own */
	ck_assert(fabs(hc_session_truth(j[0].s)->head[0] - hc_session_truth(j[1].s)->head[0]) >
		  30 * harness_json_num(j[0].res, "offset", "tx_sigma_m"));
	for (i = 0; i < 2; i++) {
		json_object_put(j[i].res);
		hc_session_stop(j[i].s);
	}
}
END_TEST

int main(void)
{
	Suite *s = suite_create("e2e");
	struct hc_error err = {0};
	struct {
		const char *name;
		const TTest *test;
	} cases[] = {{"lcm_hold", lcm_hold},
		     {"lcm_reapproach", lcm_reapproach},
		     {"manual_hold", manual_hold},
		     {"manual_reapproach", manual_reapproach},
		     {"restart", restart},
		     {"two_cells", two_cells},
		     {"vcan_hold", vcan_hold},
		     {"arm6_lcm_hold", arm6_lcm_hold},
		     {"arm6_lcm_reapproach", arm6_lcm_reapproach},
		     {"arm6_manual_hold", arm6_manual_hold},
		     {"arm6_manual_reapproach", arm6_manual_reapproach}};
	size_t i;

	/* one network of its own, before any thread: real multicast on lo, nobody else's (under
	 * tests/vcan/run-in-vm the harness made one already, with vcan0 in it) */
	if (!getenv("HEADCAL_VCAN") && hc_sim_private_net(&err) < 0) {
		fprintf(stderr, "e2e: %s\n", err.msg);
		return EXIT_FAILURE;
	}
	for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		TCase *tc = tcase_create(cases[i].name);
		tcase_add_test(tc, cases[i].test);
		suite_add_tcase(s, tc);
	}
	return harness_run_suite(s);
}
