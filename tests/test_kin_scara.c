/* SCARA kinematics: Jacobian against central differences, IK round trips on both branches,
 * and the closed-form on-axis error against the Jacobian metrics. */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <headcal/hc_kin.h>
#include <headcal/hc_robot.h>

#define DEG (M_PI / 180.0)

/* Deterministic uniform numbers, so that a failure can be reproduced. */
static unsigned long long rng_state = 0x9e3779b97f4a7c15ull;

static double urand(double lo, double hi)
{
	rng_state = rng_state * 6364136223846793005ull + 1442695040888963407ull;
	return lo + (hi - lo) * (double)(rng_state >> 11) / 9007199254740992.0;
}

static void make_robot(struct hc_robot *r, double l2, double l3)
{
	int i;

	memset(r, 0, sizeof(*r));
	r->kind = HC_KIN_SCARA;
	r->l2 = l2;
	r->l3 = l3;
	r->n_joints = 4;
	for (i = 0; i < 4; i++) {
		r->joint[i].type = i == HC_Q1 ? HC_JOINT_PRISMATIC : HC_JOINT_REVOLUTE;
		r->joint[i].min = -INFINITY;
		r->joint[i].max = INFINITY;
	}
}

START_TEST(forward_known_poses)
{
	struct hc_robot r;
	double q[4] = {0.1, 0, 0, 0}, xy[2], p[3];

	make_robot(&r, 0.3, 0.2);
	r.tool[0] = 0.05;
	r.tool[1] = 0.01;
	r.tool[2] = -0.02;
	hc_scara_axis(&r, q, xy);
	ck_assert_double_eq_tol(xy[0], 0.5, 1e-15);
	ck_assert_double_eq_tol(xy[1], 0.0, 1e-15);
	hc_scara_head(&r, q, p);
	ck_assert_double_eq_tol(p[0], 0.55, 1e-15);
	ck_assert_double_eq_tol(p[1], 0.01, 1e-15);
	ck_assert_double_eq_tol(p[2], 0.08, 1e-15);
	/* shoulder at 90 deg, elbow -90 deg, end link +90: the tool points along +y again */
	q[HC_Q2] = 90 * DEG;
	q[HC_Q3] = -90 * DEG;
	q[HC_Q4] = 90 * DEG;
	hc_scara_axis(&r, q, xy);
	ck_assert_double_eq_tol(xy[0], 0.2, 1e-15);
	ck_assert_double_eq_tol(xy[1], 0.3, 1e-15);
	hc_scara_head(&r, q, p);
	ck_assert_double_eq_tol(p[0], 0.2 - 0.01, 1e-15);
	ck_assert_double_eq_tol(p[1], 0.3 + 0.05, 1e-15);
}
END_TEST

START_TEST(jacobian_matches_differences)
{
	struct hc_robot r;
	int n;

	for (n = 0; n < 500; n++) {
		double q[4], J[12], h = 1e-6;
		double tool[3];
		int j, k;

		make_robot(&r, urand(0.05, 1.0), urand(0.05, 1.0));
		for (k = 0; k < 3; k++)
			r.tool[k] = tool[k] = urand(-0.2, 0.2);
		q[0] = urand(-0.5, 0.5);
		for (k = 1; k < 4; k++)
			q[k] = urand(-4, 4);
		hc_scara_jacobian(&r, q, tool, J);
		for (j = 0; j < 4; j++) {
			double qp[4], qm[4], pp[3], pm[3];
			memcpy(qp, q, sizeof(q));
			memcpy(qm, q, sizeof(q));
			qp[j] += h;
			qm[j] -= h;
			hc_scara_head(&r, qp, pp);
			hc_scara_head(&r, qm, pm);
			for (k = 0; k < 3; k++)
				ck_assert_msg(fabs(J[3 * j + k] - (pp[k] - pm[k]) / (2 * h)) < 1e-8,
					      "robot %d J[%d][%d] = %.12g, differences %.12g", n, k,
					      j, J[3 * j + k], (pp[k] - pm[k]) / (2 * h));
		}
	}
}
END_TEST

