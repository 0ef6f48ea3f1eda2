// The numerical planner for any chain (docs/planner-chain.md has the full reasoning).
//
// Unknowns: every joint but the last. The last joint turns the end link about its own axis,
// which passes through the flange, so it moves neither the flange nor the flange's error; it is
// set afterwards so that the 180-degree turn stays inside its limits.
//
// Constraints (NLopt SLSQP, exact gradients by forward-mode automatic differentiation of the
// same DH code the real-time path runs):
//   equalities   flange on the axis (x axis: p_y = 0, y axis: p_x = 0), p_z = height, and, when
//                the chain does not keep it so by construction, the end-link axis parallel to
//                base z (z_x = z_y = 0: either sign), so the 180-degree turn keeps the head on
//                the measuring plane;
//   bounds       joint limits (a revolute joint with an open side: [-pi, pi]);
//   margins      for each revolute joint j whose axis is parallel to the nearest previous
//                revolute joint i's axis ("elbow" pairs), with zhat the common axis direction,
//                u1 = (I - zhat zhat^T)(o_j - o_i) and u2 = (I - zhat zhat^T)(p - o_j), both
//                non-zero:
//                  singularity  sigma (u1 x u2).zhat / (|u1||u2|) >= sin(margin)
//                  reach        (|u1| + |u2|) - |u1 + u2| >= reach_margin   (from full reach)
//                               |u1 + u2| - ||u1| - |u2|| >= reach_margin   (from the hole)
//                For a SCARA u1 = l2 (cos q2, sin q2), u2 = l3 (cos(q2+q3), sin(q2+q3)): the
//                sine is sin q3 and the reach terms are (l2 + l3) - |s| and |s| - |l2 - l3|,
//                exactly the SCARA planner's margins. The branch sign sigma (the elbow) is
//                fixed per start from the start's own sign, which keeps the constraint smooth;
//                the multistart visits both branches.
//
// Objective: the error terms c_j are those of the measuring point, the end-link axis's point
// level with the head (hc_robot_head_height() from the flange along the last joint's axis;
// docs/method.md, "Which point the planner judges"), which the last joint does not move either.
// The metrics are non-smooth (absolute values), so each is written as a smooth
// problem with the same minimisers: patent |sum c_j| -> epigraph min t, -t <= sum c_j <= t;
// worst sum |c_j| -> min sum t_j, -t_j <= c_j <= t_j; rms -> min sum c_j^2. SLSQP then meets
// active constraints (margins, limits) to rounding, which the 10 um / 0.001 deg agreement with
// the exact SCARA planner needs. The worst point maximises the metric: per start the signs of
// the terms are fixed from the start (a smooth linear combination) and re-fixed from the result
// until they agree. Every distinct local optimum is polished with tight tolerances.
#include "kin_dh_impl.hpp"

#include <headcal/hc_kin.h>
#include <headcal/hc_plan.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <nlopt.h>
#include <random>
#include <string>
#include <unsupported/Eigen/AutoDiff>
#include <vector>

