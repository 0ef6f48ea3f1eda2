/* Results over time (hc_history.h) and `headcal history` through its entry point: the
 * quantities read from stored results, the comparison that headcal verify judges a check by
 * and that flags drift, the [verify] section's errors with file:line, and the table, JSON
 * and plot of a state directory this test writes (a drift included). */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <json-c/json.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <headcal/hc_config.h>

#include <headcal/hc_kin.h>

#include "harness.h"
#include "hc_cli.h"
#include "hc_eval_input.h"
#include "hc_history.h"
#include "hc_replay.h"
#include "hc_rng.h"
#include "hc_store.h"

static char dir[64];

static const char *robot = "[robot]\nname = scara1\nkinematics = scara\nl2_m = 0.30\n"
			   "l3_m = 0.20\n[joint q2]\nmin_deg = -140\nmax_deg = 140\n"
			   "error_deg = 0.01\n[joint q3]\nmin_deg = -150\nmax_deg = 150\n"
			   "error_deg = 0.01\n";

static void setup(void)
{
	snprintf(dir, sizeof(dir), "/tmp/hc-history-XXXXXX");
	ck_assert_ptr_nonnull(mkdtemp(dir));
}

static void teardown(void)
{
	char cmd[128];
	snprintf(cmd, sizeof(cmd), "rm -rf %s", dir);
	ck_assert_int_eq(system(cmd), 0);
}

/* A result as headcald stores it (the keys history reads), values in m. axes: 1 x, 2 y, 3. */
static struct json_object *result(const char *kind, int axes, double tx, double ty, double sig,
				  double zx, double zy, double zsig)
{
	struct json_object *o = json_object_new_object(), *off = json_object_new_object(),
			   *arr = json_object_new_array();
	int a;

	json_object_object_add(o, "robot", json_object_new_string("scara1"));
	json_object_object_add(o, "kind", json_object_new_string(kind));
	json_object_object_add(off, "solved", json_object_new_boolean(axes == 3));
	json_object_object_add(off, "tx_m", json_object_new_double(tx));
	json_object_object_add(off, "ty_m", json_object_new_double(ty));
	json_object_object_add(off, "tx_sigma_m", json_object_new_double(sig));
	json_object_object_add(off, "ty_sigma_m", json_object_new_double(sig));
	json_object_object_add(o, "offset", off);
	for (a = 0; a < 2; a++) {
		struct json_object *x;
		if (!(axes & (1 << a)))
			continue;
		x = json_object_new_object();
		json_object_object_add(x, "axis", json_object_new_string(a ? "y" : "x"));
		json_object_object_add(x, "station_m", json_object_new_double(0.4995));
		json_object_object_add(x, "sensor_zero_m", json_object_new_double(a ? zy : zx));
		json_object_object_add(x, "sensor_zero_sigma_m", json_object_new_double(zsig));
		json_object_object_add(x, "offset_component_m",
				       json_object_new_double(a ? ty : tx));
		json_object_object_add(x, "offset_component_sigma_m", json_object_new_double(sig));
		json_object_array_add(arr, x);
	}
	json_object_object_add(o, "axes", arr);
	return o;
}

