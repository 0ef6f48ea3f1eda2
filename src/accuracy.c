/* The Monte Carlo engine of `headcal accuracy`. The simulated truth runs through the robot's
 * kinematics; the readings go through the daemon's own evaluation (hc_eval_run), so that what
 * is predicted is what the daemon will compute from the same readings. */
#include <headcal/hc_accuracy.h>
#include <headcal/hc_eval.h>
#include <headcal/hc_kin.h>
#include "hc_eval_input.h"
#include "hc_rng.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180.0)

/* --- Random numbers: the core's xoshiro256** (src/hc_rng.h), and Gaussians by Marsaglia's
 * polar method. Every (seed, stream, trial) has its own generator, so a trial's numbers do not
 * depend on the order of the work or on the other rows. --- */

struct rng {
	struct hc_rng g;
	int have_spare;
	double spare;
};

static void rng_seed(struct rng *g, uint64_t seed, uint64_t stream, uint64_t trial)
{
	hc_rng_seed_trial(&g->g, seed, stream, trial);
	g->have_spare = 0;
	g->spare = 0;
}

/* Uniform in [0, 1). */
static double rng_uniform(struct rng *g)
{
	return hc_rng_uniform(&g->g);
}

static double rng_gauss(struct rng *g)
{
	double u, v, s, f;

	if (g->have_spare) {
		g->have_spare = 0;
		return g->spare;
	}
	do {
		u = 2.0 * rng_uniform(g) - 1.0;
		v = 2.0 * rng_uniform(g) - 1.0;
		s = u * u + v * v;
	} while (s >= 1.0 || s == 0.0);
	f = sqrt(-2.0 * log(s) / s);
	g->spare = v * f;
	g->have_spare = 1;
	return u * f;
}

/* --- The measurement model --- */

enum { STREAM_ROBOT = 0, STREAM_ROWS = 1, STREAM_FOUR_POINT = 1 + HC_ACC_N_ROTATION_ROWS };

const char *hc_acc_station_name(enum hc_acc_station s)
{
	static const char *const names[] = {"optimum", "worst", "middle"};
	return s >= 0 && s < HC_ACC_N_STATIONS ? names[s] : "?";
}

const char *hc_acc_mode_name(enum hc_acc_mode m)
{
	static const char *const names[] = {"hold", "reapproach"};
	return m >= 0 && m < HC_ACC_N_MODES ? names[m] : "?";
}

static double encoder_lsb(const struct hc_accuracy_cfg *m)
{
	return m->encoder_bits > 0 ? 2 * M_PI / ldexp(1.0, m->encoder_bits) : 0.0;
}

/* --- The robot, either kind. A SCARA models q2, q3, q4 (q1, the z slide, carries no error);
 * a DH chain every joint. Joint vectors are HC_MAX_JOINTS long. --- */

#define NJ HC_MAX_JOINTS

static int is_chain(const struct hc_robot *r)
{
	return r->kind == HC_KIN_DH;
}

/* Does the model give joint j errors (per-move, offsets, quantisation)? */
static int modelled(const struct hc_robot *r, int j)
{
	return is_chain(r) ? j < r->n_joints : j >= HC_Q2 && j <= HC_Q4;
}

/* 1 sigma of joint j's per-move error. */
static double joint_sigma(const struct hc_robot *r, const struct hc_accuracy_cfg *m, int j)
{
	if (!is_chain(r))
		return j >= HC_Q2 && j <= HC_Q4 ? m->move_sigma[j - HC_Q2] : 0.0;
	if (j >= r->n_joints)
		return 0.0;
	if (m->move_chain_set && r->joint[j].type == HC_JOINT_REVOLUTE)
		return m->move_chain;
	return r->joint[j].error;
}

/* The end link's joint (the one that turns). */
static int last_joint(const struct hc_robot *r)
{
	return is_chain(r) ? r->n_joints - 1 : HC_Q4;
}

/* The end-link angle as the daemon reads it from the encoders (SCARA q2 + q3 + q4; a chain,
 * the last frame's x axis against base x), and the sign of the end link's axis (+1 up, -1
 * down: the evaluation then solves for (tx, -ty)): the daemon's own (src/hc_eval_input.h). */
static double end_angle(const struct hc_robot *r, const double *q)
{
	return hc_eval_end_angle(r, q);
}

static int handedness(const struct hc_robot *r, const double *q)
{
	return hc_eval_end_handedness(r, q);
}

/* Head point in the base frame. */
static void head_of(const struct hc_robot *r, const double *q, double p[3])
{
	double T[16];
	const double *t = r->tool;
	int i;

	if (!is_chain(r)) {
		hc_scara_head(r, q, p);
		return;
	}
	hc_dh_fk(r, q, T);
	for (i = 0; i < 3; i++)
		p[i] = T[12 + i] + T[i] * t[0] + T[4 + i] * t[1] + T[8 + i] * t[2];
}

/* End-link axis point (the flange) in the base frame: x, y (and z for a chain). */
static void axis_of(const struct hc_robot *r, const double *q, double p[3])
{
	if (!is_chain(r)) {
		hc_scara_axis(r, q, p);
		p[2] = q[HC_Q1];
		return;
	}
	hc_robot_flange(r, q, p);
}

/* A fresh per-move error on every modelled joint. */
static void draw_move(struct rng *g, const struct hc_robot *r, const struct hc_accuracy_cfg *m,
		      double e[NJ])
{
	int j;

	for (j = 0; j < NJ; j++)
		e[j] = modelled(r, j) ? joint_sigma(r, m, j) * rng_gauss(g) : 0.0;
}

/* The link is at the commanded pose plus what the encoders do not see (the per-move error
 * and the constant offset); the encoders read the rest, quantised (revolute joints). */
static void true_and_encoder(struct rng *g, const struct hc_robot *r,
			     const struct hc_accuracy_cfg *m, const double qc[NJ],
			     const double e[NJ], const double off[NJ], double qt[NJ], double qe[NJ])
{
	const double lsb = encoder_lsb(m);
	int j;

	for (j = 0; j < NJ; j++) {
		qt[j] = qc[j] + e[j] + off[j];
		qe[j] = qt[j] - e[j] - off[j];
		if (modelled(r, j) && r->joint[j].type == HC_JOINT_REVOLUTE && lsb > 0)
			qe[j] += lsb * (rng_uniform(g) - 0.5);
	}
}

static double sensor_read(struct rng *g, const struct hc_accuracy_cfg *m, double x)
{
	double v = x + m->sensor_noise * rng_gauss(g);

	if (m->sensor_resolution > 0)
		v = m->sensor_resolution * nearbyint(v / m->sensor_resolution);
	return v;
}

