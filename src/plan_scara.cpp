// The exact SCARA planner (docs/method.md, care point 4; docs/planner.md explains the algorithm).
//
// The end-link axis sits at s u on the base axis u; r = |s|. Each half axis (sign of s) and
// elbow branch (sign of q3) is a one-parameter family, parametrised here by t = |q3| in
// [0, pi] (t = 0 stretched, r = l2 + l3; t = pi folded, r = |l2 - l3|): r(t) is monotone and,
// unlike r, t is well conditioned near both reach boundaries. On the axis the error is
// l2 l3 sin t / r(t) e3, zero at both ends with one peak, so on every admissible stretch the
// minimum is at an end and the maximum at an end or the peak. Every constraint is a closed
// condition whose boundary points along a branch are known exactly, so the candidates below
// plus one test between each consecutive pair give the admissible set exactly.
#include <headcal/hc_kin.h>
#include <headcal/hc_plan.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace
{

constexpr double kDeg = M_PI / 180.0;
constexpr double kTolAngle = 1e-9; // rad, admissibility tolerance of joint limits and margins
constexpr double kMergeT = 1e-11;  // rad, candidates closer than this in t are one point
constexpr int kMaxCand = 32;

// What a candidate point is: constraint boundaries and analytic points (bit mask).
enum source : unsigned {
	S_STRETCHED = 1u << 0,
	S_FOLDED = 1u << 1,
	S_BASE_COLUMN = 1u << 2, // folded pose for l2 = l3: r = 0, degenerate
	S_PEAK = 1u << 3,
	S_SING_STRETCHED = 1u << 4,
	S_SING_FOLDED = 1u << 5,
	S_Q3_MIN = 1u << 6,
	S_Q3_MAX = 1u << 7,
	S_Q2_MIN = 1u << 8,
	S_Q2_MAX = 1u << 9,
	S_REACH_OUTER = 1u << 10,
	S_REACH_INNER = 1u << 11,
};

// Constraints (bit mask), so that the unreachable case can tell which of them excludes an axis.
enum constraint : unsigned {
	C_Q1 = 1u << 0,
	C_Q2 = 1u << 1,
	C_Q3 = 1u << 2,
	C_Q4 = 1u << 3,
	C_SING = 1u << 4,
	C_REACH = 1u << 5,
	C_ALL = (1u << 6) - 1,
};
constexpr int kNumConstraints = 6;

struct ctx {
	const struct hc_robot *r;
	const struct hc_planner_cfg *cfg;
	enum hc_axis axis;
	double l2, l3, rmin, rmax;
	bool equal; // l2 = l3: the folded end is the base column
	double tol_len;
};

struct cand {
	double t, r;
	unsigned src;
};

// A branch: half axis sigma (+1/-1) and elbow (+1/-1).
struct branch {
	int sigma, elbow;
};
// The order of preference among equal errors: positive half axis, then elbow +1.
constexpr branch kBranches[4] = {{1, 1}, {1, -1}, {-1, 1}, {-1, -1}};

inline double r_of_t(const ctx &c, double t)
{
	const double v = c.l2 * c.l2 + c.l3 * c.l3 + 2.0 * c.l2 * c.l3 * std::cos(t);
	return std::sqrt(std::fmax(0.0, v));
}

// t from r through the triangle's area (Heron), well conditioned at both reach boundaries.
inline double t_of_r(const ctx &c, double r)
{
	const double l2 = c.l2, l3 = c.l3;
	const double cs = (r * r - l2 * l2 - l3 * l3) / (2.0 * l2 * l3);
	const double a16 = (l2 + l3 + r) * (r + l3 - l2) * (r + l2 - l3) * (l2 + l3 - r);
	const double sn = std::sqrt(std::fmax(0.0, a16)) / (2.0 * l2 * l3);
	return std::atan2(sn, cs);
}

inline double psi(const ctx &c, int sigma)
{
	const double base = c.axis == HC_AXIS_X ? 0.0 : M_PI / 2.0;
	return sigma > 0 ? base : base - M_PI;
}

inline void axis_vec(enum hc_axis axis, double a[3])
{
	a[0] = axis == HC_AXIS_X ? 1.0 : 0.0;
	a[1] = axis == HC_AXIS_Y ? 1.0 : 0.0;
	a[2] = 0.0;
}

inline bool limited(const struct hc_joint &j)
{
	return std::isfinite(j.min) && std::isfinite(j.max) && j.max - j.min < 2.0 * M_PI - 1e-12;
}

// The nearest point of the arc [lo, hi] (mod 2 pi, hi - lo < 2 pi) to angle x; *dist its
// angular distance.
double arc_nearest(double lo, double hi, double x, double *dist)
{
	double d = std::fmod(x - lo, 2.0 * M_PI);
	if (d < 0)
		d += 2.0 * M_PI;
	if (d <= hi - lo) {
		*dist = 0.0;
		return lo + d;
	}
	const double to_hi = d - (hi - lo), to_lo = 2.0 * M_PI - d;
	*dist = std::fmin(to_hi, to_lo);
	return to_hi <= to_lo ? hi : lo;
}

// q4 for the first reading: the end-link angle q2 + q3 + q4 = 0 when the 180-degree turn
// allows it, else the admissible q4 nearest to that; *turned the value after the turn.
// Returns whether any q4 allows the turn.
bool choose_q4(const struct hc_joint &j4, double q23, double *q4, double *turned)
{
	const double want = -q23;
	if (!limited(j4)) {
		*q4 = hc_joint_wrap(&j4, want);
		if (!std::isfinite(j4.max))
			*turned = std::isfinite(j4.min) || *q4 <= 0 ? *q4 + M_PI : *q4 - M_PI;
		else
			*turned = *q4 + M_PI <= j4.max + kTolAngle ? *q4 + M_PI : *q4 - M_PI;
		return true;
	}
	const double lo = j4.min, hi = j4.max;
	if (hi - lo < M_PI - kTolAngle) {
		double dist;
		*q4 = arc_nearest(lo, hi, want, &dist);
		*turned = *q4 + M_PI;
		return false;
	}
	// q4 and q4 + pi both inside [lo, hi] (mod 2 pi): q4 in [lo, hi - pi] or [lo + pi, hi].
	double d1, d2;
	const double a = arc_nearest(lo, std::fmax(lo, hi - M_PI), want, &d1);
	const double b = arc_nearest(std::fmin(hi, lo + M_PI), hi, want, &d2);
	if (d1 <= d2) {
		*q4 = a;
		*turned = a + M_PI;
	} else {
		*q4 = b;
		*turned = b - M_PI;
	}
	return true;
}

// The representative of q inside the limits, with the admissibility tolerance (so that a
// value admitted within the tolerance is reported next to its limit, not 2 pi away).
double wrap_into(const struct hc_joint &j, double q, double tol = kTolAngle)
{
	if (!limited(j))
		return hc_joint_wrap(&j, q);
	const double k = std::ceil((j.min - tol - q) / (2.0 * M_PI));
	const double v = q + k * 2.0 * M_PI;
	return v <= j.max + tol ? v : q;
}

void fmt_limits(char *buf, size_t n, const struct hc_joint &j, const char *what)
{
	const double sc = j.type == HC_JOINT_REVOLUTE ? kDeg : 1.0;
	const char *unit = j.type == HC_JOINT_REVOLUTE ? "deg" : "m";
	std::snprintf(buf, n, "%s limits [%g, %g] %s", what, j.min / sc, j.max / sc, unit);
}

void constraint_name(const ctx &c, unsigned k, char *buf, size_t n)
{
	const struct hc_robot *r = c.r;
	char lim[96];
	switch (k) {
	case C_Q1:
		fmt_limits(lim, sizeof(lim), r->joint[HC_Q1], "q1");
		std::snprintf(buf, n, "%s (measuring height %g m)", lim, c.cfg->height);
		break;
	case C_Q2:
		fmt_limits(buf, n, r->joint[HC_Q2], "q2");
		break;
	case C_Q3:
		fmt_limits(buf, n, r->joint[HC_Q3], "q3");
		break;
	case C_Q4:
		fmt_limits(lim, sizeof(lim), r->joint[HC_Q4], "q4");
		std::snprintf(buf, n, "%s (the 180-degree turn)", lim);
		break;
	case C_SING:
		std::snprintf(buf, n, "singularity margin |sin q3| >= sin %g deg",
			      c.cfg->singularity_margin / kDeg);
		break;
	case C_REACH:
		std::snprintf(buf, n, "reach margin %g m", c.cfg->reach_margin);
		break;
	default:
		std::snprintf(buf, n, "?");
	}
}

void source_text(const ctx &c, unsigned src, char *buf, size_t n)
{
	const struct hc_robot *r = c.r;
	const double m = c.cfg->singularity_margin / kDeg;
	size_t used = 0;
	buf[0] = '\0';
	for (unsigned bit = 1; bit <= S_REACH_INNER; bit <<= 1) {
		char one[HC_PLAN_TEXT_MAX];
		if (!(src & bit))
			continue;
		switch (bit) {
		case S_STRETCHED:
			std::snprintf(one, sizeof(one), "analytic zero (stretched)");
			break;
		case S_FOLDED:
			std::snprintf(one, sizeof(one), "analytic zero (folded)");
			break;
		case S_BASE_COLUMN:
			std::snprintf(
			    one, sizeof(one),
			    "folded on the base column (l2 = l3: degenerate, not a zero)");
			break;
		case S_PEAK:
			std::snprintf(one, sizeof(one), "analytic worst point");
			break;
		case S_SING_STRETCHED:
			std::snprintf(one, sizeof(one), "singularity margin |sin q3| >= sin %g deg",
				      m);
			break;
		case S_SING_FOLDED:
			std::snprintf(one, sizeof(one),
				      "singularity margin |sin q3| >= sin %g deg (folded side)", m);
			break;
		case S_Q3_MIN:
			std::snprintf(one, sizeof(one), "q3 lower limit %g deg",
				      r->joint[HC_Q3].min / kDeg);
			break;
		case S_Q3_MAX:
			std::snprintf(one, sizeof(one), "q3 upper limit %g deg",
				      r->joint[HC_Q3].max / kDeg);
			break;
		case S_Q2_MIN:
			std::snprintf(one, sizeof(one), "q2 lower limit %g deg",
				      r->joint[HC_Q2].min / kDeg);
			break;
		case S_Q2_MAX:
			std::snprintf(one, sizeof(one), "q2 upper limit %g deg",
				      r->joint[HC_Q2].max / kDeg);
			break;
		case S_REACH_OUTER:
			std::snprintf(one, sizeof(one),
				      "reach margin (outer): %g m from full reach",
				      c.cfg->reach_margin);
			break;
		case S_REACH_INNER:
			std::snprintf(one, sizeof(one), "reach margin (inner): %g m from the hole",
				      c.cfg->reach_margin);
			break;
		}
		if (used < n) {
			int w =
			    std::snprintf(buf + used, n - used, "%s%s", used ? " and " : "", one);
			used += w > 0 ? (size_t)w : 0;
		}
	}
}

// The pose at distance r (t = |q3|) on half axis sigma, branch elbow; whether every
// constraint in mask holds (*why names the first that fails). decided_by is left empty.
bool station(const ctx &c, int sigma, int elbow, double t, double r, unsigned mask,
	     struct hc_station *st, char *why, size_t whylen)
{
	const struct hc_robot *rb = c.r;
	const struct hc_joint &j1 = rb->joint[HC_Q1], &j2 = rb->joint[HC_Q2],
			      &j3 = rb->joint[HC_Q3], &j4 = rb->joint[HC_Q4];
	const double q3 = elbow * t;
	// shoulder angle: the half axis' direction minus the angle the forearm adds at the shoulder
	const double q2 = std::remainder(
	    psi(c, sigma) - elbow * std::atan2(c.l3 * std::sin(t), c.l2 + c.l3 * std::cos(t)),
	    2.0 * M_PI);
	const double zero[3] = {0.0, 0.0, 0.0};
	double a[3], J[12], q4, turned;
	bool ok = true;

	std::memset(st, 0, sizeof(*st));
	st->s = sigma * r;
	st->elbow = elbow;
	st->q[HC_Q1] = c.cfg->height;
	st->q[HC_Q2] = q2;
	st->q[HC_Q3] = q3;
	const bool turn_ok = choose_q4(j4, q2 + q3, &q4, &turned);
	st->q[HC_Q4] = q4;
	st->q_turned = turned;
	axis_vec(c.axis, a);
	hc_scara_jacobian(rb, st->q, zero, J);
	st->error = hc_axis_error(rb, J, a, c.cfg->metric);
	st->singular = std::fabs(std::sin(t)) < kTolAngle;
	if (why && whylen)
		why[0] = '\0';

#define FAIL(...)                                                                                  \
	do {                                                                                       \
		if (ok && why && whylen)                                                           \
			std::snprintf(why, whylen, __VA_ARGS__);                                   \
		ok = false;                                                                        \
	} while (0)

	if ((mask & C_Q1) && !hc_joint_admissible(&j1, c.cfg->height, 1e-12))
		FAIL("q1 = %g m (measuring height) outside [%g, %g] m", c.cfg->height, j1.min,
		     j1.max);
	if ((mask & C_Q2) && !hc_joint_admissible(&j2, q2, kTolAngle))
		FAIL("q2 = %.3f deg outside [%g, %g] deg", q2 / kDeg, j2.min / kDeg, j2.max / kDeg);
	if ((mask & C_Q3) && !hc_joint_admissible(&j3, q3, kTolAngle))
		FAIL("q3 = %.3f deg outside [%g, %g] deg", q3 / kDeg, j3.min / kDeg, j3.max / kDeg);
	if ((mask & C_Q4) && !turn_ok)
		FAIL("q4 limits [%g, %g] deg do not allow the 180-degree turn", j4.min / kDeg,
		     j4.max / kDeg);
	if ((mask & C_SING) && std::sin(t) < std::sin(c.cfg->singularity_margin) - kTolAngle)
		FAIL("|sin q3| = %.3g below sin %g deg (singularity margin)", std::sin(t),
		     c.cfg->singularity_margin / kDeg);
	if ((mask & C_REACH) && c.rmax - r < c.cfg->reach_margin - c.tol_len)
		FAIL("%.3g m from full reach, inside the reach margin %g m", c.rmax - r,
		     c.cfg->reach_margin);
	if ((mask & C_REACH) && r - c.rmin < c.cfg->reach_margin - c.tol_len)
		FAIL("%.3g m from the inner reach boundary, inside the reach margin %g m",
		     r - c.rmin, c.cfg->reach_margin);
#undef FAIL

	if (ok) {
		st->q[HC_Q2] = wrap_into(j2, q2);
		st->q[HC_Q3] = wrap_into(j3, q3);
	}
	return ok;
}

void add_cand(cand *v, int *n, double t, double r, unsigned src)
{
	if (*n < kMaxCand && t >= -1e-15 && t <= M_PI + 1e-15)
		v[(*n)++] = cand{std::fmin(M_PI, std::fmax(0.0, t)), r, src};
}

// The candidates of one branch, sorted by r ascending (t descending) and merged.
int candidates(const ctx &c, const branch &b, cand *v)
{
	const struct hc_robot *rb = c.r;
	const struct hc_planner_cfg *cfg = c.cfg;
	int n = 0;

	// t-exact sources first: on merging, the first keeps its coordinates.
	add_cand(v, &n, 0.0, c.rmax, S_STRETCHED);
	add_cand(v, &n, M_PI, c.equal ? 0.0 : c.rmin, c.equal ? S_BASE_COLUMN : S_FOLDED);
	{
		const double pr = std::sqrt(std::fabs(c.l3 * c.l3 - c.l2 * c.l2));
		add_cand(v, &n, t_of_r(c, pr), pr, S_PEAK);
	}
	if (cfg->singularity_margin > 0) {
		const double m = cfg->singularity_margin;
		add_cand(v, &n, m, r_of_t(c, m), S_SING_STRETCHED);
		add_cand(v, &n, M_PI - m, r_of_t(c, M_PI - m), S_SING_FOLDED);
	}
	if (limited(rb->joint[HC_Q3])) {
		const double lim[2] = {rb->joint[HC_Q3].min, rb->joint[HC_Q3].max};
		for (int k = 0; k < 2; k++) {
			const double w = std::remainder(lim[k], 2.0 * M_PI);
			const bool on = b.elbow > 0 ? w >= -1e-15 || std::fabs(w) >= M_PI - 1e-15
						    : w <= 1e-15 || std::fabs(w) >= M_PI - 1e-15;
			if (on)
				add_cand(v, &n, std::fabs(w), r_of_t(c, std::fabs(w)),
					 k ? S_Q3_MAX : S_Q3_MIN);
		}
	}
	if (cfg->reach_margin > 0) {
		const double ro = c.rmax - cfg->reach_margin, ri = c.rmin + cfg->reach_margin;
		if (ro >= c.rmin)
			add_cand(v, &n, t_of_r(c, ro), ro, S_REACH_OUTER);
		if (ri <= c.rmax)
			add_cand(v, &n, t_of_r(c, ri), ri, S_REACH_INNER);
	}
	if (limited(rb->joint[HC_Q2])) {
		// Elbow at l2 (cos L, sin L); the end-link axis on the axis at distance l3 from it:
		// s^2 - 2 s (u.E) + l2^2 - l3^2 = 0. Each root belongs to the branch of its q3.
		double a[3];
		axis_vec(c.axis, a);
		const double lim[2] = {rb->joint[HC_Q2].min, rb->joint[HC_Q2].max};
		for (int k = 0; k < 2; k++) {
			const double ex = c.l2 * std::cos(lim[k]), ey = c.l2 * std::sin(lim[k]);
			const double ue = a[0] * ex + a[1] * ey;
			const double disc = ue * ue - c.l2 * c.l2 + c.l3 * c.l3;
			if (disc < 0)
				continue;
			const double sq = std::sqrt(disc);
			for (int root = 0; root < (sq > 0 ? 2 : 1); root++) {
				const double s = root ? ue - sq : ue + sq;
				if ((s > 0 ? 1 : -1) != b.sigma || std::fabs(s) < 1e-15 * c.rmax)
					continue;
				const double fx = s * a[0] - ex, fy = s * a[1] - ey;
				const double q3 = std::atan2(ex * fy - ey * fx, ex * fx + ey * fy);
				const bool edge =
				    std::fabs(q3) < 1e-12 || std::fabs(q3) > M_PI - 1e-12;
				if (!edge && (q3 > 0 ? 1 : -1) != b.elbow)
					continue;
				const double rr = std::fabs(s);
				add_cand(v, &n, t_of_r(c, rr), rr, k ? S_Q2_MAX : S_Q2_MIN);
			}
		}
	}

	std::stable_sort(v, v + n, [](const cand &x, const cand &y) { return x.t > y.t; });
	int m = 0;
	for (int i = 0; i < n; i++) {
		if (m && std::fabs(v[i].t - v[m - 1].t) < kMergeT) {
			v[m - 1].src |= v[i].src;
			continue;
		}
		v[m++] = v[i];
	}
	return m;
}

// The admissible points of one branch: candidates with admissibility, and whether each open
// stretch between consecutive candidates is admissible.
struct branch_scan {
	int n;
	cand c[kMaxCand];
	bool point_ok[kMaxCand];
	bool seg_ok[kMaxCand];
	struct hc_station st[kMaxCand];
};

// Returns the number of admissible points and open stretches.
int scan_branch(const ctx &c, const branch &b, unsigned mask, branch_scan *out)
{
	int good = 0;
	out->n = candidates(c, b, out->c);
	for (int i = 0; i < out->n; i++) {
		out->point_ok[i] = station(c, b.sigma, b.elbow, out->c[i].t, out->c[i].r, mask,
					   &out->st[i], nullptr, 0);
		out->seg_ok[i] = false;
		if (i + 1 < out->n) {
			struct hc_station mid;
			const double tm = 0.5 * (out->c[i].t + out->c[i + 1].t);
			out->seg_ok[i] =
			    station(c, b.sigma, b.elbow, tm, r_of_t(c, tm), mask, &mid, nullptr, 0);
		}
	}
	// Every constraint is closed: the ends of an admissible stretch are admissible (this
	// only absorbs rounding at a boundary, e.g. where a q2 limit is tangent to the branch).
	for (int i = 0; i < out->n; i++) {
		const bool closure = (i > 0 && out->seg_ok[i - 1]) || out->seg_ok[i];
		if (closure && !out->point_ok[i]) {
			struct hc_station &st = out->st[i];
			out->point_ok[i] = true;
			st.q[HC_Q2] = wrap_into(c.r->joint[HC_Q2], st.q[HC_Q2], 1e-6);
			st.q[HC_Q3] = wrap_into(c.r->joint[HC_Q3], st.q[HC_Q3], 1e-6);
		}
	}
	for (int i = 0; i < out->n; i++)
		good += out->point_ok[i] + out->seg_ok[i];
	return good;
}

bool reachable_with(const ctx &c, unsigned mask)
{
	branch_scan bs;
	for (const branch &b : kBranches)
		if (scan_branch(c, b, mask, &bs) > 0)
			return true;
	return false;
}

// Names the smallest sets of constraints that, on their own, already exclude the axis (every
// smaller set leaves some admissible pose): the constraints to relax.
void explain_unreachable(const ctx &c, char *buf, size_t n)
{
	unsigned excl[1u << kNumConstraints];
	int n_excl = 0, best = kNumConstraints + 1;

	for (unsigned set = 1; set <= C_ALL; set++) {
		const int k = __builtin_popcount(set);
		if (k > best || reachable_with(c, set))
			continue;
		if (k < best) {
			best = k;
			n_excl = 0;
		}
		excl[n_excl++] = set;
	}
	size_t used = (size_t)std::snprintf(
	    buf, n, "no admissible pose on the %s axis: excluded by ", hc_axis_name(c.axis));
	for (int e = 0; e < n_excl && used < n; e++) {
		const char *lead = e == 0      ? ""
				   : best == 1 ? ", and on its own also by "
					       : ", or by ";
		int w = std::snprintf(buf + used, n - used, "%s", lead);
		used += w > 0 ? (size_t)w : 0;
		int i = 0;
		for (int k = 0; k < kNumConstraints && used < n; k++) {
			const unsigned bit = 1u << k;
			char name[HC_PLAN_TEXT_MAX];
			if (!(excl[e] & bit))
				continue;
			constraint_name(c, bit, name, sizeof(name));
			w = std::snprintf(buf + used, n - used, "%s%s", i ? " together with " : "",
					  name);
			used += w > 0 ? (size_t)w : 0;
			i++;
		}
	}
}

bool same_pose(const struct hc_station &a, const struct hc_station &b, double len)
{
	return std::fabs(a.s - b.s) <= len &&
	       std::fabs(std::remainder(a.q[HC_Q2] - b.q[HC_Q2], 2.0 * M_PI)) <= 1e-9 &&
	       std::fabs(std::remainder(a.q[HC_Q3] - b.q[HC_Q3], 2.0 * M_PI)) <= 1e-9;
}

// Whether a tie (error <= limit) met before scans[*bs].st[i], in the order the equivalent
// stations are taken (branches in order, each from its last point), has the pose of st: an
// unlisted tie is counted once.
bool tie_seen_before(const branch_scan *scans, const branch_scan *bs, int i, double limit,
		     const struct hc_station &st, double len)
{
	for (const branch_scan *b = scans; b <= bs; b++)
		for (int k = b->n - 1; k >= (b == bs ? i + 1 : 0); k--)
			if (b->point_ok[k] && b->st[k].error <= limit &&
			    same_pose(b->st[k], st, len))
				return true;
	return false;
}

int setup(const struct hc_robot *r, const struct hc_planner_cfg *cfg, enum hc_axis axis, ctx *c,
	  const char *who, struct hc_error *err)
{
	if (!r || !cfg)
		return hc_error_set(err, -EINVAL, "%s: no robot or planner settings", who);
	if (r->kind != HC_KIN_SCARA || r->n_joints != 4)
		return hc_error_set(err, -EINVAL, "%s: robot '%s' is not a SCARA", who, r->name);
	if (axis != HC_AXIS_X && axis != HC_AXIS_Y)
		return hc_error_set(err, -EINVAL, "%s: axis %d is neither x nor y", who, (int)axis);
	if (!(r->l2 > 0) || !(r->l3 > 0) || !std::isfinite(r->l2) || !std::isfinite(r->l3))
		return hc_error_set(err, -EINVAL, "%s: link lengths l2 = %g m, l3 = %g m", who,
				    r->l2, r->l3);
	if (!(cfg->singularity_margin >= 0 && cfg->singularity_margin < M_PI / 2) ||
	    !(cfg->reach_margin >= 0) || !std::isfinite(cfg->reach_margin))
		return hc_error_set(
		    err, -EINVAL, "%s: singularity margin %g deg or reach margin %g m out of range",
		    who, cfg->singularity_margin / kDeg, cfg->reach_margin);
	c->r = r;
	c->cfg = cfg;
	c->axis = axis;
	c->l2 = r->l2;
	c->l3 = r->l3;
	c->rmax = r->l2 + r->l3;
	c->equal = std::fabs(r->l2 - r->l3) <= 1e-12 * c->rmax;
	c->rmin = c->equal ? 0.0 : std::fabs(r->l2 - r->l3);
	c->tol_len = 1e-12 * c->rmax;
	return 0;
}

} // namespace