START_TEST(quantities_and_comparison)
{
	struct json_object *a = result("calibration", 3, 4.02e-3, 2.5e-3, 1e-6, 3e-4, -2e-4, 2e-6);
	struct json_object *b = result("verify", 3, 4.0215e-3, 2.5e-3, 1e-6, 3e-4, -2e-4, 2e-6);
	struct json_object *one = result("calibration", 1, 4.02e-3, 0, 1e-6, 3e-4, 0, 2e-6);
	struct hc_hist_point pa, pb, p1;
	struct hc_hist_compare c;
	char flags[64];

	json_object_object_add(a, "id", json_object_new_string("A"));
	json_object_object_add(b, "id", json_object_new_string("B"));
	json_object_object_add(one, "id", json_object_new_string("C"));
	ck_assert_int_eq(hc_hist_point_from_json(a, &pa), 0);
	ck_assert_int_eq(hc_hist_point_from_json(b, &pb), 0);
	ck_assert_int_eq(hc_hist_point_from_json(one, &p1), 0);
	ck_assert_int_eq(pa.verify, 0);
	ck_assert_int_eq(pa.passed, -1);
	ck_assert_int_eq(pb.verify, 1);
	/* both axes: tx, ty, the two registrations, and the components that tx and ty say */
	ck_assert_int_eq(pa.n, 6);
	ck_assert_ptr_nonnull(hc_hist_find(&pa, "tx"));
	ck_assert_ptr_nonnull(hc_hist_find(&pa, "registration_y"));
	ck_assert_ptr_nonnull(hc_hist_find(&pa, "offset_x"));
	ck_assert(hc_hist_redundant(&pa, "offset_x") && !hc_hist_redundant(&pa, "tx"));
	ck_assert_double_eq_tol(hc_hist_find(&pa, "registration_x")->sigma, 2e-6, 1e-15);
	/* one axis: its registration and the offset's component along it */
	ck_assert_int_eq(p1.n, 2);
	ck_assert_ptr_nonnull(hc_hist_find(&p1, "offset_x"));
	ck_assert(!isnan(p1.station[0]) && isnan(p1.station[1]));

	/* a check's default: k combined sigma for a false alarm rate of 0.3 % over the four
	 * quantities compared, k = 3.37; tx 1.5 um off, 3.37 * sqrt(2) * 1 um = 4.77 um allowed */
	hc_hist_compare(&pa, &pb, 0, HC_VERIFY_FALSE_ALARM, &c);
	ck_assert_int_eq(c.n, 4);
	ck_assert_int_eq(c.passed, 1);
	ck_assert_str_eq(c.d[0].name, "tx");
	ck_assert_double_eq_tol(c.d[0].difference, 1.5e-6, 1e-12);
	ck_assert_double_eq_tol(c.k, hc_hist_sidak_k(HC_VERIFY_FALSE_ALARM, 4), 1e-12);
	ck_assert_double_eq_tol(c.k, 3.37, 0.005);
	ck_assert_double_eq_tol(c.d[0].tolerance, c.k * sqrt(2) * 1e-6, 1e-12);
	/* the history's control limits: 3 combined sigma, each quantity on its own */
	hc_hist_compare(&pa, &pb, 0, 0, &c);
	ck_assert_double_eq(c.k, 3);
	ck_assert_double_eq_tol(c.d[0].tolerance, 3 * sqrt(2) * 1e-6, 1e-12);
	/* a fixed tolerance of 1 um: tx is out, the rest within */
	hc_hist_compare(&pa, &pb, 1e-6, HC_VERIFY_FALSE_ALARM, &c);
	ck_assert_double_eq(c.k, 0);
	ck_assert_double_eq_tol(c.d[1].tolerance, 1e-6, 1e-15);
	ck_assert_int_eq(c.passed, 0);
	ck_assert_int_eq(c.d[0].within, 0);
	ck_assert_int_eq(c.d[1].within, 1);
	hc_hist_flags(&c, flags, sizeof(flags));
	ck_assert_str_eq(flags, "tx");
	/* a one-axis check against a two-axis calibration: its registration and the offset's
	 * component along its axis; k for those two */
	hc_hist_compare(&pb, &p1, 0, HC_VERIFY_FALSE_ALARM, &c);
	ck_assert_int_eq(c.n, 2);
	ck_assert_double_eq_tol(c.k, hc_hist_sidak_k(HC_VERIFY_FALSE_ALARM, 2), 1e-12);
	ck_assert_str_eq(c.d[0].name, "registration_x");
	ck_assert_str_eq(c.d[1].name, "offset_x");
	ck_assert_double_eq_tol(c.d[1].difference, -1.5e-6, 1e-12);
	json_object_put(a);
	json_object_put(b);
	json_object_put(one);
	{
		struct json_object *bad = json_object_new_object();
		ck_assert_int_eq(hc_hist_point_from_json(bad, &pa), -EINVAL);
		json_object_put(bad);
	}
}
END_TEST

/* k from the rate, not a table: erfc(k / sqrt 2), each quantity's two-sided rate, is what
 * leaves the n of them together the rate asked for */
START_TEST(sidak_k)
{
	int n;

	ck_assert_double_eq_tol(hc_hist_sidak_k(erfc(3 / sqrt(2)), 1), 3, 1e-9);
	for (n = 1; n <= HC_HIST_MAX_Q; n++) {
		double k = hc_hist_sidak_k(HC_VERIFY_FALSE_ALARM, n);
		double all = pow(1 - erfc(k / sqrt(2)), n);
		ck_assert_double_eq_tol(1 - all, HC_VERIFY_FALSE_ALARM, 1e-9);
		ck_assert(n == 1 || k > hc_hist_sidak_k(HC_VERIFY_FALSE_ALARM, n - 1));
	}
	ck_assert(isnan(hc_hist_sidak_k(0, 4)) && isnan(hc_hist_sidak_k(1, 4)) &&
		  isnan(hc_hist_sidak_k(0.003, 0)));
}
END_TEST

