/* The numerical planner for any chain: the SCARA written as DH against the exact SCARA planner
 * (the worked example and random robots), the six-joint arm against a dense random sampling of
 * its admissible poses, unreachable axes, the singular stretched pose, and hc_plan_axis. */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <headcal/hc_config.h>
#include <headcal/hc_kin.h>
#include <headcal/hc_plan.h>
#include <headcal/hc_robot.h>

#define DEG   (M_PI / 180.0)
#define S_TOL 10e-6	    /* m: the agreement required with the exact planner */
#define Q_TOL (0.001 * DEG) /* rad */

static unsigned long long rng_state;

static double urand(double lo, double hi)
{
	rng_state ^= rng_state >> 12;
	rng_state ^= rng_state << 25;
	rng_state ^= rng_state >> 27;
	return lo + (hi - lo) * (double)((rng_state * 2685821657736338717ULL) >> 11) * 0x1.0p-53;
}

static void load(const char *name, struct hc_config *c)
{
	const char *top = getenv("HEADCAL_SOURCE_DIR");
	char path[4096];
	struct hc_error err = {0};

	snprintf(path, sizeof(path), "%s/examples/%s", top ? top : HEADCAL_SOURCE_DIR, name);
	ck_assert_msg(hc_config_load(path, c, &err) == 0, "%s: %s", path, err.msg);
}

static double qdiff(const struct hc_joint *j, double a, double b)
{
	return j->type == HC_JOINT_REVOLUTE ? remainder(a - b, 2 * M_PI) : a - b;
}

static int same_station(const struct hc_robot *r, const struct hc_station *a,
			const struct hc_station *b)
{
	if (fabs(a->s - b->s) > S_TOL)
		return 0;
	for (int k = 0; k < r->n_joints; k++)
		if (fabs(qdiff(&r->joint[k], a->q[k], b->q[k])) >
		    (r->joint[k].type == HC_JOINT_REVOLUTE ? Q_TOL : S_TOL))
			return 0;
	return 1;
}

/* largest deviation seen from the exact planner's optima (reported by the random test) */
static double max_ds, max_dq;

static void track(const struct hc_robot *r, const struct hc_station *a, const struct hc_station *b)
{
	max_ds = fmax(max_ds, fabs(a->s - b->s));
	for (int k = 0; k < r->n_joints; k++)
		if (r->joint[k].type == HC_JOINT_REVOLUTE)
			max_dq = fmax(max_dq, fabs(qdiff(&r->joint[k], a->q[k], b->q[k])));
}

static void print_station(const char *what, const struct hc_station *st, int n)
{
	fprintf(stderr, "  %s s %.9f error %.6g um q", what, st->s, st->error * 1e6);
	for (int k = 0; k < n; k++)
		fprintf(stderr, " %.6f", st->q[k] / DEG);
	fprintf(stderr, " [%s]\n", st->decided_by);
}

/* The chain planner on the SCARA written as DH must give the exact planner's optimum and the
 * same set of equivalent optima. */
static void compare_with_exact(const struct hc_robot *scara, const struct hc_planner_cfg *cfg,
			       enum hc_axis axis, const char *label)
{
	struct hc_robot dh;
	struct hc_axis_plan ex, nu;
	struct hc_error err = {0};

	hc_scara_as_dh(scara, &dh);
	ck_assert_int_eq(hc_plan_scara(scara, cfg, axis, &ex, &err), 0);
	ck_assert_msg(hc_plan_chain(&dh, cfg, axis, &nu, &err) == 0, "%s: %s", label, err.msg);
	ck_assert_msg(nu.reachable == ex.reachable,
		      "%s axis %s: chain reachable %d (%s), exact %d (%s)", label,
		      hc_axis_name(axis), nu.reachable, nu.reason, ex.reachable, ex.reason);
	if (!ex.reachable) {
		ck_assert_msg(nu.reason[0] != '\0', "%s: no reason", label);
		return;
	}
	const int ok = same_station(&dh, &nu.optimum, &ex.optimum) &&
		       fabs(nu.optimum.error - ex.optimum.error) <= 1e-6 * ex.optimum.error + 1e-13;
	if (!ok || nu.n_equivalent != ex.n_equivalent) {
		fprintf(stderr, "%s axis %s: l2 %g l3 %g metric %s\n", label, hc_axis_name(axis),
			scara->l2, scara->l3, hc_metric_name(cfg->metric));
		for (int k = 0; k < ex.n_equivalent; k++)
			print_station("exact", &ex.equivalent[k], 4);
		for (int k = 0; k < nu.n_equivalent; k++)
			print_station("chain", &nu.equivalent[k], 4);
	}
	ck_assert_msg(ok, "%s axis %s: optimum differs", label, hc_axis_name(axis));
	ck_assert_int_eq(nu.n_equivalent, ex.n_equivalent);
	track(&dh, &nu.optimum, &ex.optimum);
	for (int k = 0; k < ex.n_equivalent; k++) {
		int found = 0;
		for (int m = 0; m < nu.n_equivalent; m++)
			if (same_station(&dh, &ex.equivalent[k], &nu.equivalent[m])) {
				found = 1;
				track(&dh, &ex.equivalent[k], &nu.equivalent[m]);
			}
		ck_assert_msg(found, "%s axis %s: exact equivalent %d not found", label,
			      hc_axis_name(axis), k);
	}
	ck_assert_int_eq(nu.optimum.elbow, 0);
	ck_assert_int_eq(nu.has_analytic, 0);
	/* the worst point: the same largest error */
	ck_assert_msg(fabs(nu.worst.error - ex.worst.error) <= 1e-6 * ex.worst.error + 1e-13,
		      "%s axis %s: worst %.9g vs exact %.9g", label, hc_axis_name(axis),
		      nu.worst.error, ex.worst.error);
}