extern "C" int hc_scara_station(const struct hc_robot *r, const struct hc_planner_cfg *cfg,
				enum hc_axis axis, double s, int elbow, struct hc_station *st,
				int *admissible, char *why, size_t whylen)
{
	ctx c;
	if (setup(r, cfg, axis, &c, "hc_scara_station", nullptr) < 0 || !st)
		return -EINVAL;
	const double rr = std::fabs(s);
	if (!std::isfinite(s) || rr > c.rmax * (1 + 1e-12) || rr < c.rmin - 1e-12 * c.rmax)
		return -EDOM;
	const double rc = std::fmin(c.rmax, std::fmax(c.rmin, rr));
	const bool ok = station(c, s < 0 ? -1 : 1, elbow < 0 ? -1 : 1, t_of_r(c, rc), rc, C_ALL, st,
				why, whylen);
	if (admissible)
		*admissible = ok;
	return 0;
}

extern "C" int hc_plan_scara(const struct hc_robot *r, const struct hc_planner_cfg *cfg,
			     enum hc_axis axis, struct hc_axis_plan *out, struct hc_error *err)
{
	ctx c;
	int rc;

	if (!out)
		return hc_error_set(err, -EINVAL, "hc_plan_scara: no output");
	std::memset(out, 0, sizeof(*out));
	out->axis = axis;
	rc = setup(r, cfg, axis, &c, "hc_plan_scara", err);
	if (rc < 0)
		return rc;

