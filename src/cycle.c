/* The measurement cycle's transitions (hc_cycle.h): each event moves the state and appends the
 * actions the runner must carry out; no I/O, no clock, no allocation after create. */
#include "hc_cycle.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#define DEG	 (M_PI / 180.0)
#define NS_PER_S 1000000000LL

struct hc_cycle {
	struct hc_cycle_cfg cfg;
	enum hc_cycle_state state;
	struct hc_cycle_record rec;

	/* what this cycle does */
	int axis_list[2], n_axes, ai;
	int pair, side;
	int readings_done, readings_total;

	/* the move out, the timer, the probe and the sample */
	enum hc_move_kind move_kind;
	double target[HC_MAX_JOINTS];
	uint32_t seq, token, io_id;
	int move_out;		 /* a move request may be executing */
	int probe_out;		 /* the probe may be extended (retract before idle) */
	int probe_axis;		 /* whose probe it is */
	int pre_retract;	 /* retracting a probe the last cycle left out, before planning */
	unsigned probes_unknown; /* axes whose probe may be out: nobody knows (start-up) */
	const char *pre_why;	 /* why that probe is retracted first */
	int attempts;
	int64_t settle_since; /* -1: not within tolerance */
	int early_probe;      /* extend_while_settling: 0 not asked, 1 asked, 2 extended */
	int64_t now_ns;	      /* the event being handled */
	int64_t settle_enter; /* when settling began (the done) */

	/* the last encoder snapshot */
	int have_joints;
	unsigned valid_mask;
	double q[HC_MAX_JOINTS], qd[HC_MAX_JOINTS];
	double q_read_start[HC_MAX_JOINTS];

	enum hc_fault fault;
	int last_ok;
	char msg[HC_CYCLE_MSG_MAX];
};

static const char *const state_names[HC_CS_COUNT] = {
    "idle",    "planning",   "moving",	  "wait-confirm", "settling", "extending",
    "reading", "retracting", "computing", "storing",	  "aborting",
};

static const char *const fault_names[HC_FAULT_COUNT] = {
    "none",	    "aborted",	      "plan",	 "unreachable", "move-failed",
    "move-timeout", "settle-timeout", "probe",	 "read",	"moved-during-read",
    "encoder",	    "sensor-bus",     "compute", "store",	"internal",
};

const char *hc_cycle_state_name(enum hc_cycle_state s)
{
	return s >= 0 && s < HC_CS_COUNT ? state_names[s] : "?";
}

const char *hc_fault_name(enum hc_fault f)
{
	return f >= 0 && f < HC_FAULT_COUNT ? fault_names[f] : "?";
}

const char *hc_motion_mode_name(enum hc_motion_mode m)
{
	return m == HC_MOTION_LCM ? "lcm" : m == HC_MOTION_MANUAL ? "manual" : "?";
}

const char *hc_cycle_stop_name(enum hc_cycle_stop s)
{
	static const char *const names[HC_STOP_COUNT] = {"fixed", "target", "max-repeats", "floor"};
	return s >= 0 && s < HC_STOP_COUNT ? names[s] : "?";
}

/* The larger of the prediction and the observed scatter's standard error: either alone can
 * be too hopeful (a model that misses an error, a few pairs that agree by chance); adding
 * them would count the noise both describe twice. */
static double combine(double predicted, double observed)
{
	if (isnan(observed))
		return NAN;
	return isnan(predicted) || observed > predicted ? observed : predicted;
}

void hc_cycle_axis_sigma(const struct hc_cycle_record *rec, int axis, int n, double *sigma_offset,
			 double *sigma_zero, double *floor_sigma)
{
	const struct hc_cycle_axis_plan *p = &rec->plan[axis];
	const struct hc_eval_station *st = &p->station;
	double d[HC_EVAL_MAX_PAIRS], z[HC_EVAL_MAX_PAIRS], theta[2] = {0, 0};
	struct hc_eval_station sts[2];
	struct hc_eval_prediction pr, fl;
	struct hc_eval_stats sd, sz;
	int np[2] = {0, 0}, k, i, j;

	if (n > HC_EVAL_MAX_PAIRS)
		n = HC_EVAL_MAX_PAIRS;
	/* per pair, the half-difference and the registration (up to a constant), the readings
	 * corrected to first order for where the encoders put the end-link axis (st->ja): in
	 * reapproach mode the arm comes back a little elsewhere every time, and the registration
	 * takes that out, so its scatter must not count it */
	for (k = 0; k < n; k++) {
		double u[2], ax[2] = {0, 0};
		for (i = 0; i < 2; i++) {
			const struct hc_cycle_reading *r = &rec->reading[axis][k][i];
			u[i] = r->value;
			for (j = 0; j < st->n_joints && j < HC_MAX_JOINTS; j++)
				if (j != st->turn_joint)
					ax[i] += st->ja[j] * (r->q[j] - p->q_station[i][j]);
		}
		d[k] = ((u[0] - u[1]) - (ax[0] - ax[1])) / 2.0;
		z[k] = (ax[0] + ax[1]) / 2.0 - (u[0] + u[1]) / 2.0;
	}
	hc_eval_stats(d, n, &sd);
	hc_eval_stats(z, n, &sz);
	memset(sts, 0, sizeof(sts));
	sts[axis] = *st;
	np[axis] = n > 0 ? n : 1;
	hc_eval_predict(rec->mode, sts, np, theta, &pr);
	np[axis] = 1 << 30; /* what no number of pairs averages down */
	hc_eval_predict(rec->mode, sts, np, theta, &fl);
	*sigma_offset = combine(pr.offset[axis], n >= 2 ? sd.std / sqrt(n) : NAN);
	*sigma_zero = combine(pr.zero[axis], n >= 2 ? sz.std / sqrt(n) : NAN);
	*floor_sigma = fl.offset[axis] > fl.zero[axis] ? fl.offset[axis] : fl.zero[axis];
}