namespace
{

constexpr int NMAX = HC_MAX_JOINTS;
using Der = Eigen::Matrix<double, NMAX, 1>;
using AD = Eigen::AutoDiffScalar<Der>;
using V3 = hc::Vec3<AD>;

constexpr double FEAS_TOL = 1e-9;   // m (scaled: relative to the chain's length) and sines
constexpr double ACTIVE_TOL = 1e-7; // a constraint within this is reported as deciding
constexpr double RAD_TOL = 1e-6;    // two optima are the same pose within this (rad, m)

enum Mode { MINIMISE, MAXIMISE, FEASIBILITY };

struct Pair {
	int i, j; // joint indices (0-based): j's axis is parallel to i's
};

struct Eval {
	double x[NMAX];
	bool valid = false;
	AD c[NMAX];    // a.J_k e_k, the error terms
	AD eq[4];      // equality residuals (scaled)
	AD sing[NMAX]; // sigma w - sin(margin) >= 0 per pair
	AD rout[NMAX], rin[NMAX];
	double w[NMAX];	 // the pair's signed sine
	bool live[NMAX]; // u1 and u2 both non-zero here
	AD wsing;	 // the waist: sigma mu - sin(margin) >= 0
	AD wreach;	 // and its distance: sigma (r x n).z - reach_margin >= 0 (scaled)
	double mu;	 // the waist's signed sine (0 with the flange on the waist axis)
	AD wrs;		 // the wrist: |z_wa x z_wb| - sin(margin) >= 0
	double p[3];
	AD ps; // the flange's coordinate along the axis
};

struct Problem {
	const struct hc_robot *r;
	const struct hc_planner_cfg *cfg;
	enum hc_axis axis;
	int n, m; // joints, optimised joints (n - 1)
	double lo[NMAX], hi[NMAX];
	bool limited[NMAX]; // a real limit (not the [-pi, pi] stand-in)
	bool use_limits, use_sing, use_reach, vertical;
	int npairs;
	Pair pair[NMAX];
	double sigma[NMAX];
	bool waist; // a waist (joint wk about the base z line) with a shoulder (joint wn) across it
	int wk, wn;
	double wsigma;
	bool wrist; // joint wa's axis and the end link's (wb) can turn parallel: a wrist
	int wa, wb;
	bool arm; // the six-joint class of arm_point(): the station set as curves, no search
	hc::DhModel model;
	double lscale, escale;
	double head_h; // hc_robot_head_height: the judged point, this far along the end-link axis
	Mode mode;
	double sgn[NMAX + 1]; // MAXIMISE: fixed signs of the terms
	int nt;		      // epigraph variables
	int neq;
	Eval ev;
};

double axis_sel(const Problem &P, int k)
{
	// unit vector of the measured axis
	return (P.axis == HC_AXIS_X) ? (k == 0 ? 1.0 : 0.0) : (k == 1 ? 1.0 : 0.0);
}

void evaluate(Problem &P, const double *x)
{
	Eval &E = P.ev;
	if (E.valid && std::memcmp(E.x, x, sizeof(double) * P.m) == 0)
		return;
	std::memcpy(E.x, x, sizeof(double) * P.m);
	E.valid = true;

	AD q[NMAX];
	for (int k = 0; k < P.n; k++)
		q[k] = k < P.m ? AD(x[k], Der::Unit(k)) : AD(0.0);
	hc::DhFrames<AD> f;
	hc::dh_frames(P.r, q, f);
	const V3 p = hc::dh_flange(P.r, f);
	for (int k = 0; k < 3; k++)
		E.p[k] = p[k].value();
	E.ps = P.axis == HC_AXIS_X ? p[0] : p[1];

	// the error is judged at the end-link axis's point at the head's height (docs/method.md,
	// "Which point the planner judges"); the constraints hold the flange
	const V3 pm = p + V3(f.R[P.n - 1].col(2)) * AD(P.head_h);
	for (int k = 0; k < P.m; k++) {
		const V3 col = hc::dh_column(P.r, f, k, pm);
		AD c = col[0] * axis_sel(P, 0) + col[1] * axis_sel(P, 1);
		E.c[k] = c * (P.r->joint[k].error / P.escale);
	}
	const double L = P.lscale;
	E.eq[0] = (P.axis == HC_AXIS_X ? p[1] : p[0]) / L;
	E.eq[1] = (p[2] - P.cfg->height) / L;
	if (P.vertical) {
		E.eq[2] = f.R[P.n - 1](0, 2);
		E.eq[3] = f.R[P.n - 1](1, 2);
	}
	for (int k = 0; k < P.npairs; k++) {
		const int i = P.pair[k].i, j = P.pair[k].j;
		const V3 zh = f.R[j].col(2);
		const V3 v1 = f.o[j] - f.o[i], v2 = p - f.o[j];
		const V3 u1 = v1 - zh * zh.dot(v1), u2 = v2 - zh * zh.dot(v2);
		const AD n1 = u1.norm(), n2 = u2.norm();
		E.live[k] = n1.value() > 1e-12 * L && n2.value() > 1e-12 * L;
		if (!E.live[k]) {
			// the brief's "when both are non-zero": no requirement there
			E.w[k] = 0.0;
			E.sing[k] = AD(1.0);
			E.rout[k] = AD(1.0);
			E.rin[k] = AD(1.0);
			continue;
		}
		const AD w = u1.cross(u2).dot(zh) / (n1 * n2);
		E.w[k] = w.value();
		E.sing[k] = P.sigma[k] * w - std::sin(P.cfg->singularity_margin);
		const AD ns = (u1 + u2).norm();
		AD dn = n1 - n2;
		if (dn.value() < 0)
			dn = -dn;
		E.rout[k] = ((n1 + n2) - ns - P.cfg->reach_margin) / L;
		E.rin[k] = (ns - dn - P.cfg->reach_margin) / L;
	}
	if (P.waist) {
		const V3 zw = f.R[P.wk].col(2), nz = f.R[P.wn].col(2), v = p - f.o[P.wk];
		const V3 rr = v - zw * zw.dot(v);
		const AD nr = rr.norm();
		const AD un = rr.cross(nz).dot(zw); // the flange's distance from the singular set
		E.wreach = (P.wsigma * un - P.cfg->reach_margin) / L;
		if (nr.value() > 1e-12 * L) {
			const AD mu = un / nr;
			E.mu = mu.value();
			E.wsing = P.wsigma * mu - std::sin(P.cfg->singularity_margin);
		} else {
			// the flange on the waist axis: singular, and no direction to leave it by
			E.mu = 0.0;
			E.wsing = AD(-std::sin(P.cfg->singularity_margin));
		}
	}
	if (P.wrist) {
		const V3 za = f.R[P.wa].col(2), zb = f.R[P.wb].col(2);
		E.wrs = za.cross(zb).norm() - std::sin(P.cfg->singularity_margin);
	}
}

int dim(const Problem &P)
{
	return P.m + P.nt;
}

void put_grad(const Problem &P, const AD &a, double sign, double *g)
{
	for (int k = 0; k < P.m; k++)
		g[k] = sign * a.derivatives()[k];
	for (int k = P.m; k < dim(P); k++)
		g[k] = 0.0;
}

double objective(unsigned, const double *x, double *grad, void *data)
{
	Problem &P = *static_cast<Problem *>(data);
	evaluate(P, x);
	const int D = dim(P);
	if (grad)
		std::fill(grad, grad + D, 0.0);
	double v = 0.0;
	if (P.mode == FEASIBILITY) {
		for (int k = 0; k < P.neq; k++) {
			const AD &e = P.ev.eq[k];
			v += e.value() * e.value();
			if (grad)
				for (int l = 0; l < P.m; l++)
					grad[l] += 2 * e.value() * e.derivatives()[l];
		}
		return v;
	}
	if (P.mode == MINIMISE && P.cfg->metric != HC_METRIC_RMS) {
		for (int k = 0; k < P.nt; k++) {
			v += x[P.m + k];
			if (grad)
				grad[P.m + k] = 1.0;
		}
		return v;
	}
	for (int k = 0; k < P.m; k++) {
		const AD &c = P.ev.c[k];
		double s;
		if (P.cfg->metric == HC_METRIC_RMS) {
			v += c.value() * c.value();
			s = 2 * c.value();
		} else {
			const double sg = P.cfg->metric == HC_METRIC_WORST ? P.sgn[k] : P.sgn[NMAX];
			v += sg * c.value();
			s = sg;
		}
		if (grad)
			for (int l = 0; l < P.m; l++)
				grad[l] += s * c.derivatives()[l];
	}
	if (P.mode == MAXIMISE) {
		if (grad)
			for (int l = 0; l < D; l++)
				grad[l] = -grad[l];
		return -v;
	}
	return v;
}

void equalities(unsigned, double *res, unsigned, const double *x, double *grad, void *data)
{
	Problem &P = *static_cast<Problem *>(data);
	evaluate(P, x);
	for (int k = 0; k < P.neq; k++) {
		res[k] = P.ev.eq[k].value();
		if (grad)
			put_grad(P, P.ev.eq[k], 1.0, grad + k * dim(P));
	}
}

// The inequality list: epigraph rows first, then the margins, all as g(x) <= 0.
int n_ineq(const Problem &P)
{
	int n = 0;
	if (P.mode == MINIMISE && P.cfg->metric != HC_METRIC_RMS)
		n += 2 * P.nt;
	if (P.use_sing)
		n += P.npairs + (P.waist ? 1 : 0) + (P.wrist ? 1 : 0);
	if (P.use_reach)
		n += 2 * P.npairs + (P.waist ? 1 : 0);
	return n;
}

void inequalities(unsigned, double *res, unsigned, const double *x, double *grad, void *data)
{
	Problem &P = *static_cast<Problem *>(data);
	evaluate(P, x);
	const int D = dim(P);
	int row = 0;
	auto emit = [&](const AD &a, double sign, double extra, int tcol) {
		res[row] = sign * a.value() + extra;
		if (grad) {
			put_grad(P, a, sign, grad + row * D);
			if (tcol >= 0)
				grad[row * D + tcol] = -1.0;
		}
		row++;
	};
	if (P.mode == MINIMISE && P.cfg->metric != HC_METRIC_RMS) {
		if (P.cfg->metric == HC_METRIC_PATENT) {
			AD f = P.ev.c[0];
			for (int k = 1; k < P.m; k++)
				f += P.ev.c[k];
			emit(f, 1.0, -x[P.m], P.m);
			emit(f, -1.0, -x[P.m], P.m);
		} else {
			for (int k = 0; k < P.m; k++) {
				emit(P.ev.c[k], 1.0, -x[P.m + k], P.m + k);
				emit(P.ev.c[k], -1.0, -x[P.m + k], P.m + k);
			}
		}
	}
	if (P.use_sing) {
		for (int k = 0; k < P.npairs; k++)
			emit(P.ev.sing[k], -1.0, 0.0, -1);
		if (P.waist)
			emit(P.ev.wsing, -1.0, 0.0, -1);
		if (P.wrist)
			emit(P.ev.wrs, -1.0, 0.0, -1);
	}
	if (P.use_reach) {
		for (int k = 0; k < P.npairs; k++) {
			emit(P.ev.rout[k], -1.0, 0.0, -1);
			emit(P.ev.rin[k], -1.0, 0.0, -1);
		}
		if (P.waist)
			emit(P.ev.wreach, -1.0, 0.0, -1);
	}
}

// Largest violation of the equalities and margins at x (scaled units), bounds excluded.
double violation(Problem &P, const double *x)
{
	evaluate(P, x);
	double v = 0.0;
	for (int k = 0; k < P.neq; k++)
		v = std::max(v, std::fabs(P.ev.eq[k].value()));
	for (int k = 0; k < P.npairs; k++) {
		if (P.use_sing)
			v = std::max(v, -P.ev.sing[k].value());
		if (P.use_reach)
			v = std::max(v, std::max(-P.ev.rout[k].value(), -P.ev.rin[k].value()));
	}
	if (P.use_sing && P.waist)
		v = std::max(v, -P.ev.wsing.value());
	if (P.use_reach && P.waist)
		v = std::max(v, -P.ev.wreach.value());
	if (P.use_sing && P.wrist)
		v = std::max(v, -P.ev.wrs.value());
	return v;
}

// The metric's real value at x (through the public Jacobian and hc_axis_error).
double metric_at(const Problem &P, const double *x)
{
	double q[NMAX] = {0}, J[3 * NMAX];
	const double a[3] = {axis_sel(P, 0), axis_sel(P, 1), 0.0};
	std::copy(x, x + P.m, q);
	hc_robot_axis_point_jacobian(P.r, q, J);
	return hc_axis_error(P.r, J, a, P.cfg->metric);
}

struct Local {
	double q[NMAX];
	double sigma[NMAX];
	double wsigma;
	double error;
};

// One local solve from x (length m); the epigraph variables are started at their least
// feasible values. Returns true when the result is feasible; x is overwritten.
bool solve_once(Problem &P, double *x, bool polish)
{
	const int D = dim(P);
	double xx[2 * NMAX + 1], lb[2 * NMAX + 1], ub[2 * NMAX + 1];
	std::copy(x, x + P.m, xx);
	for (int k = 0; k < P.m; k++) {
		lb[k] = P.lo[k];
		ub[k] = P.hi[k];
		xx[k] = std::min(std::max(xx[k], lb[k]), ub[k]);
	}
	P.ev.valid = false;
	evaluate(P, xx);
	if (P.mode == MINIMISE && P.cfg->metric != HC_METRIC_RMS) {
		double fsum = 0.0;
		for (int k = 0; k < P.m; k++)
			fsum += P.ev.c[k].value();
		for (int k = 0; k < P.nt; k++) {
			const double v =
			    P.cfg->metric == HC_METRIC_PATENT ? fsum : P.ev.c[k].value();
			xx[P.m + k] = std::fabs(v) * 1.01 + 1e-9;
			// no t >= 0 bound: t >= |f| implies it, and the bound would make the active
			// set degenerate at a zero of the error (three constraints on one line)
			lb[P.m + k] = -HUGE_VAL;
			ub[P.m + k] = HUGE_VAL;
		}
	}

	nlopt_opt opt = nlopt_create(NLOPT_LD_SLSQP, (unsigned)D);
	if (!opt)
		return false;
	const double tol_eq[4] = {1e-14, 1e-14, 1e-14, 1e-14};
	std::vector<double> tol_in((size_t)std::max(1, n_ineq(P)), 1e-14);
	nlopt_set_lower_bounds(opt, lb);
	nlopt_set_upper_bounds(opt, ub);
	nlopt_set_min_objective(opt, objective, &P);
	if (P.mode != FEASIBILITY)
		nlopt_add_equality_mconstraint(opt, (unsigned)P.neq, equalities, &P, tol_eq);
	if (n_ineq(P) > 0)
		nlopt_add_inequality_mconstraint(opt, (unsigned)n_ineq(P), inequalities, &P,
						 tol_in.data());
	nlopt_set_xtol_rel(opt, polish ? 1e-15 : 1e-10);
	// no ftol: SLSQP would stop on a small objective change while still off the constraints
	nlopt_set_maxeval(opt, polish ? 400 : 300);
	double fval = 0.0;
	nlopt_result rc = nlopt_optimize(opt, xx, &fval);
	nlopt_destroy(opt);
	P.ev.valid = false;
	std::copy(xx, xx + P.m, x);
	if (rc < 0 && rc != NLOPT_ROUNDOFF_LIMITED)
		return violation(P, x) < FEAS_TOL && rc != NLOPT_INVALID_ARGS;
	return violation(P, x) < FEAS_TOL;
}

// A local solve from x: first onto the constraint set (least squares of the equalities under
// the bounds and margins), then the objective from that feasible point.
bool solve(Problem &P, double *x, bool polish)
{
	P.ev.valid = false;
	if (violation(P, x) > FEAS_TOL) {
		const Mode mode = P.mode;
		const int nt = P.nt;
		P.mode = FEASIBILITY;
		P.nt = 0;
		solve_once(P, x, true);
		P.mode = mode;
		P.nt = nt;
		if (violation(P, x) > 1e-6)
			return false;
	}
	return solve_once(P, x, polish);
}

double wrapdiff(const struct hc_joint &j, double a, double b)
{
	return j.type == HC_JOINT_REVOLUTE ? std::remainder(a - b, 2 * M_PI) : a - b;
}

bool same_pose(const Problem &P, const double *a, const double *b)
{
	for (int k = 0; k < P.m; k++)
		if (std::fabs(wrapdiff(P.r->joint[k], a[k], b[k])) > RAD_TOL)
			return false;
	return true;
}

void add_distinct(const Problem &P, std::vector<Local> &v, const Local &l)
{
	for (auto &e : v)
		if (same_pose(P, e.q, l.q)) {
			if (l.error < e.error)
				e = l;
			return;
		}
	v.push_back(l);
}

// The solved point x, with the sigmas the solve left in P, among the candidates.
void add_solution(const Problem &P, const double *x, std::vector<Local> &v)
{
	Local l;
	std::copy(x, x + P.m, l.q);
	std::copy(P.sigma, P.sigma + P.npairs, l.sigma);
	l.wsigma = P.wsigma;
	l.error = metric_at(P, x);
	add_distinct(P, v, l);
}

// Multistart: every start uniform in the bounds, branch signs taken from the start. Returns
// the distinct feasible local optima, polished.
std::vector<Local> multistart(Problem &P, int starts, unsigned seed,
			      const std::vector<Local> *extra = nullptr)
{
	std::mt19937_64 rng(seed);
	std::vector<Local> found;
	// Latin hypercube: each joint's range cut into `starts` strata, each stratum used once,
	// so that few starts still cover every joint's whole range
	std::vector<int> strata((size_t)starts * P.m);
	for (int k = 0; k < P.m; k++) {
		int *st = strata.data() + (size_t)k * starts;
		for (int s = 0; s < starts; s++)
			st[s] = s;
		std::shuffle(st, st + starts, rng);
	}
	const int n_extra = extra ? (int)extra->size() : 0;
	for (int s = 0; s < starts + n_extra; s++) {
		double x[NMAX];
		for (int k = 0; k < P.m; k++) {
			if (s >= starts) {
				x[k] = (*extra)[(size_t)(s - starts)].q[k];
				continue;
			}
			const double u = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
			x[k] = P.lo[k] +
			       (P.hi[k] - P.lo[k]) * (strata[(size_t)k * starts + s] + u) / starts;
		}
		P.ev.valid = false;
		evaluate(P, x);
		for (int k = 0; k < P.npairs; k++)
			P.sigma[k] = P.ev.w[k] >= 0 ? 1.0 : -1.0;
		P.wsigma = P.ev.mu >= 0 ? 1.0 : -1.0;
		if (P.mode == MAXIMISE) {
			double fsum = 0.0;
			for (int k = 0; k < P.m; k++) {
				P.sgn[k] = P.ev.c[k].value() >= 0 ? 1.0 : -1.0;
				fsum += P.ev.c[k].value();
			}
			P.sgn[NMAX] = fsum >= 0 ? 1.0 : -1.0;
		}
		bool ok = solve(P, x, false);
		if (!ok)
			continue;
		if (P.mode == MAXIMISE) {
			// re-fix the term signs from the result until they agree (max |.| = max
			// over sign patterns of the smooth sums)
			for (int it = 0; it < 4; it++) {
				P.ev.valid = false;
				evaluate(P, x);
				bool change = false;
				double fsum = 0.0;
				for (int k = 0; k < P.m; k++) {
					const double sg = P.ev.c[k].value() >= 0 ? 1.0 : -1.0;
					fsum += P.ev.c[k].value();
					if (P.cfg->metric == HC_METRIC_WORST && sg != P.sgn[k] &&
					    std::fabs(P.ev.c[k].value()) > 1e-12) {
						P.sgn[k] = sg;
						change = true;
					}
				}
				const double sg = fsum >= 0 ? 1.0 : -1.0;
				if (P.cfg->metric == HC_METRIC_PATENT && sg != P.sgn[NMAX]) {
					P.sgn[NMAX] = sg;
					change = true;
				}
				if (!change)
					break;
				double y[NMAX];
				std::copy(x, x + P.m, y);
				if (solve(P, y, false))
					std::copy(y, y + P.m, x);
			}
		}
		ok = solve(P, x, true);
		if (!ok)
			continue;
		add_solution(P, x, found);
	}
	return found;
}

// The end link's value for the second reading: v + pi, or v - pi where + pi leaves the limits
// (without limits: towards 0).
double turn_of(const struct hc_joint &j, double v)
{
	if (!std::isfinite(j.min) && !std::isfinite(j.max))
		return v <= 0 ? v + M_PI : v - M_PI;
	if (!std::isfinite(j.max))
		return v - M_PI >= j.min ? v - M_PI : v + M_PI;
	return v + M_PI <= j.max ? v + M_PI : v - M_PI;
}

// The last joint: the end-link angle (x of the last frame against base x) 0 when the turn
// allows it, else the nearest value that does; the 180-degree turn (q_n + pi or q_n - pi) inside
// the limits too, in *turned (the SCARA planner's rule). false when the range is narrower than
// the turn.
bool choose_last(const Problem &P, double *q, double *turned)
{
	const struct hc_joint &j = P.r->joint[P.n - 1];
	double T[16];
	q[P.n - 1] = 0.0;
	hc_dh_fk(P.r, q, T);
	const double theta0 = std::atan2(T[1], T[0]);
	const double sz = T[10] >= 0 ? 1.0 : -1.0;
	const double target = -sz * theta0;
	if (!std::isfinite(j.min) || !std::isfinite(j.max) || j.max - j.min >= 2 * M_PI) {
		const double v = hc_joint_wrap(&j, target);
		q[P.n - 1] = v;
		*turned = turn_of(j, v);
		return true;
	}
	if (j.max - j.min < M_PI - 1e-12)
		return false;
	// admissible set with the turn: [min, max - pi] and [min + pi, max]
	const double iv[2][2] = {{j.min, j.max - M_PI}, {j.min + M_PI, j.max}};
	double best = 0.0, bestd = HUGE_VAL;
	int which = 0;
	for (int k = 0; k < 2; k++) {
		const auto &I = iv[k];
		// the representative of target nearest to the interval, then clamped into it
		double t =
		    target + 2 * M_PI * std::round((0.5 * (I[0] + I[1]) - target) / (2 * M_PI));
		const double c = std::min(std::max(t, I[0]), I[1]);
		const double d = std::fabs(std::remainder(c - target, 2 * M_PI));
		if (d < bestd - 1e-15) {
			bestd = d;
			best = c;
			which = k;
		}
	}
	q[P.n - 1] = best;
	*turned = which == 0 ? best + M_PI : best - M_PI;
	return true;
}

std::string fmt_limit(const struct hc_joint &j, double v)
{
	char b[64];
	if (j.type == HC_JOINT_REVOLUTE)
		std::snprintf(b, sizeof(b), "%g deg", v * 180.0 / M_PI);
	else
		std::snprintf(b, sizeof(b), "%g m", v);
	return b;
}

// Is the pose (evaluated in P.ev) an end of the axis? s cannot move to first order while the
// equalities hold: the gradient of s lies in the row space of the equalities' Jacobian.
bool at_axis_end(const Problem &P)
{
	Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 4, NMAX> A(P.neq, P.m);
	Eigen::Matrix<double, Eigen::Dynamic, 1, 0, NMAX, 1> g(P.m);
	double J[3 * NMAX], q[NMAX] = {0};
	std::copy(P.ev.x, P.ev.x + P.m, q);
	hc_robot_jacobian(P.r, q, J);
	for (int k = 0; k < P.m; k++) {
		g[k] = J[3 * k + (P.axis == HC_AXIS_X ? 0 : 1)];
		for (int e = 0; e < P.neq; e++)
			A(e, k) = P.ev.eq[e].derivatives()[k];
	}
	const double gn = g.norm();
	if (gn == 0.0)
		return true;
	// least-squares fit of g by the rows of A; the residual is s's free direction
	const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 4, 1> y =
	    A.transpose().colPivHouseholderQr().solve(g);
	return (A.transpose() * y - g).norm() < 1e-7 * gn;
}

// The pose evaluated in P.ev: is it singular (an elbow pair stretched or folded or on a reach
// boundary, the flange on the waist axis or at its singular direction, the wrist's axes
// parallel, an end of the axis), which margins are active (within ACTIVE_TOL: "active"), and
// the first that fails (by more than FEAS_TOL: "failed", when given).
bool describe(Problem &P, std::string *active, std::string *failed)
{
	bool singular = false;
	const double sm = std::sin(P.cfg->singularity_margin);
	auto add = [&](std::string *to, const std::string &s) {
		if (!to || (to == failed && !to->empty()))
			return;
		if (!to->empty())
			*to += ", ";
		*to += s;
	};
	auto num = [](double v) {
		char b[32];
		std::snprintf(b, sizeof(b), "%.3g", v);
		return std::string(b);
	};
	for (int k = 0; k < P.npairs; k++) {
		const auto jn = std::string("joints ") + P.r->joint[P.pair[k].i].name + "-" +
				P.r->joint[P.pair[k].j].name;
		const std::string m = "singularity margin (" + jn + ": |sin| >= sin " +
				      fmt_limit(P.r->joint[P.pair[k].j], P.cfg->singularity_margin);
		if (std::fabs(P.ev.w[k]) < 1e-6 ||
		    (P.ev.live[k] &&
		     (P.ev.rout[k].value() * P.lscale + P.cfg->reach_margin < 1e-9 ||
		      P.ev.rin[k].value() * P.lscale + P.cfg->reach_margin < 1e-9)))
			singular = true;
		if (P.use_sing && std::fabs(P.ev.sing[k].value()) < ACTIVE_TOL)
			add(active, m + ")");
		if (P.use_sing && P.ev.live[k] && std::fabs(P.ev.w[k]) < sm - FEAS_TOL)
			add(failed, m + ", here " + num(std::fabs(P.ev.w[k])) + ")");
		if (P.use_reach && std::fabs(P.ev.rout[k].value()) < ACTIVE_TOL)
			add(active, "reach margin from full reach (" + jn + ")");
		if (P.use_reach && std::fabs(P.ev.rin[k].value()) < ACTIVE_TOL)
			add(active, "reach margin from the inner hole (" + jn + ")");
		if (P.use_reach && P.ev.live[k] && P.ev.rout[k].value() < -FEAS_TOL)
			add(failed, "reach margin from full reach (" + jn + ")");
		if (P.use_reach && P.ev.live[k] && P.ev.rin[k].value() < -FEAS_TOL)
			add(failed, "reach margin from the inner hole (" + jn + ")");
	}
	if (P.waist) {
		const auto jn =
		    std::string("joints ") + P.r->joint[P.wk].name + "-" + P.r->joint[P.wn].name;
		const std::string m = "singularity margin (waist " + jn + ": |sin| >= sin " +
				      fmt_limit(P.r->joint[P.wn], P.cfg->singularity_margin);
		if (std::fabs(P.ev.mu) < 1e-6)
			singular = true;
		if (P.use_sing && std::fabs(P.ev.wsing.value()) < ACTIVE_TOL)
			add(active, m + ")");
		if (P.use_sing && std::fabs(P.ev.mu) < sm - FEAS_TOL)
			add(failed, m + ", here " + num(std::fabs(P.ev.mu)) + ")");
		const std::string d = "reach margin from the waist's singular set (" + jn + ")";
		if (P.use_reach && std::fabs(P.ev.wreach.value()) < ACTIVE_TOL)
			add(active, d);
		if (P.use_reach && P.ev.wreach.value() < -FEAS_TOL)
			add(failed, d);
	}
	if (P.wrist) {
		const auto jn =
		    std::string("joints ") + P.r->joint[P.wa].name + "-" + P.r->joint[P.wb].name;
		const std::string m = "singularity margin (wrist " + jn + ": |sin| >= sin " +
				      fmt_limit(P.r->joint[P.wb], P.cfg->singularity_margin);
		if (P.ev.wrs.value() + sm < 1e-6)
			singular = true;
		if (P.use_sing && std::fabs(P.ev.wrs.value()) < ACTIVE_TOL)
			add(active, m + ")");
		if (P.use_sing && P.ev.wrs.value() < -FEAS_TOL)
			add(failed, m + ", here " + num(P.ev.wrs.value() + sm) + ")");
	}
	if (at_axis_end(P)) {
		singular = true;
		add(active,
		    "reach boundary along the axis (singular: the admissible set folds back)");
	}
	return singular;
}

void fill_station(Problem &P, const Local &l, struct hc_station *st)
{
	std::memset(st, 0, sizeof(*st));
	std::copy(l.q, l.q + P.m, st->q);
	choose_last(P, st->q, &st->q_turned);
	std::copy(l.sigma, l.sigma + P.npairs, P.sigma);
	P.wsigma = l.wsigma;
	P.ev.valid = false;
	evaluate(P, st->q);
	st->s = P.axis == HC_AXIS_X ? P.ev.p[0] : P.ev.p[1];
	st->elbow = 0;
	st->error = l.error;
	std::string why;
	auto add = [&](const std::string &s) {
		if (!why.empty())
			why += ", ";
		why += s;
	};
	st->singular = describe(P, &why, nullptr);
	for (int k = 0; k < P.m; k++) {
		if (!P.limited[k])
			continue;
		const auto jn = std::string("joint ") + P.r->joint[k].name;
		const double sc = P.r->joint[k].type == HC_JOINT_REVOLUTE ? 1.0 : P.lscale;
		if (std::fabs(st->q[k] - P.lo[k]) < ACTIVE_TOL * sc)
			add(jn + " lower limit " + fmt_limit(P.r->joint[k], P.lo[k]));
		if (std::fabs(st->q[k] - P.hi[k]) < ACTIVE_TOL * sc)
			add(jn + " upper limit " + fmt_limit(P.r->joint[k], P.hi[k]));
	}
	if (why.empty()) {
		double esum = 0.0;
		for (int k = 0; k < P.m; k++)
			esum += P.r->joint[k].error;
		if (st->error <= 1e-9 * esum * P.lscale + 1e-15)
			why = st->singular ? "zero of the axis error (singular pose)"
					   : "zero of the axis error";
		else
			why = "stationary point of the axis error";
	}
	std::snprintf(st->decided_by, sizeof(st->decided_by), "%s", why.c_str());
}

// --- The six-joint class: the station set as curves, enumerated rather than searched ---
//
// For a 6R chain with joints 2 and 3 parallel (alpha2 = 0), joint 2 across joint 1
// (sin alpha1 != 0, a2 != 0) and sin alpha4, sin alpha5 != 0 (docs/planner-chain.md, "The
// six-joint class"), every station (flange on the axis at the height, joint 6's axis vertical)
// is fixed by t = phi2 + phi3 (phi_i = theta_i + q_i) and four bits: the sign sigma of joint 6's
// axis, the wrist branch b (the sign of phi5), the shoulder branch c (phi2 = asin or pi - asin)
// and the half axis (q1, up to pi). Given t, joint 6's axis fixes phi5 (a cosine) and then phi4
// (an angle in the plane); the flange then lies, in joint 1's frame, on a circle of phi2, whose
// height fixes sin phi2, and the flange's direction about the waist fixes q1. So the station
// set is 16 curves of one angle each, and the planner scans them all, refines every point where
// a limit or margin starts or stops holding by bisection and every extremum of the error by
// golden section: every branch at every station is visited, whatever the seed.

bool arm_class(const struct hc_robot *r)
{
	if (r->n_joints != 6)
		return false;
	for (int k = 0; k < 6; k++)
		if (r->joint[k].type != HC_JOINT_REVOLUTE)
			return false;
	const struct hc_joint *J = r->joint;
	return std::fabs(std::sin(J[1].alpha)) < 1e-12 && std::cos(J[1].alpha) > 0 &&
	       std::fabs(std::sin(J[0].alpha)) > 1e-6 && std::fabs(J[1].a) > 1e-9 &&
	       std::fabs(std::sin(J[3].alpha)) > 1e-6 && std::fabs(std::sin(J[4].alpha)) > 1e-6;
}

// The station pose at t on branch br (bit 0: sigma, 1: b, 2: c): q[1..4] (q[0], q[5] = 0),
// the flange's distance rho from the waist axis and its direction ang about it at phi1 = 0.
// false where the branch does not exist at t.
bool arm_point(const struct hc_robot *r, const hc::DhModel &M, double h, double t, int br,
	       double *q, double *rho, double *ang, double *cph, double *sph)
{
	const struct hc_joint *J = r->joint;
	const double sigma = br & 1 ? -1.0 : 1.0, b = br & 2 ? -1.0 : 1.0;
	const bool c = !(br & 4);
	const double ca1 = M.ca[0], sa1 = M.sa[0], ca3 = M.ca[2], sa3 = M.sa[2];
	const double ca4 = M.ca[3], sa4 = M.sa[3], ca5 = M.ca[4], sa5 = M.sa[4];
	const double ct = std::cos(t), st = std::sin(t);
	// joint 6's axis in frame 1 is sigma Rx(-alpha1) e_z = sigma (0, sa1, ca1); in frame 3,
	// w = sigma Rx(-alpha3) Rz(-t) (0, sa1, ca1)
	const double g1 = sa1 * ct, g2 = ca1;
	const double w0 = sigma * sa1 * st, w1 = sigma * (ca3 * g1 + sa3 * g2),
		     w2 = sigma * (-sa3 * g1 + ca3 * g2);
	// Rz(phi4) Rx(alpha4) Rz(phi5) Rx(alpha5) e_z = w: the z row gives cos phi5
	double c5 = (ca4 * ca5 - w2) / (sa4 * sa5);
	if (!(std::fabs(c5) <= 1.0 + 1e-12))
		return false;
	c5 = std::min(1.0, std::max(-1.0, c5));
	const double phi5 = b * std::acos(c5), s5 = b * std::sqrt(std::max(0.0, 1.0 - c5 * c5));
	const double vx = sa5 * s5, vy = -ca4 * sa5 * c5 - sa4 * ca5,
		     vz = -sa4 * sa5 * c5 + ca4 * ca5;
	// phi4 turns (vx, vy) onto (w0, w1), two vectors of the same length
	const double nv = vx * vx + vy * vy;
	const double c4 = nv > 0 ? (w0 * vx + w1 * vy) / nv : 1.0;
	const double s4 = nv > 0 ? (w1 * vx - w0 * vy) / nv : 0.0;
	const double phi4 = std::atan2(s4, c4);
	// the flange in frame 3: Rz(phi4) [(a4, 0, d4) + Rx(alpha4) Rz(phi5) (a5, 0, d5) + d6 v]
	const double ax = J[4].a * c5, ay = J[4].a * s5, az = J[4].d;
	const double px = J[3].a + ax + J[5].d * vx, py = ca4 * ay - sa4 * az + J[5].d * vy,
		     pz = J[3].d + sa4 * ay + ca4 * az + J[5].d * vz;
	const double f0 = c4 * px - s4 * py, f1 = s4 * px + c4 * py, f2 = pz;
	// in frame 1 without link 2: K = (a3 cos t, a3 sin t, d2 + d3) + Rz(t) Rx(alpha3) f
	const double e1 = ca3 * f1 - sa3 * f2, e2 = sa3 * f1 + ca3 * f2;
	const double K0 = J[2].a * ct + ct * f0 - st * e1, K1 = J[2].a * st + st * f0 + ct * e1,
		     K2 = J[1].d + J[2].d + e2;
	// the flange's height: d1 + sa1 (a2 sin phi2 + K1) + ca1 K2 = h
	double s2 = (h - J[0].d - sa1 * K1 - ca1 * K2) / (J[1].a * sa1);
	if (!(std::fabs(s2) <= 1.0 + 1e-12))
		return false;
	s2 = std::min(1.0, std::max(-1.0, s2));
	const double phi2 = c ? std::asin(s2) : M_PI - std::asin(s2);
	const double c2 = (c ? 1.0 : -1.0) * std::sqrt(std::max(0.0, 1.0 - s2 * s2));
	const double F0 = J[0].a + J[1].a * c2 + K0;
	const double F1 = ca1 * (J[1].a * s2 + K1) - sa1 * K2;
	*rho = std::hypot(F0, F1);
	*ang = std::atan2(F1, F0);
	q[0] = 0.0;
	q[1] = phi2 - J[1].theta;
	q[2] = t - phi2 - J[2].theta;
	q[3] = phi4 - J[3].theta;
	q[4] = phi5 - J[4].theta;
	q[5] = 0.0;
	// the joints' cosines and sines; for joint 1 those of ang (arm_eval turns it onto the axis)
	cph[0] = *rho > 0 ? F0 / *rho : 1.0, sph[0] = *rho > 0 ? F1 / *rho : 0.0;
	cph[1] = c2, sph[1] = s2;
	cph[2] = ct * c2 + st * s2, sph[2] = st * c2 - ct * s2; // t - phi2
	cph[3] = c4, sph[3] = s4;
	cph[4] = c5, sph[4] = s5;
	cph[5] = std::cos(M.theta[5]), sph[5] = std::sin(M.theta[5]);
	return true;
}

// The representative of a revolute joint's value inside its limits nearest to 0 (so a joint
// of +-360 deg reports 30 deg rather than -330), or q itself when none is.
double representative(const struct hc_joint &j, double q)
{
	if (j.type != HC_JOINT_REVOLUTE)
		return q;
	const double r = std::remainder(q, 2 * M_PI);
	double best = q, bd = HUGE_VAL;
	for (int k = -2; k <= 2; k++) {
		const double v = r + 2 * M_PI * k;
		if (v >= j.min && v <= j.max && std::fabs(v) < bd) {
			best = v;
			bd = std::fabs(v);
		}
	}
	return bd < HUGE_VAL ? best : hc_joint_wrap(&j, q);
}

// Margins, the limits of joints 2..m and the error at q, in double precision (the same terms
// as evaluate()). w gets each pair's signed sine, *mu the waist's.
bool margins_ok(const Problem &P, const double *q, const hc::DhFrames<double> &f, double *err,
		double *w, double *mu)
{
	const Eigen::Vector3d p = hc::dh_flange(P.r, f);
	const Eigen::Vector3d pm = p + P.head_h * f.R[P.n - 1].col(2);
	const double L = P.lscale;
	double sum = 0.0, asum = 0.0, sq = 0.0;
	for (int k = 0; k < P.m; k++) {
		const Eigen::Vector3d col = hc::dh_column(P.r, f, k, pm);
		const double c = (P.axis == HC_AXIS_X ? col[0] : col[1]) * P.r->joint[k].error;
		sum += c;
		asum += std::fabs(c);
		sq += c * c;
	}
	*err = P.cfg->metric == HC_METRIC_PATENT  ? std::fabs(sum)
	       : P.cfg->metric == HC_METRIC_WORST ? asum
						  : std::sqrt(sq);
	const double sm = std::sin(P.cfg->singularity_margin);
	bool ok = true;
	for (int k = 0; k < P.npairs; k++) {
		const int i = P.pair[k].i, j = P.pair[k].j;
		const Eigen::Vector3d zh = f.R[j].col(2);
		const Eigen::Vector3d v1 = f.o[j] - f.o[i], v2 = p - f.o[j];
		const Eigen::Vector3d u1 = v1 - zh * zh.dot(v1), u2 = v2 - zh * zh.dot(v2);
		const double n1 = u1.norm(), n2 = u2.norm();
		w[k] = 0.0;
		if (!(n1 > 1e-12 * L && n2 > 1e-12 * L))
			continue;
		w[k] = u1.cross(u2).dot(zh) / (n1 * n2);
		const double ns = (u1 + u2).norm();
		if (P.use_sing && std::fabs(w[k]) < sm)
			ok = false;
		if (P.use_reach && ((n1 + n2) - ns < P.cfg->reach_margin ||
				    ns - std::fabs(n1 - n2) < P.cfg->reach_margin))
			ok = false;
	}
	*mu = 1.0;
	if (P.waist) {
		const Eigen::Vector3d zw = f.R[P.wk].col(2), nz = f.R[P.wn].col(2),
				      v = p - f.o[P.wk];
		const Eigen::Vector3d rr = v - zw * zw.dot(v);
		const double nr = rr.norm();
		const double un = rr.cross(nz).dot(zw);
		*mu = nr > 1e-12 * L ? un / nr : 0.0;
		if (P.use_sing && std::fabs(*mu) < sm)
			ok = false;
		if (P.use_reach && std::fabs(un) < P.cfg->reach_margin)
			ok = false;
	}
	if (P.wrist && P.use_sing && f.R[P.wa].col(2).cross(f.R[P.wb].col(2)).norm() < sm)
		ok = false;
	for (int k = 1; k < P.m && P.use_limits; k++)
		if (P.limited[k] && !hc_joint_admissible(&P.r->joint[k], q[k], 0.0))
			ok = false;
	return ok;
}

struct ArmPt {
	bool ex, ok; // the branch exists at t; margins and joints 2..m hold
	double q[NMAX], ang, err, w[NMAX], mu;
};

void arm_eval(const Problem &P, double t, int br, ArmPt &a)
{
	double rho, cph[NMAX], sph[NMAX];
	a.ex = arm_point(P.r, P.model, P.cfg->height, t, br, a.q, &rho, &a.ang, cph, sph);
	a.ok = false;
	if (!a.ex)
		return;
	// the error along the axis needs the arm turned onto it (either half: the same error):
	// phi1 = target - ang
	const double target = P.axis == HC_AXIS_X ? 0.0 : M_PI / 2;
	a.q[0] = target - a.ang - P.r->joint[0].theta;
	const double ca = cph[0], sa = sph[0];
	const double cT = P.axis == HC_AXIS_X ? 1.0 : 0.0, sT = P.axis == HC_AXIS_X ? 0.0 : 1.0;
	cph[0] = cT * ca + sT * sa;
	sph[0] = sT * ca - cT * sa;
	hc::DhFrames<double> f;
	hc::dh_frames_cs(P.model, cph, sph, nullptr, f);
	a.ok = margins_ok(P, a.q, f, &a.err, a.w, &a.mu);
}

// q1 putting the flange on the half axis `half` (+1, -1), its representative in the limits.
double arm_q1(const Problem &P, const ArmPt &a, int half)
{
	const double target =
	    P.axis == HC_AXIS_X ? (half > 0 ? 0.0 : M_PI) : (half > 0 ? M_PI / 2 : -M_PI / 2);
	return representative(P.r->joint[0], target - a.ang - P.r->joint[0].theta);
}

bool arm_admissible(const Problem &P, const ArmPt &a, int half)
{
	if (!a.ex || !a.ok)
		return false;
	return !P.use_limits || !P.limited[0] ||
	       hc_joint_admissible(&P.r->joint[0], arm_q1(P, a, half), 0.0);
}

constexpr int ARM_GRID = 512;	    // samples of t per curve
constexpr double ARM_T_TOL = 1e-13; // rad: refinement of boundaries in t
constexpr double ARM_X_TOL = 1e-9;  // rad: of extrema (flat there, or a kink of the metric)

void arm_sweep(const Problem &P, std::vector<Local> &out)
{
	const int N = ARM_GRID;
	const double h = 2 * M_PI / N;
	std::vector<ArmPt> g((size_t)N);
	auto tk = [&](int k) { return -M_PI + h * k; };
	for (int br = 0; br < 8; br++) {
		for (int k = 0; k < N; k++)
			arm_eval(P, tk(k), br, g[(size_t)k]);
		for (int half = 1; half >= -1; half -= 2) {
			auto adm = [&](const ArmPt &a) { return arm_admissible(P, a, half); };
			auto keep = [&](const ArmPt &a) {
				Local l;
				std::fill(l.q, l.q + NMAX, 0.0);
				l.q[0] = arm_q1(P, a, half);
				for (int k = 1; k < P.m; k++)
					l.q[k] = representative(P.r->joint[k], a.q[k]);
				for (int k = 0; k < P.npairs; k++)
					l.sigma[k] = a.w[k] >= 0 ? 1.0 : -1.0;
				l.wsigma = a.mu >= 0 ? 1.0 : -1.0;
				l.error = a.err;
				out.push_back(l);
			};
			// golden section for the least (sgn = 1) or largest (-1) error on [lo, hi],
			// inadmissible points counting as worse than any
			auto golden = [&](double lo, double hi, double sgn) {
				const double r = 0.5 * (std::sqrt(5.0) - 1.0);
				ArmPt a1, a2;
				auto val = [&](double t, ArmPt &a) {
					arm_eval(P, t, br, a);
					return adm(a) ? sgn * a.err : HUGE_VAL;
				};
				double x1 = hi - r * (hi - lo), x2 = lo + r * (hi - lo);
				double f1 = val(x1, a1), f2 = val(x2, a2);
				while (hi - lo > ARM_X_TOL) {
					if (f1 <= f2) {
						hi = x2;
						x2 = x1;
						f2 = f1;
						a2 = a1;
						x1 = hi - r * (hi - lo);
						f1 = val(x1, a1);
					} else {
						lo = x1;
						x1 = x2;
						f1 = f2;
						a1 = a2;
						x2 = lo + r * (hi - lo);
						f2 = val(x2, a2);
					}
				}
				const ArmPt &a = f1 <= f2 ? a1 : a2;
				if (adm(a))
					keep(a);
			};
			std::vector<char> ok((size_t)N);
			int n_ok = 0;
			for (int k = 0; k < N; k++)
				n_ok += ok[(size_t)k] = adm(g[(size_t)k]);
			if (n_ok == 0)
				continue;
			auto at = [&](int k) -> const ArmPt & {
				return g[(size_t)((k % N + N) % N)];
			};
			auto okk = [&](int k) { return ok[(size_t)((k % N + N) % N)] != 0; };
			for (int k = 0; k < N; k++) {
				// a limit or margin starts or stops holding between k and k + 1
				if (okk(k) != okk(k + 1)) {
					double in = tk(k), outt = tk(k) + h;
					if (!okk(k))
						std::swap(in, outt);
					for (int it = 0;
					     it < 60 && std::fabs(outt - in) > ARM_T_TOL; it++) {
						const double mid = 0.5 * (in + outt);
						ArmPt a;
						arm_eval(P, mid, br, a);
						(adm(a) ? in : outt) = mid;
					}
					ArmPt a;
					arm_eval(P, in, br, a);
					if (adm(a))
						keep(a);
					// an extremum between the end and the next sample inside
					const double next = okk(k) ? tk(k) - h : tk(k) + 2 * h;
					if (okk(k) ? okk(k - 1) : okk(k + 2)) {
						golden(std::min(in, next), std::max(in, next), 1.0);
						golden(std::min(in, next), std::max(in, next),
						       -1.0);
					}
				}
				if (!okk(k - 1) || !okk(k) || !okk(k + 1))
					continue;
				const double e0 = at(k - 1).err, e1 = at(k).err, e2 = at(k + 1).err;
				if (e1 <= e0 && e1 <= e2)
					golden(tk(k) - h, tk(k) + h, 1.0);
				if (e1 >= e0 && e1 >= e2)
					golden(tk(k) - h, tk(k) + h, -1.0);
			}
		}
	}
	for (auto &l : out)
		l.error = metric_at(P, l.q);
}

bool structurally_vertical(const struct hc_robot *r, std::mt19937_64 &rng)
{
	for (int t = 0; t < 8; t++) {
		double q[NMAX], T[16];
		for (int k = 0; k < r->n_joints; k++)
			q[k] = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
		hc_dh_fk(r, q, T);
		if (std::hypot(T[8], T[9]) > 1e-12)
			return false;
	}
	return true;
}

// Elbow pairs: revolute j (not the last: its u2 is zero) parallel to the nearest previous
// revolute i, with non-zero u1 and u2 somewhere.
void find_pairs(Problem &P, std::mt19937_64 &rng)
{
	P.npairs = 0;
	const struct hc_robot *r = P.r;
	for (int j = 1; j < P.n; j++) {
		if (r->joint[j].type != HC_JOINT_REVOLUTE)
			continue;
		int i = j - 1;
		while (i >= 0 && r->joint[i].type != HC_JOINT_REVOLUTE)
			i--;
		if (i < 0)
			continue;
		bool parallel = true, live = false;
		for (int t = 0; t < 8; t++) {
			double q[NMAX], z[3 * (NMAX + 1)], o[3 * (NMAX + 1)], p[3];
			for (int k = 0; k < P.n; k++)
				q[k] = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng) *
				       (r->joint[k].type == HC_JOINT_REVOLUTE ? 1.0 : 0.1);
			hc_dh_axes(r, q, z, o);
			hc_robot_flange(r, q, p);
			const Eigen::Map<Eigen::Vector3d> zi(z + 3 * i), zj(z + 3 * j);
			const Eigen::Map<Eigen::Vector3d> oi(o + 3 * i), oj(o + 3 * j);
			if (zi.cross(zj).norm() > 1e-9)
				parallel = false;
			const Eigen::Vector3d v1 = oj - oi,
					      v2 = Eigen::Vector3d(p[0], p[1], p[2]) - oj;
			const Eigen::Vector3d u1 = v1 - zj * zj.dot(v1), u2 = v2 - zj * zj.dot(v2);
			if (u1.norm() > 1e-9 * P.lscale && u2.norm() > 1e-9 * P.lscale)
				live = true;
		}
		if (parallel && live)
			P.pair[P.npairs++] = Pair{i, j};
	}
}

