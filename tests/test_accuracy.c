/* The accuracy predictor: determinism, exactness without errors, the patent's point against the
 * worst one, statistics against their analytic values, the 4-point solve, [accuracy] config,
 * the JSON shape, and the CLI's exit codes. */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <json-c/json.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <headcal/hc_accuracy.h>
#include <headcal/hc_eval.h>
#include "hc_cli.h"
#include "hc_eval_input.h"
#include <headcal/hc_ini.h>
#include <headcal/hc_kin.h>
#include <headcal/hc_plan.h>
#include <headcal/hc_robot.h>

#define DEG (M_PI / 180.0)
#define UM  1e-6

/* The worked example of docs/method.md. */
static const char *worked =
    "[robot]\nname = scara1\nkinematics = scara\nl2_m = 0.30\nl3_m = 0.20\n"
    "[joint q2]\nmin_deg = -140\nmax_deg = 140\nerror_deg = 0.01\n"
    "[joint q3]\nmin_deg = -150\nmax_deg = 150\nerror_deg = 0.01\n"
    "[planner]\nmetric = patent\nsingularity_margin_deg = 5\nreach_margin_m = 0\n"
    "[tool]\nx_m = 0.030\ny_m = 0.010\n";

struct setup {
	struct hc_robot r;
	struct hc_planner_cfg p;
	struct hc_accuracy_cfg m;
};

static int parse(const char *text, struct setup *s, struct hc_error *err)
{
	struct hc_ini *ini;
	int rc;

	hc_error_clear(err);
	ini = hc_ini_parse("t.conf", text, strlen(text), err);
	if (!ini)
		return err->code ? err->code : -EINVAL;
	rc = hc_robot_parse(ini, &s->r, &s->p, err);
	if (rc == 0)
		rc = hc_accuracy_parse(ini, &s->m, err);
	if (rc == 0)
		rc = hc_ini_check_all_used(ini, err);
	hc_ini_destroy(ini);
	return rc;
}

static void load(const char *text, struct setup *s)
{
	struct hc_error err;
	ck_assert_msg(parse(text, s, &err) == 0, "%s", err.msg);
}

static struct hc_accuracy_result *run(const struct setup *s, int trials, uint64_t seed)
{
	struct hc_accuracy_result *res = calloc(1, sizeof(*res));
	struct hc_error err;
	int rc;

	hc_error_clear(&err);
	rc = hc_accuracy_run(&s->r, &s->p, &s->m, trials, seed, NULL, NULL, res, &err);
	ck_assert_msg(rc == 0, "run: %d %s", rc, err.msg);
	ck_assert_int_eq(res->n_rows, HC_ACC_MAX_ROWS);
	return res;
}

static const struct hc_acc_row *row(const struct hc_accuracy_result *res, enum hc_acc_station st,
				    enum hc_acc_mode mode)
{
	const struct hc_acc_row *r = &res->row[st * HC_ACC_N_MODES + mode];
	ck_assert_int_eq(r->method, HC_ACC_ROTATION);
	ck_assert_int_eq(r->station, st);
	ck_assert_int_eq(r->mode, mode);
	return r;
}

static void no_errors(struct hc_accuracy_cfg *m)
{
	memset(m->move_sigma, 0, sizeof(m->move_sigma));
	m->encoder_bits = 0;
	m->offset_sigma = 0;
	m->sensor_noise = 0;
	m->sensor_resolution = 0;
	m->touch = 0;
}

START_TEST(same_seed_same_numbers)
{
	struct setup s;
	struct hc_accuracy_result *a, *b, *c;
	int i;

	load(worked, &s);
	s.m.offset_sigma = 0.01 * DEG;
	a = run(&s, 300, 7);
	b = run(&s, 300, 7);
	c = run(&s, 300, 8);
	for (i = 0; i < a->n_rows; i++) {
		ck_assert(memcmp(&a->row[i], &b->row[i], sizeof(a->row[i])) == 0);
		ck_assert(a->row[i].head_offset.mean != c->row[i].head_offset.mean);
	}
	/* a trial's numbers depend only on (seed, trial): the first 100 of 300 are the 100 */
	free(c);
	c = run(&s, 100, 7);
	ck_assert(c->row[0].head_offset.max <= a->row[0].head_offset.max);
	free(a);
	free(b);
	free(c);
}
END_TEST

START_TEST(exact_without_errors)
{
	static const double angles[][2] = {{0, 0}, {30, -20}, {-90, 45}};
	struct setup s;
	size_t k;
	int i;

	for (k = 0; k < sizeof(angles) / sizeof(angles[0]); k++) {
		struct hc_accuracy_result *res;

		load(worked, &s);
		no_errors(&s.m);
		s.m.angle[0] = angles[k][0] * DEG;
		s.m.angle[1] = angles[k][1] * DEG;
		res = run(&s, 50, 3);
		for (i = 0; i < res->n_rows; i++) {
			ck_assert_msg(res->row[i].head_offset.max < 1e-12, "row %d head %g", i,
				      res->row[i].head_offset.max);
			if (res->row[i].method == HC_ACC_ROTATION) {
				ck_assert_msg(res->row[i].axis_position.max < 1e-12,
					      "row %d axis %g", i, res->row[i].axis_position.max);
				ck_assert(res->row[i].half_diff[0].max < 1e-12);
				ck_assert(res->row[i].half_diff[1].max < 1e-12);
			} else {
				ck_assert(res->row[i].point.max < 1e-12);
			}
		}
		/* the stations carry the configured end-link angle */
		for (i = 0; i < HC_ACC_N_STATIONS; i++) {
			const double *q = res->stations.st[i][1].q;
			ck_assert_double_eq_tol(
			    remainder(q[1] + q[2] + q[3] - s.m.angle[1], 2 * M_PI), 0, 1e-12);
		}
		free(res);
	}
}
END_TEST

