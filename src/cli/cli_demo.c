/* headcal demo: the simulated cell and headcald as separate processes, a whole two-axis
 * calibration with a live view, the result beside the truth, the plan plot. */
#include "hc_cli.h"
#include <headcal/hc_config.h>
#include "hc_cycle.h"
#include <headcal/hc_plan.h>
#include <headcal/hc_plan_out.h>
#include "hc_sim_session.h"

#include <errno.h>
#include <getopt.h>
#include <json-c/json.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/signalfd.h>
#include <time.h>
#include <unistd.h>

#include <lcmtypes/headcal_cycle_status_t.h>

static void usage(FILE *out)
{
	fprintf(
	    out,
	    "usage: headcal demo [--config FILE] [--workdir DIR] [--state-dir DIR]\n"
	    "                    [--mode hold|reapproach] [--repeats N] [--plot FILE]\n"
	    "                    [--no-netns] [--timeout S]\n\n"
	    "Start a simulated cell (headcal sim) and the daemon (headcald) as separate\n"
	    "processes, run a whole two-axis calibration with a live view, print the result\n"
	    "beside the cell's truth and the predicted uncertainty, write the plan plot, and\n"
	    "stop everything it started.\n\n"
	    "  --config FILE    the cell (default: examples/cell.conf, a SCARA;\n"
	    "                   examples/arm6-cell.conf is a six-joint arm)\n"
	    "  --workdir DIR    derived config, CAN bus, truth, logs (default: a new /tmp dir)\n"
	    "  --state-dir DIR  where the daemon stores results (default: WORKDIR/state)\n"
	    "  --mode M         hold (only the end link turns) or reapproach\n"
	    "  --repeats N      reading pairs per axis (default: the config's)\n"
	    "  --plot FILE      the plan plot, .png or .svg (default: WORKDIR/plan.png)\n"
	    "  --no-netns       stay in this network namespace (LCM multicast must work here)\n"
	    "  --timeout S      give up after S seconds (default 600)\n");
}

static const char *default_config(char *buf, size_t len)
{
	char self[512];
	ssize_t k = readlink("/proc/self/exe", self, sizeof(self) - 1);

	/* from the build tree the source's example; installed, the packaged one */
	if (k > 0 && strncmp(self, "/usr/", 5) != 0) {
		snprintf(buf, len, "%s/examples/cell.conf", HEADCAL_SOURCE_DIR);
		if (access(buf, R_OK) == 0)
			return buf;
	}
	snprintf(buf, len, "%s/examples/cell.conf", HC_DATADIR);
	return buf;
}

struct view {
	int tty;
	char last[256];
};

static void progress(void *user, const struct hc_session_progress *p)
{
	struct view *v = user;
	char bar[31], line[256];
	int k, fill = (int)lround(p->progress * 30);

	for (k = 0; k < 30; k++)
		bar[k] = k < fill ? '#' : '.';
	bar[30] = '\0';
	snprintf(line, sizeof(line), "  [%s] %3.0f%% %-11s %.58s", bar, p->progress * 100,
		 p->state_name, p->message);
	if (!strcmp(line, v->last))
		return;
	snprintf(v->last, sizeof(v->last), "%s", line);
	printf(v->tty ? "\r%s\033[K" : "%s\n", line);
	fflush(stdout);
}

static double num(json_object *o, const char *a, const char *b)
{
	json_object *v;

	if (!json_object_object_get_ex(o, a, &v))
		return NAN;
	if (b && !json_object_object_get_ex(v, b, &v))
		return NAN;
	return json_object_is_type(v, json_type_null) ? NAN : json_object_get_double(v);
}

static int row(const char *what, double meas, double truth, double sigma)
{
	double e = meas - truth, z = fabs(e) / sigma;

	printf("  %-16s %12.5f mm %12.5f mm %+9.2f um %9.2f um %7.1f\n", what, meas * 1e3,
	       truth * 1e3, e * 1e6, sigma * 1e6, z);
	return isfinite(z) && z <= 3;
}