// Is joint k's axis the base z line at every pose (a waist: turning it turns the whole arm)?
bool on_base_z(const struct hc_robot *r, int k, std::mt19937_64 &rng)
{
	if (r->joint[k].type != HC_JOINT_REVOLUTE)
		return false;
	for (int t = 0; t < 4; t++) {
		double q[NMAX], z[3 * (NMAX + 1)], o[3 * (NMAX + 1)];
		for (int i = 0; i < r->n_joints; i++)
			q[i] = std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
		hc_dh_axes(r, q, z, o);
		if (std::hypot(z[3 * k], z[3 * k + 1]) > 1e-12 ||
		    std::hypot(o[3 * k], o[3 * k + 1]) > 1e-12)
			return false;
	}
	return true;
}

// The waist and its shoulder: the first revolute joint about the base z line, and the next
// revolute joint, when its axis is perpendicular to the waist's at every pose (a six-joint
// arm; a SCARA's next joint is parallel and has its elbow pair instead).
void find_waist(Problem &P, std::mt19937_64 &rng)
{
	const struct hc_robot *r = P.r;
	P.waist = false;
	for (int k = 0; k < P.m; k++) {
		if (!on_base_z(r, k, rng))
			continue;
		int j = k + 1;
		while (j < P.m && r->joint[j].type != HC_JOINT_REVOLUTE)
			j++;
		if (j >= P.m)
			return;
		bool perp = true;
		for (int t = 0; t < 8 && perp; t++) {
			double q[NMAX], z[3 * (NMAX + 1)], o[3 * (NMAX + 1)];
			for (int i = 0; i < P.n; i++)
				q[i] = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
			hc_dh_axes(r, q, z, o);
			const Eigen::Map<Eigen::Vector3d> zk(z + 3 * k), zj(z + 3 * j);
			perp = std::fabs(zk.dot(zj)) < 1e-9;
		}
		if (perp) {
			P.waist = true;
			P.wk = k;
			P.wn = j;
		}
		return;
	}
}