/* docs/method.md, care point 6: the point choice buys the axis position; the head offset does not
 * care in hold mode and does in reapproach mode. Default error model. */
START_TEST(optimum_beats_worst)
{
	struct setup s;
	struct hc_accuracy_result *res;
	const struct hc_acc_row *oh, *wh, *mh, *orp, *wr;

	load(worked, &s);
	res = run(&s, 4000, 1);
	oh = row(res, HC_ACC_OPTIMUM, HC_ACC_HOLD);
	wh = row(res, HC_ACC_WORST, HC_ACC_HOLD);
	mh = row(res, HC_ACC_MIDDLE, HC_ACC_HOLD);
	orp = row(res, HC_ACC_OPTIMUM, HC_ACC_REAPPROACH);
	wr = row(res, HC_ACC_WORST, HC_ACC_REAPPROACH);
	/* the stations are the planner's: the optimum at x* = 0.499543 m */
	ck_assert_double_eq_tol(fabs(res->stations.st[HC_ACC_OPTIMUM][0].s), 0.499543, 1e-6);
	ck_assert_double_eq_tol(fabs(res->stations.st[HC_ACC_WORST][0].s), 0.22361, 1e-5);
	ck_assert_msg(wh->axis_position.mean > 5 * oh->axis_position.mean, "axis %g vs %g um",
		      wh->axis_position.mean / UM, oh->axis_position.mean / UM);
	ck_assert(wh->axis_position.p95 > 5 * oh->axis_position.p95);
	ck_assert(mh->axis_position.mean > 2 * oh->axis_position.mean);
	/* hold: the head offset hardly depends on the station */
	ck_assert_msg(wh->head_offset.mean < 1.3 * oh->head_offset.mean, "hold %g vs %g um",
		      wh->head_offset.mean / UM, oh->head_offset.mean / UM);
	/* reapproach: it does */
	ck_assert_msg(wr->head_offset.mean > 4 * orp->head_offset.mean, "reapproach %g vs %g um",
		      wr->head_offset.mean / UM, orp->head_offset.mean / UM);
	/* and the 4-point method is far worse than the rotation at the optimum */
	ck_assert(res->row[HC_ACC_FOUR_POINT_ROW].head_offset.mean > 3 * oh->head_offset.mean);
	free(res);
}
END_TEST

/* Only sensor noise sigma: each half-difference and half-sum has spread sigma/sqrt(2); the
 * head offset error |t_est - t| at end-link angles 0 is Rayleigh with that scale. */
START_TEST(sensor_noise_statistics)
{
	const int n = 20000;
	const double sigma = 0.3 * UM, sh = sigma / sqrt(2);
	struct setup s;
	struct hc_accuracy_result *res;
	int k, a;

	load(worked, &s);
	no_errors(&s.m);
	s.m.sensor_noise = sigma;
	res = run(&s, n, 11);
	for (k = 0; k < HC_ACC_N_ROTATION_ROWS; k++) {
		const struct hc_acc_row *r = &res->row[k];
		for (a = 0; a < 2; a++) {
			/* the sd of a sample sd is sd / sqrt(2 (n - 1)): 0.5 %; allow 4 of those */
			ck_assert_msg(fabs(r->half_diff[a].sd / sh - 1) < 4 / sqrt(2.0 * n),
				      "row %d axis %d: sd %g um, expected %g um", k, a,
				      r->half_diff[a].sd / UM, sh / UM);
			ck_assert(fabs(r->half_diff[a].bias) < 4 * sh / sqrt(n));
			ck_assert(fabs(r->axis[a].sd / sh - 1) < 4 / sqrt(2.0 * n));
		}
		/* Rayleigh mean sh sqrt(pi/2); its relative sd is 0.52 / sqrt(n) */
		ck_assert_msg(fabs(r->head_offset.mean / (sh * sqrt(M_PI / 2)) - 1) <
				  4 * 0.523 / sqrt(n),
			      "row %d: mean %g um", k, r->head_offset.mean / UM);
		/* and its 95th percentile sh sqrt(-2 ln 0.05) */
		ck_assert(fabs(r->head_offset.p95 / (sh * sqrt(-2 * log(0.05))) - 1) < 0.03);
	}
	free(res);
}
END_TEST

/* Only the q3 per-move error: in hold mode the half-sum's spread on x0 is the analytic on-axis
 * error l2 l3 |sin q3| / x * sigma at each station (docs/method.md, care point 1). */
START_TEST(axis_error_is_the_analytic_one)
{
	const int n = 20000;
	const double sigma = 0.005 * DEG;
	struct setup s;
	struct hc_accuracy_result *res;
	int k;

	load(worked, &s);
	no_errors(&s.m);
	s.m.move_sigma[1] = sigma;
	res = run(&s, n, 5);
	for (k = 0; k < HC_ACC_N_STATIONS; k++) {
		const struct hc_acc_row *r = row(res, k, HC_ACC_HOLD);
		const struct hc_acc_row *rr = row(res, k, HC_ACC_REAPPROACH);
		const struct hc_station *st = &res->stations.st[k][0];
		double expect = hc_scara_axis_error_at(&s.r, fabs(st->s), sigma);

		ck_assert_msg(fabs(r->axis[0].sd / expect - 1) < 4 / sqrt(2.0 * n),
			      "%s: sd %g um, expected %g um", hc_acc_station_name(k),
			      r->axis[0].sd / UM, expect / UM);
		/* reapproach averages two independent arm errors, and the turn is no longer exact:
		 * q3 turns the end link too, which moves the half-sum on x0 by ty (e3' - e3) / 2;
		 * the cross terms cancel, leaving (k^2 + ty^2) sigma^2 / 2 */
		expect = sqrt((expect * expect + pow(s.r.tool[1] * sigma, 2)) / 2);
		ck_assert_msg(fabs(rr->axis[0].sd / expect - 1) < 4 / sqrt(2.0 * n),
			      "%s reapproach: sd %g um, expected %g um", hc_acc_station_name(k),
			      rr->axis[0].sd / UM, expect / UM);
		/* hold cancels the arm's position error in the half-difference: what is left is
		 * the end link's orientation error e3 seen through the head, ty e3 on x0 */
		ck_assert_msg(fabs(r->half_diff[0].sd / (s.r.tool[1] * sigma) - 1) <
				  4 / sqrt(2.0 * n),
			      "%s hold: half-difference sd %g um", hc_acc_station_name(k),
			      r->half_diff[0].sd / UM);
	}
	free(res);
}
END_TEST