	out->has_analytic = 1;
	if (c.equal) {
		out->n_zeros = 1;
		out->zeros[0] = c.rmax;
	} else {
		out->n_zeros = 2;
		out->zeros[0] = c.rmin;
		out->zeros[1] = c.rmax;
	}
	out->worst_analytic = std::sqrt(std::fabs(c.l3 * c.l3 - c.l2 * c.l2));

	branch_scan scans[4];
	bool any = false;
	for (int k = 0; k < 4; k++)
		if (scan_branch(c, kBranches[k], C_ALL, &scans[k]) > 0)
			any = true;
	if (!any) {
		explain_unreachable(c, out->reason, sizeof(out->reason));
		return 0;
	}
	out->reachable = 1;

	// Admissible stretches as [lo, hi] in s, by elbow (+1 first), then s ascending.
	for (int e = 1; e >= -1; e -= 2)
		for (int sg = -1; sg <= 1; sg += 2) {
			const branch_scan *bs = nullptr;
			for (int k = 0; k < 4; k++)
				if (kBranches[k].sigma == sg && kBranches[k].elbow == e)
					bs = &scans[k];
			double lo[kMaxCand], hi[kMaxCand];
			int m = 0;
			for (int i = 0; i < bs->n; i++) {
				if (!bs->point_ok[i])
					continue;
				if (i > 0 && bs->seg_ok[i - 1])
					hi[m - 1] = bs->c[i].r;
				else {
					lo[m] = hi[m] = bs->c[i].r;
					m++;
				}
			}
			for (int j = 0; j < m && out->n_intervals < 16; j++) {
				const int idx = sg > 0 ? j : m - 1 - j;
				double *iv = out->interval[out->n_intervals];
				iv[0] = sg > 0 ? lo[idx] : -hi[idx];
				iv[1] = sg > 0 ? hi[idx] : -lo[idx];
				out->interval_elbow[out->n_intervals++] = e;
			}
		}

