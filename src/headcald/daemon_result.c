/* headcald: planning the stations, and turning the cycle's record into the result (the
 * evaluation, the JSON document that is stored, the LCM messages). */
#include "daemon_private.h"
#include "hc_eval_input.h"
#include <headcal/hc_kin.h>

#include <errno.h>
#include <math.h>
#include <string.h>
#include <time.h>

#define DEG (M_PI / 180.0)

/* the solve's input builder's definitions (src/hc_eval_input.h), for the daemon's callers */
double hcd_end_angle(const struct hc_robot *r, const double *q)
{
	return hc_eval_end_angle(r, q);
}

int hcd_end_handedness(const struct hc_robot *r, const double *q)
{
	return hc_eval_end_handedness(r, q);
}

/* The pose after the turn: the end joint half a turn on, within its limits. */
static int turned(const struct hc_robot *r, const double *q, double *out)
{
	const struct hc_joint *j = &r->joint[r->n_joints - 1];
	double qe = q[r->n_joints - 1];

	memcpy(out, q, sizeof(double) * HC_MAX_JOINTS);
	if (j->type != HC_JOINT_REVOLUTE)
		return -EINVAL;
	if (hc_joint_admissible(j, qe + M_PI, 1e-9))
		out[r->n_joints - 1] = hc_joint_wrap(j, qe + M_PI);
	else if (hc_joint_admissible(j, qe - M_PI, 1e-9))
		out[r->n_joints - 1] = hc_joint_wrap(j, qe - M_PI);
	else
		return -EDOM;
	/* keep the turn a half turn in joint space, not a wrap the other way round */
	if (fabs(fabs(out[r->n_joints - 1] - qe) - M_PI) > 1e-6)
		return -EDOM;
	return 0;
}

void hcd_plan(struct hcd *d, unsigned axes, struct hc_cycle_event *ev)
{
	const struct hc_robot *r = &d->cfg.robot;
	int a;

	memset(ev, 0, sizeof(*ev));
	ev->type = HC_EV_PLANNED;
	ev->u.planned.ok = 1;
	for (a = 0; a < 2; a++) {
		struct hc_cycle_axis_plan *cp = &ev->u.planned.axis[a];
		struct hc_axis_plan *p = &d->plan[a];
		struct hc_error err;
		char why[128] = "";
		int rc;

		d->have_plan[a] = 0;
		if (!(axes & HC_AXIS_MASK(a)))
			continue;
		hc_error_clear(&err);
		rc = hc_plan_axis(r, &d->cfg.planner, (enum hc_axis)a, p, &err);
		if (rc < 0) {
			ev->u.planned.ok = 0;
			snprintf(ev->msg, sizeof(ev->msg), "axis %s: %s", hc_axis_name(a), err.msg);
			return;
		}
		d->have_plan[a] = 1;
		cp->reachable = p->reachable;
		if (!p->reachable) {
			snprintf(cp->reason, sizeof(cp->reason), "%s", p->reason);
			continue;
		}
		cp->station_s = p->optimum.s;
		cp->predicted_error = p->optimum.error;
		memcpy(cp->q_station[0], p->optimum.q, sizeof(cp->q_station[0]));
		if (turned(r, p->optimum.q, cp->q_station[1]) < 0) {
			cp->reachable = 0;
			snprintf(cp->reason, sizeof(cp->reason),
				 "the end link cannot turn 180 deg from %.2f deg within its limits",
				 p->optimum.q[r->n_joints - 1] / DEG);
			continue;
		}
		memcpy(cp->q_approach, p->optimum.q, sizeof(cp->q_approach));
		if (hc_approach_pose(r, &d->cfg.planner, (enum hc_axis)a, &p->optimum,
				     d->cfg.cycle.approach_m, cp->q_approach, why,
				     sizeof(why)) < 0) {
			cp->reachable = 0;
			snprintf(cp->reason, sizeof(cp->reason), "%s", why);
			continue;
		}
		/* the station's sensitivities, for the cycle's accuracy stop: as hcd_compute's
		 * prediction builds them (a chain: the turn's Jacobians and held_mask) */
		hc_eval_station_build(&cp->station, r, a, cp->q_station[0], cp->q_station[1],
				      cp->q_station[0], cp->q_approach, d->cfg.cycle.sensor_sigma);
	}
}