/* The daemon's own predicted uncertainty (hc_eval_predict) describes the same measurement: with
 * no constant offsets the Monte Carlo's spreads agree with it at every station and mode. What
 * the prediction leaves out (encoder quantisation, rounding as noise, second-order terms) stays
 * within a few per cent for these errors. */
START_TEST(agrees_with_the_daemons_prediction)
{
	struct setup s;
	struct hc_accuracy_result *res;
	int k, a;

	load(worked, &s);
	res = run(&s, 20000, 9);
	for (k = 0; k < HC_ACC_N_ROTATION_ROWS; k++) {
		const struct hc_acc_row *r = &res->row[k];
		for (a = 0; a < 2; a++) {
			ck_assert_msg(fabs(r->t[a].sd / r->predicted_t[a] - 1) < 0.06,
				      "row %d t%c: MC %g um, predicted %g um", k, "xy"[a],
				      r -> t[a].sd / UM, r->predicted_t[a] / UM);
			ck_assert_msg(fabs(r->axis[a].sd / r->predicted_axis[a] - 1) < 0.06,
				      "row %d axis %c: MC %g um, predicted %g um", k, "xy"[a],
				      r -> axis[a].sd / UM, r->predicted_axis[a] / UM);
			ck_assert(fabs(r->half_diff[a].sd / r->predicted_half_diff[a] - 1) < 0.06);
		}
	}
	free(res);
}
END_TEST

/* --- DH chains: the six-joint arms of examples/ --- */

static char *slurp_example(const char *name)
{
	char path[512];
	FILE *f;
	char *text;
	long n;

	snprintf(path, sizeof(path), "%s/examples/%s", HEADCAL_SOURCE_DIR, name);
	f = fopen(path, "rb");
	ck_assert_msg(f != NULL, "%s", path);
	fseek(f, 0, SEEK_END);
	n = ftell(f);
	rewind(f);
	text = calloc(1, (size_t)n + 1);
	ck_assert_int_eq(fread(text, 1, (size_t)n, f), (size_t)n);
	fclose(f);
	return text;
}

static void load_example(const char *name, struct setup *s)
{
	char *text = slurp_example(name);
	load(text, s);
	free(text);
}

/* The chain's Monte Carlo (true kinematics, the daemon's evaluation) against the daemon's
 * predicted uncertainty from the same model, every station and mode, as for the SCARA: with a
 * tool z offset (80 mm in both examples) the head's Jacobian at both readings is what makes
 * them agree (hc_eval_station_fill_turn), and the encoders' quantisation is in. */
static void chain_agrees(const char *example)
{
	struct setup s;
	struct hc_accuracy_result *res;
	int k, a;

	load_example(example, &s);
	ck_assert_int_eq(s.r.kind, HC_KIN_DH);
	ck_assert(s.r.tool[2] != 0);
	res = run(&s, 10000, 5);
	for (k = 0; k < HC_ACC_N_ROTATION_ROWS; k++) {
		const struct hc_acc_row *r = &res->row[k];
		for (a = 0; a < 2; a++) {
			ck_assert_msg(fabs(r->t[a].sd / r->predicted_t[a] - 1) < 0.06,
				      "%s row %d t%c: MC %g um, predicted %g um", example, k,
				      "xy"[a], r -> t[a].sd / UM, r->predicted_t[a] / UM);
			ck_assert_msg(fabs(r->axis[a].sd / r->predicted_axis[a] - 1) < 0.06,
				      "%s row %d axis %c: MC %g um, predicted %g um", example, k,
				      "xy"[a], r -> axis[a].sd / UM, r->predicted_axis[a] / UM);
			ck_assert_msg(
			    fabs(r->half_diff[a].sd / r->predicted_half_diff[a] - 1) < 0.06,
			    "%s row %d half-difference %c: MC %g um, predicted %g um", example, k,
			    "xy"[a], r -> half_diff[a].sd / UM, r->predicted_half_diff[a] / UM);
			/* no bias: the handedness of a down-pointing flange is undone */
			ck_assert_msg(fabs(r->t[a].bias) < 5 * r->t[a].sd / sqrt(10000.0),
				      "%s row %d t%c bias %g um", example, k, "xy"[a],
				      r -> t[a].bias / UM);
		}
	}
	free(res);
}

/* For a SCARA the head's Jacobians at both readings give what hc_eval_station_fill gives
 * (the turn reverses the whole head offset); for arm6's 80 mm tool z they do not. */
