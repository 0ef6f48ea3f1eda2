/* `headcal plan` and `headcal map` end to end through their entry points: the JSON contract,
 * exit statuses, error messages, and the plots. */
#include <check.h>
#include "harness_suite.h"
#include <json-c/json.h>
#include <png.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "harness.h"
#include "hc_cli.h"
#include <headcal/hc_config.h>
#include <headcal/hc_plan.h>
#include <headcal/hc_plan_out.h>

static const char *example = "[robot]\nname = scara1\nkinematics = scara\nl2_m = 0.30\n"
			     "l3_m = 0.20\n[joint q2]\nmin_deg = -140\nmax_deg = 140\n"
			     "error_deg = 0.01\n[joint q3]\nmin_deg = -150\nmax_deg = 150\n"
			     "error_deg = 0.01\n[planner]\nmetric = patent\n"
			     "singularity_margin_deg = 5\nreach_margin_m = 0\n";

static char dir[64];

static void write_file(const char *path, const char *text)
{
	FILE *f = fopen(path, "w");
	ck_assert_ptr_nonnull(f);
	fputs(text, f);
	fclose(f);
}

static void setup(void)
{
	snprintf(dir, sizeof(dir), "/tmp/hc-cli-XXXXXX");
	ck_assert_ptr_nonnull(mkdtemp(dir));
}

static void teardown(void)
{
	char cmd[128];
	snprintf(cmd, sizeof(cmd), "rm -rf %s", dir);
	ck_assert_int_eq(system(cmd), 0);
}

static double num(struct json_object *o, const char *path)
{
	char buf[128], *tok, *save = NULL;
	struct json_object *cur = o;

	snprintf(buf, sizeof(buf), "%s", path);
	for (tok = strtok_r(buf, ".", &save); tok; tok = strtok_r(NULL, ".", &save)) {
		struct json_object *next;
		if (json_object_is_type(cur, json_type_array))
			next = json_object_array_get_idx(cur, (size_t)atoi(tok));
		else
			ck_assert_msg(json_object_object_get_ex(cur, tok, &next), "no key %s in %s",
				      tok, path);
		ck_assert_ptr_nonnull(next);
		cur = next;
	}
	return json_object_get_double(cur);
}

