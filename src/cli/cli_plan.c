/* headcal plan and headcal map: where on each base axis to measure, and the workspace map of the
 * axis error, from the config alone (no daemon). */
#include "hc_cli.h"
#include <headcal/hc_config.h>
#include <headcal/hc_kin.h>
#include <headcal/hc_plan.h>
#include <headcal/hc_plan_out.h>

#include <getopt.h>
#include <json-c/json.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char plan_usage[] =
    "usage: headcal plan --config FILE [--axis x|y] [--json] [--plot FILE.svg|FILE.png]\n"
    "\n"
    "Find where on the base axes to measure: the point of each axis where the robot's joint\n"
    "errors move the end-link axis least along it, under joint limits and margins.\n"
    "\n"
    "  -c, --config FILE   the daemon's config file (robot, joints, planner, tool)\n"
    "  -a, --axis x|y      plan one axis (default: both)\n"
    "  -j, --json          print the plans as JSON\n"
    "  -p, --plot FILE     draw the error along each axis (.png or .svg)\n"
    "\n"
    "Exit status: 0 every axis has a plan, 3 an axis is unreachable, 2 usage or config error.\n";

static int load(const char *prog, const char *path, struct hc_config *cfg)
{
	struct hc_error err = {0};

	if (!path) {
		fprintf(stderr, "headcal %s: --config FILE is required\n", prog);
		return -1;
	}
	if (hc_config_load(path, cfg, &err) < 0) {
		fprintf(stderr, "headcal %s: %s\n", prog, err.msg);
		return -1;
	}
	return 0;
}

int hc_cli_plan(int argc, char **argv)
{
	static const struct option opts[] = {
	    {"config", required_argument, NULL, 'c'}, {"axis", required_argument, NULL, 'a'},
	    {"json", no_argument, NULL, 'j'},	      {"plot", required_argument, NULL, 'p'},
	    {"help", no_argument, NULL, 'h'},	      {NULL, 0, NULL, 0}};
	const char *config = NULL, *plot = NULL;
	enum hc_axis axes[2] = {HC_AXIS_X, HC_AXIS_Y};
	struct hc_axis_plan plans[2];
	struct hc_config *cfg;
	int naxes = 2, json = 0, unreachable = 0, c, i;

	optind = 1;
	while ((c = getopt_long(argc, argv, "c:a:jp:h", opts, NULL)) != -1) {
		switch (c) {
		case 'c':
			config = optarg;
			break;
		case 'a':
			if (!strcmp(optarg, "x")) {
				axes[0] = HC_AXIS_X;
			} else if (!strcmp(optarg, "y")) {
				axes[0] = HC_AXIS_Y;
			} else {
				fprintf(stderr, "headcal plan: --axis takes x or y, not '%s'\n",
					optarg);
				return HC_EXIT_USAGE;
			}
			naxes = 1;
			break;
		case 'j':
			json = 1;
			break;
		case 'p':
			plot = optarg;
			break;
		case 'h':
			fputs(plan_usage, stdout);
			return HC_EXIT_OK;
		default:
			fputs(plan_usage, stderr);
			return HC_EXIT_USAGE;
		}
	}
	if (optind < argc) {
		fprintf(stderr, "headcal plan: unexpected argument '%s'\n", argv[optind]);
		return HC_EXIT_USAGE;
	}
	cfg = malloc(sizeof(*cfg));
	if (!cfg || load("plan", config, cfg) < 0) {
		free(cfg);
		return HC_EXIT_USAGE;
	}
	for (i = 0; i < naxes; i++) {
		struct hc_error err = {0};
		if (hc_plan_axis(&cfg->robot, &cfg->planner, axes[i], &plans[i], &err) < 0) {
			fprintf(stderr, "headcal plan: %s axis: %s\n", hc_axis_name(axes[i]),
				err.msg);
			free(cfg);
			return HC_EXIT_FAIL;
		}
		if (!plans[i].reachable)
			unreachable = 1;
	}
	if (json) {
		struct json_object *root = json_object_new_object();
		struct json_object *arr = json_object_new_array();
		json_c_set_serialization_double_format("%.9g", JSON_C_OPTION_THREAD);
		json_object_object_add(root, "robot", json_object_new_string(cfg->robot.name));
		json_object_object_add(root, "metric",
				       json_object_new_string(hc_metric_name(cfg->planner.metric)));
		/* the errors are those of the end-link axis's point this far from the flange */
		json_object_object_add(root, "head_height_m",
				       json_object_new_double(hc_robot_head_height(&cfg->robot)));
		for (i = 0; i < naxes; i++)
			json_object_array_add(arr, hc_axis_plan_json(&cfg->robot, &plans[i]));
		json_object_object_add(root, "axes", arr);
		puts(json_object_to_json_string_ext(root, JSON_C_TO_STRING_PRETTY |
							      JSON_C_TO_STRING_NOSLASHESCAPE));
		json_object_put(root);
	} else {
		double h = hc_robot_head_height(&cfg->robot);
		printf("robot %s (%s), joint errors from %s\n", cfg->robot.name,
		       cfg->robot.kind == HC_KIN_SCARA ? "scara" : "dh chain", cfg->path);
		if (cfg->robot.kind != HC_KIN_SCARA && h != 0)
			printf("errors at the measuring point: the end-link axis %.1f mm from the "
			       "flange, level with the head ([tool])\n",
			       h * 1e3);
		printf("\n");
		for (i = 0; i < naxes; i++)
			hc_axis_plan_print(stdout, &cfg->robot, &cfg->planner, &plans[i]);
	}
	if (plot) {
		struct hc_error err = {0};
		if (hc_plan_plot(plot, &cfg->robot, &cfg->planner, plans, naxes, &err) < 0) {
			fprintf(stderr, "headcal plan: %s\n", err.msg);
			free(cfg);
			return HC_EXIT_FAIL;
		}
	}
	free(cfg);
	return unreachable ? HC_EXIT_UNREACHABLE : HC_EXIT_OK;
}