void hcd_publish_plan(struct hcd *d, int64_t request_id)
{
	const struct hc_robot *r = &d->cfg.robot;
	headcal_plan_axis_t axes[2];
	char *names[HC_MAX_JOINTS];
	double q[2][HC_MAX_JOINTS];
	headcal_plan_t msg;
	int a, j, n = 0;

	for (j = 0; j < r->n_joints; j++)
		names[j] = (char *)r->joint[j].name;
	memset(&msg, 0, sizeof(msg));
	msg.utime = hc_clock_utime();
	msg.robot = (char *)r->name;
	msg.request_id = request_id;
	msg.metric = (int8_t)d->cfg.planner.metric;
	for (a = 0; a < 2; a++) {
		const struct hc_axis_plan *p = &d->plan[a];
		headcal_plan_axis_t *x = &axes[n];
		if (!d->have_plan[a])
			continue;
		memset(x, 0, sizeof(*x));
		x->axis = (int8_t)a;
		x->reachable = p->reachable;
		x->note = (char *)(p->reachable ? p->optimum.decided_by : p->reason);
		x->station = p->optimum.s;
		x->elbow = (int8_t)p->optimum.elbow;
		x->num_joints = r->n_joints;
		x->joint_name = names;
		for (j = 0; j < r->n_joints; j++)
			q[n][j] = p->optimum.q[j];
		x->q = q[n];
		x->error = p->optimum.error;
		x->worst_station = p->worst.s;
		x->worst_error = p->worst.error;
		n++;
	}
	msg.num_axes = n;
	msg.axes = axes;
	if (hc_lcmpub_publish(d->pub, d->ch_plan, &hc_lcmpub_plan, &msg) < 0)
		hc_log_limited(&d->rl_pub, HC_LOG_WARNING, "plan not published: LCM ring full");
}

static struct json_object *jd(double v)
{
	return isfinite(v) ? json_object_new_double(v) : NULL; /* null for NaN */
}

static struct json_object *jq(const struct hc_robot *r, const double *q)
{
	struct json_object *o = json_object_new_object();
	int j;

	for (j = 0; j < r->n_joints; j++)
		json_object_object_add(o, r->joint[j].name, json_object_new_double(q[j]));
	return o;
}

static const char *sensor_name(const struct hcd *d, int a)
{
	int s = d->sensor_of_axis[a];
	return s >= 0 ? d->cfg.sensors.sensor[s].name : "";
}

/* The device's raw value behind a reading along the axis (the mean of its samples), by
 * inverting the sensor's decoding: axis_m = direction * (raw * scale + offset). */
static int64_t sensor_raw(const struct hcd *d, int a, double axis_m)
{
	int s = d->sensor_of_axis[a];
	const struct hc_sensor_cfg *c;

	if (s < 0)
		return 0;
	c = &d->cfg.sensors.sensor[s];
	if (c->fmt.scale == 0 || !isfinite(axis_m))
		return 0;
	return llround((c->direction * axis_m - c->fmt.offset) / c->fmt.scale);
}

/* ---- the encoders a result was measured with (1000h, 1018h: src/hc_canopen.h) ---- */

void hcd_log_encoders(const struct hcd *d)
{
	int i;

	for (i = 0; d->co && i < hc_canopen_joint_count(d->co); i++) {
		struct hc_co_identity id;
		hc_canopen_identity(d->co, i, &id);
		if (id.read)
			hc_log(HC_LOG_INFO,
			       "encoder %s: %s, vendor 0x%08X, product 0x%08X, revision 0x%08X, "
			       "serial 0x%08X",
			       hc_canopen_joint_name(d->co, i),
			       hc_co_device_type_name(id.device_type), id.vendor_id,
			       id.product_code, id.revision, id.serial);
	}
}

static struct json_object *jhex(uint32_t v)
{
	char buf[12];

	snprintf(buf, sizeof(buf), "0x%08X", v);
	return json_object_new_string(buf);
}

static struct json_object *encoders_json(const struct hcd *d)
{
	struct json_object *a = json_object_new_array();
	int i;

	for (i = 0; d->co && i < hc_canopen_joint_count(d->co); i++) {
		struct hc_co_identity id;
		struct json_object *e;
		hc_canopen_identity(d->co, i, &id);
		if (!id.read)
			continue;
		e = json_object_new_object();
		json_object_object_add(e, "joint",
				       json_object_new_string(hc_canopen_joint_name(d->co, i)));
		json_object_object_add(e, "node_id",
				       json_object_new_int(d->cfg.can.enc[i].node_id));
		json_object_object_add(e, "device_type", jhex(id.device_type));
		json_object_object_add(e, "vendor_id", jhex(id.vendor_id));
		json_object_object_add(e, "product_code", jhex(id.product_code));
		json_object_object_add(e, "revision", jhex(id.revision));
		json_object_object_add(e, "serial", jhex(id.serial));
		json_object_array_add(a, e);
	}
	return a;
}