/* ---- the false alarm rate of the verdict, by simulation ---- */

#define MC_CHECKS 100000

/* A standard Gaussian from g (Marsaglia's polar method, as src/accuracy.c makes its own). */
static double gauss(struct hc_rng *g)
{
	double u, v, s;

	do {
		u = 2 * hc_rng_uniform(g) - 1;
		v = 2 * hc_rng_uniform(g) - 1;
		s = u * u + v * v;
	} while (s >= 1 || s == 0);
	return u * sqrt(-2 * log(s) / s);
}

/* The interval [*lo, *hi] that a count of Binomial(n, p) falls outside with probability at
 * most 1 - conf, half below and half above (exact, from the terms of the distribution). */
static void binomial_bounds(int n, double p, double conf, int *lo, int *hi)
{
	double tail = (1 - conf) / 2, below = 0, lp = log(p), lq = log1p(-p);
	int k;

	*lo = 0;
	*hi = n;
	for (k = 0; k <= n; k++) {
		double term = exp(lgamma(n + 1.0) - lgamma(k + 1.0) - lgamma(n - k + 1.0) + k * lp +
				  (n - k) * lq);
		if (below + term <= tail)
			*lo = k + 1; /* P(X < k + 1) still within the lower tail */
		below += term;
		if (1 - below <= tail) {
			*hi = k; /* P(X > k) within the upper tail */
			break;
		}
	}
}

/* checks checks of an unchanged cell: the check and the calibration each a Gaussian draw about
 * the same true values with the sigmas they predict (the check's from fewer pairs: larger),
 * judged by the verdict headcal verify uses (tolerance 0, the rate); the number that fail. */
static int false_alarms(const struct hc_hist_point *cal, const struct hc_hist_point *chk,
			int checks, uint64_t seed, double rate, struct hc_hist_compare *last)
{
	struct hc_hist_point r = *cal, p = *chk;
	struct hc_rng g;
	int i, j, failed = 0;

	hc_rng_seed(&g, seed);
	for (i = 0; i < checks; i++) {
		for (j = 0; j < r.n; j++)
			r.q[j].value = cal->q[j].value + cal->q[j].sigma * gauss(&g);
		for (j = 0; j < p.n; j++)
			p.q[j].value = chk->q[j].value + chk->q[j].sigma * gauss(&g);
		hc_hist_compare(&r, &p, 0, rate, last);
		failed += !last->passed;
	}
	return failed;
}

/* A point of the given axes with every quantity's own sigma: sig[q] * scale. */
static void mc_point(int axes, double scale, struct hc_hist_point *p)
{
	struct json_object *o =
	    result("calibration", axes, 4.02e-3, 2.5e-3, 1e-6, 3e-4, -2e-4, 2e-6);
	int j;

	json_object_object_add(o, "id", json_object_new_string("MC"));
	ck_assert_int_eq(hc_hist_point_from_json(o, p), 0);
	json_object_put(o);
	for (j = 0; j < p->n; j++) /* 0.8 to 2.3 um: unlike one another, as in a real cell */
		p->q[j].sigma = (0.8 + 0.3 * j) * 1e-6 * scale;
}

/* The stated rate, measured: 100000 checks of an unchanged cell (a fixed seed), the count of
 * false alarms within the 99.9 % bounds of Binomial(100000, 0.003): both axes (4 quantities
 * compared of the 6 each carries), one axis (2), a one-axis check of a two-axis calibration
 * (2). And the default before it (3 sigma each: 1 - 0.9973^4 = 1.07 % for four quantities)
 * falls outside them. */