static int check_cfg(const struct hc_cycle_cfg *c, struct hc_error *err)
{
	int j;

	if (c->n_joints < 1 || c->n_joints > HC_MAX_JOINTS)
		return hc_error_set(err, -EINVAL, "cycle: %d joints (1..%d)", c->n_joints,
				    HC_MAX_JOINTS);
	if (c->motion != HC_MOTION_LCM && c->motion != HC_MOTION_MANUAL)
		return hc_error_set(err, -EINVAL, "cycle: unknown motion mode %d", c->motion);
	if (c->mode != HC_EVAL_HOLD && c->mode != HC_EVAL_REAPPROACH)
		return hc_error_set(err, -EINVAL, "cycle: unknown measuring mode %d", c->mode);
	if (c->repeats < 1 || c->repeats > HC_EVAL_MAX_PAIRS)
		return hc_error_set(err, -EINVAL, "cycle: repeats %d (1..%d)", c->repeats,
				    HC_EVAL_MAX_PAIRS);
	if (!(c->target_sigma >= 0) ||
	    (c->target_sigma > 0 && (c->max_repeats < 2 || c->max_repeats > HC_EVAL_MAX_PAIRS)))
		return hc_error_set(err, -EINVAL,
				    "cycle: target sigma %g m, max repeats %d (2..%d)",
				    c->target_sigma, c->max_repeats, HC_EVAL_MAX_PAIRS);
	if (c->samples < 1 || c->read_retries < 0)
		return hc_error_set(err, -EINVAL, "cycle: samples %d, read retries %d", c->samples,
				    c->read_retries);
	if (!(c->tol_rad > 0) || !(c->tol_m > 0) || !(c->speed_rad > 0) || !(c->speed_m > 0) ||
	    !(c->manual_tol_rad > 0) || !(c->manual_tol_m > 0) || !(c->max_spread >= 0) ||
	    c->settle_ns < 0)
		return hc_error_set(err, -EINVAL, "cycle: tolerances must be positive");
	if (c->plan_timeout_ns <= 0 || c->move_timeout_ns <= 0 || c->settle_timeout_ns <= 0 ||
	    c->confirm_timeout_ns <= 0 || c->probe_timeout_ns <= 0 || c->read_timeout_ns <= 0 ||
	    c->compute_timeout_ns <= 0)
		return hc_error_set(err, -EINVAL, "cycle: every timeout must be positive");
	for (j = 0; j < c->n_joints; j++)
		if (!(c->q_min[j] <= c->q_max[j]))
			return hc_error_set(err, -EINVAL, "cycle: joint %d limits %g..%g", j + 1,
					    c->q_min[j], c->q_max[j]);
	return 0;
}

struct hc_cycle *hc_cycle_create(const struct hc_cycle_cfg *cfg, struct hc_error *err)
{
	struct hc_cycle *c;

	if (check_cfg(cfg, err) < 0)
		return NULL;
	c = calloc(1, sizeof(*c));
	if (!c) {
		hc_error_set(err, -ENOMEM, "cycle: out of memory");
		return NULL;
	}
	c->cfg = *cfg;
	c->state = HC_CS_IDLE;
	c->settle_since = -1;
	c->probe_axis = -1;
	c->pre_why = "";
	snprintf(c->msg, sizeof(c->msg), "idle");
	return c;
}

void hc_cycle_destroy(struct hc_cycle *c)
{
	free(c);
}

void hc_cycle_probes_unknown(struct hc_cycle *c)
{
	int a;

	for (a = 0; a < 2; a++)
		if (c->cfg.has_probe[a])
			c->probes_unknown |= HC_AXIS_MASK(a);
}

int hc_cycle_reconfigure(struct hc_cycle *c, const struct hc_cycle_cfg *cfg, struct hc_error *err)
{
	if (c->state != HC_CS_IDLE)
		return hc_error_set(err, -EBUSY, "a calibration is running (%s)",
				    hc_cycle_state_name(c->state));
	if (check_cfg(cfg, err) < 0)
		return -EINVAL;
	c->cfg = *cfg;
	return 0;
}

int hc_cycle_busy(const struct hc_cycle *c)
{
	return c->state != HC_CS_IDLE;
}

const struct hc_cycle_record *hc_cycle_record(const struct hc_cycle *c)
{
	return &c->rec;
}

static int cur_axis(const struct hc_cycle *c)
{
	return c->state != HC_CS_IDLE && c->ai < c->n_axes ? c->axis_list[c->ai] : -1;
}

void hc_cycle_get_status(const struct hc_cycle *c, struct hc_cycle_status *st)
{
	memset(st, 0, sizeof(*st));
	st->state = c->state;
	st->axis = cur_axis(c);
	st->pair = st->axis >= 0 ? c->pair + 1 : 0;
	st->repeats = c->rec.repeats;
	st->side = c->side;
	st->readings_done = c->readings_done;
	st->readings_total = c->readings_total;
	st->progress = c->readings_total ? (double)c->readings_done / c->readings_total : 0.0;
	if (c->state == HC_CS_IDLE && c->last_ok)
		st->progress = 1.0;
	else if (st->progress > 0.99)
		st->progress = 0.99; /* until stored */
	st->mode = c->state == HC_CS_IDLE && !c->rec.repeats ? c->cfg.mode : c->rec.mode;
	st->motion = c->cfg.motion;
	st->fault = c->fault;
	st->last_ok = c->last_ok;
	st->move_seq = c->move_out ? c->seq : 0;
	st->request_id = c->rec.request_id;
	memcpy(st->msg, c->msg, sizeof(st->msg));
}

/* --- actions --- */

static struct hc_cycle_action *push(struct hc_cycle_actions *out, enum hc_cycle_action_type t,
				    int axis)
{
	struct hc_cycle_action *a;

	if (out->n >= HC_CYCLE_MAX_ACTIONS)
		return NULL; /* cannot happen: no step emits more than half of them */
	a = &out->a[out->n++];
	memset(a, 0, sizeof(*a));
	a->type = t;
	a->axis = axis;
	return a;
}

_Static_assert(HC_ERROR_MSG_MAX <= HC_CYCLE_TEXT_MAX, "a module's message fits an event whole");