START_TEST(worked_example_json)
{
	char path[128], *out, *err;
	struct json_object *root, *axes, *x, *eq, *v;
	int rc, i, mirror = 0, self = 0;

	snprintf(path, sizeof(path), "%s/scara1.conf", dir);
	write_file(path, example);
	rc = harness_capture(dir, hc_cli_plan, &out, &err, 4, "plan", "--config", path, "--json");
	ck_assert_msg(rc == 0, "exit %d, stderr: %s", rc, err);
	root = json_tokener_parse(out);
	ck_assert_ptr_nonnull(root);
	ck_assert(json_object_object_get_ex(root, "robot", &v));
	ck_assert_str_eq(json_object_get_string(v), "scara1");
	ck_assert(json_object_object_get_ex(root, "metric", &v));
	ck_assert_str_eq(json_object_get_string(v), "patent");
	ck_assert(json_object_object_get_ex(root, "axes", &axes));
	ck_assert_int_eq(json_object_array_length(axes), 2);
	x = json_object_array_get_idx(axes, 0);
	ck_assert(json_object_object_get_ex(x, "axis", &v));
	ck_assert_str_eq(json_object_get_string(v), "x");
	ck_assert(json_object_object_get_ex(x, "reachable", &v) && json_object_get_boolean(v));
	ck_assert_double_eq_tol(num(x, "optimum.s_m"), 0.499543, 1e-6);
	ck_assert_int_eq((int)num(x, "optimum.elbow"), 1);
	ck_assert_double_eq_tol(num(x, "optimum.q.q2"), -2.000, 1e-3);
	ck_assert_double_eq_tol(num(x, "optimum.q.q3"), 5.000, 1e-3);
	ck_assert_double_eq_tol(num(x, "optimum.error_m"), 1.827e-6, 1e-9);
	ck_assert_double_eq_tol(num(x, "worst.s_m"), 0.22361, 1e-5);
	ck_assert_double_eq_tol(num(x, "worst.q.q2"), -41.810, 1e-3);
	ck_assert_double_eq_tol(num(x, "worst.q.q3"), 131.810, 1e-3);
	ck_assert_double_eq_tol(num(x, "worst.error_m"), 3.491e-5, 1e-8);
	ck_assert_double_eq_tol(num(x, "analytic.zeros_m.0"), 0.1, 1e-12);
	ck_assert_double_eq_tol(num(x, "analytic.zeros_m.1"), 0.5, 1e-12);
	ck_assert_double_eq_tol(num(x, "analytic.worst_m"), 0.22361, 1e-5);
	ck_assert(json_object_object_get_ex(x, "equivalent", &eq));
	for (i = 0; i < (int)json_object_array_length(eq); i++) {
		struct json_object *e = json_object_array_get_idx(eq, (size_t)i);
		if (fabs(num(e, "q.q2") - 2.0) < 1e-3 && fabs(num(e, "q.q3") + 5.0) < 1e-3 &&
		    num(e, "elbow") == -1)
			mirror = 1;
		if (fabs(num(e, "q.q2") + 2.0) < 1e-3 && fabs(num(e, "q.q3") - 5.0) < 1e-3)
			self = 1;
		ck_assert_double_eq_tol(num(e, "error_m"), num(x, "optimum.error_m"), 1e-15);
	}
	ck_assert_msg(mirror && self, "equivalent lacks the mirror pose or the optimum: %s", out);
	/* y axis: same distance, q2 = 88 */
	ck_assert_double_eq_tol(num(axes, "1.optimum.s_m"), 0.499543, 1e-6);
	ck_assert_double_eq_tol(num(axes, "1.optimum.q.q2"), 88.000, 1e-3);
	ck_assert_double_eq_tol(num(axes, "1.optimum.q.q3"), 5.000, 1e-3);
	json_object_put(root);
	free(out);
	free(err);

	rc = harness_capture(dir, hc_cli_plan, &out, &err, 6, "plan", "--config", path, "--axis",
			     "y", "--json");
	ck_assert_int_eq(rc, 0);
	root = json_tokener_parse(out);
	ck_assert(json_object_object_get_ex(root, "axes", &axes));
	ck_assert_int_eq(json_object_array_length(axes), 1);
	ck_assert(json_object_object_get_ex(json_object_array_get_idx(axes, 0), "axis", &v));
	ck_assert_str_eq(json_object_get_string(v), "y");
	json_object_put(root);
	free(out);
	free(err);
}
END_TEST

START_TEST(human_output)
{
	char path[128], *out, *err;
	int rc;

	snprintf(path, sizeof(path), "%s/scara1.conf", dir);
	write_file(path, example);
	rc = harness_capture(dir, hc_cli_plan, &out, &err, 3, "plan", "--config", path);
	ck_assert_int_eq(rc, 0);
	ck_assert_msg(strstr(out, "s = +0.499543 m") && strstr(out, "error 1.827 um"), "%s", out);
	ck_assert_msg(strstr(out, "q2 = -2.000 deg") && strstr(out, "q3 = 5.000 deg"), "%s", out);
	ck_assert_msg(strstr(out, "decided by: "), "%s", out);
	ck_assert_msg(strstr(out, "0.100000 m (not admissible)"), "%s", out);
	free(out);
	free(err);
}
END_TEST

/* A six-joint arm with its head 80 mm below the flange: the errors are the measuring point's
 * and the output says so (29.070 um at the optimum on the worst metric; the flange's own
 * 14.198 um would be the old figure), the JSON gives head_height_m. */
START_TEST(arm_output_names_the_measuring_point)
{
	char path[512], *out, *err;
	struct json_object *root, *v;
	int rc;

	snprintf(path, sizeof(path), "%s/examples/arm6.conf", HEADCAL_SOURCE_DIR);
	rc = harness_capture(dir, hc_cli_plan, &out, &err, 5, "plan", "--config", path, "--axis",
			     "x");
	ck_assert_msg(rc == 0, "%s", err);
	ck_assert_msg(strstr(out, "errors at the measuring point: the end-link axis 80.0 mm from "
				  "the flange"),
		      "%s", out);
	ck_assert_msg(strstr(out, "s = +0.150623 m  error 29.070 um"), "%s", out);
	ck_assert_msg(strstr(out, "error 109.345 um"), "%s", out);
	free(out);
	free(err);
	rc = harness_capture(dir, hc_cli_plan, &out, &err, 6, "plan", "--config", path, "--axis",
			     "x", "--json");
	ck_assert_msg(rc == 0, "%s", err);
	root = json_tokener_parse(out);
	ck_assert(root && json_object_object_get_ex(root, "head_height_m", &v));
	ck_assert_double_eq_tol(json_object_get_double(v), 0.080, 1e-15);
	json_object_put(root);
	free(out);
	free(err);
}
END_TEST