START_TEST(false_alarm_rate_of_an_unchanged_cell)
{
	static const struct {
		int cal_axes, chk_axes, compared;
	} cases[] = {{3, 3, 4}, {1, 1, 2}, {3, 2, 2}};
	struct hc_hist_point cal, chk;
	struct hc_hist_compare c;
	int lo, hi, i, n;

	binomial_bounds(MC_CHECKS, HC_VERIFY_FALSE_ALARM, 0.999, &lo, &hi);
	ck_assert(lo > 200 && lo < 300 && hi > 300 && hi < 400);
	for (i = 0; i < (int)(sizeof(cases) / sizeof(cases[0])); i++) {
		mc_point(cases[i].cal_axes, 1, &cal);
		mc_point(cases[i].chk_axes, sqrt(2), &chk); /* 1 pair against 2 */
		n = false_alarms(&cal, &chk, MC_CHECKS, 20261224u + (uint64_t)i,
				 HC_VERIFY_FALSE_ALARM, &c);
		fprintf(stderr,
			"false alarms, %d quantities compared (k %.3f): %d of %d checks = %.3f %% "
			"(stated %.1f %%, 99.9 %% bounds %d..%d = %.3f..%.3f %%)\n",
			c.n, c.k, n, MC_CHECKS, 100.0 * n / MC_CHECKS, 100 * HC_VERIFY_FALSE_ALARM,
			lo, hi, 100.0 * lo / MC_CHECKS, 100.0 * hi / MC_CHECKS);
		ck_assert_int_eq(c.n, cases[i].compared);
		ck_assert_msg(n >= lo && n <= hi, "%d quantities: %d false alarms, not in %d..%d",
			      c.n, n, lo, hi);
	}
	/* the former default, 3 combined sigma for each quantity, on the four-quantity check */
	mc_point(3, 1, &cal);
	mc_point(3, sqrt(2), &chk);
	n = false_alarms(&cal, &chk, MC_CHECKS, 20261224u, 0, &c);
	fprintf(stderr, "false alarms at 3 sigma each, %d quantities: %d of %d = %.3f %%\n", c.n, n,
		MC_CHECKS, 100.0 * n / MC_CHECKS);
	ck_assert_msg(n > hi, "3 sigma each: %d false alarms, expected above %d", n, hi);
}
END_TEST

/* ---- the same, through the evaluation ---- */

#define EV_CHECKS 20000
#define DEG	  (M_PI / 180.0)

/* A record of examples/cell.conf's cell (hold mode, both axes, pairs pairs per axis) whose
 * head offset is T and whose sensors' zeros lie at Z: each reading from the measurement model
 * u = A + (R(theta) t)_a - z_a (hc_eval.h) plus the sensor's noise, noise * a Gaussian. */
static struct json_object *ev_record(const struct hc_config *cfg, int pairs, double noise,
				     struct hc_rng *g)
{
	static const double T[2] = {0.004019, 0.002470}, Z[2] = {0.4995424, 0.4995441};
	static const double q23[2][2] = {{-2.0, 5.0}, {88.0, 5.0}};
	struct json_object *o = json_object_new_object(), *axes = json_object_new_array();
	int a, k, s, j;

	json_object_object_add(o, "robot", json_object_new_string(cfg->robot.name));
	json_object_object_add(o, "mode", json_object_new_string("hold"));
	for (a = 0; a < 2; a++) {
		struct json_object *ao = json_object_new_object(), *rd = json_object_new_array();
		json_object_object_add(ao, "axis", json_object_new_string(a ? "y" : "x"));
		json_object_object_add(ao, "sensor",
				       json_object_new_string(a ? "gauge_y" : "gauge_x"));
		for (k = 0; k < pairs; k++) {
			struct json_object *p = json_object_new_object();
			for (s = 0; s < 2; s++) {
				struct json_object *jo = json_object_new_object();
				double q[HC_MAX_JOINTS] = {0}, f[3], th, u;
				char key[16];
				q[1] = q23[a][0] * DEG;
				q[2] = q23[a][1] * DEG;
				q[3] = -(q23[a][0] + q23[a][1]) * DEG + (s ? M_PI : 0);
				hc_robot_flange(&cfg->robot, q, f);
				th = hc_eval_end_angle(&cfg->robot, q);
				u = f[a] +
				    (a ? T[0] * sin(th) + T[1] * cos(th)
				       : T[0] * cos(th) - T[1] * sin(th)) -
				    Z[a] + noise * gauss(g);
				snprintf(key, sizeof(key), "u%d_m", s + 1);
				json_object_object_add(p, key, json_object_new_double(u));
				for (j = 0; j < cfg->robot.n_joints; j++)
					json_object_object_add(jo, cfg->robot.joint[j].name,
							       json_object_new_double(q[j]));
				snprintf(key, sizeof(key), "q%d", s + 1);
				json_object_object_add(p, key, jo);
			}
			json_object_array_add(rd, p);
		}
		json_object_object_add(ao, "readings", rd);
		json_object_array_add(axes, ao);
	}
	json_object_object_add(o, "axes", axes);
	return o;
}

/* A calibration or a check of that cell as the history reads it: the record solved by the
 * daemon's builder and hc_eval_run (hc_replay_run), its result document
 * (hc_replay_document), read back (hc_hist_point_from_json). */