static int report(json_object *res, const struct hc_sim_truth *t)
{
	json_object *axes, *id;
	int ok = 1, i, k;

	json_object_object_get_ex(res, "id", &id);
	printf("\nresult %s (%s, %.1f s):\n", id ? json_object_get_string(id) : "?",
	       json_object_get_string(json_object_object_get(res, "mode")),
	       num(res, "duration_s", NULL));
	printf("  %-16s %15s %15s %12s %12s %7s\n", "", "measured", "truth", "error",
	       "predicted 1s", "err/s");
	ok &= row("head offset tx", num(res, "offset", "tx_m"), t->head[0],
		  num(res, "offset", "tx_sigma_m"));
	ok &= row("head offset ty", num(res, "offset", "ty_m"), t->head[1],
		  num(res, "offset", "ty_sigma_m"));
	if (json_object_object_get_ex(res, "axes", &axes))
		for (i = 0; i < (int)json_object_array_length(axes); i++) {
			json_object *a = json_object_array_get_idx(axes, (size_t)i), *sn;
			char what[64];
			if (!json_object_object_get_ex(a, "sensor", &sn))
				continue;
			for (k = 0; k < t->n_sensors; k++)
				if (!strcmp(t->sensor[k].name, json_object_get_string(sn)))
					break;
			if (k == t->n_sensors)
				continue;
			snprintf(what, sizeof(what), "%s zero", t->sensor[k].name);
			ok &= row(what, num(a, "sensor_zero_m", NULL), t->sensor[k].zero_nominal,
				  num(a, "sensor_zero_sigma_m", NULL));
		}
	printf("  every quantity within 3 predicted sigma of the truth: %s\n", ok ? "yes" : "NO");
	printf(
	    "  (truth in the frames the daemon measures in: the head offset in the end-link\n"
	    "   frame the encoders define, the sensor zeros as the nominal kinematics see them)\n");
	return ok;
}

static int plot(const struct hc_config *cfg, const char *path)
{
	struct hc_axis_plan plans[2];
	struct hc_error err = {0};
	int a;

	for (a = 0; a < 2; a++)
		if (hc_plan_axis(&cfg->robot, &cfg->planner, (enum hc_axis)a, &plans[a], &err) < 0)
			break;
	if (err.code == 0 && hc_plan_plot(path, &cfg->robot, &cfg->planner, plans, 2, &err) == 0) {
		printf("plan plot: %s\n", path);
		return 0;
	}
	fprintf(stderr, "headcal demo: plot: %s\n", err.msg);
	return -1;
}