/* The commanded pose of the second reading: the end link turned by half a turn, either way,
 * inside its limits (a SCARA's q4 is wrapped as the daemon does). 0 or -EDOM. */
static int turned(const struct hc_robot *r, const double *q, double *q2)
{
	const int n = last_joint(r);
	const struct hc_joint *j4 = &r->joint[n];

	memcpy(q2, q, NJ * sizeof(double));
	if (is_chain(r)) {
		/* no wrapping: the target is sent as it is (hc_robot_check_target) */
		if (q[n] + M_PI <= j4->max + 1e-9)
			q2[n] = q[n] + M_PI;
		else if (q[n] - M_PI >= j4->min - 1e-9)
			q2[n] = q[n] - M_PI;
		else
			return -EDOM;
		return 0;
	}
	if (hc_joint_admissible(j4, q[HC_Q4] + M_PI, 1e-9)) {
		q2[HC_Q4] = q[HC_Q4] + M_PI;
		return 0;
	}
	if (hc_joint_admissible(j4, q[HC_Q4] - M_PI, 1e-9)) {
		q2[HC_Q4] = q[HC_Q4] - M_PI;
		return 0;
	}
	return -EDOM;
}

/* The pair of readings as the daemon gets it: the sensor value as a coordinate along +a, and
 * the end-link angle and nominal axis coordinate from the encoders. */
static void reading(struct rng *g, const struct hc_robot *r, const struct hc_accuracy_cfg *m, int a,
		    const double qc[NJ], const double e[NJ], const double off[NJ],
		    double sensor_zero, struct hc_eval_pair *p, int i)
{
	double qt[NJ], qe[NJ], head[3], xy[3];

	true_and_encoder(g, r, m, qc, e, off, qt, qe);
	head_of(r, qt, head);
	p->u[i] = hc_eval_axis_coord(sensor_read(g, m, head[a] - sensor_zero), 1, 1.0);
	p->theta[i] = end_angle(r, qe);
	axis_of(r, qe, xy);
	p->axis[i] = xy[a];
}

/* One rotation measurement on axis a at commanded pose qc. */
static void measure_axis(struct rng *g, const struct hc_robot *r, const struct hc_accuracy_cfg *m,
			 enum hc_acc_mode mode, int a, const double qc[NJ], unsigned held,
			 const double off[NJ], struct hc_eval_pair *p, double *axis_nominal,
			 double *sensor_zero)
{
	double qc2[NJ], e1[NJ], e2[NJ], xy[3];
	const int n = last_joint(r);
	int j;

	axis_of(r, qc, xy);
	*axis_nominal = xy[a];
	/* The sensor's zero is somewhere within one step of the nominal head position: that
	 * dithers the rounding as a real mounting does. */
	*sensor_zero = xy[a] + m->sensor_resolution * rng_uniform(g);

	draw_move(g, r, m, e1);
	reading(g, r, m, a, qc, e1, off, *sensor_zero, p, 0);
	turned(r, qc, qc2); /* checked when the stations were made */
	if (mode == HC_ACC_HOLD) {
		/* only the end link moved: the arm's error stays, the end link's is new */
		memcpy(e2, e1, sizeof(e2));
		e2[n] = joint_sigma(r, m, n) * rng_gauss(g);
	} else {
		/* every joint the approach moves has a new error; one it does not (held, the
		 * daemon's held_mask) keeps its own, as the simulated cell keeps it */
		draw_move(g, r, m, e2);
		for (j = 0; j < NJ; j++)
			if ((held >> j) & 1u)
				e2[j] = e1[j];
	}
	reading(g, r, m, a, qc2, e2, off, *sensor_zero, p, 1);
}

/* The joints the cycle's approach does not move at a chain's station on axis a (the daemon's
 * held_mask, src/hc_eval_input.h): the approach pose as headcald finds it, the station's branch
 * continued along the axis by the [cycle] approach_mm default (10 mm) towards the base, or away
 * from it when that cannot be reached; which joints stay put does not depend on the distance
 * or the side (arm6: the wrist roll, either way). 0 for a SCARA (the daemon's rule), or when
 * neither side is reachable. */
#define ACC_APPROACH_M 0.010

static unsigned approach_held(const struct hc_robot *r, const struct hc_station *st, int a)
{
	struct hc_planner_cfg pc;
	struct hc_station ap;
	double fl[3], sgn = st->s < 0 ? -1 : 1;
	int k, adm = 0;

	if (!is_chain(r))
		return 0;
	memset(&pc, 0, sizeof(pc));
	hc_robot_flange(r, st->q, fl);
	pc.height = fl[2];
	for (k = 0; k < 2; k++) {
		double s_app = st->s - (k ? -1 : 1) * sgn * ACC_APPROACH_M;
		if (hc_chain_station(r, &pc, (enum hc_axis)a, s_app, st->q, &ap, &adm, NULL, 0) ==
		    0) {
			/* the end link keeps the station's angle while approaching */
			ap.q[r->n_joints - 1] = st->q[r->n_joints - 1];
			return hc_eval_held_mask(r, st->q, ap.q);
		}
	}
	return 0;
}

/* --- Stations --- */

static int set_end_link_angle(const struct hc_robot *r, double angle, struct hc_station *st,
			      const char *what, struct hc_error *err)
{
	const struct hc_joint *j4 = &r->joint[HC_Q4];
	double q4 = hc_joint_wrap(j4, angle - st->q[HC_Q2] - st->q[HC_Q3]);
	double q2[NJ];

	if (!hc_joint_admissible(j4, q4, 1e-9))
		return hc_error_set(err, -EDOM,
				    "%s: q4 = %.3f deg for end-link angle %.3f deg is outside the "
				    "q4 limits",
				    what, q4 / DEG, angle / DEG);
	st->q[HC_Q4] = q4;
	if (turned(r, st->q, q2) < 0)
		return hc_error_set(err, -EDOM,
				    "%s: the q4 limits do not allow the half turn from %.3f deg",
				    what, q4 / DEG);
	return 0;
}

/* A chain: the end link's joint set so that the end-link angle (the daemon's end_angle) is
 * angle; the angle moves with the joint, or against it when the end-link axis points down. */
