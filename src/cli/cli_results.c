/* headcal results and headcal show: the stored calibrations (read from the state directory;
 * the daemon need not run). */
#include "hc_cli.h"
#include <headcal/hc_config.h>
#include "hc_store.h"

#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

double hc_cli_json_num(struct json_object *o, const char *path)
{
	char buf[128], *tok, *save = NULL;
	struct json_object *v = o;

	snprintf(buf, sizeof(buf), "%s", path);
	for (tok = strtok_r(buf, ".", &save); tok; tok = strtok_r(NULL, ".", &save))
		if (!json_object_object_get_ex(v, tok, &v))
			return NAN;
	return v && (json_object_is_type(v, json_type_double) ||
		     json_object_is_type(v, json_type_int))
		   ? json_object_get_double(v)
		   : NAN;
}

const char *hc_cli_json_str(struct json_object *o, const char *key)
{
	struct json_object *v;
	return json_object_object_get_ex(o, key, &v) ? json_object_get_string(v) : "";
}

struct hc_store *hc_cli_open_store(const char *dir)
{
	struct hc_error err;
	struct hc_store *s;

	hc_error_clear(&err);
	s = hc_store_open(dir, &err);
	if (!s)
		fprintf(stderr, "headcal: %s\n", err.msg);
	return s;
}

struct json_object *hc_cli_load_result(const char *dir, const char *id)
{
	struct hc_store *s = hc_cli_open_store(dir);
	struct hc_error err;
	struct json_object *o;

	if (!s)
		return NULL;
	hc_error_clear(&err);
	o = hc_store_load(s, id, &err);
	hc_store_close(s);
	if (!o)
		fprintf(stderr, "headcal: %s\n", err.msg);
	return o;
}

static void on_skip(void *ctx, const char *file, const char *why)
{
	(void)ctx;
	(void)file;
	fprintf(stderr, "headcal: skipped %s\n", why);
}

/* Parse --config/--state-dir: the state directory, or NULL with the exit status in *rc (-1:
 * --help). */
static const char *state_dir(int argc, char **argv, const char *usage, int *rc, int *json)
{
	static const struct option opts[] = {{"config", required_argument, NULL, 'c'},
					     {"state-dir", required_argument, NULL, 's'},
					     {"json", no_argument, NULL, 'j'},
					     {"help", no_argument, NULL, 'h'},
					     {NULL, 0, NULL, 0}};
	static struct hc_config cfg;
	const char *path = NULL, *dir = NULL;
	int c;

	*rc = 0;
	while ((c = getopt_long(argc, argv, "c:s:jh", opts, NULL)) != -1) {
		if (c == 'c')
			path = optarg;
		else if (c == 's')
			dir = optarg;
		else if (c == 'j' && json)
			*json = 1;
		else if (c == 'h') {
			printf("%s", usage);
			*rc = -1;
			return NULL;
		} else {
			*rc = HC_EXIT_USAGE;
			return NULL;
		}
	}
	if (!dir) {
		*rc = hc_cli_load_config(path, &cfg);
		if (*rc)
			return NULL;
		dir = cfg.daemon.state_dir;
	}
	return dir;
}

/* What a stored result is: a calibration, a check (headcal verify) that passed or failed
 * against its reference, or a replay (headcal replay --store) of another result. Short
 * (the results table's KIND column) or in words (show's first line). */
static const char *result_kind(struct json_object *o, int words, char *buf, size_t len)
{
	struct json_object *vf, *x;
	const char *kind = hc_cli_json_str(o, "kind");

	if (json_object_object_get_ex(o, "replay_of", &x)) {
		if (!words)
			return "replay";
		snprintf(buf, len, "replay of %s", json_object_get_string(x));
		return buf;
	}
	if (strcmp(kind, "verify") != 0)
		return "calibration";
	if (json_object_object_get_ex(o, "verify", &vf)) {
		int passed =
		    json_object_object_get_ex(vf, "passed", &x) && json_object_get_boolean(x);
		if (words)
			snprintf(buf, len, "check against %s: %s", hc_cli_json_str(vf, "reference"),
				 passed ? "passed" : "OUT OF TOLERANCE");
		else
			snprintf(buf, len, "verify-%s", passed ? "pass" : "FAIL");
		return buf;
	}
	return "verify";
}

