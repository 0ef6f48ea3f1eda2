/* headcal export: a stored calibration's tool frame written in one robot controller's own
 * format (docs/export.md), with the [export] mapping from the end-link frame to the
 * controller's flange frame. */
#include "hc_cli.h"
#include <headcal/hc_config.h>
#include <headcal/hc_export.h>
#include "hc_store.h"

#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static const char usage_text[] =
    "usage: headcal export [--config FILE] [--state-dir D] --format FORMAT [--tool N]\n"
    "                      [--name NAME] ID|latest\n\n"
    "Write the calibrated tool frame (the head offset, with the nominal [tool] z_m and\n"
    "orientation) in the flange frame of one controller, to stdout. FORMAT: kuka, abb, fanuc,\n"
    "ur, urdf, ros, json. The mapping from the end-link frame to the flange frame is the\n"
    "config's [export] section (default: the identity). See docs/export.md.\n";

/* The [export] defaults, for a machine without a config file. */
static int default_export(struct hc_export_cfg *ec)
{
	struct hc_error err;
	struct hc_ini *ini;
	int rc;

	hc_error_clear(&err);
	ini = hc_ini_parse("<defaults>", "", 0, &err);
	if (!ini)
		return -1;
	rc = hc_export_cfg_parse(ini, ec, &err);
	hc_ini_destroy(ini);
	return rc;
}

int hc_cli_export(int argc, char **argv)
{
	static const struct option opts[] = {{"config", required_argument, NULL, 'c'},
					     {"state-dir", required_argument, NULL, 's'},
					     {"format", required_argument, NULL, 'f'},
					     {"tool", required_argument, NULL, 't'},
					     {"name", required_argument, NULL, 'n'},
					     {"help", no_argument, NULL, 'h'},
					     {NULL, 0, NULL, 0}};
	static struct hc_config cfg;
	const char *path = NULL, *dir = NULL, *name = NULL, *cfg_used = "";
	struct hc_export_meta meta;
	struct hc_export_frame fr;
	struct json_object *o, *off, *cov;
	int c, fmt = -1, tool = 0, rc, have_cfg = 0;
	double t[3], t_cov[3];
	char date[32];
	time_t when;
	struct tm tm;
	char *end;

	optind = 1;
	while ((c = getopt_long(argc, argv, "c:s:f:t:n:h", opts, NULL)) != -1) {
		switch (c) {
		case 'c':
			path = optarg;
			break;
		case 's':
			dir = optarg;
			break;
		case 'f':
			fmt = hc_export_format_parse(optarg);
			if (fmt < 0) {
				fprintf(
				    stderr,
				    "headcal export: unknown format '%s' (kuka, abb, fanuc, ur, "
				    "urdf, ros, json)\n",
				    optarg);
				return HC_EXIT_USAGE;
			}
			break;
		case 't':
			tool = (int)strtol(optarg, &end, 10);
			if (*end || tool < 1 || tool > 99) {
				fprintf(stderr, "headcal export: --tool takes 1 .. 99\n");
				return HC_EXIT_USAGE;
			}
			break;
		case 'n':
			name = optarg;
			if (!hc_export_valid_name(name, 0)) {
				fprintf(stderr,
					"headcal export: --name '%s': a letter, then letters, "
					"digits or '_' (at most 32)\n",
					name);
				return HC_EXIT_USAGE;
			}
			break;
		case 'h':
			printf("%s", usage_text);
			return HC_EXIT_OK;
		default:
			fprintf(stderr, "%s", usage_text);
			return HC_EXIT_USAGE;
		}
	}
	if (fmt < 0 || optind != argc - 1) {
		fprintf(stderr, "%s", usage_text);
		return HC_EXIT_USAGE;
	}
	/* the mapping and the nominal tool come from the config; without one, the defaults */
	if (path || access(HC_DEFAULT_CONFIG, R_OK) == 0) {
		rc = hc_cli_load_config(path, &cfg);
		if (rc)
			return rc;
		have_cfg = 1;
		cfg_used = cfg.path;
		if (!dir)
			dir = cfg.daemon.state_dir;
	} else if (default_export(&cfg.export_cfg) < 0) {
		return HC_EXIT_FAIL;
	}
	if (!dir)
		dir = HC_STORE_DEFAULT_DIR;
	o = hc_cli_load_result(dir, argv[optind]);
	if (!o)
		return HC_EXIT_FAIL;
	json_object_object_get_ex(o, "offset", &off);
	t[0] = hc_cli_json_num(off, "tx_m");
	t[1] = hc_cli_json_num(off, "ty_m");
	t[2] = have_cfg ? cfg.robot.tool[2] : 0.0;
	if (!json_object_get_boolean(json_object_object_get(off, "solved")) || !isfinite(t[0]) ||
	    !isfinite(t[1])) {
		fprintf(stderr,
			"headcal export: %s did not solve the head offset (one axis measured?): "
			"nothing to export\n",
			hc_cli_json_str(o, "id"));
		json_object_put(o);
		return HC_EXIT_UNREACHABLE;
	}
	if (have_cfg && strcmp(hc_cli_json_str(o, "robot"), cfg.robot.name))
		fprintf(stderr, "headcal export: warning: %s is of robot '%s', %s describes '%s'\n",
			hc_cli_json_str(o, "id"), hc_cli_json_str(o, "robot"), cfg.path,
			cfg.robot.name);
	t_cov[0] = pow(hc_cli_json_num(off, "tx_sigma_m"), 2);
	t_cov[1] = NAN;
	t_cov[2] = pow(hc_cli_json_num(off, "ty_sigma_m"), 2);
	if (json_object_object_get_ex(off, "t_cov_m2", &cov) &&
	    json_object_array_length(cov) == 3) {
		int k;
		for (k = 0; k < 3; k++) {
			struct json_object *e = json_object_array_get_idx(cov, (size_t)k);
			if (e)
				t_cov[k] = json_object_get_double(e);
		}
	}
	hc_export_frame_make(&cfg.export_cfg, t, t_cov, &fr);

	when = (time_t)(json_object_get_int64(json_object_object_get(o, "utime")) / 1000000);
	gmtime_r(&when, &tm);
	strftime(date, sizeof(date), "%Y-%m-%dT%H:%M:%SZ", &tm);
	memset(&meta, 0, sizeof(meta));
	meta.id = hc_cli_json_str(o, "id");
	meta.robot = hc_cli_json_str(o, "robot");
	meta.date = date;
	meta.config = cfg_used;
	meta.tool_number = tool;
	meta.name = name;
	rc = hc_export_write(stdout, (enum hc_export_format)fmt, &cfg.export_cfg, &meta, &fr);
	json_object_put(o);
	if (rc < 0 || fflush(stdout) != 0) {
		fprintf(stderr, "headcal export: cannot write the output\n");
		return HC_EXIT_FAIL;
	}
	return HC_EXIT_OK;
}
