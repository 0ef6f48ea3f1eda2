/* headcal abort and headcal confirm: the two commands that carry no arguments but the config,
 * sent to headcald and answered by it (abort: probe back, motion stopped; confirm: the robot
 * is where the manual step asked, which the daemon checks against the encoders). */
#include "hc_cli.h"
#include <headcal/hc_config.h>

#include <lcmtypes/headcal_command_t.h>

#include <getopt.h>
#include <stdio.h>

static int plain_command(int argc, char **argv, const char *name, int command)
{
	static const struct option opts[] = {{"config", required_argument, NULL, 'c'},
					     {"help", no_argument, NULL, 'h'},
					     {NULL, 0, NULL, 0}};
	static struct hc_config cfg;
	const char *path = NULL;
	int c, rc;

	while ((c = getopt_long(argc, argv, "c:h", opts, NULL)) != -1) {
		if (c == 'c') {
			path = optarg;
		} else if (c == 'h') {
			printf("usage: headcal %s [--config FILE]\n", name);
			return HC_EXIT_OK;
		} else {
			return HC_EXIT_USAGE;
		}
	}
	if (optind < argc)
		return HC_EXIT_USAGE;
	rc = hc_cli_load_config(path, &cfg);
	if (rc)
		return rc;
	return hc_cli_command(&cfg, command, 0, 0, 0, NULL, 5000, NULL);
}

int hc_cli_abort(int argc, char **argv)
{
	return plain_command(argc, argv, "abort", HEADCAL_COMMAND_T_ABORT);
}

int hc_cli_confirm(int argc, char **argv)
{
	return plain_command(argc, argv, "confirm", HEADCAL_COMMAND_T_CONFIRM);
}
