/* headcal replay's core (src/hc_replay.h) on a record made from the measurement model with a
 * known head offset and registration (hc_eval.h): the offset and the sensor zeros recovered,
 * a changed sensor decoding applied from the recorded one, the replayed document, and an
 * lcm-logger log of the result message replayed through `headcal replay`. */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <lcm/eventlog.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <headcal/hc_config.h>
#include <headcal/hc_kin.h>
#include "hc_cli.h"
#include "hc_eval_input.h"
#include "hc_replay.h"
#include <lcmtypes/headcal_result_t.h>

#define DEG (M_PI / 180.0)

static const double T[2] = {0.004019, 0.002470}, Z[2] = {0.4995424, 0.4995441};
static struct hc_config cfg;
static char conf[4096];

static void load(void)
{
	struct hc_error err;
	const char *src = getenv("HEADCAL_SOURCE_DIR");

	snprintf(conf, sizeof(conf), "%s/examples/cell.conf", src ? src : "..");
	hc_error_clear(&err);
	ck_assert_msg(hc_config_load(conf, &cfg, &err) == 0, "%s", err.msg);
}

static struct json_object *jq(const double *q)
{
	struct json_object *o = json_object_new_object();
	int j;

	for (j = 0; j < cfg.robot.n_joints; j++)
		json_object_object_add(o, cfg.robot.joint[j].name, json_object_new_double(q[j]));
	return o;
}

/* Reading s of a pair: its value and its joints. */
static void add_reading(struct json_object *p, int s, double u, const double *q)
{
	char key[16];

	snprintf(key, sizeof(key), "u%d_m", s + 1);
	json_object_object_add(p, key, json_object_new_double(u));
	snprintf(key, sizeof(key), "q%d", s + 1);
	json_object_object_add(p, key, jq(q));
}

/* Readings from the model u = A + (R(theta) t)_a - z_a, two pairs per axis, each turn a little
 * off pi and the arm a little off between the two readings. */
static struct json_object *record(double q_out[2][2][2][HC_MAX_JOINTS])
{
	static const double q23[2][2] = {{-2.0, 5.0}, {88.0, 5.0}};
	struct json_object *o = json_object_new_object(), *axes = json_object_new_array();
	int a, k, s;

	json_object_object_add(o, "id", json_object_new_string("20261217T101010Z-000"));
	json_object_object_add(o, "robot", json_object_new_string("cell1"));
	json_object_object_add(o, "mode", json_object_new_string("hold"));
	for (a = 0; a < 2; a++) {
		struct json_object *ao = json_object_new_object(), *rd = json_object_new_array();
		json_object_object_add(ao, "axis", json_object_new_string(a ? "y" : "x"));
		json_object_object_add(ao, "sensor",
				       json_object_new_string(a ? "gauge_y" : "gauge_x"));
		json_object_object_add(ao, "sensor_scale", json_object_new_double(1e-7));
		json_object_object_add(ao, "sensor_offset_m", json_object_new_double(-0.006));
		json_object_object_add(ao, "sensor_direction", json_object_new_int(1));
		for (k = 0; k < 2; k++) {
			struct json_object *p = json_object_new_object();
			for (s = 0; s < 2; s++) {
				double *q = q_out[a][k][s], f[3], th, u;
				memset(q, 0, sizeof(double) * HC_MAX_JOINTS);
				q[1] = q23[a][0] * DEG + (s ? 3e-8 : 0) + k * 1e-8;
				q[2] = q23[a][1] * DEG - (s ? 2e-8 : 0);
				q[3] = -(q23[a][0] + q23[a][1]) * DEG + (s ? M_PI + 0.002 : 0);
				hc_robot_flange(&cfg.robot, q, f);
				th = hc_eval_end_angle(&cfg.robot, q);
				u = f[a] +
				    (a ? T[0] * sin(th) + T[1] * cos(th)
				       : T[0] * cos(th) - T[1] * sin(th)) -
				    Z[a];
				add_reading(p, s, u, q);
			}
			json_object_array_add(rd, p);
		}
		json_object_object_add(ao, "readings", rd);
		json_object_array_add(axes, ao);
	}
	json_object_object_add(o, "axes", axes);
	return o;
}