static const char map_usage[] =
    "usage: headcal map --config FILE --plot FILE.png|FILE.svg [--grid N]\n"
    "\n"
    "Draw the error along x0 and along y0 over the whole reachable workspace (best admissible\n"
    "elbow at each point): where the robot is most accurate along each axis, and so where\n"
    "precise work should happen. For a DH chain: over the plane at [planner] height_m with\n"
    "the end-link axis vertical (best admissible branch), below the error along each axis on\n"
    "that axis.\n";

int hc_cli_map(int argc, char **argv)
{
	static const struct option opts[] = {{"config", required_argument, NULL, 'c'},
					     {"plot", required_argument, NULL, 'p'},
					     {"grid", required_argument, NULL, 'g'},
					     {"help", no_argument, NULL, 'h'},
					     {NULL, 0, NULL, 0}};
	const char *config = NULL, *plot = NULL;
	struct hc_config *cfg;
	struct hc_error err = {0};
	int grid = 300, c;

	optind = 1;
	while ((c = getopt_long(argc, argv, "c:p:g:h", opts, NULL)) != -1) {
		switch (c) {
		case 'c':
			config = optarg;
			break;
		case 'p':
			plot = optarg;
			break;
		case 'g': {
			long n;
			if (hc_parse_long(optarg, &n) < 0 || n < 10 || n > 2000) {
				fprintf(stderr, "headcal map: --grid takes 10..2000, not '%s'\n",
					optarg);
				return HC_EXIT_USAGE;
			}
			grid = (int)n;
			break;
		}
		case 'h':
			fputs(map_usage, stdout);
			return HC_EXIT_OK;
		default:
			fputs(map_usage, stderr);
			return HC_EXIT_USAGE;
		}
	}
	if (!plot) {
		fputs(map_usage, stderr);
		return HC_EXIT_USAGE;
	}
	cfg = malloc(sizeof(*cfg));
	if (!cfg || load("map", config, cfg) < 0) {
		free(cfg);
		return HC_EXIT_USAGE;
	}
	if (hc_map_plot(plot, &cfg->robot, &cfg->planner, grid, &err) < 0) {
		fprintf(stderr, "headcal map: %s\n", err.msg);
		free(cfg);
		return HC_EXIT_FAIL;
	}
	printf("map of %s written to %s\n", cfg->robot.name, plot);
	free(cfg);
	return HC_EXIT_OK;
}
