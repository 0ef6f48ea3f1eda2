/* Evaluation: exact recovery from synthetic readings, the singular case, bad input, and the
 * predicted uncertainty against a Monte Carlo of a SCARA simulated here (its own forward
 * kinematics, the "truth" the daemon never sees). */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <headcal/hc_eval.h>

#define DEG (M_PI / 180.0)

static const double L2 = 0.30, L3 = 0.20;

/* xorshift + Box-Muller: deterministic, independent of libc's rand */
static unsigned long long rng_state = 88172645463325252ULL;
static double urand(void)
{
	rng_state ^= rng_state << 13;
	rng_state ^= rng_state >> 7;
	rng_state ^= rng_state << 17;
	return (double)(rng_state >> 11) / 9007199254740992.0;
}
static double nrand(void)
{
	double u1 = urand(), u2 = urand();
	if (u1 < 1e-300)
		u1 = 1e-300;
	return sqrt(-2 * log(u1)) * cos(2 * M_PI * u2);
}

static void axis_point(const double q[4], double p[2])
{
	p[0] = L2 * cos(q[1]) + L3 * cos(q[1] + q[2]);
	p[1] = L2 * sin(q[1]) + L3 * sin(q[1] + q[2]);
}

static void head_point(const double q[4], const double t[2], double p[2])
{
	double th = q[1] + q[2] + q[3];
	axis_point(q, p);
	p[0] += t[0] * cos(th) - t[1] * sin(th);
	p[1] += t[0] * sin(th) + t[1] * cos(th);
}

/* Jacobians (3 x 4, column-major) of the axis point and the head at q. */
static void jacobians(const double q[4], const double t[2], double Ja[12], double Jh[12])
{
	double p[2], th = q[1] + q[2] + q[3];
	double rt[2] = {t[0] * cos(th) - t[1] * sin(th), t[0] * sin(th) + t[1] * cos(th)};
	int j;

	axis_point(q, p);
	memset(Ja, 0, 12 * sizeof(double));
	Ja[2] = 1;
	Ja[3] = -p[1], Ja[4] = p[0];
	Ja[6] = -L3 * sin(q[1] + q[2]), Ja[7] = L3 * cos(q[1] + q[2]);
	memcpy(Jh, Ja, 12 * sizeof(double));
	for (j = 1; j < 4; j++) {
		Jh[3 * j] += -rt[1];
		Jh[3 * j + 1] += rt[0];
	}
}

/* One simulated reading on axis a of the head at encoder pose qe with joint error e. */
static void read_one(int a, const double qe[4], const double e[4], const double t[2], double z,
		     double noise, double *u, double *theta, double *axis)
{
	double qt[4], p[2], ap[2];
	int j;

	for (j = 0; j < 4; j++)
		qt[j] = qe[j] + e[j];
	head_point(qt, t, p);
	axis_point(qe, ap);
	*u = p[a] - z + noise;
	*theta = qe[1] + qe[2] + qe[3];
	*axis = ap[a];
}

static struct hc_robot robot(double sigma_deg)
{
	struct hc_robot r;
	int j;

	memset(&r, 0, sizeof(r));
	r.kind = HC_KIN_SCARA;
	r.l2 = L2, r.l3 = L3;
	r.n_joints = 4;
	for (j = 1; j < 4; j++)
		r.joint[j].error = sigma_deg * DEG;
	return r;
}

