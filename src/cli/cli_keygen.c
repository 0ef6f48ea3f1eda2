/* headcal keygen: a new key for the authenticated link between headcald and the robot
 * controller ([motion] key_file; docs/security.md, "Keys"). */
#include "hc_cli.h"

#include <headcal/hc_link.h>

#include <errno.h>
#include <grp.h>
#include <stdio.h>
#include <string.h>

int hc_cli_keygen(int argc, char **argv)
{
	struct hc_error err;
	struct group gr, *res = NULL;
	char buf[4096];

	if (argc == 2 && (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h"))) {
		printf(
		    "usage: headcal keygen FILE\n\n"
		    "Write a new random 32-byte key for the robot-controller link to FILE (64 hex\n"
		    "digits; an existing file is never overwritten): mode 0640 and group "
		    "%s (the\n"
		    "daemon's own group, which no operator is in) where that group exists and may\n"
		    "be given (as root), else mode 0600. Name it in [motion] key_file and give "
		    "the\n"
		    "same bytes to the controller's bridge.\n",
		    HC_LINK_KEY_GROUP);
		return HC_EXIT_OK;
	}
	if (argc != 2 || argv[1][0] == '-') {
		fprintf(stderr, "usage: headcal keygen FILE\n");
		return HC_EXIT_USAGE;
	}
	hc_error_clear(&err);
	if (getgrnam_r(HC_LINK_KEY_GROUP, &gr, buf, sizeof(buf), &res) == 0 && res) {
		int rc = hc_link_key_create_for(argv[1], res->gr_gid, &err);
		if (rc == 0) {
			printf("headcal keygen: wrote a new key to %s (group %s, mode 0640: the "
			       "daemon may read it, the operators may not)\n",
			       argv[1], HC_LINK_KEY_GROUP);
			return HC_EXIT_OK;
		}
		if (rc != -EPERM) {
			fprintf(stderr, "headcal keygen: %s\n", err.msg);
			return HC_EXIT_FAIL;
		}
		hc_error_clear(&err); /* not ours to give (not root): the owner's alone */
	}
	if (hc_link_key_create(argv[1], &err) < 0) {
		fprintf(stderr, "headcal keygen: %s\n", err.msg);
		return HC_EXIT_FAIL;
	}
	printf("headcal keygen: wrote a new key to %s (mode 0600: only its owner may read it)\n",
	       argv[1]);
	return HC_EXIT_OK;
}