START_TEST(recovers_the_model)
{
	static struct hc_replay rp;
	static double q[2][2][2][HC_MAX_JOINTS];
	struct hc_replay_quantity qs[HC_REPLAY_MAX_QUANTITIES];
	struct json_object *o, *doc;
	struct hc_error err;
	int n;

	load();
	o = record(q);
	hc_error_clear(&err);
	ck_assert_msg(hc_replay_run(o, &cfg, &rp, &err) == 0, "%s", err.msg);
	ck_assert_double_eq_tol(rp.res.t[0], T[0], 1e-12);
	ck_assert_double_eq_tol(rp.res.t[1], T[1], 1e-12);
	ck_assert_double_eq_tol(rp.res.axis[0].sensor_zero.mean, Z[0], 1e-12);
	ck_assert_double_eq_tol(rp.res.axis[1].sensor_zero.mean, Z[1], 1e-12);
	ck_assert(!rp.redecoded[0] && !rp.redecoded[1]);
	ck_assert_str_eq(rp.note, "");
	n = hc_replay_compare(o, &rp, qs, HC_REPLAY_MAX_QUANTITIES);
	ck_assert_int_ge(n, 30);
	ck_assert_str_eq(qs[0].name, "offset.tx_m");
	ck_assert(isnan(qs[0].old_v)); /* the record keeps no tx: old values are absent */

	/* the replayed document: the values and the marks, no id */
	doc = hc_replay_document(o, &rp, "20261217T101010Z-000", conf, 42);
	ck_assert_ptr_nonnull(doc);
	ck_assert(!json_object_object_get_ex(doc, "id", NULL));
	ck_assert_str_eq(json_object_get_string(json_object_object_get(doc, "replay_of")),
			 "20261217T101010Z-000");
	ck_assert_double_eq(json_object_get_double(json_object_object_get(
				json_object_object_get(doc, "offset"), "tx_m")),
			    rp.res.t[0]);
	/* replaying the document gives the document */
	{
		static struct hc_replay rp2;
		ck_assert(hc_replay_run(doc, &cfg, &rp2, &err) == 0);
		n = hc_replay_compare(doc, &rp2, qs, HC_REPLAY_MAX_QUANTITIES);
		while (n-- > 0)
			ck_assert_msg(isnan(qs[n].old_v) ? isnan(qs[n].new_v)
							 : fabs(qs[n].new_v - qs[n].old_v) <= 1e-12,
				      "%s: %g vs %g", qs[n].name, qs[n].old_v, qs[n].new_v);
	}
	json_object_put(doc);

	/* recorded with another decoding (scale 1.25e-7, direction -1): decoded again */
	{
		struct json_object *ax =
		    json_object_array_get_idx(json_object_object_get(o, "axes"), 0);
		static struct hc_replay rp3;
		json_object_object_add(ax, "sensor_scale", json_object_new_double(1.25e-7));
		json_object_object_add(ax, "sensor_direction", json_object_new_int(-1));
		ck_assert(hc_replay_run(o, &cfg, &rp3, &err) == 0);
		ck_assert(rp3.redecoded[0] && !rp3.redecoded[1]);
		ck_assert_double_eq_tol(rp3.scale_ratio[0], 0.8, 1e-15);
		/* u' = d'((d u - off) / s * s' + off): the x half-difference is -0.8 times */
		ck_assert_double_eq_tol(rp3.res.axis[0].half_diff.mean,
					-0.8 * rp.res.axis[0].half_diff.mean, 1e-15);
	}
	json_object_put(o);
}
END_TEST

/* A six-joint arm whose flange faces down (examples/arm6-cell.conf, its optimum stations): the
 * readings from the true head point (the chain's forward kinematics with the configured tool,
 * z offset included), reapproach mode. The replay solves in the mirrored frame and turns it
 * back: tx, ty are the tool's, not (tx, -ty); the wrist roll, which the recorded approach pose
 * leaves where the station has it, is held (held_mask), and without the approach pose every
 * joint moves and the note says so. */
static struct json_object *chain_record(const struct hc_config *c, int with_approach)
{
	static const double qd[2][6] = {{85.0, -18.972, 135.562, 0.0, 63.410, -95.0},
					{-5.0, -18.972, 135.562, 0.0, 63.410, -185.0}};
	struct json_object *o = json_object_new_object(), *axes = json_object_new_array();
	const struct hc_robot *r = &c->robot;
	int a, k, s, j;

