/* headcal replay's core: the evaluation input rebuilt from a stored result's record (the
 * readings, the joints of every reading, the sensors' decoding as recorded) and a config by
 * the daemon's own builder (src/hc_eval_input.h), and solved by hc_eval_run, the daemon's own
 * solve. */
#include "hc_replay.h"
#include "hc_eval_input.h"
#include <headcal/hc_kin.h>
#include <headcal/hc_plan.h>

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <lcmtypes/headcal_result_t.h>

#define DEG (M_PI / 180.0)

static struct json_object *get(struct json_object *o, const char *key)
{
	struct json_object *v = NULL;
	return o && json_object_object_get_ex(o, key, &v) ? v : NULL;
}

static struct json_object *json_array_first(struct json_object *a)
{
	return a && json_object_is_type(a, json_type_array) && json_object_array_length(a) > 0
		   ? json_object_array_get_idx(a, 0)
		   : NULL;
}

static double num(struct json_object *v)
{
	return v && (json_object_is_type(v, json_type_double) ||
		     json_object_is_type(v, json_type_int))
		   ? json_object_get_double(v)
		   : NAN;
}

static const char *str(struct json_object *o, const char *key)
{
	struct json_object *v = get(o, key);
	return v && json_object_is_type(v, json_type_string) ? json_object_get_string(v) : "";
}

static void note(struct hc_replay *rp, const char *fmt, const char *what)
{
	size_t n = strlen(rp->note);

	if (n + 2 < sizeof(rp->note))
		snprintf(rp->note + n, sizeof(rp->note) - n, "%s", n ? "; " : "");
	n = strlen(rp->note);
	snprintf(rp->note + n, sizeof(rp->note) - n, fmt, what);
}

/* The joints of a reading ({"q1": .., "q2": ..} by joint name) into q[]. */
static int joints(struct json_object *o, const struct hc_robot *r, double *q)
{
	int j;

	memset(q, 0, sizeof(double) * HC_MAX_JOINTS);
	if (!o || !json_object_is_type(o, json_type_object))
		return -EINVAL;
	for (j = 0; j < r->n_joints; j++) {
		q[j] = num(get(o, r->joint[j].name));
		if (!isfinite(q[j]))
			return -EINVAL;
	}
	return 0;
}

/* The config's sensor for an axis: by the recorded name, else the one on that axis. */
static const struct hc_sensor_cfg *axis_sensor(const struct hc_config *cfg, const char *name, int a)
{
	int i = hc_sensor_cfg_find(&cfg->sensors, name);

	if (i >= 0)
		return &cfg->sensors.sensor[i];
	for (i = 0; i < cfg->sensors.n_sensors; i++)
		if ((int)cfg->sensors.sensor[i].axis == a)
			return &cfg->sensors.sensor[i];
	return NULL;
}

/* One reading as a coordinate along +a under cfg's sensor s: axis_m = direction * (raw *
 * scale + offset) with the device's raw value recovered from the recorded decoding (or given:
 * an LCM log's raw counts). Unchanged when the decoding is the recorded one. */
static double redecode(double u, double raw_given, const double rec[3],
		       const struct hc_sensor_cfg *s)
{
	double raw;

	if (!s)
		return u;
	if (isfinite(rec[0]) && isfinite(rec[1]) && isfinite(rec[2])) {
		if (rec[0] == s->fmt.scale && rec[1] == s->fmt.offset && rec[2] == s->direction)
			return u;
		raw = (rec[2] * u - rec[1]) / rec[0];
	} else if (isfinite(raw_given)) {
		raw = raw_given;
	} else {
		return u;
	}
	return s->direction * (raw * s->fmt.scale + s->fmt.offset);
}

/* A chain's record without its station and approach poses (an LCM log keeps neither, nor
 * does a result stored before they were): the config's plan gives them as headcald found them
 * (hc_plan_axis, hc_approach_pose), when its station is where the record's first reading has
 * the flange, within REPLAY_STATION_TOL_M along the axis and across it (the approach is 10 mm or
 * more: any other station is not the planned one). 1 with qs and qa set, and a note. */
#define REPLAY_STATION_TOL_M 0.5e-3

