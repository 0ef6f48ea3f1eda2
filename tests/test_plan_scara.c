/* The exact SCARA planner: the worked example of docs/method.md on both axes, its care points
 * (l2 < l3, l2 = l3), unreachable axes, limits beyond +-180 deg from the config, and the
 * optimum and worst point against a brute-force scan of the axis on random robots. The scan
 * uses its own admissibility test built from the public primitives (IK, joint limits,
 * Jacobian), not the planner's. */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <headcal/hc_ini.h>
#include <headcal/hc_kin.h>
#include <headcal/hc_plan.h>
#include <headcal/hc_robot.h>

#define DEG (M_PI / 180.0)

static const char *example = "[robot]\n"
			     "name = scara1\n"
			     "kinematics = scara\n"
			     "l2_m = 0.30\n"
			     "l3_m = 0.20\n"
			     "[joint q2]\n"
			     "min_deg = -140\n"
			     "max_deg = 140\n"
			     "error_deg = 0.01\n"
			     "[joint q3]\n"
			     "min_deg = -150\n"
			     "max_deg = 150\n"
			     "error_deg = 0.01\n"
			     "[planner]\n"
			     "metric = patent\n"
			     "singularity_margin_deg = 5\n"
			     "reach_margin_m = 0\n";

static void parse(const char *text, struct hc_robot *r, struct hc_planner_cfg *p)
{
	struct hc_error err = {0};
	struct hc_ini *ini = hc_ini_parse("t.conf", text, strlen(text), &err);

	ck_assert_msg(ini != NULL, "%s", err.msg);
	ck_assert_msg(hc_robot_parse(ini, r, p, &err) == 0, "%s", err.msg);
	ck_assert_msg(hc_ini_check_all_used(ini, &err) == 0, "%s", err.msg);
	hc_ini_destroy(ini);
}

/* The example with extra text appended (later sections/keys) or a key replaced. */
static char *with(const char *from, const char *to)
{
	const char *at = strstr(example, from);
	size_t n = strlen(example) - strlen(from) + strlen(to) + 1;
	char *out = malloc(n);

	ck_assert_ptr_nonnull(at);
	memcpy(out, example, (size_t)(at - example));
	strcpy(out + (at - example), to);
	strcat(out, at + strlen(from));
	return out;
}

static void plan(const struct hc_robot *r, const struct hc_planner_cfg *p, enum hc_axis axis,
		 struct hc_axis_plan *out)
{
	struct hc_error err = {0};
	ck_assert_msg(hc_plan_scara(r, p, axis, out, &err) == 0, "%s", err.msg);
}

