/* headcal: the command-line front end. Only wiring: each subcommand lives in src/cli/cli_*.c. */
#include "hc_cli.h"

#include <stdio.h>
#include <string.h>

static const struct hc_cli_command commands[] = {
    /* one line per subcommand, in the order `headcal --help` lists them */
    {"plan", hc_cli_plan, "find the optimal measuring points on the base axes"},
    {"map", hc_cli_map, "draw the axis error over the reachable workspace"},
    {"accuracy", hc_cli_accuracy, "predict a calibration's accuracy by Monte Carlo"},
    {"sim", hc_cli_sim, "run a simulated cell (robot, encoders, sensors, controller)"},
    {"demo", hc_cli_demo, "calibrate a simulated cell end to end (sim + headcald)"},
    {"start", hc_cli_start, "ask headcald for a calibration"},
    {"abort", hc_cli_abort, "stop the running calibration safely"},
    {"confirm", hc_cli_confirm, "confirm a manual jog (checked against the encoders)"},
    {"status", hc_cli_status, "the cycle's state, once"},
    {"watch", hc_cli_watch, "follow a calibration with a progress bar"},
    {"keygen", hc_cli_keygen, "write a new key for the robot-controller link"},
    {"results", hc_cli_results, "list the stored calibrations"},
    {"show", hc_cli_show, "show one stored calibration (ID or latest)"},
    {"export", hc_cli_export, "write a calibration's tool frame in a controller's format"},
    {"replay", hc_cli_replay, "re-solve a calibration from its recorded readings"},
    {"verify", hc_cli_verify, "check that the last calibration still holds"},
    {"history", hc_cli_history, "calibrations and checks over time, with drift"},
    {NULL, NULL, NULL},
};

static void usage(FILE *out)
{
	const struct hc_cli_command *c;

	fprintf(out,
		"usage: headcal COMMAND [OPTIONS]\n\n"
		"Plan and run rotation calibrations of a robot's measuring head (BY 5419 C1).\n\n"
		"commands:\n");
	for (c = commands; c->name; c++)
		fprintf(out, "  %-10s %s\n", c->name, c->summary);
	fprintf(out, "\n'headcal COMMAND --help' describes each command. See headcal(1).\n");
}

int main(int argc, char **argv)
{
	const struct hc_cli_command *c;

	if (argc < 2) {
		usage(stderr);
		return HC_EXIT_USAGE;
	}
	if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
		usage(stdout);
		return HC_EXIT_OK;
	}
	if (!strcmp(argv[1], "--version")) {
		printf("headcal %s\n", HEADCAL_VERSION);
		return HC_EXIT_OK;
	}
	for (c = commands; c->name; c++)
		if (!strcmp(argv[1], c->name))
			return c->run(argc - 1, argv + 1);
	fprintf(stderr, "headcal: unknown command '%s'; 'headcal --help' lists them\n", argv[1]);
	return HC_EXIT_USAGE;
}
