/* End to end against the predictor (docs/accuracy.md, "Proven against the simulated cell"): N real
 * calibrations of the simulated cell (headcald against headcal sim, real processes, real LCM)
 * give errors of the head offset and of the sensor zeros against the cell's truth whose spread
 * agrees with `headcal accuracy`'s Monte Carlo (hc_accuracy_run) for the same error model.
 *
 * The two models are made the same: the cell's constant errors (link lengths, joint offsets)
 * and its servo scatter are set to zero, which the predictor does not model by default (the
 * truth file removes constants anyway); what is left is the per-move joint error the encoders
 * do not see (0.005 deg on q2, q3, q4), 20-bit encoders, and the gauges' noise. The daemon
 * averages 5 samples of 0.3 um noise and 0.1 um counts per reading, so [accuracy] says
 * sensor_noise_um = 0.3 / sqrt(5) and sensor_resolution_um = 0.1; one pair per axis
 * (repeats = 1), hold mode, the planner's optimum: the predictor's (optimum, hold) row.
 *
 * The check: for the head offset (tx, ty pooled) and for the sensor zeros (x, y pooled),
 * R = mean over the 2N values of (error / predicted sd)^2 follows chi-square(2N) / 2N when the
 * models agree (the truth is known, so no mean is estimated). Each R must lie in the central
 * interval of probability 1 - 5e-4 x 2 per statistic: a false failure with probability about
 * 0.002 for the test. With N = 24 the interval is about [0.47, 1.78]: a factor 2 in sigma
 * (R = 4 or 0.25) fails it. E2E_ACC_SIGMA_FACTOR=F scales the predictor's joint sigmas and
 * sensor noise by F, to see that by hand. Tx and ty come from different axes' moves, and so do
 * the two zeros: the 2N values of each statistic are independent.
 *
 * The same check, with fewer calibrations (N = 8: the interval is about [0.21, 2.6]), for the
 * reapproach mode at the optimum (scara_reapproach) and at the worst station in both modes
 * (scara_worst_hold, scara_worst_reapproach). The daemon measures where its planner puts the
 * station, so the worst station is made the planner's choice: q3's limits narrowed to
 * [125, 135] deg, around the worst point's 131.8 deg (docs/method.md, the worked example),
 * leave an admissible stretch whose best end (q3 = 125 deg) has 99.4 % of the worst point's
 * axis error; the predictor runs on the same narrowed config, its optimum row. The six-joint
 * arm (arm6_hold, arm6_reapproach, examples/arm6-cell.conf without constant errors) is checked
 * the same way against the daemon's own predicted sigmas (the predictor's DH rows are not
 * this test's), one calibration per cell: its wrist roll (joint 4) is the same at the approach
 * pose and the station, so it never moves and keeps the error it powered on with for every
 * calibration of a cell; only a new cell draws a new one. (Its error also reaches both axes'
 * zeros alike, so the x and y zeros of one calibration are correlated: the interval is then
 * somewhat narrow for the zeros.) The arm's worst station (arm6_worst_hold) is made the
 * planner's choice the same way as the SCARA's: joint 3's limits narrowed to [170, 182] deg,
 * around the worst point's 178.81 deg (s = 0.5206 m, 64.38 um on both axes at the measuring
 * point, 80 mm below the flange), and joint 2's to [5, 25] deg around its 14.65 deg, which
 * leaves the worst point's own curve only (the other shoulder branch reaches q3 = 170 deg at
 * q2 = -76 deg, s = 0.361 m); the planner's optimum is then that stretch's inner end, q3 = 170
 * deg, s = 0.4629 m, 64.01 um: 99.4 % of the worst point's error on each axis (`headcal plan`;
 * judged at the flange, as before 2026-12-17: the same station, 51.50 of 51.69 um), and the
 * approach pose 15 mm further out
 * lies on the same stretch. Each prints the rms ratio (observed error / predicted sd) per
 * quantity. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <json-c/json.h>

#include <headcal/hc_accuracy.h>
#include <headcal/hc_config.h>
#include "hc_sim_session.h"

#include "../harness.h"

#define N_CELLS	   4 /* cells, each with its own sim seed */
#define N_PER_CELL 6 /* calibrations per cell: fresh per-move errors at every move */
#define N_CAL	   (N_CELLS * N_PER_CELL)
#define TRIALS	   20000
#define Z_TAIL	   3.2905 /* standard normal quantile of 1 - 5e-4 */