static void ev_point(const struct hc_config *cfg, int pairs, double noise, struct hc_rng *g,
		     const char *id, struct hc_hist_point *p)
{
	static struct hc_replay rp;
	struct json_object *o = ev_record(cfg, pairs, noise, g), *doc;
	struct hc_error err;

	hc_error_clear(&err);
	ck_assert_msg(hc_replay_run(o, cfg, &rp, &err) == 0, "%s", err.msg);
	doc = hc_replay_document(o, &rp, "EV", "cell.conf", 1);
	ck_assert_ptr_nonnull(doc);
	json_object_object_add(doc, "id", json_object_new_string(id));
	ck_assert_int_eq(hc_hist_point_from_json(doc, p), 0);
	json_object_put(doc);
	json_object_put(o);
}

/* checks checks of examples/cell.conf's cell, unchanged: a calibration of 3 pairs per axis and
 * a check of 1, each from readings with noise (m, 1 sigma) through the evaluation, judged by
 * the verdict headcal verify uses; the number that fail. The joints are exact (their errors
 * set to 0 in cfg): the predicted sigmas are the sensors' alone. */
static int ev_false_alarms(const struct hc_config *cfg, int checks, double noise, uint64_t seed,
			   struct hc_hist_compare *c)
{
	struct hc_hist_point cal, chk;
	struct hc_rng g;
	int i, failed = 0;

	hc_rng_seed(&g, seed);
	for (i = 0; i < checks; i++) {
		ev_point(cfg, 3, noise, &g, "CAL", &cal);
		ev_point(cfg, 1, noise, &g, "CHK", &chk);
		hc_hist_compare(&cal, &chk, 0, HC_VERIFY_FALSE_ALARM, c);
		failed += !c->passed;
	}
	return failed;
}

/* The false alarm rate through the evaluation itself: simulated readings of an unchanged cell
 * with the configured sensor noise (sensor_sigma_um), solved as headcald solves them, compared
 * as headcal verify compares. The four quantities are correlated (tx and the registration of
 * one axis come from the same readings), so the rate is at most the stated 0.3 % (Sidak):
 * the count must not exceed the upper 99.9 % bound of Binomial(20000, 0.003). And it can fail:
 * with a sensor 1.5 times noisier than configured the predicted sigmas are wrong and the
 * count is far above that bound. */
START_TEST(false_alarms_through_the_evaluation)
{
	static struct hc_config cfg;
	struct hc_hist_compare c;
	struct hc_error err;
	char conf[4096];
	const char *src = getenv("HEADCAL_SOURCE_DIR");
	int lo, hi, n, j;

	snprintf(conf, sizeof(conf), "%s/examples/cell.conf", src ? src : "..");
	hc_error_clear(&err);
	ck_assert_msg(hc_config_load(conf, &cfg, &err) == 0, "%s", err.msg);
	for (j = 0; j < cfg.robot.n_joints; j++)
		cfg.robot.joint[j].error = 0;
	binomial_bounds(EV_CHECKS, HC_VERIFY_FALSE_ALARM, 0.999, &lo, &hi);
	n = ev_false_alarms(&cfg, EV_CHECKS, cfg.cycle.sensor_sigma, 20261224u, &c);
	fprintf(stderr,
		"through the evaluation, %d quantities compared (k %.3f, sensor %.2f um): %d of %d "
		"checks = %.3f %% (stated at most %.1f %%, upper 99.9 %% bound %d = %.3f %%)\n",
		c.n, c.k, cfg.cycle.sensor_sigma * 1e6, n, EV_CHECKS, 100.0 * n / EV_CHECKS,
		100 * HC_VERIFY_FALSE_ALARM, hi, 100.0 * hi / EV_CHECKS);
	ck_assert_int_eq(c.n, 4);
	ck_assert_msg(n <= hi, "%d false alarms through the evaluation, above %d", n, hi);
	n = ev_false_alarms(&cfg, EV_CHECKS / 4, 1.5 * cfg.cycle.sensor_sigma, 20261225u, &c);
	fprintf(stderr, "the sensor 1.5 times noisier than configured: %d of %d checks = %.3f %%\n",
		n, EV_CHECKS / 4, 400.0 * n / EV_CHECKS);
	binomial_bounds(EV_CHECKS / 4, HC_VERIFY_FALSE_ALARM, 0.999, &lo, &hi);
	ck_assert_msg(n > hi, "a noisier sensor: only %d false alarms of %d, not above %d", n,
		      EV_CHECKS / 4, hi);
}
END_TEST

static int load(const char *extra, struct hc_config *cfg, struct hc_error *err)
{
	char text[2048];

	snprintf(text, sizeof(text), "%s%s", robot, extra);
	hc_error_clear(err);
	return hc_config_parse("v.conf", text, strlen(text), cfg, err);
}