	json_object_object_add(o, "robot", json_object_new_string(r->name));
	json_object_object_add(o, "mode", json_object_new_string("reapproach"));
	for (a = 0; a < 2; a++) {
		struct json_object *ao = json_object_new_object(), *rd = json_object_new_array();
		double qs[HC_MAX_JOINTS] = {0}, qa[HC_MAX_JOINTS];
		for (j = 0; j < 6; j++)
			qs[j] = qd[a][j] * DEG;
		memcpy(qa, qs, sizeof(qa));
		qa[0] += 0.01, qa[1] -= 0.02, qa[2] += 0.03, qa[4] -= 0.01; /* not the roll */
		json_object_object_add(ao, "axis", json_object_new_string(a ? "y" : "x"));
		json_object_object_add(ao, "sensor",
				       json_object_new_string(a ? "gauge_y" : "gauge_x"));
		json_object_object_add(ao, "q_station", jq(qs));
		if (with_approach)
			json_object_object_add(ao, "q_approach", jq(qa));
		for (k = 0; k < 2; k++) {
			struct json_object *p = json_object_new_object();
			for (s = 0; s < 2; s++) {
				double q[HC_MAX_JOINTS], T4[16], h[3];
				memcpy(q, qs, sizeof(q));
				q[1] += k * 2e-8 - s * 1e-8;
				q[5] += s ? M_PI + 0.002 : 0;
				hc_dh_fk(r, q, T4);
				for (j = 0; j < 3; j++)
					h[j] = T4[12 + j] + T4[j] * r->tool[0] +
					       T4[4 + j] * r->tool[1] + T4[8 + j] * r->tool[2];
				add_reading(p, s, h[a] - Z[a], q);
			}
			json_object_array_add(rd, p);
		}
		json_object_object_add(ao, "readings", rd);
		json_object_array_add(axes, ao);
	}
	json_object_object_add(o, "axes", axes);
	return o;
}

START_TEST(chain_flange_down)
{
	static struct hc_replay rp;
	struct json_object *o;
	struct hc_error err;
	const char *src = getenv("HEADCAL_SOURCE_DIR");
	int a, w;

	snprintf(conf, sizeof(conf), "%s/examples/arm6-cell.conf", src ? src : "..");
	hc_error_clear(&err);
	ck_assert_msg(hc_config_load(conf, &cfg, &err) == 0, "%s", err.msg);
	ck_assert_int_eq(cfg.robot.n_joints, 6);
	/* w 1: the record has the approach pose; 0: it has not, and the config's plan gives it;
	 * -1: neither, the config's station having moved (a wider margin) */
	for (w = 1; w >= -1; w--) {
		if (w < 0)
			cfg.planner.singularity_margin = 10 * DEG;
		o = chain_record(&cfg, w > 0);
		ck_assert_msg(hc_replay_run(o, &cfg, &rp, &err) == 0, "%s", err.msg);
		/* the end-link frame's (tx, ty), not the mirrored (tx, -ty) */
		ck_assert_msg(fabs(rp.res.t[0] - cfg.robot.tool[0]) < 1e-9, "tx %.12g",
			      rp.res.t[0]);
		ck_assert_msg(fabs(rp.res.t[1] - cfg.robot.tool[1]) < 1e-9, "ty %.12g",
			      rp.res.t[1]);
		for (a = 0; a < 2; a++) {
			ck_assert_uint_eq(rp.in.axis[a].station.held_mask, w >= 0 ? 1u << 3 : 0u);
			ck_assert(isfinite(rp.res.predicted.t[a]));
		}
		if (w > 0)
			ck_assert_msg(strstr(rp.note, "approach") == NULL, "%s", rp.note);
		else if (w == 0)
			ck_assert_msg(strstr(rp.note,
					     "axis x: the station and approach poses from the "
					     "config's plan") &&
					  strstr(rp.note, "axis y: the station and approach poses"),
				      "%s", rp.note);
		else
			ck_assert_msg(strstr(rp.note, "does not record the station and approach "
						      "poses") &&
					  !strstr(rp.note, "config's plan"),
				      "%s", rp.note);
		json_object_put(o);
	}
}
END_TEST

START_TEST(refuses_what_is_missing)
{
	static struct hc_replay rp;
	static double q[2][2][2][HC_MAX_JOINTS];
	struct json_object *o;
	struct hc_error err;

	load();
	o = json_object_new_object();
	hc_error_clear(&err);
	ck_assert_int_eq(hc_replay_run(o, &cfg, &rp, &err), -EINVAL);
	json_object_put(o);
	o = record(q);
	json_object_object_del(
	    json_object_array_get_idx(
		json_object_object_get(
		    json_object_array_get_idx(json_object_object_get(o, "axes"), 1), "readings"),
		0),
	    "q2");
	hc_error_clear(&err);
	ck_assert_int_eq(hc_replay_run(o, &cfg, &rp, &err), -EINVAL);
	ck_assert_ptr_nonnull(strstr(err.msg, "axis y pair 1"));
	json_object_put(o);
}
END_TEST