/* examples/arm6.conf with every error_deg = 0, in dir: every admissible station ties. */
static void arm6_exact(char *path, size_t len)
{
	char src[512], *text, *p;

	snprintf(src, sizeof(src), "%s/examples/arm6.conf", HEADCAL_SOURCE_DIR);
	text = harness_slurp(src, NULL);
	ck_assert_ptr_nonnull(text);
	for (p = strstr(text, "error_deg = "); p; p = strstr(p, "error_deg = ")) {
		p += strlen("error_deg = ");
		for (*p++ = '0'; *p && *p != ' ' && *p != '\n'; p++)
			*p = ' ';
	}
	snprintf(path, len, "%s/arm6-exact.conf", dir);
	write_file(path, text);
	free(text);
}

/* More equivalent stations than a plan lists (HC_PLAN_MAX_EQUIV): examples/arm6.conf with no
 * joint error, so that every admissible station ties at zero. The plan lists the first ones and
 * says, in the JSON and in the text, how many it found and left out. */
START_TEST(equivalents_beyond_the_list_said)
{
	char src[512], path[128], *out, *err;
	struct json_object *root, *axes, *x, *v;
	int rc, listed, found, omitted;

	arm6_exact(path, sizeof(path));

	rc = harness_capture(dir, hc_cli_plan, &out, &err, 6, "plan", "--config", path, "--axis",
			     "x", "--json");
	ck_assert_msg(rc == 0, "exit %d: %s", rc, err);
	root = json_tokener_parse(out);
	ck_assert(root && json_object_object_get_ex(root, "axes", &axes));
	x = json_object_array_get_idx(axes, 0);
	ck_assert(json_object_object_get_ex(x, "equivalent", &v));
	listed = (int)json_object_array_length(v);
	ck_assert_int_eq(listed, HC_PLAN_MAX_EQUIV);
	ck_assert_msg(json_object_object_get_ex(x, "equivalent_found", &v), "no equivalent_found");
	found = json_object_get_int(v);
	ck_assert_msg(json_object_object_get_ex(x, "equivalent_omitted", &v),
		      "no equivalent_omitted");
	omitted = json_object_get_int(v);
	ck_assert_int_gt(omitted, 0);
	ck_assert_int_eq(found, listed + omitted);
	json_object_put(root);
	free(out);
	free(err);

	rc = harness_capture(dir, hc_cli_plan, &out, &err, 5, "plan", "--config", path, "--axis",
			     "x");
	ck_assert_msg(rc == 0, "exit %d: %s", rc, err);
	snprintf(src, sizeof(src),
		 "%d equivalent stations found, the first %d listed: %d not listed", found,
		 HC_PLAN_MAX_EQUIV, omitted);
	ck_assert_msg(strstr(out, src), "no '%s' in the text output", src);
	free(out);
	free(err);

	/* a plan that lists every one says nothing of it */
	snprintf(src, sizeof(src), "%s/examples/arm6.conf", HEADCAL_SOURCE_DIR);
	rc = harness_capture(dir, hc_cli_plan, &out, &err, 5, "plan", "--config", src, "--axis",
			     "x");
	ck_assert_msg(rc == 0, "exit %d: %s", rc, err);
	ck_assert_msg(!strstr(out, "not listed"), "examples/arm6.conf: a station not listed");
	free(out);
	free(err);
}
END_TEST

START_TEST(unreachable_exits_3)
{
	char path[128], *out, *err, *text;
	struct json_object *root, *axes, *v;
	int rc;

	snprintf(path, sizeof(path), "%s/narrow.conf", dir);
	/* q3 within +-2 deg but the margin asks |q3| >= 5 deg: nothing admissible */
	text = strdup(example);
	memcpy(strstr(text, "min_deg = -150"), "min_deg = -002", 14);
	memcpy(strstr(text, "max_deg = 150"), "max_deg = 002", 13);
	write_file(path, text);
	free(text);
	rc = harness_capture(dir, hc_cli_plan, &out, &err, 4, "plan", "--config", path, "--json");
	ck_assert_int_eq(rc, 3);
	root = json_tokener_parse(out);
	ck_assert_ptr_nonnull(root);
	ck_assert(json_object_object_get_ex(root, "axes", &axes));
	ck_assert(json_object_object_get_ex(json_object_array_get_idx(axes, 0), "reachable", &v));
	ck_assert(!json_object_get_boolean(v));
	ck_assert(json_object_object_get_ex(json_object_array_get_idx(axes, 0), "reason", &v));
	ck_assert_msg(strlen(json_object_get_string(v)) > 10, "empty reason");
	ck_assert(!json_object_object_get_ex(json_object_array_get_idx(axes, 0), "optimum", &v));
	json_object_put(root);
	free(out);
	free(err);
}
END_TEST