START_TEST(station_fill_turn)
{
	struct setup s;
	struct hc_eval_station a, b;
	double q[HC_MAX_JOINTS] = {0.01, -0.3, 1.1, 0.4}, q1[HC_MAX_JOINTS], Ja[24], J0[24], J1[24];
	const double dir[3] = {0.6, 0.8, 0};
	int j, differ = 0;

	load(worked, &s);
	memcpy(q1, q, sizeof(q1));
	q1[HC_Q4] += M_PI;
	hc_scara_jacobian(&s.r, q, (const double[3]){0, 0, 0}, Ja);
	hc_scara_jacobian(&s.r, q, s.r.tool, J0);
	hc_scara_jacobian(&s.r, q1, s.r.tool, J1);
	hc_eval_station_fill(&a, &s.r, Ja, J0, dir, 1e-7);
	hc_eval_station_fill_turn(&b, &s.r, J0, J1, dir, 1e-7);
	for (j = 0; j < 4; j++) {
		ck_assert_double_eq_tol(a.ja[j], b.ja[j], 1e-15);
		ck_assert_double_eq_tol(a.jt[j], b.jt[j], 1e-15);
		ck_assert_double_eq(a.sigma_q[j], b.sigma_q[j]);
	}
	load_example("arm6.conf", &s);
	q[0] = 0.3, q[1] = -0.4, q[2] = 2.2, q[3] = 0.1, q[4] = 1.0, q[5] = -1.5;
	memcpy(q1, q, sizeof(q1));
	q1[5] += M_PI;
	hc_robot_jacobian(&s.r, q, Ja);
	hc_dh_jacobian(&s.r, q, s.r.tool, J0);
	hc_dh_jacobian(&s.r, q1, s.r.tool, J1);
	hc_eval_station_fill(&a, &s.r, Ja, J0, dir, 1e-7);
	hc_eval_station_fill_turn(&b, &s.r, J0, J1, dir, 1e-7);
	for (j = 0; j < 5; j++)
		differ += fabs(a.ja[j] - b.ja[j]) > 1e-3;
	ck_assert_int_gt(differ, 0);
}
END_TEST

START_TEST(chain_agrees_with_the_daemons_prediction)
{
	chain_agrees("arm6.conf");
	chain_agrees("ur5.conf");
}
END_TEST

/* The IRB 120's x0 stretch is short and joint 2's limit keeps the head from touching any
 * point of it from the four end-link angles: the run goes on without the 4-point row, says
 * why, and its rotation rows still agree with the daemon's prediction. */
START_TEST(no_four_point_on_the_irb120)
{
	struct setup s;
	struct hc_accuracy_result *res = calloc(1, sizeof(*res));
	struct hc_error err;
	int k, a;

	load_example("irb120.conf", &s);
	hc_error_clear(&err);
	ck_assert_msg(hc_accuracy_run(&s.r, &s.p, &s.m, 4000, 3, NULL, NULL, res, &err) == 0, "%s",
		      err.msg);
	ck_assert_int_eq(res->n_rows, HC_ACC_N_ROTATION_ROWS);
	ck_assert(res->stations.four_point_impossible);
	ck_assert_msg(strstr(res->stations.four_point_why, "4-point method: ") &&
			  strstr(res->stations.four_point_why, "joint"),
		      "%s", res->stations.four_point_why);
	for (k = 0; k < HC_ACC_N_ROTATION_ROWS; k++) {
		ck_assert_int_eq(res->row[k].method, HC_ACC_ROTATION);
		for (a = 0; a < 2; a++)
			ck_assert_msg(fabs(res->row[k].t[a].sd / res->row[k].predicted_t[a] - 1) <
					  0.08,
				      "row %d t%c: MC %g um, predicted %g um", k, "xy"[a],
				      res -> row[k].t[a].sd / UM, res->row[k].predicted_t[a] / UM);
	}
	free(res);
}
END_TEST

/* Without errors a chain's rows are exact, at end-link angles 0/0 and 30/-20 deg, and every
 * station is the planner's (optimum, worst) or admissible on the optimum's branch (middle). */
START_TEST(chain_exact_and_stations)
{
	static const double angles[][2] = {{0, 0}, {30, -20}};
	struct setup s;
	size_t k;
	int i, a;

	for (k = 0; k < sizeof(angles) / sizeof(angles[0]); k++) {
		struct hc_accuracy_result *res;
		struct hc_axis_plan *p = calloc(1, sizeof(*p));
		struct hc_error err;

		load_example("arm6.conf", &s);
		no_errors(&s.m);
		s.m.move_chain = 0;
		s.m.move_chain_set = 1;
		s.m.angle[0] = angles[k][0] * DEG;
		s.m.angle[1] = angles[k][1] * DEG;
		res = run(&s, 30, 3);
		for (i = 0; i < res->n_rows; i++) {
			ck_assert_msg(res->row[i].head_offset.max < 1e-9, "row %d head %g", i,
				      res->row[i].head_offset.max);
			if (res->row[i].method == HC_ACC_ROTATION) {
				ck_assert_msg(res->row[i].axis_position.max < 1e-9,
					      "row %d axis %g", i, res->row[i].axis_position.max);
				ck_assert(res->row[i].half_diff[0].max < 1e-9);
				ck_assert(res->row[i].half_diff[1].max < 1e-9);
			} else {
				ck_assert(res->row[i].point.max < 1e-9);
			}
		}
		for (a = 0; a < 2; a++) {
			const struct hc_station *mid = &res->stations.st[HC_ACC_MIDDLE][a];
			struct hc_station st;
			int adm = 0;

			ck_assert_int_eq(hc_plan_chain(&s.r, &s.p, (enum hc_axis)a, p, &err), 0);
			ck_assert_double_eq_tol(res->stations.st[HC_ACC_OPTIMUM][a].s, p->optimum.s,
						1e-12);
			ck_assert_double_eq_tol(res->stations.st[HC_ACC_WORST][a].s, p->worst.s,
						1e-12);
			ck_assert(strstr(mid->decided_by, "middle of the admissible stretch"));
			ck_assert_int_eq(hc_chain_station(&s.r, &s.p, (enum hc_axis)a, mid->s,
							  mid->q, &st, &adm, NULL, 0),
					 0);
			ck_assert(adm);
			for (i = 0; i < HC_ACC_N_STATIONS; i++) {
				/* the end-link angle as the daemon reads it */
				double T[16];
				hc_dh_fk(&s.r, res->stations.st[i][a].q, T);
				ck_assert_double_eq_tol(
				    remainder(atan2(T[1], T[0]) - s.m.angle[a], 2 * M_PI), 0, 1e-9);
			}
		}
		free(p);
		free(res);
	}
}
END_TEST

