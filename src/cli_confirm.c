/* headcal confirm: tell headcald the robot is where the manual step asked (it checks the encoders).
 */
#include <headcal/hc_cli.h>
#include <headcal/hc_config.h>

#include <lcmtypes/headcal_command_t.h>

#include <getopt.h>
#include <stdio.h>

int hc_cli_confirm(int argc, char **argv)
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
			printf("usage: headcal confirm [--config FILE]\n");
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
	return hc_cli_command(&cfg, HEADCAL_COMMAND_T_CONFIRM, 0, 0, 0, NULL, 5000, NULL);
}