static int chain_end_link_angle(const struct hc_robot *r, double angle, struct hc_station *st,
				const char *what, struct hc_error *err)
{
	const int n = last_joint(r);
	const struct hc_joint *jn = &r->joint[n];
	double T[16], q2[NJ], v;

	hc_dh_fk(r, st->q, T);
	v = st->q[n] + (T[10] >= 0 ? 1.0 : -1.0) * remainder(angle - atan2(T[1], T[0]), 2 * M_PI);
	v = hc_joint_wrap(jn, v);
	if (!hc_joint_admissible(jn, v, 1e-9))
		return hc_error_set(
		    err, -EDOM,
		    "%s: joint %s = %.3f deg for end-link angle %.3f deg is outside "
		    "its limits",
		    what, jn->name, v / DEG, angle / DEG);
	st->q[n] = v;
	if (turned(r, st->q, q2) < 0)
		return hc_error_set(err, -EDOM,
				    "%s: the limits of joint %s do not allow the half turn from "
				    "%.3f deg",
				    what, jn->name, v / DEG);
	st->q_turned = q2[n];
	return 0;
}

/* A chain's middle station: the optimum's branch walked along the axis with hc_chain_station
 * (each step seeded by the last pose) until a limit or margin fails on either side, the ends
 * refined by bisection, and the pose at the middle of that stretch. */
#define WALK_STEP  0.005 /* m */
#define WALK_STEPS 600

static int chain_walk_end(const struct hc_robot *r, const struct hc_planner_cfg *plan,
			  enum hc_axis axis, const struct hc_station *from, double dir, double *end,
			  struct hc_station *end_st)
{
	struct hc_station good = *from, st;
	double s_good = from->s, s_bad = NAN;
	int i, adm, k;

	for (i = 0; i < WALK_STEPS; i++) {
		double s = s_good + dir * WALK_STEP;
		if (hc_chain_station(r, plan, axis, s, good.q, &st, &adm, NULL, 0) < 0 || !adm) {
			s_bad = s;
			break;
		}
		good = st;
		s_good = st.s;
	}
	for (k = 0; k < 30 && isfinite(s_bad); k++) {
		double s = 0.5 * (s_good + s_bad);
		if (hc_chain_station(r, plan, axis, s, good.q, &st, &adm, NULL, 0) == 0 && adm) {
			good = st;
			s_good = s;
		} else {
			s_bad = s;
		}
	}
	*end = s_good;
	*end_st = good;
	return 0;
}

static int chain_middle_station(const struct hc_robot *r, const struct hc_planner_cfg *plan,
				enum hc_axis axis, const struct hc_station *o,
				struct hc_station *out, double stretch[2], struct hc_error *err)
{
	struct hc_station lo_st, hi_st;
	double lo, hi, mid;
	char why[HC_PLAN_TEXT_MAX] = "";
	int adm = 0, rc;

	chain_walk_end(r, plan, axis, o, -1, &lo, &lo_st);
	chain_walk_end(r, plan, axis, o, +1, &hi, &hi_st);
	mid = 0.5 * (lo + hi);
	stretch[0] = lo;
	stretch[1] = hi;
	/* from the optimum's own pose along the branch to the middle */
	rc = hc_chain_station(r, plan, axis, mid, o->q, out, &adm, why, sizeof(why));
	if (rc < 0 || !adm)
		return hc_error_set(err, rc < 0 ? rc : -EDOM,
				    "%s0 axis: the middle of [%.6f, %.6f] m is not admissible: %s",
				    hc_axis_name(axis), lo, hi, why);
	snprintf(out->decided_by, sizeof(out->decided_by),
		 "middle of the admissible stretch [%.6f, %.6f] m of the optimum's branch", lo, hi);
	return 0;
}

static int middle_station(const struct hc_robot *r, const struct hc_planner_cfg *plan,
			  const struct hc_axis_plan *p, struct hc_station *out,
			  struct hc_error *err)
{
	const struct hc_station *o = &p->optimum;
	char why[HC_PLAN_TEXT_MAX] = "";
	int i, best = -1, admissible = 0, rc;
	double dist = INFINITY;

	/* The stretch on the optimum's branch that holds it (or, at a boundary shared by two
	 * stretches, the nearest). */
	for (i = 0; i < p->n_intervals; i++) {
		double lo = p->interval[i][0], hi = p->interval[i][1], d;

		if (p->interval_elbow[i] != o->elbow)
			continue;
		d = o->s < lo ? lo - o->s : o->s > hi ? o->s - hi : 0;
		if (d < dist) {
			dist = d;
			best = i;
		}
	}
	if (best < 0 || dist > 1e-6)
		return hc_error_set(err, -EINVAL,
				    "%s0 axis: the planner gave no admissible stretch that holds "
				    "the optimum s = %.6f m",
				    hc_axis_name(p->axis), o->s);
	rc = hc_scara_station(r, plan, p->axis, 0.5 * (p->interval[best][0] + p->interval[best][1]),
			      o->elbow, out, &admissible, why, sizeof(why));
	if (rc < 0 || !admissible)
		return hc_error_set(err, rc < 0 ? rc : -EDOM,
				    "%s0 axis: the middle of [%.6f, %.6f] m is not admissible: %s",
				    hc_axis_name(p->axis), p->interval[best][0],
				    p->interval[best][1], why);
	snprintf(out->decided_by, sizeof(out->decided_by),
		 "middle of the admissible stretch [%.6f, %.6f] m", p->interval[best][0],
		 p->interval[best][1]);
	return 0;
}

/* The 4-point poses: the head at P from end-link angles 0, 90, 180, 270 deg, on the branch of
 * the middle x0 station, or the other one when that leaves the limits. */
static int four_point_pose(const struct hc_robot *r, const double P[2], const double w[2],
			   double phi, int elbow, double height, double q[4])
{
	const double *t = r->tool;
	double c[2], q23[2];

	c[0] = P[0] + w[0] - (cos(phi) * t[0] - sin(phi) * t[1]);
	c[1] = P[1] + w[1] - (sin(phi) * t[0] + cos(phi) * t[1]);
	if (hc_scara_ik(r, c[0], c[1], elbow, q23) < 0)
		return -EDOM;
	q[HC_Q1] = height;
	q[HC_Q2] = hc_joint_wrap(&r->joint[HC_Q2], q23[0]);
	q[HC_Q3] = hc_joint_wrap(&r->joint[HC_Q3], q23[1]);
	q[HC_Q4] = hc_joint_wrap(&r->joint[HC_Q4], phi - q[HC_Q2] - q[HC_Q3]);
	return 0;
}