/* The patent's point on a six-joint arm (default model, the [joint] errors): the axis position
 * is better at the optimum than at the worst point, the 4-point method worse than the rotation
 * at the optimum. */
/* A six-joint arm in reapproach mode: the wrist roll the approach does not move keeps its
 * error through the reapproaches. The predictor's reapproach rows are the daemon's own
 * prediction (hcd_compute's builder, hc_eval_input_station, on the approach pose as headcald
 * finds it for examples/arm6-cell.conf's approach_mm = -15: the station's branch continued
 * along the axis), as its hold rows are; the held joint changes that prediction (the test can
 * fail), and the Monte Carlo, which keeps the held joint's error, agrees with it. */
START_TEST(chain_reapproach_is_the_daemons)
{
	const double approach_m = -0.015, noise = 0.2 * UM;
	struct setup s;
	struct hc_acc_stations st;
	struct hc_accuracy_result *res;
	struct hc_error err;
	int k, a, mode, changed = 0;

	load_example("arm6.conf", &s);
	no_errors(&s.m);
	s.m.sensor_noise = noise;
	s.m.move_chain_set = 0; /* every joint's [joint N] error, as the daemon reads it */
	hc_error_clear(&err);
	ck_assert_msg(hc_accuracy_stations(&s.r, &s.p, &s.m, &st, &err) == 0, "%s", err.msg);
	res = run(&s, 10000, 11);
	for (k = 0; k < HC_ACC_N_STATIONS; k++) {
		static struct hc_eval_input in, fresh;
		const double *qf[2] = {st.st[k][0].q, st.st[k][1].q};
		double theta[2];
		const int n_pairs[2] = {1, 1};
		int hand;

		ck_assert_int_eq(
		    hc_eval_input_begin(&in, &s.r, HC_EVAL_REAPPROACH, qf, &hand, &err), 0);
		ck_assert_int_eq(hand, -1); /* the flange faces down */
		for (a = 0; a < 2; a++) {
			const struct hc_station *o = &st.st[k][a];
			double q1[HC_MAX_JOINTS], qa[HC_MAX_JOINTS];
			struct hc_station ap;
			int adm = 0, n = s.r.n_joints;

			memcpy(q1, o->q, sizeof(q1));
			q1[n - 1] = o->q_turned;
			/* headcald's approach pose (hc_approach_pose) */
			ck_assert_int_eq(hc_chain_station(&s.r, &s.p, (enum hc_axis)a,
							  o->s - (o->s < 0 ? -1 : 1) * approach_m,
							  o->q, &ap, &adm, NULL, 0),
					 0);
			memcpy(qa, ap.q, sizeof(qa));
			qa[n - 1] = o->q[n - 1];
			hc_eval_input_station(&in, &s.r, a, o->q, q1, o->q, qa, noise);
			ck_assert_msg(in.axis[a].station.held_mask == 1u << 3,
				      "%s %c: held 0x%x, the wrist roll expected",
				      hc_acc_station_name(k), "xy"[a],
				      in.axis[a].station.held_mask);
			theta[a] = hc_eval_end_angle(&s.r, o->q);
		}
		fresh = in;
		fresh.axis[0].station.held_mask = fresh.axis[1].station.held_mask = 0;
		for (mode = 0; mode < HC_ACC_N_MODES; mode++) {
			const struct hc_acc_row *r = row(res, k, (enum hc_acc_mode)mode);
			const enum hc_eval_mode em = mode ? HC_EVAL_REAPPROACH : HC_EVAL_HOLD;
			struct hc_eval_station es[2] = {in.axis[0].station, in.axis[1].station};
			struct hc_eval_station ef[2] = {fresh.axis[0].station,
							fresh.axis[1].station};
			struct hc_eval_prediction pd, pf;

			hc_eval_predict(em, es, n_pairs, theta, &pd);
			hc_eval_predict(em, ef, n_pairs, theta, &pf);
			for (a = 0; a < 2; a++) {
				ck_assert_msg(fabs(r->predicted_t[a] / pd.t[a] - 1) < 1e-6,
					      "%s %s t%c: predictor %g um, daemon %g um",
					      hc_acc_station_name(k), hc_acc_mode_name(mode),
					      "xy"[a], r -> predicted_t[a] / UM, pd.t[a] / UM);
				ck_assert_msg(fabs(r->predicted_axis[a] / pd.zero[a] - 1) < 1e-6,
					      "%s %s zero %c: predictor %g um, daemon %g um",
					      hc_acc_station_name(k), hc_acc_mode_name(mode),
					      "xy"[a], r -> predicted_axis[a] / UM,
					      pd.zero[a] / UM);
				ck_assert_msg(fabs(r->t[a].sd / r->predicted_t[a] - 1) < 0.06,
					      "%s %s t%c: MC %g um, predicted %g um",
					      hc_acc_station_name(k), hc_acc_mode_name(mode),
					      "xy"[a], r -> t[a].sd / UM, r->predicted_t[a] / UM);
				ck_assert_msg(fabs(r->axis[a].sd / r->predicted_axis[a] - 1) < 0.06,
					      "%s %s zero %c: MC %g um, predicted %g um",
					      hc_acc_station_name(k), hc_acc_mode_name(mode),
					      "xy"[a], r -> axis[a].sd / UM,
					      r->predicted_axis[a] / UM);
				if (mode == HC_ACC_REAPPROACH &&
				    (fabs(pf.t[a] / pd.t[a] - 1) > 0.05 ||
				     fabs(pf.zero[a] / pd.zero[a] - 1) > 0.05))
					changed++;
			}
		}
	}
	ck_assert_msg(changed > 0, "the held wrist roll changes no reapproach prediction by 5 %%");
	free(res);
}
END_TEST