int hc_cli_results(int argc, char **argv)
{
	struct hc_store_entry *e;
	struct hc_error err;
	struct hc_store *s;
	const char *dir;
	int rc, n, i;

	dir = state_dir(argc, argv,
			"usage: headcal results [--config FILE | --state-dir DIR]\n\n"
			"List the stored calibrations, oldest first.\n",
			&rc, NULL);
	if (!dir)
		return rc < 0 ? HC_EXIT_OK : rc;
	s = hc_cli_open_store(dir);
	if (!s)
		return HC_EXIT_FAIL;
	hc_error_clear(&err);
	n = hc_store_list(s, NULL, 0, NULL, NULL, &err);
	if (n < 0) {
		fprintf(stderr, "headcal: %s\n", err.msg);
		hc_store_close(s);
		return HC_EXIT_FAIL;
	}
	e = calloc((size_t)n + 1, sizeof(*e));
	n = hc_store_list(s, e, n, on_skip, NULL, &err);
	printf("%-21s %-10s %-10s %10s %10s %9s %9s  %s\n", "ID", "ROBOT", "MODE", "TX_MM", "TY_MM",
	       "SIGMA_UM", "SCAT_UM", "KIND");
	for (i = 0; i < n; i++) {
		struct json_object *o = hc_store_load(s, e[i].id, NULL);
		char kb[64];
		if (!o)
			continue;
		printf("%-21s %-10s %-10s %10.4f %10.4f %9.2f %9.2f  %s\n", e[i].id,
		       hc_cli_json_str(o, "robot"), hc_cli_json_str(o, "mode"),
		       hc_cli_json_num(o, "offset.tx_m") * 1e3,
		       hc_cli_json_num(o, "offset.ty_m") * 1e3,
		       fmax(hc_cli_json_num(o, "offset.tx_sigma_m"),
			    hc_cli_json_num(o, "offset.ty_sigma_m")) *
			   1e6,
		       fmax(hc_cli_json_num(o, "offset.tx_scatter_m"),
			    hc_cli_json_num(o, "offset.ty_scatter_m")) *
			   1e6,
		       result_kind(o, 0, kb, sizeof(kb)));
		json_object_put(o);
	}
	if (n == 0)
		printf("(no results in %s)\n", hc_store_dir(s));
	free(e);
	hc_store_close(s);
	return HC_EXIT_OK;
}

int hc_cli_show(int argc, char **argv)
{
	struct json_object *o, *axes;
	const char *dir, *id;
	int rc, json = 0;
	size_t i;

	dir = state_dir(
	    argc, argv,
	    "usage: headcal show [--config FILE | --state-dir DIR] [--json] [ID|latest]\n", &rc,
	    &json);
	if (!dir)
		return rc < 0 ? HC_EXIT_OK : rc;
	id = optind < argc ? argv[optind] : "latest";
	o = hc_cli_load_result(dir, id);
	if (!o)
		return HC_EXIT_FAIL;
	if (json) {
		printf("%s\n", json_object_to_json_string_ext(
				   o, JSON_C_TO_STRING_PRETTY | JSON_C_TO_STRING_NOSLASHESCAPE));
		json_object_put(o);
		return HC_EXIT_OK;
	}
	{
		char kb[HC_STORE_ID_MAX + 64];
		const char *k = result_kind(o, 1, kb, sizeof(kb));
		int cal = !strcmp(k, "calibration");
		printf("%s %s of robot %s (%s, motion %s)%s%s\n", cal ? "calibration" : "result",
		       hc_cli_json_str(o, "id"), hc_cli_json_str(o, "robot"),
		       hc_cli_json_str(o, "mode"), hc_cli_json_str(o, "motion"), cal ? "" : ": ",
		       cal ? "" : k);
	}
	printf("head offset in the end-link frame:\n");
	printf("  tx = %9.4f mm  +- %.2f um (1 sigma predicted), scatter %.2f um\n",
	       hc_cli_json_num(o, "offset.tx_m") * 1e3,
	       hc_cli_json_num(o, "offset.tx_sigma_m") * 1e6,
	       hc_cli_json_num(o, "offset.tx_scatter_m") * 1e6);
	printf("  ty = %9.4f mm  +- %.2f um (1 sigma predicted), scatter %.2f um\n",
	       hc_cli_json_num(o, "offset.ty_m") * 1e3,
	       hc_cli_json_num(o, "offset.ty_sigma_m") * 1e6,
	       hc_cli_json_num(o, "offset.ty_scatter_m") * 1e6);
	if (json_object_object_get_ex(o, "axes", &axes))
		for (i = 0; i < json_object_array_length(axes); i++) {
			struct json_object *a = json_object_array_get_idx(axes, i);
			printf("axis %s (sensor %s) at %.4f mm: sensor zero at %.4f mm +- %.2f um, "
			       "half-sum %.4f mm, max residual %.2f um\n",
			       hc_cli_json_str(a, "axis"), hc_cli_json_str(a, "sensor"),
			       hc_cli_json_num(a, "station_m") * 1e3,
			       hc_cli_json_num(a, "sensor_zero_m") * 1e3,
			       hc_cli_json_num(a, "sensor_zero_sigma_m") * 1e6,
			       hc_cli_json_num(a, "half_sum_m") * 1e3,
			       hc_cli_json_num(a, "fit_residual_max_m") * 1e6);
		}
	printf("frame: %s\n", hc_cli_json_str(o, "frame_note"));
	json_object_put(o);
	return HC_EXIT_OK;
}
