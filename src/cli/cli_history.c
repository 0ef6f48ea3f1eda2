/* headcal history: the stored calibrations and checks over time (read from the state
 * directory; the daemon need not run), each quantity's value and predicted 1 sigma against the
 * control limits of the first calibration, as a table, JSON or a plot (PLplot, as the plan's
 * plots). */
#define _GNU_SOURCE /* timegm */
#include "hc_cli.h"
#include <headcal/hc_config.h>

#include "hc_history.h"
#include "hc_store.h"

#include <getopt.h>
#include <math.h>
#include <plplot/plplot.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <time.h>

/* The quantities in the order the table and the plot show them. */
static const char *const order[] = {"tx",	"ty",	   "registration_x", "registration_y",
				    "offset_x", "offset_y"};
#define NORDER ((int)(sizeof(order) / sizeof(order[0])))

struct row {
	struct hc_hist_point p;
	struct hc_hist_compare c; /* against the baseline (c.n 0 for the baseline itself) */
	int baseline;
	char drift[128];
};

static void utc(int64_t utime, char *buf, size_t len)
{
	time_t t = (time_t)(utime / 1000000);
	struct tm tm;

	gmtime_r(&t, &tm);
	strftime(buf, len, "%Y-%m-%dT%H:%M:%SZ", &tm);
}

/* DATE as YYYY-MM-DD or YYYY-MM-DDTHH:MM[:SS][Z] (UTC): us since the epoch, or -1. */
static int64_t parse_since(const char *s)
{
	static const char *const fmts[] = {"%Y-%m-%dT%H:%M:%SZ", "%Y-%m-%dT%H:%M:%S",
					   "%Y-%m-%dT%H:%MZ", "%Y-%m-%dT%H:%M", "%Y-%m-%d"};
	size_t i;

	for (i = 0; i < sizeof(fmts) / sizeof(fmts[0]); i++) {
		struct tm tm;
		const char *end;
		memset(&tm, 0, sizeof(tm));
		end = strptime(s, fmts[i], &tm);
		if (end && !*end)
			return (int64_t)timegm(&tm) * 1000000;
	}
	return -1;
}

static void on_skip(void *ctx, const char *file, const char *why)
{
	(void)ctx;
	(void)file;
	fprintf(stderr, "headcal: skipped %s\n", why);
}

/* Every valid result of the store as a row, oldest first, compared with the first
 * calibration. The rows (free them) and their number in *n; NULL with *n < 0 on failure. */
static struct row *load_rows(struct hc_store *s, double limit_m, int *n)
{
	struct hc_store_entry *e;
	struct hc_error err;
	struct row *rows;
	int total, i, k = 0, base = -1;

	hc_error_clear(&err);
	total = hc_store_list(s, NULL, 0, NULL, NULL, &err);
	if (total < 0) {
		fprintf(stderr, "headcal: %s\n", err.msg);
		*n = -1;
		return NULL;
	}
	e = calloc((size_t)total + 1, sizeof(*e));
	rows = calloc((size_t)total + 1, sizeof(*rows));
	if (!e || !rows) {
		free(e);
		free(rows);
		*n = -1;
		return NULL;
	}
	total = hc_store_list(s, e, total, on_skip, NULL, &err);
	for (i = 0; i < total; i++) {
		struct json_object *o = hc_store_load(s, e[i].id, &err);
		if (!o)
			continue;
		if (hc_hist_point_from_json(o, &rows[k].p) == 0) {
			if (base < 0 && !rows[k].p.verify && !rows[k].p.replay) {
				base = k;
				rows[k].baseline = 1;
			}
			k++;
		}
		json_object_put(o);
	}
	free(e);
	for (i = 0; base >= 0 && i < k; i++)
		if (i != base) {
			hc_hist_compare(&rows[base].p, &rows[i].p, limit_m, 0, &rows[i].c);
			hc_hist_flags(&rows[i].c, rows[i].drift, sizeof(rows[i].drift));
		}
	*n = k;
	return rows;
}

