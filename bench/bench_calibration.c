/* A whole calibration against the simulated cell: its wall time against the time it must wait
 * for (the motions until the controller is in position, the settle time, the probe's extend
 * settle and the sensor's sampling), the difference being the daemon's own overhead; then
 * the daemon's CPU and resident memory while idle.
 *
 *   build/bench_calibration [--config FILE] [--runs N] [--idle S] [--idle-before] [--states]
 *                           [--smaps]
 *
 * --states adds, per run, where the daemon's own clock says the time went (the result's
 * time_s: seconds in each cycle state, the waiting ones summed); --idle-before also measures
 * the idle window once before the first calibration, on the freshly started daemon; --smaps
 * prints, after the last idle window, where the daemon's resident memory is.
 *
 * It makes its own network namespace (LCM multicast on lo), like the demo. */
#include <headcal/hc_config.h>
#include "hc_sim_session.h"

#include <errno.h>
#include <json-c/json.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static double now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* Sum of the "move N: in position in X s" lines of the cell's log from line skip on. */
static double motion_time(const char *log, int *moves)
{
	FILE *f = fopen(log, "r");
	char line[512];
	double sum = 0, x;

	*moves = 0;
	if (!f)
		return NAN;
	while (fgets(line, sizeof(line), f)) {
		const char *p = strstr(line, ": in position in ");
		if (p && sscanf(p, ": in position in %lf s", &x) == 1) {
			sum += x;
			(*moves)++;
		}
	}
	fclose(f);
	return sum;
}