static const struct hc_cfg_override model[] = {
    /* quick moves, one pair per axis, hold */
    {"sim", "speed_deg_s", "720"},
    {"sim", "accel_deg_s2", "6000"},
    {"cycle", "repeats", "1"},
    {"cycle", "settle_time_s", "0.1"},
    {"can", "heartbeat_timeout_ms", "5000"},
    {"can", "sdo_timeout_ms", "3000"},
    /* no constant errors, no servo scatter: the predictor's model (see above) */
    {"sim", "l2_error_mm", "0"},
    {"sim", "l3_error_mm", "0"},
    {"sim", "head_x_mm", "4.0"},
    {"sim", "head_y_mm", "2.5"},
    {"sim joint q2", "offset_deg", "0"},
    {"sim joint q2", "servo_sigma_deg", "0"},
    {"sim joint q3", "offset_deg", "0"},
    {"sim joint q4", "offset_deg", "0"},
    /* the predictor's side, from the [sim] values */
    {"accuracy", "move_sigma_q2_deg", "0.005"},
    {"accuracy", "move_sigma_q3_deg", "0.005"},
    {"accuracy", "move_sigma_q4_deg", "0.005"},
    {"accuracy", "encoder_bits", "20"},
    {"accuracy", "offset_sigma_deg", "0"},
    {"accuracy", "sensor_noise_um", "0.134164"},
    {"accuracy", "sensor_resolution_um", "0.1"},
    {"accuracy", "angle_x_deg", "0"},
    {"accuracy", "angle_y_deg", "0"},
};
#define NMODEL ((int)(sizeof(model) / sizeof(model[0])))

/* The six-joint arm's cell made the daemon's model: quick moves, one pair per axis, no constant
 * errors, no servo scatter. */
static const struct hc_cfg_override arm6_model[] = {
    {"sim", "speed_deg_s", "720"},
    {"sim", "accel_deg_s2", "6000"},
    {"cycle", "repeats", "1"},
    {"cycle", "settle_time_s", "0.1"},
    {"can", "heartbeat_timeout_ms", "5000"},
    {"sim", "head_x_mm", "4.0"},
    {"sim", "head_y_mm", "2.5"},
    {"sim joint 1", "offset_deg", "0"},
    {"sim joint 2", "offset_deg", "0"},
    {"sim joint 3", "offset_deg", "0"},
    {"sim joint 4", "offset_deg", "0"},
    {"sim joint 5", "offset_deg", "0"},
    {"sim joint 6", "offset_deg", "0"},
    {"sim joint 1", "servo_sigma_deg", "0"},
    {"sim joint 2", "servo_sigma_deg", "0"},
    {"sim joint 3", "servo_sigma_deg", "0"},
    {"sim joint 4", "servo_sigma_deg", "0"},
    {"sim joint 5", "servo_sigma_deg", "0"},
    {"sim joint 6", "servo_sigma_deg", "0"},
};

/* The SCARA's worst station as the planner's choice (see above). */
static const struct hc_cfg_override worst[] = {
    {"joint q3", "min_deg", "125"},
    {"joint q3", "max_deg", "135"},
};

/* The six-joint arm's worst station as the planner's choice (see above). */
static const struct hc_cfg_override arm6_worst[] = {
    {"joint 2", "min_deg", "5"},
    {"joint 2", "max_deg", "25"},
    {"joint 3", "min_deg", "170"},
    {"joint 3", "max_deg", "182"},
};

struct acc_case {
	const char *tag;
	const char *example; /* examples/... */
	const struct hc_cfg_override *model, *extra;
	int n_model, n_extra;
	enum hc_eval_mode mode;
	int n_cells, n_per_cell;
	int predictor; /* 1: hc_accuracy_run's optimum row; 0: the daemon's own sigmas */
};

static struct hc_session *start(const struct acc_case *c, int cell)
{
	char name[64], seed[16], mode[16];
	struct hc_cfg_override ov[8] = {{"sim", "seed", seed}, {"cycle", "mode", mode}};
	int i, n = 2;

	snprintf(name, sizeof(name), "headcal-e2e-acc%s%d", c->tag, cell);
	snprintf(seed, sizeof(seed), "%d", 101 + cell);
	snprintf(mode, sizeof(mode), "%s", hc_eval_mode_name(c->mode));
	for (i = 0; i < c->n_extra && n < 8; i++)
		ov[n++] = c->extra[i];
	return harness_session_of(c->example, name, c->model, c->n_model, ov, n, 120000, NULL, 0);
}

/* Chi-square(k) quantile at the standard normal quantile z (Wilson-Hilferty), divided by k. */
static double chi2_ratio(int k, double z)
{
	double c = 2.0 / (9.0 * k), w = 1 - c + z * sqrt(c);

	return w * w * w;
}