/* What the table and the JSON call a result: a replay is not a new measurement. */
static const char *kind_of(const struct hc_hist_point *p)
{
	return p->replay ? "replay" : p->verify ? "verify" : "calibration";
}

static const struct hc_hist_diff *diff_of(const struct row *r, const char *name)
{
	int i;

	for (i = 0; i < r->c.n; i++)
		if (!strcmp(r->c.d[i].name, name))
			return &r->c.d[i];
	return NULL;
}

/* Which of order[] any shown row carries. */
static unsigned shown_quantities(const struct row *rows, int n, int from)
{
	unsigned m = 0;
	int i, q;

	for (i = from; i < n; i++)
		for (q = 0; q < NORDER; q++)
			if (hc_hist_find(&rows[i].p, order[q]) &&
			    !hc_hist_redundant(&rows[i].p, order[q]))
				m |= 1u << q;
	return m;
}

static void print_table(const struct row *rows, int n, int from, double limit_m)
{
	unsigned m = shown_quantities(rows, n, from);
	int i, q, base = -1;

	for (i = 0; i < n; i++)
		if (rows[i].baseline)
			base = i;
	if (base >= 0)
		printf("control limits: calibration %s +- %s\n", rows[base].p.id,
		       limit_m > 0 ? "[verify] limit_um" : "3 combined sigma");
	printf("%-21s %-11s %-20s", "ID", "KIND", "DATE (UTC)");
	for (q = 0; q < NORDER; q++)
		if (m & (1u << q))
			printf(" %22s", order[q]);
	printf("  %s\n", "FLAGS");
	printf("%-54s", "");
	for (q = 0; q < NORDER; q++)
		if (m & (1u << q))
			printf(" %22s", "mm +- 1 sigma um");
	printf("\n");
	for (i = from; i < n; i++) {
		const struct row *r = &rows[i];
		char date[32], cell[64];
		utc(r->p.utime, date, sizeof(date));
		printf("%-21s %-11s %-20s", r->p.id, kind_of(&r->p), date);
		for (q = 0; q < NORDER; q++) {
			const struct hc_hist_quantity *x;
			const struct hc_hist_diff *d;
			if (!(m & (1u << q)))
				continue;
			x = hc_hist_find(&r->p, order[q]);
			d = diff_of(r, order[q]);
			if (x)
				snprintf(cell, sizeof(cell), "%s%.4f +- %.2f",
					 d && !d->within ? "*" : "", x->value * 1e3,
					 x->sigma * 1e6);
			else
				snprintf(cell, sizeof(cell), "-");
			printf(" %22s", cell);
		}
		printf("  %s%s%s%s%s\n", r->baseline ? "baseline" : "",
		       r->p.verify ? (r->p.passed == 1 ? "check passed" : "check FAILED") : "",
		       r->drift[0] ? (r->baseline || r->p.verify ? "; " : "") : "",
		       r->drift[0] ? "DRIFT: " : "", r->drift);
	}
	printf("(* outside the control limits)\n");
}

