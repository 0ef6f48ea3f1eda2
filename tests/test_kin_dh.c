/* DH chain kinematics: FK, the analytic Jacobian against central differences of the FK, the
 * SCARA written as DH against the SCARA kinematics, and no heap allocation in steady state. */
#include <check.h>
#include "harness_suite.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <headcal/hc_kin.h>
#include <headcal/hc_robot.h>

#define DEG (M_PI / 180.0)

/* Allocation counter: this executable's malloc family shadows glibc's (symbol interposition),
 * so any allocation the kinematics made, in C or through C++ operator new, is counted. */
#if !defined(__SANITIZE_ADDRESS__)
#define COUNT_MALLOC 1
extern void *__libc_malloc(size_t n);
extern void *__libc_calloc(size_t n, size_t m);
extern void *__libc_realloc(void *p, size_t n);
extern void *__libc_memalign(size_t a, size_t n);
static volatile long n_alloc;
static volatile int counting;

void *malloc(size_t n)
{
	if (counting)
		n_alloc++;
	return __libc_malloc(n);
}

void *calloc(size_t n, size_t m)
{
	if (counting)
		n_alloc++;
	return __libc_calloc(n, m);
}

void *realloc(void *p, size_t n)
{
	if (counting)
		n_alloc++;
	return __libc_realloc(p, n);
}

void *memalign(size_t a, size_t n)
{
	if (counting)
		n_alloc++;
	return __libc_memalign(a, n);
}

void *aligned_alloc(size_t a, size_t n)
{
	if (counting)
		n_alloc++;
	return __libc_memalign(a, n);
}

int posix_memalign(void **p, size_t a, size_t n)
{
	if (counting)
		n_alloc++;
	*p = __libc_memalign(a, n);
	return *p ? 0 : 12;
}
#endif

static unsigned long long rng_state;

static double urand(double lo, double hi)
{
	/* xorshift64*: deterministic across libcs */
	rng_state ^= rng_state >> 12;
	rng_state ^= rng_state << 25;
	rng_state ^= rng_state >> 27;
	return lo + (hi - lo) * (double)((rng_state * 2685821657736338717ULL) >> 11) * 0x1.0p-53;
}

/* A random chain of n joints, each revolute or prismatic, random DH parameters and tool. */
static void random_chain(struct hc_robot *r, int n)
{
	memset(r, 0, sizeof(*r));
	r->kind = HC_KIN_DH;
	r->n_joints = n;
	for (int i = 0; i < n; i++) {
		struct hc_joint *j = &r->joint[i];
		j->type = urand(0, 1) < 0.3 ? HC_JOINT_PRISMATIC : HC_JOINT_REVOLUTE;
		j->a = urand(-0.5, 0.5);
		j->alpha = urand(-M_PI, M_PI);
		j->d = urand(-0.4, 0.4);
		j->theta = urand(-M_PI, M_PI);
		j->min = -INFINITY;
		j->max = INFINITY;
		j->error = 1e-4;
	}
	for (int k = 0; k < 3; k++)
		r->tool[k] = urand(-0.1, 0.1);
}

static void random_q(const struct hc_robot *r, double *q)
{
	for (int i = 0; i < r->n_joints; i++)
		q[i] =
		    r->joint[i].type == HC_JOINT_REVOLUTE ? urand(-M_PI, M_PI) : urand(-0.3, 0.3);
}

/* The point p_end of the last frame, through hc_dh_fk. */
static void fk_point(const struct hc_robot *r, const double *q, const double p_end[3], double p[3])
{
	double T[16];
	hc_dh_fk(r, q, T);
	for (int k = 0; k < 3; k++)
		p[k] = T[12 + k] + T[k] * p_end[0] + T[4 + k] * p_end[1] + T[8 + k] * p_end[2];
}

/* The head point (the configured tool in the last frame), through hc_dh_fk. */
static void head_point(const struct hc_robot *r, const double *q, double p[3])
{
	fk_point(r, q, r->tool, p);
}

/* J (3 x n) against central differences of pos(q), step 1e-6, within 1e-8. */
static void assert_central_differences(const struct hc_robot *r, const double *q,
				       void (*pos)(const struct hc_robot *, const double *,
						   double[3]),
				       const double *J, int trial)
{
	const double h = 1e-6;

	for (int j = 0; j < r->n_joints; j++) {
		double qp[HC_MAX_JOINTS], qm[HC_MAX_JOINTS], pp[3], pm[3];
		memcpy(qp, q, sizeof(qp));
		memcpy(qm, q, sizeof(qm));
		qp[j] += h;
		qm[j] -= h;
		pos(r, qp, pp);
		pos(r, qm, pm);
		for (int k = 0; k < 3; k++) {
			const double fd = (pp[k] - pm[k]) / (2 * h);
			ck_assert_msg(fabs(fd - J[3 * j + k]) < 1e-8,
				      "trial %d n %d joint %d (%s) row %d: J %.12g fd %.12g", trial,
				      r->n_joints, j,
				      r->joint[j].type == HC_JOINT_REVOLUTE ? "rev" : "prism", k,
				      J[3 * j + k], fd);
		}
	}
}

