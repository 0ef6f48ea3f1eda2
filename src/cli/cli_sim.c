/* headcal sim: run the simulated cell described by a config file until SIGTERM/SIGINT. */
#include "hc_cli.h"
#include <headcal/hc_config.h>
#include "hc_sim.h"

#include <errno.h>
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <systemd/sd-daemon.h>

static void usage(FILE *out)
{
	fprintf(out,
		"usage: headcal sim --config FILE [--truth FILE] [--ready-fd FD] [--lcm-url URL]\n"
		"                   [--quiet]\n\n"
		"Run a simulated cell: the configured robot (a SCARA or any DH chain) with its\n"
		"true geometry, a CANopen encoder per joint on the configured CAN bus, Modbus TCP\n"
		"sensors and a controller answering move requests over LCM. The [sim] sections of "
		"FILE describe how it differs from the nominal\n"
		"robot; the rest is the daemon's own config.\n\n"
		"  --config FILE   the cell's config (the daemon's, with [sim] sections)\n"
		"  --truth FILE    write the ground truth there (JSON; default [sim] truth_file)\n"
		"  --ready-fd FD   write READY=1 to FD and close it once serving (also sd_notify\n"
		"                  READY=1 when NOTIFY_SOCKET is set)\n"
		"  --lcm-url URL   LCM provider (default: the config's, or LCM_DEFAULT_URL)\n"
		"  --quiet         no progress lines on stderr\n");
}

int hc_cli_sim(int argc, char **argv)
{
	static const struct option opts[] = {{"config", required_argument, NULL, 'c'},
					     {"truth", required_argument, NULL, 't'},
					     {"ready-fd", required_argument, NULL, 'r'},
					     {"lcm-url", required_argument, NULL, 'u'},
					     {"quiet", no_argument, NULL, 'q'},
					     {"help", no_argument, NULL, 'h'},
					     {NULL, 0, NULL, 0}};
	struct hc_config *cfg = NULL;
	struct hc_sim_opts so = {.log = stderr};
	struct hc_error err = {0};
	struct hc_sim *sim = NULL;
	const char *path = NULL;
	int ready_fd = -1, c, sfd = -1, rc, status = HC_EXIT_FAIL;
	sigset_t mask;

	optind = 1;
	while ((c = getopt_long(argc, argv, "c:t:r:u:qh", opts, NULL)) != -1) {
		switch (c) {
		case 'c':
			path = optarg;
			break;
		case 't':
			so.truth_path = optarg;
			break;
		case 'r':
			ready_fd = atoi(optarg);
			break;
		case 'u':
			so.lcm_url = optarg;
			break;
		case 'q':
			so.log = NULL;
			break;
		case 'h':
			usage(stdout);
			return HC_EXIT_OK;
		default:
			usage(stderr);
			return HC_EXIT_USAGE;
		}
	}
	if (!path || optind != argc) {
		usage(stderr);
		return HC_EXIT_USAGE;
	}
	sigemptyset(&mask);
	sigaddset(&mask, SIGTERM);
	sigaddset(&mask, SIGINT);
	sigprocmask(SIG_BLOCK, &mask, NULL); /* before any thread starts: they inherit it */
	sfd = signalfd(-1, &mask, SFD_CLOEXEC);
	signal(SIGPIPE, SIG_IGN);
	cfg = calloc(1, sizeof(*cfg));
	if (!cfg || sfd < 0) {
		fprintf(stderr, "<3>headcal sim: %s\n", strerror(errno));
		goto out;
	}
	if (hc_config_load(path, cfg, &err) < 0) {
		fprintf(stderr, "<3>headcal sim: %s\n", err.msg);
		status = HC_EXIT_USAGE;
		goto out;
	}
	sim = hc_sim_create(cfg, &so, &err);
	if (!sim) {
		fprintf(stderr, "<3>headcal sim: %s\n", err.msg);
		goto out;
	}
	sd_notify(0, "READY=1\nSTATUS=serving");
	if (ready_fd >= 0) {
		static const char msg[] = "READY=1\n";
		if (write(ready_fd, msg, sizeof(msg) - 1) < 0)
			fprintf(stderr, "<4>headcal sim: ready fd %d: %s\n", ready_fd,
				strerror(errno));
		close(ready_fd);
	}
	rc = hc_sim_run(sim, sfd);
	if (rc < 0) {
		fprintf(stderr, "<3>headcal sim: %s\n", strerror(-rc));
		goto out;
	}
	sd_notify(0, "STOPPING=1");
	if (so.log)
		fprintf(stderr, "<6>headcal sim: stopped after %lu moves\n",
			hc_sim_robot_moves(hc_sim_robot(sim)));
	status = HC_EXIT_OK;
out:
	hc_sim_destroy(sim);
	free(cfg);
	if (sfd >= 0)
		close(sfd);
	return status;
}