static void print_json(const struct row *rows, int n, int from, double limit_m)
{
	struct json_object *o = json_object_new_object(), *arr = json_object_new_array();
	int i, q, base = -1;

	for (i = 0; i < n; i++)
		if (rows[i].baseline)
			base = i;
	json_object_object_add(o, "baseline",
			       base >= 0 ? json_object_new_string(rows[base].p.id) : NULL);
	json_object_object_add(o, "limit_m", limit_m > 0 ? json_object_new_double(limit_m) : NULL);
	for (i = from; i < n; i++) {
		const struct row *r = &rows[i];
		struct json_object *e = json_object_new_object(), *qs = json_object_new_array(),
				   *dr = json_object_new_array();
		char date[32];
		utc(r->p.utime, date, sizeof(date));
		json_object_object_add(e, "id", json_object_new_string(r->p.id));
		json_object_object_add(e, "utime", json_object_new_int64(r->p.utime));
		json_object_object_add(e, "date", json_object_new_string(date));
		json_object_object_add(e, "kind", json_object_new_string(kind_of(&r->p)));
		if (r->p.replay)
			json_object_object_add(e, "replay_of",
					       json_object_new_string(r->p.replay_of));
		if (r->p.verify) {
			json_object_object_add(e, "reference",
					       json_object_new_string(r->p.reference));
			json_object_object_add(e, "passed",
					       json_object_new_boolean(r->p.passed == 1));
		}
		json_object_object_add(e, "baseline", json_object_new_boolean(r->baseline));
		for (q = 0; q < r->p.n; q++) {
			const struct hc_hist_quantity *x = &r->p.q[q];
			const struct hc_hist_diff *d = diff_of(r, x->name);
			struct json_object *j;
			if (hc_hist_redundant(&r->p, x->name))
				continue;
			j = json_object_new_object();
			json_object_object_add(j, "name", json_object_new_string(x->name));
			json_object_object_add(j, "value_m", json_object_new_double(x->value));
			json_object_object_add(j, "sigma_m", json_object_new_double(x->sigma));
			if (d) {
				json_object_object_add(
				    j, "lower_m",
				    json_object_new_double(d->reference - d->tolerance));
				json_object_object_add(
				    j, "upper_m",
				    json_object_new_double(d->reference + d->tolerance));
				json_object_object_add(j, "within",
						       json_object_new_boolean(d->within));
				if (!d->within)
					json_object_array_add(dr, json_object_new_string(x->name));
			}
			json_object_array_add(qs, j);
		}
		json_object_object_add(e, "quantities", qs);
		json_object_object_add(e, "drift", dr);
		json_object_array_add(arr, e);
	}
	json_object_object_add(o, "results", arr);
	printf("%s\n", json_object_to_json_string_ext(o, JSON_C_TO_STRING_PRETTY |
							     JSON_C_TO_STRING_NOSLASHESCAPE));
	json_object_put(o);
}

/* One panel: the quantity's deviation from the baseline with 1 sigma error bars, and the
 * control limits about it. */