START_TEST(stats_and_halves)
{
	double v[] = {1, 2, 3, 4};
	struct hc_eval_stats s;
	struct hc_eval_pair p = {.u = {0.012, 0.004}};
	double hd, hs;

	hc_eval_stats(v, 4, &s);
	ck_assert_int_eq(s.n, 4);
	ck_assert_double_eq_tol(s.mean, 2.5, 1e-15);
	ck_assert_double_eq_tol(s.std, sqrt(5.0 / 3.0), 1e-15);
	ck_assert_double_eq_tol(s.max_resid, 1.5, 1e-15);
	ck_assert_double_eq_tol(s.mean_resid, 1.0, 1e-15);
	hc_eval_stats(v, 1, &s);
	ck_assert(isnan(s.std));
	ck_assert_double_eq(s.max_resid, 0);

	hc_eval_pair_halves(&p, &hd, &hs);
	ck_assert_double_eq_tol(hd, 0.004, 1e-15);
	ck_assert_double_eq_tol(hs, 0.008, 1e-15);
	ck_assert_double_eq(hc_eval_axis_coord(0.002, -1, 1.0), -0.002);
	ck_assert_double_eq(hc_eval_axis_coord(0.002, 1, 0.5), 0.001);
}
END_TEST

/* Random stations, angles, offsets, turn errors and small arm motions: no noise, exact. */
START_TEST(exact_recovery)
{
	int trial;

	for (trial = 0; trial < 200; trial++) {
		struct hc_eval_input in;
		struct hc_eval_result res;
		struct hc_error err;
		double t[2] = {(urand() - 0.5) * 0.1, (urand() - 0.5) * 0.1};
		double z[2] = {(urand() - 0.5) * 0.02, (urand() - 0.5) * 0.02};
		double zero[4] = {0};
		int a, k, rc;

		memset(&in, 0, sizeof(in));
		in.mode = trial % 2 ? HC_EVAL_REAPPROACH : HC_EVAL_HOLD;
		double tha = (urand() - 0.5) * 2 * M_PI;
		for (a = 0; a < 2; a++) {
			/* keep |cos(theta_x - theta_y)| away from 0 */
			double th = a == 0 ? tha : tha + (urand() - 0.5) * 2.4;
			in.axis[a].n_pairs = 1 + (int)(urand() * 5);
			for (k = 0; k < in.axis[a].n_pairs; k++) {
				struct hc_eval_pair *p = &in.axis[a].pair[k];
				double q[4] = {0, (urand() - 0.5) * 2, 0.2 + urand(), 0};
				double q2[4];
				q[3] = th - q[1] - q[2];
				read_one(a, q, zero, t, z[a], 0, &p->u[0], &p->theta[0],
					 &p->axis[0]);
				memcpy(q2, q, sizeof(q));
				q2[3] += M_PI + (urand() - 0.5) * 4 * DEG;
				if (in.mode == HC_EVAL_REAPPROACH)
					q2[1] += (urand() - 0.5) * 1e-3;
				read_one(a, q2, zero, t, z[a], 0, &p->u[1], &p->theta[1],
					 &p->axis[1]);
			}
		}
		hc_error_clear(&err);
		rc = hc_eval_run(&in, &res, &err);
		ck_assert_msg(rc == 0, "trial %d: %s", trial, err.msg);
		ck_assert(res.t_solved);
		ck_assert_double_eq_tol(res.t[0], t[0], 1e-12);
		ck_assert_double_eq_tol(res.t[1], t[1], 1e-12);
		for (a = 0; a < 2; a++) {
			ck_assert_double_eq_tol(res.axis[a].sensor_zero.mean, z[a], 1e-12);
			ck_assert(res.axis[a].sensor_zero.max_resid < 1e-12);
			ck_assert(res.axis[a].fit_resid_max < 1e-12);
		}
		if (in.axis[0].n_pairs > 1 && in.axis[1].n_pairs > 1) {
			ck_assert(res.tx.max_resid < 1e-12);
			ck_assert(res.ty.std < 1e-12);
		}
	}
}
END_TEST