START_TEST(jacobian_matches_central_differences)
{
	rng_state = 0x9e3779b97f4a7c15ULL;
	for (int trial = 0; trial < 300; trial++) {
		struct hc_robot r;
		double q[HC_MAX_JOINTS], J[3 * HC_MAX_JOINTS];
		const int n = 4 + trial % 3;

		random_chain(&r, n);
		random_q(&r, q);
		hc_dh_jacobian(&r, q, r.tool, J);
		assert_central_differences(&r, q, head_point, J, trial);
	}
}
END_TEST

START_TEST(fk_frame_is_orthonormal_and_axes_agree)
{
	rng_state = 12345;
	for (int trial = 0; trial < 100; trial++) {
		struct hc_robot r;
		double q[HC_MAX_JOINTS], T[16], z[3 * (HC_MAX_JOINTS + 1)],
		    o[3 * (HC_MAX_JOINTS + 1)];
		const int n = 4 + trial % 3;

		random_chain(&r, n);
		random_q(&r, q);
		hc_dh_fk(&r, q, T);
		hc_dh_axes(&r, q, z, o);
		for (int a = 0; a < 3; a++)
			for (int b = 0; b < 3; b++) {
				double dot = 0;
				for (int k = 0; k < 3; k++)
					dot += T[4 * a + k] * T[4 * b + k];
				ck_assert_double_eq_tol(dot, a == b ? 1.0 : 0.0, 1e-12);
			}
		ck_assert_double_eq(T[15], 1.0);
		for (int k = 0; k < 3; k++) {
			ck_assert_double_eq_tol(o[3 * n + k], T[12 + k], 1e-14);
			ck_assert_double_eq_tol(z[3 * n + k], T[8 + k], 1e-14);
		}
		ck_assert_double_eq(z[2], 1.0);
	}
}
END_TEST

/* A planar 3R arm about z (alpha = 0): the closed form of the plane chain. */
START_TEST(planar_chain_closed_form)
{
	struct hc_robot r;
	const double l[3] = {0.4, 0.3, 0.15};
	double q[3] = {0.3, -1.1, 2.0}, T[16];

	memset(&r, 0, sizeof(r));
	r.kind = HC_KIN_DH;
	r.n_joints = 3;
	for (int i = 0; i < 3; i++)
		r.joint[i].a = l[i];
	r.joint[0].d = 0.25;
	hc_dh_fk(&r, q, T);
	ck_assert_double_eq_tol(
	    T[12], l[0] * cos(q[0]) + l[1] * cos(q[0] + q[1]) + l[2] * cos(q[0] + q[1] + q[2]),
	    1e-15);
	ck_assert_double_eq_tol(
	    T[13], l[0] * sin(q[0]) + l[1] * sin(q[0] + q[1]) + l[2] * sin(q[0] + q[1] + q[2]),
	    1e-15);
	ck_assert_double_eq_tol(T[14], 0.25, 1e-15);
	ck_assert_double_eq_tol(T[0], cos(q[0] + q[1] + q[2]), 1e-15);
}
END_TEST

static void scara(struct hc_robot *r, double l2, double l3)
{
	memset(r, 0, sizeof(*r));
	r->kind = HC_KIN_SCARA;
	r->l2 = l2;
	r->l3 = l3;
	r->n_joints = 4;
	for (int i = 0; i < 4; i++) {
		r->joint[i].type = i == HC_Q1 ? HC_JOINT_PRISMATIC : HC_JOINT_REVOLUTE;
		r->joint[i].min = -INFINITY;
		r->joint[i].max = INFINITY;
		r->joint[i].error = 0.01 * DEG;
	}
}