int hcd_compute(struct hcd *d, struct hc_error *err)
{
	const struct hc_robot *r = &d->cfg.robot;
	const struct hc_cycle_record *rec = hc_cycle_record(d->cycle);
	static struct hc_eval_input in; /* 10 kB: one, reused (event-loop thread only) */
	struct hc_eval_result *res = &d->eval;
	struct json_object *o, *axes, *off;
	const double *q_first[2];
	int a, k, s, rc, hand;

	for (a = 0; a < 2; a++)
		q_first[a] = rec->n_pairs[a] > 0 ? rec->reading[a][0][0].q : NULL;
	rc = hc_eval_input_begin(&in, r, rec->mode, q_first, &hand, err);
	if (rc < 0)
		return rc;
	for (a = 0; a < 2; a++) {
		struct hc_eval_axis_input *ax = &in.axis[a];

		ax->n_pairs = rec->n_pairs[a];
		for (k = 0; k < ax->n_pairs; k++)
			for (s = 0; s < 2; s++)
				hc_eval_input_reading(&in, r, a, k, s, rec->reading[a][k][s].q,
						      rec->reading[a][k][s].value);
		if (ax->n_pairs > 0)
			hc_eval_input_station(&in, r, a, rec->reading[a][0][0].q,
					      rec->reading[a][0][1].q, rec->plan[a].q_station[0],
					      rec->plan[a].q_approach, d->cfg.cycle.sensor_sigma);
	}
	hc_error_clear(err);
	rc = hc_eval_run(&in, res, err);
	if (rc < 0)
		return rc;
	hc_eval_result_unmirror(res, hand);

	json_object_put(d->result);
	d->result = o = json_object_new_object();
	json_object_object_add(o, "utime", json_object_new_int64(hc_clock_utime()));
	json_object_object_add(o, "robot", json_object_new_string(r->name));
	json_object_object_add(o, "request_id", json_object_new_int64(rec->request_id));
	{
		/* who asked, as the kernel named the control socket's peer */
		struct json_object *who = json_object_new_object();
		json_object_object_add(who, "user",
				       json_object_new_string(hcd_control_requested_by(d)));
		json_object_object_add(who, "uid", json_object_new_int64(d->requested_uid));
		json_object_object_add(o, "requested_by", who);
	}
	json_object_object_add(o, "mode", json_object_new_string(hc_eval_mode_name(rec->mode)));
	json_object_object_add(o, "motion",
			       json_object_new_string(hc_motion_mode_name(rec->motion)));
	json_object_object_add(o, "ok", json_object_new_boolean(1));
	json_object_object_add(o, "version", json_object_new_string(HEADCAL_VERSION));
	json_object_object_add(o, "frame", json_object_new_string("robot-nominal"));
	json_object_object_add(o, "frame_note", json_object_new_string(HC_EVAL_FRAME_NOTE));
	json_object_object_add(o, "encoders", encoders_json(d));
	json_object_object_add(
	    o, "duration_s",
	    json_object_new_double((rec->finished_ns ? rec->finished_ns : hc_clock_mono_ns()) /
				       1e9 -
				   rec->started_ns / 1e9));
	{
		/* where the time went: the waits on the robot and the sensors, and the rest */
		struct json_object *tm = json_object_new_object();
		double now_in = (hc_clock_mono_ns() - d->state_since) / 1e9, wait = 0, total = 0;
		int st;
		for (st = 0; st < HC_CS_COUNT; st++) {
			double v = d->state_s[st] + (st == (int)d->state_last ? now_in : 0);
			if (st == HC_CS_IDLE)
				continue;
			total += v;
			if (st == HC_CS_MOVING || st == HC_CS_WAIT_CONFIRM ||
			    st == HC_CS_SETTLING || st == HC_CS_EXTENDING ||
			    st == HC_CS_RETRACTING || st == HC_CS_READING)
				wait += v;
			json_object_object_add(tm, hc_cycle_state_name((enum hc_cycle_state)st),
					       json_object_new_double(v));
		}
		json_object_object_add(tm, "waiting_s", json_object_new_double(wait));
		/* of settling: the arm coming to rest after its done (as the encoders saw it),
		 * and the windows' ends past settle_time (the judgement's granularity) */
		json_object_object_add(tm, "settles", json_object_new_int(rec->n_settles));
		json_object_object_add(tm, "settle_rest_s",
				       json_object_new_double(rec->settle_rest_ns / 1e9));
		json_object_object_add(tm, "settle_late_s",
				       json_object_new_double(rec->settle_late_ns / 1e9));
		json_object_object_add(tm, "total_s", json_object_new_double(total));
		json_object_object_add(o, "time_s", tm);
	}
	off = json_object_new_object();
	json_object_object_add(off, "solved", json_object_new_boolean(res->t_solved));
	json_object_object_add(off, "tx_m", jd(res->t[0]));
	json_object_object_add(off, "ty_m", jd(res->t[1]));
	json_object_object_add(off, "tx_sigma_m", jd(res->predicted.t[0]));
	json_object_object_add(off, "ty_sigma_m", jd(res->predicted.t[1]));
	json_object_object_add(off, "tx_scatter_m", jd(res->tx.std));
	json_object_object_add(off, "ty_scatter_m", jd(res->ty.std));
	json_object_object_add(off, "conditioning", jd(res->conditioning));
	json_object_object_add(off, "nominal_tx_m", json_object_new_double(r->tool[0]));
	json_object_object_add(off, "nominal_ty_m", json_object_new_double(r->tool[1]));
	{
		/* var tx, cov(tx, ty), var ty: headcal export turns them into the flange frame */
		struct json_object *cv = json_object_new_array();
		for (k = 0; k < 3; k++)
			json_object_array_add(cv, jd(res->predicted.t_cov[k]));
		json_object_object_add(off, "t_cov_m2", cv);
	}
	json_object_object_add(o, "offset", off);
	{
		/* the accuracy stop ([cycle] target_sigma_um): the target and whether every axis
		 * measured reached it; each axis says why it stopped */
		struct json_object *acc = json_object_new_object();
		int reached = rec->target_sigma > 0;
		for (a = 0; a < 2; a++)
			if (rec->n_pairs[a] > 0 && rec->stop[a] != HC_STOP_TARGET)
				reached = 0;
		json_object_object_add(
		    acc, "target_sigma_m",
		    rec->target_sigma > 0 ? json_object_new_double(rec->target_sigma) : NULL);
		json_object_object_add(acc, "reached", json_object_new_boolean(reached));
		json_object_object_add(o, "accuracy", acc);
	}
	{
		double rmax = 0, rsum = 0;
		int n = 0;
		for (a = 0; a < 2; a++)
			if (res->axis[a].measured) {
				if (res->axis[a].fit_resid_max > rmax)
					rmax = res->axis[a].fit_resid_max;
				rsum += res->axis[a].fit_resid_mean * rec->n_pairs[a];
				n += rec->n_pairs[a];
			}
		json_object_object_add(o, "residual_max_m", json_object_new_double(rmax));
		json_object_object_add(o, "residual_mean_m",
				       json_object_new_double(n ? rsum / n : 0));
	}
	axes = json_object_new_array();
	for (a = 0; a < 2; a++) {
		const struct hc_eval_axis_result *x = &res->axis[a];
		struct json_object *ao, *rd;
		if (!x->measured)
			continue;
		ao = json_object_new_object();
		json_object_object_add(ao, "axis", json_object_new_string(hc_axis_name(a)));
		json_object_object_add(ao, "sensor", json_object_new_string(sensor_name(d, a)));
		json_object_object_add(ao, "station_m",
				       json_object_new_double(rec->plan[a].station_s));
		json_object_object_add(ao, "planned_error_m",
				       json_object_new_double(rec->plan[a].predicted_error));
		json_object_object_add(ao, "q_station", jq(r, rec->plan[a].q_station[0]));
		/* the approach pose: headcal replay rebuilds held_mask from it */
		json_object_object_add(ao, "q_approach", jq(r, rec->plan[a].q_approach));
		json_object_object_add(ao, "end_angle_rad", jd(x->theta));
		json_object_object_add(ao, "axis_nominal_m", jd(x->axis_nominal));
		json_object_object_add(ao, "half_difference_m", jd(x->half_diff.mean));
		json_object_object_add(ao, "offset_component_m", jd(x->offset.mean));
		json_object_object_add(ao, "offset_component_sigma_m",
				       jd(res->predicted.offset[a]));
		json_object_object_add(ao, "offset_component_scatter_m", jd(x->offset.std));
		json_object_object_add(ao, "half_sum_m", jd(x->half_sum.mean));
		json_object_object_add(ao, "half_sum_scatter_m", jd(x->half_sum.std));
		json_object_object_add(ao, "sensor_zero_m", jd(x->sensor_zero.mean));
		json_object_object_add(ao, "sensor_zero_sigma_m", jd(res->predicted.zero[a]));
		json_object_object_add(ao, "sensor_zero_scatter_m", jd(x->sensor_zero.std));
		json_object_object_add(ao, "sensor_zero_max_residual_m",
				       jd(x->sensor_zero.max_resid));
		json_object_object_add(ao, "fit_residual_max_m", jd(x->fit_resid_max));
		json_object_object_add(ao, "fit_residual_mean_m", jd(x->fit_resid_mean));
		json_object_object_add(ao, "turn_error_max_deg", jd(x->turn_error_max / DEG));
		json_object_object_add(ao, "pairs", json_object_new_int(rec->n_pairs[a]));
		json_object_object_add(ao, "stop",
				       json_object_new_string(hc_cycle_stop_name(rec->stop[a])));
		json_object_object_add(ao, "combined_offset_sigma_m", jd(rec->sigma_offset[a]));
		json_object_object_add(ao, "combined_zero_sigma_m", jd(rec->sigma_zero[a]));
		rd = json_object_new_array();
		for (k = 0; k < rec->n_pairs[a]; k++) {
			struct json_object *p = json_object_new_object();
			json_object_object_add(p, "pair", json_object_new_int(k + 1));
			for (s = 0; s < 2; s++) {
				const struct hc_cycle_reading *c = &rec->reading[a][k][s];
				char key[16];
				snprintf(key, sizeof(key), "u%d_m", s + 1);
				json_object_object_add(p, key, json_object_new_double(c->value));
				snprintf(key, sizeof(key), "spread%d_m", s + 1);
				json_object_object_add(p, key, json_object_new_double(c->spread));
				snprintf(key, sizeof(key), "theta%d_rad", s + 1);
				json_object_object_add(
				    p, key, json_object_new_double(in.axis[a].pair[k].theta[s]));
				snprintf(key, sizeof(key), "axis%d_m", s + 1);
				json_object_object_add(
				    p, key, json_object_new_double(in.axis[a].pair[k].axis[s]));
				snprintf(key, sizeof(key), "q%d", s + 1);
				json_object_object_add(p, key, jq(r, c->q));
			}
			json_object_array_add(rd, p);
		}
		json_object_object_add(ao, "readings", rd);
		if (d->sensor_of_axis[a] >= 0) {
			/* the decoding the readings were made with: headcal replay undoes it */
			const struct hc_sensor_cfg *sc =
			    &d->cfg.sensors.sensor[d->sensor_of_axis[a]];
			json_object_object_add(ao, "sensor_scale",
					       json_object_new_double(sc->fmt.scale));
			json_object_object_add(ao, "sensor_offset_m",
					       json_object_new_double(sc->fmt.offset));
			json_object_object_add(ao, "sensor_direction",
					       json_object_new_int(sc->direction));
		}
		json_object_array_add(axes, ao);
	}
	json_object_object_add(o, "axes", axes);
	hcd_verify_result(d);
	return 0;
}