/* The patent's case: exact turn, arm still: half-difference = (R t)_a, half-sum = A - z. */
START_TEST(patent_halves)
{
	struct hc_eval_input in;
	struct hc_eval_result res;
	struct hc_error err;
	double t[2] = {0.03, 0.01}, zero[4] = {0};
	double qx[4] = {0, -2 * DEG, 5 * DEG, -3 * DEG}, qy[4] = {0, 88 * DEG, 5 * DEG, -93 * DEG};
	double *qs[2] = {qx, qy};
	int a;

	memset(&in, 0, sizeof(in));
	for (a = 0; a < 2; a++) {
		struct hc_eval_pair *p = &in.axis[a].pair[0];
		double q2[4];
		in.axis[a].n_pairs = 1;
		read_one(a, qs[a], zero, t, 0.001, 0, &p->u[0], &p->theta[0], &p->axis[0]);
		memcpy(q2, qs[a], sizeof(q2));
		q2[3] += M_PI;
		read_one(a, q2, zero, t, 0.001, 0, &p->u[1], &p->theta[1], &p->axis[1]);
	}
	hc_error_clear(&err);
	ck_assert_int_eq(hc_eval_run(&in, &res, &err), 0);
	/* end-link angle 0 at both stations: (R t) = t */
	ck_assert_double_eq_tol(res.axis[0].half_diff.mean, 0.03, 1e-13);
	ck_assert_double_eq_tol(res.axis[1].half_diff.mean, 0.01, 1e-13);
	ck_assert_double_eq_tol(res.axis[0].half_sum.mean, res.axis[0].axis_nominal - 0.001, 1e-13);
	ck_assert_double_eq_tol(res.axis[0].axis_nominal, 0.499543, 1e-6);
	ck_assert_double_eq_tol(res.axis[1].axis_nominal, 0.499543, 1e-6);
}
END_TEST

START_TEST(singular_refused)
{
	struct hc_eval_input in;
	struct hc_eval_result res;
	struct hc_error err;
	double t[2];
	int a;

	/* theta_x - theta_y = 90 deg: both readings see the same offset component */
	ck_assert_int_eq(hc_eval_solve_offset(0.01, 0.3, 0.02, 0.3 + M_PI / 2, 0.1, t), -EDOM);
	ck_assert_int_eq(hc_eval_solve_offset(0.01, 0.3, 0.02, 0.3 + 0.5, 0.1, t), 0);
	ck_assert_double_eq_tol(t[0] * cos(0.3) - t[1] * sin(0.3), 0.01, 1e-15);
	ck_assert_double_eq_tol(t[0] * sin(0.8) + t[1] * cos(0.8), 0.02, 1e-15);

	memset(&in, 0, sizeof(in));
	for (a = 0; a < 2; a++) {
		double th = a == 0 ? 0.2 : 0.2 + M_PI / 2 - 0.05; /* |cos| = 0.05 < 0.1 */
		in.axis[a].n_pairs = 2;
		for (int k = 0; k < 2; k++) {
			in.axis[a].pair[k] = (struct hc_eval_pair){
			    .u = {0.01, -0.01}, .theta = {th, th + M_PI}, .axis = {0.5, 0.5}};
		}
	}
	hc_error_clear(&err);
	ck_assert_int_eq(hc_eval_run(&in, &res, &err), -EDOM);
	ck_assert_ptr_nonnull(strstr(err.msg, "unsolvable"));
	/* a looser limit accepts it */
	in.min_conditioning = 0.01;
	hc_error_clear(&err);
	ck_assert_int_eq(hc_eval_run(&in, &res, &err), 0);
	ck_assert_double_eq_tol(res.conditioning, sin(0.05), 1e-12);
}
END_TEST