void hc_cycle_event_text(struct hc_cycle_event *ev, const char *text)
{
	static const char cut[] = "...";
	size_t n = text ? strlen(text) : 0, i;

	if (n < sizeof(ev->msg)) {
		memcpy(ev->msg, text ? text : "", n + 1);
	} else {
		n = sizeof(ev->msg) - sizeof(cut);
		/* not inside a UTF-8 sequence (a controller's text may be in any language): back
		 * off over its continuation bytes, at most 3, so the text stays valid UTF-8 */
		for (i = 0; i < 3 && n > 0 && ((unsigned char)text[n] & 0xc0) == 0x80; i++)
			n--;
		memcpy(ev->msg, text, n);
		memcpy(ev->msg + n, cut, sizeof(cut));
	}
	for (i = 0; ev->msg[i]; i++)
		if ((unsigned char)ev->msg[i] < 0x20 || ev->msg[i] == 0x7f)
			ev->msg[i] = '?';
}

static void setmsg(struct hc_cycle *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void setmsg(struct hc_cycle *c, const char *fmt, ...)
{
	va_list ap;

	va_start(ap, fmt);
	vsnprintf(c->msg, sizeof(c->msg), fmt, ap);
	va_end(ap);
}

static void reply(struct hc_cycle_actions *out, int64_t id, int ok, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static void reply(struct hc_cycle_actions *out, int64_t id, int ok, const char *fmt, ...)
{
	struct hc_cycle_action *a = push(out, HC_ACT_REPLY, -1);
	va_list ap;

	if (!a)
		return;
	a->u.reply.request_id = id;
	a->u.reply.ok = ok;
	va_start(ap, fmt);
	vsnprintf(a->msg, sizeof(a->msg), fmt, ap);
	va_end(ap);
}

static void arm(struct hc_cycle *c, struct hc_cycle_actions *out, int64_t timeout_ns)
{
	struct hc_cycle_action *a = push(out, HC_ACT_TIMER, -1);

	c->token++;
	if (!a)
		return;
	a->u.timer.token = c->token;
	a->u.timer.timeout_ns = timeout_ns;
}

static void disarm(struct hc_cycle *c, struct hc_cycle_actions *out)
{
	c->token++; /* a timeout already queued is now stale */
	push(out, HC_ACT_TIMER_CANCEL, -1);
}

static int joint_prismatic(const struct hc_cycle *c, int j)
{
	return (c->cfg.prismatic_mask >> j) & 1u;
}

static double joint_diff(const struct hc_cycle *c, int j, double a, double b)
{
	return joint_prismatic(c, j) ? a - b : remainder(a - b, 2 * M_PI);
}

/* The checked joint furthest from q_ref in units of its tolerance; *ratio gets the distance
 * over the tolerance (> 1: outside). -1 when some checked joint has no valid value. */
static int worst_joint(const struct hc_cycle *c, const double *q_ref, double tol_rad, double tol_m,
		       double *ratio, double *dist)
{
	int j, worst = 0;

	*ratio = 0;
	*dist = 0;
	for (j = 0; j < c->cfg.n_joints; j++) {
		double d, r;
		if (!((c->cfg.encoder_mask >> j) & 1u))
			continue;
		if (!c->have_joints || !((c->valid_mask >> j) & 1u))
			return -1;
		d = fabs(joint_diff(c, j, c->q[j], q_ref[j]));
		r = d / (joint_prismatic(c, j) ? tol_m : tol_rad);
		if (r > *ratio) {
			*ratio = r;
			*dist = d;
			worst = j;
		}
	}
	return worst;
}

static void describe_joint(const struct hc_cycle *c, int j, double d, char *buf, size_t len)
{
	if (joint_prismatic(c, j))
		snprintf(buf, len, "joint %d is %.3f mm", j + 1, d * 1e3);
	else
		snprintf(buf, len, "joint %d is %.4f deg", j + 1, d / DEG);
}

static void go_idle(struct hc_cycle *c, struct hc_cycle_actions *out)
{
	disarm(c, out);
	c->state = HC_CS_IDLE;
	c->move_out = 0;
}

/* An abort or a fault: stop motion, retract the probe if it may be out, report. */
static void fail(struct hc_cycle *c, struct hc_cycle_actions *out, enum hc_fault code,
		 const char *fmt, ...) __attribute__((format(printf, 4, 5)));
static void fail(struct hc_cycle *c, struct hc_cycle_actions *out, enum hc_fault code,
		 const char *fmt, ...)
{
	int axis = cur_axis(c);
	va_list ap;

	va_start(ap, fmt);
	vsnprintf(c->msg, sizeof(c->msg), fmt, ap);
	va_end(ap);
	c->fault = code;
	c->last_ok = 0;
	c->pre_retract = 0;
	disarm(c, out);
	push(out, HC_ACT_STOP_MOTION, axis);
	c->move_out = 0;
	if (c->probe_out && c->probe_axis >= 0) {
		struct hc_cycle_action *a = push(out, HC_ACT_PROBE, c->probe_axis);
		if (a) {
			a->u.probe.id = ++c->io_id;
			a->u.probe.extend = 0;
		}
		c->state = HC_CS_ABORTING;
		arm(c, out, c->cfg.probe_timeout_ns);
		return;
	}
	c->state = HC_CS_IDLE;
}

/* --- the sequence --- */

static const char *const move_what[] = {"approach pose", "station", "turned station",
					"depart pose"};

static void issue_move(struct hc_cycle *c, struct hc_cycle_actions *out, enum hc_move_kind kind,
		       const double *q)
{
	const char *const *what = move_what;
	int axis = cur_axis(c);
	struct hc_cycle_action *a = push(out, HC_ACT_MOVE, axis);
	int manual = c->cfg.motion == HC_MOTION_MANUAL;

	c->move_kind = kind;
	memcpy(c->target, q, sizeof(c->target));
	c->seq++;
	c->move_out = 1;
	if (a) {
		a->u.move.seq = c->seq;
		a->u.move.kind = kind;
		a->u.move.manual = manual;
		a->u.move.n = c->cfg.n_joints;
		memcpy(a->u.move.q, q, sizeof(a->u.move.q));
		snprintf(a->msg, sizeof(a->msg), "%s %s of axis %s, pair %d, reading %d",
			 manual ? "jog to the" : "move to the", what[kind], hc_axis_name(axis),
			 c->pair + 1, c->side + 1);
	}
	if (manual) {
		c->state = HC_CS_WAIT_CONFIRM;
		setmsg(c, "jog the robot to the %s of axis %s and confirm", what[kind],
		       hc_axis_name(axis));
		arm(c, out, c->cfg.confirm_timeout_ns);
	} else {
		c->state = HC_CS_MOVING;
		setmsg(c, "moving to the %s of axis %s", what[kind], hc_axis_name(axis));
		arm(c, out, c->cfg.move_timeout_ns);
	}
}

/* The first move before reading (pair, side): reapproach always starts at the approach pose;
 * hold does so only for the first reading of the axis and otherwise just turns. */
static void begin_reading(struct hc_cycle *c, struct hc_cycle_actions *out)
{
	const struct hc_cycle_axis_plan *p = &c->rec.plan[cur_axis(c)];

	if (c->rec.mode == HC_EVAL_REAPPROACH || (c->pair == 0 && c->side == 0))
		issue_move(c, out, HC_MOVE_APPROACH, p->q_approach);
	else
		issue_move(c, out, HC_MOVE_TURN, p->q_station[c->side]);
}

static void start_compute(struct hc_cycle *c, struct hc_cycle_actions *out)
{
	c->state = HC_CS_COMPUTING;
	setmsg(c, "computing the result");
	push(out, HC_ACT_COMPUTE, -1);
	arm(c, out, c->cfg.compute_timeout_ns);
}

static void start_axis(struct hc_cycle *c, struct hc_cycle_actions *out)
{
	c->pair = 0;
	c->side = 0;
	if (c->ai >= c->n_axes) {
		start_compute(c, out);
		return;
	}
	begin_reading(c, out);
}

static void settled(struct hc_cycle *c, struct hc_cycle_actions *out);

/* The controller said done (lcm) or the operator confirmed (manual). Nothing follows a done
 * until the encoders put every joint within tolerance of the target and hold it there
 * (settling), whatever the move was: a done is the controller's word, the encoders are the
 * check. A manual approach or depart goes on at once: the confirm was only accepted with the
 * encoders on the target (on_confirm). */
static void move_done(struct hc_cycle *c, struct hc_cycle_actions *out)
{
	c->move_out = 0;
	if (c->cfg.motion == HC_MOTION_MANUAL &&
	    (c->move_kind == HC_MOVE_APPROACH || c->move_kind == HC_MOVE_DEPART)) {
		settled(c, out);
		return;
	}
	c->state = HC_CS_SETTLING;
	c->settle_since = -1;
	c->settle_enter = c->now_ns;
	c->early_probe = 0;
	setmsg(c, "settling at the %s of axis %s", move_what[c->move_kind],
	       hc_axis_name(cur_axis(c)));
	arm(c, out, c->cfg.settle_timeout_ns);
}

static void start_read(struct hc_cycle *c, struct hc_cycle_actions *out)
{
	struct hc_cycle_action *a = push(out, HC_ACT_SAMPLE, cur_axis(c));

	c->state = HC_CS_READING;
	memcpy(c->q_read_start, c->q, sizeof(c->q));
	if (a) {
		a->u.sample.id = ++c->io_id;
		a->u.sample.n = c->cfg.samples;
	}
	setmsg(c, "reading the sensor of axis %s (pair %d, reading %d)", hc_axis_name(cur_axis(c)),
	       c->pair + 1, c->side + 1);
	arm(c, out, c->cfg.read_timeout_ns);
}

static void probe(struct hc_cycle *c, struct hc_cycle_actions *out, int extend)
{
	struct hc_cycle_action *a = push(out, HC_ACT_PROBE, cur_axis(c));

	if (extend) {
		c->probe_out = 1;
		c->probe_axis = cur_axis(c);
	}
	if (a) {
		a->u.probe.id = ++c->io_id;
		a->u.probe.extend = extend;
	}
	c->state = extend ? HC_CS_EXTENDING : HC_CS_RETRACTING;
	setmsg(c, "%s the probe of axis %s", extend ? "extending" : "retracting",
	       hc_axis_name(cur_axis(c)));
	arm(c, out, c->cfg.probe_timeout_ns);
}

/* The robot is at the target of the last move: the step that move was for. */
static void settled(struct hc_cycle *c, struct hc_cycle_actions *out)
{
	const struct hc_cycle_axis_plan *p = &c->rec.plan[cur_axis(c)];

	switch (c->move_kind) {
	case HC_MOVE_APPROACH:
		issue_move(c, out, c->side ? HC_MOVE_TURN : HC_MOVE_STATION, p->q_station[c->side]);
		return;
	case HC_MOVE_DEPART:
		c->ai++;
		start_axis(c, out);
		return;
	case HC_MOVE_STATION:
	case HC_MOVE_TURN:
		c->attempts = 0;
		if (c->early_probe == 2) {
			start_read(c, out); /* extended while the arm settled */
		} else if (c->early_probe == 1) {
			/* asked while settling, not answered yet: wait for it as for any extension
			 */
			c->state = HC_CS_EXTENDING;
			setmsg(c, "extending the probe of axis %s", hc_axis_name(cur_axis(c)));
			arm(c, out, c->cfg.probe_timeout_ns);
		} else if (c->cfg.has_probe[cur_axis(c)]) {
			probe(c, out, 1);
		} else {
			start_read(c, out);
		}
		return;
	}
}

/* extend_while_settling: at a station the encoders have just come within tolerance (the settle
 * window starts): ask for the extension now, staying in settling, so that the probe's travel
 * and extend settle run beside the window. The probe counts as out from here (an abort or a
 * fault retracts it). */
static void probe_early(struct hc_cycle *c, struct hc_cycle_actions *out)
{
	struct hc_cycle_action *a;
	int axis = cur_axis(c);

	if (!c->cfg.extend_while_settling || c->early_probe || axis < 0 ||
	    !c->cfg.has_probe[axis] ||
	    (c->move_kind != HC_MOVE_STATION && c->move_kind != HC_MOVE_TURN))
		return;
	a = push(out, HC_ACT_PROBE, axis);
	c->probe_out = 1;
	c->probe_axis = axis;
	c->early_probe = 1;
	if (a) {
		a->u.probe.id = ++c->io_id;
		a->u.probe.extend = 1;
	}
}

/* A pair of the axis is complete: has the axis enough? Fixed repeats: when all are taken. With
 * an accuracy target (docs/daemon.md, "Stopping at an accuracy"): when the combined sigma of both
 * the half-difference and the registration is within it, when the prediction says no number of
 * pairs can get there, or at max_repeats (rec.repeats). */
static int axis_done(struct hc_cycle *c, int axis)
{
	double t = c->rec.target_sigma, so, sz, fl;
	enum hc_cycle_stop why;

	if (!(t > 0))
		return c->pair >= c->rec.repeats;
	hc_cycle_axis_sigma(&c->rec, axis, c->pair, &so, &sz, &fl);
	c->rec.sigma_offset[axis] = so;
	c->rec.sigma_zero[axis] = sz;
	if (so <= t && sz <= t)
		why = HC_STOP_TARGET;
	else if (c->pair >= 2 && fl > t)
		why = HC_STOP_FLOOR;
	else if (c->pair >= c->rec.repeats)
		why = HC_STOP_MAX_REPEATS;
	else
		return 0;
	c->rec.stop[axis] = why;
	return 1;
}

/* The reading (and the probe's retraction) is done: next reading, next axis or compute. */
static void after_read(struct hc_cycle *c, struct hc_cycle_actions *out)
{
	int axis = cur_axis(c);

	int more = 1;

	c->readings_done++;
	if (++c->side == 2) {
		c->side = 0;
		c->rec.n_pairs[axis] = ++c->pair;
		more = !axis_done(c, axis);
	}
	if (more) {
		begin_reading(c, out);
		return;
	}
	/* the pairs an accuracy stop did not need leave the progress */
	c->readings_total -= 2 * (c->rec.repeats - c->pair);
	c->side = 0;
	c->pair--;
	issue_move(c, out, HC_MOVE_DEPART, c->rec.plan[axis].q_approach);
}

static void start_planning(struct hc_cycle *c, struct hc_cycle_actions *out)
{
	struct hc_cycle_action *p = push(out, HC_ACT_PLAN, -1);

	if (p)
		p->u.plan.axes = c->rec.axes;
	c->state = HC_CS_PLANNING;
	setmsg(c, "planning the stations");
	arm(c, out, c->cfg.plan_timeout_ns);
}

/* Before anything moves: retract a probe the last cycle could not confirm retracted, then
 * each one whose state nobody knows (hc_cycle_probes_unknown). 1 when one was asked. */
static int pre_retract_next(struct hc_cycle *c, struct hc_cycle_actions *out)
{
	struct hc_cycle_action *a;

	if (!(c->probe_out && c->probe_axis >= 0)) {
		int ax = c->probes_unknown & HC_AXIS_MASK(0)   ? 0
			 : c->probes_unknown & HC_AXIS_MASK(1) ? 1
							       : -1;
		if (ax < 0)
			return 0;
		c->probes_unknown &= ~HC_AXIS_MASK(ax);
		c->probe_out = 1;
		c->probe_axis = ax;
		c->pre_why = "its state is not known since headcald started";
	} else {
		c->pre_why = "left extended by the last calibration";
	}
	a = push(out, HC_ACT_PROBE, c->probe_axis);
	if (a) {
		a->u.probe.id = ++c->io_id;
		a->u.probe.extend = 0;
	}
	c->pre_retract = 1;
	c->state = HC_CS_RETRACTING;
	setmsg(c, "retracting the probe of axis %s (%s)", hc_axis_name(c->probe_axis), c->pre_why);
	arm(c, out, c->cfg.probe_timeout_ns);
	return 1;
}

static void on_start(struct hc_cycle *c, const struct hc_cycle_event *ev,
		     struct hc_cycle_actions *out)
{
	unsigned axes = ev->u.start.axes ? ev->u.start.axes : HC_AXES_ALL;
	/* an accuracy target applies when the start leaves the repeats to the config */
	int adaptive = !ev->u.start.repeats && c->cfg.target_sigma > 0;
	int repeats = ev->u.start.repeats ? ev->u.start.repeats
		      : adaptive	  ? c->cfg.max_repeats
					  : c->cfg.repeats;
	int mode = ev->u.start.mode < 0 ? (int)c->cfg.mode : ev->u.start.mode;
	int64_t id = ev->u.start.request_id;
	double ratio, dist;
	int a;

	if (c->state != HC_CS_IDLE) {
		reply(out, id, 0, "a calibration is already running (%s); abort it first",
		      hc_cycle_state_name(c->state));
		return;
	}
	if (axes & ~HC_AXES_ALL) {
		reply(out, id, 0, "unknown axes 0x%x: x, y or both", axes);
		return;
	}
	/* the one check of a start's repeats (the daemon's intake passes them as sent); the
	 * configured default was checked with the config */
	if (ev->u.start.repeats < 0 || ev->u.start.repeats > HC_EVAL_MAX_PAIRS) {
		reply(out, id, 0, "repeats out of range (0 for the default, 1..%d)",
		      HC_EVAL_MAX_PAIRS);
		return;
	}
	if (mode != HC_EVAL_HOLD && mode != HC_EVAL_REAPPROACH) {
		reply(out, id, 0, "unknown measuring mode %d: hold or reapproach", mode);
		return;
	}
	if (worst_joint(c, c->q, 1, 1, &ratio, &dist) < 0) {
		reply(out, id, 0, "the encoders have not answered: no valid joint snapshot");
		return;
	}
	memset(&c->rec, 0, sizeof(c->rec));
	c->rec.axes = axes;
	c->rec.repeats = repeats;
	c->rec.target_sigma = adaptive ? c->cfg.target_sigma : 0.0;
	c->rec.sigma_offset[0] = c->rec.sigma_offset[1] = NAN;
	c->rec.sigma_zero[0] = c->rec.sigma_zero[1] = NAN;
	c->rec.mode = (enum hc_eval_mode)mode;
	c->rec.motion = c->cfg.motion;
	c->rec.request_id = id;
	c->rec.started_ns = ev->now_ns;
	c->n_axes = 0;
	for (a = 0; a < 2; a++)
		if (axes & HC_AXIS_MASK(a))
			c->axis_list[c->n_axes++] = a;
	c->ai = 0;
	c->pair = c->side = 0;
	c->readings_done = 0;
	c->readings_total = c->n_axes * repeats * 2;
	c->fault = HC_FAULT_NONE;
	c->last_ok = 0;
	c->move_out = 0;
	if (adaptive)
		reply(out, id, 1, "started: axes %s, 2 to %d repeats until %.3f um, %s",
		      axes == HC_AXES_ALL	       ? "x,y"
		      : axes & HC_AXIS_MASK(HC_AXIS_X) ? "x"
						       : "y",
		      repeats, c->cfg.target_sigma * 1e6, hc_eval_mode_name(c->rec.mode));
	else
		reply(out, id, 1, "started: axes %s, %d repeats, %s",
		      axes == HC_AXES_ALL	       ? "x,y"
		      : axes & HC_AXIS_MASK(HC_AXIS_X) ? "x"
						       : "y",
		      repeats, hc_eval_mode_name(c->rec.mode));
	if (!pre_retract_next(c, out))
		start_planning(c, out);
}

static int plan_finite(const struct hc_cycle *c, const struct hc_cycle_axis_plan *p)
{
	int j, s;

	for (j = 0; j < c->cfg.n_joints; j++) {
		if (!isfinite(p->q_approach[j]))
			return 0;
		for (s = 0; s < 2; s++)
			if (!isfinite(p->q_station[s][j]))
				return 0;
	}
	return 1;
}

/* Every pose of the axis's plan (approach, which is also the depart, station and turned
 * station) inside the joint limits: every move target comes from these, so checking them
 * here, before the first move of the cycle, means no move request ever leaves with a target
 * outside. 0 after faulting, naming pose, joint, value and limit. */
static int plan_within_limits(struct hc_cycle *c, int axis, const struct hc_cycle_axis_plan *p,
			      struct hc_cycle_actions *out)
{
	const double *pose[3] = {p->q_approach, p->q_station[0], p->q_station[1]};
	static const enum hc_move_kind kind[3] = {HC_MOVE_APPROACH, HC_MOVE_STATION, HC_MOVE_TURN};
	char why[HC_CYCLE_MSG_MAX / 2];
	int i, j;

	for (i = 0; i < 3; i++)
		for (j = 0; j < c->cfg.n_joints; j++) {
			if (hc_limit_check(c->cfg.joint_name[j],
					   joint_prismatic(c, j) ? HC_JOINT_PRISMATIC
								 : HC_JOINT_REVOLUTE,
					   c->cfg.q_min[j], c->cfg.q_max[j], pose[i][j], why,
					   sizeof(why)) == 0)
				continue;
			fail(c, out, HC_FAULT_UNREACHABLE,
			     "the %s of axis %s is outside the joint limits: %s; no move was asked "
			     "for",
			     move_what[kind[i]], hc_axis_name(axis), why);
			return 0;
		}
	return 1;
}

static void on_planned(struct hc_cycle *c, const struct hc_cycle_event *ev,
		       struct hc_cycle_actions *out)
{
	int i;

	if (!ev->u.planned.ok) {
		fail(c, out, HC_FAULT_PLAN, "planning failed: %s", ev->msg);
		return;
	}
	for (i = 0; i < c->n_axes; i++) {
		int a = c->axis_list[i];
		const struct hc_cycle_axis_plan *p = &ev->u.planned.axis[a];
		if (!p->reachable) {
			fail(c, out, HC_FAULT_UNREACHABLE, "axis %s is unreachable: %s",
			     hc_axis_name(a), p->reason);
			return;
		}
		if (!plan_finite(c, p)) {
			fail(c, out, HC_FAULT_PLAN, "the plan of axis %s has non-finite joints",
			     hc_axis_name(a));
			return;
		}
		if (!plan_within_limits(c, a, p, out))
			return;
		c->rec.plan[a] = *p;
	}
	start_axis(c, out); /* its first arm makes the plan timeout stale */
}

static void on_confirm(struct hc_cycle *c, const struct hc_cycle_event *ev,
		       struct hc_cycle_actions *out)
{
	double ratio, dist;
	int j;

	if (c->state != HC_CS_WAIT_CONFIRM) {
		reply(out, ev->u.command.request_id, 0,
		      "no manual step is waiting for a confirm (%s)",
		      hc_cycle_state_name(c->state));
		return;
	}
	j = worst_joint(c, c->target, c->cfg.manual_tol_rad, c->cfg.manual_tol_m, &ratio, &dist);
	if (j < 0) {
		reply(out, ev->u.command.request_id, 0,
		      "not confirmed: the encoders give no valid position");
		return;
	}
	if (ratio > 1) {
		char d[64];
		describe_joint(c, j, dist, d, sizeof(d));
		reply(out, ev->u.command.request_id, 0,
		      "not confirmed: %s from the target (tolerance %g %s)", d,
		      joint_prismatic(c, j) ? c->cfg.manual_tol_m * 1e3
					    : c->cfg.manual_tol_rad / DEG,
		      joint_prismatic(c, j) ? "mm" : "deg");
		return;
	}
	reply(out, ev->u.command.request_id, 1, "confirmed");
	move_done(c, out);
}

static void on_joints(struct hc_cycle *c, const struct hc_cycle_event *ev,
		      struct hc_cycle_actions *out)
{
	double ratio, dist;
	int j, n = ev->u.joints.n < HC_MAX_JOINTS ? ev->u.joints.n : HC_MAX_JOINTS;

	c->have_joints = 1;
	c->valid_mask = ev->u.joints.valid_mask & ((n >= 32 ? 0u : 1u << n) - 1u);
	for (j = 0; j < n; j++) {
		c->q[j] = ev->u.joints.q[j];
		c->qd[j] = ev->u.joints.qd[j];
		if (!isfinite(c->q[j]) || !isfinite(c->qd[j]))
			c->valid_mask &= ~(1u << j);
	}

	if (c->state == HC_CS_SETTLING) {
		int ok =
		    worst_joint(c, c->target, c->cfg.tol_rad, c->cfg.tol_m, &ratio, &dist) >= 0 &&
		    ratio <= 1;
		for (j = 0; ok && j < c->cfg.n_joints; j++)
			if ((c->cfg.encoder_mask >> j) & 1u)
				ok = fabs(c->qd[j]) <=
				     (joint_prismatic(c, j) ? c->cfg.speed_m : c->cfg.speed_rad);
		if (!ok) {
			c->settle_since = -1;
			return;
		}
		if (c->settle_since < 0) {
			c->settle_since = ev->now_ns;
			probe_early(c, out);
		}
		if (ev->now_ns - c->settle_since >= c->cfg.settle_ns) {
			/* where settling went: the arm coming to rest after its done, as the
			 * encoders saw it, and how far past the window the snapshot that ended
			 * it came (the judgement's granularity, one SYNC at most) */
			c->rec.n_settles++;
			c->rec.settle_rest_ns += c->settle_since - c->settle_enter;
			c->rec.settle_late_ns += ev->now_ns - c->settle_since - c->cfg.settle_ns;
			settled(c, out);
		}
	} else if (c->state == HC_CS_READING) {
		j = worst_joint(c, c->q_read_start, c->cfg.tol_rad, c->cfg.tol_m, &ratio, &dist);
		if (j < 0) {
			fail(c, out, HC_FAULT_ENCODER, "the encoders became invalid while reading");
		} else if (ratio > 1) {
			char d[64];
			describe_joint(c, j, dist, d, sizeof(d));
			fail(c, out, HC_FAULT_MOVED_DURING_READ,
			     "the robot moved while the sensor was read: %s away", d);
		}
	}
}

static void on_reading(struct hc_cycle *c, const struct hc_cycle_event *ev,
		       struct hc_cycle_actions *out)
{
	int axis = cur_axis(c);
	struct hc_cycle_reading *r;
	const char *why = NULL;
	char buf[HC_CYCLE_MSG_MAX];
	int j;

	if (c->state != HC_CS_READING || ev->u.reading.id != c->io_id)
		return;
	if (!ev->u.reading.ok) {
		why = ev->msg[0] ? ev->msg : "the sensor failed";
	} else if (!isfinite(ev->u.reading.value) || !(ev->u.reading.spread >= 0)) {
		why = "the sensor gave a non-finite value";
	} else if (ev->u.reading.spread > c->cfg.max_spread) {
		snprintf(buf, sizeof(buf), "the samples spread %.2f um, more than %.2f um",
			 ev->u.reading.spread * 1e6, c->cfg.max_spread * 1e6);
		why = buf;
	}
	if (why) {
		if (c->attempts++ < c->cfg.read_retries) {
			struct hc_cycle_action *a = push(out, HC_ACT_SAMPLE, axis);
			if (a) {
				a->u.sample.id = ++c->io_id;
				a->u.sample.n = c->cfg.samples;
			}
			setmsg(c, "reading again (%d of %d): %s", c->attempts, c->cfg.read_retries,
			       why);
			arm(c, out, c->cfg.read_timeout_ns);
			return;
		}
		fail(c, out, HC_FAULT_READ, "axis %s pair %d reading %d rejected: %s",
		     hc_axis_name(axis), c->pair + 1, c->side + 1, why);
		return;
	}
	r = &c->rec.reading[axis][c->pair][c->side];
	r->value = ev->u.reading.value;
	r->spread = ev->u.reading.spread;
	r->n_samples = ev->u.reading.n;
	r->t_ns = ev->now_ns;
	for (j = 0; j < c->cfg.n_joints; j++)
		r->q[j] = c->q_read_start[j] + joint_diff(c, j, c->q[j], c->q_read_start[j]) / 2;
	if (c->cfg.has_probe[axis])
		probe(c, out, 0);
	else
		after_read(c, out);
}

static void on_probe(struct hc_cycle *c, const struct hc_cycle_event *ev,
		     struct hc_cycle_actions *out)
{
	if (ev->u.probe.id != c->io_id)
		return;
	if (c->state == HC_CS_ABORTING) {
		if (ev->u.probe.ok && !ev->u.probe.extended) {
			c->probe_out = 0;
		} else {
			size_t n = strlen(c->msg);
			snprintf(c->msg + n, sizeof(c->msg) - n, "; probe retraction failed");
		}
		go_idle(c, out);
		return;
	}
	if (c->state == HC_CS_SETTLING && c->early_probe == 1) {
		if (!ev->u.probe.ok || !ev->u.probe.extended)
			fail(c, out, HC_FAULT_PROBE, "the probe of axis %s did not extend: %s",
			     hc_axis_name(cur_axis(c)), ev->msg[0] ? ev->msg : "no reason given");
		else
			c->early_probe = 2; /* the settle window still decides when to read */
		return;
	}
	if (c->state == HC_CS_EXTENDING) {
		if (!ev->u.probe.ok || !ev->u.probe.extended)
			fail(c, out, HC_FAULT_PROBE, "the probe of axis %s did not extend: %s",
			     hc_axis_name(cur_axis(c)), ev->msg[0] ? ev->msg : "no reason given");
		else
			start_read(c, out);
	} else if (c->state == HC_CS_RETRACTING && c->pre_retract) {
		if (!ev->u.probe.ok || ev->u.probe.extended) {
			fail(c, out, HC_FAULT_PROBE,
			     "the probe of axis %s (%s) did not retract: %s",
			     hc_axis_name(c->probe_axis), c->pre_why,
			     ev->msg[0] ? ev->msg : "no reason given");
		} else {
			c->probe_out = 0;
			c->pre_retract = 0;
			if (!pre_retract_next(c, out))
				start_planning(c, out);
		}
	} else if (c->state == HC_CS_RETRACTING) {
		if (!ev->u.probe.ok || ev->u.probe.extended) {
			fail(c, out, HC_FAULT_PROBE, "the probe of axis %s did not retract: %s",
			     hc_axis_name(cur_axis(c)), ev->msg[0] ? ev->msg : "no reason given");
		} else {
			c->probe_out = 0;
			after_read(c, out);
		}
	}
}

static void on_timeout(struct hc_cycle *c, const struct hc_cycle_event *ev,
		       struct hc_cycle_actions *out)
{
	const char *ax = hc_axis_name(cur_axis(c));
	double ratio, dist;
	char d[64];
	int j;

	if (ev->u.timeout.token != c->token)
		return;
	switch (c->state) {
	case HC_CS_IDLE:
		return;
	case HC_CS_PLANNING:
		fail(c, out, HC_FAULT_PLAN, "the planner did not answer in %.1f s",
		     c->cfg.plan_timeout_ns / 1e9);
		return;
	case HC_CS_MOVING:
		fail(c, out, HC_FAULT_MOVE_TIMEOUT,
		     "move %u (axis %s) not done in %.1f s: the controller did not answer", c->seq,
		     ax, c->cfg.move_timeout_ns / 1e9);
		return;
	case HC_CS_WAIT_CONFIRM:
		fail(c, out, HC_FAULT_MOVE_TIMEOUT, "no confirm from the operator in %.1f s",
		     c->cfg.confirm_timeout_ns / 1e9);
		return;
	case HC_CS_SETTLING:
		j = worst_joint(c, c->target, c->cfg.tol_rad, c->cfg.tol_m, &ratio, &dist);
		if (j < 0)
			snprintf(d, sizeof(d), "the encoders give no valid position");
		else
			describe_joint(c, j, dist, d, sizeof(d));
		fail(c, out, HC_FAULT_SETTLE_TIMEOUT,
		     "the robot did not settle at the %s of axis %s in %.1f s (%s from the "
		     "target)",
		     move_what[c->move_kind], ax, c->cfg.settle_timeout_ns / 1e9, d);
		return;
	case HC_CS_EXTENDING:
	case HC_CS_RETRACTING:
		fail(c, out, HC_FAULT_PROBE, "the probe of axis %s did not answer in %.1f s",
		     c->pre_retract ? hc_axis_name(c->probe_axis) : ax,
		     c->cfg.probe_timeout_ns / 1e9);
		return;
	case HC_CS_READING:
		fail(c, out, HC_FAULT_READ, "the sensor of axis %s did not answer in %.1f s", ax,
		     c->cfg.read_timeout_ns / 1e9);
		return;
	case HC_CS_COMPUTING:
		fail(c, out, HC_FAULT_COMPUTE, "computing did not finish in %.1f s",
		     c->cfg.compute_timeout_ns / 1e9);
		return;
	case HC_CS_STORING:
		fail(c, out, HC_FAULT_STORE, "storing did not finish in %.1f s",
		     c->cfg.compute_timeout_ns / 1e9);
		return;
	case HC_CS_ABORTING: {
		size_t n = strlen(c->msg);
		snprintf(c->msg + n, sizeof(c->msg) - n, "; probe retraction unconfirmed");
		go_idle(c, out);
		return;
	}
	case HC_CS_COUNT:
		break;
	}
}

int hc_cycle_step(struct hc_cycle *c, const struct hc_cycle_event *ev, struct hc_cycle_actions *out)
{
	struct hc_cycle_status before, after;
	enum hc_cycle_state s0 = c->state;

	out->n = 0;
	c->now_ns = ev->now_ns;
	hc_cycle_get_status(c, &before);
	switch (ev->type) {
	case HC_EV_START:
		on_start(c, ev, out);
		break;
	case HC_EV_ABORT:
		if (c->state == HC_CS_IDLE)
			reply(out, ev->u.command.request_id, 0, "no calibration is running");
		else if (c->state == HC_CS_ABORTING)
			reply(out, ev->u.command.request_id, 0, "already aborting");
		else {
			reply(out, ev->u.command.request_id, 1, "aborting");
			fail(c, out, HC_FAULT_ABORTED, "aborted by request (%s)",
			     hc_cycle_state_name(c->state));
		}
		break;
	case HC_EV_CONFIRM:
		on_confirm(c, ev, out);
		break;
	case HC_EV_PLANNED:
		if (c->state == HC_CS_PLANNING)
			on_planned(c, ev, out);
		break;
	case HC_EV_MOVE_STATUS:
		if (c->state != HC_CS_MOVING || ev->u.move.seq != c->seq)
			break;
		if (ev->u.move.status == HC_MOVE_DONE)
			move_done(c, out);
		else if (ev->u.move.status == HC_MOVE_FAILED)
			fail(c, out, HC_FAULT_MOVE_FAILED, "move %u failed: %s", c->seq,
			     ev->msg[0] ? ev->msg : "no reason given");
		break;
	case HC_EV_JOINTS:
		on_joints(c, ev, out);
		break;
	case HC_EV_PROBE_DONE:
		on_probe(c, ev, out);
		break;
	case HC_EV_READING:
		on_reading(c, ev, out);
		break;
	case HC_EV_TIMEOUT:
		on_timeout(c, ev, out);
		break;
	case HC_EV_COMPUTED:
		if (c->state != HC_CS_COMPUTING)
			break;
		if (!ev->u.done.ok) {
			fail(c, out, HC_FAULT_COMPUTE, "the evaluation refused the readings: %s",
			     ev->msg);
			break;
		}
		c->state = HC_CS_STORING;
		c->rec.finished_ns = ev->now_ns;
		setmsg(c, "storing the result");
		push(out, HC_ACT_PUBLISH_RESULT, -1);
		push(out, HC_ACT_STORE, -1);
		arm(c, out, c->cfg.compute_timeout_ns);
		break;
	case HC_EV_STORED:
		if (c->state != HC_CS_STORING)
			break;
		if (!ev->u.done.ok) {
			fail(c, out, HC_FAULT_STORE, "the result was published but not stored: %s",
			     ev->msg);
			break;
		}
		go_idle(c, out);
		c->last_ok = 1;
		c->fault = HC_FAULT_NONE;
		setmsg(c, "calibration done: %s", ev->msg[0] ? ev->msg : "result stored");
		break;
	case HC_EV_FAULT:
		if (c->state == HC_CS_IDLE || c->state == HC_CS_ABORTING)
			break;
		if (ev->u.fault.code <= HC_FAULT_NONE || ev->u.fault.code >= HC_FAULT_COUNT)
			fail(c, out, HC_FAULT_INTERNAL, "%s", ev->msg);
		else
			fail(c, out, ev->u.fault.code, "%s", ev->msg);
		break;
	case HC_EV_COUNT:
		break;
	}
	hc_cycle_get_status(c, &after);
	if (memcmp(&before, &after, sizeof(before)) != 0)
		push(out, HC_ACT_STATUS, -1);
	return c->state != s0;
}
