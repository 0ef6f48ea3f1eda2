/* Planner timing (bench/planner.md): both axes of the worked-example SCARA (exact planner) and
 * of the six-joint arm (NLopt), against a brute-force scan of each axis at 1 um spacing; with
 * --scara, the exact SCARA planner alone, mean of many repetitions, and an unreachable axis
 * with its reason.
 *
 *   build/bench_plan [examples dir] [repeats]
 *   build/bench_plan --scara [repetitions]
 *
 * SCARA scan: hc_scara_station (IK plus every limit and margin check) at every 1 um step of
 * both half axes, on both elbow branches. Arm scan: Newton continuation of the station pose
 * (flange on the axis at the height, end-link axis vertical) at 1 um steps along the branches
 * through the planner's optimum and worst poses, each way until the branch ends (Newton fails:
 * reach boundary or singular pose) or 2 m. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <headcal/hc_config.h>
#include <headcal/hc_kin.h>
#include <headcal/hc_plan.h>
#include <headcal/hc_robot.h>

#define DEG (M_PI / 180.0)

static double now(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static int load(const char *dir, const char *name, struct hc_config *c)
{
	char path[4096];
	struct hc_error err = {0};
	snprintf(path, sizeof(path), "%s/%s", dir, name);
	if (hc_config_load(path, c, &err) < 0) {
		fprintf(stderr, "%s\n", err.msg);
		return -1;
	}
	return 0;
}

/* Median wall time of planning both axes, repeats times. */
static double time_plan(const struct hc_config *c, int repeats, struct hc_axis_plan out[2])
{
	double *t = calloc((size_t)repeats, sizeof(double)), med;
	for (int k = 0; k < repeats; k++) {
		const double t0 = now();
		for (int ax = 0; ax < 2; ax++) {
			struct hc_error err = {0};
			if (hc_plan_axis(&c->robot, &c->planner, (enum hc_axis)ax, &out[ax], &err) <
			    0) {
				fprintf(stderr, "plan: %s\n", err.msg);
				exit(1);
			}
		}
		t[k] = now() - t0;
	}
	for (int i = 1; i < repeats; i++) /* insertion sort: repeats is small */
		for (int j = i; j > 0 && t[j] < t[j - 1]; j--) {
			const double x = t[j];
			t[j] = t[j - 1];
			t[j - 1] = x;
		}
	med = t[repeats / 2];
	free(t);
	return med;
}

static double scara_scan(const struct hc_config *c, double best[2], long *steps)
{
	const struct hc_robot *r = &c->robot;
	const double rmin = fabs(r->l2 - r->l3), rmax = r->l2 + r->l3;
	const double t0 = now();
	*steps = 0;
	for (int ax = 0; ax < 2; ax++) {
		best[ax] = INFINITY;
		for (int sg = -1; sg <= 1; sg += 2)
			for (int elbow = -1; elbow <= 1; elbow += 2)
				for (long i = 0;; i++) {
					const double d = rmin + i * 1e-6;
					struct hc_station st;
					int ok = 0;
					if (d > rmax)
						break;
					(*steps)++;
					if (hc_scara_station(r, &c->planner, (enum hc_axis)ax,
							     sg * d, elbow, &st, &ok, NULL,
							     0) == 0 &&
					    ok && st.error < best[ax])
						best[ax] = st.error;
				}
	}
	return now() - t0;
}

/* One Newton solve of the square station system in q[0..n-2] at axis coordinate s, at most
 * iters iterations, each step at most 0.5 rad (far starts). */
