/* headcal verify: ask headcald for a short check of the last full calibration (the same
 * stations, a few reading pairs) over the operator's control socket, follow it to its end and
 * exit with its verdict. */
#include "hc_cli.h"
#include <headcal/hc_config.h>

#include "hc_control.h"

#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int hc_cli_verify(int argc, char **argv)
{
	static const struct option opts[] = {{"config", required_argument, NULL, 'c'},
					     {"pairs", required_argument, NULL, 'n'},
					     {"tolerance-um", required_argument, NULL, 't'},
					     {"axes", required_argument, NULL, 'a'},
					     {"socket", required_argument, NULL, 's'},
					     {"quiet", no_argument, NULL, 'q'},
					     {"help", no_argument, NULL, 'h'},
					     {NULL, 0, NULL, 0}};
	const char *path = NULL, *sock = NULL;
	struct hc_control_request r = {.command = HC_CONTROL_VERIFY, .follow = 1};
	int c, quiet = 0;
	char *end;

	while ((c = getopt_long(argc, argv, "c:n:t:a:s:qh", opts, NULL)) != -1) {
		switch (c) {
		case 'c':
			path = optarg;
			break;
		case 'n':
			r.repeats = (int)strtol(optarg, &end, 10);
			if (*end || r.repeats < 1 || r.repeats > 100) {
				fprintf(stderr, "headcal verify: --pairs 1..100\n");
				return HC_EXIT_USAGE;
			}
			break;
		case 't':
			r.tolerance_um = strtod(optarg, &end);
			if (*end || !(r.tolerance_um > 0 && r.tolerance_um <= 100000)) {
				fprintf(stderr, "headcal verify: --tolerance-um above 0, at most "
						"100000\n");
				return HC_EXIT_USAGE;
			}
			break;
		case 'a':
			r.n_axes = hc_cli_parse_axes(optarg, r.axes);
			if (r.n_axes < 0) {
				fprintf(stderr, "headcal verify: --axes x, y or x,y\n");
				return HC_EXIT_USAGE;
			}
			break;
		case 's':
			sock = optarg;
			break;
		case 'q':
			quiet = 1;
			break;
		case 'h':
			printf(
			    "usage: headcal verify [--config FILE] [--pairs N] [--tolerance-um T]\n"
			    "                      [--axes x,y] [--socket PATH] [--quiet]\n\n"
			    "Ask headcald for a short check of the last full calibration: N "
			    "reading\n"
			    "pairs per axis at its stations, each quantity compared with it "
			    "(within T um,\n"
			    "or k times the combined predicted 1 sigma, k for a false alarm "
			    "rate of 0.3 %%\n"
			    "for the whole check). Members of the operator group\n"
			    "only. Exit status 0 within tolerance, 4 out of tolerance, 1 "
			    "rejected or\n"
			    "faulted, 75 headcald went away during the check, 77 not allowed.\n"
			    "Defaults in [verify] (headcald.conf(5)).\n");
			return HC_EXIT_OK;
		default:
			return HC_EXIT_USAGE;
		}
	}
	if (optind < argc)
		return HC_EXIT_USAGE;
	return hc_cli_request(path, sock, &r, quiet);
}