START_TEST(usage_and_config_errors_exit_2)
{
	char path[128], *out, *err, *text;
	int rc;

	rc = harness_capture(dir, hc_cli_plan, &out, &err, 3, "plan", "--config",
			     "/nonexistent/h.conf");
	ck_assert_int_eq(rc, 2);
	ck_assert_msg(strstr(err, "/nonexistent/h.conf: cannot open"), "%s", err);
	free(out);
	free(err);
	snprintf(path, sizeof(path), "%s/bad.conf", dir);
	text = strdup(example);
	memcpy(strstr(text, "l2_m = 0.30"), "l2_m = -.30", 11);
	write_file(path, text);
	free(text);
	rc = harness_capture(dir, hc_cli_plan, &out, &err, 3, "plan", "--config", path);
	ck_assert_int_eq(rc, 2);
	ck_assert_msg(strstr(err, "bad.conf:4: [robot] l2_m"), "%s", err);
	ck_assert_str_eq(out, "");
	free(out);
	free(err);
	rc = harness_capture(dir, hc_cli_plan, &out, &err, 5, "plan", "--config", path, "--axis",
			     "z");
	ck_assert_int_eq(rc, 2);
	free(out);
	free(err);
	rc = harness_capture(dir, hc_cli_plan, &out, &err, 1, "plan");
	ck_assert_int_eq(rc, 2);
	free(out);
	free(err);
}
END_TEST

static void assert_png(const char *path)
{
	char *data = harness_slurp(path, NULL);
	ck_assert_msg(!memcmp(data, "\x89PNG", 4), "%s is not a PNG", path);
	free(data);
}

START_TEST(plots)
{
	char path[128], png[128], svg[160], map[128], *out, *err, *data;
	int rc;

	snprintf(path, sizeof(path), "%s/scara1.conf", dir);
	snprintf(png, sizeof(png), "%s/plan.png", dir);
	snprintf(svg, sizeof(svg), "%s/plan.svg", dir);
	snprintf(map, sizeof(map), "%s/map.png", dir);
	write_file(path, example);
	rc = harness_capture(dir, hc_cli_plan, &out, &err, 5, "plan", "--config", path, "--plot",
			     png);
	ck_assert_msg(rc == 0, "%s", err);
	assert_png(png);
	free(out);
	free(err);
	rc = harness_capture(dir, hc_cli_plan, &out, &err, 7, "plan", "--config", path, "--axis",
			     "x", "--plot", svg);
	ck_assert_msg(rc == 0, "%s", err);
	data = harness_slurp(svg, NULL);
	ck_assert(strstr(data, "<svg") != NULL);
	free(data);
	free(out);
	free(err);
	rc = harness_capture(dir, hc_cli_map, &out, &err, 7, "map", "--config", path, "--plot", map,
			     "--grid", "60");
	ck_assert_msg(rc == 0, "%s", err);
	assert_png(map);
	free(out);
	free(err);
}
END_TEST

/* Nothing a plot draws runs off its page: no ink within 8 pixels of a panel's edge, where text
 * the page cuts would end (examples/arm6.conf's legend once lost "outside limits or margins"
 * past the right edge, a chain map its x label past the bottom and its titles past the
 * sides); every label keeps at least 10 pixels from it. Panels of 700 x 560 pixels: the plan
 * plot and a SCARA's map have two side by side, a chain's map two rows of two. */