static void run_case(const struct acc_case *cs)
{
	/* e[q][i]: error i of quantity q (tx, ty, zero x, zero y), m; dsig: the daemon's sigma */
	static double e[4][N_CAL], dsig[4][N_CAL];
	static struct hc_accuracy_result pred;
	static const char *const qname[4] = {"tx", "ty", "zero x", "zero y"};
	struct hc_accuracy_cfg acc;
	struct hc_error err = {0};
	const struct hc_acc_row *row;
	double sd[4], r[2], lo, hi, f = 1;
	const char *fs = getenv("E2E_ACC_SIGMA_FACTOR");
	int c, i, k, q, n = 0, n_cal = cs->n_cells * cs->n_per_cell;

	ck_assert(n_cal <= N_CAL);
	if (fs)
		f = atof(fs);
	for (c = 0; c < cs->n_cells; c++) {
		struct hc_session *s = start(cs, c);
		const struct hc_sim_truth *t = hc_session_truth(s);

		if (c == 0 && cs->predictor) {
			/* the predictor on the same derived config the cell and the daemon run */
			const struct hc_config *cfg = hc_session_config(s);
			acc = cfg->accuracy;
			for (k = 0; k < 3; k++)
				acc.move_sigma[k] *= f;
			acc.sensor_noise *= f;
			ck_assert_msg(hc_accuracy_run(&cfg->robot, &cfg->planner, &acc, TRIALS, 1,
						      NULL, NULL, &pred, &err) == 0,
				      "%s", err.msg);
		}
		for (i = 0; i < cs->n_per_cell; i++, n++) {
			struct hc_session_run run = {.mode = (int)cs->mode};
			json_object *res = hc_session_calibrate(s, &run, &err), *axes;

			ck_assert_msg(res != NULL, "%s (logs in %s)", err.msg,
				      hc_session_path(s, "dir"));
			e[0][n] = harness_json_num(res, "offset", "tx_m") - t->head[0];
			e[1][n] = harness_json_num(res, "offset", "ty_m") - t->head[1];
			dsig[0][n] = harness_json_num(res, "offset", "tx_sigma_m");
			dsig[1][n] = harness_json_num(res, "offset", "ty_sigma_m");
			e[2][n] = e[3][n] = NAN;
			ck_assert(json_object_object_get_ex(res, "axes", &axes));
			for (k = 0; k < (int)json_object_array_length(axes); k++) {
				json_object *a = json_object_array_get_idx(axes, (size_t)k);
				for (q = 0; q < t->n_sensors; q++)
					if (!strcmp(t->sensor[q].name,
						    harness_json_str(a, "sensor"))) {
						int ax = t->sensor[q].axis == HC_AXIS_X ? 2 : 3;
						e[ax][n] =
						    harness_json_num(a, "sensor_zero_m", NULL) -
						    t->sensor[q].zero_nominal;
						dsig[ax][n] = harness_json_num(
						    a, "sensor_zero_sigma_m", NULL);
					}
			}
			for (q = 0; q < 4; q++)
				ck_assert_msg(isfinite(e[q][n]), "calibration %d: no %s", n + 1,
					      qname[q]);
			printf("calibration %2d (cell seed %d): tx %+7.3f ty %+7.3f zero x %+7.3f "
			       "zero y %+7.3f um\n",
			       n + 1, t->seed, e[0][n] * 1e6, e[1][n] * 1e6, e[2][n] * 1e6,
			       e[3][n] * 1e6);
			json_object_put(res);
		}
		hc_session_stop(s);
	}

	if (cs->predictor) {
		row = &pred.row[HC_ACC_OPTIMUM * HC_ACC_N_MODES +
				(cs->mode == HC_EVAL_HOLD ? HC_ACC_HOLD : HC_ACC_REAPPROACH)];
		sd[0] = row->t[0].sd;
		sd[1] = row->t[1].sd;
		sd[2] = row->axis[0].sd;
		sd[3] = row->axis[1].sd;
	} else { /* the daemon's own: its first calibration's (the station is the same) */
		row = NULL;
		for (q = 0; q < 4; q++)
			sd[q] = dsig[q][0] * f;
	}
	printf("%s (%s, %s):\n", cs->tag, cs->example, hc_eval_mode_name(cs->mode));
	for (q = 0; q < 4; q++) {
		double ss = 0;
		for (i = 0; i < n_cal; i++)
			ss += e[q][i] * e[q][i];
		printf("%-6s: cell rms %.3f um over %d, %s sd %.3f um", qname[q],
		       sqrt(ss / n_cal) * 1e6, n_cal, row ? "predictor" : "daemon's", sd[q] * 1e6);
		if (row)
			printf(" (bias %+.3f)",
			       (q < 2 ? row->t[q].bias : row->axis[q - 2].bias) * 1e6);
		printf(", daemon's sigma %.3f um, ratio %.3f\n", dsig[q][0] * 1e6,
		       sqrt(ss / n_cal) / sd[q]);
	}
	lo = chi2_ratio(2 * n_cal, -Z_TAIL);
	hi = chi2_ratio(2 * n_cal, Z_TAIL);
	for (k = 0; k < 2; k++) {
		double s2 = 0;
		for (q = 2 * k; q < 2 * k + 2; q++)
			for (i = 0; i < n_cal; i++)
				s2 += (e[q][i] / sd[q]) * (e[q][i] / sd[q]);
		r[k] = s2 / (2 * n_cal);
		printf("%s: mean (error / predicted sd)^2 = %.3f (rms ratio %.3f), "
		       "interval [%.3f, %.3f] for %d values\n",
		       k ? "sensor zeros" : "head offset", r[k], sqrt(r[k]), lo, hi, 2 * n_cal);
	}
	ck_assert_msg(r[0] >= lo && r[0] <= hi,
		      "head offset: mean (error/sd)^2 %.3f outside [%.3f, %.3f]", r[0], lo, hi);
	ck_assert_msg(r[1] >= lo && r[1] <= hi,
		      "sensor zeros: mean (error/sd)^2 %.3f outside [%.3f, %.3f]", r[1], lo, hi);
}