static void plot_quantity(const struct row *rows, int n, int from, int base, const char *name,
			  int key, PLFLT t0, PLFLT t1)
{
	const struct hc_hist_quantity *b = hc_hist_find(&rows[base].p, name);
	PLFLT lo = 0, hi = 0;
	char title[128];
	int i;

	for (i = from; i < n; i++) {
		const struct hc_hist_quantity *x = hc_hist_find(&rows[i].p, name);
		const struct hc_hist_diff *d = diff_of(&rows[i], name);
		if (!x)
			continue;
		lo = fmin(lo, (x->value - b->value - x->sigma) * 1e6);
		hi = fmax(hi, (x->value - b->value + x->sigma) * 1e6);
		if (d) {
			lo = fmin(lo, -d->tolerance * 1e6);
			hi = fmax(hi, d->tolerance * 1e6);
		}
	}
	{
		PLFLT ypad = (hi - lo) * 0.15 + 0.1;
		lo -= ypad;
		hi += ypad;
	}
	pladv(0);
	plvpor(0.09, 0.97, 0.16, 0.80);
	plcol0(1);
	plwind(t0, t1, lo, hi);
	pltimefmt(t1 - t0 > 3 * 86400 ? "%Y-%m-%d" : t1 - t0 > 7200 ? "%m-%d %H:%M" : "%H:%M:%S");
	plbox("bcnstd", 0, 0, "bcnstv", 0, 0);
	snprintf(title, sizeof(title), "%s: deviation from %.4f mm (calibration %s)", name,
		 b->value * 1e3, rows[base].p.id);
	plmtex("t", 2.2, 0.5, 0.5, title);
	plmtex("l", 5.0, 0.5, 0.5, "#gmm");
	/* the baseline, and the control limits as they stand at each result (dashed) */
	plcol0(6);
	pljoin(t0, 0, t1, 0);
	pllsty(2);
	plcol0(3);
	{
		PLFLT pt = 0, pu = 0, pl = 0;
		int have = 0;
		for (i = from; i < n; i++) {
			const struct hc_hist_diff *d = diff_of(&rows[i], name);
			PLFLT t = rows[i].p.utime / 1e6;
			if (!d)
				continue;
			if (have) {
				pljoin(pt, pu, t, d->tolerance * 1e6);
				pljoin(pt, pl, t, -d->tolerance * 1e6);
			} else {
				pljoin(t0, d->tolerance * 1e6, t, d->tolerance * 1e6);
				pljoin(t0, -d->tolerance * 1e6, t, -d->tolerance * 1e6);
			}
			pt = t;
			pu = d->tolerance * 1e6;
			pl = -d->tolerance * 1e6;
			have = 1;
		}
		if (have) {
			pljoin(pt, pu, t1, pu);
			pljoin(pt, pl, t1, pl);
		}
	}
	pllsty(1);
	for (i = from; i < n; i++) {
		const struct hc_hist_quantity *x = hc_hist_find(&rows[i].p, name);
		const struct hc_hist_diff *d = diff_of(&rows[i], name);
		PLFLT t, y, ylo, yhi;
		if (!x)
			continue;
		t = rows[i].p.utime / 1e6;
		y = (x->value - b->value) * 1e6;
		ylo = y - x->sigma * 1e6;
		yhi = y + x->sigma * 1e6;
		plcol0(d && !d->within ? 3 : 2);
		plwidth(2.0);
		plerry(1, &t, &ylo, &yhi);
		plwidth(1.0);
		plssym(0, 1.3);
		plpoin(1, &t, &y, rows[i].p.verify ? 6 : 4);
	}
	/* the key above the first frame, clear of the data and the limits */
	if (key) {
		plcol0(1);
		plmtex("t", 0.6, 0.0, 0.0,
		       "circle: calibration, square: check, bar: 1 sigma; times UTC");
		plcol0(3);
		plmtex("t", 0.6, 1.0, 1.0, "dashed: control limits; red: outside them");
	}
}

static int plot(const char *path, const struct row *rows, int n, int from)
{
	const char *dot = strrchr(path, '.');
	unsigned m = shown_quantities(rows, n, from);
	int base = -1, i, q, panels = 0;
	PLFLT t0 = 1e300, t1 = -1e300, pad;

	for (i = 0; i < n; i++)
		if (rows[i].baseline)
			base = i;
	if (base < 0) {
		fprintf(stderr, "headcal history: no calibration to draw against\n");
		return HC_EXIT_FAIL;
	}
	for (q = 0; q < NORDER; q++)
		if ((m & (1u << q)) && hc_hist_find(&rows[base].p, order[q]))
			panels++;
	if (!panels) {
		fprintf(stderr, "headcal history: nothing to draw\n");
		return HC_EXIT_FAIL;
	}
	if (!dot || (strcasecmp(dot, ".png") && strcasecmp(dot, ".svg"))) {
		fprintf(stderr, "headcal history: %s: the plot file must end in .png or .svg\n",
			path);
		return HC_EXIT_USAGE;
	}
	plsdev(strcasecmp(dot, ".png") ? "svgcairo" : "pngcairo");
	plsfnam(path);
	{
		char geom[32];
		snprintf(geom, sizeof(geom), "1100x%d", 80 + 300 * panels);
		plsetopt("geometry", geom);
	}
	plscol0(0, 255, 255, 255);
	plscol0(1, 0, 0, 0);
	plscol0(2, 31, 119, 180);
	plscol0(3, 214, 39, 40);
	plscol0(6, 170, 170, 170);
	plstar(1, panels);
	/* one time axis for every panel, a little room either side (a minute at least: one
	 * result, a quick check) */
	for (i = from; i < n; i++) {
		t0 = fmin(t0, rows[i].p.utime / 1e6);
		t1 = fmax(t1, rows[i].p.utime / 1e6);
	}
	pad = fmax((t1 - t0) * 0.05, 60);
	t0 -= pad;
	t1 += pad;
	for (q = 0, i = 0; q < NORDER; q++)
		if ((m & (1u << q)) && hc_hist_find(&rows[base].p, order[q]))
			plot_quantity(rows, n, from, base, order[q], i++ == 0, t0, t1);
	plend();
	return HC_EXIT_OK;
}

