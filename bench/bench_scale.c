/* N simulated cells on one host (issue 16, goal 5): N headcald + `headcal sim` pairs, each in
 * its own network namespace (LCM multicast on its own lo, its own Modbus ports, CAN bus
 * directory, link key and control socket), all calibrating at once; every calibration's time
 * against a lone cell's measured in the same run, and each idle daemon's CPU and memory.
 *
 *   build/bench_scale [--cells N] [--idle S] [--config FILE] [--limit R]
 *                     [--set SECTION.KEY=VALUE]... [--states]
 *
 * --set overrides a key of every cell's config (e.g. can.rt_priority=0: the acquisition
 * thread at SCHED_OTHER, as an unprivileged user gets it). --states adds, per calibration,
 * where the daemon's clock says its time went (the result's time_s, seconds per cycle state).
 *
 * Phases: cell 1 alone calibrates (the lone reference, before); the other cells start and all
 * idle for S seconds (each daemon's utime + stime from /proc over the window, as % of one
 * CPU, and its VmRSS); all N calibrate at once; the others stop and cell 1 calibrates alone
 * again (the lone reference, after). A calibration's time is the stored result's duration_s
 * (the daemon's clock from start to result); the wall time around it, from the control
 * socket's start to the result read back, is printed beside it. The reference is the mean of
 * the two lone runs. Exit status: 0 when every concurrent calibration took at most R (1.10)
 * times the reference, 1 when one took longer, 2 on a usage error or when a cell failed.
 *
 * Each cell runs in a child process of its own, which makes its namespace with
 * hc_sim_private_net and drives its session; the parent only measures, from /proc. */
#define _GNU_SOURCE /* nftw, pipe2 */
#include <headcal/hc_config.h>
#include "hc_sim_session.h"

#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <json-c/json.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define MAX_CELLS 32
#define MAX_SETS  16

/* the --set overrides, given to every cell's session */
static struct hc_cfg_override sets[MAX_SETS];
static char set_text[MAX_SETS][256];
static int n_sets;

/* Split "SECTION.KEY=VALUE" into sets[]. 0, or -1 when malformed or too many. */
static int add_set(const char *arg)
{
	char *t, *dot, *eq;

	if (n_sets == MAX_SETS || strlen(arg) >= sizeof(set_text[0]))
		return -1;
	t = set_text[n_sets];
	snprintf(t, sizeof(set_text[0]), "%s", arg);
	dot = strchr(t, '.');
	eq = strchr(t, '=');
	if (!dot || !eq || dot > eq || dot == t || eq == dot + 1)
		return -1;
	*dot = *eq = '\0';
	sets[n_sets++] = (struct hc_cfg_override){t, dot + 1, eq + 1};
	return 0;
}

struct cell {
	pid_t child;   /* the process that runs the session */
	int cmd;       /* parent -> child: 'c' calibrate, 'q' stop */
	int res;       /* child -> parent: one line per answer */
	pid_t daemon;  /* headcald */
	pid_t sim;     /* headcal sim */
	char work[96]; /* its work directory */
};

struct cpu {
	double daemon, sim; /* CPU seconds */
};

/* one calibration's figures, as the child reported them */
struct calib {
	double duration; /* result's duration_s */
	double wall;	 /* start to result, from the outside */
	double cpu_d, cpu_s;
	int readings;
	char states[1024]; /* the result's time_s, as JSON */
};