static int planned_poses(struct hc_replay *rp, const struct hc_config *cfg, int a,
			 const double *q_first, double *qs, double *qa)
{
	struct hc_axis_plan plan;
	struct hc_error e;
	char why[HC_PLAN_TEXT_MAX];
	double f[3];

	hc_error_clear(&e);
	if (hc_plan_axis(&cfg->robot, &cfg->planner, (enum hc_axis)a, &plan, &e) < 0 ||
	    !plan.reachable)
		return 0;
	hc_robot_flange(&cfg->robot, q_first, f);
	if (fabs(f[a] - plan.optimum.s) > REPLAY_STATION_TOL_M ||
	    fabs(f[1 - a]) > REPLAY_STATION_TOL_M)
		return 0;
	if (hc_approach_pose(&cfg->robot, &cfg->planner, (enum hc_axis)a, &plan.optimum,
			     cfg->cycle.approach_m, qa, why, sizeof(why)) < 0)
		return 0;
	memcpy(qs, plan.optimum.q, sizeof(plan.optimum.q));
	snprintf(why, sizeof(why),
		 "axis %s: the station and approach poses from the config's plan (the record has "
		 "none; its first reading is %.3f mm from the planned station)",
		 a ? "y" : "x", fabs(f[a] - plan.optimum.s) * 1e3);
	note(rp, "%s", why);
	return 1;
}

int hc_replay_run(struct json_object *result, const struct hc_config *cfg, struct hc_replay *rp,
		  struct hc_error *err)
{
	const struct hc_robot *r = &cfg->robot;
	struct json_object *axes = get(result, "axes");
	int from_log = !strcmp(str(result, "source"), "lcm-log");
	const char *mode = str(result, "mode");
	double qf[2][HC_MAX_JOINTS];
	const double *q_first[2] = {NULL, NULL};
	enum hc_eval_mode emode;
	size_t i, n;
	int hand, rc;