// The wrist: the end link (joint n) and joint n-2, both revolute, when their axes are not
// parallel by construction (a six-joint arm's joints 4 and 6; a SCARA's are). Where they turn
// parallel the wrist is singular: joint n-2 and the end link then turn the head alike.
void find_wrist(Problem &P, std::mt19937_64 &rng)
{
	const struct hc_robot *r = P.r;
	P.wrist = false;
	const int a = P.n - 3, b = P.n - 1;
	if (a < 0 || r->joint[a].type != HC_JOINT_REVOLUTE)
		return;
	for (int t = 0; t < 8 && !P.wrist; t++) {
		double q[NMAX], z[3 * (NMAX + 1)], o[3 * (NMAX + 1)];
		for (int i = 0; i < P.n; i++)
			q[i] = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
		hc_dh_axes(r, q, z, o);
		const Eigen::Map<Eigen::Vector3d> za(z + 3 * a), zb(z + 3 * b);
		P.wrist = za.cross(zb).norm() > 1e-9;
	}
	P.wa = a;
	P.wb = b;
}

void set_bounds(Problem &P)
{
	for (int k = 0; k < P.m; k++) {
		const struct hc_joint &j = P.r->joint[k];
		const bool fin = std::isfinite(j.min) && std::isfinite(j.max);
		P.limited[k] = P.use_limits && fin;
		if (j.type == HC_JOINT_REVOLUTE) {
			if (P.limited[k]) {
				P.lo[k] = j.min;
				P.hi[k] = j.max;
			} else {
				P.lo[k] = -M_PI;
				P.hi[k] = M_PI;
			}
		} else {
			const double wide = 2 * P.lscale + std::fabs(P.cfg->height) + 1.0;
			P.lo[k] = P.use_limits && std::isfinite(j.min) ? j.min : -wide;
			P.hi[k] = P.use_limits && std::isfinite(j.max) ? j.max : wide;
			P.limited[k] =
			    P.use_limits && (std::isfinite(j.min) || std::isfinite(j.max));
		}
	}
}