START_TEST(chain_optimum_beats_worst)
{
	struct setup s;
	struct hc_accuracy_result *res;
	const struct hc_acc_row *oh, *wh;

	load_example("arm6.conf", &s);
	res = run(&s, 4000, 2);
	oh = row(res, HC_ACC_OPTIMUM, HC_ACC_HOLD);
	wh = row(res, HC_ACC_WORST, HC_ACC_HOLD);
	ck_assert_msg(wh->axis_position.p95 > 2 * oh->axis_position.p95, "%g vs %g",
		      wh->axis_position.p95 / UM, oh->axis_position.p95 / UM);
	ck_assert(res->row[HC_ACC_FOUR_POINT_ROW].head_offset.p95 > 2 * oh->head_offset.p95);
	free(res);
}
END_TEST

START_TEST(four_point_solve)
{
	const double t[2] = {0.03, -0.012}, P[2] = {0.31, 0.07};
	double c[4][2], th[4], te[2], Pe[2];
	int i;

	for (i = 0; i < 4; i++) {
		th[i] = 0.3 + i * M_PI / 2;
		c[i][0] = P[0] - (cos(th[i]) * t[0] - sin(th[i]) * t[1]);
		c[i][1] = P[1] - (sin(th[i]) * t[0] + cos(th[i]) * t[1]);
	}
	ck_assert_int_eq(hc_four_point_solve(4, (const double(*)[2])c, th, te, Pe), 0);
	ck_assert_double_eq_tol(te[0], t[0], 1e-14);
	ck_assert_double_eq_tol(te[1], t[1], 1e-14);
	ck_assert_double_eq_tol(Pe[0], P[0], 1e-14);
	ck_assert_double_eq_tol(Pe[1], P[1], 1e-14);
	/* a flange error e at one pose moves the estimate by e / 4 per coordinate of P */
	c[0][0] += 4e-6;
	ck_assert_int_eq(hc_four_point_solve(4, (const double(*)[2])c, th, te, Pe), 0);
	ck_assert_double_eq_tol(Pe[0] - P[0], 1e-6, 1e-12);
	for (i = 0; i < 4; i++)
		th[i] = 0.3;
	ck_assert_int_eq(hc_four_point_solve(4, (const double(*)[2])c, th, te, Pe), -EDOM);
}
END_TEST

START_TEST(config_section)
{
	struct setup s;
	struct hc_error err;
	char text[2048];

	load(worked, &s);
	ck_assert_double_eq_tol(s.m.move_sigma[0], 0.005 * DEG, 1e-18);
	ck_assert_double_eq_tol(s.m.move_sigma[2], 0.005 * DEG, 1e-18);
	ck_assert_int_eq(s.m.encoder_bits, 20);
	ck_assert_double_eq_tol(s.m.sensor_noise, 0.3e-6, 1e-18);
	ck_assert_double_eq_tol(s.m.sensor_resolution, 1e-6, 1e-18);
	ck_assert_double_eq(s.m.offset_sigma, 0);
	ck_assert_double_eq(s.m.angle[0], 0);
	ck_assert_int_eq(s.m.trials, 20000);
	ck_assert_int_eq(s.m.seed, 1);
	{
		struct hc_accuracy_cfg d;
		hc_accuracy_defaults(&d);
		ck_assert(memcmp(&d, &s.m, sizeof(d)) == 0);
	}
	snprintf(text, sizeof(text),
		 "%s[accuracy]\nmove_sigma_q3_deg = 0.002\nsensor_noise_um = 0.1\n"
		 "angle_y_deg = 90\ntrials = 500\n",
		 worked);
	load(text, &s);
	ck_assert_double_eq_tol(s.m.move_sigma[1], 0.002 * DEG, 1e-18);
	ck_assert_double_eq_tol(s.m.sensor_noise, 0.1e-6, 1e-18);
	ck_assert_double_eq_tol(s.m.angle[1], M_PI / 2, 1e-15);
	ck_assert_int_eq(s.m.trials, 500);
	snprintf(text, sizeof(text), "%s[accuracy]\nsensor_noise_um = -1\n", worked);
	ck_assert_int_lt(parse(text, &s, &err), 0);
	ck_assert_msg(strstr(err.msg, "t.conf:22: [accuracy] sensor_noise_um = -1 is out of range"),
		      "%s", err.msg);
	snprintf(text, sizeof(text), "%s[accuracy]\nnoise = 1\n", worked);
	ck_assert_int_lt(parse(text, &s, &err), 0);
	ck_assert_msg(strstr(err.msg, "t.conf:22: [accuracy] unknown key 'noise'"), "%s", err.msg);
	{
		/* a chain's per-move sigma: absent, not printed (a printed default read back would
		 * replace the joints' own errors); given, printed and read back */
		char *buf = NULL;
		size_t len = 0;
		FILE *f;

		load(worked, &s);
		ck_assert_int_eq(s.m.move_chain_set, 0);
		f = open_memstream(&buf, &len);
		hc_accuracy_print(f, &s.m);
		fclose(f);
		ck_assert(strstr(buf, "move_sigma_chain_deg") == NULL);
		free(buf);
		snprintf(text, sizeof(text), "%s[accuracy]\nmove_sigma_chain_deg = 0.002\n",
			 worked);
		load(text, &s);
		ck_assert_int_eq(s.m.move_chain_set, 1);
		ck_assert_double_eq_tol(s.m.move_chain, 0.002 * DEG, 1e-15);
		buf = NULL;
		f = open_memstream(&buf, &len);
		hc_accuracy_print(f, &s.m);
		fclose(f);
		ck_assert(strstr(buf, "move_sigma_chain_deg = 0.002") != NULL);
		free(buf);
	}
}
END_TEST