static void make_robot(struct hc_robot *r, double l2, double l3)
{
	int i;

	memset(r, 0, sizeof(*r));
	strcpy(r->name, "t");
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

/* --- an admissibility test of its own, from the public primitives --- */

struct pose {
	int ok;
	double q[4];
	double error;
};

static int turn_possible(const struct hc_joint *j)
{
	return !isfinite(j->min) || !isfinite(j->max) || j->max - j->min >= M_PI - 1e-9;
}

/* The admissibility test applied to a given pose. */
static int pose_ok(const struct hc_robot *r, const struct hc_planner_cfg *p, const double q[4],
		   double s)
{
	double rr = fabs(s), rmax = r->l2 + r->l3, rmin = fabs(r->l2 - r->l3);

	return hc_joint_admissible(&r->joint[HC_Q1], q[HC_Q1], 1e-12) &&
	       fabs(q[HC_Q1] - p->height) < 1e-15 &&
	       hc_joint_admissible(&r->joint[HC_Q2], q[HC_Q2], 1e-9) &&
	       hc_joint_admissible(&r->joint[HC_Q3], q[HC_Q3], 1e-9) &&
	       turn_possible(&r->joint[HC_Q4]) &&
	       fabs(sin(q[HC_Q3])) >= sin(p->singularity_margin) - 1e-9 &&
	       rmax - rr >= p->reach_margin - 1e-12 * rmax &&
	       rr - rmin >= p->reach_margin - 1e-12 * rmax;
}

/* A station the planner reports: its pose puts the end-link axis at s on the axis, passes the
 * test's own admissibility check, its values lie inside the joints' limits as written, the
 * turn stays inside q4's, and its error is the Jacobian metric there. */
static void verify_station(const struct hc_robot *r, const struct hc_planner_cfg *p,
			   enum hc_axis axis, const struct hc_station *st)
{
	const double a[3] = {axis == HC_AXIS_X, axis == HC_AXIS_Y, 0}, zero[3] = {0, 0, 0};
	double xy[2], J[12], e, scale = r->joint[HC_Q3].error * (r->l2 + r->l3) + 1e-300;
	int j;

	hc_scara_axis(r, st->q, xy);
	ck_assert_msg(fabs(xy[axis == HC_AXIS_X ? 0 : 1] - st->s) < 1e-9 &&
			  fabs(xy[axis == HC_AXIS_X ? 1 : 0]) < 1e-9,
		      "station s = %.9g is at (%.9g, %.9g)", st->s, xy[0], xy[1]);
	ck_assert_msg(pose_ok(r, p, st->q, st->s),
		      "station s = %.9g elbow %d (q2 %.9g, q3 %.9g "
		      "deg) fails the independent check",
		      st->s, st->elbow, st->q[HC_Q2] / DEG, st->q[HC_Q3] / DEG);
	ck_assert(st->singular || (remainder(st->q[HC_Q3], 2 * M_PI) > 0 ? 1 : -1) == st->elbow);
	ck_assert_int_eq(st->singular, fabs(sin(st->q[HC_Q3])) < 1e-9);
	for (j = HC_Q2; j <= HC_Q4; j++) {
		const struct hc_joint *jt = &r->joint[j];
		ck_assert_msg(st->q[j] >= jt->min - 1e-9 && st->q[j] <= jt->max + 1e-9,
			      "q%d = %.6f deg outside [%g, %g] deg", j + 1, st->q[j] / DEG,
			      jt->min / DEG, jt->max / DEG);
	}
	ck_assert_msg(st->q_turned >= r->joint[HC_Q4].min - 1e-9 &&
			  st->q_turned <= r->joint[HC_Q4].max + 1e-9 &&
			  fabs(fabs(st->q_turned - st->q[HC_Q4]) - M_PI) < 1e-9,
		      "turn %.6f -> %.6f deg", st->q[HC_Q4] / DEG, st->q_turned / DEG);
	hc_scara_jacobian(r, st->q, zero, J);
	e = hc_axis_error(r, J, a, p->metric);
	ck_assert_msg(fabs(e - st->error) <= 1e-12 * scale, "error %.12g, Jacobian %.12g",
		      st->error, e);
	ck_assert(st->decided_by[0] != '\0');
}

static struct pose check_pose(const struct hc_robot *r, const struct hc_planner_cfg *p,
			      enum hc_axis axis, double s, int elbow)
{
	struct pose ps = {0};
	const double a[3] = {axis == HC_AXIS_X, axis == HC_AXIS_Y, 0}, zero[3] = {0, 0, 0};
	double q23[2], J[12];

	if (hc_scara_ik(r, s * a[0], s * a[1], elbow, q23) < 0)
		return ps;
	ps.q[HC_Q1] = p->height;
	ps.q[HC_Q2] = q23[0];
	ps.q[HC_Q3] = q23[1];
	hc_scara_jacobian(r, ps.q, zero, J);
	ps.error = hc_axis_error(r, J, a, p->metric);
	ps.ok = pose_ok(r, p, ps.q, s);
	return ps;
}

/* --- the worked example (docs/method.md) --- */

START_TEST(worked_example_x)
{
	struct hc_robot r;
	struct hc_planner_cfg p;
	struct hc_axis_plan pl;
	const double e3 = 0.01 * DEG;

	parse(example, &r, &p);
	plan(&r, &p, HC_AXIS_X, &pl);
	ck_assert_int_eq(pl.reachable, 1);
	ck_assert_int_eq(pl.axis, HC_AXIS_X);

	ck_assert_double_eq_tol(pl.optimum.s, 0.499543, 5e-7);
	ck_assert_int_eq(pl.optimum.elbow, 1);
	ck_assert_double_eq_tol(pl.optimum.q[HC_Q2] / DEG, -2.000, 5e-4);
	ck_assert_double_eq_tol(pl.optimum.q[HC_Q3] / DEG, 5.000, 5e-4);
	ck_assert_double_eq_tol(pl.optimum.error, 1.827e-6, 5e-10);
	/* and exactly the closed form at the margin */
	ck_assert_double_eq_tol(pl.optimum.error, hc_scara_axis_error_at(&r, pl.optimum.s, e3),
				1e-15);
	ck_assert_int_eq(pl.optimum.singular, 0);
	ck_assert_ptr_nonnull(
	    strstr(pl.optimum.decided_by, "singularity margin |sin q3| >= sin 5 deg"));
	verify_station(&r, &p, HC_AXIS_X, &pl.optimum);

	/* the mirror pose is equivalent; the negative half axis needs |q2| > 140 there */
	ck_assert_int_eq(pl.n_equivalent, 2);
	ck_assert_mem_eq(&pl.equivalent[0], &pl.optimum, sizeof(pl.optimum));
	ck_assert_double_eq_tol(pl.equivalent[1].s, 0.499543, 5e-7);
	ck_assert_int_eq(pl.equivalent[1].elbow, -1);
	ck_assert_double_eq_tol(pl.equivalent[1].q[HC_Q2] / DEG, 2.000, 5e-4);
	ck_assert_double_eq_tol(pl.equivalent[1].q[HC_Q3] / DEG, -5.000, 5e-4);
	ck_assert_double_eq_tol(pl.equivalent[1].error, pl.optimum.error, 1e-15);
	verify_station(&r, &p, HC_AXIS_X, &pl.equivalent[1]);

	ck_assert_double_eq_tol(pl.worst.s, 0.22361, 5e-6);
	ck_assert_int_eq(pl.worst.elbow, 1);
	ck_assert_double_eq_tol(pl.worst.q[HC_Q2] / DEG, -41.810, 5e-4);
	ck_assert_double_eq_tol(pl.worst.q[HC_Q3] / DEG, 131.810, 5e-4);
	ck_assert_double_eq_tol(pl.worst.error, 34.91e-6, 5e-9);
	ck_assert_double_eq_tol(pl.worst.error, 0.20 * e3, 1e-15);
	ck_assert_ptr_nonnull(strstr(pl.worst.decided_by, "analytic worst point"));
	verify_station(&r, &p, HC_AXIS_X, &pl.worst);

	ck_assert_int_eq(pl.has_analytic, 1);
	ck_assert_int_eq(pl.n_zeros, 2);
	ck_assert_double_eq_tol(pl.zeros[0], 0.1, 1e-15);
	ck_assert_double_eq_tol(pl.zeros[1], 0.5, 1e-15);
	ck_assert_int_eq(pl.zero_admissible[0], 0); /* needs q3 = 180 deg */
	ck_assert_int_eq(pl.zero_admissible[1], 0); /* stretched: inside the margin */
	ck_assert_double_eq_tol(pl.worst_analytic, 0.22361, 5e-6);
	ck_assert_int_eq(pl.worst_admissible, 1);

	/* admissible stretches: on +x from the q3 limit to the margin, on both elbows */
	{
		int i, found = 0;
		const double r150 = sqrt(0.13 + 0.12 * cos(150 * DEG));
		for (i = 0; i < pl.n_intervals; i++)
			if (fabs(pl.interval[i][0] - r150) < 1e-12 &&
			    fabs(pl.interval[i][1] - pl.optimum.s) < 1e-12)
				found |= pl.interval_elbow[i] > 0 ? 1 : 2;
		ck_assert_int_eq(found, 3);
	}
}
END_TEST

START_TEST(worked_example_y)
{
	struct hc_robot r;
	struct hc_planner_cfg p;
	struct hc_axis_plan pl;
	int i, pos = 0, neg = 0;

	parse(example, &r, &p);
	plan(&r, &p, HC_AXIS_Y, &pl);
	ck_assert_int_eq(pl.reachable, 1);
	ck_assert_double_eq_tol(pl.optimum.s, 0.499543, 5e-7);
	ck_assert_int_eq(pl.optimum.elbow, 1);
	ck_assert_double_eq_tol(pl.optimum.q[HC_Q2] / DEG, 88.000, 5e-4);
	ck_assert_double_eq_tol(pl.optimum.q[HC_Q3] / DEG, 5.000, 5e-4);
	ck_assert_double_eq_tol(pl.optimum.error, 1.827e-6, 5e-10);
	/* q2 within +-140 deg lets both half axes and both elbows reach y = +-0.499543 */
	ck_assert_int_eq(pl.n_equivalent, 4);
	for (i = 0; i < pl.n_equivalent; i++) {
		verify_station(&r, &p, HC_AXIS_Y, &pl.equivalent[i]);
		ck_assert_double_eq_tol(fabs(pl.equivalent[i].s), 0.499543, 5e-7);
		ck_assert_double_eq_tol(pl.equivalent[i].error, pl.optimum.error, 1e-15);
		pos += pl.equivalent[i].s > 0;
		neg += pl.equivalent[i].s < 0;
	}
	ck_assert_int_eq(pos, 2);
	ck_assert_int_eq(neg, 2);
	ck_assert_double_eq_tol(pl.worst.error, 34.91e-6, 5e-9);
	ck_assert_double_eq_tol(fabs(pl.worst.s), 0.22361, 5e-6);
}
END_TEST

START_TEST(station_api)
{
	struct hc_robot r;
	struct hc_planner_cfg p;
	struct hc_station st;
	char why[HC_PLAN_TEXT_MAX];
	int ok = -1;

	parse(example, &r, &p);
	ck_assert_int_eq(hc_scara_station(&r, &p, HC_AXIS_X, 0.3, 1, &st, &ok, why, sizeof(why)),
			 0);
	ck_assert_int_eq(ok, 1);
	ck_assert_str_eq(why, "");
	ck_assert_double_eq_tol(st.s, 0.3, 1e-15);
	ck_assert(st.q[HC_Q3] > 0);
	/* end-link angle 0 with unlimited q4 */
	ck_assert_double_eq_tol(remainder(st.q[HC_Q2] + st.q[HC_Q3] + st.q[HC_Q4], 2 * M_PI), 0,
				1e-12);
	ck_assert_double_eq_tol(st.error, hc_scara_axis_error_at(&r, 0.3, 0.01 * DEG), 1e-15);

	ck_assert_int_eq(hc_scara_station(&r, &p, HC_AXIS_X, 0.5, -1, &st, &ok, why, sizeof(why)),
			 0);
	ck_assert_int_eq(ok, 0);
	ck_assert_int_eq(st.singular, 1);
	ck_assert_ptr_nonnull(strstr(why, "singularity margin"));
	ck_assert_int_eq(hc_scara_station(&r, &p, HC_AXIS_X, -0.3, 1, &st, &ok, why, sizeof(why)),
			 0);
	ck_assert_int_eq(ok, 0);
	ck_assert_ptr_nonnull(strstr(why, "q2"));
	ck_assert_int_eq(hc_scara_station(&r, &p, HC_AXIS_Y, 0.50001, 1, &st, &ok, NULL, 0), -EDOM);
	ck_assert_int_eq(hc_scara_station(&r, &p, HC_AXIS_Y, 0.09, 1, &st, &ok, NULL, 0), -EDOM);
	r.kind = HC_KIN_DH;
	ck_assert_int_eq(hc_scara_station(&r, &p, HC_AXIS_Y, 0.3, 1, &st, &ok, NULL, 0), -EINVAL);
	{
		struct hc_axis_plan pl;
		struct hc_error err = {0};
		ck_assert_int_eq(hc_plan_scara(&r, &p, HC_AXIS_X, &pl, &err), -EINVAL);
		ck_assert_ptr_nonnull(strstr(err.msg, "not a SCARA"));
	}
}
END_TEST

/* q4 limits: the turn must stay inside them; the end-link angle is 0 where possible. */
START_TEST(q4_turn_choice)
{
	struct hc_robot r;
	struct hc_planner_cfg p;
	struct hc_axis_plan pl;
	char *text = with("[planner]", "[joint q4]\nmin_deg = -200\nmax_deg = 10\n[planner]");

	parse(text, &r, &p);
	free(text);
	plan(&r, &p, HC_AXIS_X, &pl);
	/* q2 + q3 = 3 deg: q4 = -3 deg works, the turn goes to -183 deg */
	ck_assert_double_eq_tol(pl.optimum.q[HC_Q4], -(pl.optimum.q[HC_Q2] + pl.optimum.q[HC_Q3]),
				1e-15);
	ck_assert_double_eq_tol(pl.optimum.q[HC_Q4] / DEG, -3.0, 1e-3);
	ck_assert_double_eq_tol(pl.optimum.q_turned, pl.optimum.q[HC_Q4] - M_PI, 1e-15);
	verify_station(&r, &p, HC_AXIS_X, &pl.optimum);
	plan(&r, &p, HC_AXIS_Y, &pl);
	/* q2 + q3 = 93 deg: q4 in [-200, -170] or [-20, 10]; -20 is nearest to -93 */
	ck_assert_double_eq_tol(pl.optimum.q[HC_Q4] / DEG, -20.0, 1e-9);
	ck_assert_double_eq_tol(pl.optimum.q_turned / DEG, -200.0, 1e-9);
	verify_station(&r, &p, HC_AXIS_Y, &pl.optimum);
}
END_TEST

/* --- care points (docs/method.md) --- */

/* l3 > l2: the worst pose has q2 = -+90 deg (docs/method.md, care point 2); without limits or
 * margins the optimum is a zero, singular, and all four zero poses tie. */
START_TEST(care_point_l3_longer)
{
	struct hc_robot r;
	struct hc_planner_cfg p = {0};
	struct hc_axis_plan pl;
	int i, singular = 0;

	make_robot(&r, 0.2, 0.3);
	r.joint[HC_Q3].error = 1e-4;
	plan(&r, &p, HC_AXIS_X, &pl);
	ck_assert_int_eq(pl.reachable, 1);
	ck_assert_double_eq_tol(pl.worst.s, sqrt(0.05), 1e-12);
	ck_assert_double_eq_tol(pl.worst.q[HC_Q2] / DEG, -90.0, 1e-9);
	ck_assert_double_eq_tol(pl.worst.error, 0.2 * 1e-4, 1e-15);
	ck_assert_double_eq_tol(pl.worst_analytic, sqrt(0.05), 1e-15);
	ck_assert_int_eq(pl.worst_admissible, 1);

	ck_assert_double_eq_tol(pl.optimum.s, 0.5, 1e-12);
	ck_assert_int_eq(pl.optimum.singular, 1);
	ck_assert_ptr_nonnull(strstr(pl.optimum.decided_by, "analytic zero (stretched)"));
	ck_assert_int_eq(pl.zero_admissible[0], 1);
	ck_assert_int_eq(pl.zero_admissible[1], 1);
	ck_assert_int_eq(pl.n_equivalent, 4); /* stretched and folded, both half axes */
	for (i = 0; i < pl.n_equivalent; i++) {
		singular += pl.equivalent[i].singular;
		ck_assert_double_eq_tol(pl.equivalent[i].error, 0, 1e-15);
		ck_assert(fabs(fabs(pl.equivalent[i].s) - 0.5) < 1e-12 ||
			  fabs(fabs(pl.equivalent[i].s) - 0.1) < 1e-12);
	}
	ck_assert_int_eq(singular, 4);

	/* l3 < l2: q2 + q3 = -+90 at the worst point instead */
	make_robot(&r, 0.3, 0.2);
	r.joint[HC_Q3].error = 1e-4;
	plan(&r, &p, HC_AXIS_X, &pl);
	ck_assert_double_eq_tol(
	    fabs(remainder(pl.worst.q[HC_Q2] + pl.worst.q[HC_Q3], 2 * M_PI)) / DEG, 90.0, 1e-9);
}
END_TEST

/* l2 = l3: the folded end is the base column; never a zero (docs/method.md, care point 3). */
START_TEST(care_point_equal_links)
{
	struct hc_robot r;
	struct hc_planner_cfg p = {0};
	struct hc_axis_plan pl;
	int i;

	make_robot(&r, 0.25, 0.25);
	r.joint[HC_Q3].error = 1e-4;
	plan(&r, &p, HC_AXIS_Y, &pl);
	ck_assert_int_eq(pl.n_zeros, 1);
	ck_assert_double_eq_tol(pl.zeros[0], 0.5, 1e-15);
	ck_assert_int_eq(pl.zero_admissible[0], 1);
	ck_assert_double_eq_tol(pl.optimum.s, 0.5, 1e-12);
	ck_assert_int_eq(pl.n_equivalent, 2);
	for (i = 0; i < pl.n_equivalent; i++)
		ck_assert_double_eq_tol(fabs(pl.equivalent[i].s), 0.5, 1e-12);
	/* toward the base column the error tends to the worst value l e3 */
	ck_assert_double_eq_tol(pl.worst.error, 0.25 * 1e-4, 1e-14);
	ck_assert_double_eq_tol(fabs(pl.worst.s), 0, 1e-12);

	/* with a margin the optimum sits at the margin on the stretched side */
	p.singularity_margin = 5 * DEG;
	plan(&r, &p, HC_AXIS_Y, &pl);
	ck_assert_double_eq_tol(pl.optimum.q[HC_Q3], 5 * DEG, 1e-12);
	ck_assert_double_eq_tol(pl.optimum.error, 0.25 * 0.25 * sin(5 * DEG) / pl.optimum.s * 1e-4,
				1e-15);
	for (i = 0; i < pl.n_equivalent; i++)
		ck_assert(fabs(pl.equivalent[i].s) > 0.4);
}
END_TEST

/* --- unreachable axes --- */

START_TEST(unreachable_axes)
{
	struct hc_robot r;
	struct hc_planner_cfg p;
	struct hc_axis_plan pl;
	char *text;

	/* q3 within +-3 deg, margin 5 deg: both are needed to exclude the axis */
	text = with("min_deg = -150\nmax_deg = 150", "min_deg = -3\nmax_deg = 3");
	parse(text, &r, &p);
	free(text);
	plan(&r, &p, HC_AXIS_X, &pl);
	ck_assert_int_eq(pl.reachable, 0);
	ck_assert_int_eq(pl.n_equivalent, 0);
	ck_assert_ptr_nonnull(strstr(pl.reason, "x axis"));
	ck_assert_ptr_nonnull(strstr(pl.reason, "q3 limits [-3, 3] deg"));
	ck_assert_ptr_nonnull(strstr(pl.reason, "together with singularity margin"));
	ck_assert_ptr_null(strstr(pl.reason, "q2"));

	/* a reach margin larger than half the annulus: it alone excludes the axis */
	text = with("reach_margin_m = 0", "reach_margin_m = 0.21");
	parse(text, &r, &p);
	free(text);
	plan(&r, &p, HC_AXIS_Y, &pl);
	ck_assert_int_eq(pl.reachable, 0);
	ck_assert_ptr_nonnull(strstr(pl.reason, "reach margin 0.21 m"));
	ck_assert_ptr_null(strstr(pl.reason, "q3"));
	ck_assert_ptr_null(strstr(pl.reason, "together"));

	/* q2 confined near 180 deg cannot put the arm on +-y: q2 limits alone */
	text = with("min_deg = -140\nmax_deg = 140", "min_deg = 170\nmax_deg = 190");
	parse(text, &r, &p);
	free(text);
	plan(&r, &p, HC_AXIS_Y, &pl);
	ck_assert_int_eq(pl.reachable, 0);
	ck_assert_ptr_nonnull(strstr(pl.reason, "q2 limits [170, 190] deg"));
	plan(&r, &p, HC_AXIS_X, &pl); /* but they can reach -x */
	ck_assert_int_eq(pl.reachable, 1);
	ck_assert(pl.optimum.s < 0);

	/* q1 cannot reach the height and q4 cannot turn: each excludes the axis on its own */
	text =
	    with("[planner]", "[joint q1]\nmin_m = 0\nmax_m = 0.1\n"
			      "[joint q4]\nmin_deg = -30\nmax_deg = 30\n[planner]\nheight_m = 0.2");
	parse(text, &r, &p);
	free(text);
	plan(&r, &p, HC_AXIS_X, &pl);
	ck_assert_int_eq(pl.reachable, 0);
	ck_assert_ptr_nonnull(strstr(pl.reason, "q1 limits [0, 0.1] m"));
	ck_assert_ptr_nonnull(strstr(pl.reason, "q4 limits [-30, 30] deg"));
	ck_assert_ptr_nonnull(strstr(pl.reason, "on its own"));
	/* the example's own axis constraints are not blamed for it */
	ck_assert_ptr_null(strstr(pl.reason, "q3"));
}
END_TEST

/* Limits beyond +-180 deg from the config: q2 in [100, 260] reaches -x only; the reported
 * angles are the representatives inside the limits. */
START_TEST(limits_beyond_180)
{
	struct hc_robot r;
	struct hc_planner_cfg p;
	struct hc_axis_plan pl;
	char *text = with("min_deg = -140\nmax_deg = 140", "min_deg = 100\nmax_deg = 260");
	int i;

	parse(text, &r, &p);
	free(text);
	ck_assert_double_eq_tol(r.joint[HC_Q2].max, 260 * DEG, 1e-15);
	plan(&r, &p, HC_AXIS_X, &pl);
	ck_assert_int_eq(pl.reachable, 1);
	ck_assert_double_eq_tol(pl.optimum.s, -0.499543, 5e-7);
	ck_assert_int_eq(pl.optimum.elbow, 1);
	ck_assert_double_eq_tol(pl.optimum.q[HC_Q2] / DEG, 178.000, 5e-4);
	ck_assert_int_eq(pl.n_equivalent, 2);
	for (i = 0; i < pl.n_equivalent; i++) {
		verify_station(&r, &p, HC_AXIS_X, &pl.equivalent[i]);
		ck_assert(pl.equivalent[i].q[HC_Q2] >= 100 * DEG &&
			  pl.equivalent[i].q[HC_Q2] <= 260 * DEG);
	}
	ck_assert_double_eq_tol(pl.equivalent[1].q[HC_Q2] / DEG, 182.000, 5e-4);

	/* q3 in [100, 260] deg: only the folded side, on both elbows */
	text = with("[joint q3]\nmin_deg = -150\nmax_deg = 150",
		    "[joint q3]\nmin_deg = 100\nmax_deg = 260");
	parse(text, &r, &p);
	free(text);
	plan(&r, &p, HC_AXIS_X, &pl);
	ck_assert_int_eq(pl.reachable, 1);
	for (i = 0; i < pl.n_equivalent; i++) {
		verify_station(&r, &p, HC_AXIS_X, &pl.equivalent[i]);
		ck_assert(pl.equivalent[i].q[HC_Q3] >= 100 * DEG - 1e-12 &&
			  pl.equivalent[i].q[HC_Q3] <= 260 * DEG + 1e-12);
	}
	/* the best of the folded side is at the margin next to the folded zero */
	ck_assert_double_eq_tol(fabs(remainder(pl.optimum.q[HC_Q3], 2 * M_PI)), 175 * DEG, 1e-12);
	ck_assert_ptr_nonnull(strstr(pl.optimum.decided_by, "folded side"));
}
END_TEST

/* --- against a brute-force scan --- */

static unsigned long long rng_state = 0x2545f4914f6cdd1dull;

static double urand(double lo, double hi)
{
	rng_state = rng_state * 6364136223846793005ull + 1442695040888963407ull;
	return lo + (hi - lo) * (double)(rng_state >> 11) / 9007199254740992.0;
}

static void random_limits(struct hc_joint *j, double min_span)
{
	double u = urand(0, 1);

	if (u < 0.15)
		return; /* unlimited */
	if (u < 0.25) {
		j->min = 100 * DEG;
		j->max = 260 * DEG;
	} else if (u < 0.45) {
		double h = urand(min_span / 2, 180) * DEG;
		j->min = -h;
		j->max = h;
	} else {
		j->min = urand(-300, 120) * DEG;
		j->max = j->min + urand(min_span, 340) * DEG;
	}
}

struct brute {
	int any;
	double emin, emax;
	double branch_min[4];
};

/* Scan r on each half axis and branch, refining every admissibility change by bisection. */
static struct brute scan(const struct hc_robot *r, const struct hc_planner_cfg *p,
			 enum hc_axis axis, const struct hc_axis_plan *pl, int n)
{
	struct brute b = {0, INFINITY, -INFINITY, {INFINITY, INFINITY, INFINITY, INFINITY}};
	double rmin = fabs(r->l2 - r->l3), rmax = r->l2 + r->l3;
	int br, k, i;

	if (rmin < 1e-9 * rmax)
		rmin = 1e-9 * rmax; /* l2 = l3: approach the base column along the axis */
	for (br = 0; br < 4; br++) {
		int sigma = br < 2 ? 1 : -1, elbow = br % 2 ? -1 : 1;
		double prev_r = 0;
		struct pose prev = {0};
		for (k = 0; k <= n; k++) {
			double rr = k == n ? rmax : rmin + (rmax - rmin) * k / n;
			struct pose ps = check_pose(r, p, axis, sigma * rr, elbow);
			if (k > 0 && ps.ok != prev.ok) {
				double lo = prev_r, hi = rr;
				int it;
				struct pose in;
				for (it = 0; it < 60; it++) {
					double mid = 0.5 * (lo + hi);
					if (check_pose(r, p, axis, sigma * mid, elbow).ok ==
					    prev.ok)
						lo = mid;
					else
						hi = mid;
				}
				in = check_pose(r, p, axis, sigma * (prev.ok ? lo : hi), elbow);
				if (in.ok) {
					b.any = 1;
					b.emin = fmin(b.emin, in.error);
					b.emax = fmax(b.emax, in.error);
					b.branch_min[br] = fmin(b.branch_min[br], in.error);
				}
			}
			if (ps.ok) {
				int inside = 0;
				b.any = 1;
				b.emin = fmin(b.emin, ps.error);
				b.emax = fmax(b.emax, ps.error);
				b.branch_min[br] = fmin(b.branch_min[br], ps.error);
				/* an admissible sample lies in a reported stretch of its elbow */
				for (i = 0; i < pl->n_intervals; i++)
					inside |= pl->interval_elbow[i] == elbow &&
						  sigma * rr >= pl->interval[i][0] - 1e-9 &&
						  sigma * rr <= pl->interval[i][1] + 1e-9;
				/* (asserting only on failure: Check marks every passing assertion)
				 */
				if (!inside)
					ck_abort_msg("admissible s = %.9g elbow %d in no interval",
						     sigma * rr, elbow);
			} else {
				/* an inadmissible one lies in none (away from the ends) */
				for (i = 0; i < pl->n_intervals; i++)
					if (pl->interval_elbow[i] == elbow &&
					    sigma * rr > pl->interval[i][0] + 1e-7 &&
					    sigma * rr < pl->interval[i][1] - 1e-7)
						ck_abort_msg("inadmissible s = %.9g elbow %d in "
							     "[%.9g, %.9g]",
							     sigma * rr, elbow, pl->interval[i][0],
							     pl->interval[i][1]);
			}
			prev = ps;
			prev_r = rr;
		}
	}
	return b;
}

START_TEST(random_robots_against_scan)
{
	int n, reachable = 0, unreachable = 0, at_margin = 0, with_wrap = 0;

	for (n = 0; n < 200; n++) {
		struct hc_robot r;
		struct hc_planner_cfg p = {0};
		double l2 = urand(0.1, 1.0), l3 = n % 5 == 0 ? l2 : urand(0.1, 1.0);
		int ax;

		make_robot(&r, l2, l3);
		random_limits(&r.joint[HC_Q2], 30);
		random_limits(&r.joint[HC_Q3], 20);
		if (urand(0, 1) < 0.15)
			random_limits(&r.joint[HC_Q4], 150);
		if (urand(0, 1) < 0.1) {
			r.joint[HC_Q1].min = 0;
			r.joint[HC_Q1].max = 0.3;
			p.height = urand(-0.05, 0.35);
		}
		with_wrap += r.joint[HC_Q2].max > M_PI || r.joint[HC_Q2].min < -M_PI ||
			     r.joint[HC_Q3].max > M_PI || r.joint[HC_Q3].min < -M_PI;
		r.joint[HC_Q1].error = urand(0, 1e-4);
		r.joint[HC_Q2].error = urand(0, 1e-3);
		r.joint[HC_Q3].error = urand(1e-5, 1e-3);
		r.joint[HC_Q4].error = urand(0, 1e-3);
		p.metric = (enum hc_metric)(n % 3);
		p.singularity_margin = urand(0, 1) < 0.25 ? 0 : urand(0.5, 30) * DEG;
		p.reach_margin = urand(0, 1) < 0.5 ? 0 : urand(0, 0.1) * (l2 + l3);

		for (ax = 0; ax < 2; ax++) {
			struct hc_axis_plan pl;
			struct brute b;
			double floor = 1e-12 * (l2 + l3) * 2e-3;
			/* the scan may use the admissibility tolerance (1e-9 rad) beyond a boundary
			 */
			double slack = 1e-8 * (l2 + l3) * 2e-3;
			int i, br;

			plan(&r, &p, (enum hc_axis)ax, &pl);
			b = scan(&r, &p, (enum hc_axis)ax, &pl, 1500);
			if (b.any)
				ck_assert_msg(pl.reachable,
					      "robot %d axis %d: scan finds points, "
					      "planner says '%s'",
					      n, ax, pl.reason);
			if (!pl.reachable) {
				unreachable++;
				ck_assert_ptr_nonnull(strstr(pl.reason, "excluded by"));
				continue;
			}
			reachable++;
			at_margin += strstr(pl.optimum.decided_by, "margin") != NULL;
			ck_assert_int_ge(pl.n_equivalent, 1);
			ck_assert_mem_eq(&pl.optimum, &pl.equivalent[0], sizeof(pl.optimum));
			for (i = 0; i < pl.n_equivalent; i++) {
				verify_station(&r, &p, (enum hc_axis)ax, &pl.equivalent[i]);
				ck_assert(pl.equivalent[i].error <=
					  pl.optimum.error * (1 + 1e-9) + floor);
			}
			verify_station(&r, &p, (enum hc_axis)ax, &pl.worst);
			if (!b.any)
				continue; /* an admissible stretch shorter than the scan's step */
			/* never worse than the scan; the worst never below it */
			ck_assert_msg(pl.optimum.error <= b.emin * (1 + 1e-9) + slack,
				      "robot %d axis %d: optimum %.12g, scan %.12g (%s)", n, ax,
				      pl.optimum.error, b.emin, pl.optimum.decided_by);
			ck_assert_msg(pl.worst.error >= b.emax * (1 - 1e-9) - slack &&
					  pl.worst.error <= b.emax * (1 + 1e-4) + floor,
				      "robot %d axis %d: worst %.12g, scan %.12g", n, ax,
				      pl.worst.error, b.emax);
			/* a branch whose own best ties with the optimum has an equivalent pose */
			for (br = 0; br < 4; br++) {
				int sigma = br < 2 ? 1 : -1, elbow = br % 2 ? -1 : 1, found = 0;
				if (!(b.branch_min[br] <= pl.optimum.error * (1 + 1e-10) + floor))
					continue;
				for (i = 0; i < pl.n_equivalent; i++)
					found |= (pl.equivalent[i].s > 0 ? 1 : -1) == sigma &&
						 (pl.equivalent[i].elbow == elbow ||
						  pl.equivalent[i].singular);
				ck_assert_msg(found,
					      "robot %d axis %d: branch %d ties, no equivalent", n,
					      ax, br);
			}
		}
	}
	/* the random set covers what it is meant to */
	ck_assert_int_gt(reachable, 200);
	ck_assert_int_gt(unreachable, 0);
	ck_assert_int_gt(at_margin, 20);
	ck_assert_int_gt(with_wrap, 20);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("plan_scara");
	TCase *tc = tcase_create("core");

	tcase_set_timeout(tc, 120);
	tcase_add_test(tc, worked_example_x);
	tcase_add_test(tc, worked_example_y);
	tcase_add_test(tc, station_api);
	tcase_add_test(tc, q4_turn_choice);
	tcase_add_test(tc, care_point_l3_longer);
	tcase_add_test(tc, care_point_equal_links);
	tcase_add_test(tc, unreachable_axes);
	tcase_add_test(tc, limits_beyond_180);
	tcase_add_test(tc, random_robots_against_scan);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