	// Optimum and worst over the admissible candidates. Among ties (within rounding) the
	// order of preference decides: positive half axis, elbow +1, larger |s|; the optimum is
	// the first of the equivalent poses.
	double emin = INFINITY, emax = -INFINITY;
	for (const branch_scan &bs : scans)
		for (int i = 0; i < bs.n; i++)
			if (bs.point_ok[i]) {
				emin = std::fmin(emin, bs.st[i].error);
				emax = std::fmax(emax, bs.st[i].error);
			}
	// errors below this are rounding: the joints' largest possible effect, times 1e-13
	double scale = 0;
	for (int j = 0; j < 4; j++)
		scale += r->joint[j].error;
	const double floor = 1e-13 * scale * c.rmax;
	const double tie_min = 1e-9 * emin + floor, tie_max = 1e-9 * emax + floor;
	bool have_worst = false;

	for (const branch_scan &bs : scans) {
		for (int i = bs.n - 1; i >= 0; i--) {
			if (!bs.point_ok[i])
				continue;
			const struct hc_station &st = bs.st[i];
			if (!have_worst && st.error >= emax - tie_max) {
				out->worst = st;
				source_text(c, bs.c[i].src, out->worst.decided_by,
					    sizeof(out->worst.decided_by));
				have_worst = true;
			}
			if (st.error > emin + tie_min)
				continue;
			bool dup = false;
			for (int e = 0; e < out->n_equivalent; e++)
				dup = dup || same_pose(out->equivalent[e], st, 1e-12 * c.rmax);
			if (!dup && out->n_equivalent >= HC_PLAN_MAX_EQUIV)
				dup = tie_seen_before(scans, &bs, i, emin + tie_min, st,
						      1e-12 * c.rmax);
			if (dup)
				continue;
			out->n_equivalent_found++;
			if (out->n_equivalent >= HC_PLAN_MAX_EQUIV)
				continue; // counted, not listed
			struct hc_station *eq = &out->equivalent[out->n_equivalent++];
			*eq = st;
			source_text(c, bs.c[i].src, eq->decided_by, sizeof(eq->decided_by));
		}
	}
	out->optimum = out->equivalent[0];

	// Analytic points' admissibility, on any branch and half axis.
	for (int k = 0; k < 4; k++) {
		const branch_scan &bs = scans[k];
		for (int i = 0; i < bs.n; i++) {
			if (!bs.point_ok[i])
				continue;
			if (bs.c[i].src & S_FOLDED)
				out->zero_admissible[0] = 1;
			if (bs.c[i].src & S_STRETCHED)
				out->zero_admissible[out->n_zeros - 1] = 1;
			if (bs.c[i].src & S_PEAK)
				out->worst_admissible = 1;
		}
	}
	return 0;
}