START_TEST(scara_as_dh_matches_scara)
{
	rng_state = 777;
	for (int trial = 0; trial < 200; trial++) {
		struct hc_robot s, d;
		double q[4], xy[2], head[3], p[3], pf_s[3], pf_d[3], Js[12], Jd[12], Jf_s[12],
		    Jf_d[12];

		scara(&s, urand(0.05, 1.0), urand(0.05, 1.0));
		for (int k = 0; k < 3; k++)
			s.tool[k] = urand(-0.1, 0.1);
		hc_scara_as_dh(&s, &d);
		ck_assert_int_eq(d.kind, HC_KIN_DH);
		q[0] = urand(-0.3, 0.3);
		for (int i = 1; i < 4; i++)
			q[i] = urand(-M_PI, M_PI);
		hc_scara_axis(&s, q, xy);
		hc_scara_head(&s, q, head);
		fk_point(&d, q, d.tool, p);
		for (int k = 0; k < 3; k++)
			ck_assert_double_eq_tol(p[k], head[k], 1e-14);
		hc_robot_flange(&s, q, pf_s);
		hc_robot_flange(&d, q, pf_d);
		ck_assert_double_eq_tol(pf_d[0], xy[0], 1e-14);
		ck_assert_double_eq_tol(pf_d[1], xy[1], 1e-14);
		ck_assert_double_eq_tol(pf_d[2], q[0], 1e-14);
		for (int k = 0; k < 3; k++)
			ck_assert_double_eq_tol(pf_s[k], pf_d[k], 1e-14);
		hc_scara_jacobian(&s, q, s.tool, Js);
		hc_dh_jacobian(&d, q, d.tool, Jd);
		hc_robot_jacobian(&s, q, Jf_s);
		hc_robot_jacobian(&d, q, Jf_d);
		for (int k = 0; k < 12; k++) {
			ck_assert_double_eq_tol(Js[k], Jd[k], 1e-14);
			ck_assert_double_eq_tol(Jf_s[k], Jf_d[k], 1e-14);
		}
		/* the end link's own column vanishes at the flange */
		for (int k = 0; k < 3; k++)
			ck_assert_double_eq_tol(Jf_d[9 + k], 0.0, 1e-15);
	}
}
END_TEST

/* With a_n != 0 the flange is still the point of the last joint's axis at the chain's end. */
START_TEST(flange_lies_on_last_axis)
{
	rng_state = 4242;
	for (int trial = 0; trial < 100; trial++) {
		struct hc_robot r;
		double q[HC_MAX_JOINTS], p[3], z[3 * (HC_MAX_JOINTS + 1)],
		    o[3 * (HC_MAX_JOINTS + 1)];
		double J[3 * HC_MAX_JOINTS];
		const int n = 4 + trial % 3;

		random_chain(&r, n);
		r.joint[n - 1].type = HC_JOINT_REVOLUTE;
		random_q(&r, q);
		hc_robot_flange(&r, q, p);
		hc_dh_axes(&r, q, z, o);
		const double *zn = z + 3 * (n - 1), *on = o + 3 * (n - 1);
		const double v[3] = {p[0] - on[0], p[1] - on[1], p[2] - on[2]};
		const double c[3] = {zn[1] * v[2] - zn[2] * v[1], zn[2] * v[0] - zn[0] * v[2],
				     zn[0] * v[1] - zn[1] * v[0]};
		ck_assert_double_le_tol(sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]), 0.0, 1e-14);
		hc_robot_jacobian(&r, q, J);
		for (int k = 0; k < 3; k++)
			ck_assert_double_eq_tol(J[3 * (n - 1) + k], 0.0, 1e-14);
	}
}
END_TEST

/* The measuring point (docs/method.md, "Which point the planner judges"): on the last joint's
 * axis, level with the head (the head's foot on that axis, any twist alpha_n), the end link's
 * turn moving it not at all, its Jacobian the central differences of its position; the SCARA's
 * and the SCARA-as-DH's agree, and for a SCARA its x and y columns are the flange's. */