int configure(Problem &P, const struct hc_robot *r, const struct hc_planner_cfg *cfg,
	      enum hc_axis axis, unsigned seed)
{
	P.r = r;
	P.cfg = cfg;
	P.axis = axis;
	P.n = r->n_joints;
	P.m = P.n - 1;
	P.head_h = hc_robot_head_height(r);
	double L = 0.0, esum = 0.0;
	for (int k = 0; k < P.n; k++)
		L += std::fabs(r->joint[k].a) + std::fabs(r->joint[k].d);
	P.lscale = std::max(L, 1e-3);
	for (int k = 0; k < P.m; k++)
		esum +=
		    r->joint[k].error * (r->joint[k].type == HC_JOINT_REVOLUTE ? P.lscale : 1.0);
	P.escale = esum > 0 ? esum : 1.0;
	P.use_limits = P.use_sing = P.use_reach = true;
	std::mt19937_64 rng(seed ^ 0x5bd1e995u);
	P.vertical = !structurally_vertical(r, rng);
	P.neq = P.vertical ? 4 : 2;
	find_pairs(P, rng);
	find_waist(P, rng);
	find_wrist(P, rng);
	P.arm = arm_class(r);
	hc::dh_model(r, P.model);
	return 0;
}

void apply_flags(Problem &P, bool limits, bool sing, bool reach)
{
	P.use_limits = limits;
	P.use_sing = sing && P.cfg->singularity_margin > 0 && (P.npairs > 0 || P.waist || P.wrist);
	P.use_reach = reach && P.cfg->reach_margin > 0 && (P.npairs > 0 || P.waist);
	set_bounds(P);
}