	memset(rp, 0, sizeof(*rp));
	if (from_log)
		note(rp, "%s",
		     "from an LCM log: readings decoded again from the raw counts (rounded to a "
		     "count), each pair's axis point from the first reading's joints");
	if (strcmp(str(result, "robot"), r->name))
		note(rp, "the result is of robot '%s', the config's is another",
		     str(result, "robot"));
	if (!strcmp(mode, "hold"))
		emode = HC_EVAL_HOLD;
	else if (!strcmp(mode, "reapproach"))
		emode = HC_EVAL_REAPPROACH;
	else
		return hc_error_set(err, -EINVAL, "the result has no mode (hold or reapproach)");
	if (!axes || !json_object_is_type(axes, json_type_array))
		return hc_error_set(err, -EINVAL, "the result keeps no readings (\"axes\")");
	n = json_object_array_length(axes);
	/* the first reading's joints of each axis: the frame the solve is made in */
	for (i = 0; i < n; i++) {
		struct json_object *ao = json_object_array_get_idx(axes, i);
		const char *an = str(ao, "axis");
		int a = !strcmp(an, "x") ? HC_AXIS_X : !strcmp(an, "y") ? HC_AXIS_Y : -1;
		struct json_object *p = json_array_first(get(ao, "readings"));
		/* what is missing is said below, axis by axis */
		if (a >= 0 && joints(from_log ? get(ao, "q_first") : get(p, "q1"), r, qf[a]) == 0)
			q_first[a] = qf[a];
	}
	rc = hc_eval_input_begin(&rp->in, r, emode, q_first, &hand, err);
	if (rc < 0)
		return rc;
	for (i = 0; i < n; i++) {
		struct json_object *ao = json_object_array_get_idx(axes, i);
		struct json_object *rd = get(ao, "readings");
		const char *an = str(ao, "axis");
		int a = !strcmp(an, "x") ? HC_AXIS_X : !strcmp(an, "y") ? HC_AXIS_Y : -1;
		struct hc_eval_axis_input *ax;
		const struct hc_sensor_cfg *s;
		double rec[3], q0[2][HC_MAX_JOINTS], qs[HC_MAX_JOINTS], qa[HC_MAX_JOINTS];
		size_t k, np;
		int have_app;

		if (a < 0 || !rd || !json_object_is_type(rd, json_type_array))
			return hc_error_set(err, -EINVAL, "axis %zu: no axis name or no readings",
					    i + 1);
		ax = &rp->in.axis[a];
		np = json_object_array_length(rd);
		if (np == 0 || np > HC_EVAL_MAX_PAIRS)
			return hc_error_set(err, -EINVAL, "axis %s: %zu reading pairs", an, np);
		s = axis_sensor(cfg, str(ao, "sensor"), a);
		rec[0] = num(get(ao, "sensor_scale"));
		rec[1] = num(get(ao, "sensor_offset_m"));
		rec[2] = num(get(ao, "sensor_direction"));
		if (!s)
			note(rp, "axis %s: the config has no sensor for it: readings as recorded",
			     an);
		else if (!isfinite(rec[0]) && !from_log)
			note(rp,
			     "axis %s: the result does not record its sensor's decoding: readings "
			     "as "
			     "recorded",
			     an);
		if (s) {
			rp->have_sensor[a] = 1;
			rp->sensor[a][0] = s->fmt.scale;
			rp->sensor[a][1] = s->fmt.offset;
			rp->sensor[a][2] = s->direction;
		}
		rp->scale_ratio[a] =
		    s && isfinite(rec[0]) && rec[0] != 0 ? s->fmt.scale / rec[0] : 1.0;
		for (k = 0; k < np; k++) {
			struct json_object *p = json_object_array_get_idx(rd, k);
			struct hc_eval_pair *pr = &ax->pair[k];
			int sd;
			for (sd = 0; sd < 2; sd++) {
				char key[16];
				double q[HC_MAX_JOINTS], u, raw;
				snprintf(key, sizeof(key), "u%d_m", sd + 1);
				u = num(get(p, key));
				snprintf(key, sizeof(key), "raw%d", sd + 1);
				raw = num(get(p, key));
				pr->u[sd] = redecode(u, from_log ? raw : NAN, rec, s);
				if (pr->u[sd] != u)
					rp->redecoded[a] = 1;
				if (from_log) {
					/* the message keeps the angles, not every reading's joints
					 */
					snprintf(key, sizeof(key), "theta%d_rad", sd + 1);
					pr->theta[sd] = num(get(p, key));
					snprintf(key, sizeof(key), "axis%d_m", sd + 1);
					pr->axis[sd] = num(get(p, key));
					continue;
				}
				snprintf(key, sizeof(key), "q%d", sd + 1);
				if (joints(get(p, key), r, q) < 0)
					return hc_error_set(err, -EINVAL,
							    "axis %s pair %zu: reading %d has no "
							    "joint angles for this robot's joints",
							    an, k + 1, sd + 1);
				if (k == 0)
					memcpy(q0[sd], q, sizeof(q0[sd]));
				hc_eval_input_reading(&rp->in, r, a, (int)k, sd, q, pr->u[sd]);
			}
		}
		if (from_log && !q_first[a])
			return hc_error_set(err, -EINVAL, "axis %s: no joint angles", an);
		if (from_log) {
			/* the message keeps the first reading's joints: the second's is the
			 * end link turned by what the angles say (up to a full turn: the same
			 * pose) */
			memcpy(q0[0], qf[a], sizeof(q0[0]));
			memcpy(q0[1], qf[a], sizeof(q0[1]));
			q0[1][r->n_joints - 1] +=
			    hand * (ax->pair[0].theta[1] - ax->pair[0].theta[0]);
		}
		ax->n_pairs = (int)np;
		rp->n_pairs[a] = (int)np;
		have_app = joints(get(ao, "q_station"), r, qs) == 0 &&
			   joints(get(ao, "q_approach"), r, qa) == 0;
		if (!have_app && r->kind != HC_KIN_SCARA && emode == HC_EVAL_REAPPROACH &&
		    !(have_app = planned_poses(rp, cfg, a, from_log ? qf[a] : q0[0], qs, qa)))
			note(rp,
			     "axis %s: the result does not record the station and approach poses: "
			     "every joint moves between the readings in the prediction",
			     an);
		hc_eval_input_station(&rp->in, r, a, q0[0], q0[1], have_app ? qs : NULL,
				      have_app ? qa : NULL, cfg->cycle.sensor_sigma);
	}
	for (i = 0; i < 2; i++)
		if (rp->scale_ratio[i] == 0)
			rp->scale_ratio[i] = 1.0;
	rc = hc_eval_run(&rp->in, &rp->res, err);
	if (rc < 0)
		return rc;
	hc_eval_result_unmirror(&rp->res, hand);
	return 0;
}

/* ---- the quantities: where each is stored, and its value in a hc_eval_result ---- */