/* CPU seconds (utime + stime) from /proc/PID/stat, VmRSS and VmHWM from /proc/PID/status. */
static int proc_cpu(pid_t pid, double *cpu_s, long *rss_kb, long *hwm_kb)
{
	char path[64], buf[2048], *p;
	unsigned long ut, st;
	FILE *f;

	snprintf(path, sizeof(path), "/proc/%d/stat", (int)pid);
	f = fopen(path, "r");
	if (!f || !fgets(buf, sizeof(buf), f)) {
		if (f)
			fclose(f);
		return -1;
	}
	fclose(f);
	p = strrchr(buf, ')');
	if (!p ||
	    sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %lu %lu", &ut, &st) != 2)
		return -1;
	*cpu_s = (double)(ut + st) / (double)sysconf(_SC_CLK_TCK);
	snprintf(path, sizeof(path), "/proc/%d/status", (int)pid);
	f = fopen(path, "r");
	*rss_kb = *hwm_kb = -1;
	while (f && fgets(buf, sizeof(buf), f))
		if (sscanf(buf, "VmRSS: %ld kB", rss_kb) != 1)
			sscanf(buf, "VmHWM: %ld kB", hwm_kb);
	if (f)
		fclose(f);
	return 0;
}

/* Where the daemon's resident memory is (--smaps): Rss of /proc/PID/smaps summed per file
 * (the program, each shared library), for [heap] and [stack], and each anonymous mapping of
 * 64 kB or more on its own line (the LCM ring, the thread stacks, the malloc arenas); VmLck. */
static void print_smaps(pid_t pid)
{
	char path[64], line[512], name[256] = "";
	struct {
		char name[128];
		long kb;
	} v[128];
	long kb, total = 0, listed = 0;
	int n = 0, i, anon = 0;
	FILE *f;

	snprintf(path, sizeof(path), "/proc/%d/smaps", (int)pid);
	f = fopen(path, "r");
	if (!f)
		return;
	while (fgets(line, sizeof(line), f)) {
		unsigned long lo, hi;
		char file[256] = "";
		if (sscanf(line, "%lx-%lx %*s %*s %*s %*s %255s", &lo, &hi, file) >= 2 &&
		    strchr(line, '-') == line + strcspn(line, "-")) {
			if (file[0]) {
				snprintf(name, sizeof(name), "%s", file);
				anon = 0;
			} else {
				snprintf(name, sizeof(name), "anonymous %lu kB mapping",
					 (hi - lo) / 1024);
				anon = 1;
			}
			continue;
		}
		if (sscanf(line, "Rss: %ld kB", &kb) != 1 || kb == 0)
			continue;
		total += kb;
		if (anon && kb < 64)
			continue;
		for (i = 0; i < n && (anon || strcmp(v[i].name, name)); i++)
			;
		if (i == n && n < 128) {
			snprintf(v[n].name, sizeof(v[n].name), "%s", name);
			v[n++].kb = 0;
		}
		if (i < n)
			v[i].kb += kb;
	}
	fclose(f);
	printf("headcald resident memory by mapping (smaps Rss), %ld kB in all:\n", total);
	for (i = 0; i < n; i++)
		if (v[i].kb >= 64) {
			printf("  %7ld kB  %s\n", v[i].kb, v[i].name);
			listed += v[i].kb;
		}
	printf("  %7ld kB  the rest (files under 64 kB, anonymous mappings under 64 kB)\n",
	       total - listed);
	snprintf(path, sizeof(path), "/proc/%d/status", (int)pid);
	f = fopen(path, "r");
	while (f && fgets(line, sizeof(line), f))
		if (!strncmp(line, "VmLck:", 6))
			printf("  %s", line);
	if (f)
		fclose(f);
}

/* The daemon's CPU share over an idle window of idle seconds, and its memory at the end. */
static void idle_window(const struct hc_session *s, int idle, const char *when)
{
	pid_t pid = hc_session_pid(s, 1);
	double c0, c1;
	long rss0, rss1, hwm0, hwm1;
	double t0 = now_s(), dt;
	if (proc_cpu(pid, &c0, &rss0, &hwm0) == 0) {
		sleep((unsigned)idle); /* the measuring window, not a wait for a peer */
		dt = now_s() - t0;
		if (proc_cpu(pid, &c1, &rss1, &hwm1) == 0)
			printf(
			    "headcald idle%s: %.2f%% of one CPU over %.0f s, VmRSS %ld kB, VmHWM "
			    "%ld kB\n",
			    when, 100 * (c1 - c0) / dt, dt, rss1, hwm1);
	}
}

/* The accuracy stop ([cycle] target_sigma_um): per axis the pairs taken, why it stopped and
 * the combined 1 sigma of its half-difference and registration; the head offset's sigma. */
static void print_accuracy(json_object *res)
{
	json_object *acc, *axes, *off, *v;
	size_t k;

	printf("     accuracy:");
	if (json_object_object_get_ex(res, "accuracy", &acc)) {
		double t = json_object_object_get_ex(acc, "target_sigma_m", &v) && v
			       ? json_object_get_double(v) * 1e6
			       : 0;
		json_object_object_get_ex(acc, "reached", &v);
		if (t > 0)
			printf(" target %.2f um %s;", t,
			       json_object_get_boolean(v) ? "reached" : "not reached");
		else
			printf(" fixed repeats;");
	}
	if (json_object_object_get_ex(res, "axes", &axes))
		for (k = 0; k < json_object_array_length(axes); k++) {
			json_object *a = json_object_array_get_idx(axes, k), *x;
			double so = NAN, sz = NAN;
			if (json_object_object_get_ex(a, "combined_offset_sigma_m", &x) && x)
				so = json_object_get_double(x) * 1e6;
			if (json_object_object_get_ex(a, "combined_zero_sigma_m", &x) && x)
				sz = json_object_get_double(x) * 1e6;
			json_object_object_get_ex(a, "axis", &x);
			printf(" %s", json_object_get_string(x));
			json_object_object_get_ex(a, "pairs", &x);
			printf(" %d pairs", json_object_get_int(x));
			json_object_object_get_ex(a, "stop", &x);
			printf(" (%s, offset %.3f um, zero %.3f um);", json_object_get_string(x),
			       so, sz);
		}
	if (json_object_object_get_ex(res, "offset", &off)) {
		double tx = NAN, ty = NAN;
		if (json_object_object_get_ex(off, "tx_sigma_m", &v) && v)
			tx = json_object_get_double(v) * 1e6;
		if (json_object_object_get_ex(off, "ty_sigma_m", &v) && v)
			ty = json_object_get_double(v) * 1e6;
		printf(" predicted tx %.3f um, ty %.3f um", tx, ty);
	}
	printf("\n");
}

static double state_s(json_object *res, const char *key)
{
	json_object *tm, *v;

	if (json_object_object_get_ex(res, "time_s", &tm) && json_object_object_get_ex(tm, key, &v))
		return json_object_get_double(v);
	return 0;
}

/* Each step's time beyond what the robot and the sensors are asked to wait (--states): the
 * daemon's per-state clock against the cell's motion log and the configured waits. moving -
 * motion: from the request to the controller's done, past the controller's own in-position
 * time (LCM both ways, the controller's status cadence); settling - moves x settle_time: until
 * the encoders are within tolerance and slow enough, judged at the SYNC rate; extending and
 * retracting - n x extend_settle_ms: the coil write, the probe's travel and its read-back
 * polling; reading - the sampling intervals: the Modbus transactions; the rest of the wall
 * time: the start command, planning, computing, storing and the result's way back. */
static void print_breakdown(json_object *res, double wall, double motion, int moves, int readings,
			    double settle_s, double extend_s, double sample_s)
{
	double mv = state_s(res, "moving"), st = state_s(res, "settling");
	double ex = state_s(res, "extending"), re = state_s(res, "retracting");
	double rd = state_s(res, "reading"), total = state_s(res, "total_s");
	double own = mv - motion + st - moves * settle_s + ex - extend_s + re - extend_s + rd -
		     sample_s + wall - total;

	printf("     beyond the waits, ms per step: move request to done %.1f (x%d), settle "
	       "%.1f (x%d: the arm at rest %.1f after its done, the window closed %.1f late), "
	       "extend %.1f, retract %.1f, read %.1f (x%d each); outside the states "
	       "%.0f ms; in all %.2f s = %.1f%% of the wall time\n",
	       1e3 * (mv - motion) / moves, moves, 1e3 * (st - moves * settle_s) / moves, moves,
	       1e3 * state_s(res, "settle_rest_s") / moves,
	       1e3 * state_s(res, "settle_late_s") / moves,
	       readings ? 1e3 * (ex - extend_s) / readings : 0,
	       readings ? 1e3 * (re - extend_s) / readings : 0,
	       readings ? 1e3 * (rd - sample_s) / readings : 0, readings, 1e3 * (wall - total), own,
	       100 * own / wall);
}

/* The result's time_s, as the daemon measured it from state change to state change. */
static void print_states(json_object *res)
{
	json_object *tm, *v;
	double total = 0, waiting = 0;

	if (!json_object_object_get_ex(res, "time_s", &tm))
		return;
	if (json_object_object_get_ex(tm, "total_s", &v))
		total = json_object_get_double(v);
	if (json_object_object_get_ex(tm, "waiting_s", &v))
		waiting = json_object_get_double(v);
	printf("     time_s: total %.2f, waiting on robot and sensors %.2f, daemon's own %.3f "
	       "(%.1f%%);",
	       total, waiting, total - waiting, total > 0 ? 100 * (total - waiting) / total : 0);
	json_object_object_foreach(tm, key, val)
	{
		if (strcmp(key, "total_s") && strcmp(key, "waiting_s") &&
		    json_object_get_double(val) > 0)
			printf(" %s %.3f", key, json_object_get_double(val));
	}
	printf("\n");
}

int main(int argc, char **argv)
{
	char cfgpath[512], work[] = "/tmp/headcal-bench-XXXXXX";
	const char *config = NULL;
	int runs = 3, idle = 10, idle_before = 0, states = 0, smaps = 0, i;
	struct hc_error err = {0};
	struct hc_session_opts o = {0};
	struct hc_session *s;
	const struct hc_config *cfg;

	for (i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "--config") && i + 1 < argc)
			config = argv[++i];
		else if (!strcmp(argv[i], "--runs") && i + 1 < argc)
			runs = atoi(argv[++i]);
		else if (!strcmp(argv[i], "--idle") && i + 1 < argc)
			idle = atoi(argv[++i]);
		else if (!strcmp(argv[i], "--idle-before"))
			idle_before = 1;
		else if (!strcmp(argv[i], "--smaps"))
			smaps = 1;
		else if (!strcmp(argv[i], "--states"))
			states = 1;
		else {
			fprintf(stderr,
				"usage: %s [--config FILE] [--runs N] [--idle S] [--idle-before] "
				"[--states] [--smaps]\n",
				argv[0]);
			return 2;
		}
	}
	if (!config) {
		snprintf(cfgpath, sizeof(cfgpath), "%s/examples/cell.conf", HEADCAL_SOURCE_DIR);
		config = cfgpath;
	}
	if (hc_sim_private_net(&err) < 0 || !mkdtemp(work)) {
		fprintf(stderr, "bench_calibration: %s\n", err.msg[0] ? err.msg : strerror(errno));
		return 1;
	}
	o.config = config;
	o.workdir = work;
	o.stop_fd = -1;
	o.headcal = HEADCAL_BENCH_HEADCAL; /* this build's programs (bench/CMakeLists.txt) */
	o.headcald = HEADCAL_BENCH_HEADCALD;
	s = hc_session_start(&o, &err);
	if (!s) {
		fprintf(stderr, "bench_calibration: %s\n", err.msg);
		return 1;
	}
	cfg = hc_session_config(s);
	printf("config %s, %d runs, work %s\n", config, runs, work);
	if (idle_before)
		idle_window(s, idle, " before the calibrations");
	printf("%4s %9s %9s %9s %9s %9s %9s %8s\n", "run", "wall_s", "motion_s", "settle_s",
	       "probe_s", "sample_s", "overhd_s", "overhd%");
	for (i = 0; i < runs; i++) {
		struct hc_session_run run = {.mode = -1};
		double t0 = now_s(), wall, motion, before, settle, probe, sample, need;
		int moves0, moves, readings = 0, k;
		json_object *res, *axes;

		before = motion_time(hc_session_path(s, "sim.log"), &moves0);
		res = hc_session_calibrate(s, &run, &err);
		wall = now_s() - t0;
		if (!res) {
			fprintf(stderr, "bench_calibration: %s\n", err.msg);
			hc_session_stop(s);
			return 1;
		}
		motion = motion_time(hc_session_path(s, "sim.log"), &moves) - before;
		if (json_object_object_get_ex(res, "axes", &axes))
			for (k = 0; k < (int)json_object_array_length(axes); k++) {
				json_object *r, *a = json_object_array_get_idx(axes, (size_t)k);
				if (json_object_object_get_ex(a, "readings", &r))
					readings += 2 * (int)json_object_array_length(r);
			}
		/* every reading waits for a settle, an extend and its samples */
		settle = readings * (double)cfg->cycle.settle_ns * 1e-9;
		probe = sample = 0;
		for (k = 0; k < cfg->sensors.n_sensors; k++) {
			const struct hc_sensor_cfg *sc = &cfg->sensors.sensor[k];
			int per_axis = readings / cfg->sensors.n_sensors;
			if (sc->extend_coil >= 0)
				probe += per_axis * sc->extend_settle_ms * 1e-3;
			sample += per_axis * (sc->samples - 1) * sc->sample_interval_ms * 1e-3;
		}
		need = motion + settle + probe + sample;
		printf(
		    "%4d %9.2f %9.2f %9.2f %9.2f %9.2f %9.2f %7.1f%%   (%d moves, %d readings)\n",
		    i + 1, wall, motion, settle, probe, sample, wall - need,
		    100 * (wall - need) / wall, moves - moves0, readings);
		if (states) {
			print_states(res);
			print_breakdown(res, wall, motion, moves - moves0, readings,
					(double)cfg->cycle.settle_ns * 1e-9, probe, sample);
		}
		print_accuracy(res);
		json_object_put(res);
	}
	idle_window(s, idle, "");
	if (smaps)
		print_smaps(hc_session_pid(s, 1));
	hc_session_stop(s);
	return 0;
}
