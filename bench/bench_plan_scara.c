/* Time to plan both axes of the worked-example SCARA with the exact planner, against a
 * brute-force scan of both half axes and both elbow branches at 1 um spacing (through
 * hc_scara_station, the same pose and error code). Usage: bench_plan_scara [repetitions] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include <headcal/hc_plan.h>
#include <headcal/hc_robot.h>

#define DEG (M_PI / 180.0)

static double now(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static void example(struct hc_robot *r, struct hc_planner_cfg *p)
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

int main(int argc, char **argv)
{
	struct hc_robot r;
	struct hc_planner_cfg p;
	struct hc_axis_plan pl;
	int reps = argc > 1 ? atoi(argv[1]) : 20000, i, ax, e;
	double t0, t_plan, t_scan, best[2] = {INFINITY, INFINITY}, sink = 0;
	long points = 0;

	example(&r, &p);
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