void set_mode(Problem &P, Mode mode)
{
	P.mode = mode;
	P.nt = 0;
	if (mode == MINIMISE)
		P.nt = P.cfg->metric == HC_METRIC_PATENT  ? 1
		       : P.cfg->metric == HC_METRIC_WORST ? P.m
							  : 0;
}

// A revolute joint whose axis is the base z line turns the whole arm about it: a half turn
// maps a station at s onto one at -s on the same axis with the same error. Every local
// minimum's half-turned image is solved too, so the other half axis is never missed.
void add_half_turns(Problem &P, std::vector<Local> &found)
{
	std::mt19937_64 rng(7);
	int base[NMAX], nb = 0;
	for (int k = 0; k < P.m; k++) {
		if (P.r->joint[k].type != HC_JOINT_REVOLUTE)
			continue;
		bool on = true;
		for (int t = 0; t < 4 && on; t++) {
			double q[NMAX], z[3 * (NMAX + 1)], o[3 * (NMAX + 1)];
			for (int i = 0; i < P.n; i++)
				q[i] = std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
			hc_dh_axes(P.r, q, z, o);
			on = std::hypot(z[3 * k], z[3 * k + 1]) < 1e-12 &&
			     std::hypot(o[3 * k], o[3 * k + 1]) < 1e-12;
		}
		if (on)
			base[nb++] = k;
	}
	const size_t n0 = found.size();
	for (int b = 0; b < nb; b++)
		for (size_t i = 0; i < n0; i++) {
			double x[NMAX];
			const int k = base[b];
			std::copy(found[i].q, found[i].q + P.m, x);
			double v = x[k] + M_PI;
			if (v > P.hi[k])
				v -= 2 * M_PI;
			if (v < P.lo[k] || v > P.hi[k])
				continue;
			x[k] = v;
			std::copy(found[i].sigma, found[i].sigma + P.npairs, P.sigma);
			P.wsigma = found[i].wsigma;
			if (!solve(P, x, true))
				continue;
			add_solution(P, x, found);
		}
}

