/* Benchmark of `headcal accuracy`: wall time of the planner's stations and of the Monte Carlo
 * (20,000 trials by default) for a config, best and median of several runs; a SCARA or a DH
 * chain (examples/arm6.conf).
 * usage: bench_accuracy [CONFIG] [TRIALS] [RUNS]   (default: examples/scara-325-275.conf) */
#include <headcal/hc_accuracy.h>
#include <headcal/hc_config.h>

#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now(void)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return x < y ? -1 : x > y;
}

int main(int argc, char **argv)
{
	const char *path = argc > 1 ? argv[1] : HEADCAL_SOURCE_DIR "/examples/scara-325-275.conf";
	int trials = argc > 2 ? atoi(argv[2]) : 20000;
	int runs = argc > 3 ? atoi(argv[3]) : 5;
	struct hc_config *cfg = calloc(1, sizeof(*cfg));
	struct hc_accuracy_result *res = calloc(1, sizeof(*res));
	struct hc_acc_stations st;
	struct hc_error err;
	double t0, t_st, *t = calloc((size_t)(runs > 0 ? runs : 1), sizeof(double));
	int i;

	if (!cfg || !res || !t || trials < 1 || runs < 1) {
		fprintf(stderr, "usage: bench_accuracy [CONFIG] [TRIALS >= 1] [RUNS >= 1]\n");
		return 2;
	}
	hc_error_clear(&err);
	if (hc_config_load(path, cfg, &err) < 0) {
		fprintf(stderr, "bench_accuracy: %s\n", err.msg);
		return 2;
	}
	t0 = now();
	if (hc_accuracy_stations(&cfg->robot, &cfg->planner, &cfg->accuracy, &st, &err) < 0) {
		fprintf(stderr, "bench_accuracy: %s\n", err.msg);
		return 3;
	}
	t_st = now() - t0;
	for (i = 0; i < runs; i++) {
		t0 = now();
		if (hc_accuracy_simulate(&cfg->robot, &cfg->accuracy, &st, trials, 1, NULL, NULL,
					 res, &err) < 0) {
			fprintf(stderr, "bench_accuracy: %s\n", err.msg);
			return 1;
		}
		t[i] = now() - t0;
	}
	qsort(t, (size_t)runs, sizeof(double), cmp);
	printf("config %s (%s, %d joints)\n", path,
	       cfg->robot.kind == HC_KIN_DH ? "dh chain" : "scara", cfg->robot.n_joints);
	printf("stations (planner, both axes, 4-point check): %.3f ms\n", 1e3 * t_st);
	printf("monte carlo: %d trials x %d rows (%d readings, %d eval runs, %d 4-point solves)\n",
	       trials, res->n_rows, trials * (HC_ACC_N_ROTATION_ROWS * 4 + 4),
	       trials * HC_ACC_N_ROTATION_ROWS, trials);
	printf("  best %.3f s, median %.3f s over %d runs: %.2f us per trial\n", t[0], t[runs / 2],
	       runs, 1e6 * t[0] / trials);
	printf("  check: optimum/hold axis position p95 %.3f um\n",
	       res->row[0].axis_position.p95 * 1e6);
	free(t);
	free(cfg);
	free(res);
	return 0;
}
