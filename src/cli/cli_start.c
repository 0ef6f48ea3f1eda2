/* headcal start: ask headcald for a calibration. */
#include "hc_cli.h"
#include <headcal/hc_config.h>

#include "hc_control.h"

#include <lcmtypes/headcal_command_t.h>

#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int hc_cli_start(int argc, char **argv)
{
	static const struct option opts[] = {
	    {"config", required_argument, NULL, 'c'},  {"axes", required_argument, NULL, 'a'},
	    {"repeats", required_argument, NULL, 'n'}, {"mode", required_argument, NULL, 'm'},
	    {"wait", no_argument, NULL, 'w'},	       {"socket", required_argument, NULL, 's'},
	    {"help", no_argument, NULL, 'h'},	       {NULL, 0, NULL, 0}};
	const char *path = NULL, *sock = NULL;
	int c, axes[2], n_axes = 0, repeats = 0, mode = HEADCAL_COMMAND_T_MODE_DEFAULT, wait = 0;
	struct hc_control_request r;
	char *end;
	int i;

	while ((c = getopt_long(argc, argv, "c:a:n:m:ws:h", opts, NULL)) != -1) {
		switch (c) {
		case 'c':
			path = optarg;
			break;
		case 'a':
			n_axes = hc_cli_parse_axes(optarg, axes);
			if (n_axes < 0) {
				fprintf(stderr, "headcal start: --axes x, y or x,y\n");
				return HC_EXIT_USAGE;
			}
			break;
		case 'n':
			repeats = (int)strtol(optarg, &end, 10);
			if (*end || repeats < 1 || repeats > 100) {
				fprintf(stderr, "headcal start: --repeats 1..100\n");
				return HC_EXIT_USAGE;
			}
			break;
		case 'm':
			if (!strcmp(optarg, "hold"))
				mode = HEADCAL_COMMAND_T_MODE_HOLD;
			else if (!strcmp(optarg, "reapproach"))
				mode = HEADCAL_COMMAND_T_MODE_REAPPROACH;
			else {
				fprintf(stderr, "headcal start: --mode hold or reapproach\n");
				return HC_EXIT_USAGE;
			}
			break;
		case 'w':
			wait = 1;
			break;
		case 's':
			sock = optarg;
			break;
		case 'h':
			printf("usage: headcal start [--config FILE] [--axes x,y] [--repeats N]\n"
			       "                     [--mode hold|reapproach] [--wait] [--socket "
			       "PATH]\n\n"
			       "Ask headcald for a calibration over its control socket (members of "
			       "the\n"
			       "operator group only); --wait follows it to the end (exit 0 when a "
			       "result\n"
			       "was stored, 75 when headcald went away before the end).\n");
			return HC_EXIT_OK;
		default:
			return HC_EXIT_USAGE;
		}
	}
	if (optind < argc)
		return HC_EXIT_USAGE;
	memset(&r, 0, sizeof(r));
	r.command = HC_CONTROL_START;
	r.repeats = repeats;
	r.mode = mode;
	r.n_axes = n_axes;
	for (i = 0; i < n_axes; i++)
		r.axes[i] = axes[i];
	r.follow = wait;
	return hc_cli_request(path, sock, &r, 0);
}