START_TEST(bad_input)
{
	struct hc_eval_input in;
	struct hc_eval_result res;
	struct hc_error err;

	memset(&in, 0, sizeof(in));
	hc_error_clear(&err);
	ck_assert_int_eq(hc_eval_run(&in, &res, &err), -EINVAL);
	ck_assert_ptr_nonnull(strstr(err.msg, "no readings"));

	in.axis[0].n_pairs = 1;
	in.axis[0].pair[0] = (struct hc_eval_pair){.u = {0.01, NAN}, .theta = {0, M_PI}};
	hc_error_clear(&err);
	ck_assert_int_eq(hc_eval_run(&in, &res, &err), -EINVAL);
	ck_assert_ptr_nonnull(strstr(err.msg, "axis x pair 1: reading 2"));

	in.axis[0].pair[0] = (struct hc_eval_pair){.u = {0.01, 0}, .theta = {0, M_PI - 0.2}};
	hc_error_clear(&err);
	ck_assert_int_eq(hc_eval_run(&in, &res, &err), -EINVAL);
	ck_assert_ptr_nonnull(strstr(err.msg, "turned by"));

	in.axis[0].n_pairs = HC_EVAL_MAX_PAIRS + 1;
	hc_error_clear(&err);
	ck_assert_int_eq(hc_eval_run(&in, &res, &err), -EINVAL);
}
END_TEST

/* One axis only: no solve; the registration uses the prior offset. */
START_TEST(single_axis)
{
	struct hc_eval_input in;
	struct hc_eval_result res;
	struct hc_error err;
	double t[2] = {0.02, -0.015}, zero[4] = {0};
	double q[4] = {0, -2 * DEG, 5 * DEG, 0.4}, q2[4];
	struct hc_eval_pair *p = &in.axis[1].pair[0];

	memset(&in, 0, sizeof(in));
	in.axis[1].n_pairs = 1;
	in.tool_prior[0] = t[0], in.tool_prior[1] = t[1];
	read_one(1, q, zero, t, -0.002, 0, &p->u[0], &p->theta[0], &p->axis[0]);
	memcpy(q2, q, sizeof(q2));
	q2[3] += M_PI + 2 * DEG;
	read_one(1, q2, zero, t, -0.002, 0, &p->u[1], &p->theta[1], &p->axis[1]);
	hc_error_clear(&err);
	ck_assert_int_eq(hc_eval_run(&in, &res, &err), 0);
	ck_assert(!res.t_solved);
	ck_assert(!res.axis[0].measured && res.axis[1].measured);
	ck_assert_double_eq_tol(res.axis[1].sensor_zero.mean, -0.002, 1e-13);
	ck_assert(isnan(res.predicted.t[0]));
	ck_assert(isnan(res.conditioning));
}
END_TEST

/* Monte Carlo of whole calibrations with per-move joint errors and sensor noise, against the
 * linear prediction. */
static void monte_carlo(enum hc_eval_mode mode, const double qx[4], const double qy[4], int n_pairs)
{
	const int trials = 8000;
	const double sigma_u = 1e-6, t[2] = {0.03, 0.01}, z[2] = {0.0012, -0.0007};
	struct hc_robot r = robot(0.01);
	const double *qs[2] = {qx, qy};
	double sum[4] = {0}, sq[4] = {0};
	struct hc_eval_prediction pred = {0};
	int i, a, k, j;

	for (i = 0; i < trials; i++) {
		static struct hc_eval_input in;
		struct hc_eval_result res;
		struct hc_error err;
		double est[4];

		memset(&in, 0, sizeof(in));
		in.mode = mode;
		for (a = 0; a < 2; a++) {
			double e_arm[4] = {0}, Ja[12], Jh[12], ax[3] = {a == 0, a == 1, 0};
			for (j = 0; j < 4; j++)
				e_arm[j] = nrand() * r.joint[j].error;
			in.axis[a].n_pairs = n_pairs;
			jacobians(qs[a], t, Ja, Jh);
			hc_eval_station_fill(&in.axis[a].station, &r, Ja, Jh, ax, sigma_u);
			for (k = 0; k < n_pairs; k++) {
				struct hc_eval_pair *p = &in.axis[a].pair[k];
				for (int s = 0; s < 2; s++) {
					double q[4], e[4];
					memcpy(q, qs[a], sizeof(q));
					q[3] += s * M_PI;
					for (j = 0; j < 4; j++) {
						int fresh = mode == HC_EVAL_REAPPROACH || j == 3;
						e[j] =
						    fresh ? nrand() * r.joint[j].error : e_arm[j];
					}
					read_one(a, q, e, t, z[a], nrand() * sigma_u, &p->u[s],
						 &p->theta[s], &p->axis[s]);
				}
			}
		}
		hc_error_clear(&err);
		ck_assert_int_eq(hc_eval_run(&in, &res, &err), 0);
		pred = res.predicted;
		est[0] = res.t[0], est[1] = res.t[1];
		est[2] = res.axis[0].sensor_zero.mean, est[3] = res.axis[1].sensor_zero.mean;
		for (j = 0; j < 4; j++) {
			double d = est[j] - (j < 2 ? t[j] : z[j - 2]);
			sum[j] += d;
			sq[j] += d * d;
		}
	}
	{
		double want[4] = {pred.t[0], pred.t[1], pred.zero[0], pred.zero[1]};
		for (j = 0; j < 4; j++) {
			double mean = sum[j] / trials;
			double sd = sqrt(sq[j] / trials - mean * mean);
			/* 8000 trials: the sample sd is within ~0.8 % (1 sigma) of the true one */
			ck_assert_msg(fabs(sd / want[j] - 1) < 0.035,
				      "%s quantity %d: Monte Carlo sd %.4g m, predicted %.4g m",
				      hc_eval_mode_name(mode), j, sd, want[j]);
			ck_assert_msg(fabs(mean) < 4 * want[j] / sqrt(trials), "bias %.3g", mean);
		}
	}
}