static int four_point_elbow(const struct hc_robot *r, const double P[2], int elbow, double height)
{
	static const double zero[2] = {0, 0};
	int tries[2] = {elbow, -elbow}, k, j, i;

	for (k = 0; k < 2; k++) {
		int ok = 1;
		for (i = 0; i < 4 && ok; i++) {
			double q[4];
			if (four_point_pose(r, P, zero, i * M_PI / 2, tries[k], height, q) < 0) {
				ok = 0;
				break;
			}
			for (j = HC_Q2; j <= HC_Q4; j++)
				ok = ok && hc_joint_admissible(&r->joint[j], q[j], 1e-9);
		}
		if (ok)
			return tries[k];
	}
	return 0;
}

/* A chain's 4-point pose: the head at (P + w) in the plane, the flange at the measuring height,
 * the end-link axis vertical and the end-link angle phi. Damped Gauss-Newton with
 * minimum-norm steps (forward-difference Jacobian) from q, which it overwrites. 0, or -EDOM
 * when it does not converge. */
static void chain_residual(const struct hc_robot *r, const double *q, const double P[2], double phi,
			   double height, double f[6])
{
	const double *t = r->tool, an = r->joint[r->n_joints - 1].a;
	double T[16];

	/* one forward kinematics: the head is T tool, the flange o_n - a_n x_n (hc_kin.h) */
	hc_dh_fk(r, q, T);
	f[0] = T[12] + T[0] * t[0] + T[4] * t[1] + T[8] * t[2] - P[0];
	f[1] = T[13] + T[1] * t[0] + T[5] * t[1] + T[9] * t[2] - P[1];
	f[2] = T[14] - an * T[2] - height;
	f[3] = T[8];
	f[4] = T[9];
	f[5] = remainder(atan2(T[1], T[0]) - phi, 2 * M_PI);
}

static int chain_touch_pose(const struct hc_robot *r, const double P[2], double phi, double height,
			    double *q)
{
	const int n = r->n_joints;
	int it, i, j, k;

	for (it = 0; it < 60; it++) {
		double f[6], A[6][NJ], G[6][7], y[6], big = 0, h = 1e-7;

		chain_residual(r, q, P, phi, height, f);
		for (i = 0; i < 6; i++)
			big = fabs(f[i]) > big ? fabs(f[i]) : big;
		if (big < 1e-13)
			return 0;
		for (j = 0; j < n; j++) {
			double qq[NJ], fj[6];
			memcpy(qq, q, sizeof(qq));
			qq[j] += h;
			chain_residual(r, qq, P, phi, height, fj);
			for (i = 0; i < 6; i++)
				A[i][j] = (fj[i] - f[i]) / h;
		}
		/* (A A^T + lambda I) y = f, dq = A^T y */
		for (i = 0; i < 6; i++) {
			for (k = 0; k < 6; k++) {
				double sum = i == k ? 1e-12 : 0;
				for (j = 0; j < n; j++)
					sum += A[i][j] * A[k][j];
				G[i][k] = sum;
			}
			G[i][6] = f[i];
		}
		for (k = 0; k < 6; k++) {
			int piv = k;
			for (i = k + 1; i < 6; i++)
				if (fabs(G[i][k]) > fabs(G[piv][k]))
					piv = i;
			for (j = 0; j < 7 && piv != k; j++) {
				double t = G[k][j];
				G[k][j] = G[piv][j];
				G[piv][j] = t;
			}
			if (G[k][k] == 0)
				return -EDOM;
			for (i = k + 1; i < 6; i++) {
				double c = G[i][k] / G[k][k];
				for (j = k; j < 7; j++)
					G[i][j] -= c * G[k][j];
			}
		}
		for (k = 5; k >= 0; k--) {
			double sum = G[k][6];
			for (j = k + 1; j < 6; j++)
				sum -= G[k][j] * y[j];
			y[k] = sum / G[k][k];
		}
		big = 0;
		for (j = 0; j < n; j++) {
			double d = 0;
			for (i = 0; i < 6; i++)
				d += A[i][j] * y[i];
			A[0][j] = d; /* reuse row 0 for the step */
			big = fabs(d) > big ? fabs(d) : big;
		}
		if (!isfinite(big))
			return -EDOM;
		for (j = 0; j < n; j++)
			q[j] -= A[0][j] * (big > 0.2 ? 0.2 / big : 1.0);
	}
	return -EDOM;
}

/* The chain's four 4-point poses touching the flange point of pose q0, each seeded by the
 * last. 0, or -EDOM with why set when one cannot be reached or leaves the limits. */
static int chain_four_point_at(const struct hc_robot *r, const double *q0,
			       struct hc_acc_stations *out, char *why, size_t len)
{
	double q[NJ], fl[3];
	int i, j;

	memcpy(q, q0, sizeof(q));
	hc_robot_flange(r, q, fl);
	out->four_point[0] = fl[0];
	out->four_point[1] = fl[1];
	for (i = 0; i < 4; i++) {
		if (chain_touch_pose(r, out->four_point, i * M_PI / 2, fl[2], q) < 0) {
			snprintf(why, len,
				 "the head cannot touch (%.6f, %.6f) m from end-link angle %d deg",
				 fl[0], fl[1], 90 * i);
			return -EDOM;
		}
		for (j = 0; j < r->n_joints; j++) {
			const struct hc_joint *jj = &r->joint[j];
			if (jj->type == HC_JOINT_REVOLUTE)
				q[j] = hc_joint_wrap(jj, q[j]);
			if (q[j] < jj->min - 1e-9 || q[j] > jj->max + 1e-9) {
				snprintf(why, len,
					 "touching (%.6f, %.6f) m from end-link angle %d deg puts "
					 "joint %s outside its limits",
					 fl[0], fl[1], 90 * i, jj->name);
				return -EDOM;
			}
		}
		memcpy(out->four_point_q[i], q, sizeof(q));
	}
	return 0;
}

/* The point P: the middle x0 station's flange, as for a SCARA; when the four poses cannot
 * touch it (a chain's inner hole, a limit), points further along the optimum's stretch, from
 * the middle outwards. */
static int chain_four_point(const struct hc_robot *r, const struct hc_planner_cfg *plan,
			    const struct hc_station *mid, double lo, double hi,
			    struct hc_acc_stations *out, struct hc_error *err)
{
	static const double f[] = {0, 0.25, -0.25, 0.5, -0.5, 0.75, -0.75};
	char why[HC_PLAN_TEXT_MAX] = "", first[HC_PLAN_TEXT_MAX] = "";
	size_t k;
	int i;