START_TEST(worked_example_matches_exact_planner)
{
	struct hc_config sc, dc;
	struct hc_robot dh;
	struct hc_axis_plan p;
	struct hc_error err = {0};

	load("scara1.conf", &sc);
	load("scara1-dh.conf", &dc);
	compare_with_exact(&sc.robot, &sc.planner, HC_AXIS_X, "worked example");
	compare_with_exact(&sc.robot, &sc.planner, HC_AXIS_Y, "worked example");

	/* the example file is the same robot as hc_scara_as_dh gives */
	hc_scara_as_dh(&sc.robot, &dh);
	ck_assert_int_eq(dc.robot.n_joints, 4);
	for (int k = 0; k < 4; k++) {
		ck_assert_int_eq(dc.robot.joint[k].type, dh.joint[k].type);
		ck_assert_double_eq_tol(dc.robot.joint[k].a, dh.joint[k].a, 1e-15);
		ck_assert_double_eq_tol(dc.robot.joint[k].error, dh.joint[k].error, 1e-15);
	}
	/* the worked example's figures (docs/method.md) */
	ck_assert_int_eq(hc_plan_chain(&dc.robot, &dc.planner, HC_AXIS_X, &p, &err), 0);
	ck_assert_int_eq(p.reachable, 1);
	ck_assert_double_eq_tol(p.optimum.s, 0.499543, 1e-6);
	ck_assert_double_eq_tol(p.optimum.q[1] / DEG, -2.000, 0.001);
	ck_assert_double_eq_tol(p.optimum.q[2] / DEG, 5.000, 0.001);
	ck_assert_double_eq_tol(p.optimum.error, 1.827e-6, 1e-9);
	ck_assert_int_eq(p.n_equivalent, 2);
	ck_assert_ptr_nonnull(strstr(p.optimum.decided_by, "singularity margin"));
	ck_assert_int_eq(p.optimum.singular, 0);
	ck_assert_double_eq_tol(fabs(p.worst.s), 0.22361, 1e-5);
	ck_assert_double_eq_tol(p.worst.error, 34.91e-6, 0.01e-6);
	ck_assert_int_eq(hc_plan_chain(&dc.robot, &dc.planner, HC_AXIS_Y, &p, &err), 0);
	ck_assert_double_eq_tol(p.optimum.s, 0.499543, 1e-6);
	ck_assert_double_eq_tol(p.optimum.q[1] / DEG, 88.000, 0.001);
	ck_assert_double_eq_tol(p.optimum.q[2] / DEG, 5.000, 0.001);
}
END_TEST

static void random_scara(struct hc_robot *r, struct hc_planner_cfg *cfg, int trial)
{
	memset(r, 0, sizeof(*r));
	memset(cfg, 0, sizeof(*cfg));
	r->kind = HC_KIN_SCARA;
	snprintf(r->name, sizeof(r->name), "random%d", trial);
	do {
		r->l2 = urand(0.15, 0.6);
		r->l3 = urand(0.1, 0.5);
	} while (fabs(r->l2 - r->l3) < 0.02);
	r->n_joints = 4;
	for (int i = 0; i < 4; i++) {
		struct hc_joint *j = &r->joint[i];
		snprintf(j->name, sizeof(j->name), "q%d", i + 1);
		j->type = i == HC_Q1 ? HC_JOINT_PRISMATIC : HC_JOINT_REVOLUTE;
		j->min = -INFINITY;
		j->max = INFINITY;
	}
	r->joint[HC_Q2].min = -urand(60, 175) * DEG;
	r->joint[HC_Q2].max = urand(60, 175) * DEG;
	r->joint[HC_Q3].min = -urand(100, 175) * DEG;
	r->joint[HC_Q3].max = urand(100, 175) * DEG;
	if (trial % 2) {
		r->joint[HC_Q4].min = -200 * DEG;
		r->joint[HC_Q4].max = 200 * DEG;
	}
	r->joint[HC_Q2].error = urand(0.002, 0.02) * DEG;
	r->joint[HC_Q3].error = urand(0.002, 0.02) * DEG;
	r->joint[HC_Q4].error = 0.01 * DEG;
	cfg->metric = (enum hc_metric)(trial % 3);
	cfg->singularity_margin = urand(1, 10) * DEG;
	cfg->reach_margin = trial % 4 < 2 ? 0.0 : urand(0.001, 0.03);
	switch (trial % 5) {
	case 1: /* the elbow folds past 180 deg and no singularity margin: both zeros admissible */
		r->joint[HC_Q3].min = -urand(185, 220) * DEG;
		r->joint[HC_Q3].max = urand(185, 220) * DEG;
		cfg->singularity_margin = 0;
		break;
	case 2: /* a narrow shoulder range: limits decide, or exclude a half axis or the axis */
		r->joint[HC_Q2].min = urand(-60, 20) * DEG;
		r->joint[HC_Q2].max = r->joint[HC_Q2].min + urand(20, 60) * DEG;
		break;
	case 3: /* limits beyond +-180 deg that do not contain 0 */
		r->joint[HC_Q2].min = urand(100, 150) * DEG;
		r->joint[HC_Q2].max = urand(250, 300) * DEG;
		break;
	}
	cfg->height = 0;
	cfg->starts = 32;
	cfg->seed = trial + 1;
}

START_TEST(random_scaras_match_exact_planner)
{
	rng_state = 0x1234567ULL;
	for (int trial = 0; trial < 20; trial++) {
		struct hc_robot r;
		struct hc_planner_cfg cfg;
		char label[32];

		random_scara(&r, &cfg, trial);
		snprintf(label, sizeof(label), "random robot %d", trial);
		compare_with_exact(&r, &cfg, HC_AXIS_X, label);
		compare_with_exact(&r, &cfg, HC_AXIS_Y, label);
	}
	fprintf(stderr,
		"random SCARAs: largest deviation from the exact planner %.3g m in s, "
		"%.3g deg in the joints\n",
		max_ds, max_dq / DEG);
}
END_TEST

/* Without a singularity margin, and with a q3 range that keeps the folded zero out, the optimum
 * is the stretched pose: zero error, singular, on the reach boundary. */
START_TEST(no_margin_gives_singular_stretched_pose)
{
	struct hc_config c;
	struct hc_axis_plan p;
	struct hc_error err = {0};

	load("scara1-dh.conf", &c);
	c.planner.singularity_margin = 0;
	ck_assert_int_eq(hc_plan_chain(&c.robot, &c.planner, HC_AXIS_X, &p, &err), 0);
	ck_assert_int_eq(p.reachable, 1);
	ck_assert_double_eq_tol(fabs(p.optimum.s), 0.5, 1e-7);
	ck_assert_double_le_tol(p.optimum.error, 0.0, 1e-12);
	ck_assert_int_eq(p.optimum.singular, 1);
	ck_assert_ptr_nonnull(strstr(p.optimum.decided_by, "singular"));
	load("scara1.conf", &c);
	c.planner.singularity_margin = 0;
	compare_with_exact(&c.robot, &c.planner, HC_AXIS_X, "no margin");
	compare_with_exact(&c.robot, &c.planner, HC_AXIS_Y, "no margin");
}
END_TEST

/* --- the six-joint arm --- */