// Is any pose admissible under the flags P has now?
bool any_admissible(Problem &P, int starts, unsigned seed)
{
	set_mode(P, MINIMISE);
	if (P.arm) {
		std::vector<Local> c;
		arm_sweep(P, c);
		if (!c.empty())
			return true;
		if (P.use_sing && P.use_reach && P.waist && P.wrist)
			return false;
		// else the singular continua, which the curves only cross at points (plan_chain)
	}
	return !multistart(P, starts, seed).empty();
}

bool feasible_with(Problem &P, bool limits, bool sing, bool reach, int starts, unsigned seed)
{
	apply_flags(P, limits, sing, reach);
	return any_admissible(P, starts, seed);
}

// Why nothing admissible meets the axis: relax the constraint families in turn.
void diagnose(Problem &P, int starts, unsigned seed, char *reason, size_t len)
{
	const double h = P.cfg->height;
	const char *axn = hc_axis_name(P.axis);
	const char *vert = P.vertical ? " with the end-link axis vertical" : "";
	if (!feasible_with(P, false, false, false, starts, seed)) {
		std::snprintf(reason, len,
			      "the %s axis at height %g m lies outside the arm's reach%s, whatever "
			      "the joint limits",
			      axn, h, vert);
		return;
	}
	if (!feasible_with(P, true, false, false, starts, seed)) {
		std::string names;
		for (int k = 0; k < P.m; k++) {
			const struct hc_joint &j = P.r->joint[k];
			if (!std::isfinite(j.min) && !std::isfinite(j.max))
				continue;
			// relax only joint k
			const double lo = j.min, hi = j.max;
			struct hc_robot rr = *P.r;
			rr.joint[k].min = -INFINITY;
			rr.joint[k].max = INFINITY;
			Problem Q = P;
			Q.r = &rr;
			apply_flags(Q, true, false, false);
			(void)lo;
			(void)hi;
			if (any_admissible(Q, starts, seed)) {
				if (!names.empty())
					names += " or ";
				names += std::string("joint ") + j.name;
			}
		}
		if (names.empty())
			std::snprintf(
			    reason, len,
			    "the joint limits together exclude the %s axis at height %g m%s "
			    "(no single joint's limits alone)",
			    axn, h, vert);
		else
			std::snprintf(reason, len,
				      "the limits of %s exclude the %s axis at height %g m%s "
				      "(freeing %s makes it reachable)",
				      names.c_str(), axn, h, vert,
				      names.find(" or ") == std::string::npos ? "them"
									      : "any one of them");
		return;
	}
	const bool sing = P.cfg->singularity_margin > 0 && (P.npairs > 0 || P.waist || P.wrist);
	const bool reach = P.cfg->reach_margin > 0 && (P.npairs > 0 || P.waist);
	const bool ok_sing = sing && feasible_with(P, true, true, false, starts, seed);
	const bool ok_reach = reach && feasible_with(P, true, false, true, starts, seed);
	if (sing && !ok_sing)
		std::snprintf(reason, len,
			      "the singularity margin (%g deg) excludes every pose on the %s axis "
			      "that the joint limits allow",
			      P.cfg->singularity_margin * 180.0 / M_PI, axn);
	else if (reach && !ok_reach)
		std::snprintf(reason, len,
			      "the reach margin (%g m) excludes every pose on the %s axis that the "
			      "joint limits allow",
			      P.cfg->reach_margin, axn);
	else
		std::snprintf(
		    reason, len,
		    "the singularity margin (%g deg) and the reach margin (%g m) together "
		    "exclude every pose on the %s axis that the joint limits allow",
		    P.cfg->singularity_margin * 180.0 / M_PI, P.cfg->reach_margin, axn);
}

// The robot as a DH chain: itself, or a SCARA rewritten into dh.
const struct hc_robot *as_chain(const struct hc_robot *rin, struct hc_robot *dh)
{
	if (rin->kind == HC_KIN_SCARA)
		hc_scara_as_dh(rin, dh);
	else
		*dh = *rin;
	return dh;
}

int plan_chain(const struct hc_robot *rin, const struct hc_planner_cfg *cfg, enum hc_axis axis,
	       struct hc_axis_plan *out, struct hc_error *err)
{
	struct hc_robot dh;
	const bool scara = rin->kind == HC_KIN_SCARA;
	const struct hc_robot *r = as_chain(rin, &dh);

	std::memset(out, 0, sizeof(*out));
	out->axis = axis;
	if (r->n_joints < 2 || r->n_joints > HC_MAX_JOINTS)
		return hc_error_set(err, -EINVAL, "planner: a chain needs 2 to %d joints, not %d",
				    HC_MAX_JOINTS, r->n_joints);
	if (r->joint[r->n_joints - 1].type != HC_JOINT_REVOLUTE)
		return hc_error_set(err, -EINVAL,
				    "planner: the last joint (%s) must be revolute: it turns the "
				    "end link 180 degrees",
				    r->joint[r->n_joints - 1].name);

	const int starts = cfg->starts > 0 ? cfg->starts : 24;
	const unsigned seed = (unsigned)cfg->seed;
	Problem P{};
	configure(P, r, cfg, axis, seed);

	const struct hc_joint &last = r->joint[r->n_joints - 1];
	if (std::isfinite(last.min) && std::isfinite(last.max) &&
	    last.max - last.min < M_PI - 1e-12) {
		out->reachable = 0;
		std::snprintf(out->reason, sizeof(out->reason),
			      "the limits of joint %s (the end link) are narrower than the "
			      "180-degree turn",
			      last.name);
		return 0;
	}

	apply_flags(P, true, true, true);
	set_mode(P, MINIMISE);
	std::vector<Local> best, cands;
	// without the waist and wrist margins (singularity and reach) the singular continua (the
	// flange on the waist axis: any q1; joints 4 and 6 aligned: any q4) and the poses near
	// them are stations too, which the curves only cross at points: the multistart searches
	// them as well
	const bool sweep_only = P.arm && P.use_sing && P.use_reach && P.waist && P.wrist;
	if (P.arm) {
		// every branch of every station, no starts (arm_sweep); distinct poses only
		arm_sweep(P, cands);
		for (const auto &l : cands)
			add_distinct(P, best, l);
	}
	if (!sweep_only) {
		std::vector<Local> ms = multistart(P, starts, seed);
		add_half_turns(P, ms);
		for (const auto &l : ms)
			add_distinct(P, best, l);
	}
	if (best.empty()) {
		out->reachable = 0;
		diagnose(P, starts, seed, out->reason, sizeof(out->reason));
		return 0;
	}
	out->reachable = 1;
	std::sort(best.begin(), best.end(),
		  [](const Local &a, const Local &b) { return a.error < b.error; });
	const double e0 = best.front().error;
	double esum = 0.0;
	for (int k = 0; k < P.m; k++)
		esum +=
		    r->joint[k].error * (r->joint[k].type == HC_JOINT_REVOLUTE ? P.lscale : 1.0);
	const double tie = std::max(1e-6 * e0, 1e-10 * esum + 1e-16);
	// the SCARA planner's order of preference among ties: positive half axis, elbow +1 (for
	// a chain: the first elbow pair's sine >= 0), larger |s|
	struct Tied {
		struct hc_station st;
		int branch;
	};
	std::vector<Tied> tied;
	for (const auto &l : best) {
		if (l.error > e0 + tie)
			break;
		Tied t;
		fill_station(P, l, &t.st);
		t.branch = P.npairs > 0 && P.ev.w[0] < 0 ? -1 : 1;
		if (scara)
			t.st.elbow = t.st.q[HC_Q3] >= 0 ? 1 : -1;
		tied.push_back(t);
	}
	std::stable_sort(tied.begin(), tied.end(), [](const Tied &a, const Tied &b) {
		const bool pa = a.st.s > 0, pb = b.st.s > 0;
		if (pa != pb)
			return pa;
		if (a.branch != b.branch)
			return a.branch > b.branch;
		return std::fabs(a.st.s) > std::fabs(b.st.s) + 1e-9;
	});
	for (const auto &t : tied)
		if (out->n_equivalent < HC_PLAN_MAX_EQUIV)
			out->equivalent[out->n_equivalent++] = t.st;
	out->n_equivalent_found = (int)tied.size();
	out->optimum = out->equivalent[0];