static json_object *get(json_object *o, const char *key, json_type type)
{
	json_object *v = NULL;

	ck_assert_msg(json_object_object_get_ex(o, key, &v), "no key '%s'", key);
	ck_assert_msg(json_object_is_type(v, type), "key '%s' has type %s", key,
		      json_type_to_name(json_object_get_type(v)));
	return v;
}

static void stat_shape(json_object *o)
{
	ck_assert(json_object_get_double(get(o, "mean", json_type_double)) >= 0);
	ck_assert(json_object_get_double(get(o, "p95", json_type_double)) >=
		  json_object_get_double(get(o, "mean", json_type_double)) * 0.5);
}

START_TEST(json_shape)
{
	static const char *const stations[] = {"optimum", "worst", "middle"};
	static const char *const modes[] = {"hold", "reapproach"};
	struct setup s;
	struct hc_accuracy_result *res;
	struct hc_error err;
	char *buf = NULL;
	size_t len = 0;
	FILE *f;
	json_object *root, *rows;
	int i, seen[3][2] = {{0}}, four = 0;

	load(worked, &s);
	res = run(&s, 200, 42);
	f = open_memstream(&buf, &len);
	ck_assert_int_eq(hc_accuracy_write_json(f, &s.r, res, &err), 0);
	fclose(f);
	root = json_tokener_parse(buf);
	ck_assert_ptr_nonnull(root);
	ck_assert_int_eq(json_object_get_int(get(root, "trials", json_type_int)), 200);
	ck_assert_int_eq(json_object_get_int(get(root, "seed", json_type_int)), 42);
	rows = get(root, "rows", json_type_array);
	ck_assert_int_eq(json_object_array_length(rows), 7);
	for (i = 0; i < 7; i++) {
		json_object *r = json_object_array_get_idx(rows, i);
		const char *method = json_object_get_string(get(r, "method", json_type_string));

		stat_shape(get(r, "head_offset_um", json_type_object));
		if (!strcmp(method, "four_point")) {
			four++;
			ck_assert_double_eq_tol(
			    json_object_get_double(get(get(r, "head_offset_um", json_type_object),
						       "mean", json_type_double)),
			    res->row[HC_ACC_FOUR_POINT_ROW].head_offset.mean / UM, 1e-4);
			continue;
		}
		ck_assert_str_eq(method, "rotation");
		stat_shape(get(r, "axis_position_um", json_type_object));
		for (int k = 0; k < 3; k++)
			for (int m = 0; m < 2; m++)
				if (!strcmp(
					json_object_get_string(get(r, "station", json_type_string)),
					stations[k]) &&
				    !strcmp(
					json_object_get_string(get(r, "mode", json_type_string)),
					modes[m]))
					seen[k][m]++;
	}
	ck_assert_int_eq(four, 1);
	for (i = 0; i < 3; i++)
		ck_assert(seen[i][0] == 1 && seen[i][1] == 1);
	json_object_put(root);
	free(buf);
	free(res);
}
END_TEST

START_TEST(unreachable_axis)
{
	/* the arm only ever points between 30 and 90 deg: no x0 axis */
	static const char *text =
	    "[robot]\nname = r\nkinematics = scara\nl2_m = 0.30\nl3_m = 0.20\n"
	    "[joint q2]\nmin_deg = 30\nmax_deg = 60\n[joint q3]\nmin_deg = 10\nmax_deg = 30\n";
	struct setup s;
	struct hc_accuracy_result res;
	struct hc_error err;

	load(text, &s);
	hc_error_clear(&err);
	ck_assert_int_eq(hc_accuracy_run(&s.r, &s.p, &s.m, 10, 1, NULL, NULL, &res, &err), -EDOM);
	ck_assert_msg(strstr(err.msg, "x0 axis unreachable"), "%s", err.msg);
}
END_TEST

static int stop_at_half(void *user, int done, int total)
{
	int *calls = user;

	ck_assert(done >= 1 && done <= total);
	(*calls)++;
	return done >= total / 2;
}

START_TEST(progress_and_other_kinematics)
{
	struct setup s;
	struct hc_accuracy_result *res = calloc(1, sizeof(*res));
	struct hc_error err;
	int calls = 0;

	load(worked, &s);
	hc_error_clear(&err);
	ck_assert_int_eq(
	    hc_accuracy_run(&s.r, &s.p, &s.m, 1000, 1, stop_at_half, &calls, res, &err),
	    -ECANCELED);
	ck_assert_int_eq(calls, 50); /* every 1 % */
	ck_assert_int_eq(hc_accuracy_run(&s.r, &s.p, &s.m, 0, 1, NULL, NULL, res, &err), -EINVAL);
	s.m.angle[1] = 90 * DEG; /* both axes would read tx */
	hc_error_clear(&err);
	ck_assert_int_eq(hc_accuracy_run(&s.r, &s.p, &s.m, 10, 1, NULL, NULL, res, &err), -EINVAL);
	ck_assert_msg(strstr(err.msg, "cannot solve"), "%s", err.msg);
	s.m.angle[1] = 0;
	/* a chain whose end link slides cannot turn the head */
	load_example("arm6.conf", &s);
	s.r.joint[s.r.n_joints - 1].type = HC_JOINT_PRISMATIC;
	hc_error_clear(&err);
	ck_assert_int_eq(hc_accuracy_run(&s.r, &s.p, &s.m, 10, 1, NULL, NULL, res, &err), -EINVAL);
	ck_assert_msg(strstr(err.msg, "last joint is revolute"), "%s", err.msg);
	free(res);
}
END_TEST

/* The subcommand as a user runs it: exit codes, JSON on stdout, the plot file. */
static char dir[] = "/tmp/test_accuracy.XXXXXX";

