/* Build tool: write the EDS files of the simulated CiA 406 encoder (rotary and linear) from
 * the node emulator's object dictionary (src/sim/canopen_node.c), for the package to install
 * in /usr/share/headcal/. Usage: headcal_eds OUTDIR */
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "hc_canopen_node.h"

int main(int argc, char **argv)
{
	static const char *const names[] = {"headcal-encoder-rotary.eds",
					    "headcal-encoder-linear.eds"};
	int linear;

	if (argc != 2) {
		fprintf(stderr, "usage: headcal_eds OUTDIR\n");
		return 2;
	}
	for (linear = 0; linear <= 1; linear++) {
		struct hc_co_node_cfg cfg;
		char path[4096];
		FILE *f;
		int rc;

		hc_co_node_factory_cfg(&cfg, 1, linear);
		snprintf(path, sizeof(path), "%s/%s", argv[1], names[linear]);
		f = fopen(path, "w");
		if (!f) {
			fprintf(stderr, "headcal_eds: %s: %s\n", path, strerror(errno));
			return 1;
		}
		rc = hc_co_node_write_eds(f, &cfg, names[linear]);
		if (fclose(f) != 0 && rc == 0)
			rc = -errno;
		if (rc < 0) {
			fprintf(stderr, "headcal_eds: %s: %s\n", path, strerror(-rc));
			return 1;
		}
	}
	return 0;
}