static int newton(const struct hc_robot *r, const struct hc_planner_cfg *cfg, int ax, double s,
		  double *q, int iters)
{
	const int m = r->n_joints - 1;
	if (m != 5)
		return -1;
	for (int it = 0; it < iters; it++) {
		double p[3], J[3 * HC_MAX_JOINTS], z[3 * (HC_MAX_JOINTS + 1)],
		    o[3 * (HC_MAX_JOINTS + 1)];
		double A[5][6];
		hc_robot_flange(r, q, p);
		hc_robot_jacobian(r, q, J);
		hc_dh_axes(r, q, z, o);
		const double *ze = z + 3 * m;
		const double res[5] = {p[ax] - s, p[1 - ax], p[2] - cfg->height, ze[0], ze[1]};
		if (fabs(res[0]) + fabs(res[1]) + fabs(res[2]) + fabs(res[3]) + fabs(res[4]) <
		    1e-12)
			return 0;
		for (int k = 0; k < m; k++) {
			const double *zk = z + 3 * k;
			A[0][k] = J[3 * k + ax];
			A[1][k] = J[3 * k + 1 - ax];
			A[2][k] = J[3 * k + 2];
			A[3][k] = zk[1] * ze[2] - zk[2] * ze[1];
			A[4][k] = zk[2] * ze[0] - zk[0] * ze[2];
		}
		for (int a = 0; a < 5; a++)
			A[a][5] = res[a];
		for (int col = 0; col < 5; col++) {
			int pv = col;
			for (int a = col + 1; a < 5; a++)
				if (fabs(A[a][col]) > fabs(A[pv][col]))
					pv = a;
			if (fabs(A[pv][col]) < 1e-12)
				return -1;
			for (int b = 0; b < 6; b++) {
				const double t = A[col][b];
				A[col][b] = A[pv][b];
				A[pv][b] = t;
			}
			for (int a = 0; a < 5; a++)
				if (a != col) {
					const double f = A[a][col] / A[col][col];
					for (int b = col; b < 6; b++)
						A[a][b] -= f * A[col][b];
				}
		}
		double big = 0;
		for (int k = 0; k < 5; k++)
			big = fmax(big, fabs(A[k][5] / A[k][k]));
		const double damp = big > 0.5 ? 0.5 / big : 1.0;
		for (int k = 0; k < 5; k++)
			q[k] -= damp * A[k][5] / A[k][k];
	}
	return -1;
}

/* Admissibility as docs/planner-chain.md defines it, written here from the geometry: every
 * limit of joints 1-5 (mod 360 deg), the elbow pairs (consecutive joints with alpha = 0: their
 * sine and both reach terms), the waist (joint 2's axis against the flange's direction from
 * the base z axis: the sine, and the distance across that axis) and the wrist (joints 4 and 6 not
 * within the margin of parallel). */
static int admissible(const struct hc_robot *r, const struct hc_planner_cfg *cfg, const double *q)
{
	double z[3 * (HC_MAX_JOINTS + 1)], o[3 * (HC_MAX_JOINTS + 1)], p[3];
	const double sm = sin(cfg->singularity_margin);
	for (int k = 0; k < r->n_joints - 1; k++)
		if (!hc_joint_admissible(&r->joint[k], q[k], 0))
			return 0;
	hc_dh_axes(r, q, z, o);
	hc_robot_flange(r, q, p);
	for (int i = 0; i + 1 < r->n_joints - 1; i++) {
		if (fabs(sin(r->joint[i].alpha)) > 1e-12)
			continue;
		/* joints i and i + 1 (0-based) are parallel: axes z_i, z_{i+1} through o_i, o_{i+1}
		 */
		const double *zh = z + 3 * (i + 1), *oi = o + 3 * i, *oj = o + 3 * (i + 1);
		double u1[3], u2[3], d1 = 0, d2 = 0;
		for (int k = 0; k < 3; k++) {
			d1 += zh[k] * (oj[k] - oi[k]);
			d2 += zh[k] * (p[k] - oj[k]);
		}
		for (int k = 0; k < 3; k++) {
			u1[k] = oj[k] - oi[k] - d1 * zh[k];
			u2[k] = p[k] - oj[k] - d2 * zh[k];
		}
		const double n1 = hypot(hypot(u1[0], u1[1]), u1[2]);
		const double n2 = hypot(hypot(u2[0], u2[1]), u2[2]);
		const double ns = hypot(hypot(u1[0] + u2[0], u1[1] + u2[1]), u1[2] + u2[2]);
		if (n1 < 1e-12 || n2 < 1e-12)
			continue;
		const double w = ((u1[1] * u2[2] - u1[2] * u2[1]) * zh[0] +
				  (u1[2] * u2[0] - u1[0] * u2[2]) * zh[1] +
				  (u1[0] * u2[1] - u1[1] * u2[0]) * zh[2]) /
				 (n1 * n2);
		if (fabs(w) < sm || n1 + n2 - ns < cfg->reach_margin ||
		    ns - fabs(n1 - n2) < cfg->reach_margin)
			return 0;
	}
	const double rr = hypot(p[0], p[1]), u = fabs(p[0] * z[4] - p[1] * z[3]);
	if (rr < 1e-12 || u / rr < sm || u < cfg->reach_margin)
		return 0;
	const double *a = z + 9, *b = z + 15;
	const double cx = a[1] * b[2] - a[2] * b[1], cy = a[2] * b[0] - a[0] * b[2],
		     cz = a[0] * b[1] - a[1] * b[0];
	return hypot(hypot(cx, cy), cz) >= sm;
}