int hc_cli_demo(int argc, char **argv)
{
	static const struct option opts[] = {{"config", required_argument, NULL, 'c'},
					     {"workdir", required_argument, NULL, 'w'},
					     {"state-dir", required_argument, NULL, 's'},
					     {"mode", required_argument, NULL, 'm'},
					     {"repeats", required_argument, NULL, 'r'},
					     {"plot", required_argument, NULL, 'p'},
					     {"no-netns", no_argument, NULL, 'n'},
					     {"timeout", required_argument, NULL, 't'},
					     {"help", no_argument, NULL, 'h'},
					     {NULL, 0, NULL, 0}};
	char cfgbuf[512], workbuf[256] = "/tmp/headcal-demo-XXXXXX", plotbuf[600];
	const char *config = NULL, *workdir = NULL, *state = NULL, *plotpath = NULL;
	struct hc_session_run run = {.mode = -1};
	struct hc_session_opts so = {0};
	struct hc_session *s = NULL;
	struct hc_error err = {0};
	struct view v = {.tty = isatty(STDOUT_FILENO)};
	json_object *res = NULL;
	int c, netns = 1, sfd, status = HC_EXIT_FAIL;
	sigset_t mask;

	optind = 1;
	while ((c = getopt_long(argc, argv, "c:w:s:m:r:p:nt:h", opts, NULL)) != -1) {
		switch (c) {
		case 'c':
			config = optarg;
			break;
		case 'w':
			workdir = optarg;
			break;
		case 's':
			state = optarg;
			break;
		case 'm':
			if (strcmp(optarg, "hold") && strcmp(optarg, "reapproach")) {
				fprintf(stderr, "headcal demo: --mode hold or reapproach\n");
				return HC_EXIT_USAGE;
			}
			run.mode = !strcmp(optarg, "hold") ? HC_EVAL_HOLD : HC_EVAL_REAPPROACH;
			break;
		case 'r':
			run.repeats = atoi(optarg);
			if (run.repeats < 1 || run.repeats > HC_EVAL_MAX_PAIRS) {
				fprintf(stderr, "headcal demo: --repeats 1..%d\n",
					HC_EVAL_MAX_PAIRS);
				return HC_EXIT_USAGE;
			}
			break;
		case 'p':
			plotpath = optarg;
			break;
		case 'n':
			netns = 0;
			break;
		case 't':
			run.timeout_s = atof(optarg);
			break;
		case 'h':
			usage(stdout);
			return HC_EXIT_OK;
		default:
			usage(stderr);
			return HC_EXIT_USAGE;
		}
	}
	if (optind != argc) {
		usage(stderr);
		return HC_EXIT_USAGE;
	}
	if (!config)
		config = default_config(cfgbuf, sizeof(cfgbuf));
	/* first, while this process has one thread: a network of its own for LCM multicast */
	if (netns && hc_sim_private_net(&err) < 0) {
		fprintf(
		    stderr,
		    "headcal demo: %s; staying in this network (LCM needs a multicast route: ip "
		    "route add 224.0.0.0/4 dev lo)\n",
		    err.msg);
		hc_error_clear(&err);
		netns = 0;
	}
	if (!workdir) {
		if (!mkdtemp(workbuf)) {
			fprintf(stderr, "headcal demo: %s: %s\n", workbuf, strerror(errno));
			return HC_EXIT_FAIL;
		}
		workdir = workbuf;
	}
	if (!plotpath) {
		snprintf(plotbuf, sizeof(plotbuf), "%s/plan.png", workdir);
		plotpath = plotbuf;
	}
	sigemptyset(&mask);
	sigaddset(&mask, SIGINT);
	sigaddset(&mask, SIGTERM);
	sigaddset(&mask, SIGHUP);
	sigprocmask(SIG_BLOCK, &mask, NULL);
	sfd = signalfd(-1, &mask, SFD_CLOEXEC | SFD_NONBLOCK);
	signal(SIGPIPE, SIG_IGN);

	printf("headcal demo: a whole calibration of a simulated cell (BY 5419 C1)\n"
	       "  config   %s\n  work     %s (derived config, logs, truth, results)\n"
	       "  network  %s\n",
	       config, workdir,
	       netns ? "a private namespace with a multicast route on lo"
		     : "this one (LCM multicast must reach lo)");
	printf("starting the simulated cell and headcald ...\n");
	fflush(stdout);
	so.config = config;
	so.workdir = workdir;
	so.state_dir = state;
	so.stop_fd = sfd;
	s = hc_session_start(&so, &err);
	if (!s) {
		fprintf(stderr, "headcal demo: %s\n", err.msg);
		status = err.code == -ENOENT || err.code == -EINVAL ? HC_EXIT_USAGE : HC_EXIT_FAIL;
		goto out;
	}
	printf("  the cell (robot %s) and headcald are ready; the encoders answer\n",
	       hc_session_config(s)->robot.name);
	if (hc_session_config(s)->cycle.motion == HC_MOTION_MANUAL) {
		/* nobody is at the pendant: the demo jogs through the controller and confirms */
		run.operator_jogs = 1;
		printf("  motion is manual: the demo plays the operator (jogs, then confirms)\n");
	}
	printf("calibrating axes x and y:\n");
	fflush(stdout);
	run.progress = progress;
	run.user = &v;
	res = hc_session_calibrate(s, &run, &err);
	if (v.tty)
		printf("\n");
	if (!res) {
		fprintf(stderr, "headcal demo: %s\n", err.msg);
		goto out;
	}
	report(res, hc_session_truth(s));
	plot(hc_session_config(s), plotpath);
	printf("results: headcal show --state-dir %s latest\n", hc_session_path(s, "state"));
	status = HC_EXIT_OK;
out:
	json_object_put(res);
	hc_session_stop(s); /* every process it started, by PID */
	if (s)
		printf("stopped the simulated cell and headcald\n");
	if (sfd >= 0)
		close(sfd);
	return status;
}