START_TEST(verify_section)
{
	static const struct {
		const char *text, *msg;
	} bad[] = {
	    {"[verify]\npairs = 0\n", "v.conf:15"},
	    {"[verify]\npairs = 101\n", "pairs"},
	    {"[verify]\ntolerance_um = -1\n", "tolerance_um"},
	    {"[verify]\naxes = z\n", "axes"},
	    {"[verify]\nlimit_um = ten\n", "limit_um"},
	    {"[verify]\npairs = 2\nrepeats = 3\n", "v.conf:16"},
	};
	static struct hc_config cfg;
	struct hc_error err;
	size_t i;

	ck_assert_int_eq(load("", &cfg, &err), 0);
	ck_assert_int_eq(cfg.verify.pairs, 1);
	ck_assert_double_eq(cfg.verify.tolerance_m, 0);
	ck_assert_int_eq(cfg.verify.axes, HC_VERIFY_AXES_CALIBRATION);
	ck_assert_uint_eq(hc_verify_cfg_axes(&cfg.verify), 0);
	ck_assert_int_eq(
	    load("[verify]\npairs = 3\ntolerance_um = 5\naxes = x,y\nlimit_um = 12.5\n", &cfg,
		 &err),
	    0);
	ck_assert_int_eq(cfg.verify.pairs, 3);
	ck_assert_double_eq_tol(cfg.verify.tolerance_m, 5e-6, 1e-15);
	ck_assert_double_eq_tol(cfg.verify.limit_m, 12.5e-6, 1e-15);
	ck_assert_uint_eq(hc_verify_cfg_axes(&cfg.verify), 3);
	ck_assert_int_eq(load("[verify]\naxes = y\n", &cfg, &err), 0);
	ck_assert_uint_eq(hc_verify_cfg_axes(&cfg.verify), 2);
	for (i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		ck_assert_msg(load(bad[i].text, &cfg, &err) < 0, "accepted: %s", bad[i].text);
		ck_assert_msg(strstr(err.msg, bad[i].msg), "'%s': '%s', want '%s'", bad[i].text,
			      err.msg, bad[i].msg);
		ck_assert_msg(strstr(err.msg, "v.conf:"), "no file:line in '%s'", err.msg);
	}
}
END_TEST

/* A state directory: a calibration (the baseline), a check within it, a check whose x
 * registration moved 30 um (drift), a later calibration within, and a replay of the first
 * (headcal replay --store: a copy marked replay_of). */
static void write_store(char *state, size_t len)
{
	static const int64_t day = 86400LL * 1000000;
	const int64_t t0 = 1765500000LL * 1000000; /* 2025-12-12 */
	struct hc_error err;
	struct hc_store *s;
	char id[HC_STORE_ID_MAX];
	struct json_object *o[5];
	int i;

	snprintf(state, len, "%s/state", dir);
	hc_error_clear(&err);
	s = hc_store_open(state, &err);
	ck_assert_msg(s != NULL, "%s", err.msg);
	o[0] = result("calibration", 3, 4.0200e-3, 2.5300e-3, 1e-6, 3.000e-4, -2.000e-4, 2e-6);
	o[1] = result("verify", 3, 4.0205e-3, 2.5295e-3, 1e-6, 3.002e-4, -2.001e-4, 2e-6);
	o[2] = result("verify", 3, 4.0203e-3, 2.5302e-3, 1e-6, 3.300e-4, -2.002e-4, 2e-6);
	o[3] = result("calibration", 3, 4.0199e-3, 2.5301e-3, 1e-6, 2.999e-4, -1.998e-4, 2e-6);
	o[4] = result("calibration", 3, 4.0201e-3, 2.5300e-3, 1e-6, 3.000e-4, -2.000e-4, 2e-6);
	json_object_object_add(o[4], "replay_of", json_object_new_string("20251212T004000Z-000"));
	for (i = 0; i < 5; i++) {
		struct json_object *vf = json_object_new_object();
		json_object_object_add(o[i], "utime", json_object_new_int64(t0 + i * day));
		json_object_object_add(vf, "reference", json_object_new_string("x"));
		json_object_object_add(vf, "passed", json_object_new_boolean(i == 1));
		if (i == 1 || i == 2)
			json_object_object_add(o[i], "verify", vf);
		else
			json_object_put(vf);
		ck_assert_int_eq(hc_store_save(s, o[i], t0 + i * day, id, sizeof(id), &err), 0);
		json_object_put(o[i]);
	}
	hc_store_close(s);
}