static double now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* utime + stime of pid in seconds, NAN when it cannot be read. */
static double proc_cpu(pid_t pid)
{
	char path[64], buf[2048], *p;
	unsigned long ut, st;
	FILE *f;

	snprintf(path, sizeof(path), "/proc/%d/stat", (int)pid);
	f = fopen(path, "r");
	if (!f)
		return NAN;
	if (!fgets(buf, sizeof(buf), f)) {
		fclose(f);
		return NAN;
	}
	fclose(f);
	p = strrchr(buf, ')');
	if (!p ||
	    sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %lu %lu", &ut, &st) != 2)
		return NAN;
	return (double)(ut + st) / (double)sysconf(_SC_CLK_TCK);
}

/* A "Key:  N kB" line of /proc/PID/status, -1 when missing. */
static long proc_status_kb(pid_t pid, const char *key)
{
	char path[64], buf[256];
	size_t l = strlen(key);
	long v = -1;
	FILE *f;

	snprintf(path, sizeof(path), "/proc/%d/status", (int)pid);
	f = fopen(path, "r");
	while (f && fgets(buf, sizeof(buf), f))
		if (!strncmp(buf, key, l) && buf[l] == ':') {
			v = strtol(buf + l + 1, NULL, 10);
			break;
		}
	if (f)
		fclose(f);
	return v;
}

/* The host's busy and total jiffies from /proc/stat (all CPUs). */
static void host_cpu(double *busy, double *total)
{
	unsigned long long v[8] = {0};
	FILE *f = fopen("/proc/stat", "r");
	int i;

	*busy = *total = 0;
	if (!f)
		return;
	if (fscanf(f, "cpu %llu %llu %llu %llu %llu %llu %llu %llu", &v[0], &v[1], &v[2], &v[3],
		   &v[4], &v[5], &v[6], &v[7]) == 8) {
		for (i = 0; i < 8; i++)
			*total += (double)v[i];
		*busy = *total - (double)v[3] - (double)v[4]; /* minus idle and iowait */
	}
	fclose(f);
}

static void loadavg(char *out, size_t len)
{
	FILE *f = fopen("/proc/loadavg", "r");
	double a = 0, b = 0, c = 0;

	if (f && fscanf(f, "%lf %lf %lf", &a, &b, &c) == 3)
		snprintf(out, len, "%.2f %.2f %.2f", a, b, c);
	else
		snprintf(out, len, "?");
	if (f)
		fclose(f);
}

/* Read one line (without its newline) from fd; 0, or -1 at end of file or on an error. */
static int read_line(int fd, char *buf, size_t len)
{
	size_t n = 0;
	char c;

	for (;;) {
		ssize_t r = read(fd, &c, 1);
		if (r < 0 && errno == EINTR)
			continue;
		if (r <= 0)
			return -1;
		if (c == '\n')
			break;
		if (n + 1 < len)
			buf[n++] = c;
	}
	buf[n] = '\0';
	return 0;
}

static void say(int fd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void say(int fd, const char *fmt, ...)
{
	char buf[2048];
	va_list ap;
	int n;

	va_start(ap, fmt);
	n = vsnprintf(buf, sizeof(buf), fmt, ap);
	va_end(ap);
	if (n > (int)sizeof(buf) - 1)
		n = (int)sizeof(buf) - 1;
	if (write(fd, buf, (size_t)n) < 0)
		_exit(2);
}

static int remove_one(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
	(void)st;
	(void)flag;
	(void)ftw;
	return remove(path) < 0 ? -1 : 0;
}

/* The child: its own namespace and session, then calibrations on request until 'q' or EOF. */
static int cell_main(int index, const char *config, int cmd, int res)
{
	char work[] = "/tmp/headcal-scale-XXXXXX";
	struct hc_error err = {0};
	struct hc_session_opts o = {0};
	struct hc_session *s;
	int failed = 0;
	char c;

	if (hc_sim_private_net(&err) < 0 || !mkdtemp(work)) {
		say(res, "E cell %d: %s\n", index, err.msg[0] ? err.msg : strerror(errno));
		return 2;
	}
	o.config = config;
	o.workdir = work;
	o.stop_fd = -1;
	o.overrides = sets;
	o.n_overrides = n_sets;
	o.headcal = HEADCAL_BENCH_HEADCAL; /* this build's programs (bench/CMakeLists.txt) */
	o.headcald = HEADCAL_BENCH_HEADCALD;
	o.ready_timeout_ms = 120000; /* N cells start on two cores */
	s = hc_session_start(&o, &err);
	if (!s) {
		say(res, "E cell %d: %s\n", index, err.msg);
		return 2;
	}
	say(res, "R %d %d %s\n", (int)hc_session_pid(s, 1), (int)hc_session_pid(s, 0), work);
	while (read(cmd, &c, 1) == 1 && c == 'c') {
		struct hc_session_run run = {.mode = -1};
		double t0 = now_s(), wall, duration = NAN;
		json_object *r, *v, *axes, *tm;
		const char *states = "{}";
		int readings = 0, k;

		r = hc_session_calibrate(s, &run, &err);
		wall = now_s() - t0;
		if (!r) {
			say(res, "E cell %d: %s (logs kept in %s)\n", index, err.msg, work);
			failed = 1;
			continue;
		}
		if (json_object_object_get_ex(r, "duration_s", &v))
			duration = json_object_get_double(v);
		if (json_object_object_get_ex(r, "axes", &axes))
			for (k = 0; k < (int)json_object_array_length(axes); k++) {
				json_object *a = json_object_array_get_idx(axes, (size_t)k), *rd;
				if (json_object_object_get_ex(a, "readings", &rd))
					readings += 2 * (int)json_object_array_length(rd);
			}
		if (json_object_object_get_ex(r, "time_s", &tm))
			states = json_object_to_json_string_ext(tm, JSON_C_TO_STRING_PLAIN);
		say(res, "C %.4f %.4f %d %s\n", duration, wall, readings, states);
		json_object_put(r);
	}
	hc_session_stop(s);
	if (!failed) /* its work directory goes with it; a failed cell's logs stay */
		nftw(work, remove_one, 16, FTW_DEPTH | FTW_PHYS);
	return 0;
}

static int cell_start(struct cell *c, int index, const char *config)
{
	int to[2], from[2];

	/* close-on-exec: no cell's headcald or sim holds another cell's pipe open */
	if (pipe2(to, O_CLOEXEC) < 0 || pipe2(from, O_CLOEXEC) < 0)
		return -errno;
	fflush(stdout);
	c->child = fork();
	if (c->child < 0)
		return -errno;
	if (c->child == 0) {
		close(to[1]);
		close(from[0]);
		_exit(cell_main(index, config, to[0], from[1]));
	}
	close(to[0]);
	close(from[1]);
	c->cmd = to[1];
	c->res = from[0];
	return 0;
}

/* Wait for the child's "R" line. 0, or -1 with the reason printed. */
static int cell_ready(struct cell *c, int index)
{
	char line[512];
	int d, s;

	if (read_line(c->res, line, sizeof(line)) < 0) {
		fprintf(stderr, "bench_scale: cell %d exited before it was ready\n", index);
		return -1;
	}
	if (sscanf(line, "R %d %d %95s", &d, &s, c->work) != 3) {
		fprintf(stderr, "bench_scale: %s\n", line[0] == 'E' ? line + 2 : line);
		return -1;
	}
	c->daemon = d;
	c->sim = s;
	return 0;
}

static void cell_stop(struct cell *c)
{
	int st;

	if (c->child <= 0)
		return;
	if (write(c->cmd, "q", 1) < 0) {
		/* it is gone already; reaped below */
	}
	close(c->cmd);
	close(c->res);
	waitpid(c->child, &st, 0);
	c->child = 0;
}

/* One line of where the daemon's clock says the calibration's time went (its time_s). */
static void print_states(const char *who, const struct calib *c)
{
	json_object *tm = json_tokener_parse(c->states);

	printf("  %s time_s:", who);
	if (tm && json_object_is_type(tm, json_type_object)) {
		json_object_object_foreach(tm, key, val)
		{
			if (json_object_get_double(val) > 0)
				printf(" %s %.3f", key, json_object_get_double(val));
		}
	}
	printf("\n");
	json_object_put(tm);
}

/* Ask cells first..last-1 to calibrate at once and collect their answers. 0, or -1. */
static int calibrate(struct cell *cells, int first, int last, struct calib *out, double *busy)
{
	char line[2048];
	double b0, t0, b1, t1;
	int i, rc = 0;

	for (i = first; i < last; i++) {
		out[i].cpu_d = proc_cpu(cells[i].daemon);
		out[i].cpu_s = proc_cpu(cells[i].sim);
	}
	host_cpu(&b0, &t0);
	for (i = first; i < last; i++)
		if (write(cells[i].cmd, "c", 1) != 1)
			return -1;
	for (i = first; i < last; i++) {
		if (read_line(cells[i].res, line, sizeof(line)) < 0 ||
		    sscanf(line, "C %lf %lf %d %1023[^\n]", &out[i].duration, &out[i].wall,
			   &out[i].readings, out[i].states) != 4) {
			fprintf(stderr, "bench_scale: %s\n",
				line[0] == 'E' ? line + 2 : "a cell exited");
			rc = -1;
			continue;
		}
		out[i].cpu_d = proc_cpu(cells[i].daemon) - out[i].cpu_d;
		out[i].cpu_s = proc_cpu(cells[i].sim) - out[i].cpu_s;
	}
	host_cpu(&b1, &t1);
	*busy = t1 > t0 ? 100 * (b1 - b0) / (t1 - t0) : NAN;
	return rc;
}

int main(int argc, char **argv)
{
	static struct cell cells[MAX_CELLS];
	static struct calib lone1[1], lone2[1], par[MAX_CELLS];
	double idle_cpu_d[MAX_CELLS], idle_cpu_s[MAX_CELLS];
	long rss[MAX_CELLS], lck[MAX_CELLS];
	double ref, worst = 0, busy, b0, t0, b1, t1;
	char cfgpath[512], la[64];
	const char *config = NULL;
	int n = 8, idle = 30, states = 0, i, rc = 0;
	double limit = 1.10, t_idle;

	for (i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "--cells") && i + 1 < argc)
			n = atoi(argv[++i]);
		else if (!strcmp(argv[i], "--idle") && i + 1 < argc)
			idle = atoi(argv[++i]);
		else if (!strcmp(argv[i], "--config") && i + 1 < argc)
			config = argv[++i];
		else if (!strcmp(argv[i], "--limit") && i + 1 < argc)
			limit = atof(argv[++i]);
		else if (!strcmp(argv[i], "--states"))
			states = 1;
		else if (!strcmp(argv[i], "--set") && i + 1 < argc && add_set(argv[i + 1]) == 0)
			i++;
		else
			n = 0;
	}
	if (n < 1 || n > MAX_CELLS || idle < 1 || !(limit > 1)) {
		fprintf(stderr,
			"usage: %s [--cells N (1..%d, 8)] [--idle S (30)] [--config FILE "
			"(examples/cell.conf)] [--limit R (1.10)]\n"
			"       [--set SECTION.KEY=VALUE]... (every cell's config) [--states]\n"
			"exit status 0: every concurrent calibration within R x a lone one's, "
			"1: not, 2: usage or a cell failed\n",
			argv[0], MAX_CELLS);
		return 2;
	}
	if (!config) {
		snprintf(cfgpath, sizeof(cfgpath), "%s/examples/cell.conf", HEADCAL_SOURCE_DIR);
		config = cfgpath;
	}
	signal(SIGPIPE, SIG_IGN);
	loadavg(la, sizeof(la));
	printf("config %s, %d cells, idle window %d s, %ld CPUs, load average %s\n", config, n,
	       idle, sysconf(_SC_NPROCESSORS_ONLN), la);
	for (i = 0; i < n_sets; i++)
		printf("set [%s] %s = %s\n", sets[i].section, sets[i].key, sets[i].value);

	/* 1. the lone reference, before */
	if (cell_start(&cells[0], 1, config) < 0 || cell_ready(&cells[0], 1) < 0)
		goto fail;
	if (calibrate(cells, 0, 1, par, &busy) < 0)
		goto fail;
	lone1[0] = par[0];
	loadavg(la, sizeof(la));
	printf("lone before: %.2f s (wall %.2f s, %d readings); headcald %.2f s CPU, sim %.2f s; "
	       "host busy %.0f%%, load average %s\n",
	       lone1[0].duration, lone1[0].wall, lone1[0].readings, lone1[0].cpu_d, lone1[0].cpu_s,
	       busy, la);
	fflush(stdout);

	/* 2. the others, one after the other */
	for (i = 1; i < n; i++)
		if (cell_start(&cells[i], i + 1, config) < 0 || cell_ready(&cells[i], i + 1) < 0)
			goto fail;

	/* 3. all idle */
	for (i = 0; i < n; i++) {
		idle_cpu_d[i] = proc_cpu(cells[i].daemon);
		idle_cpu_s[i] = proc_cpu(cells[i].sim);
	}
	host_cpu(&b0, &t0);
	t_idle = now_s();
	sleep((unsigned)idle); /* the measuring window, not a wait for a peer */
	t_idle = now_s() - t_idle;
	host_cpu(&b1, &t1);
	for (i = 0; i < n; i++) {
		idle_cpu_d[i] = 100 * (proc_cpu(cells[i].daemon) - idle_cpu_d[i]) / t_idle;
		idle_cpu_s[i] = 100 * (proc_cpu(cells[i].sim) - idle_cpu_s[i]) / t_idle;
		rss[i] = proc_status_kb(cells[i].daemon, "VmRSS");
		lck[i] = proc_status_kb(cells[i].daemon, "VmLck");
	}
	loadavg(la, sizeof(la));
	printf("all %d idle over %.1f s: host busy %.0f%%, load average %s\n", n, t_idle,
	       t1 > t0 ? 100 * (b1 - b0) / (t1 - t0) : NAN, la);
	fflush(stdout);

	/* 4. all at once */
	if (calibrate(cells, 0, n, par, &busy) < 0)
		goto fail;
	loadavg(la, sizeof(la));
	printf("all %d at once: host busy %.0f%%, load average %s\n", n, busy, la);
	fflush(stdout);

	/* 5. the lone reference, after */
	for (i = 1; i < n; i++)
		cell_stop(&cells[i]);
	{
		struct calib keep = par[0];
		if (calibrate(cells, 0, 1, par, &busy) < 0)
			goto fail;
		lone2[0] = par[0];
		par[0] = keep;
	}
	loadavg(la, sizeof(la));
	printf("lone after: %.2f s (wall %.2f s, %d readings); headcald %.2f s CPU, sim %.2f s; "
	       "host busy %.0f%%, load average %s\n",
	       lone2[0].duration, lone2[0].wall, lone2[0].readings, lone2[0].cpu_d, lone2[0].cpu_s,
	       busy, la);
	cell_stop(&cells[0]);

	ref = (lone1[0].duration + lone2[0].duration) / 2;
	printf("\nreference (mean of the lone runs): %.2f s\n", ref);
	printf("%4s %10s %8s %7s %12s %10s %11s %9s %9s %9s\n", "cell", "duration_s", "wall_s",
	       "ratio", "headcald_cpu", "sim_cpu", "idle_headcald", "idle_sim", "VmRSS_kB",
	       "VmLck_kB");
	for (i = 0; i < n; i++) {
		double r = par[i].duration / ref;
		if (r > worst)
			worst = r;
		printf("%4d %10.2f %8.2f %7.3f %11.1f%% %9.1f%% %12.2f%% %8.2f%% %9ld %9ld\n",
		       i + 1, par[i].duration, par[i].wall, r, 100 * par[i].cpu_d / par[i].duration,
		       100 * par[i].cpu_s / par[i].duration, idle_cpu_d[i], idle_cpu_s[i], rss[i],
		       lck[i]);
	}
	if (states) {
		print_states("lone before", &lone1[0]);
		print_states("lone after", &lone2[0]);
		for (i = 0; i < n; i++) {
			char who[32];
			snprintf(who, sizeof(who), "cell %d", i + 1);
			print_states(who, &par[i]);
		}
	}
	printf("worst ratio %.3f, limit %.2f: %s\n", worst, limit,
	       worst <= limit ? "the goal holds" : "the goal does NOT hold");
	return worst <= limit ? 0 : 1;
fail:
	for (i = 0; i < n; i++)
		cell_stop(&cells[i]);
	(void)rc;
	return 2;
}
