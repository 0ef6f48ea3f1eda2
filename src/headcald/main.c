/* headcald: the calibration daemon. Only wiring: options, config, the daemon, its loop. */
#include <headcal/hc_config.h>
#include <headcal/hc_daemon_cfg.h>

#include "daemon.h"
#include "hc_log.h"

#include <getopt.h>
#include <malloc.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void usage(FILE *out)
{
	fprintf(out,
		"usage: headcald [--config FILE] [--check-config [FILE]] [--version]\n\n"
		"  -c, --config FILE     configuration (default %s)\n"
		"  -t, --check-config    validate, print the effective configuration, exit 0\n"
		"                        (valid) or 2 (not)\n"
		"  -V, --version         print the version\n\nSee headcald(8).\n",
		HC_DEFAULT_CONFIG);
}

int main(int argc, char **argv)
{
	static const struct option opts[] = {
	    {"config", required_argument, NULL, 'c'},
	    {"check-config", optional_argument, NULL, 't'},
	    {"version", no_argument, NULL, 'V'},
	    {"help", no_argument, NULL, 'h'},
	    {NULL, 0, NULL, 0},
	};
	const char *path = HC_DEFAULT_CONFIG;
	static struct hc_config cfg;
	struct hc_error err;
	struct hcd *d;
	int c, check = 0, rc;

	while ((c = getopt_long(argc, argv, "c:tVh", opts, NULL)) != -1) {
		switch (c) {
		case 'c':
			path = optarg;
			break;
		case 't':
			check = 1;
			if (optarg)
				path = optarg;
			else if (optind < argc && argv[optind][0] != '-')
				path = argv[optind++];
			break;
		case 'V':
			printf("headcald %s\n", HEADCAL_VERSION);
			return 0;
		case 'h':
			usage(stdout);
			return 0;
		default:
			usage(stderr);
			return 2;
		}
	}
	if (optind < argc) {
		usage(stderr);
		return 2;
	}
	hc_error_clear(&err);
	if (hc_config_load(path, &cfg, &err) < 0 || hc_config_check_motion(&cfg, &err) < 0) {
		hc_log(HC_LOG_ERR, "%s", err.msg);
		return 2;
	}
	if (check) {
		hc_config_print(stdout, &cfg);
		return 0;
	}
	/* one malloc arena for every thread: the others allocate nothing after start-up, and
	 * with memory locked each further arena would hold 132 kB resident (docs/daemon.md,
	 * "Memory") */
	mallopt(M_ARENA_MAX, 1);
	d = hcd_create(&cfg, &err);
	if (!d) {
		hc_log(HC_LOG_ERR, "%s", err.msg);
		return 1;
	}
	rc = hcd_run(d);
	hcd_destroy(d);
	return rc < 0 ? 1 : 0;
}