static void assert_margins_clear(const char *png, int cols, int rows)
{
	png_image im;
	unsigned char *px;
	int x, y, w, h, ink = 0, fx = -1, fy = -1;

	memset(&im, 0, sizeof(im));
	im.version = PNG_IMAGE_VERSION;
	ck_assert_msg(png_image_begin_read_from_file(&im, png), "%s: %s", png, im.message);
	im.format = PNG_FORMAT_RGB;
	px = malloc(PNG_IMAGE_SIZE(im));
	ck_assert_ptr_nonnull(px);
	ck_assert_msg(png_image_finish_read(&im, NULL, px, 0, NULL), "%s: %s", png, im.message);
	w = (int)im.width / cols;
	h = (int)im.height / rows;
	ck_assert_int_eq(w * cols, (int)im.width);
	ck_assert_int_eq(h * rows, (int)im.height);
	for (y = 0; y < (int)im.height; y++)
		for (x = 0; x < (int)im.width; x++) {
			const unsigned char *p = px + 3 * ((size_t)y * im.width + (size_t)x);
			int edge = x % w < 8 || x % w >= w - 8 || y % h < 8 || y % h >= h - 8;
			if (edge && (p[0] < 200 || p[1] < 200 || p[2] < 200)) {
				if (!ink++)
					fx = x, fy = y;
			}
		}
	free(px);
	png_image_free(&im);
	ck_assert_msg(!ink, "%s: %d pixels drawn at a panel's edge, the first at (%d, %d)", png,
		      ink, fx, fy);
}

START_TEST(plots_stay_on_the_page)
{
	/* the arms with three branches on an axis (three legend lines), and the SCARA */
	static const char *const plan[] = {"arm6", "ur5", "irb120", "cell", "scara1-dh"};
	static const char *const map[] = {"arm6", "scara1-dh", "irb120", "cell"};
	char conf[512], png[160], *out, *err;
	size_t i;
	int rc;

	for (i = 0; i < sizeof(plan) / sizeof(plan[0]); i++) {
		snprintf(conf, sizeof(conf), "%s/examples/%s.conf", HEADCAL_SOURCE_DIR, plan[i]);
		snprintf(png, sizeof(png), "%s/plan-%s.png", dir, plan[i]);
		rc = harness_capture(dir, hc_cli_plan, &out, &err, 5, "plan", "--config", conf,
				     "--plot", png);
		ck_assert_msg(rc == 0, "%s: exit %d: %s", conf, rc, err);
		free(out);
		free(err);
		assert_margins_clear(png, 2, 1);
	}
	/* six branches on each axis: the legend's longest */
	arm6_exact(conf, sizeof(conf));
	snprintf(png, sizeof(png), "%s/plan-arm6-exact.png", dir);
	rc = harness_capture(dir, hc_cli_plan, &out, &err, 5, "plan", "--config", conf, "--plot",
			     png);
	ck_assert_msg(rc == 0, "%s: exit %d: %s", conf, rc, err);
	free(out);
	free(err);
	assert_margins_clear(png, 2, 1);
	for (i = 0; i < sizeof(map) / sizeof(map[0]); i++) {
		snprintf(conf, sizeof(conf), "%s/examples/%s.conf", HEADCAL_SOURCE_DIR, map[i]);
		snprintf(png, sizeof(png), "%s/map-%s.png", dir, map[i]);
		rc = harness_capture(dir, hc_cli_map, &out, &err, 5, "map", "--config", conf,
				     "--plot", png);
		ck_assert_msg(rc == 0, "%s: exit %d: %s", conf, rc, err);
		free(out);
		free(err);
		assert_margins_clear(png, 2, strcmp(map[i], "cell") ? 2 : 1);
	}
}
END_TEST

/* The map of a DH chain (stations walked along x0, turned about the waist) is the exact SCARA
 * map when the chain is that SCARA written in DH (examples/scara1-dh.conf against
 * examples/scara1.conf): the same error where both are admissible, the same admissible set
 * but for cells at its boundary. */
static struct hc_config *load_example(const char *name)
{
	char path[512];
	struct hc_config *cfg = calloc(1, sizeof(*cfg));
	struct hc_error e;

	snprintf(path, sizeof(path), "%s/examples/%s", HEADCAL_SOURCE_DIR, name);
	ck_assert_ptr_nonnull(cfg);
	ck_assert_msg(hc_config_load(path, cfg, &e) == 0, "%s", e.msg);
	return cfg;
}