enum src {
	Q_T,
	Q_T_SIGMA,
	Q_T_SCATTER,
	Q_COND,
	Q_RES_MAX,
	Q_RES_MEAN,
	Q_THETA,
	Q_AXIS_NOM,
	Q_HALF_DIFF,
	Q_OFFSET,
	Q_OFFSET_SIGMA,
	Q_OFFSET_SCATTER,
	Q_HALF_SUM,
	Q_HALF_SUM_SCATTER,
	Q_ZERO,
	Q_ZERO_SIGMA,
	Q_ZERO_SCATTER,
	Q_ZERO_MAXRES,
	Q_FIT_MAX,
	Q_FIT_MEAN,
	Q_TURN_MAX,
};

struct qdef {
	const char *key;
	enum src src;
	int i; /* tx/ty */
};

static const struct qdef top_q[] = {
    {"tx_m", Q_T, 0},
    {"ty_m", Q_T, 1},
    {"tx_sigma_m", Q_T_SIGMA, 0},
    {"ty_sigma_m", Q_T_SIGMA, 1},
    {"tx_scatter_m", Q_T_SCATTER, 0},
    {"ty_scatter_m", Q_T_SCATTER, 1},
    {"conditioning", Q_COND, 0},
};

static const struct qdef res_q[] = {
    {"residual_max_m", Q_RES_MAX, 0},
    {"residual_mean_m", Q_RES_MEAN, 0},
};

static const struct qdef axis_q[] = {
    {"end_angle_rad", Q_THETA, 0},
    {"axis_nominal_m", Q_AXIS_NOM, 0},
    {"half_difference_m", Q_HALF_DIFF, 0},
    {"offset_component_m", Q_OFFSET, 0},
    {"offset_component_sigma_m", Q_OFFSET_SIGMA, 0},
    {"offset_component_scatter_m", Q_OFFSET_SCATTER, 0},
    {"half_sum_m", Q_HALF_SUM, 0},
    {"half_sum_scatter_m", Q_HALF_SUM_SCATTER, 0},
    {"sensor_zero_m", Q_ZERO, 0},
    {"sensor_zero_sigma_m", Q_ZERO_SIGMA, 0},
    {"sensor_zero_scatter_m", Q_ZERO_SCATTER, 0},
    {"sensor_zero_max_residual_m", Q_ZERO_MAXRES, 0},
    {"fit_residual_max_m", Q_FIT_MAX, 0},
    {"fit_residual_mean_m", Q_FIT_MEAN, 0},
    {"turn_error_max_deg", Q_TURN_MAX, 0},
};

#define N(a) (sizeof(a) / sizeof((a)[0]))

static double value(const struct hc_replay *rp, const struct qdef *d, int a)
{
	const struct hc_eval_result *res = &rp->res;
	const struct hc_eval_axis_result *x = &res->axis[a < 0 ? 0 : a];
	double rmax = 0, rsum = 0;
	int n = 0, b;

	switch (d->src) {
	case Q_T:
		return res->t[d->i];
	case Q_T_SIGMA:
		return res->predicted.t[d->i];
	case Q_T_SCATTER:
		return d->i ? res->ty.std : res->tx.std;
	case Q_COND:
		return res->conditioning;
	case Q_RES_MAX:
	case Q_RES_MEAN:
		/* as the daemon states them: the largest, and the mean weighted by pairs */
		for (b = 0; b < 2; b++)
			if (res->axis[b].measured) {
				if (res->axis[b].fit_resid_max > rmax)
					rmax = res->axis[b].fit_resid_max;
				rsum += res->axis[b].fit_resid_mean * rp->n_pairs[b];
				n += rp->n_pairs[b];
			}
		return d->src == Q_RES_MAX ? rmax : n ? rsum / n : 0;
	case Q_THETA:
		return x->theta;
	case Q_AXIS_NOM:
		return x->axis_nominal;
	case Q_HALF_DIFF:
		return x->half_diff.mean;
	case Q_OFFSET:
		return x->offset.mean;
	case Q_OFFSET_SIGMA:
		return res->predicted.offset[a];
	case Q_OFFSET_SCATTER:
		return x->offset.std;
	case Q_HALF_SUM:
		return x->half_sum.mean;
	case Q_HALF_SUM_SCATTER:
		return x->half_sum.std;
	case Q_ZERO:
		return x->sensor_zero.mean;
	case Q_ZERO_SIGMA:
		return res->predicted.zero[a];
	case Q_ZERO_SCATTER:
		return x->sensor_zero.std;
	case Q_ZERO_MAXRES:
		return x->sensor_zero.max_resid;
	case Q_FIT_MAX:
		return x->fit_resid_max;
	case Q_FIT_MEAN:
		return x->fit_resid_mean;
	case Q_TURN_MAX:
		return x->turn_error_max / DEG;
	}
	return NAN;
}