int hc_cli_history(int argc, char **argv)
{
	static const struct option opts[] = {{"config", required_argument, NULL, 'c'},
					     {"state-dir", required_argument, NULL, 's'},
					     {"since", required_argument, NULL, 'S'},
					     {"json", no_argument, NULL, 'j'},
					     {"plot", required_argument, NULL, 'p'},
					     {"help", no_argument, NULL, 'h'},
					     {NULL, 0, NULL, 0}};
	static struct hc_config cfg;
	const char *path = NULL, *dir = NULL, *plotfile = NULL;
	int64_t since = 0;
	struct hc_store *s;
	struct row *rows;
	int c, json = 0, n, from, rc = HC_EXIT_OK;

	memset(&cfg, 0, sizeof(cfg)); /* --state-dir alone: no [verify] limits */
	while ((c = getopt_long(argc, argv, "c:s:S:jp:h", opts, NULL)) != -1) {
		switch (c) {
		case 'c':
			path = optarg;
			break;
		case 's':
			dir = optarg;
			break;
		case 'S':
			since = parse_since(optarg);
			if (since < 0) {
				fprintf(stderr, "headcal history: --since YYYY-MM-DD or "
						"YYYY-MM-DDTHH:MM[:SS]Z (UTC)\n");
				return HC_EXIT_USAGE;
			}
			break;
		case 'j':
			json = 1;
			break;
		case 'p':
			plotfile = optarg;
			break;
		case 'h':
			printf("usage: headcal history [--config FILE | --state-dir DIR] [--since "
			       "DATE]\n"
			       "                       [--json] [--plot F.png]\n\n"
			       "The calibrations and checks over time, each quantity with its 1 "
			       "sigma,\n"
			       "held against the control limits of the first calibration (its "
			       "value +- 3\n"
			       "combined sigma, or +- [verify] limit_um); what lies outside is "
			       "flagged.\n");
			return HC_EXIT_OK;
		default:
			return HC_EXIT_USAGE;
		}
	}
	if (optind < argc)
		return HC_EXIT_USAGE;
	/* the config gives the state directory and [verify] limit_um; --state-dir alone
	 * needs no config (its limits are then the sigma-based ones) */
	if (!dir || path) {
		rc = hc_cli_load_config(path, &cfg);
		if (rc)
			return rc;
		if (!dir)
			dir = cfg.daemon.state_dir;
	}
	s = hc_cli_open_store(dir);
	if (!s)
		return HC_EXIT_FAIL;
	rows = load_rows(s, cfg.verify.limit_m, &n);
	hc_store_close(s);
	if (n < 0)
		return HC_EXIT_FAIL;
	for (from = 0; from < n && rows[from].p.utime < since; from++)
		;
	if (json)
		print_json(rows, n, from, cfg.verify.limit_m);
	else if (!plotfile || from < n)
		print_table(rows, n, from, cfg.verify.limit_m);
	if (plotfile) {
		rc = plot(plotfile, rows, n, from);
		if (rc == HC_EXIT_OK)
			fprintf(stderr, "headcal history: wrote %s\n", plotfile);
	}
	free(rows);
	return rc;
}