START_TEST(jacobian_structure)
{
	struct hc_robot r;
	const double zero[3] = {0, 0, 0};
	double q[4] = {0.2, 0.3, -1.1, 2.0}, J[12];

	make_robot(&r, 0.4, 0.25);
	hc_scara_jacobian(&r, q, zero, J);
	ck_assert_double_eq(J[0], 0.0);
	ck_assert_double_eq(J[1], 0.0);
	ck_assert_double_eq(J[2], 1.0);
	/* the end-link axis does not move when only q4 turns */
	ck_assert_double_eq_tol(hypot(J[9], J[10]), 0.0, 1e-15);
	ck_assert_double_eq(J[11], 0.0);
	/* an off-axis point does, tangentially, by its distance from the axis */
	{
		const double off[3] = {0.03, 0.04, 0.1};
		hc_scara_jacobian(&r, q, off, J);
		ck_assert_double_eq_tol(hypot(J[9], J[10]), 0.05, 1e-15);
	}
}
END_TEST

START_TEST(ik_round_trips)
{
	struct hc_robot r;
	int n;

	for (n = 0; n < 2000; n++) {
		double q[4] = {0, 0, 0, 0}, xy[2], q23[2];
		int elbow = n % 2 ? 1 : -1;
		double l2 = urand(0.05, 1.0), l3 = n % 7 == 0 ? l2 : urand(0.05, 1.0);

		make_robot(&r, l2, l3);
		q[HC_Q2] = urand(-M_PI, M_PI);
		q[HC_Q3] = elbow * urand(1e-3, M_PI - 1e-3);
		hc_scara_axis(&r, q, xy);
		ck_assert_int_eq(hc_scara_ik(&r, xy[0], xy[1], elbow, q23), 0);
		ck_assert_msg(fabs(q23[1] - q[HC_Q3]) < 1e-7, "q3 %.12g vs %.12g", q23[1],
			      q[HC_Q3]);
		ck_assert_msg(fabs(remainder(q23[0] - q[HC_Q2], 2 * M_PI)) < 1e-7,
			      "q2 %.12g vs %.12g", q23[0], q[HC_Q2]);
		ck_assert(elbow > 0 ? q23[1] >= 0 : q23[1] <= 0);
		ck_assert(q23[0] > -M_PI - 1e-15 && q23[0] <= M_PI + 1e-15);
		/* the other branch reaches the same point */
		ck_assert_int_eq(hc_scara_ik(&r, xy[0], xy[1], -elbow, q23), 0);
		q[HC_Q2] = q23[0];
		q[HC_Q3] = q23[1];
		{
			double xy2[2];
			hc_scara_axis(&r, q, xy2);
			ck_assert_double_eq_tol(xy2[0], xy[0], 1e-12);
			ck_assert_double_eq_tol(xy2[1], xy[1], 1e-12);
		}
	}
}
END_TEST

START_TEST(ik_out_of_reach)
{
	struct hc_robot r;
	double q23[2];

	make_robot(&r, 0.3, 0.2);
	ck_assert_int_eq(hc_scara_ik(&r, 0.5001, 0, 1, q23), -EDOM);
	ck_assert_int_eq(hc_scara_ik(&r, 0.0, 0.0999, -1, q23), -EDOM);
	ck_assert_int_eq(hc_scara_ik(&r, NAN, 0.3, 1, q23), -EDOM);
	/* the boundary itself: stretched and folded */
	ck_assert_int_eq(hc_scara_ik(&r, 0.5, 0, 1, q23), 0);
	ck_assert_double_eq_tol(q23[0], 0.0, 1e-7);
	ck_assert_double_eq_tol(q23[1], 0.0, 1e-7);
	ck_assert_int_eq(hc_scara_ik(&r, 0, 0.1, 1, q23), 0);
	ck_assert_double_eq_tol(fabs(q23[1]), M_PI, 1e-7);
}
END_TEST