static void write_file(const char *path, const char *text)
{
	FILE *f = fopen(path, "w");
	ck_assert_ptr_nonnull(f);
	fputs(text, f);
	fclose(f);
}

static int cli(const char *out, const char *a1, const char *a2, const char *a3, const char *a4,
	       const char *a5, const char *a6)
{
	char *argv[8] = {"accuracy", (char *)a1, (char *)a2, (char *)a3,
			 (char *)a4, (char *)a5, (char *)a6, NULL};
	int argc = 1, rc;

	while (argc < 7 && argv[argc])
		argc++;
	fflush(stdout);
	ck_assert_ptr_nonnull(freopen(out, "w", stdout));
	rc = hc_cli_accuracy(argc, argv);
	fflush(stdout);
	return rc;
}

START_TEST(cli_exit_codes)
{
	char conf[256], bad[256], unreach[256], png[256], out[256], text[2048];
	unsigned char magic[8];
	FILE *f;

	ck_assert_ptr_nonnull(mkdtemp(dir));
	snprintf(conf, sizeof(conf), "%s/good.conf", dir);
	snprintf(bad, sizeof(bad), "%s/bad.conf", dir);
	snprintf(unreach, sizeof(unreach), "%s/unreach.conf", dir);
	snprintf(png, sizeof(png), "%s/acc.png", dir);
	snprintf(out, sizeof(out), "%s/stdout", dir);
	write_file(conf, worked);
	snprintf(text, sizeof(text), "%s[accuracy]\nencoder_bits = 99\n", worked);
	write_file(bad, text);
	write_file(unreach, "[robot]\nname = r\nkinematics = scara\nl2_m = 0.3\nl3_m = 0.2\n"
			    "[joint q2]\nmin_deg = 30\nmax_deg = 60\n"
			    "[joint q3]\nmin_deg = 10\nmax_deg = 30\n");

	ck_assert_int_eq(cli(out, "--config", conf, "--trials", "300", "--json", NULL), 0);
	{
		json_object *root = json_object_from_file(out);
		ck_assert_ptr_nonnull(root);
		ck_assert_int_eq(json_object_get_int(get(root, "trials", json_type_int)), 300);
		json_object_put(root);
	}
	ck_assert_int_eq(cli(out, "--config", conf, "--trials", "300", "--plot", png), 0);
	f = fopen(png, "rb");
	ck_assert_ptr_nonnull(f);
	ck_assert_int_eq(fread(magic, 1, 8, f), 8);
	fclose(f);
	ck_assert(memcmp(magic, "\x89PNG\r\n\x1a\n", 8) == 0);
	ck_assert_int_eq(cli(out, "--config", conf, "--trials", "300", "--offsets-deg", "0.01"), 0);
	{
		/* a six-joint arm: the same JSON, every joint of a station, every joint's sigma */
		char arm6[512];
		json_object *root, *st, *rows;
		snprintf(arm6, sizeof(arm6), "%s/examples/arm6.conf", HEADCAL_SOURCE_DIR);
		ck_assert_int_eq(cli(out, "--config", arm6, "--trials", "200", "--json", NULL), 0);
		root = json_object_from_file(out);
		ck_assert_ptr_nonnull(root);
		st = get(get(get(root, "stations", json_type_object), "optimum", json_type_object),
			 "x", json_type_object);
		ck_assert_int_eq(json_object_array_length(get(st, "q", json_type_array)), 6);
		ck_assert_int_eq(json_object_array_length(get(get(root, "model", json_type_object),
							      "move_sigma_deg", json_type_array)),
				 6);
		rows = get(root, "rows", json_type_array);
		ck_assert_int_eq(json_object_array_length(rows), 7);
		json_object_put(root);
	}

	ck_assert_int_eq(cli(out, "--config", bad, NULL, NULL, NULL, NULL), HC_EXIT_USAGE);
	ck_assert_int_eq(cli(out, "--config", "/nonexistent/x.conf", NULL, NULL, NULL, NULL),
			 HC_EXIT_USAGE);
	ck_assert_int_eq(cli(out, "--config", conf, "--trials", "0", NULL, NULL), HC_EXIT_USAGE);
	ck_assert_int_eq(cli(out, "--config", conf, "--plot", "x.svg", NULL, NULL), HC_EXIT_USAGE);
	ck_assert_int_eq(cli(out, "--bogus", NULL, NULL, NULL, NULL, NULL), HC_EXIT_USAGE);
	ck_assert_int_eq(cli(out, "--config", unreach, "--trials", "10", NULL, NULL),
			 HC_EXIT_UNREACHABLE);
	unlink(conf);
	unlink(bad);
	unlink(unreach);
	unlink(png);
	unlink(out);
	rmdir(dir);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("accuracy");
	TCase *tc = tcase_create("core");

	tcase_set_timeout(tc, 120);
	tcase_add_test(tc, same_seed_same_numbers);
	tcase_add_test(tc, exact_without_errors);
	tcase_add_test(tc, optimum_beats_worst);
	tcase_add_test(tc, sensor_noise_statistics);
	tcase_add_test(tc, axis_error_is_the_analytic_one);
	tcase_add_test(tc, agrees_with_the_daemons_prediction);
	tcase_add_test(tc, station_fill_turn);
	tcase_add_test(tc, chain_agrees_with_the_daemons_prediction);
	tcase_add_test(tc, chain_reapproach_is_the_daemons);
	tcase_add_test(tc, chain_exact_and_stations);
	tcase_add_test(tc, chain_optimum_beats_worst);
	tcase_add_test(tc, no_four_point_on_the_irb120);
	tcase_add_test(tc, four_point_solve);
	tcase_add_test(tc, config_section);
	tcase_add_test(tc, json_shape);
	tcase_add_test(tc, unreachable_axis);
	tcase_add_test(tc, progress_and_other_kinematics);
	tcase_add_test(tc, cli_exit_codes);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