static double norm3(const double v[3])
{
	return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

/* Sine and reach terms of the elbow pair (i, j) at q, computed from the axes. */
static void pair_terms(const struct hc_robot *r, const double *q, int i, int j, double *w,
		       double *rout, double *rin)
{
	double z[3 * (HC_MAX_JOINTS + 1)], o[3 * (HC_MAX_JOINTS + 1)], p[3], u1[3], u2[3], us[3];
	hc_dh_axes(r, q, z, o);
	hc_robot_flange(r, q, p);
	const double *zh = z + 3 * j;
	double v1[3], v2[3], d1 = 0, d2 = 0;
	for (int k = 0; k < 3; k++) {
		v1[k] = o[3 * j + k] - o[3 * i + k];
		v2[k] = p[k] - o[3 * j + k];
		d1 += zh[k] * v1[k];
		d2 += zh[k] * v2[k];
	}
	for (int k = 0; k < 3; k++) {
		u1[k] = v1[k] - d1 * zh[k];
		u2[k] = v2[k] - d2 * zh[k];
		us[k] = u1[k] + u2[k];
	}
	const double c[3] = {u1[1] * u2[2] - u1[2] * u2[1], u1[2] * u2[0] - u1[0] * u2[2],
			     u1[0] * u2[1] - u1[1] * u2[0]};
	const double n1 = norm3(u1), n2 = norm3(u2), ns = norm3(us);
	*w = (c[0] * zh[0] + c[1] * zh[1] + c[2] * zh[2]) / (n1 * n2);
	*rout = n1 + n2 - ns;
	*rin = ns - fabs(n1 - n2);
}

/* The elbow pairs of the six-joint arms here (0-based joints, written down from their
 * geometry, not asked of the planner): joints 2-3, and for the UR5 also 3-4. */
static int arm_pairs(const struct hc_robot *r, int pair[][2])
{
	int n = 0;
	pair[n][0] = 1;
	pair[n++][1] = 2;
	if (!strcmp(r->name, "ur5")) {
		pair[n][0] = 2;
		pair[n++][1] = 3;
	}
	return n;
}

/* The waist margins of docs/planner-chain.md: the sine of the angle between the flange's
 * horizontal position and joint 2's axis (0 with the flange on the waist axis), and the
 * flange's distance |u| from the singular set. */
static double waist_sine(const struct hc_robot *r, const double *q, double *u)
{
	double z[3 * (HC_MAX_JOINTS + 1)], o[3 * (HC_MAX_JOINTS + 1)], p[3];
	hc_dh_axes(r, q, z, o);
	hc_robot_flange(r, q, p);
	const double rr = hypot(p[0], p[1]);
	*u = fabs(p[0] * z[4] - p[1] * z[3]);
	return rr > 1e-12 ? *u / rr : 0.0;
}

static int admissible(const struct hc_robot *r, const struct hc_planner_cfg *cfg, double *q,
		      double tol)
{
	double w, ro, ri;
	int pair[4][2];
	const int np = arm_pairs(r, pair);
	for (int k = 0; k < r->n_joints - 1; k++) {
		q[k] = hc_joint_wrap(&r->joint[k], q[k]);
		if (!hc_joint_admissible(&r->joint[k], q[k], tol))
			return 0;
	}
	for (int k = 0; k < np; k++) {
		pair_terms(r, q, pair[k][0], pair[k][1], &w, &ro, &ri);
		if (fabs(w) < sin(cfg->singularity_margin) - tol || ro < cfg->reach_margin - tol ||
		    ri < cfg->reach_margin - tol)
			return 0;
	}
	if (r->n_joints != 6) /* the waist and the wrist: the six-joint arms */
		return 1;
	double u;
	if (waist_sine(r, q, &u) < sin(cfg->singularity_margin) - tol ||
	    u < cfg->reach_margin - tol)
		return 0;
	/* the wrist: joints 4 and 6 not within the margin of parallel */
	double z[3 * (HC_MAX_JOINTS + 1)], o[3 * (HC_MAX_JOINTS + 1)];
	hc_dh_axes(r, q, z, o);
	const double *a = z + 9, *b = z + 15;
	const double cx[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
			      a[0] * b[1] - a[1] * b[0]};
	return norm3(cx) >= sin(cfg->singularity_margin) - tol;
}

/* The four conditions of a station (flange on the axis at the height, end-link axis vertical)
 * and their Jacobian with respect to q[0..n-2]. */
static void residual(const struct hc_robot *r, const struct hc_planner_cfg *cfg, enum hc_axis ax,
		     const double *q, double res[4], double Jr[4][HC_MAX_JOINTS])
{
	double p[3], J[3 * HC_MAX_JOINTS], z[3 * (HC_MAX_JOINTS + 1)], o[3 * (HC_MAX_JOINTS + 1)];
	const int n = r->n_joints, off = ax == HC_AXIS_X ? 1 : 0;
	hc_robot_flange(r, q, p);
	hc_robot_jacobian(r, q, J);
	hc_dh_axes(r, q, z, o);
	const double *ze = z + 3 * (n - 1);
	res[0] = p[off];
	res[1] = p[2] - cfg->height;
	res[2] = ze[0];
	res[3] = ze[1];
	for (int k = 0; k < n - 1; k++) {
		const double *zk = z + 3 * k; /* d ze / d q_k = z_k x ze (revolute) */
		Jr[0][k] = J[3 * k + off];
		Jr[1][k] = J[3 * k + 2];
		Jr[2][k] = zk[1] * ze[2] - zk[2] * ze[1];
		Jr[3][k] = zk[2] * ze[0] - zk[0] * ze[2];
	}
}

/* Gauss-Jordan elimination with partial pivoting of the n x (n + 1) row-major system A: the
 * solution is A[a][n] / A[a][a] afterwards. 0 when a pivot is below tiny. */
static int gauss_jordan(int n, double *A, double tiny)
{
	const int w = n + 1;
	for (int c = 0; c < n; c++) {
		int pv = c;
		for (int a = c + 1; a < n; a++)
			if (fabs(A[a * w + c]) > fabs(A[pv * w + c]))
				pv = a;
		if (fabs(A[pv * w + c]) < tiny)
			return 0;
		for (int b = 0; b < w; b++) {
			const double t = A[c * w + b];
			A[c * w + b] = A[pv * w + b];
			A[pv * w + b] = t;
		}
		for (int a = 0; a < n; a++)
			if (a != c) {
				const double f = A[a * w + c] / A[c * w + c];
				for (int b = c; b < w; b++)
					A[a * w + b] -= f * A[c * w + b];
			}
	}
	return 1;
}

/* Gauss-Newton projection onto the station manifold (minimum-norm steps). */
static int project(const struct hc_robot *r, const struct hc_planner_cfg *cfg, enum hc_axis ax,
		   double *q)
{
	const int m = r->n_joints - 1;
	for (int it = 0; it < 40; it++) {
		double res[4], Jr[4][HC_MAX_JOINTS], A[4][5];
		residual(r, cfg, ax, q, res, Jr);
		if (fabs(res[0]) + fabs(res[1]) + fabs(res[2]) + fabs(res[3]) < 1e-13)
			return 1;
		for (int a = 0; a < 4; a++) {
			for (int b = 0; b < 4; b++) {
				A[a][b] = 0;
				for (int k = 0; k < m; k++)
					A[a][b] += Jr[a][k] * Jr[b][k];
			}
			A[a][4] = res[a];
		}
		if (!gauss_jordan(4, &A[0][0], 1e-14))
			return 0;
		for (int k = 0; k < m; k++) {
			double d = 0;
			for (int a = 0; a < 4; a++)
				d += Jr[a][k] * A[a][4] / A[a][a];
			q[k] -= d;
		}
	}
	return 0;
}

static double error_at(const struct hc_robot *r, const struct hc_planner_cfg *cfg, enum hc_axis ax,
		       const double *q)
{
	double J[3 * HC_MAX_JOINTS];
	const double a[3] = {ax == HC_AXIS_X, ax == HC_AXIS_Y, 0};
	hc_robot_axis_point_jacobian(r, q, J);
	return hc_axis_error(r, J, a, cfg->metric);
}

static void check_station(const struct hc_robot *r, const struct hc_planner_cfg *cfg,
			  enum hc_axis ax, const struct hc_station *st)
{
	double p[3], z[3 * (HC_MAX_JOINTS + 1)], o[3 * (HC_MAX_JOINTS + 1)], q[HC_MAX_JOINTS];
	const int n = r->n_joints;

	memcpy(q, st->q, sizeof(q));
	hc_robot_flange(r, q, p);
	ck_assert_double_le_tol(fabs(p[ax == HC_AXIS_X ? 1 : 0]), 0.0, 1e-9);
	ck_assert_double_eq_tol(p[ax == HC_AXIS_X ? 0 : 1], st->s, 1e-12);
	ck_assert_double_eq_tol(p[2], cfg->height, 1e-9);
	hc_dh_axes(r, q, z, o);
	ck_assert_double_le_tol(hypot(z[3 * (n - 1)], z[3 * (n - 1) + 1]), 0.0, 1e-9);
	for (int k = 0; k < n; k++)
		ck_assert_msg(q[k] >= r->joint[k].min - 1e-12 && q[k] <= r->joint[k].max + 1e-12,
			      "joint %d = %g deg outside its limits", k + 1, q[k] / DEG);
	ck_assert_msg(st->q_turned >= r->joint[n - 1].min && st->q_turned <= r->joint[n - 1].max &&
			  fabs(fabs(st->q_turned - q[n - 1]) - M_PI) < 1e-12,
		      "the turn leaves joint %d's limits", n);
	ck_assert(admissible(r, cfg, q, 1e-9));
	ck_assert_double_eq_tol(error_at(r, cfg, ax, q), st->error, 1e-15);
	ck_assert_int_eq(st->elbow, 0);
	ck_assert(st->decided_by[0] != '\0');
}

/* The least and largest error over the admissible poses that n random joint vectors project
 * onto (the station manifold); returns how many were admissible. */
static int sample_errors(const struct hc_robot *r, const struct hc_planner_cfg *cfg,
			 enum hc_axis ax, int n, double *best, double *worst)
{
	int feasible = 0;
	*best = INFINITY;
	*worst = 0;
	for (int t = 0; t < n; t++) {
		double q[HC_MAX_JOINTS] = {0};
		for (int k = 0; k < r->n_joints - 1; k++)
			q[k] = urand(fmax(r->joint[k].min, -2 * M_PI),
				     fmin(r->joint[k].max, 2 * M_PI));
		if (!project(r, cfg, ax, q) || !admissible(r, cfg, q, 0))
			continue;
		const double e = error_at(r, cfg, ax, q);
		feasible++;
		*best = fmin(*best, e);
		*worst = fmax(*worst, e);
	}
	return feasible;
}

START_TEST(arm6_plan_beats_dense_sampling)
{
	struct hc_config c;
	const enum hc_axis ax = (enum hc_axis)(_i % 2);
	struct hc_axis_plan p;
	struct hc_error err = {0};
	double best, worst;
	int feasible;

	load("arm6.conf", &c);
	c.planner.metric = (enum hc_metric)(_i / 2 % 3);
	/* the head 80 mm below the flange (the file's), level with it, or 250 mm below: the
	 * error is judged at the end-link axis's point at the head's height */
	if (_i >= 6)
		c.robot.tool[2] = _i >= 12 ? 0.25 : 0.0;
	const struct hc_robot *r = &c.robot;
	ck_assert_int_eq(r->n_joints, 6);
	ck_assert_int_eq(hc_plan_chain(r, &c.planner, ax, &p, &err), 0);
	ck_assert_msg(p.reachable, "%s", p.reason);
	check_station(r, &c.planner, ax, &p.optimum);
	check_station(r, &c.planner, ax, &p.worst);
	for (int k = 0; k < p.n_equivalent; k++)
		check_station(r, &c.planner, ax, &p.equivalent[k]);

	rng_state = 0xfeedULL + (unsigned)_i;
	feasible = sample_errors(r, &c.planner, ax, 20000, &best, &worst);
	fprintf(stderr,
		"arm6 axis %s metric %s head %g mm: plan %.6g um (worst %.6g um), sampling %.6g um "
		"(worst %.6g) over %d admissible poses\n",
		hc_axis_name(ax), hc_metric_name(c.planner.metric), r->tool[2] * 1e3,
		p.optimum.error * 1e6, p.worst.error * 1e6, best * 1e6, worst * 1e6, feasible);
	ck_assert_int_gt(feasible, 1000);
	ck_assert_double_le(p.optimum.error, best + 1e-12);
	ck_assert_double_ge(p.worst.error, worst - 1e-12);
}
END_TEST

/* --- published six-joint arms: every equivalent pose, whatever the seed --- */

/* One Newton solve of the square station system at s: flange at s on the axis at the height,
 * joint 6's axis vertical (five equations in joints 1-5). 1 when it converges. */
static int station_newton(const struct hc_robot *r, const struct hc_planner_cfg *cfg,
			  enum hc_axis ax, double s, double *q)
{
	const int m = r->n_joints - 1, al = ax == HC_AXIS_X ? 0 : 1;
	for (int it = 0; it < 30; it++) {
		double p[3], J[3 * HC_MAX_JOINTS], z[3 * (HC_MAX_JOINTS + 1)],
		    o[3 * (HC_MAX_JOINTS + 1)], A[5][6];
		hc_robot_flange(r, q, p);
		hc_robot_jacobian(r, q, J);
		hc_dh_axes(r, q, z, o);
		const double *ze = z + 3 * m;
		const double res[5] = {p[al] - s, p[1 - al], p[2] - cfg->height, ze[0], ze[1]};
		double rn = 0;
		for (int a = 0; a < 5; a++)
			rn += fabs(res[a]);
		if (rn < 1e-13)
			return 1;
		for (int k = 0; k < m; k++) {
			const double *zk = z + 3 * k;
			A[0][k] = J[3 * k + al];
			A[1][k] = J[3 * k + 1 - al];
			A[2][k] = J[3 * k + 2];
			A[3][k] = zk[1] * ze[2] - zk[2] * ze[1];
			A[4][k] = zk[2] * ze[0] - zk[0] * ze[2];
		}
		for (int a = 0; a < 5; a++)
			A[a][5] = res[a];
		if (!gauss_jordan(5, &A[0][0], 1e-13))
			return 0;
		double step = 0;
		for (int k = 0; k < 5; k++)
			step = fmax(step, fabs(A[k][5] / A[k][k]));
		const double damp =
		    step > 0.5 ? 0.5 / step : 1.0; /* keep far starts from flying off */
		for (int k = 0; k < 5; k++)
			q[k] -= damp * A[k][5] / A[k][k];
	}
	return 0;
}

static int same_mod_2pi(const double *a, const double *b, int m)
{
	for (int k = 0; k < m; k++)
		if (fabs(remainder(a[k] - b[k], 2 * M_PI)) > 1e-6)
			return 0;
	return 1;
}

/* The independent count: every admissible pose at +-s (each |s| the plan lists) with the
 * optimum's error, from 4000 random starts of station_newton per station. */
static int dense_count(const struct hc_robot *r, const struct hc_planner_cfg *cfg, enum hc_axis ax,
		       const struct hc_axis_plan *p)
{
	double found[64][HC_MAX_JOINTS], done[HC_PLAN_MAX_EQUIV];
	int nf = 0, nd = 0;
	const double e0 = p->optimum.error, tie = 1e-6 * e0 + 1e-16;
	for (int e = 0; e < p->n_equivalent; e++) {
		int seen = 0;
		for (int d = 0; d < nd; d++)
			seen |= fabs(done[d] - fabs(p->equivalent[e].s)) < 1e-9;
		if (seen)
			continue;
		done[nd++] = fabs(p->equivalent[e].s);
		for (int sg = -1; sg <= 1; sg += 2)
			for (int t = 0; t < 4000; t++) {
				double q[HC_MAX_JOINTS] = {0};
				for (int k = 0; k < r->n_joints - 1; k++)
					q[k] = urand(-M_PI, M_PI);
				if (!station_newton(r, cfg, ax, sg * fabs(p->equivalent[e].s), q) ||
				    !admissible(r, cfg, q, 1e-9))
					continue;
				if (fabs(error_at(r, cfg, ax, q) - e0) > tie)
					continue;
				int dup = 0;
				for (int f = 0; f < nf && !dup; f++)
					dup = same_mod_2pi(found[f], q, r->n_joints - 1);
				if (!dup && nf < 64)
					memcpy(found[nf++], q, sizeof(found[0]));
			}
	}
	return nf;
}

static const char *const six_axis[] = {"arm6.conf", "ur5.conf", "irb120.conf"};

/* For each arm and axis: the same equivalent poses for seeds 1-5 (and starts 6 or 200), each
 * a checked station, as many as the dense solve finds; none of 20000 projected admissible
 * poses below the optimum or above the worst point. */
START_TEST(six_axis_arms_list_every_equivalent)
{
	struct hc_config c;
	const enum hc_axis ax = (enum hc_axis)(_i % 2);
	struct hc_axis_plan p, first;
	struct hc_error err = {0};

	load(six_axis[_i / 2], &c);
	const struct hc_robot *r = &c.robot;
	for (int seed = 1; seed <= 7; seed++) {
		c.planner.seed = seed <= 5 ? seed : 1;
		c.planner.starts = seed == 6 ? 6 : seed == 7 ? 200 : 48;
		ck_assert_int_eq(hc_plan_chain(r, &c.planner, ax, &p, &err), 0);
		ck_assert_msg(p.reachable, "%s: %s", r->name, p.reason);
		check_station(r, &c.planner, ax, &p.optimum);
		check_station(r, &c.planner, ax, &p.worst);
		for (int k = 0; k < p.n_equivalent; k++) {
			check_station(r, &c.planner, ax, &p.equivalent[k]);
			ck_assert_double_eq_tol(p.equivalent[k].error, p.optimum.error,
						1e-6 * p.optimum.error);
			for (int l = 0; l < k; l++)
				ck_assert(!same_mod_2pi(p.equivalent[k].q, p.equivalent[l].q,
							r->n_joints - 1));
		}
		if (seed == 1) {
			first = p;
			continue;
		}
		ck_assert_int_eq(p.n_equivalent, first.n_equivalent);
		for (int k = 0; k < p.n_equivalent; k++)
			ck_assert(same_station(r, &p.equivalent[k], &first.equivalent[k]));
	}

	rng_state = 0xabcdefULL + (unsigned)_i;
	const int dense = dense_count(r, &c.planner, ax, &first);
	double best, worst;
	const int feasible = sample_errors(r, &c.planner, ax, 20000, &best, &worst);
	fprintf(stderr,
		"%s axis %s: optimum s %+.6f m %.6g um [%s], %d equivalent (dense solve %d), worst "
		"%.6g um; sampling %.6g .. %.6g um over %d poses\n",
		r->name, hc_axis_name(ax), first.optimum.s, first.optimum.error * 1e6,
		first.optimum.decided_by, first.n_equivalent, dense, first.worst.error * 1e6,
		best * 1e6, worst * 1e6, feasible);
	ck_assert_int_eq(dense, first.n_equivalent);
	ck_assert_int_gt(feasible, 300); /* the IRB 120's limits keep most projections out */
	ck_assert_double_le(first.optimum.error, best + 1e-12);
	ck_assert_double_ge(first.worst.error, worst - 1e-12);
	/* no singular plan by default */
	ck_assert_int_eq(first.optimum.singular, 0);
}
END_TEST

/* Without the singularity and reach margins the IRB 120's best station is singular, the flange on
 * the waist axis (any q1 keeps it there): a continuum the curves only touch, found by the
 * multistart that then runs too, reported as singular. */
START_TEST(no_margin_six_axis_singular_continuum)
{
	struct hc_config c;
	struct hc_axis_plan p;
	struct hc_error err = {0};
	double best, worst;

	load("irb120.conf", &c);
	c.planner.singularity_margin = 0;
	c.planner.reach_margin = 0;
	ck_assert_int_eq(hc_plan_chain(&c.robot, &c.planner, HC_AXIS_X, &p, &err), 0);
	ck_assert(p.reachable);
	check_station(&c.robot, &c.planner, HC_AXIS_X, &p.optimum);
	ck_assert_double_le_tol(fabs(p.optimum.s), 0.0, 1e-9);
	ck_assert_int_eq(p.optimum.singular, 1);
	rng_state = 0x5eedULL;
	sample_errors(&c.robot, &c.planner, HC_AXIS_X, 20000, &best, &worst);
	ck_assert_double_le(p.optimum.error, best + 1e-12);
	ck_assert_double_ge(p.worst.error, worst - 1e-12);
}
END_TEST

static void mat_mul(const double A[4][4], const double B[4][4], double C[4][4])
{
	double T[4][4];
	for (int i = 0; i < 4; i++)
		for (int j = 0; j < 4; j++) {
			T[i][j] = 0;
			for (int k = 0; k < 4; k++)
				T[i][j] += A[i][k] * B[k][j];
		}
	memcpy(C, T, sizeof(T));
}

/* examples/irb120.conf is ROS-Industrial's URDF (irb120_3_58_macro.xacro) written as DH: the
 * URDF's chain (a translation, then a turn about a fixed axis, per joint) gives the same flange
 * and joint 6 axis at random poses; and examples/ur5.conf puts the UR5's flange where its
 * published zero pose has it. */
START_TEST(published_arms_match_their_sources)
{
	static const double org[6][3] = {{0, 0, 0},    {0, 0, 0.29},  {0, 0, 0.27},
					 {0, 0, 0.07}, {0.302, 0, 0}, {0.072, 0, 0}};
	static const int axis[6] = {2, 1, 1, 0, 1, 0}; /* z y y x y x */
	struct hc_config c;

	load("irb120.conf", &c);
	rng_state = 0x120ULL;
	for (int t = 0; t < 100; t++) {
		double q[6], T[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
		double p[3], z[3 * (HC_MAX_JOINTS + 1)], o[3 * (HC_MAX_JOINTS + 1)];
		for (int k = 0; k < 6; k++)
			q[k] = urand(-M_PI, M_PI);
		for (int k = 0; k < 6; k++) {
			double A[4][4] = {{1, 0, 0, org[k][0]},
					  {0, 1, 0, org[k][1]},
					  {0, 0, 1, org[k][2]},
					  {0, 0, 0, 1}};
			const int a = axis[k], b = (a + 1) % 3, d = (a + 2) % 3;
			A[b][b] = A[d][d] = cos(q[k]);
			A[d][b] = sin(q[k]);
			A[b][d] = -sin(q[k]);
			mat_mul(T, A, T);
		}
		hc_robot_flange(&c.robot, q, p);
		hc_dh_axes(&c.robot, q, z, o);
		for (int k = 0; k < 3; k++) {
			ck_assert_double_eq_tol(p[k], T[k][3], 1e-12);
			ck_assert_double_eq_tol(z[15 + k], T[k][0],
						1e-12); /* joint 6 turns about x */
		}
		ck_assert_double_eq_tol(c.robot.joint[0].max / DEG, 165, 1e-9);
		ck_assert_double_eq_tol(c.robot.joint[2].min / DEG, -110, 1e-9);
		ck_assert_double_eq_tol(c.robot.joint[2].max / DEG, 70, 1e-9);
		ck_assert_double_eq_tol(c.robot.joint[5].max / DEG, 400, 1e-9);
	}

	load("ur5.conf", &c);
	{
		const double q[6] = {0};
		double p[3];
		hc_robot_flange(&c.robot, q, p);
		ck_assert_double_eq_tol(p[0], -(0.425 + 0.39225), 1e-12);
		ck_assert_double_eq_tol(p[1], -(0.10915 + 0.0823), 1e-12);
		ck_assert_double_eq_tol(p[2], 0.089159 - 0.09465, 1e-12);
		for (int k = 0; k < 6; k++)
			ck_assert_double_eq_tol(c.robot.joint[k].max / DEG, 360, 1e-9);
	}
}
END_TEST

/* --- hc_chain_station: the approach and departure poses --- */

/* The pose hc_chain_station gives: on the axis at s, at the height, joint 6 vertical; its
 * admissibility as the test's own check sees it. */
static void check_on_axis(const struct hc_robot *r, const struct hc_planner_cfg *cfg,
			  enum hc_axis ax, double s, const struct hc_station *st, int adm)
{
	double p[3], z[3 * (HC_MAX_JOINTS + 1)], o[3 * (HC_MAX_JOINTS + 1)], q[HC_MAX_JOINTS];
	const int n = r->n_joints;
	memcpy(q, st->q, sizeof(q));
	hc_robot_flange(r, q, p);
	ck_assert_double_eq_tol(p[ax == HC_AXIS_X ? 0 : 1], s, 1e-12);
	ck_assert_double_eq_tol(st->s, s, 1e-12);
	ck_assert_double_le_tol(fabs(p[ax == HC_AXIS_X ? 1 : 0]), 0.0, 1e-12);
	ck_assert_double_eq_tol(p[2], cfg->height, 1e-12);
	hc_dh_axes(r, q, z, o);
	ck_assert_double_le_tol(hypot(z[3 * (n - 1)], z[3 * (n - 1) + 1]), 0.0, 1e-12);
	ck_assert_double_eq_tol(error_at(r, cfg, ax, q), st->error, 1e-15);
	ck_assert_double_eq_tol(fabs(st->q_turned - st->q[n - 1]), M_PI, 1e-12);
	int inside = 1;
	for (int k = 0; k < n; k++)
		inside &= q[k] >= r->joint[k].min - 1e-9 && q[k] <= r->joint[k].max + 1e-9;
	inside &= st->q_turned >= r->joint[n - 1].min - 1e-9 &&
		  st->q_turned <= r->joint[n - 1].max + 1e-9;
	/* admissible() may wrap a joint into its limits; the station may not (no unwinding) */
	const int ok = inside && admissible(r, cfg, q, 1e-9);
	const int strict = inside && admissible(r, cfg, q, -1e-8);
	ck_assert_msg(adm == ok || adm == strict, "%s: admissible %d, the test's check %d", r->name,
		      adm, ok);
}

static double joint_move(const struct hc_robot *r, const double *a, const double *b)
{
	double d = 0;
	for (int k = 0; k < r->n_joints; k++)
		d = fmax(d, fabs(a[k] - b[k]));
	return d;
}

/* From each planned optimum (and worst point) of the arms: a back-off of 1 mm either way is on
 * the axis, on the station's branch (every joint within a few degrees, no unwinding; two
 * half steps land on the same pose) and its way back lands on the station itself; or, where
 * the branch ends within the back-off (arm6's inner hole |s| >= d3 lies 0.6 mm inside its
 * optimum), it is refused with where. 0 mm returns the station. */
START_TEST(chain_station_backs_off_along_the_branch)
{
	static const char *const cfgs[] = {"arm6.conf", "ur5.conf", "irb120.conf",
					   "scara1-dh.conf"};
	struct hc_config c;
	const enum hc_axis ax = (enum hc_axis)(_i % 2);
	struct hc_axis_plan p;
	struct hc_error err = {0};
	char why[HC_PLAN_TEXT_MAX];

	load(cfgs[_i / 2], &c);
	const struct hc_robot *r = &c.robot;
	ck_assert_int_eq(hc_plan_chain(r, &c.planner, ax, &p, &err), 0);
	ck_assert(p.reachable);
	const struct hc_station *from[2] = {&p.optimum, &p.worst};
	for (int f = 0; f < 2; f++) {
		const struct hc_station *st0 = from[f];
		struct hc_station st, half, back;
		int adm, moved = 0;
		ck_assert_int_eq(hc_chain_station(r, &c.planner, ax, st0->s, st0->q, &st, &adm, why,
						  sizeof(why)),
				 0);
		ck_assert_msg(adm, "%s: the station itself: %s", r->name, why);
		ck_assert_double_le(joint_move(r, st.q, st0->q), 1e-9);
		ck_assert_double_eq_tol(st.error, st0->error, 1e-15);
		ck_assert_double_eq_tol(st.q_turned, st0->q_turned, 1e-9);
		for (int sg = -1; sg <= 1; sg += 2) {
			const double s = st0->s + sg * 0.001;
			const int rc = hc_chain_station(r, &c.planner, ax, s, st0->q, &st, &adm,
							why, sizeof(why));
			if (rc == -EDOM) {
				ck_assert_msg(strstr(why, "ends between"), "%s", why);
				continue;
			}
			ck_assert_int_eq(rc, 0);
			moved++;
			check_on_axis(r, &c.planner, ax, s, &st, adm);
			ck_assert_msg(adm || why[0], "%s: inadmissible without a reason", r->name);
			ck_assert_msg(joint_move(r, st.q, st0->q) < 5 * DEG,
				      "%s: a 1 mm back-off moves a joint by %g deg", r->name,
				      joint_move(r, st.q, st0->q) / DEG);
			ck_assert_int_eq(hc_chain_station(r, &c.planner, ax, st0->s + sg * 0.0005,
							  st0->q, &half, &adm, why, sizeof(why)),
					 0);
			ck_assert_int_eq(hc_chain_station(r, &c.planner, ax, s, half.q, &back, &adm,
							  why, sizeof(why)),
					 0);
			ck_assert_double_le(joint_move(r, back.q, st.q), 1e-8);
			ck_assert_int_eq(hc_chain_station(r, &c.planner, ax, st0->s, st.q, &back,
							  &adm, why, sizeof(why)),
					 0);
			ck_assert_double_le(joint_move(r, back.q, st0->q), 1e-8);
		}
		ck_assert_int_ge(moved, 1);
	}
}
END_TEST

/* Out of reach: refused with where the branch ends; a limit crossed by the back-off named;
 * bad input refused. */
START_TEST(chain_station_refuses_with_a_reason)
{
	struct hc_config c;
	struct hc_axis_plan p;
	struct hc_station st;
	struct hc_error err = {0};
	char why[HC_PLAN_TEXT_MAX];
	int adm = 1;

	load("arm6.conf", &c);
	ck_assert_int_eq(hc_plan_chain(&c.robot, &c.planner, HC_AXIS_X, &p, &err), 0);
	ck_assert_int_eq(hc_chain_station(&c.robot, &c.planner, HC_AXIS_X, 5.0, p.optimum.q, &st,
					  &adm, why, sizeof(why)),
			 -EDOM);
	ck_assert_int_eq(adm, 0);
	ck_assert_msg(strstr(why, "out of reach") && strstr(why, "ends between"), "%s", why);
	/* arm6's optimum sits on the waist margin, 0.57 mm outside the inner hole: 0.3 mm inward
	 * fails that margin */
	int failed = 0;
	for (int sg = -1; sg <= 1; sg += 2) {
		ck_assert_int_eq(hc_chain_station(&c.robot, &c.planner, HC_AXIS_X,
						  p.optimum.s + sg * 0.0003, p.optimum.q, &st, &adm,
						  why, sizeof(why)),
				 0);
		if (!adm) {
			failed++;
			ck_assert_msg(strstr(why, "waist"), "%s", why);
		}
	}
	ck_assert_int_eq(failed, 1);

	/* with its head level with the flange the IRB 120's y optimum sits on joint 2's upper
	 * limit: one side crosses it (with the file's 80 mm head the waist margin decides) */
	load("irb120.conf", &c);
	c.robot.tool[2] = 0.0;
	ck_assert_int_eq(hc_plan_chain(&c.robot, &c.planner, HC_AXIS_Y, &p, &err), 0);
	failed = 0;
	for (int sg = -1; sg <= 1; sg += 2) {
		ck_assert_int_eq(hc_chain_station(&c.robot, &c.planner, HC_AXIS_Y,
						  p.optimum.s + sg * 0.002, p.optimum.q, &st, &adm,
						  why, sizeof(why)),
				 0);
		if (!adm) {
			failed++;
			ck_assert_msg(strstr(why, "joint 2"), "%s", why);
		}
	}
	ck_assert_int_eq(failed, 1);

	ck_assert_int_eq(hc_chain_station(&c.robot, &c.planner, (enum hc_axis)3, 0.1, p.optimum.q,
					  &st, &adm, why, sizeof(why)),
			 -EINVAL);
	ck_assert_int_eq(hc_chain_station(&c.robot, &c.planner, HC_AXIS_X, NAN, p.optimum.q, &st,
					  &adm, why, sizeof(why)),
			 -EINVAL);
}
END_TEST

START_TEST(unreachable_axis_has_a_reason)
{
	struct hc_config c;
	struct hc_axis_plan p;
	struct hc_error err = {0};

	/* the measuring plane above the arm's reach */
	load("arm6.conf", &c);
	c.planner.height = 2.5;
	ck_assert_int_eq(hc_plan_chain(&c.robot, &c.planner, HC_AXIS_X, &p, &err), 0);
	ck_assert_int_eq(p.reachable, 0);
	ck_assert_ptr_nonnull(strstr(p.reason, "reach"));

	/* the SCARA as DH with a shoulder range that never lets the arm reach the x axis */
	load("scara1-dh.conf", &c);
	c.robot.joint[1].min = 100 * DEG;
	c.robot.joint[1].max = 150 * DEG;
	c.robot.joint[2].min = -30 * DEG;
	c.robot.joint[2].max = 30 * DEG;
	ck_assert_int_eq(hc_plan_chain(&c.robot, &c.planner, HC_AXIS_X, &p, &err), 0);
	ck_assert_int_eq(p.reachable, 0);
	ck_assert_msg(strstr(p.reason, "joint 2") || strstr(p.reason, "joint limits"), "%s",
		      p.reason);

	/* the elbow limited to the stretched neighbourhood: the singularity margin excludes it */
	load("scara1-dh.conf", &c);
	c.robot.joint[2].min = -3 * DEG;
	c.robot.joint[2].max = 3 * DEG;
	ck_assert_int_eq(hc_plan_chain(&c.robot, &c.planner, HC_AXIS_X, &p, &err), 0);
	ck_assert_int_eq(p.reachable, 0);
	ck_assert_msg(strstr(p.reason, "singularity margin"), "%s", p.reason);

	/* an end link that cannot turn 180 degrees */
	load("scara1-dh.conf", &c);
	c.robot.joint[3].min = -60 * DEG;
	c.robot.joint[3].max = 60 * DEG;
	ck_assert_int_eq(hc_plan_chain(&c.robot, &c.planner, HC_AXIS_X, &p, &err), 0);
	ck_assert_int_eq(p.reachable, 0);
	ck_assert_msg(strstr(p.reason, "180-degree turn"), "%s", p.reason);
}
END_TEST

START_TEST(plan_axis_dispatches_on_kind)
{
	struct hc_config sc, dc;
	struct hc_axis_plan a, b;
	struct hc_error err = {0};

	load("scara1.conf", &sc);
	load("scara1-dh.conf", &dc);
	ck_assert_int_eq(hc_plan_axis(&sc.robot, &sc.planner, HC_AXIS_X, &a, &err), 0);
	ck_assert_int_eq(hc_plan_scara(&sc.robot, &sc.planner, HC_AXIS_X, &b, &err), 0);
	ck_assert_int_eq(a.has_analytic, 1);
	ck_assert_mem_eq(&a.optimum, &b.optimum, sizeof(a.optimum));
	ck_assert_int_eq(hc_plan_axis(&dc.robot, &dc.planner, HC_AXIS_Y, &a, &err), 0);
	ck_assert_int_eq(hc_plan_chain(&dc.robot, &dc.planner, HC_AXIS_Y, &b, &err), 0);
	ck_assert_int_eq(a.has_analytic, 0);
	ck_assert_mem_eq(&a.optimum, &b.optimum, sizeof(a.optimum));
	ck_assert_int_eq(hc_plan_axis(&dc.robot, &dc.planner, (enum hc_axis)7, &a, &err), -EINVAL);
}
END_TEST

/* The multistart is seeded: the same seed gives the same plan, bit for bit. */
START_TEST(plan_is_deterministic)
{
	struct hc_config c;
	struct hc_axis_plan a, b;
	struct hc_error err = {0};

	load("arm6.conf", &c);
	c.planner.starts = 12;
	ck_assert_int_eq(hc_plan_chain(&c.robot, &c.planner, HC_AXIS_Y, &a, &err), 0);
	ck_assert_int_eq(hc_plan_chain(&c.robot, &c.planner, HC_AXIS_Y, &b, &err), 0);
	ck_assert_mem_eq(&a, &b, sizeof(a));
}
END_TEST

START_TEST(bad_chains_are_refused)
{
	struct hc_config c;
	struct hc_axis_plan p;
	struct hc_error err = {0};

	load("scara1-dh.conf", &c);
	c.robot.joint[3].type = HC_JOINT_PRISMATIC;
	ck_assert_int_eq(hc_plan_chain(&c.robot, &c.planner, HC_AXIS_X, &p, &err), -EINVAL);
	ck_assert_ptr_nonnull(strstr(err.msg, "revolute"));
}
END_TEST

static Suite *plan_chain_suite(void)
{
	Suite *s = suite_create("plan_chain");
	TCase *tc = tcase_create("core");

	tcase_set_timeout(
	    tc, 600); /* a guard against hangs: the suite takes seconds, minutes under ASan */
	tcase_add_test(tc, worked_example_matches_exact_planner);
	tcase_add_test(tc, random_scaras_match_exact_planner);
	tcase_add_test(tc, no_margin_gives_singular_stretched_pose);
	tcase_add_loop_test(tc, arm6_plan_beats_dense_sampling, 0,
			    18); /* 2 axes x 3 metrics x 3 heads */
	tcase_add_loop_test(tc, six_axis_arms_list_every_equivalent, 0, 6); /* 3 arms x 2 axes */
	tcase_add_test(tc, published_arms_match_their_sources);
	tcase_add_test(tc, no_margin_six_axis_singular_continuum);
	tcase_add_loop_test(tc, chain_station_backs_off_along_the_branch, 0, 8);
	tcase_add_test(tc, chain_station_refuses_with_a_reason);
	tcase_add_test(tc, unreachable_axis_has_a_reason);
	tcase_add_test(tc, plan_axis_dispatches_on_kind);
	tcase_add_test(tc, plan_is_deterministic);
	tcase_add_test(tc, bad_chains_are_refused);
	suite_add_tcase(s, tc);
	return s;
}

int main(void)
{
	return harness_run_suite(plan_chain_suite());
}