	set_mode(P, MAXIMISE);
	// the worst point: for the six-joint class the largest of the sweep's candidates (every
	// local maximum and boundary point); otherwise fresh starts, plus every local minimum
	// found above (they lie on every branch of the admissible set the first pass met)
	std::vector<Local> worst = sweep_only ? best : multistart(P, 2 * starts, seed + 1, &best);
	if (P.arm && !sweep_only)
		worst.insert(worst.end(), best.begin(), best.end());
	if (!worst.empty()) {
		const Local *w = &worst.front();
		for (const auto &l : worst)
			if (l.error > w->error)
				w = &l;
		fill_station(P, *w, &out->worst);
	} else {
		out->worst = out->optimum;
	}

	if (scara) {
		auto elbow = [](struct hc_station *st) { st->elbow = st->q[HC_Q3] >= 0 ? 1 : -1; };
		elbow(&out->worst);
	}
	out->has_analytic = 0;
	out->n_intervals = 0;
	return 0;
}

// --- One station near a given pose (hc_chain_station) ---

constexpr double CONT_STEP = 2e-3; // of the chain's length: continuation step along the axis

// Gauss-Newton with minimum-norm steps onto the equalities and s(q) = s: the nearest pose to x
// on the same branch. false when it does not converge (beyond the branch's end, a fold).
bool newton_to(Problem &P, double s, double *x)
{
	// fixed sizes, the unused rows and columns zero (an identity block in G)
	const int rows = P.neq + 1;
	for (int it = 0; it < 40; it++) {
		P.ev.valid = false;
		evaluate(P, x);
		Eigen::Matrix<double, 5, NMAX> A = Eigen::Matrix<double, 5, NMAX>::Zero();
		Eigen::Matrix<double, 5, 1> F = Eigen::Matrix<double, 5, 1>::Zero();
		for (int e = 0; e < rows; e++) {
			const AD &a = e < P.neq ? P.ev.eq[e] : P.ev.ps;
			const double sc = e < P.neq ? 1.0 : 1.0 / P.lscale;
			F[e] = (e < P.neq ? a.value() : a.value() - s) * sc;
			for (int k = 0; k < P.m; k++)
				A(e, k) = a.derivatives()[k] * sc;
		}
		if (F.cwiseAbs().maxCoeff() < 1e-14)
			return true;
		Eigen::Matrix<double, 5, 5> G = A * A.transpose();
		for (int e = 0; e < 5; e++)
			G(e, e) += e < rows ? 1e-14 : 1.0;
		const Eigen::Matrix<double, 5, 1> y = G.ldlt().solve(F);
		Eigen::Matrix<double, NMAX, 1> dx = A.transpose() * y;
		const double big = dx.cwiseAbs().maxCoeff();
		if (!std::isfinite(big))
			return false;
		if (big > 0.2)
			dx *= 0.2 / big; // a short step: stay on the branch
		for (int k = 0; k < P.m; k++)
			x[k] -= dx[k];
	}
	return false;
}

int chain_station(const struct hc_robot *rin, const struct hc_planner_cfg *cfg, enum hc_axis axis,
		  double s, const double *q_seed, struct hc_station *st, int *admissible, char *why,
		  size_t whylen)
{
	struct hc_robot dh;
	const bool scara = rin->kind == HC_KIN_SCARA;
	const struct hc_robot *r = as_chain(rin, &dh);
	auto say = [&](const std::string &m) {
		if (why && whylen)
			std::snprintf(why, whylen, "%s", m.c_str());
	};
	std::memset(st, 0, sizeof(*st));
	*admissible = 0;
	say("");
	if (r->n_joints < 2 || r->n_joints > HC_MAX_JOINTS ||
	    r->joint[r->n_joints - 1].type != HC_JOINT_REVOLUTE || !std::isfinite(s))
		return -EINVAL;
	Problem P{};
	configure(P, r, cfg, axis, (unsigned)cfg->seed);
	apply_flags(P, true, true, true);
	set_mode(P, MINIMISE);

	double x[NMAX] = {0};
	std::copy(q_seed, q_seed + P.m, x);
	P.ev.valid = false;
	evaluate(P, x);
	for (int k = 0; k < P.npairs; k++)
		P.sigma[k] = P.ev.w[k] >= 0 ? 1.0 : -1.0;
	P.wsigma = P.ev.mu >= 0 ? 1.0 : -1.0;
	// continuation from the seed's own coordinate to s, in short steps, each solved from the
	// last: the pose stays on the seed's branch
	const double s0 = P.ev.ps.value(), step = CONT_STEP * P.lscale;
	if (!newton_to(P, s0, x)) {
		say("the seed pose cannot be put on the " + std::string(hc_axis_name(axis)) +
		    " axis at the measuring height (is it a station of this robot?)");
		return -EDOM;
	}
	const int n = (int)std::ceil(std::fabs(s - s0) / step);
	double done = s0;
	for (int i = 1; i <= n; i++) {
		const double target = s0 + (s - s0) * i / n;
		double y[NMAX];
		std::copy(x, x + P.m, y);
		if (!newton_to(P, target, y)) {
			char b[HC_PLAN_TEXT_MAX];
			std::snprintf(
			    b, sizeof(b),
			    "s = %.6f m is out of reach from the seed: its branch of the %s "
			    "axis ends between s = %.6f and %.6f m",
			    s, hc_axis_name(axis), done, target);
			say(b);
			return -EDOM;
		}
		std::copy(y, y + P.m, x);
		done = target;
	}

	// the end link: the seed's end-link angle (the head turned as at the seed), its value
	// nearest the seed's; the second reading's value q +- pi inside the limits
	const struct hc_joint &last = r->joint[P.n - 1];
	double T[16], q[NMAX] = {0};
	std::copy(q_seed, q_seed + P.n, q);
	hc_dh_fk(r, q, T);
	const double theta_seed = std::atan2(T[1], T[0]);
	std::copy(x, x + P.m, q);
	q[P.n - 1] = 0.0;
	hc_dh_fk(r, q, T);
	const double sz = T[10] >= 0 ? 1.0 : -1.0, theta0 = std::atan2(T[1], T[0]);
	const double v = sz * (theta_seed - theta0);
	q[P.n - 1] = q_seed[P.n - 1] + std::remainder(v - q_seed[P.n - 1], 2 * M_PI);
	std::copy(q, q + P.n, st->q);
	st->q_turned = turn_of(last, q[P.n - 1]);

	P.ev.valid = false;
	evaluate(P, x);
	st->s = P.ev.ps.value();
	st->error = metric_at(P, x);
	st->elbow = scara ? (st->q[HC_Q3] >= 0 ? 1 : -1) : 0;
	std::string active, failed;
	st->singular = describe(P, &active, &failed);
	for (int k = 0; k < P.n && failed.empty(); k++) {
		const struct hc_joint &j = r->joint[k];
		const double tol = j.type == HC_JOINT_REVOLUTE ? 1e-9 : 1e-9 * P.lscale;
		if (st->q[k] < j.min - tol || st->q[k] > j.max + tol)
			failed = std::string("joint ") + j.name + " = " + fmt_limit(j, st->q[k]) +
				 " is outside its limits [" + fmt_limit(j, j.min) + ", " +
				 fmt_limit(j, j.max) + "]";
	}
	if (failed.empty() && (st->q_turned < last.min - 1e-9 || st->q_turned > last.max + 1e-9))
		failed = std::string("the 180-degree turn leaves joint ") + last.name + "'s limits";
	*admissible = failed.empty();
	say(failed);
	return 0;
}

} // namespace

extern "C" int hc_chain_station(const struct hc_robot *r, const struct hc_planner_cfg *cfg,
				enum hc_axis axis, double s, const double *q_seed,
				struct hc_station *st, int *admissible, char *why, size_t whylen)
{
	if (!r || !cfg || !q_seed || !st || !admissible || (axis != HC_AXIS_X && axis != HC_AXIS_Y))
		return -EINVAL;
	try {
		return chain_station(r, cfg, axis, s, q_seed, st, admissible, why, whylen);
	} catch (...) {
		return -ENOMEM;
	}
}

extern "C" int hc_plan_chain(const struct hc_robot *r, const struct hc_planner_cfg *cfg,
			     enum hc_axis axis, struct hc_axis_plan *out, struct hc_error *err)
{
	if (!r || !cfg || !out || (axis != HC_AXIS_X && axis != HC_AXIS_Y))
		return hc_error_set(err, -EINVAL, "planner: bad arguments");
	try {
		return plan_chain(r, cfg, axis, out, err);
	} catch (const std::bad_alloc &) {
		return hc_error_set(err, -ENOMEM, "planner: out of memory");
	} catch (...) {
		return hc_error_set(err, -EFAULT, "planner: internal error");
	}
}