static struct json_object *axis_obj(struct json_object *result, int a)
{
	struct json_object *axes = get(result, "axes");
	size_t i, n = axes && json_object_is_type(axes, json_type_array)
			  ? json_object_array_length(axes)
			  : 0;

	for (i = 0; i < n; i++) {
		struct json_object *ao = json_object_array_get_idx(axes, i);
		if (!strcmp(str(ao, "axis"), hc_axis_name(a)))
			return ao;
	}
	return NULL;
}

static int add_q(struct hc_replay_quantity *out, int n, int max, const char *name,
		 struct json_object *where, const char *key, double v)
{
	if (n >= max)
		return n;
	snprintf(out[n].name, sizeof(out[n].name), "%s", name);
	out[n].old_v = num(get(where, key));
	out[n].new_v = v;
	return n + 1;
}

int hc_replay_compare(struct json_object *result, const struct hc_replay *rp,
		      struct hc_replay_quantity *out, int max)
{
	struct json_object *off = get(result, "offset");
	char name[64];
	size_t k;
	int n = 0, a;

	for (k = 0; k < N(top_q); k++) {
		snprintf(name, sizeof(name), "offset.%s", top_q[k].key);
		n = add_q(out, n, max, name, off, top_q[k].key, value(rp, &top_q[k], -1));
	}
	for (k = 0; k < N(res_q); k++)
		n = add_q(out, n, max, res_q[k].key, result, res_q[k].key,
			  value(rp, &res_q[k], -1));
	for (a = 0; a < 2; a++) {
		struct json_object *ao = axis_obj(result, a);
		if (!rp->res.axis[a].measured)
			continue;
		for (k = 0; k < N(axis_q); k++) {
			snprintf(name, sizeof(name), "axes.%s.%s", hc_axis_name(a), axis_q[k].key);
			n = add_q(out, n, max, name, ao, axis_q[k].key, value(rp, &axis_q[k], a));
		}
	}
	return n;
}

static void set_num(struct json_object *o, const char *key, double v)
{
	if (!o)
		return;
	json_object_object_add(o, key, isfinite(v) ? json_object_new_double(v) : NULL);
}

struct json_object *hc_replay_document(struct json_object *result, const struct hc_replay *rp,
				       const char *replay_of, const char *config_path,
				       int64_t utime)
{
	struct json_object *doc = NULL, *off;
	size_t k;
	int a;

	if (json_object_deep_copy(result, &doc, NULL) < 0 || !doc)
		return NULL;
	json_object_object_del(doc, "id");
	json_object_object_add(doc, "utime", json_object_new_int64(utime));
	json_object_object_add(doc, "replay_of", json_object_new_string(replay_of));
	json_object_object_add(doc, "replay_config", json_object_new_string(config_path));
	off = get(doc, "offset");
	if (!off || !json_object_is_type(off, json_type_object)) {
		off = json_object_new_object();
		json_object_object_add(doc, "offset", off);
	}
	json_object_object_add(off, "solved", json_object_new_boolean(rp->res.t_solved));
	for (k = 0; k < N(top_q); k++)
		set_num(off, top_q[k].key, value(rp, &top_q[k], -1));
	for (k = 0; k < N(res_q); k++)
		set_num(doc, res_q[k].key, value(rp, &res_q[k], -1));
	for (a = 0; a < 2; a++) {
		struct json_object *ao = axis_obj(doc, a), *rd = get(ao, "readings");
		int p;
		if (!ao || !rp->res.axis[a].measured)
			continue;
		for (k = 0; k < N(axis_q); k++)
			set_num(ao, axis_q[k].key, value(rp, &axis_q[k], a));
		if (rp->have_sensor[a]) {
			/* the readings below are decoded this way now */
			set_num(ao, "sensor_scale", rp->sensor[a][0]);
			set_num(ao, "sensor_offset_m", rp->sensor[a][1]);
			json_object_object_add(ao, "sensor_direction",
					       json_object_new_int((int)rp->sensor[a][2]));
		}
		for (p = 0; rd && p < rp->n_pairs[a]; p++) {
			struct json_object *po = json_object_array_get_idx(rd, (size_t)p);
			int s;
			for (s = 0; s < 2; s++) {
				char key[16];
				snprintf(key, sizeof(key), "u%d_m", s + 1);
				set_num(po, key, rp->in.axis[a].pair[p].u[s]);
				snprintf(key, sizeof(key), "theta%d_rad", s + 1);
				set_num(po, key, rp->in.axis[a].pair[p].theta[s]);
				snprintf(key, sizeof(key), "axis%d_m", s + 1);
				set_num(po, key, rp->in.axis[a].pair[p].axis[s]);
			}
		}
	}
	return doc;
}