static double arm_error(const struct hc_config *c, int ax, const double *q)
{
	double J[3 * HC_MAX_JOINTS];
	const double a[3] = {ax == 0, ax == 1, 0};
	/* at the measuring point, as the planner judges it (docs/method.md) */
	hc_robot_axis_point_jacobian(&c->robot, q, J);
	return hc_axis_error(&c->robot, J, a, c->planner.metric);
}

#define MAX_BRANCHES 64

static int new_branch(double (*br)[HC_MAX_JOINTS], int nb, const double *q)
{
	for (int b = 0; b < nb; b++) {
		int same = 1;
		for (int k = 0; k < 5 && same; k++)
			same = fabs(remainder(br[b][k] - q[k], 2 * M_PI)) < 1e-6;
		if (same)
			return 0;
	}
	return 1;
}

/* Brute force of one axis: s from -L to L (L the chain's length) in steps of ds; at every
 * 25th step 64 random starts of the Newton solve join the branches already followed (each
 * continued from its last pose); every admissible pose's error counts. Then the best point's
 * branch is followed at 1 um steps for 2 ds either way. Returns the wall time; *best the least
 * admissible error, *evals the Newton solves. */
static double arm_scan(const struct hc_config *c, int ax, double ds, double *best, long *evals)
{
	const struct hc_robot *r = &c->robot;
	double L = 0, br[MAX_BRANCHES][HC_MAX_JOINTS], bq[HC_MAX_JOINTS] = {0}, bs = 0;
	unsigned long long x = 0x9e3779b97f4a7c15ULL;
	int nb = 0;
	const double t0 = now();
	for (int k = 0; k < r->n_joints; k++)
		L += fabs(r->joint[k].a) + fabs(r->joint[k].d);
	*best = INFINITY;
	*evals = 0;
	const long steps = (long)(2 * L / ds);
	for (long i = 0; i <= steps; i++) {
		const double s = -L + i * ds;
		int kept = 0;
		for (int b = 0; b < nb; b++) {
			(*evals)++;
			if (newton(r, &c->planner, ax, s, br[b], 8) == 0 &&
			    new_branch(br, kept, br[b]))
				memcpy(br[kept++], br[b], sizeof(br[0]));
		}
		nb = kept;
		for (int t = 0; i % 25 == 0 && t < 64; t++) {
			double q[HC_MAX_JOINTS] = {0};
			for (int k = 0; k < 5; k++) {
				x ^= x >> 12, x ^= x << 25, x ^= x >> 27;
				q[k] = -M_PI + 2 * M_PI *
						   (double)((x * 2685821657736338717ULL) >> 11) *
						   0x1.0p-53;
			}
			(*evals)++;
			if (nb < MAX_BRANCHES && newton(r, &c->planner, ax, s, q, 40) == 0 &&
			    new_branch(br, nb, q))
				memcpy(br[nb++], q, sizeof(q));
		}
		for (int b = 0; b < nb; b++) {
			double q[HC_MAX_JOINTS] = {0};
			memcpy(q, br[b], sizeof(q));
			for (int k = 0; k < 5; k++)
				q[k] = hc_joint_wrap(&r->joint[k], q[k]);
			if (!admissible(r, &c->planner, q))
				continue;
			const double e = arm_error(c, ax, q);
			if (e < *best) {
				*best = e;
				bs = s;
				memcpy(bq, br[b], sizeof(bq));
			}
		}
	}
	for (int dir = -1; dir <= 1 && isfinite(*best); dir += 2) {
		double q[HC_MAX_JOINTS];
		memcpy(q, bq, sizeof(q));
		for (long i = 1; i <= (long)(2 * ds / 1e-6); i++) {
			(*evals)++;
			if (newton(r, &c->planner, ax, bs + dir * i * 1e-6, q, 8) < 0)
				break;
			double w[HC_MAX_JOINTS] = {0};
			for (int k = 0; k < 5; k++)
				w[k] = hc_joint_wrap(&r->joint[k], q[k]);
			if (admissible(r, &c->planner, w))
				*best = fmin(*best, arm_error(c, ax, w));
		}
	}
	return now() - t0;
}