static struct json_object *entry(struct json_object *root, int i)
{
	struct json_object *arr;
	ck_assert(json_object_object_get_ex(root, "results", &arr));
	return json_object_array_get_idx(arr, (size_t)i);
}

START_TEST(history_of_a_state_dir)
{
	char state[128], conf[160], png[160], *out, *err;
	struct json_object *root, *e, *x, *qs;
	int i, found = 0;

	write_store(state, sizeof(state));
	ck_assert_int_eq(harness_capture(dir, hc_cli_history, &out, &err, 4, "history",
					 "--state-dir", state, "--json"),
			 0);
	root = json_tokener_parse(out);
	ck_assert_msg(root != NULL, "not JSON: %s", out);
	ck_assert(json_object_object_get_ex(root, "results", &x));
	ck_assert_int_eq(json_object_array_length(x), 5);
	ck_assert(json_object_object_get_ex(root, "baseline", &x));
	ck_assert_str_eq(json_object_get_string(x),
			 json_object_get_string(json_object_object_get(entry(root, 0), "id")));
	/* the baseline, then a check within, then the drift of registration_x only */
	ck_assert_int_eq(json_object_array_length(json_object_object_get(entry(root, 1), "drift")),
			 0);
	e = entry(root, 2);
	ck_assert_str_eq(json_object_get_string(json_object_object_get(e, "kind")), "verify");
	x = json_object_object_get(e, "drift");
	ck_assert_int_eq(json_object_array_length(x), 1);
	ck_assert_str_eq(json_object_get_string(json_object_array_get_idx(x, 0)), "registration_x");
	qs = json_object_object_get(e, "quantities");
	for (i = 0; i < (int)json_object_array_length(qs); i++) {
		struct json_object *q = json_object_array_get_idx(qs, (size_t)i);
		if (strcmp(json_object_get_string(json_object_object_get(q, "name")),
			   "registration_x"))
			continue;
		found = 1;
		ck_assert_double_eq_tol(
		    json_object_get_double(json_object_object_get(q, "value_m")), 3.3e-4, 1e-12);
		ck_assert_double_eq_tol(
		    json_object_get_double(json_object_object_get(q, "sigma_m")), 2e-6, 1e-15);
		/* 3 combined sigma about the baseline's 300 um */
		ck_assert_double_eq_tol(
		    json_object_get_double(json_object_object_get(q, "upper_m")),
		    3.0e-4 + 3 * sqrt(8) * 1e-6, 1e-12);
		ck_assert(!json_object_get_boolean(json_object_object_get(q, "within")));
	}
	ck_assert(found);
	ck_assert_int_eq(json_object_array_length(json_object_object_get(entry(root, 3), "drift")),
			 0);
	/* a replay is listed as one, compared like the rest, never the baseline */
	e = entry(root, 4);
	ck_assert_str_eq(json_object_get_string(json_object_object_get(e, "kind")), "replay");
	ck_assert_str_eq(json_object_get_string(json_object_object_get(e, "replay_of")),
			 "20251212T004000Z-000");
	ck_assert(!json_object_get_boolean(json_object_object_get(e, "baseline")));
	json_object_put(root);
	free(out);
	free(err);

	/* the table flags it too */
	ck_assert_int_eq(
	    harness_capture(dir, hc_cli_history, &out, &err, 3, "history", "--state-dir", state),
	    0);
	ck_assert_ptr_nonnull(strstr(out, "DRIFT: registration_x"));
	ck_assert_ptr_nonnull(strstr(out, "baseline"));
	ck_assert_ptr_nonnull(strstr(out, "*0.3300"));
	free(out);
	free(err);

	/* --since leaves out what came before, the baseline stays the first calibration */
	ck_assert_int_eq(harness_capture(dir, hc_cli_history, &out, &err, 6, "history",
					 "--state-dir", state, "--since", "2025-12-14", "--json"),
			 0);
	root = json_tokener_parse(out);
	ck_assert_ptr_nonnull(root);
	ck_assert_int_eq(json_object_array_length(json_object_object_get(root, "results")), 3);
	ck_assert_int_eq(json_object_array_length(json_object_object_get(entry(root, 0), "drift")),
			 1);
	json_object_put(root);
	free(out);
	free(err);
	ck_assert_int_eq(harness_capture(dir, hc_cli_history, &out, &err, 5, "history",
					 "--state-dir", state, "--since", "yesterday"),
			 HC_EXIT_USAGE);
	free(out);
	free(err);

	/* [verify] limit_um = 50 widens the limits: no drift then */
	snprintf(conf, sizeof(conf), "%s/h.conf", dir);
	{
		FILE *f = fopen(conf, "w");
		ck_assert_ptr_nonnull(f);
		fprintf(f, "%s[verify]\nlimit_um = 50\n", robot);
		fclose(f);
	}
	ck_assert_int_eq(harness_capture(dir, hc_cli_history, &out, &err, 6, "history", "--config",
					 conf, "--state-dir", state, "--json"),
			 0);
	root = json_tokener_parse(out);
	ck_assert_ptr_nonnull(root);
	ck_assert_double_eq_tol(json_object_get_double(json_object_object_get(root, "limit_m")),
				50e-6, 1e-15);
	ck_assert_int_eq(json_object_array_length(json_object_object_get(entry(root, 2), "drift")),
			 0);
	json_object_put(root);
	free(out);
	free(err);

	/* the plot: a PNG */
	snprintf(png, sizeof(png), "%s/history.png", dir);
	ck_assert_int_eq(harness_capture(dir, hc_cli_history, &out, &err, 5, "history",
					 "--state-dir", state, "--plot", png),
			 0);
	free(out);
	free(err);
	out = harness_slurp(png, NULL);
	ck_assert(!memcmp(out, "\x89PNG", 4));
	free(out);
	if (getenv("HEADCAL_KEEP")) {
		char cmd[256];
		snprintf(cmd, sizeof(cmd), "cp %s /tmp/headcal-history.png", png);
		ck_assert_int_eq(system(cmd), 0);
	}
}
END_TEST