START_TEST(uncertainty_hold_optimum)
{
	double qx[4] = {0, -2 * DEG, 5 * DEG, -3 * DEG}, qy[4] = {0, 88 * DEG, 5 * DEG, -93 * DEG};
	monte_carlo(HC_EVAL_HOLD, qx, qy, 3);
}
END_TEST

START_TEST(uncertainty_reapproach_general)
{
	/* arbitrary angles: exercises the full covariance of the 2x2 solve */
	double qx[4] = {0, -41.81 * DEG, 131.81 * DEG, -60 * DEG};
	double qy[4] = {0, 60 * DEG, 40 * DEG, -20 * DEG};
	monte_carlo(HC_EVAL_REAPPROACH, qx, qy, 4);
}
END_TEST

START_TEST(uncertainty_hold_general)
{
	double qx[4] = {0, -41.81 * DEG, 131.81 * DEG, -60 * DEG};
	double qy[4] = {0, 60 * DEG, 40 * DEG, -20 * DEG};
	monte_carlo(HC_EVAL_HOLD, qx, qy, 2);
}
END_TEST

/* What the point choice buys (docs/method.md, care point 6): registration at the optimum beats the
 * worst point by the ratio of the axis errors. */
START_TEST(prediction_orders_stations)
{
	struct hc_robot r = robot(0.01);
	double t[2] = {0.03, 0.01}, ax[3] = {1, 0, 0}, Ja[12], Jh[12];
	double qbest[4] = {0, -2 * DEG, 5 * DEG, -3 * DEG};
	double qworst[4] = {0, -41.81 * DEG, 131.81 * DEG, -90 * DEG};
	struct hc_eval_station st[2];
	struct hc_eval_prediction pb, pw;
	int n[2] = {1, 0};
	double th[2] = {0, 0};

	jacobians(qbest, t, Ja, Jh);
	hc_eval_station_fill(&st[0], &r, Ja, Jh, ax, 0);
	st[1] = st[0];
	hc_eval_predict(HC_EVAL_HOLD, st, n, th, &pb);
	jacobians(qworst, t, Ja, Jh);
	hc_eval_station_fill(&st[0], &r, Ja, Jh, ax, 0);
	hc_eval_predict(HC_EVAL_HOLD, st, n, th, &pw);
	/* at the optimum the q2 column drops out (y = 0) and q3 moves the axis by l3 sin(q2+q3);
	 * q4 turns the offset (|t_y| here) independently for each reading */
	ck_assert_double_eq_tol(
	    pb.zero[0],
	    sqrt(pow(L3 * sin(3 * DEG) * 0.01 * DEG, 2) + pow(0.01 * 0.01 * DEG, 2) / 2),
	    1e-3 * pb.zero[0]);
	ck_assert(pw.zero[0] / pb.zero[0] > 9);
	ck_assert(isnan(pb.t[0]));
}
END_TEST