/* --scara: the worked example built in code (bench/planner.md, "The exact SCARA planner
 * alone"). */
static void scara_example(struct hc_robot *r, struct hc_planner_cfg *p)
{
	int i;
	*r = (struct hc_robot){
	    .name = "scara1", .kind = HC_KIN_SCARA, .l2 = 0.30, .l3 = 0.20, .n_joints = 4};
	for (i = 0; i < 4; i++) {
		r->joint[i].type = i == HC_Q1 ? HC_JOINT_PRISMATIC : HC_JOINT_REVOLUTE;
		r->joint[i].min = -INFINITY;
		r->joint[i].max = INFINITY;
	}
	r->joint[HC_Q2].min = -140 * DEG;
	r->joint[HC_Q2].max = 140 * DEG;
	r->joint[HC_Q2].error = 0.01 * DEG;
	r->joint[HC_Q3].min = -150 * DEG;
	r->joint[HC_Q3].max = 150 * DEG;
	r->joint[HC_Q3].error = 0.01 * DEG;
	*p = (struct hc_planner_cfg){.metric = HC_METRIC_PATENT, .singularity_margin = 5 * DEG};
}

/* The exact SCARA planner alone: mean time of both axes over reps, a 1 um scan of both axes,
 * and the same robot with q3 in [-3, 3] deg (x unreachable, with its reason). */
static int scara_alone(int reps)
{
	struct hc_robot r;
	struct hc_planner_cfg p;
	struct hc_axis_plan pl;
	int i, ax, e;
	double t0, t_plan, t_scan, best[2] = {INFINITY, INFINITY}, sink = 0;
	long points = 0;

	scara_example(&r, &p);
	t0 = now();
	for (i = 0; i < reps; i++)
		for (ax = 0; ax < 2; ax++) {
			hc_plan_scara(&r, &p, (enum hc_axis)ax, &pl, NULL);
			sink += pl.optimum.error;
		}
	t_plan = (now() - t0) / reps;

	t0 = now();
	for (ax = 0; ax < 2; ax++)
		for (e = -1; e <= 1; e += 2) {
			const double lo = fabs(r.l2 - r.l3), hi = r.l2 + r.l3;
			long k, n = (long)((hi - lo) / 1e-6);
			for (k = 0; k <= n; k++) {
				for (int sg = -1; sg <= 1; sg += 2) {
					struct hc_station st;
					int ok;
					hc_scara_station(&r, &p, (enum hc_axis)ax,
							 sg * (lo + k * 1e-6), e, &st, &ok, NULL,
							 0);
					if (ok && st.error < best[ax])
						best[ax] = st.error;
					points++;
				}
			}
		}
	t_scan = now() - t0;

	/* an unreachable axis also names the constraints that exclude it */
	{
		struct hc_robot u = r;
		double t_unreach;
		u.joint[HC_Q3].min = -3 * DEG;
		u.joint[HC_Q3].max = 3 * DEG;
		t0 = now();
		for (i = 0; i < reps / 10; i++)
			hc_plan_scara(&u, &p, HC_AXIS_X, &pl, NULL);
		t_unreach = (now() - t0) / (reps / 10);
		printf("unreachable axis (with its reason): %.1f us\n", 1e6 * t_unreach);
	}
	hc_plan_scara(&r, &p, HC_AXIS_Y, &pl, NULL);
	printf("exact planner, both axes: %.1f us (mean of %d)\n", 1e6 * t_plan, reps);
	printf("1 um scan, both axes:     %.1f ms (%ld stations)\n", 1e3 * t_scan, points);
	printf("ratio:                    %.0f\n", t_scan / t_plan);
	printf("y optimum error: exact %.6e m, best of the scan %.6e m\n", pl.optimum.error,
	       best[1]);
	return sink > 0 ? 0 : 1;
}