/* On an axis every metric reduces to l2 l3 |sin q3| / r * e3 (docs/method.md, care point 1). */
START_TEST(axis_error_closed_form)
{
	struct hc_robot r;
	const double zero[3] = {0, 0, 0};
	int n;

	for (n = 0; n < 1000; n++) {
		double l2 = urand(0.05, 1.0), l3 = n % 5 == 0 ? l2 : urand(0.05, 1.0);
		double q[4] = {0, 0, 0, 0}, J[12], q23[2];
		double lo = fabs(l2 - l3), hi = l2 + l3;
		double s = urand(lo + 1e-6 * hi, hi), e3 = urand(1e-6, 1e-3);
		int axis = n % 2, elbow = (n / 2) % 2 ? 1 : -1, sign = (n / 4) % 2 ? 1 : -1;
		double a[3] = {axis == 0, axis == 1, 0}, closed, m;
		enum hc_metric metric;

		make_robot(&r, l2, l3);
		r.joint[HC_Q1].error = urand(0, 1e-3); /* moves z only: no share along x or y */
		r.joint[HC_Q2].error = urand(0, 1e-3); /* drops out on the axis */
		r.joint[HC_Q3].error = e3;
		r.joint[HC_Q4].error = urand(0, 1e-3); /* does not move the end-link axis */
		ck_assert_int_eq(
		    hc_scara_ik(&r, axis == 0 ? sign * s : 0, axis == 1 ? sign * s : 0, elbow, q23),
		    0);
		q[HC_Q2] = q23[0];
		q[HC_Q3] = q23[1];
		hc_scara_jacobian(&r, q, zero, J);
		closed = hc_scara_axis_error_at(&r, s, e3);
		ck_assert_msg(fabs(closed - l2 * l3 * fabs(sin(q23[1])) / s * e3) < 1e-12 * hi,
			      "closed form %.12g vs l2 l3 |sin q3|/x e3 %.12g", closed,
			      l2 * l3 * fabs(sin(q23[1])) / s * e3);
		for (metric = HC_METRIC_PATENT; metric <= HC_METRIC_RMS; metric++) {
			m = hc_axis_error(&r, J, a, metric);
			ck_assert_msg(fabs(m - closed) < 1e-9 * hi * e3 + 1e-15,
				      "metric %d: %.12g vs closed %.12g (l2 %g l3 %g s %g)", metric,
				      m, closed, l2, l3, s);
		}
	}
}
END_TEST

/* Worst value min(l2, l3) e3 at sqrt(|l3^2 - l2^2|), against a dense scan (docs/method.md,
 * care point 2). */
START_TEST(axis_error_peak)
{
	struct hc_robot r;
	int n;

	for (n = 0; n < 50; n++) {
		double l2 = urand(0.05, 1.0), l3 = urand(0.05, 1.0), e3 = 1e-4;
		double lo = fabs(l2 - l3), hi = l2 + l3, best = 0, at = 0, x;
		double peak = sqrt(fabs(l3 * l3 - l2 * l2));
		int k, steps = 20000;

		if (peak < lo)
			continue;
		make_robot(&r, l2, l3);
		for (k = 1; k < steps; k++) {
			x = lo + (hi - lo) * k / steps;
			double e = hc_scara_axis_error_at(&r, x, e3);
			if (e > best) {
				best = e;
				at = x;
			}
		}
		ck_assert_double_eq_tol(best, fmin(l2, l3) * e3, 1e-9 * e3);
		ck_assert_double_eq_tol(at, peak, 2 * (hi - lo) / steps + 1e-4 * hi);
		ck_assert_double_eq_tol(hc_scara_axis_error_at(&r, peak, e3), fmin(l2, l3) * e3,
					1e-12 * e3);
	}
	/* l2 = l3: zero only at full reach; near the base column the error tends to l e3 */
	make_robot(&r, 0.25, 0.25);
	ck_assert_double_eq_tol(hc_scara_axis_error_at(&r, 1e-6, 1.0), 0.25, 1e-9);
	ck_assert_double_eq_tol(hc_scara_axis_error_at(&r, 0.5, 1.0), 0.0, 1e-12);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("kin_scara");
	TCase *tc = tcase_create("core");

	tcase_add_test(tc, forward_known_poses);
	tcase_add_test(tc, jacobian_matches_differences);
	tcase_add_test(tc, jacobian_structure);
	tcase_add_test(tc, ik_round_trips);
	tcase_add_test(tc, ik_out_of_reach);
	tcase_add_test(tc, axis_error_closed_form);
	tcase_add_test(tc, axis_error_peak);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