	for (k = 0; k < sizeof(f) / sizeof(f[0]); k++) {
		struct hc_station st;
		int adm = 0;

		if (k == 0)
			st = *mid;
		else if (hc_chain_station(r, plan, HC_AXIS_X, mid->s + f[k] * 0.5 * (hi - lo),
					  mid->q, &st, &adm, NULL, 0) < 0 ||
			 !adm)
			continue;
		if (chain_four_point_at(r, st.q, out, why, sizeof(why)) == 0)
			return 0;
		if (k == 0)
			snprintf(first, sizeof(first), "%s", why);
	}
	/* then the other x0 stations' flanges */
	for (i = 0; i < 2; i++) {
		const struct hc_station *st = &out->st[i == 0 ? HC_ACC_OPTIMUM : HC_ACC_WORST][0];
		if (chain_four_point_at(r, st->q, out, why, sizeof(why)) == 0)
			return 0;
	}
	return hc_error_set(err, -EDOM,
			    "4-point method: %s, nor any other point of the x0 stretch [%.6f, "
			    "%.6f] m, nor the optimum's or the worst point's",
			    first, lo, hi);
}

/* Plan axis a (the chain's planner or the SCARA's) into p and take its optimum and worst
 * stations. */
static int plan_axis(const struct hc_robot *r, const struct hc_planner_cfg *plan, int chain,
		     enum hc_axis a, struct hc_axis_plan *p, struct hc_acc_stations *out,
		     struct hc_error *err)
{
	int rc = chain ? hc_plan_chain(r, plan, a, p, err) : hc_plan_scara(r, plan, a, p, err);

	if (rc < 0)
		return rc;
	if (!p->reachable)
		return hc_error_set(err, -EDOM, "%s0 axis unreachable: %s", hc_axis_name(a),
				    p->reason);
	out->st[HC_ACC_OPTIMUM][a] = p->optimum;
	out->st[HC_ACC_WORST][a] = p->worst;
	return 0;
}

/* The 4-point method cannot be done on this robot here: say why and go on without its row. */
static int four_point_impossible(struct hc_acc_stations *out, struct hc_error *err)
{
	out->four_point_impossible = 1;
	snprintf(out->four_point_why, sizeof(out->four_point_why), "%s", err->msg);
	hc_error_clear(err);
	return 0;
}

typedef int (*end_link_angle_fn)(const struct hc_robot *r, double angle, struct hc_station *st,
				 const char *what, struct hc_error *err);

/* Turn every station of axis a to the end-link angle with set, each error naming the station. */
static int turn_stations(const struct hc_robot *r, double angle, enum hc_axis a,
			 end_link_angle_fn set, struct hc_acc_stations *out, struct hc_error *err)
{
	char what[64];
	int k, rc = 0;

	for (k = 0; k < HC_ACC_N_STATIONS && rc == 0; k++) {
		snprintf(what, sizeof(what), "%s0 axis, %s station", hc_axis_name(a),
			 hc_acc_station_name(k));
		rc = set(r, angle, &out->st[k][a], what, err);
	}
	return rc;
}

static int chain_stations(const struct hc_robot *r, const struct hc_planner_cfg *plan,
			  const struct hc_accuracy_cfg *model, struct hc_acc_stations *out,
			  struct hc_error *err)
{
	struct hc_axis_plan *p = calloc(1, sizeof(*p));
	double stretch[2][2] = {{0, 0}, {0, 0}};
	int a, k, rc = 0;

	if (!p)
		return hc_error_set(err, -ENOMEM, "accuracy: out of memory");
	for (a = 0; a < 2 && rc == 0; a++) {
		rc = plan_axis(r, plan, 1, (enum hc_axis)a, p, out, err);
		if (rc < 0)
			break;
		rc = chain_middle_station(r, plan, (enum hc_axis)a, &p->optimum,
					  &out->st[HC_ACC_MIDDLE][a], stretch[a], err);
		if (rc == 0)
			rc = turn_stations(r, model->angle[a], (enum hc_axis)a,
					   chain_end_link_angle, out, err);
	}
	free(p);
	if (rc < 0)
		return rc;
	for (k = 0; k < HC_ACC_N_STATIONS; k++)
		if (handedness(r, out->st[k][0].q) != handedness(r, out->st[k][1].q))
			return hc_error_set(
			    err, -EDOM,
			    "%s stations: the end link's axis points up on one axis "
			    "and down on the other; the head offset has no common "
			    "frame",
			    hc_acc_station_name(k));
	rc = chain_four_point(r, plan, &out->st[HC_ACC_MIDDLE][HC_AXIS_X], stretch[0][0],
			      stretch[0][1], out, err);
	return rc == -EDOM ? four_point_impossible(out, err) : rc;
}

int hc_accuracy_stations(const struct hc_robot *r, const struct hc_planner_cfg *plan,
			 const struct hc_accuracy_cfg *model, struct hc_acc_stations *out,
			 struct hc_error *err)
{
	struct hc_axis_plan *p;
	int a, rc = 0;
	double xy[2];

	memset(out, 0, sizeof(*out));
	if (r->kind != HC_KIN_SCARA &&
	    (r->kind != HC_KIN_DH || r->n_joints < 2 || r->n_joints > HC_MAX_JOINTS ||
	     r->joint[r->n_joints - 1].type != HC_JOINT_REVOLUTE))
		return hc_error_set(err, -EINVAL,
				    "accuracy: robot '%s' is neither a SCARA nor a DH chain whose "
				    "last joint is revolute",
				    r->name);
	if (fabs(cos(model->angle[0] - model->angle[1])) < HC_EVAL_DEFAULT_MIN_CONDITIONING)
		return hc_error_set(err, -EINVAL,
				    "accuracy: end-link angles %.3f deg (x) and %.3f deg (y) make "
				    "both axes read the same component of the head offset; the "
				    "daemon cannot solve it (keep |cos(difference)| >= %.2f)",
				    model->angle[0] / DEG, model->angle[1] / DEG,
				    HC_EVAL_DEFAULT_MIN_CONDITIONING);
	if (is_chain(r))
		return chain_stations(r, plan, model, out, err);
	p = calloc(1, sizeof(*p));
	if (!p)
		return hc_error_set(err, -ENOMEM, "accuracy: out of memory");
	for (a = 0; a < 2 && rc == 0; a++) {
		rc = plan_axis(r, plan, 0, (enum hc_axis)a, p, out, err);
		if (rc < 0)
			break;
		rc = middle_station(r, plan, p, &out->st[HC_ACC_MIDDLE][a], err);
		if (rc == 0)
			rc = turn_stations(r, model->angle[a], (enum hc_axis)a, set_end_link_angle,
					   out, err);
	}
	free(p);
	if (rc < 0)
		return rc;
	hc_scara_axis(r, out->st[HC_ACC_MIDDLE][HC_AXIS_X].q, xy);
	out->four_point[0] = xy[0];
	out->four_point[1] = xy[1];
	if (!four_point_elbow(r, out->four_point, out->st[HC_ACC_MIDDLE][HC_AXIS_X].elbow,
			      out->st[HC_ACC_MIDDLE][HC_AXIS_X].q[HC_Q1])) {
		hc_error_set(err, -EDOM,
			     "4-point method: the point (%.6f, %.6f) m cannot be touched from "
			     "end-link angles 0, 90, 180, 270 deg within the joint limits",
			     xy[0], xy[1]);
		return four_point_impossible(out, err);
	}
	return 0;
}