START_TEST(axis_point_is_the_heads_foot_on_the_last_axis)
{
	rng_state = 0x5eedULL;
	for (int trial = 0; trial < 200; trial++) {
		struct hc_robot r;
		double q[HC_MAX_JOINTS], p[3], head[3], f[3], J[3 * HC_MAX_JOINTS];
		double z[3 * (HC_MAX_JOINTS + 1)], o[3 * (HC_MAX_JOINTS + 1)];
		const int n = 4 + trial % 3;

		random_chain(&r, n);
		r.joint[n - 1].type = HC_JOINT_REVOLUTE;
		random_q(&r, q);
		hc_robot_axis_point(&r, q, p);
		hc_robot_flange(&r, q, f);
		fk_point(&r, q, r.tool, head);
		hc_dh_axes(&r, q, z, o);
		const double *zn = z + 3 * (n - 1);
		/* p = f + h zn, and head - p is perpendicular to the axis */
		const double hh = hc_robot_head_height(&r);
		double along = 0;
		for (int k = 0; k < 3; k++) {
			ck_assert_double_eq_tol(p[k], f[k] + hh * zn[k], 1e-14);
			along += (head[k] - p[k]) * zn[k];
		}
		ck_assert_double_le_tol(fabs(along), 0.0, 1e-14);
		/* turning the end link leaves it where it is */
		double qt[HC_MAX_JOINTS], pt[3];
		memcpy(qt, q, sizeof(qt));
		qt[n - 1] += 2.0;
		hc_robot_axis_point(&r, qt, pt);
		for (int k = 0; k < 3; k++)
			ck_assert_double_eq_tol(pt[k], p[k], 1e-14);
		hc_robot_axis_point_jacobian(&r, q, J);
		assert_central_differences(&r, q, hc_robot_axis_point, J, trial);
	}
	for (int trial = 0; trial < 50; trial++) {
		struct hc_robot s, d;
		double q[4], ps[3], pd[3], Js[12], Jd[12], Jf[12];
		memset(&s, 0, sizeof(s));
		s.kind = HC_KIN_SCARA;
		s.n_joints = 4;
		s.l2 = urand(0.1, 0.5);
		s.l3 = urand(0.1, 0.5);
		for (int k = 0; k < 3; k++)
			s.tool[k] = urand(-0.1, 0.1);
		hc_scara_as_dh(&s, &d);
		q[0] = urand(-0.3, 0.3);
		for (int i = 1; i < 4; i++)
			q[i] = urand(-M_PI, M_PI);
		hc_robot_axis_point(&s, q, ps);
		hc_robot_axis_point(&d, q, pd);
		hc_robot_axis_point_jacobian(&s, q, Js);
		hc_robot_axis_point_jacobian(&d, q, Jd);
		hc_robot_jacobian(&s, q, Jf);
		for (int k = 0; k < 3; k++)
			ck_assert_double_eq_tol(ps[k], pd[k], 1e-14);
		for (int k = 0; k < 12; k++) {
			ck_assert_double_eq_tol(Js[k], Jd[k], 1e-14);
			if (k % 3 != 2)
				ck_assert_double_eq_tol(Js[k], Jf[k], 1e-15);
		}
	}
}
END_TEST

#ifdef COUNT_MALLOC
START_TEST(no_allocation_in_steady_state)
{
	struct hc_robot r;
	double q[HC_MAX_JOINTS], T[16], J[3 * HC_MAX_JOINTS], p[3], a[3] = {1, 0, 0};
	double z[3 * (HC_MAX_JOINTS + 1)], o[3 * (HC_MAX_JOINTS + 1)], e = 0;
	void *probe;

	rng_state = 99;
	random_chain(&r, 6);
	random_q(&r, q);
	/* the counter works: a malloc while counting is seen */
	counting = 1;
	probe = malloc(16);
	counting = 0;
	ck_assert_int_eq(n_alloc, 1);
	free(probe);
	n_alloc = 0;

	counting = 1;
	for (int i = 0; i < 1000; i++) {
		q[i % 6] += 1e-3;
		hc_dh_fk(&r, q, T);
		hc_dh_jacobian(&r, q, r.tool, J);
		hc_dh_axes(&r, q, z, o);
		hc_robot_flange(&r, q, p);
		hc_robot_jacobian(&r, q, J);
		e += hc_axis_error(&r, J, a, HC_METRIC_RMS);
		hc_robot_axis_point(&r, q, p);
		hc_robot_axis_point_jacobian(&r, q, J);
		e += hc_axis_error(&r, J, a, HC_METRIC_RMS);
	}
	counting = 0;
	ck_assert_int_eq(n_alloc, 0);
	ck_assert(isfinite(e));
}
END_TEST
#endif

static Suite *kin_dh_suite(void)
{
	Suite *s = suite_create("kin_dh");
	TCase *tc = tcase_create("core");

	tcase_add_test(tc, jacobian_matches_central_differences);
	tcase_add_test(tc, fk_frame_is_orthonormal_and_axes_agree);
	tcase_add_test(tc, planar_chain_closed_form);
	tcase_add_test(tc, scara_as_dh_matches_scara);
	tcase_add_test(tc, flange_lies_on_last_axis);
	tcase_add_test(tc, axis_point_is_the_heads_foot_on_the_last_axis);
#ifdef COUNT_MALLOC
	tcase_add_test(tc, no_allocation_in_steady_state);
#endif
	suite_add_tcase(s, tc);
	return s;
}

int main(void)
{
	return harness_run_suite(kin_dh_suite());
}
