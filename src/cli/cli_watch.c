/* headcal watch: a live view of the cycle with a progress bar, until the calibration ends. */
#include "hc_cli.h"
#include <headcal/hc_config.h>

#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>

int hc_cli_watch(int argc, char **argv)
{
	static const struct option opts[] = {{"config", required_argument, NULL, 'c'},
					     {"timeout", required_argument, NULL, 't'},
					     {"help", no_argument, NULL, 'h'},
					     {NULL, 0, NULL, 0}};
	static struct hc_config cfg;
	const char *path = NULL;
	double timeout = 0;
	int c, rc;

	while ((c = getopt_long(argc, argv, "c:t:h", opts, NULL)) != -1) {
		if (c == 'c') {
			path = optarg;
		} else if (c == 't') {
			timeout = atof(optarg);
		} else if (c == 'h') {
			printf("usage: headcal watch [--config FILE] [--timeout S]\n\n"
			       "Follow the running (or the next) calibration to its end: exit 0 "
			       "when it\n"
			       "stored a result, 1 when it stopped on a fault, 75 when headcald "
			       "restarted\n"
			       "before its end.\n");
			return HC_EXIT_OK;
		} else {
			return HC_EXIT_USAGE;
		}
	}
	rc = hc_cli_load_config(path, &cfg);
	if (rc)
		return rc;
	return hc_cli_follow(&cfg, 0, 0, timeout);
}