START_TEST(lcm_log)
{
	static double q[2][2][2][HC_MAX_JOINTS];
	static struct hc_replay rp;
	struct json_object *o, *from;
	headcal_result_axis_t axes[2];
	headcal_result_t msg;
	double s1[2][2], s2[2][2], th1[2][2], th2[2][2];
	int64_t r1[2][2], r2[2][2];
	char *names[4] = {"q1", "q2", "q3", "q4"};
	char path[] = "/tmp/test-replay-XXXXXX";
	lcm_eventlog_t *log;
	lcm_eventlog_event_t ev;
	struct hc_error err;
	int a, k, len, fd, rc;
	void *buf;

	load();
	o = record(q);
	memset(&msg, 0, sizeof(msg));
	msg.robot = "cell1";
	msg.id = "20261217T101010Z-000";
	msg.mode = HEADCAL_RESULT_T_MODE_HOLD;
	msg.message = "";
	msg.frame_note = "";
	msg.requested_by = "";
	msg.kind = "calibration";
	msg.reference_id = "";
	msg.num_axes = 2;
	msg.axes = axes;
	for (a = 0; a < 2; a++) {
		struct json_object *rd = json_object_object_get(
		    json_object_array_get_idx(json_object_object_get(o, "axes"), (size_t)a),
		    "readings");
		memset(&axes[a], 0, sizeof(axes[a]));
		axes[a].axis = (int8_t)a;
		axes[a].sensor_id = a ? "gauge_y" : "gauge_x";
		axes[a].num_joints = 4;
		axes[a].joint_name = names;
		axes[a].q = q[a][0][0];
		axes[a].num_repeats = 2;
		for (k = 0; k < 2; k++) {
			struct json_object *p = json_object_array_get_idx(rd, (size_t)k);
			s1[a][k] = json_object_get_double(json_object_object_get(p, "u1_m"));
			s2[a][k] = json_object_get_double(json_object_object_get(p, "u2_m"));
			r1[a][k] = llround((s1[a][k] + 0.006) / 1e-7);
			r2[a][k] = llround((s2[a][k] + 0.006) / 1e-7);
			th1[a][k] = hc_eval_end_angle(&cfg.robot, q[a][k][0]);
			th2[a][k] = hc_eval_end_angle(&cfg.robot, q[a][k][1]);
		}
		axes[a].s1 = s1[a], axes[a].s2 = s2[a], axes[a].raw1 = r1[a], axes[a].raw2 = r2[a];
		axes[a].theta1 = th1[a], axes[a].theta2 = th2[a];
	}
	len = headcal_result_t_encoded_size(&msg);
	buf = malloc((size_t)len);
	ck_assert_int_eq(headcal_result_t_encode(buf, 0, len, &msg), len);
	fd = mkstemp(path);
	ck_assert_int_ge(fd, 0);
	close(fd);
	log = lcm_eventlog_create(path, "w");
	ck_assert_ptr_nonnull(log);
	memset(&ev, 0, sizeof(ev));
	ev.channel = "HEADCAL_CELL1_RESULT";
	ev.channellen = (int32_t)strlen(ev.channel);
	ev.data = buf;
	ev.datalen = len;
	ck_assert_int_eq(lcm_eventlog_write_event(log, &ev), 0);
	ev.channel = "HEADCAL_CELL1_STATUS"; /* other messages are passed over */
	ev.channellen = (int32_t)strlen(ev.channel);
	ck_assert_int_eq(lcm_eventlog_write_event(log, &ev), 0);
	lcm_eventlog_destroy(log);

	/* the message's record: the raw counts round to 0.1 um, the arm moved 1e-8 rad */
	from = hc_replay_from_lcm(&msg, &cfg);
	hc_error_clear(&err);
	ck_assert_msg(hc_replay_run(from, &cfg, &rp, &err) == 0, "%s", err.msg);
	ck_assert_double_eq_tol(rp.res.t[0], T[0], 1e-7);
	ck_assert_double_eq_tol(rp.res.t[1], T[1], 1e-7);
	ck_assert(rp.redecoded[0] || rp.redecoded[1]);
	ck_assert_ptr_nonnull(strstr(rp.note, "LCM log"));
	json_object_put(from);

	/* and through the command */
	{
		char *argv[] = {"replay", "--config", conf, "--json", path, NULL};
		rc = hc_cli_replay(5, argv);
		ck_assert_int_eq(rc, 0);
	}
	{
		char *argv[] = {"replay", "--config", conf, "/nonexistent/x.lcm", NULL};
		rc = hc_cli_replay(4, argv);
		ck_assert_int_eq(rc, HC_EXIT_FAIL);
	}
	unlink(path);
	free(buf);
	json_object_put(o);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("replay");
	TCase *tc = tcase_create("replay");

	tcase_add_test(tc, recovers_the_model);
	tcase_add_test(tc, refuses_what_is_missing);
	tcase_add_test(tc, lcm_log);
	tcase_add_test(tc, chain_flange_down);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