/* --- The 4-point solve: c_i + R(theta_i) t = P in least squares, unknowns (tx, ty, Px, Py).
 * The normal equations are 4x4 and well conditioned whenever the angles differ. --- */

int hc_four_point_solve(int n, const double (*c)[2], const double *theta, double t[2], double P[2])
{
	double A[4][5] = {{0}};
	int i, j, k, col;

	if (n < 2)
		return -EDOM;
	for (i = 0; i < n; i++) {
		const double cs = cos(theta[i]), sn = sin(theta[i]);
		/* rows of the design matrix for x and y, with right-hand side -c */
		const double rows[2][5] = {{cs, -sn, -1, 0, -c[i][0]}, {sn, cs, 0, -1, -c[i][1]}};
		for (k = 0; k < 2; k++)
			for (j = 0; j < 4; j++)
				for (col = 0; col < 5; col++)
					A[j][col] += rows[k][j] * rows[k][col];
	}
	/* Gaussian elimination with partial pivoting */
	for (col = 0; col < 4; col++) {
		int piv = col;
		for (j = col + 1; j < 4; j++)
			if (fabs(A[j][col]) > fabs(A[piv][col]))
				piv = j;
		if (fabs(A[piv][col]) < 1e-9 * n)
			return -EDOM;
		if (piv != col)
			for (k = 0; k < 5; k++) {
				double tmp = A[col][k];
				A[col][k] = A[piv][k];
				A[piv][k] = tmp;
			}
		for (j = col + 1; j < 4; j++) {
			double f = A[j][col] / A[col][col];
			for (k = col; k < 5; k++)
				A[j][k] -= f * A[col][k];
		}
	}
	for (col = 3; col >= 0; col--) {
		double s = A[col][4];
		for (k = col + 1; k < 4; k++)
			s -= A[col][k] * A[k][4];
		A[col][4] = s / A[col][col];
	}
	t[0] = A[0][4];
	t[1] = A[1][4];
	P[0] = A[2][4];
	P[1] = A[3][4];
	return 0;
}

/* --- Statistics --- */

struct samples {
	/* head[n], axis[2n] (x then y), hd[2n], t[2n] (tx then ty), point[n]; float keeps a
	 * million trials in 224 MB and is exact to 1e-7 relative, far below the spread */
	float *head, *axis, *hd, *t, *point;
};

/* The k-th smallest of v[0..n-1] (0-based), partly reordering v: Hoare's selection with a
 * median-of-three pivot, linear on average; the percentiles do not need a full sort. */
static double select_kth(double *v, int n, int k)
{
	int lo = 0, hi = n - 1;

	while (lo < hi) {
		int mid = lo + (hi - lo) / 2, i = lo, j = hi;
		double a = v[lo], b = v[mid], c = v[hi], pivot;

		pivot = a < b ? (b < c ? b : (a < c ? c : a)) : (a < c ? a : (b < c ? c : b));
		while (i <= j) {
			while (v[i] < pivot)
				i++;
			while (v[j] > pivot)
				j--;
			if (i <= j) {
				double t = v[i];
				v[i] = v[j];
				v[j] = t;
				i++;
				j--;
			}
		}
		if (k <= j)
			hi = j;
		else if (k >= i)
			lo = i;
		else
			break;
	}
	return v[k];
}

/* mean, p95 (nearest rank), max of |v|; bias and sd of v. scratch holds n doubles. */
static void stat_of(const float *v, int n, double *scratch, struct hc_acc_stat *s)
{
	double sum = 0, sum_abs = 0, m, ss = 0, mx = 0;
	int i, rank;

	memset(s, 0, sizeof(*s));
	s->n = n;
	if (n <= 0)
		return;
	for (i = 0; i < n; i++) {
		sum += v[i];
		scratch[i] = fabs(v[i]);
		sum_abs += scratch[i];
		mx = scratch[i] > mx ? scratch[i] : mx;
	}
	m = sum / n;
	for (i = 0; i < n; i++)
		ss += (v[i] - m) * (v[i] - m);
	rank = (int)ceil(0.95 * n);
	s->mean = sum_abs / n;
	s->p95 = select_kth(scratch, n, (rank < 1 ? 1 : rank) - 1);
	s->max = mx;
	s->bias = m;
	s->sd = n > 1 ? sqrt(ss / (n - 1)) : 0;
}

/* --- The run --- */

static int rotation_trial(const struct hc_robot *r, const struct hc_accuracy_cfg *m,
			  const struct hc_acc_stations *st, const unsigned (*held)[2],
			  uint64_t seed, int trial, int row, const double off[NJ],
			  struct hc_eval_input *in, struct hc_eval_result *res, struct samples *smp,
			  int n, struct hc_error *err)
{
	const int k = row / HC_ACC_N_MODES, mode = row % HC_ACC_N_MODES;
	double nominal[2], zero[2];
	struct rng g;
	int a, rc;

	const int hand = handedness(r, st->st[k][0].q);
	double t_est[2];

	rng_seed(&g, seed, STREAM_ROWS + (uint64_t)row, (uint64_t)trial);
	in->mode = mode == HC_ACC_HOLD ? HC_EVAL_HOLD : HC_EVAL_REAPPROACH;
	in->tool_prior[0] = r->tool[0];
	in->tool_prior[1] = hand * r->tool[1];
	for (a = 0; a < 2; a++) {
		in->axis[a].n_pairs = 1;
		measure_axis(&g, r, m, (enum hc_acc_mode)mode, a, st->st[k][a].q, held[k][a], off,
			     &in->axis[a].pair[0], &nominal[a], &zero[a]);
	}
	rc = hc_eval_run(in, res, err);
	if (rc < 0)
		return rc;
	for (a = 0; a < 2; a++) {
		/* the quantity each half-difference measures, at the commanded end-link angle
		 * (a chain: the head's offset from the flange along a at the commanded pose) */
		const double *q = st->st[k][a].q;
		const double th = is_chain(r) ? end_angle(r, q) : q[HC_Q2] + q[HC_Q3] + q[HC_Q4];
		double truth = a == 0 ? cos(th) * r->tool[0] - sin(th) * r->tool[1]
				      : sin(th) * r->tool[0] + cos(th) * r->tool[1];
		if (is_chain(r)) {
			double h[3], f[3];
			head_of(r, q, h);
			axis_of(r, q, f);
			truth = h[a] - f[a];
		}

		smp->axis[a * n + trial] = res->axis[a].half_sum.mean + zero[a] - nominal[a];
		smp->hd[a * n + trial] = res->axis[a].half_diff.mean - truth;
	}
	t_est[0] = res->t[0];
	t_est[1] = hand * res->t[1];
	smp->head[trial] = hypot(t_est[0] - r->tool[0], t_est[1] - r->tool[1]);
	smp->t[trial] = t_est[0] - r->tool[0];
	smp->t[n + trial] = t_est[1] - r->tool[1];
	return 0;
}