int main(int argc, char **argv)
{
	if (argc > 1 && !strcmp(argv[1], "--scara"))
		return scara_alone(argc > 2 ? atoi(argv[2]) : 20000);

	const char *dir = argc > 1 ? argv[1] : HEADCAL_SOURCE_DIR "/examples";
	const int repeats = argc > 2 ? atoi(argv[2]) : 21;
	struct hc_config sc, scdh;
	struct hc_axis_plan ps[2], pa[2];
	double best[2];
	long steps;

	if (load(dir, "scara1.conf", &sc) < 0 || load(dir, "scara1-dh.conf", &scdh) < 0)
		return 1;

	const double t_sc = time_plan(&sc, repeats, ps);
	const double t_scan = scara_scan(&sc, best, &steps);
	printf("SCARA %s, exact planner, both axes: %.3f ms (median of %d)\n", sc.robot.name,
	       t_sc * 1e3, repeats);
	printf("  optimum x %.6f m %.4f um, y %.6f m %.4f um\n", ps[0].optimum.s,
	       ps[0].optimum.error * 1e6, ps[1].optimum.s, ps[1].optimum.error * 1e6);
	printf("  1 um scan: %ld stations (2 axes x 2 half axes x 2 elbows) in %.3f s; best x %.4f "
	       "um, y %.4f um; scan / planner = %.0f\n",
	       steps, t_scan, best[0] * 1e6, best[1] * 1e6, t_scan / t_sc);

	const int rep_arm = repeats > 5 ? 5 : repeats;
	struct hc_axis_plan pd[2];
	const double t_dh = time_plan(&scdh, rep_arm, pd);
	printf("the same SCARA as a DH chain (%s), NLopt planner (%d starts), both axes: %.1f ms "
	       "(median of %d); optimum x %.6f m %.4f um\n",
	       scdh.robot.name, scdh.planner.starts, t_dh * 1e3, rep_arm, pd[0].optimum.s,
	       pd[0].optimum.error * 1e6);

	/* six-joint arms: the enumerating planner against the multistart on the same arm (alpha2
	 * set to 1e-11 rad takes it out of the enumerated class, changing its geometry by 1e-11)
	 * and against the brute-force scan */
	static const char *const arms[] = {"arm6.conf", "ur5.conf", "irb120.conf"};
	const double ds = argc > 3 ? atof(argv[3]) : 2e-4;
	for (int a = 0; a < 3; a++) {
		struct hc_config arm, ms;
		if (load(dir, arms[a], &arm) < 0)
			return 1;
		ms = arm;
		ms.robot.joint[1].alpha = 1e-11;
		const double t_arm = time_plan(&arm, repeats, pa);
		const double t_ms = time_plan(&ms, rep_arm, pd);
		printf("arm %s (%d joints, metric %s): planner both axes %.2f ms (median of %d); "
		       "multistart (%d starts) %.1f ms (median of %d); ratio %.0f\n",
		       arm.robot.name, arm.robot.n_joints, hc_metric_name(arm.planner.metric),
		       t_arm * 1e3, repeats, ms.planner.starts, t_ms * 1e3, rep_arm, t_ms / t_arm);
		for (int ax = 0; ax < 2; ax++) {
			double best;
			long evals;
			const double t_scan = arm_scan(&arm, ax, ds, &best, &evals);
			printf(
			    "  %s: optimum %+.6f m %.4f um (%d equivalent; multistart %.4f um, %d "
			    "equivalent), worst %.4f um (multistart %.4f um)\n",
			    hc_axis_name((enum hc_axis)ax), pa[ax].optimum.s,
			    pa[ax].optimum.error * 1e6, pa[ax].n_equivalent,
			    pd[ax].optimum.error * 1e6, pd[ax].n_equivalent,
			    pa[ax].worst.error * 1e6, pd[ax].worst.error * 1e6);
			printf(
			    "     scan (%.1f mm steps, %ld Newton solves, %.1f s): best %.4f um; "
			    "planner / scan - 1 = %+.3f %%\n",
			    ds * 1e3, evals, t_scan, best * 1e6,
			    100 * (pa[ax].optimum.error / best - 1));
		}
	}
	return 0;
}