START_TEST(agrees_with_predictor)
{
	const struct acc_case c = {"", "cell.conf",  model,   NULL,	  NMODEL,
				   0,  HC_EVAL_HOLD, N_CELLS, N_PER_CELL, 1};
	run_case(&c);
}
END_TEST

START_TEST(scara_reapproach)
{
	const struct acc_case c = {"r", "cell.conf",	    model, NULL, NMODEL,
				   0,	HC_EVAL_REAPPROACH, 2,	   4,	 1};
	run_case(&c);
}
END_TEST

START_TEST(scara_worst_hold)
{
	const struct acc_case c = {"wh", "cell.conf",  model, worst, NMODEL,
				   2,	 HC_EVAL_HOLD, 2,     4,     1};
	run_case(&c);
}
END_TEST

START_TEST(scara_worst_reapproach)
{
	const struct acc_case c = {"wr", "cell.conf",	     model, worst, NMODEL,
				   2,	 HC_EVAL_REAPPROACH, 2,	    4,	   1};
	run_case(&c);
}
END_TEST

START_TEST(arm6_hold)
{
	const struct acc_case c = {"ah",
				   "arm6-cell.conf",
				   arm6_model,
				   NULL,
				   (int)(sizeof(arm6_model) / sizeof(arm6_model[0])),
				   0,
				   HC_EVAL_HOLD,
				   8,
				   1,
				   0};
	run_case(&c);
}
END_TEST

START_TEST(arm6_reapproach)
{
	const struct acc_case c = {"ar",
				   "arm6-cell.conf",
				   arm6_model,
				   NULL,
				   (int)(sizeof(arm6_model) / sizeof(arm6_model[0])),
				   0,
				   HC_EVAL_REAPPROACH,
				   8,
				   1,
				   0};
	run_case(&c);
}
END_TEST

START_TEST(arm6_worst_hold)
{
	const struct acc_case c = {"awh",
				   "arm6-cell.conf",
				   arm6_model,
				   arm6_worst,
				   (int)(sizeof(arm6_model) / sizeof(arm6_model[0])),
				   (int)(sizeof(arm6_worst) / sizeof(arm6_worst[0])),
				   HC_EVAL_HOLD,
				   8,
				   1,
				   0};
	run_case(&c);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("e2e_accuracy");
	struct {
		const char *name;
		const TTest *test;
	} cases[] = {{"agrees_with_predictor", agrees_with_predictor},
		     {"scara_reapproach", scara_reapproach},
		     {"scara_worst_hold", scara_worst_hold},
		     {"scara_worst_reapproach", scara_worst_reapproach},
		     {"arm6_hold", arm6_hold},
		     {"arm6_reapproach", arm6_reapproach},
		     {"arm6_worst_hold", arm6_worst_hold}};
	struct hc_error err = {0};
	SRunner *sr;
	size_t i;
	int failed;

	setvbuf(stdout, NULL, _IOLBF, 0); /* the figures survive a failing check */
	if (hc_sim_private_net(&err) < 0) {
		fprintf(stderr, "e2e: %s\n", err.msg);
		return EXIT_FAILURE;
	}
	for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		TCase *tc = tcase_create(cases[i].name);
		tcase_add_test(tc, cases[i].test);
		suite_add_tcase(s, tc);
	}
	sr = srunner_create(s);
	srunner_run_all(sr, CK_ENV);
	failed = srunner_ntests_failed(sr);
	srunner_free(sr);
	return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
