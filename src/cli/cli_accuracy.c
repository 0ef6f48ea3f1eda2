/* headcal accuracy: predict the calibration's accuracy by Monte Carlo (docs/accuracy.md). */
#include <headcal/hc_accuracy.h>
#include "hc_cli.h"
#include "hc_clock.h"
#include <headcal/hc_config.h>

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <time.h>
#include <unistd.h>

#define DEG (M_PI / 180.0)

static void usage(FILE *out)
{
	fprintf(
	    out,
	    "usage: headcal accuracy [--config FILE] [--trials N] [--seed S] [--json]\n"
	    "                        [--plot FILE.png] [--offsets-deg SIGMA] [--progress]\n\n"
	    "Predict by Monte Carlo how accurate a rotation calibration of the configured robot\n"
	    "will be at the planner's optimum, its worst point and the middle of the admissible\n"
	    "stretch, holding the arm or reapproaching, and compare the classic 4-point method.\n"
	    "The error model is the config's [accuracy] section (docs/accuracy.md).\n\n"
	    "  --config FILE       the config (default %s)\n"
	    "  --trials N          Monte Carlo trials (default [accuracy] trials, 20000)\n"
	    "  --seed S            seed of the random streams (default [accuracy] seed, 1)\n"
	    "  --json              print JSON instead of the table\n"
	    "  --plot FILE.png     also draw the rows as a bar chart (PNG)\n"
	    "  --offsets-deg SIGMA add constant per-robot joint offsets, 1 sigma in deg\n"
	    "  --progress          show a progress bar on stderr even when it is not a terminal\n\n"
	    "exit status: 0 ok, 1 failure, 2 usage or config error, 3 an axis is unreachable\n",
	    HC_DEFAULT_CONFIG);
}

struct progress {
	int force, tty, shown;
	double start; /* hc_clock_mono_s */
};

/* A bar on stderr, only once a run has proved slow (or when asked). */
static int show_progress(void *user, int done, int total)
{
	struct progress *p = user;
	const int width = 40;
	int i, fill;

	if (!p->force &&
	    (!p->tty || (!p->shown && (done == total || hc_clock_mono_s() - p->start < 0.5))))
		return 0;
	p->shown = 1;
	fill = (int)((long long)width * done / total);
	fputs("\raccuracy [", stderr);
	for (i = 0; i < width; i++)
		fputc(i < fill ? '#' : ' ', stderr);
	fprintf(stderr, "] %3d%% %d/%d", (int)(100LL * done / total), done, total);
	if (done == total)
		fputc('\n', stderr);
	fflush(stderr);
	return 0;
}

static int parse_count(const char *opt, const char *v, long lo, long hi, long *out)
{
	char *end;
	long x;

	errno = 0;
	x = strtol(v, &end, 10);
	if (errno || end == v || *end || x < lo || x > hi) {
		fprintf(stderr, "headcal accuracy: %s '%s': give an integer in [%ld, %ld]\n", opt,
			v, lo, hi);
		return -1;
	}
	*out = x;
	return 0;
}