/* headcal results and show say what each stored result is: a calibration, a check that passed
 * or failed against its reference, a replay of another result. */
START_TEST(results_and_show_name_the_kind)
{
	char state[128], *out, *err, *line;
	static const char *const want[] = {"calibration", "verify-pass", "verify-FAIL",
					   "calibration", "replay"};
	int i;

	write_store(state, sizeof(state));
	ck_assert_int_eq(
	    harness_capture(dir, hc_cli_results, &out, &err, 3, "results", "--state-dir", state),
	    0);
	ck_assert_msg(strstr(out, "KIND"), "%s", out);
	line = strchr(out, '\n');
	for (i = 0; i < 5; i++) {
		char *row, *end;
		size_t n, k = strlen(want[i]);
		ck_assert_ptr_nonnull(line);
		row = line + 1;
		end = strchr(row, '\n');
		ck_assert_ptr_nonnull(end);
		*end = '\0';
		n = strlen(row);
		ck_assert_msg(n > k && !strcmp(row + n - k, want[i]) && row[n - k - 1] == ' ',
			      "row %d: '%s', want kind %s", i, row, want[i]);
		line = end;
	}
	free(out);
	free(err);
	ck_assert_int_eq(harness_capture(dir, hc_cli_show, &out, &err, 4, "show", "--state-dir",
					 state, "latest"),
			 0);
	ck_assert_msg(strstr(out, ": replay of 20251212T004000Z-000"), "%s", out);
	free(out);
	free(err);
}
END_TEST

START_TEST(history_of_nothing)
{
	char state[128], *out, *err;

	snprintf(state, sizeof(state), "%s/empty", dir);
	ck_assert_int_eq(harness_capture(dir, hc_cli_history, &out, &err, 4, "history",
					 "--state-dir", state, "--json"),
			 0);
	ck_assert_ptr_nonnull(strstr(out, "\"results\""));
	free(out);
	free(err);
	ck_assert_int_eq(harness_capture(dir, hc_cli_history, &out, &err, 5, "history",
					 "--state-dir", state, "--plot", "/tmp/never.png"),
			 HC_EXIT_FAIL);
	ck_assert_ptr_nonnull(strstr(err, "no calibration"));
	free(out);
	free(err);
}
END_TEST

static Suite *history_suite(void)
{
	Suite *s = suite_create("history");
	TCase *tc = tcase_create("core");

	tcase_add_checked_fixture(tc, setup, teardown);
	tcase_set_timeout(tc, 30); /* the simulations take 2 s or so; a loaded machine more */
	tcase_add_test(tc, quantities_and_comparison);
	tcase_add_test(tc, sidak_k);
	tcase_add_test(tc, false_alarm_rate_of_an_unchanged_cell);
	tcase_add_test(tc, false_alarms_through_the_evaluation);
	tcase_add_test(tc, verify_section);
	tcase_add_test(tc, history_of_a_state_dir);
	tcase_add_test(tc, results_and_show_name_the_kind);
	tcase_add_test(tc, history_of_nothing);
	suite_add_tcase(s, tc);
	return s;
}

int main(void)
{
	return harness_run_suite(history_suite());
}