/* A joint in held_mask keeps one error for the station in reapproach mode: predicted as in hold
 * mode (not averaged over the pairs, cancelled from the half-difference through ja); the
 * other joints as in reapproach mode. */
START_TEST(held_joint_in_reapproach)
{
	struct hc_robot r = robot(0.01);
	double t[2] = {0.03, 0.01}, ax[3] = {1, 0, 0}, Ja[12], Jh[12];
	double q[4] = {0, -20 * DEG, 60 * DEG, -30 * DEG};
	struct hc_eval_station st[2], one[2];
	struct hc_eval_prediction pr, ph, pm, p1r, p1h;
	int n[2] = {4, 0}, j;
	double th[2] = {0, 0};

	jacobians(q, t, Ja, Jh);
	hc_eval_station_fill(&st[0], &r, Ja, Jh, ax, 0.2e-6);
	st[1] = st[0];
	hc_eval_predict(HC_EVAL_REAPPROACH, st, n, th, &pr);
	hc_eval_predict(HC_EVAL_HOLD, st, n, th, &ph);
	st[0].held_mask = 1u << HC_Q3;
	hc_eval_predict(HC_EVAL_REAPPROACH, st, n, th, &pm);
	/* the same as the sum of q3 alone in hold mode and the rest alone in reapproach mode */
	one[0] = st[0];
	one[0].held_mask = 0;
	one[0].sigma_u = 0;
	for (j = 0; j < 4; j++)
		if (j != HC_Q3)
			one[0].sigma_q[j] = 0;
	one[1] = one[0];
	hc_eval_predict(HC_EVAL_HOLD, one, n, th, &p1h);
	one[0] = st[0];
	one[0].held_mask = 0;
	one[0].sigma_q[HC_Q3] = 0;
	one[1] = one[0];
	hc_eval_predict(HC_EVAL_REAPPROACH, one, n, th, &p1r);
	ck_assert_double_eq_tol(pm.zero[0] * pm.zero[0],
				p1h.zero[0] * p1h.zero[0] + p1r.zero[0] * p1r.zero[0], 1e-24);
	ck_assert_double_eq_tol(pm.offset[0] * pm.offset[0],
				p1h.offset[0] * p1h.offset[0] + p1r.offset[0] * p1r.offset[0],
				1e-24);
	/* q3 moves the axis: held, its error stays in the zero and leaves the half-difference */
	ck_assert(pm.zero[0] > pr.zero[0]);
	ck_assert(pm.offset[0] < pr.offset[0]);
	/* hold mode does not read the mask */
	hc_eval_predict(HC_EVAL_HOLD, st, n, th, &pm);
	ck_assert_double_eq(pm.zero[0], ph.zero[0]);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("eval");
	TCase *tc = tcase_create("core");

	tcase_set_timeout(tc, 60);
	tcase_add_test(tc, stats_and_halves);
	tcase_add_test(tc, exact_recovery);
	tcase_add_test(tc, patent_halves);
	tcase_add_test(tc, singular_refused);
	tcase_add_test(tc, bad_input);
	tcase_add_test(tc, single_axis);
	tcase_add_test(tc, uncertainty_hold_optimum);
	tcase_add_test(tc, uncertainty_reapproach_general);
	tcase_add_test(tc, uncertainty_hold_general);
	tcase_add_test(tc, prediction_orders_stations);
	tcase_add_test(tc, held_joint_in_reapproach);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
