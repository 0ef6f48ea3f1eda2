/* The planner: where on a base axis (x0 or y0) to put the end-link axis for the rotation
 * measurement, under joint limits and margins (docs/method.md). Init-time work (allocates, may run
 * NLopt); never on the real-time path. */
#ifndef HC_PLAN_H
#define HC_PLAN_H

#include <headcal/hc_robot.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_PLAN_MAX_EQUIV 16
#define HC_PLAN_TEXT_MAX  256

/* One candidate pose on the axis. */
struct hc_station {
	double s;		 /* signed coordinate of the end-link axis on the base axis, m */
	int elbow;		 /* scara: sign of q3 (+1/-1); dh: 0 */
	double q[HC_MAX_JOINTS]; /* every joint, rad or m, within its limits */
	double error;		 /* the metric's error along the axis, m */
	int singular;		 /* a singular pose or on the reach boundary (no margin) */
	char decided_by[HC_PLAN_TEXT_MAX]; /* the constraint or analytic point that fixes it */
	double q_turned; /* the end link's joint for the second reading: q[last] +- pi, the
			  * representative within its limits (the direction of the turn) */
};

struct hc_axis_plan {
	enum hc_axis axis;
	int reachable;
	char reason[HC_PLAN_TEXT_MAX]; /* when unreachable: which limits or margins exclude it */
	struct hc_station optimum;     /* the least error; one of equivalent[] */
	int n_equivalent;	       /* every optimum tying with it (mirror elbow, half axes) */
	struct hc_station equivalent[HC_PLAN_MAX_EQUIV];
	/* the tying stations found: n_equivalent, or more when they did not all fit in
	 * equivalent[] (the first HC_PLAN_MAX_EQUIV in the order of preference are listed) */
	int n_equivalent_found;
	struct hc_station worst; /* the largest error on the admissible set */
	/* SCARA analytic points (docs/method.md), as distances |s| along the axis. */
	int has_analytic;
	int n_zeros;
	double zeros[2]; /* folded |l2-l3| (omitted when l2 = l3), stretched l2+l3 */
	int zero_admissible[2];
	double worst_analytic; /* sqrt(|l3^2 - l2^2|) */
	int worst_admissible;
	/* Admissible stretches of s (m), for plots and middle stations: [lo, hi] pairs. */
	int n_intervals;
	double interval[16][2];
	int interval_elbow[16];
};

/* Plan one axis for either kind (SCARA: exact; DH: NLopt). 0, or a negative errno with err
 * set on bad input; an unreachable axis is a successful plan with reachable = 0. */
int hc_plan_axis(const struct hc_robot *r, const struct hc_planner_cfg *cfg, enum hc_axis axis,
		 struct hc_axis_plan *out, struct hc_error *err);

/* The exact SCARA planner: candidates from constraint boundaries and analytic zeros
 * (docs/method.md, care point 4; docs/planner.md). Fills every field of out: equivalent[] in the
 * order of preference (positive half axis, elbow +1, larger |s|), optimum = equivalent[0];
 * interval[] by elbow (+1 first), then s ascending. Allocation-free; any thread. */
int hc_plan_scara(const struct hc_robot *r, const struct hc_planner_cfg *cfg, enum hc_axis axis,
		  struct hc_axis_plan *out, struct hc_error *err);

/* The numerical planner for any chain (docs/planner-chain.md): for six-joint arms with joints
 * 2 and 3 parallel every station enumerated as 16 curves of one angle (no seed: every
 * equivalent pose listed); for other chains NLopt SLSQP on smooth epigraph forms of the
 * metrics, exact gradients, Latin-hypercube multistart. Works for a DH robot and for a SCARA
 * (rewritten with hc_scara_as_dh). Fills optimum, equivalent[] (the SCARA planner's
 * order: positive half axis, elbow +1, larger |s|), worst, q_turned, singular, decided_by, or
 * reachable = 0 and reason; elbow = 0 for DH; has_analytic = 0, n_intervals = 0. 0, or -EINVAL
 * (bad chain: fewer than 2 joints, a prismatic last joint), -ENOMEM. Init only (allocates). */
int hc_plan_chain(const struct hc_robot *r, const struct hc_planner_cfg *cfg, enum hc_axis axis,
		  struct hc_axis_plan *out, struct hc_error *err);

/* SCARA pose with the end-link axis at s on the axis, on one elbow branch (elbow < 0: q3 <= 0,
 * else q3 >= 0): fills q (q1 from cfg->height; q2, q3 within their limits when admissible;
 * q4 so the end-link angle q2+q3+q4 is 0 when the 180-degree turn allows it, else the
 * admissible q4 nearest to that) and q_turned, the error (cfg->metric, through the Jacobian),
 * singular, and whether every limit and margin holds (*why, when given, names the first that
 * fails). decided_by is left empty. 0, -EDOM when |s| is out of reach, -EINVAL on bad input.
 * Any thread. */
int hc_scara_station(const struct hc_robot *r, const struct hc_planner_cfg *cfg, enum hc_axis axis,
		     double s, int elbow, struct hc_station *st, int *admissible, char *why,
		     size_t whylen);

/* The pose of a chain (DH, or a SCARA through hc_scara_as_dh) with the flange (the end-link
 * axis) at s on the axis at the measuring height and, as in hc_plan_chain, the end-link axis
 * vertical: the one reached from q_seed (every joint, e.g. a station's q) by moving along the
 * axis, on q_seed's branch, so a short back-off from a station moves every joint a little
 * (the approach and departure poses of the cycle). The end link keeps q_seed's end-link angle,
 * at the value nearest q_seed's; q_turned is that value +- pi by hc_plan_chain's rule (+ pi
 * unless it leaves the limits; without limits, towards 0). Fills s, q, error (cfg->metric),
 * singular, elbow (SCARA: the sign of q3; DH: 0); decided_by is left empty. *admissible: every
 * joint inside its limits as it stands (no wrapping: the path from q_seed is continuous), the turn,
 * and every margin of hc_plan_chain
 * (*why, when given, names the first that fails). 0; -EDOM when s cannot be reached along the
 * seed's branch (beyond the reach or a fold of the branch; *why says where it ends); -EINVAL
 * on bad input. Init only (allocates nothing, but is not bounded in time). */
int hc_chain_station(const struct hc_robot *r, const struct hc_planner_cfg *cfg, enum hc_axis axis,
		     double s, const double *q_seed, struct hc_station *st, int *admissible,
		     char *why, size_t whylen);

/* The pose approach_m from station along its axis, towards the base (negative: away from it),
 * on the station's branch (SCARA: its elbow; a chain: continued from its pose, hc_chain_station),
 * the end link at the station's angle: where the cycle approaches from and departs to (headcald,
 * and headcal replay for a record without it). q gets every joint. 0 (approach_m 0: the
 * station itself), or a negative errno with why naming the limit or margin that fails. Init
 * only. */
int hc_approach_pose(const struct hc_robot *r, const struct hc_planner_cfg *cfg, enum hc_axis axis,
		     const struct hc_station *station, double approach_m, double *q, char *why,
		     size_t len);

#ifdef __cplusplus
}
#endif
#endif