static void four_point_trial(const struct hc_robot *r, const struct hc_accuracy_cfg *m,
			     const struct hc_acc_stations *st, int elbow, uint64_t seed, int trial,
			     const double off[NJ], struct samples *smp, int n)
{
	const double *P = st->four_point;
	double height = st->st[HC_ACC_MIDDLE][HC_AXIS_X].q[HC_Q1];
	double c[4][2], theta[4], t[2] = {0, 0}, Pe[2] = {0, 0};
	struct rng g;
	int i;

	if (is_chain(r)) {
		double fl[3];
		hc_robot_flange(r, st->st[HC_ACC_MIDDLE][HC_AXIS_X].q, fl);
		height = fl[2];
	}
	rng_seed(&g, seed, STREAM_FOUR_POINT, (uint64_t)trial);
	for (i = 0; i < 4; i++) {
		double w[2], qt[NJ] = {0}, qe[NJ], qc[NJ], e[NJ], xy[3];
		int j;

		w[0] = m->touch * rng_gauss(&g);
		w[1] = m->touch * rng_gauss(&g);
		/* the operator brings the real tip to the point: the true pose touches it */
		if (is_chain(r)) {
			const double Pw[2] = {P[0] + w[0], P[1] + w[1]};
			memcpy(qt, st->four_point_q[i], sizeof(qt));
			chain_touch_pose(r, Pw, i * M_PI / 2, height, qt);
		} else {
			four_point_pose(r, P, w, i * M_PI / 2, elbow, height, qt);
		}
		draw_move(&g, r, m, e);
		/* the encoders read the true joints minus what they do not see */
		for (j = 0; j < NJ; j++)
			qc[j] = qt[j] - e[j] - off[j];
		true_and_encoder(&g, r, m, qc, e, off, qt, qe);
		axis_of(r, qe, xy);
		c[i][0] = xy[0];
		c[i][1] = xy[1];
		theta[i] = end_angle(r, qe);
	}
	hc_four_point_solve(4, (const double(*)[2])c, theta, t, Pe);
	if (is_chain(r))
		t[1] *= handedness(r, st->four_point_q[0]);
	smp->head[trial] = hypot(t[0] - r->tool[0], t[1] - r->tool[1]);
	smp->point[trial] = hypot(Pe[0] - P[0], Pe[1] - P[1]);
	smp->t[trial] = t[0] - r->tool[0];
	smp->t[n + trial] = t[1] - r->tool[1];
}

/* The daemon's predicted uncertainty for a row, from the same model: the robot's joint errors
 * replaced by the per-move sigmas, a reading's noise with its rounding (step^2 / 12), the
 * encoders' quantisation (lsb^2 / 12 per revolute joint and reading). */
static void predict(const struct hc_robot *r, const struct hc_accuracy_cfg *m,
		    const struct hc_acc_stations *st, const unsigned (*held)[2],
		    struct hc_acc_row *o)
{
	static const double zero[3] = {0, 0, 0};
	const double sigma_u = sqrt(m->sensor_noise * m->sensor_noise +
				    m->sensor_resolution * m->sensor_resolution / 12.0);
	struct hc_eval_station es[2];
	struct hc_eval_prediction pr;
	struct hc_robot rm = *r;
	const int n_pairs[2] = {1, 1};
	double theta[2], Ja[3 * NJ], Jh[3 * NJ], Jh1[3 * NJ];
	int a;

	for (a = 0; a < r->n_joints; a++)
		rm.joint[a].error = modelled(r, a) ? joint_sigma(r, m, a) : 0.0;
	for (a = 0; a < 2; a++) {
		const double *q = st->st[o->station][a].q;
		const double dir[3] = {a == 0, a == 1, 0};

		double dtheta[NJ] = {0}, s_enc[NJ] = {0}, h[3], f[3], offset[2];
		int j;

		if (is_chain(r)) {
			/* the head's Jacobian at both readings: a tool z offset does not turn */
			double q1[NJ];
			turned(r, q, q1);
			hc_dh_jacobian(&rm, q, rm.tool, Jh);
			hc_dh_jacobian(&rm, q1, rm.tool, Jh1);
			hc_eval_station_fill_turn(&es[a], &rm, Jh, Jh1, dir, sigma_u);
			hc_robot_jacobian(&rm, q, Ja);
			theta[a] = end_angle(r, q);
		} else {
			hc_scara_jacobian(&rm, q, zero, Ja);
			hc_scara_jacobian(&rm, q, rm.tool, Jh);
			hc_eval_station_fill(&es[a], &rm, Ja, Jh, dir, sigma_u);
			theta[a] = q[HC_Q2] + q[HC_Q3] + q[HC_Q4];
		}
		/* the encoders' quantisation: uniform, lsb^2 / 12 */
		for (j = 0; j < r->n_joints; j++) {
			double qq[NJ];
			if (!modelled(r, j) || r->joint[j].type != HC_JOINT_REVOLUTE)
				continue;
			s_enc[j] = encoder_lsb(m) / sqrt(12.0);
			memcpy(qq, q, sizeof(qq));
			qq[j] += 1e-7;
			dtheta[j] = remainder(end_angle(r, qq) - theta[a], 2 * M_PI) / 1e-7;
		}
		head_of(r, q, h);
		axis_of(r, q, f);
		offset[0] = h[0] - f[0];
		offset[1] = h[1] - f[1];
		hc_eval_station_encoders(&es[a], Ja, dtheta, offset, dir, s_enc);
		es[a].held_mask = held[o->station][a];
	}
	hc_eval_predict(o->mode == HC_ACC_HOLD ? HC_EVAL_HOLD : HC_EVAL_REAPPROACH, es, n_pairs,
			theta, &pr);
	for (a = 0; a < 2; a++) {
		o->predicted_t[a] = pr.t[a];
		o->predicted_axis[a] = pr.zero[a];
		o->predicted_half_diff[a] = pr.offset[a];
	}
}