static struct json_object *jq(const struct hc_robot *r, const double *q, int n)
{
	struct json_object *o = json_object_new_object();
	int j;

	for (j = 0; j < r->n_joints && j < n; j++)
		json_object_object_add(o, r->joint[j].name, json_object_new_double(q[j]));
	return o;
}

struct json_object *hc_replay_from_lcm(const headcal_result_t *msg, const struct hc_config *cfg)
{
	const struct hc_robot *r = &cfg->robot;
	struct json_object *o = json_object_new_object(), *off = json_object_new_object();
	struct json_object *axes = json_object_new_array();
	int a, k;

	json_object_object_add(o, "id", json_object_new_string(msg->id ? msg->id : ""));
	json_object_object_add(o, "utime", json_object_new_int64(msg->utime));
	json_object_object_add(o, "robot", json_object_new_string(msg->robot ? msg->robot : ""));
	json_object_object_add(o, "source", json_object_new_string("lcm-log"));
	json_object_object_add(o, "mode",
			       json_object_new_string(msg->mode == HEADCAL_RESULT_T_MODE_REAPPROACH
							  ? "reapproach"
							  : "hold"));
	set_num(off, "tx_m", msg->tx);
	set_num(off, "ty_m", msg->ty);
	set_num(off, "tx_sigma_m", msg->tx_sigma);
	set_num(off, "ty_sigma_m", msg->ty_sigma);
	set_num(off, "tx_scatter_m", msg->tx_scatter);
	set_num(off, "ty_scatter_m", msg->ty_scatter);
	json_object_object_add(o, "offset", off);
	set_num(o, "residual_max_m", msg->residual_max);
	for (a = 0; a < msg->num_axes; a++) {
		const headcal_result_axis_t *y = &msg->axes[a];
		struct json_object *ao = json_object_new_object(), *rd = json_object_new_array();
		double q[HC_MAX_JOINTS] = {0}, flange[3];
		int ax = y->axis == 1 ? HC_AXIS_Y : HC_AXIS_X;

		for (k = 0; k < y->num_joints && k < HC_MAX_JOINTS; k++)
			q[k] = y->q[k];
		hc_robot_flange(r, q, flange);
		json_object_object_add(ao, "axis", json_object_new_string(hc_axis_name(ax)));
		json_object_object_add(ao, "sensor",
				       json_object_new_string(y->sensor_id ? y->sensor_id : ""));
		json_object_object_add(ao, "q_first", jq(r, q, y->num_joints));
		set_num(ao, "half_sum_m", y->registration);
		set_num(ao, "half_sum_scatter_m", y->registration_scatter);
		set_num(ao, "sensor_zero_sigma_m", y->registration_sigma);
		set_num(ao, "half_difference_m", y->half_difference);
		set_num(ao, "offset_component_sigma_m", y->half_difference_sigma);
		for (k = 0; k < y->num_repeats; k++) {
			struct json_object *p = json_object_new_object();
			json_object_object_add(p, "pair", json_object_new_int(k + 1));
			set_num(p, "u1_m", y->s1[k]);
			set_num(p, "u2_m", y->s2[k]);
			json_object_object_add(p, "raw1", json_object_new_int64(y->raw1[k]));
			json_object_object_add(p, "raw2", json_object_new_int64(y->raw2[k]));
			set_num(p, "theta1_rad", y->theta1[k]);
			set_num(p, "theta2_rad", y->theta2[k]);
			/* the message keeps the first reading's joints only: its axis point */
			set_num(p, "axis1_m", flange[ax]);
			set_num(p, "axis2_m", flange[ax]);
			json_object_array_add(rd, p);
		}
		json_object_object_add(ao, "readings", rd);
		json_object_array_add(axes, ao);
	}
	json_object_object_add(o, "axes", axes);
	return o;
}