START_TEST(chain_map_is_the_scara_map)
{
	enum { N = 41 };
	static double xy[N * N][2], es[N * N], ed[N * N];
	struct hc_config *sc = load_example("scara1.conf"), *dh = load_example("scara1-dh.conf");
	struct hc_error e;
	int a, i, both = 0, differ = 0;

	ck_assert_int_eq(dh->robot.kind, HC_KIN_DH);
	for (i = 0; i < N * N; i++) {
		xy[i][0] = -0.5 + 1.0 * (i / N) / (N - 1) + 1e-4;
		xy[i][1] = -0.5 + 1.0 * (i % N) / (N - 1) + 1e-4;
	}
	for (a = 0; a < 2; a++) {
		ck_assert_int_eq(hc_map_errors(&sc->robot, &sc->planner, (enum hc_axis)a,
					       (const double(*)[2])xy, N * N, es, &e),
				 0);
		ck_assert_msg(hc_map_errors(&dh->robot, &dh->planner, (enum hc_axis)a,
					    (const double(*)[2])xy, N * N, ed, &e) == 0,
			      "%s", e.msg);
		for (i = 0; i < N * N; i++) {
			if (isnan(es[i]) != isnan(ed[i])) {
				differ++;
				continue;
			}
			if (isnan(es[i]))
				continue;
			both++;
			ck_assert_msg(fabs(ed[i] - es[i]) <= 0.01 * es[i] + 0.05e-6,
				      "axis %d at (%.4f, %.4f): chain %g um, scara %g um", a,
				      xy[i][0], xy[i][1], ed[i] * 1e6, es[i] * 1e6);
		}
	}
	ck_assert_msg(both > N * N / 2, "%d points admissible in both", both);
	ck_assert_msg(differ < both / 20, "%d of %d points admissible in one map only", differ,
		      both);
	free(sc);
	free(dh);
}
END_TEST

/* `headcal map` for six-joint arms: the PNG, and a chain whose first joint does not turn the
 * arm about the base z axis is refused (exit 1, the reason on stderr). */
START_TEST(chain_map_plot)
{
	char path[512], png[128], bad[128], *out, *err, *text;
	int rc;

	snprintf(path, sizeof(path), "%s/examples/arm6.conf", HEADCAL_SOURCE_DIR);
	snprintf(png, sizeof(png), "%s/arm6-map.png", dir);
	rc = harness_capture(dir, hc_cli_map, &out, &err, 7, "map", "--config", path, "--plot", png,
			     "--grid", "60");
	ck_assert_msg(rc == 0, "%s", err);
	assert_png(png);
	free(out);
	free(err);
	/* arm6 with a slide for its waist: the first revolute joint (2) turns about a horizontal
	 * axis */
	text = harness_slurp(path, NULL);
	snprintf(bad, sizeof(bad), "%s/slide.conf", dir);
	{
		FILE *f = fopen(bad, "w");
		const char *k1 = strstr(text, "[joint 1]"), *k2 = strstr(text, "[joint 2]");
		ck_assert_ptr_nonnull(f);
		ck_assert(k1 && k2);
		fwrite(text, 1, (size_t)(k1 - text), f);
		fputs("[joint 1]\ntype = prismatic\na_m = 0\nalpha_deg = 90\nd_m = 0.6718\n"
		      "theta_deg = 0\nmin_m = -0.1\nmax_m = 0.1\n\n",
		      f);
		fputs(k2, f);
		fclose(f);
	}
	free(text);
	rc = harness_capture(dir, hc_cli_map, &out, &err, 7, "map", "--config", bad, "--plot", png,
			     "--grid", "20");
	ck_assert_int_eq(rc, 1);
	ck_assert_msg(strstr(err, "base z axis"), "%s", err);
	free(out);
	free(err);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("cli_plan");
	TCase *tc = tcase_create("core");

	tcase_add_checked_fixture(tc, setup, teardown);
	/* the chain maps take 1 s each here, 20 to 60 s under ASan on a loaded machine */
	tcase_set_timeout(tc, 240);
	tcase_add_test(tc, worked_example_json);
	tcase_add_test(tc, human_output);
	tcase_add_test(tc, arm_output_names_the_measuring_point);
	tcase_add_test(tc, equivalents_beyond_the_list_said);
	tcase_add_test(tc, unreachable_exits_3);
	tcase_add_test(tc, usage_and_config_errors_exit_2);
	tcase_add_test(tc, plots);
	tcase_add_test(tc, plots_stay_on_the_page);
	tcase_add_test(tc, chain_map_is_the_scara_map);
	tcase_add_test(tc, chain_map_plot);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