int hc_accuracy_simulate(const struct hc_robot *r, const struct hc_accuracy_cfg *m,
			 const struct hc_acc_stations *st, int trials, uint64_t seed,
			 hc_accuracy_progress_fn progress, void *user,
			 struct hc_accuracy_result *out, struct hc_error *err)
{
	struct samples smp[HC_ACC_MAX_ROWS];
	float *buf = NULL;
	double *scratch = NULL;
	struct hc_eval_input *in = NULL;
	struct hc_eval_result *res = NULL;
	const size_t n = (size_t)trials;
	const size_t per_row = 8 * n; /* head n, axis 2n, hd 2n, t 2n, point n */
	int elbow, i, row, a, n_rows, rc = 0;
	const int step = trials >= 100 ? trials / 100 : 1;
	unsigned held[HC_ACC_N_STATIONS][2];

	memset(out, 0, sizeof(*out));
	if (trials < 1 || trials > HC_ACC_MAX_TRIALS)
		return hc_error_set(err, -EINVAL, "accuracy: trials must be in [1, %d] (got %d)",
				    HC_ACC_MAX_TRIALS, trials);
	if (r->kind != HC_KIN_SCARA && r->kind != HC_KIN_DH)
		return hc_error_set(err, -EINVAL, "accuracy: unknown kinematics");
	n_rows = st->four_point_impossible ? HC_ACC_N_ROTATION_ROWS : HC_ACC_MAX_ROWS;
	elbow = is_chain(r) || st->four_point_impossible
		    ? 1
		    : four_point_elbow(r, st->four_point, st->st[HC_ACC_MIDDLE][HC_AXIS_X].elbow,
				       st->st[HC_ACC_MIDDLE][HC_AXIS_X].q[HC_Q1]);
	if (!elbow)
		return hc_error_set(err, -EDOM, "4-point method: the point cannot be touched");
	buf = malloc(sizeof(float) * per_row * HC_ACC_MAX_ROWS);
	scratch = malloc(sizeof(double) * 2 * n);
	in = calloc(1, sizeof(*in));
	res = calloc(1, sizeof(*res));
	if (!buf || !scratch || !in || !res) {
		rc = hc_error_set(err, -ENOMEM, "accuracy: no memory for %d trials", trials);
		goto out;
	}
	in->tool_prior[0] = r->tool[0];
	in->tool_prior[1] = r->tool[1];
	for (i = 0; i < HC_ACC_N_STATIONS; i++)
		for (a = 0; a < 2; a++)
			held[i][a] = approach_held(r, &st->st[i][a], a);
	for (row = 0; row < HC_ACC_MAX_ROWS; row++) {
		float *b = buf + per_row * (size_t)row;
		smp[row].head = b;
		smp[row].axis = b + n;
		smp[row].hd = b + 3 * n;
		smp[row].t = b + 5 * n;
		smp[row].point = b + 7 * n;
	}

	for (i = 0; i < trials; i++) {
		double off[NJ] = {0};
		struct rng g;

		/* one robot per trial: its constant offsets are shared by every row */
		rng_seed(&g, seed, STREAM_ROBOT, (uint64_t)i);
		for (a = 0; a < NJ; a++)
			if (modelled(r, a) && r->joint[a].type == HC_JOINT_REVOLUTE)
				off[a] = m->offset_sigma * rng_gauss(&g);
		for (row = 0; row < HC_ACC_N_ROTATION_ROWS && rc == 0; row++)
			rc = rotation_trial(r, m, st, (const unsigned(*)[2])held, seed, i, row, off,
					    in, res, &smp[row], trials, err);
		if (rc < 0)
			goto out;
		if (!st->four_point_impossible)
			four_point_trial(r, m, st, elbow, seed, i, off, &smp[HC_ACC_FOUR_POINT_ROW],
					 trials);
		if (progress && ((i + 1) % step == 0 || i + 1 == trials) &&
		    progress(user, i + 1, trials)) {
			rc = hc_error_set(err, -ECANCELED, "accuracy: stopped after %d trials",
					  i + 1);
			goto out;
		}
	}

	out->trials = trials;
	out->seed = seed;
	out->model = *m;
	out->stations = *st;
	out->n_rows = n_rows;
	for (row = 0; row < n_rows; row++) {
		struct hc_acc_row *o = &out->row[row];
		struct samples *s = &smp[row];

		if (row == HC_ACC_FOUR_POINT_ROW) {
			o->method = HC_ACC_FOUR_POINT;
			o->station = HC_ACC_MIDDLE;
			o->mode = HC_ACC_HOLD;
			stat_of(s->head, trials, scratch, &o->head_offset);
			stat_of(s->point, trials, scratch, &o->point);
			for (a = 0; a < 2; a++)
				stat_of(s->t + (size_t)a * n, trials, scratch, &o->t[a]);
			continue;
		}
		o->method = HC_ACC_ROTATION;
		o->station = (enum hc_acc_station)(row / HC_ACC_N_MODES);
		o->mode = (enum hc_acc_mode)(row % HC_ACC_N_MODES);
		stat_of(s->head, trials, scratch, &o->head_offset);
		stat_of(s->axis, 2 * trials, scratch, &o->axis_position);
		for (a = 0; a < 2; a++) {
			stat_of(s->axis + (size_t)a * n, trials, scratch, &o->axis[a]);
			stat_of(s->hd + (size_t)a * n, trials, scratch, &o->half_diff[a]);
			stat_of(s->t + (size_t)a * n, trials, scratch, &o->t[a]);
		}
		predict(r, m, st, (const unsigned(*)[2])held, o);
	}
out:
	free(buf);
	free(scratch);
	free(in);
	free(res);
	return rc;
}

int hc_accuracy_run(const struct hc_robot *r, const struct hc_planner_cfg *plan,
		    const struct hc_accuracy_cfg *model, int trials, uint64_t seed,
		    hc_accuracy_progress_fn progress, void *user, struct hc_accuracy_result *out,
		    struct hc_error *err)
{
	struct hc_acc_stations st;
	int rc = hc_accuracy_stations(r, plan, model, &st, err);

	if (rc < 0) {
		memset(out, 0, sizeof(*out));
		return rc;
	}
	return hc_accuracy_simulate(r, model, &st, trials, seed, progress, user, out, err);
}
