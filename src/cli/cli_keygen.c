/* headcal keygen: a new key for the authenticated link between headcald and the robot
 * controller ([motion] key_file; docs/security.md). */
#include "hc_cli.h"

#include <headcal/hc_link.h>

#include <stdio.h>
#include <string.h>

int hc_cli_keygen(int argc, char **argv)
{
	struct hc_error err;

	if (argc == 2 && (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h"))) {
		printf(
		    "usage: headcal keygen FILE\n\n"
		    "Write a new random 32-byte key for the robot-controller link to FILE (64 hex\n"
		    "digits, mode 0640; an existing file is never overwritten). Name it in\n"
		    "[motion] key_file and give the same file to the controller's bridge.\n");
		return HC_EXIT_OK;
	}
	if (argc != 2 || argv[1][0] == '-') {
		fprintf(stderr, "usage: headcal keygen FILE\n");
		return HC_EXIT_USAGE;
	}
	hc_error_clear(&err);
	if (hc_link_key_create(argv[1], &err) < 0) {
		fprintf(stderr, "headcal keygen: %s\n", err.msg);
		return HC_EXIT_FAIL;
	}
	printf("headcal keygen: wrote a new key to %s (mode 0640)\n", argv[1]);
	return HC_EXIT_OK;
}