int hc_cli_accuracy(int argc, char **argv)
{
	static const struct option opts[] = {
	    {"config", required_argument, NULL, 'c'},
	    {"trials", required_argument, NULL, 'n'},
	    {"seed", required_argument, NULL, 's'},
	    {"json", no_argument, NULL, 'j'},
	    {"plot", required_argument, NULL, 'p'},
	    {"offsets-deg", required_argument, NULL, 'o'},
	    {"progress", no_argument, NULL, 'P'},
	    {"help", no_argument, NULL, 'h'},
	    {NULL, 0, NULL, 0},
	};
	const char *config = HC_DEFAULT_CONFIG, *plot = NULL;
	long trials = -1, seed = -1;
	double offsets = -1;
	int json = 0, c, rc;
	struct progress prog = {0};
	struct hc_config *cfg = NULL;
	struct hc_accuracy_result *res = NULL;
	struct hc_error err;

	optind = 1;
	opterr = 1;
	while ((c = getopt_long(argc, argv, "c:n:s:jp:o:Ph", opts, NULL)) != -1) {
		switch (c) {
		case 'c':
			config = optarg;
			break;
		case 'n':
			if (parse_count("--trials", optarg, 1, HC_ACC_MAX_TRIALS, &trials) < 0)
				return HC_EXIT_USAGE;
			break;
		case 's':
			if (parse_count("--seed", optarg, 0, 2147483647, &seed) < 0)
				return HC_EXIT_USAGE;
			break;
		case 'j':
			json = 1;
			break;
		case 'p': {
			size_t n = strlen(optarg);
			if (n < 5 || strcasecmp(optarg + n - 4, ".png")) {
				fprintf(
				    stderr,
				    "headcal accuracy: --plot '%s': the chart is a PNG; name it "
				    "FILE.png\n",
				    optarg);
				return HC_EXIT_USAGE;
			}
			plot = optarg;
			break;
		}
		case 'o': {
			char *end;
			offsets = strtod(optarg, &end);
			if (end == optarg || *end || !isfinite(offsets) || offsets < 0 ||
			    offsets > 10) {
				fprintf(
				    stderr,
				    "headcal accuracy: --offsets-deg '%s': give a sigma in deg, "
				    "0 to 10\n",
				    optarg);
				return HC_EXIT_USAGE;
			}
			break;
		}
		case 'P':
			prog.force = 1;
			break;
		case 'h':
			usage(stdout);
			return HC_EXIT_OK;
		default:
			usage(stderr);
			return HC_EXIT_USAGE;
		}
	}
	if (optind < argc) {
		fprintf(stderr, "headcal accuracy: unexpected argument '%s'\n", argv[optind]);
		usage(stderr);
		return HC_EXIT_USAGE;
	}

	cfg = calloc(1, sizeof(*cfg));
	res = calloc(1, sizeof(*res));
	if (!cfg || !res) {
		fprintf(stderr, "headcal accuracy: out of memory\n");
		rc = HC_EXIT_FAIL;
		goto out;
	}
	hc_error_clear(&err);
	if (hc_config_load(config, cfg, &err) < 0) {
		fprintf(stderr, "headcal accuracy: %s\n", err.msg);
		rc = HC_EXIT_USAGE;
		goto out;
	}
	if (trials < 0)
		trials = cfg->accuracy.trials;
	if (seed < 0)
		seed = cfg->accuracy.seed;
	if (offsets >= 0)
		cfg->accuracy.offset_sigma = offsets * DEG;

	prog.start = hc_clock_mono_s();
	prog.tty = isatty(STDERR_FILENO);
	rc = hc_accuracy_run(&cfg->robot, &cfg->planner, &cfg->accuracy, (int)trials,
			     (uint64_t)seed, show_progress, &prog, res, &err);
	if (rc < 0) {
		fprintf(stderr, "headcal accuracy: %s\n", err.msg);
		rc = rc == -EDOM     ? HC_EXIT_UNREACHABLE
		     : rc == -EINVAL ? HC_EXIT_USAGE
				     : HC_EXIT_FAIL;
		goto out;
	}
	if (json) {
		if (hc_accuracy_write_json(stdout, &cfg->robot, res, &err) < 0) {
			fprintf(stderr, "headcal accuracy: %s\n", err.msg);
			rc = HC_EXIT_FAIL;
			goto out;
		}
	} else {
		hc_accuracy_write_table(stdout, &cfg->robot, res);
	}
	if (plot && hc_accuracy_plot(plot, &cfg->robot, res, &err) < 0) {
		fprintf(stderr, "headcal accuracy: %s\n", err.msg);
		rc = HC_EXIT_FAIL;
		goto out;
	}
	rc = HC_EXIT_OK;
out:
	free(cfg);
	free(res);
	return rc;
}