void hcd_publish_result(struct hcd *d)
{
	const struct hc_robot *r = &d->cfg.robot;
	const struct hc_cycle_record *rec = hc_cycle_record(d->cycle);
	const struct hc_eval_result *res = &d->eval;
	headcal_result_axis_t axes[2];
	char *names[HC_MAX_JOINTS];
	double q[2][HC_MAX_JOINTS], s1[2][HC_EVAL_MAX_PAIRS], s2[2][HC_EVAL_MAX_PAIRS];
	double th1[2][HC_EVAL_MAX_PAIRS], th2[2][HC_EVAL_MAX_PAIRS];
	int64_t raw1[2][HC_EVAL_MAX_PAIRS], raw2[2][HC_EVAL_MAX_PAIRS];
	char *checked[HC_HIST_MAX_Q];
	double diff[HC_HIST_MAX_Q], tol[HC_HIST_MAX_Q];
	headcal_result_t msg;
	int a, j, k, n = 0;

	for (j = 0; j < r->n_joints; j++)
		names[j] = (char *)r->joint[j].name;
	memset(&msg, 0, sizeof(msg));
	msg.utime = hc_clock_utime();
	msg.robot = (char *)r->name;
	msg.id = d->result_id;
	msg.request_id = rec->request_id;
	msg.mode = rec->mode == HC_EVAL_HOLD ? HEADCAL_RESULT_T_MODE_HOLD
					     : HEADCAL_RESULT_T_MODE_REAPPROACH;
	msg.motion = rec->motion == HC_MOTION_LCM ? HEADCAL_RESULT_T_MOTION_LCM
						  : HEADCAL_RESULT_T_MOTION_MANUAL;
	msg.ok = 1;
	msg.message =
	    res->t_solved ? "head offset and registration" : "registration only: one axis measured";
	msg.tx = res->t[0];
	msg.ty = res->t[1];
	msg.tx_sigma = res->predicted.t[0];
	msg.ty_sigma = res->predicted.t[1];
	msg.tx_scatter = res->tx.std;
	msg.ty_scatter = res->ty.std;
	msg.frame = HEADCAL_RESULT_T_FRAME_ROBOT_NOMINAL;
	msg.frame_note = HC_EVAL_FRAME_NOTE;
	msg.requested_by = (char *)hcd_control_requested_by(d);
	msg.requested_uid = d->requested_uid;
	msg.target_sigma = rec->target_sigma;
	msg.target_reached = rec->target_sigma > 0;
	for (a = 0; a < 2; a++)
		if (rec->n_pairs[a] > 0 && rec->stop[a] != HC_STOP_TARGET)
			msg.target_reached = 0;
	for (a = 0; a < 2; a++) {
		const struct hc_eval_axis_result *x = &res->axis[a];
		headcal_result_axis_t *y = &axes[n];
		if (!x->measured)
			continue;
		if (x->fit_resid_max > msg.residual_max)
			msg.residual_max = x->fit_resid_max;
		msg.residual_mean += x->fit_resid_mean / 2;
		memset(y, 0, sizeof(*y));
		y->axis = (int8_t)a;
		y->sensor_id = (char *)sensor_name(d, a);
		y->station = rec->plan[a].station_s;
		y->num_joints = r->n_joints;
		y->joint_name = names;
		for (j = 0; j < r->n_joints; j++)
			q[n][j] = rec->reading[a][0][0].q[j];
		y->q = q[n];
		y->registration = x->half_sum.mean;
		y->registration_sigma = res->predicted.zero[a];
		y->registration_scatter = x->half_sum.std;
		y->half_difference = x->half_diff.mean;
		y->half_difference_sigma = res->predicted.offset[a];
		y->half_difference_scatter = x->half_diff.std;
		y->num_repeats = rec->n_pairs[a];
		for (k = 0; k < rec->n_pairs[a]; k++) {
			s1[n][k] = rec->reading[a][k][0].value;
			s2[n][k] = rec->reading[a][k][1].value;
			raw1[n][k] = sensor_raw(d, a, s1[n][k]);
			raw2[n][k] = sensor_raw(d, a, s2[n][k]);
			th1[n][k] = hcd_end_angle(r, rec->reading[a][k][0].q);
			th2[n][k] = hcd_end_angle(r, rec->reading[a][k][1].q);
		}
		y->s1 = s1[n];
		y->s2 = s2[n];
		y->raw1 = raw1[n];
		y->raw2 = raw2[n];
		y->theta1 = th1[n];
		y->theta2 = th2[n];
		n++;
	}
	msg.num_axes = n;
	msg.axes = axes;
	msg.kind = "calibration";
	msg.reference_id = "";
	if (hcd_verifying(d)) {
		const struct hc_hist_compare *c = &d->verify.cmp;
		for (k = 0; k < c->n; k++) {
			checked[k] = (char *)c->d[k].name;
			diff[k] = c->d[k].difference;
			tol[k] = c->d[k].tolerance;
		}
		msg.kind = "verify";
		msg.reference_id = (char *)d->verify.ref.id;
		msg.passed = c->passed;
		msg.num_checked = c->n;
		msg.checked_name = checked;
		msg.difference = diff;
		msg.tolerance = tol;
		msg.message = c->passed ? "check: within tolerance of the calibration"
					: "check: OUT OF TOLERANCE of the calibration";
	}
	if (hc_lcmpub_publish(d->pub, d->ch_result, &hc_lcmpub_result, &msg) < 0)
		hc_log(HC_LOG_WARNING, "result %s not published on LCM (ring full or too large)",
		       d->result_id);
}
