/* The measurement cycle's state machine: every transition, driven by events written here and
 * checked through the actions it returns. No threads, sockets or clocks. */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hc_cycle.h"

#define DEG (M_PI / 180.0)
#define MS  1000000LL

static struct hc_cycle_cfg base_cfg(void)
{
	struct hc_cycle_cfg c;

	memset(&c, 0, sizeof(c));
	c.motion = HC_MOTION_LCM;
	c.mode = HC_EVAL_HOLD;
	c.repeats = 2;
	c.samples = 8;
	c.read_retries = 1;
	c.max_spread = 5e-6;
	c.tol_rad = 0.01 * DEG;
	c.tol_m = 1e-5;
	c.speed_rad = 0.05 * DEG;
	c.speed_m = 5e-5;
	c.settle_ns = 300 * MS;
	c.manual_tol_rad = 0.05 * DEG;
	c.manual_tol_m = 5e-5;
	c.plan_timeout_ns = 30000 * MS;
	c.move_timeout_ns = 60000 * MS;
	c.settle_timeout_ns = 20000 * MS;
	c.confirm_timeout_ns = 600000 * MS;
	c.probe_timeout_ns = 5000 * MS;
	c.read_timeout_ns = 10000 * MS;
	c.compute_timeout_ns = 10000 * MS;
	c.has_probe[HC_AXIS_X] = 1;
	c.n_joints = 4;
	c.prismatic_mask = 1u; /* q1 */
	c.encoder_mask = 0xfu;
	/* q1 prismatic 0..0.3 m; q2, q3 +-150 deg; q4 +-360 deg */
	snprintf(c.joint_name[0], sizeof(c.joint_name[0]), "q1");
	snprintf(c.joint_name[1], sizeof(c.joint_name[1]), "q2");
	snprintf(c.joint_name[2], sizeof(c.joint_name[2]), "q3");
	snprintf(c.joint_name[3], sizeof(c.joint_name[3]), "q4");
	c.q_min[0] = 0, c.q_max[0] = 0.3;
	c.q_min[1] = c.q_min[2] = -150 * DEG, c.q_max[1] = c.q_max[2] = 150 * DEG;
	c.q_min[3] = -360 * DEG, c.q_max[3] = 360 * DEG;
	return c;
}

/* The limits base_cfg() gives: every move any test sees must lie inside them. */
static void assert_within_base_limits(const struct hc_cycle_action *a)
{
	struct hc_cycle_cfg c = base_cfg();
	int j;

	ck_assert_int_eq(a->u.move.n, c.n_joints);
	for (j = 0; j < a->u.move.n; j++)
		ck_assert_msg(a->u.move.q[j] >= c.q_min[j] && a->u.move.q[j] <= c.q_max[j],
			      "move %u: %s = %g outside %g..%g", a->u.move.seq, c.joint_name[j],
			      a->u.move.q[j], c.q_min[j], c.q_max[j]);
}

/* The runner, simulated: it keeps what the cycle asked for and answers on request. */
struct sim {
	struct hc_cycle *c;
	int64_t now;
	double q[HC_MAX_JOINTS], qd[HC_MAX_JOINTS];
	unsigned valid;
	/* outstanding requests */
	int plan, compute, store, sample, probe, move;
	unsigned plan_axes;
	uint32_t sample_id, probe_id, token;
	int probe_extend, timer_armed;
	int64_t timer_timeout;
	struct hc_cycle_action last_move;
	int n_stop, n_status, n_publish;
	/* replies */
	int replies, reply_ok;
	char reply_msg[HC_CYCLE_MSG_MAX];
	char trace[8192];
};

static void trace(struct sim *s, const char *t)
{
	size_t n = strlen(s->trace);
	snprintf(s->trace + n, sizeof(s->trace) - n, "%s%s", n ? " " : "", t);
}

static void process(struct sim *s, const struct hc_cycle_actions *out)
{
	static const char *const kinds[] = {"approach", "station", "turn", "depart"};
	char buf[64];
	int i;

	ck_assert_int_le(out->n, HC_CYCLE_MAX_ACTIONS);
	for (i = 0; i < out->n; i++) {
		const struct hc_cycle_action *a = &out->a[i];
		switch (a->type) {
		case HC_ACT_REPLY:
			s->replies++;
			s->reply_ok = a->u.reply.ok;
			snprintf(s->reply_msg, sizeof(s->reply_msg), "%s", a->msg);
			break;
		case HC_ACT_STATUS:
			s->n_status++;
			break;
		case HC_ACT_PLAN:
			s->plan = 1;
			s->plan_axes = a->u.plan.axes;
			trace(s, "plan");
			break;
		case HC_ACT_MOVE:
			assert_within_base_limits(a);
			s->move = 1;
			s->last_move = *a;
			snprintf(buf, sizeof(buf), "%s:%s", kinds[a->u.move.kind],
				 hc_axis_name(a->axis));
			trace(s, buf);
			break;
		case HC_ACT_STOP_MOTION:
			s->n_stop++;
			s->move = 0;
			trace(s, "stop");
			break;
		case HC_ACT_PROBE:
			s->probe = 1;
			s->probe_id = a->u.probe.id;
			s->probe_extend = a->u.probe.extend;
			trace(s, a->u.probe.extend ? "extend" : "retract");
			break;
		case HC_ACT_SAMPLE:
			s->sample = 1;
			s->sample_id = a->u.sample.id;
			ck_assert_int_eq(a->u.sample.n, 8);
			trace(s, "read");
			break;
		case HC_ACT_TIMER:
			s->timer_armed = 1;
			s->token = a->u.timer.token;
			s->timer_timeout = a->u.timer.timeout_ns;
			break;
		case HC_ACT_TIMER_CANCEL:
			s->timer_armed = 0;
			break;
		case HC_ACT_COMPUTE:
			s->compute = 1;
			trace(s, "compute");
			break;
		case HC_ACT_PUBLISH_RESULT:
			s->n_publish++;
			trace(s, "publish");
			break;
		case HC_ACT_STORE:
			s->store = 1;
			trace(s, "store");
			break;
		case HC_ACT_COUNT:
			ck_abort_msg("bad action");
		}
	}
}

static int feed(struct sim *s, struct hc_cycle_event *ev)
{
	struct hc_cycle_actions out;
	int changed;

	ev->now_ns = s->now;
	changed = hc_cycle_step(s->c, ev, &out);
	process(s, &out);
	return changed;
}

static void joints(struct sim *s)
{
	struct hc_cycle_event ev = {.type = HC_EV_JOINTS};

	ev.u.joints.n = 4;
	ev.u.joints.valid_mask = s->valid;
	memcpy(ev.u.joints.q, s->q, sizeof(s->q));
	memcpy(ev.u.joints.qd, s->qd, sizeof(s->qd));
	feed(s, &ev);
}

static enum hc_cycle_state state(const struct sim *s)
{
	struct hc_cycle_status st;
	hc_cycle_get_status(s->c, &st);
	return st.state;
}

static struct hc_cycle_status status(const struct sim *s)
{
	struct hc_cycle_status st;
	hc_cycle_get_status(s->c, &st);
	return st;
}

static void sim_init(struct sim *s, const struct hc_cycle_cfg *cfg)
{
	struct hc_error err;

	memset(s, 0, sizeof(*s));
	hc_error_clear(&err);
	s->c = hc_cycle_create(cfg, &err);
	ck_assert_msg(s->c != NULL, "%s", err.msg);
	s->now = 1000 * MS;
	s->valid = 0xf;
	s->q[0] = 0.1, s->q[1] = 0.2, s->q[2] = 0.3, s->q[3] = 0.4;
	joints(s);
}

static void start(struct sim *s, unsigned axes, int repeats, int mode, int64_t id)
{
	struct hc_cycle_event ev = {.type = HC_EV_START};

	ev.u.start.axes = axes;
	ev.u.start.repeats = repeats;
	ev.u.start.mode = mode;
	ev.u.start.request_id = id;
	feed(s, &ev);
}

static void command(struct sim *s, enum hc_cycle_event_type t, int64_t id)
{
	struct hc_cycle_event ev = {.type = t};
	ev.u.command.request_id = id;
	feed(s, &ev);
}

/* the station sensitivities every plan carries (none unless a test sets them) */
static struct hc_eval_station plan_station;

static struct hc_cycle_axis_plan plan_of(int axis)
{
	struct hc_cycle_axis_plan p;
	int j;

	memset(&p, 0, sizeof(p));
	p.station = plan_station;
	p.reachable = 1;
	p.station_s = 0.4995;
	for (j = 0; j < 4; j++) {
		p.q_approach[j] = 0.01 * (axis + 1) + 0.1 * j;
		p.q_station[0][j] = 0.02 * (axis + 1) + 0.1 * j;
		p.q_station[1][j] = p.q_station[0][j] + (j == 3 ? M_PI : 0);
	}
	return p;
}

static void answer_plan(struct sim *s)
{
	struct hc_cycle_event ev = {.type = HC_EV_PLANNED};

	ck_assert(s->plan);
	s->plan = 0;
	ev.u.planned.ok = 1;
	ev.u.planned.axis[0] = plan_of(0);
	ev.u.planned.axis[1] = plan_of(1);
	feed(s, &ev);
}

static void move_status(struct sim *s, uint32_t seq, enum hc_move_status st, const char *msg)
{
	struct hc_cycle_event ev = {.type = HC_EV_MOVE_STATUS};
	ev.u.move.seq = seq;
	ev.u.move.status = st;
	snprintf(ev.msg, sizeof(ev.msg), "%s", msg);
	feed(s, &ev);
}

/* The robot arrives at the target of the last move request. */
static void arrive(struct sim *s)
{
	memcpy(s->q, s->last_move.u.move.q, sizeof(s->q));
	memset(s->qd, 0, sizeof(s->qd));
}

static void answer_move(struct sim *s)
{
	uint32_t seq = s->last_move.u.move.seq;

	ck_assert(s->move);
	s->move = 0;
	move_status(s, seq, HC_MOVE_ACCEPTED, "");
	ck_assert_int_eq(state(s), HC_CS_MOVING);
	move_status(s, seq, HC_MOVE_MOVING, "");
	arrive(s);
	joints(s);
	move_status(s, seq, HC_MOVE_DONE, "");
}

/* Feed encoder snapshots every 20 ms until the state leaves settling (at most max_ms). */
static void settle(struct sim *s, int max_ms)
{
	int t;

	for (t = 0; t <= max_ms && state(s) == HC_CS_SETTLING; t += 20) {
		s->now += 20 * MS;
		joints(s);
	}
}

static void answer_probe(struct sim *s, int ok)
{
	struct hc_cycle_event ev = {.type = HC_EV_PROBE_DONE};
	ck_assert(s->probe);
	s->probe = 0;
	ev.u.probe.id = s->probe_id;
	ev.u.probe.ok = ok;
	ev.u.probe.extended = ok ? s->probe_extend : !s->probe_extend;
	feed(s, &ev);
}

/* how far the readings' half-sum walks from pair to pair (the registration's scatter) */
static double pair_step = 1e-5;

static double value_for(int axis, int pair, int side)
{
	return 0.001 * (axis + 1) + pair_step * pair + (side ? -0.03 : 0.03);
}

static void answer_sample(struct sim *s, int ok, double spread)
{
	struct hc_cycle_event ev = {.type = HC_EV_READING};
	struct hc_cycle_status st = status(s);

	ck_assert(s->sample);
	s->sample = 0;
	ev.u.reading.id = s->sample_id;
	ev.u.reading.ok = ok;
	ev.u.reading.value = value_for(st.axis, st.pair - 1, st.side);
	ev.u.reading.spread = spread;
	ev.u.reading.n = 8;
	if (!ok)
		snprintf(ev.msg, sizeof(ev.msg), "out of stroke");
	feed(s, &ev);
}

static void answer_done(struct sim *s, enum hc_cycle_event_type t, int ok, const char *msg)
{
	struct hc_cycle_event ev = {.type = t};
	ev.u.done.ok = ok;
	snprintf(ev.msg, sizeof(ev.msg), "%s", msg);
	feed(s, &ev);
}

static void timeout(struct sim *s, uint32_t token)
{
	struct hc_cycle_event ev = {.type = HC_EV_TIMEOUT};
	ev.u.timeout.token = token;
	feed(s, &ev);
}

/* Answer everything the cycle asks until it is idle (manual moves: jog and confirm). */
static void run_to_idle(struct sim *s)
{
	int guard;

	for (guard = 0; guard < 1000 && state(s) != HC_CS_IDLE; guard++) {
		switch (state(s)) {
		case HC_CS_PLANNING:
			answer_plan(s);
			break;
		case HC_CS_MOVING:
			answer_move(s);
			break;
		case HC_CS_WAIT_CONFIRM:
			s->move = 0;
			arrive(s);
			joints(s);
			command(s, HC_EV_CONFIRM, 7);
			ck_assert_msg(s->reply_ok, "%s", s->reply_msg);
			break;
		case HC_CS_SETTLING:
			settle(s, 2000);
			break;
		case HC_CS_EXTENDING:
		case HC_CS_RETRACTING:
		case HC_CS_ABORTING:
			answer_probe(s, 1);
			break;
		case HC_CS_READING:
			answer_sample(s, 1, 1e-6);
			break;
		case HC_CS_COMPUTING:
			ck_assert(s->compute);
			s->compute = 0;
			answer_done(s, HC_EV_COMPUTED, 1, "");
			break;
		case HC_CS_STORING:
			ck_assert(s->store);
			s->store = 0;
			answer_done(s, HC_EV_STORED, 1, "id 42");
			break;
		default:
			ck_abort_msg("stuck in %s", hc_cycle_state_name(state(s)));
		}
	}
	ck_assert_int_eq(state(s), HC_CS_IDLE);
}

START_TEST(hold_two_axes)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct sim s;
	const struct hc_cycle_record *r;
	struct hc_cycle_status st;
	int a, k, side;

	sim_init(&s, &cfg);
	start(&s, 0, 0, -1, 11);
	ck_assert(s.reply_ok);
	ck_assert_int_eq(state(&s), HC_CS_PLANNING);
	ck_assert_uint_eq(s.plan_axes, HC_AXES_ALL);
	run_to_idle(&s);
	ck_assert_str_eq(s.trace,
			 "plan approach:x station:x extend read retract turn:x extend read "
			 "retract turn:x extend read retract turn:x extend read retract depart:x "
			 "approach:y station:y read turn:y read turn:y read turn:y read depart:y "
			 "compute publish store");
	st = status(&s);
	ck_assert(st.last_ok);
	ck_assert_int_eq(st.fault, HC_FAULT_NONE);
	ck_assert_double_eq(st.progress, 1.0);
	ck_assert_int_eq(st.readings_done, 8);
	ck_assert_ptr_nonnull(strstr(st.msg, "id 42"));
	ck_assert(!s.timer_armed);
	r = hc_cycle_record(s.c);
	ck_assert_int_eq(r->request_id, 11);
	ck_assert_int_eq(r->repeats, 2);
	/* 12 settles; each window opened on the first snapshot after the done (20 ms later) and
	 * closed on the snapshot 300 ms after that */
	ck_assert_int_eq(r->n_settles, 12);
	ck_assert_int_eq(r->settle_rest_ns, 12 * 20 * MS);
	ck_assert_int_eq(r->settle_late_ns, 0);
	for (a = 0; a < 2; a++) {
		ck_assert_int_eq(r->n_pairs[a], 2);
		for (k = 0; k < 2; k++)
			for (side = 0; side < 2; side++) {
				const struct hc_cycle_reading *rd = &r->reading[a][k][side];
				ck_assert_double_eq(rd->value, value_for(a, k, side));
				ck_assert_double_eq_tol(rd->q[3], plan_of(a).q_station[side][3],
							1e-12);
			}
	}
	/* the next calibration runs without a restart */
	memset(s.trace, 0, sizeof(s.trace));
	start(&s, HC_AXIS_MASK(HC_AXIS_Y), 1, HC_EVAL_HOLD, 12);
	ck_assert(s.reply_ok);
	run_to_idle(&s);
	ck_assert_str_eq(s.trace, "plan approach:y station:y read turn:y read depart:y compute "
				  "publish store");
	hc_cycle_destroy(s.c);
}
END_TEST

START_TEST(reapproach_mode)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct sim s;

	cfg.has_probe[0] = 0;
	sim_init(&s, &cfg);
	start(&s, HC_AXIS_MASK(HC_AXIS_X), 2, HC_EVAL_REAPPROACH, 1);
	ck_assert(s.reply_ok);
	ck_assert_ptr_nonnull(strstr(s.reply_msg, "reapproach"));
	run_to_idle(&s);
	ck_assert_str_eq(s.trace, "plan approach:x station:x read approach:x turn:x read "
				  "approach:x station:x read approach:x turn:x read depart:x "
				  "compute publish store");
	ck_assert_int_eq(hc_cycle_record(s.c)->mode, HC_EVAL_REAPPROACH);
	hc_cycle_destroy(s.c);
}
END_TEST

START_TEST(manual_mode)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct sim s;
	int replies;

	cfg.motion = HC_MOTION_MANUAL;
	sim_init(&s, &cfg);
	start(&s, HC_AXIS_MASK(HC_AXIS_X), 1, -1, 1);
	answer_plan(&s);
	ck_assert_int_eq(state(&s), HC_CS_WAIT_CONFIRM);
	ck_assert(s.last_move.u.move.manual);
	ck_assert_ptr_nonnull(strstr(s.last_move.msg, "jog"));
	ck_assert_int_eq(s.timer_timeout, cfg.confirm_timeout_ns);
	/* move status has no say in manual mode */
	move_status(&s, s.last_move.u.move.seq, HC_MOVE_DONE, "");
	ck_assert_int_eq(state(&s), HC_CS_WAIT_CONFIRM);
	/* far from the target: refused with the joint and the distance */
	replies = s.replies;
	command(&s, HC_EV_CONFIRM, 5);
	ck_assert_int_eq(s.replies, replies + 1);
	ck_assert(!s.reply_ok);
	ck_assert_msg(strstr(s.reply_msg, "from the target") != NULL, "%s", s.reply_msg);
	ck_assert_int_eq(state(&s), HC_CS_WAIT_CONFIRM);
	/* just outside the tolerance on joint 3 */
	arrive(&s);
	s.q[2] += 0.06 * DEG;
	joints(&s);
	command(&s, HC_EV_CONFIRM, 6);
	ck_assert(!s.reply_ok);
	ck_assert_msg(strstr(s.reply_msg, "joint 3 is 0.06") != NULL, "%s", s.reply_msg);
	/* an invalid encoder: refused */
	arrive(&s);
	s.valid = 0x7;
	joints(&s);
	command(&s, HC_EV_CONFIRM, 6);
	ck_assert(!s.reply_ok);
	ck_assert_ptr_nonnull(strstr(s.reply_msg, "no valid position"));
	s.valid = 0xf;
	/* within: accepted, and the next manual step is the station */
	arrive(&s);
	s.q[2] += 0.04 * DEG;
	joints(&s);
	command(&s, HC_EV_CONFIRM, 7);
	ck_assert_msg(s.reply_ok, "%s", s.reply_msg);
	ck_assert_int_eq(state(&s), HC_CS_WAIT_CONFIRM);
	ck_assert_int_eq(s.last_move.u.move.kind, HC_MOVE_STATION);
	run_to_idle(&s);
	ck_assert_str_eq(s.trace, "plan approach:x station:x extend read retract turn:x extend "
				  "read retract depart:x compute publish store");
	ck_assert(status(&s).last_ok);
	hc_cycle_destroy(s.c);
}
END_TEST

START_TEST(commands_rejected)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct sim s;
	struct hc_cycle_event ev;

	sim_init(&s, &cfg);
	command(&s, HC_EV_ABORT, 1);
	ck_assert(!s.reply_ok);
	ck_assert_str_eq(s.reply_msg, "no calibration is running");
	command(&s, HC_EV_CONFIRM, 2);
	ck_assert(!s.reply_ok);
	ck_assert_ptr_nonnull(strstr(s.reply_msg, "no manual step is waiting"));
	start(&s, 0x4, 0, -1, 3);
	ck_assert(!s.reply_ok);
	ck_assert_ptr_nonnull(strstr(s.reply_msg, "unknown axes"));
	start(&s, 0, HC_EVAL_MAX_PAIRS + 1, -1, 3);
	ck_assert(!s.reply_ok);
	ck_assert_ptr_nonnull(strstr(s.reply_msg, "repeats"));
	start(&s, 0, -2, -1, 3);
	ck_assert(!s.reply_ok);
	start(&s, 0, 0, 7, 3);
	ck_assert(!s.reply_ok);
	ck_assert_ptr_nonnull(strstr(s.reply_msg, "measuring mode"));
	ck_assert_int_eq(state(&s), HC_CS_IDLE);

	start(&s, 0, 0, -1, 4);
	ck_assert(s.reply_ok);
	start(&s, 0, 0, -1, 5);
	ck_assert(!s.reply_ok);
	ck_assert_ptr_nonnull(strstr(s.reply_msg, "already running (planning)"));
	command(&s, HC_EV_CONFIRM, 6); /* lcm mode: no manual step ever */
	ck_assert(!s.reply_ok);
	ck_assert_int_eq(state(&s), HC_CS_PLANNING);
	ck_assert_int_eq(status(&s).request_id, 4);
	{
		struct hc_error err;
		hc_error_clear(&err);
		ck_assert_int_eq(hc_cycle_reconfigure(s.c, &cfg, &err), -EBUSY);
	}
	/* a fault reported by the runner while idle changes nothing */
	command(&s, HC_EV_ABORT, 8);
	ck_assert(s.reply_ok);
	memset(&ev, 0, sizeof(ev));
	ev.type = HC_EV_FAULT;
	ev.u.fault.code = HC_FAULT_ENCODER;
	ck_assert_int_eq(feed(&s, &ev), 0);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_ABORTED);
	hc_cycle_destroy(s.c);
}
END_TEST

START_TEST(start_needs_encoders)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct hc_error err;
	struct sim s;

	memset(&s, 0, sizeof(s));
	hc_error_clear(&err);
	s.c = hc_cycle_create(&cfg, &err);
	start(&s, 0, 0, -1, 1);
	ck_assert(!s.reply_ok);
	ck_assert_ptr_nonnull(strstr(s.reply_msg, "encoders have not answered"));
	s.valid = 0xd; /* joint 2 invalid */
	joints(&s);
	start(&s, 0, 0, -1, 1);
	ck_assert(!s.reply_ok);
	/* a joint without an encoder is not asked for */
	cfg.encoder_mask = 0xd;
	ck_assert_int_eq(hc_cycle_reconfigure(s.c, &cfg, &err), 0);
	start(&s, 0, 0, -1, 1);
	ck_assert(s.reply_ok);
	hc_cycle_destroy(s.c);
}
END_TEST

/* Drive a fresh two-axis hold cycle up to the given state (x has a probe). */
static void drive_to(struct sim *s, enum hc_cycle_state target)
{
	int guard;

	start(s, 0, 0, -1, 1);
	for (guard = 0; guard < 100 && state(s) != target; guard++) {
		switch (state(s)) {
		case HC_CS_PLANNING:
			answer_plan(s);
			break;
		case HC_CS_MOVING:
			answer_move(s);
			break;
		case HC_CS_SETTLING:
			settle(s, 2000);
			break;
		case HC_CS_EXTENDING:
		case HC_CS_RETRACTING:
			answer_probe(s, 1);
			break;
		case HC_CS_READING:
			answer_sample(s, 1, 0);
			break;
		case HC_CS_COMPUTING:
			s->compute = 0;
			answer_done(s, HC_EV_COMPUTED, 1, "");
			break;
		default:
			ck_abort_msg("stuck in %s", hc_cycle_state_name(state(s)));
		}
	}
	ck_assert_int_eq(state(s), target);
}

START_TEST(abort_everywhere)
{
	static const enum hc_cycle_state states[] = {
	    HC_CS_PLANNING, HC_CS_MOVING,     HC_CS_SETTLING,  HC_CS_EXTENDING,
	    HC_CS_READING,  HC_CS_RETRACTING, HC_CS_COMPUTING, HC_CS_STORING};
	size_t i;

	for (i = 0; i < sizeof(states) / sizeof(states[0]); i++) {
		struct hc_cycle_cfg cfg = base_cfg();
		struct sim s;
		int probe_out = states[i] == HC_CS_EXTENDING || states[i] == HC_CS_READING ||
				states[i] == HC_CS_RETRACTING;
		uint32_t probe_id;

		sim_init(&s, &cfg);
		drive_to(&s, states[i]);
		s.probe = 0;
		s.trace[0] = 0;
		command(&s, HC_EV_ABORT, 99);
		ck_assert_msg(s.reply_ok, "%s", s.reply_msg);
		ck_assert_int_eq(status(&s).fault, HC_FAULT_ABORTED);
		ck_assert_ptr_nonnull(strstr(status(&s).msg, hc_cycle_state_name(states[i])));
		if (!probe_out) {
			ck_assert_str_eq(s.trace, "stop");
			ck_assert_int_eq(state(&s), HC_CS_IDLE);
			ck_assert(!s.timer_armed);
		} else {
			ck_assert_str_eq(s.trace, "stop retract");
			ck_assert_int_eq(state(&s), HC_CS_ABORTING);
			ck_assert(s.timer_armed);
			command(&s, HC_EV_ABORT, 100);
			ck_assert(!s.reply_ok);
			ck_assert_str_eq(s.reply_msg, "already aborting");
			/* a stale probe answer does not end it */
			probe_id = s.probe_id;
			s.probe_id = probe_id - 1;
			answer_probe(&s, 1);
			ck_assert_int_eq(state(&s), HC_CS_ABORTING);
			s.probe = 1;
			s.probe_id = probe_id;
			answer_probe(&s, 1);
			ck_assert_int_eq(state(&s), HC_CS_IDLE);
			ck_assert(!s.timer_armed);
		}
		ck_assert(!status(&s).last_ok);
		/* and the cycle works again */
		s.trace[0] = 0;
		run_to_idle(&s);
		start(&s, 0, 1, -1, 2);
		run_to_idle(&s);
		ck_assert(status(&s).last_ok);
		hc_cycle_destroy(s.c);
	}
}
END_TEST

START_TEST(timeouts)
{
	static const struct {
		enum hc_cycle_state st;
		enum hc_fault fault;
		const char *words;
	} cases[] = {
	    {HC_CS_PLANNING, HC_FAULT_PLAN, "planner did not answer in 30.0 s"},
	    {HC_CS_MOVING, HC_FAULT_MOVE_TIMEOUT, "controller did not answer"},
	    {HC_CS_SETTLING, HC_FAULT_SETTLE_TIMEOUT, "did not settle"},
	    {HC_CS_EXTENDING, HC_FAULT_PROBE, "probe of axis x did not answer"},
	    {HC_CS_READING, HC_FAULT_READ, "sensor of axis x did not answer"},
	    {HC_CS_RETRACTING, HC_FAULT_PROBE, "did not answer"},
	    {HC_CS_COMPUTING, HC_FAULT_COMPUTE, "computing did not finish"},
	    {HC_CS_STORING, HC_FAULT_STORE, "storing did not finish"},
	};
	size_t i;

	for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		struct hc_cycle_cfg cfg = base_cfg();
		struct sim s;
		uint32_t tok;

		sim_init(&s, &cfg);
		drive_to(&s, cases[i].st);
		ck_assert(s.timer_armed);
		tok = s.token;
		timeout(&s, tok - 1); /* stale: ignored */
		ck_assert_int_eq(state(&s), cases[i].st);
		timeout(&s, tok);
		ck_assert_int_eq(status(&s).fault, cases[i].fault);
		ck_assert_msg(strstr(status(&s).msg, cases[i].words) != NULL, "%s", status(&s).msg);
		ck_assert(s.n_stop > 0);
		if (state(&s) == HC_CS_ABORTING) {
			/* the probe never answers either: idle all the same, and said so */
			timeout(&s, s.token);
			ck_assert_int_eq(state(&s), HC_CS_IDLE);
			ck_assert_ptr_nonnull(strstr(status(&s).msg, "retraction unconfirmed"));
		}
		ck_assert_int_eq(state(&s), HC_CS_IDLE);
		hc_cycle_destroy(s.c);
	}
}
END_TEST

START_TEST(confirm_timeout)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct sim s;

	cfg.motion = HC_MOTION_MANUAL;
	sim_init(&s, &cfg);
	start(&s, 0, 0, -1, 1);
	answer_plan(&s);
	ck_assert_int_eq(state(&s), HC_CS_WAIT_CONFIRM);
	timeout(&s, s.token);
	ck_assert_int_eq(state(&s), HC_CS_IDLE);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_MOVE_TIMEOUT);
	ck_assert_ptr_nonnull(strstr(status(&s).msg, "operator"));
	hc_cycle_destroy(s.c);
}
END_TEST

START_TEST(move_failed_and_stale_status)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct sim s;
	uint32_t seq;

	sim_init(&s, &cfg);
	start(&s, 0, 0, -1, 1);
	answer_plan(&s);
	ck_assert_int_eq(state(&s), HC_CS_MOVING);
	seq = s.last_move.u.move.seq;
	ck_assert_uint_eq(status(&s).move_seq, seq);
	move_status(&s, seq - 1, HC_MOVE_DONE, ""); /* an old request's answer */
	move_status(&s, seq + 1, HC_MOVE_FAILED, "");
	ck_assert_int_eq(state(&s), HC_CS_MOVING);
	move_status(&s, seq, HC_MOVE_FAILED, "joint 2 limit");
	ck_assert_int_eq(state(&s), HC_CS_IDLE);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_MOVE_FAILED);
	ck_assert_ptr_nonnull(strstr(status(&s).msg, "joint 2 limit"));
	ck_assert_uint_eq(status(&s).move_seq, 0);
	/* sequence numbers keep growing across cycles */
	start(&s, 0, 0, -1, 2);
	answer_plan(&s);
	ck_assert_uint_gt(s.last_move.u.move.seq, seq);
	hc_cycle_destroy(s.c);
}
END_TEST

START_TEST(settling_rules)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct sim s;
	int i;

	cfg.has_probe[0] = 0;
	sim_init(&s, &cfg);
	start(&s, 0, 0, -1, 1);
	answer_plan(&s);
	answer_move(&s); /* approach */
	settle(&s, 1000);
	ck_assert_int_eq(state(&s), HC_CS_MOVING);
	answer_move(&s); /* station */
	ck_assert_int_eq(state(&s), HC_CS_SETTLING);
	/* in position but held only 280 ms of the 300 */
	for (i = 0; i < 15; i++) {
		s.now += 20 * MS;
		joints(&s);
	}
	ck_assert_int_eq(state(&s), HC_CS_SETTLING);
	/* a joint still moving resets the clock */
	s.qd[1] = 0.1 * DEG;
	s.now += 20 * MS;
	joints(&s);
	s.qd[1] = 0;
	for (i = 0; i < 15; i++) {
		s.now += 20 * MS;
		joints(&s);
	}
	ck_assert_int_eq(state(&s), HC_CS_SETTLING);
	/* overshoot outside the tolerance resets it too */
	s.q[3] += 0.02 * DEG;
	s.now += 20 * MS;
	joints(&s);
	s.q[3] -= 0.02 * DEG;
	for (i = 0; i < 15; i++) {
		s.now += 20 * MS;
		joints(&s);
	}
	ck_assert_int_eq(state(&s), HC_CS_SETTLING);
	/* an invalid encoder: not settled */
	s.valid = 0xe;
	s.now += 200 * MS;
	joints(&s);
	ck_assert_int_eq(state(&s), HC_CS_SETTLING);
	s.valid = 0xf;
	s.now += 20 * MS;
	joints(&s);
	s.now += 300 * MS;
	joints(&s);
	ck_assert_int_eq(state(&s), HC_CS_READING);
	/* a prismatic joint is judged in metres, a revolute one modulo 2 pi */
	hc_cycle_destroy(s.c);

	cfg.settle_ns = 0;
	sim_init(&s, &cfg);
	start(&s, 0, 0, -1, 1);
	answer_plan(&s);
	answer_move(&s);
	settle(&s, 1000);
	answer_move(&s);
	s.q[3] += 2 * M_PI;
	s.q[0] += 0.5e-5;
	joints(&s);
	ck_assert_int_eq(state(&s), HC_CS_READING);
	hc_cycle_destroy(s.c);
}
END_TEST

START_TEST(settle_timeout_names_joint)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct sim s;

	sim_init(&s, &cfg);
	start(&s, 0, 0, -1, 1);
	answer_plan(&s);
	answer_move(&s);
	settle(&s, 1000);
	answer_move(&s);
	s.q[2] += 0.5 * DEG; /* never gets there */
	joints(&s);
	timeout(&s, s.token);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_SETTLE_TIMEOUT);
	ck_assert_msg(strstr(status(&s).msg, "joint 3 is 0.5000 deg") != NULL, "%s",
		      status(&s).msg);
	hc_cycle_destroy(s.c);
}
END_TEST

/* The controller says done with the robot elsewhere: a done of any move (approach, station,
 * turn, depart) advances nothing until the encoders put every joint within tolerance of that
 * move's target and hold it there for settle_time. */
static void done_away_then_arrive(struct sim *s, enum hc_move_kind kind)
{
	uint32_t seq = s->last_move.u.move.seq;
	size_t before;
	int i;

	ck_assert(s->move);
	ck_assert_int_eq(s->last_move.u.move.kind, kind);
	s->move = 0;
	move_status(s, seq, HC_MOVE_ACCEPTED, "");
	arrive(s);
	s->q[1] += 0.2 * DEG; /* short of the target on q2 */
	joints(s);
	before = strlen(s->trace);
	move_status(s, seq, HC_MOVE_DONE, "");
	ck_assert_int_eq(state(s), HC_CS_SETTLING);
	ck_assert_msg(strstr(status(s).msg, "settling at the") != NULL, "%s", status(s).msg);
	for (i = 0; i < 100; i++) { /* 2 s of snapshots away from the target */
		s->now += 20 * MS;
		joints(s);
	}
	ck_assert_int_eq(state(s), HC_CS_SETTLING);
	ck_assert_int_eq(strlen(s->trace), before); /* no action: no move, probe or read */
	/* there, but not yet held for 300 ms */
	arrive(s);
	for (i = 0; i < 14; i++) {
		s->now += 20 * MS;
		joints(s);
	}
	ck_assert_int_eq(state(s), HC_CS_SETTLING);
	ck_assert_int_eq(strlen(s->trace), before);
	s->now += 40 * MS;
	joints(s);
	ck_assert_int_ne(state(s), HC_CS_SETTLING);
}

START_TEST(every_done_waits_for_the_encoders)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct sim s;

	sim_init(&s, &cfg);
	start(&s, HC_AXIS_MASK(HC_AXIS_X), 1, HC_EVAL_HOLD, 1);
	answer_plan(&s);
	done_away_then_arrive(&s, HC_MOVE_APPROACH);
	ck_assert_int_eq(state(&s), HC_CS_MOVING);
	done_away_then_arrive(&s, HC_MOVE_STATION);
	ck_assert_int_eq(state(&s), HC_CS_EXTENDING);
	answer_probe(&s, 1);
	answer_sample(&s, 1, 1e-6);
	answer_probe(&s, 1);
	done_away_then_arrive(&s, HC_MOVE_TURN);
	ck_assert_int_eq(state(&s), HC_CS_EXTENDING);
	answer_probe(&s, 1);
	answer_sample(&s, 1, 1e-6);
	answer_probe(&s, 1);
	done_away_then_arrive(&s, HC_MOVE_DEPART);
	ck_assert_int_eq(state(&s), HC_CS_COMPUTING);
	ck_assert_str_eq(s.trace, "plan approach:x station:x extend read retract turn:x extend "
				  "read retract depart:x compute");
	hc_cycle_destroy(s.c);
}
END_TEST

/* A settle timeout after an approach or a depart names that pose, the joint that is off and
 * by how much; a prismatic joint in mm. */
START_TEST(settle_timeout_after_approach_and_depart)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct sim s;

	cfg.has_probe[0] = 0;
	sim_init(&s, &cfg);
	start(&s, HC_AXIS_MASK(HC_AXIS_X), 1, HC_EVAL_HOLD, 1);
	answer_plan(&s);
	answer_move(&s);
	s.q[1] -= 0.25 * DEG; /* the approach done short of the target on q2 */
	joints(&s);
	ck_assert_int_eq(state(&s), HC_CS_SETTLING);
	s.trace[0] = 0;
	timeout(&s, s.token);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_SETTLE_TIMEOUT);
	ck_assert_msg(strstr(status(&s).msg, "did not settle at the approach pose of axis x in "
					     "20.0 s (joint 2 is 0.2500 deg from the target)"),
		      "%s", status(&s).msg);
	ck_assert_str_eq(s.trace, "stop");
	ck_assert_int_eq(state(&s), HC_CS_IDLE);
	hc_cycle_destroy(s.c);

	sim_init(&s, &cfg);
	start(&s, HC_AXIS_MASK(HC_AXIS_X), 1, HC_EVAL_HOLD, 2);
	while (state(&s) != HC_CS_MOVING || s.last_move.u.move.kind != HC_MOVE_DEPART) {
		ck_assert_int_ne(state(&s), HC_CS_IDLE);
		if (state(&s) == HC_CS_PLANNING)
			answer_plan(&s);
		else if (state(&s) == HC_CS_MOVING)
			answer_move(&s);
		else if (state(&s) == HC_CS_SETTLING)
			settle(&s, 1000);
		else
			answer_sample(&s, 1, 1e-6);
	}
	answer_move(&s);
	s.q[0] += 0.5e-3; /* q1 (prismatic) half a millimetre off */
	joints(&s);
	timeout(&s, s.token);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_SETTLE_TIMEOUT);
	ck_assert_msg(strstr(status(&s).msg, "did not settle at the depart pose of axis x in "
					     "20.0 s (joint 1 is 0.500 mm from the target)"),
		      "%s", status(&s).msg);
	ck_assert_int_eq(hc_cycle_record(s.c)->n_pairs[HC_AXIS_X], 1);
	ck_assert(!status(&s).last_ok);
	hc_cycle_destroy(s.c);
}
END_TEST

/* A plan with a pose outside a joint's limits: refused at the plan, before any move, with
 * a fault naming the pose, the joint, its value and the limit (deg or mm). */
START_TEST(plan_outside_joint_limits)
{
	static const struct {
		int pose; /* 0 approach, 1 station, 2 turned station */
		int joint;
		double q;
		const char *words;
	} cases[] = {
	    {0, 1, 151 * DEG,
	     "the approach pose of axis y is outside the joint limits: q2 = 151.0000 deg is "
	     "above its limit 150.0000 deg"},
	    {1, 0, -0.002,
	     "the station of axis y is outside the joint limits: q1 = -2.0000 mm is below its "
	     "limit 0.0000 mm"},
	    {2, 3, 361 * DEG,
	     "the turned station of axis y is outside the joint limits: q4 = 361.0000 deg is "
	     "above its limit 360.0000 deg"},
	    {0, 2, -150.5 * DEG, "q3 = -150.5000 deg is below its limit -150.0000 deg"},
	};
	size_t i;

	for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		struct hc_cycle_cfg cfg = base_cfg();
		struct hc_cycle_event ev = {.type = HC_EV_PLANNED};
		struct hc_cycle_axis_plan *p;
		struct sim s;

		sim_init(&s, &cfg);
		start(&s, 0, 0, -1, 1);
		ev.u.planned.ok = 1;
		ev.u.planned.axis[0] = plan_of(0);
		ev.u.planned.axis[1] = plan_of(1);
		p = &ev.u.planned.axis[1];
		if (cases[i].pose == 0)
			p->q_approach[cases[i].joint] = cases[i].q;
		else
			p->q_station[cases[i].pose - 1][cases[i].joint] = cases[i].q;
		feed(&s, &ev);
		/* y is wrong, x right: nothing moved at all, not even for x */
		ck_assert_str_eq(s.trace, "plan stop");
		ck_assert_int_eq(state(&s), HC_CS_IDLE);
		ck_assert_int_eq(status(&s).fault, HC_FAULT_UNREACHABLE);
		ck_assert_msg(strstr(status(&s).msg, cases[i].words) != NULL, "%s", status(&s).msg);
		hc_cycle_destroy(s.c);
	}
}
END_TEST

/* A joint without limits (-inf..inf from the config) takes any finite target; a limit exactly
 * at the target is inside. */
START_TEST(joint_limits_edges)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct hc_cycle_event ev = {.type = HC_EV_PLANNED};
	struct sim s;

	cfg.q_min[3] = -INFINITY, cfg.q_max[3] = INFINITY;
	cfg.q_max[1] = plan_of(0).q_station[0][1];
	sim_init(&s, &cfg);
	start(&s, HC_AXIS_MASK(HC_AXIS_X), 1, -1, 1);
	ev.u.planned.ok = 1;
	ev.u.planned.axis[0] = plan_of(0);
	ev.u.planned.axis[0].q_station[1][3] = 300 * DEG;
	feed(&s, &ev);
	ck_assert_int_eq(state(&s), HC_CS_MOVING);
	hc_cycle_destroy(s.c);

	cfg.q_min[2] = 1, cfg.q_max[2] = 0;
	{
		struct hc_error err;
		hc_error_clear(&err);
		ck_assert_ptr_null(hc_cycle_create(&cfg, &err));
		ck_assert_ptr_nonnull(strstr(err.msg, "joint 3 limits"));
	}
}
END_TEST

/* The retraction is not read back after a reading: the cycle faults, tries to retract once
 * more, and whatever comes after (a late done, encoder snapshots, timeouts, a second failure)
 * moves nothing; the next start retracts before anything moves. */
START_TEST(failed_retraction_moves_nothing)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct hc_cycle_event ev = {.type = HC_EV_PROBE_DONE};
	struct sim s;
	int i;

	sim_init(&s, &cfg);
	drive_to(&s, HC_CS_RETRACTING);
	s.trace[0] = 0;
	ev.u.probe.id = s.probe_id;
	ev.u.probe.ok = 0;
	ev.u.probe.extended = 1;
	snprintf(ev.msg, sizeof(ev.msg),
		 "probe of sensor x0: not read back retracted within 2.0 s");
	s.probe = 0;
	feed(&s, &ev);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_PROBE);
	ck_assert_msg(strstr(status(&s).msg, "did not retract: probe of sensor x0: not read back "
					     "retracted within 2.0 s"),
		      "%s", status(&s).msg);
	ck_assert_str_eq(s.trace, "stop retract");
	ck_assert_int_eq(state(&s), HC_CS_ABORTING);
	/* a late done, snapshots and a stale timeout change nothing */
	move_status(&s, s.last_move.u.move.seq, HC_MOVE_DONE, "");
	for (i = 0; i < 50; i++) {
		s.now += 20 * MS;
		joints(&s);
	}
	timeout(&s, s.token - 1);
	ck_assert_str_eq(s.trace, "stop retract");
	answer_probe(&s, 0); /* the abort's retraction is not read back either */
	ck_assert_int_eq(state(&s), HC_CS_IDLE);
	ck_assert_ptr_nonnull(strstr(status(&s).msg, "probe retraction failed"));
	for (i = 0; i < 50; i++) {
		s.now += 20 * MS;
		joints(&s);
	}
	timeout(&s, s.token);
	ck_assert_str_eq(s.trace, "stop retract");
	ck_assert(!s.move);
	/* the next start retracts that probe first; it is still not read back: no move */
	start(&s, 0, 0, -1, 2);
	ck_assert_str_eq(s.trace, "stop retract retract");
	answer_probe(&s, 0);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_PROBE);
	answer_probe(&s, 0);
	ck_assert_int_eq(state(&s), HC_CS_IDLE);
	ck_assert_ptr_null(strstr(s.trace, "plan"));
	ck_assert_ptr_null(strstr(s.trace, "approach"));
	hc_cycle_destroy(s.c);
}
END_TEST

START_TEST(read_retries_and_rejection)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct sim s;
	uint32_t id;

	sim_init(&s, &cfg);
	drive_to(&s, HC_CS_READING);
	/* spread too large: read again once (read_retries = 1) */
	answer_sample(&s, 1, 9e-6);
	ck_assert_int_eq(state(&s), HC_CS_READING);
	ck_assert(s.sample);
	ck_assert_ptr_nonnull(strstr(status(&s).msg, "spread 9.00 um"));
	/* a stale answer to the first sample is ignored */
	id = s.sample_id;
	s.sample_id = id - 1;
	answer_sample(&s, 1, 0);
	ck_assert_int_eq(state(&s), HC_CS_READING);
	s.sample = 1;
	s.sample_id = id;
	answer_sample(&s, 1, 1e-6);
	ck_assert_int_eq(state(&s), HC_CS_RETRACTING);
	answer_probe(&s, 1);
	ck_assert_int_eq(state(&s), HC_CS_MOVING); /* the turn */
	answer_move(&s);
	settle(&s, 1000);
	answer_probe(&s, 1);
	ck_assert_int_eq(state(&s), HC_CS_READING);
	/* the sensor fails twice: rejected, fault, probe retracted */
	answer_sample(&s, 0, 0);
	ck_assert_int_eq(state(&s), HC_CS_READING);
	s.trace[0] = 0;
	answer_sample(&s, 0, 0);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_READ);
	ck_assert_msg(strstr(status(&s).msg, "axis x pair 1 reading 2 rejected: out of stroke"),
		      "%s", status(&s).msg);
	ck_assert_str_eq(s.trace, "stop retract");
	ck_assert_int_eq(state(&s), HC_CS_ABORTING);
	answer_probe(&s, 0); /* the retraction fails too: idle, and said */
	ck_assert_int_eq(state(&s), HC_CS_IDLE);
	ck_assert_ptr_nonnull(strstr(status(&s).msg, "probe retraction failed"));
	/* the next start retracts that probe before anything moves; a failure is a fault */
	s.trace[0] = 0;
	start(&s, HC_AXIS_MASK(HC_AXIS_Y), 1, HC_EVAL_HOLD, 8);
	ck_assert_int_eq(s.reply_ok, 1);
	ck_assert_str_eq(s.trace, "retract");
	ck_assert_int_eq(state(&s), HC_CS_RETRACTING);
	ck_assert_msg(strstr(status(&s).msg, "probe of axis x (left extended"), "%s",
		      status(&s).msg);
	answer_probe(&s, 0);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_PROBE);
	ck_assert_msg(
	    strstr(status(&s).msg, "(left extended by the last calibration) did not retract"), "%s",
	    status(&s).msg);
	ck_assert_int_eq(state(&s), HC_CS_ABORTING);
	answer_probe(&s, 1); /* the abort's own retraction works: the probe is in */
	ck_assert_int_eq(state(&s), HC_CS_IDLE);
	s.trace[0] = 0;
	start(&s, HC_AXIS_MASK(HC_AXIS_Y), 1, HC_EVAL_HOLD, 9);
	ck_assert_str_eq(s.trace, "plan");
	ck_assert_int_eq(state(&s), HC_CS_PLANNING);
	hc_cycle_destroy(s.c);
}
END_TEST

/* The longest text a sensor's result carries (HC_ERROR_MSG_MAX - 1 characters: the Modbus
 * client's longest is less, tests/modbus) reaches the fault's status whole, with the cycle's
 * words before it (what failed: which axis, pair and reading) and after it (the retraction
 * that failed too). */
START_TEST(longest_fault_texts_kept)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct hc_cycle_event ev = {.type = HC_EV_READING};
	char text[HC_ERROR_MSG_MAX], want[2 * HC_ERROR_MSG_MAX];
	struct sim s;
	int k;

	k = snprintf(text, sizeof(text), "sensor 'gauge_x' (bus 'gw_x', rtu /dev/");
	memset(text + k, 'p', sizeof(text) - 1 - (size_t)k);
	memcpy(text + sizeof(text) - 1 - strlen(": the cause"), ": the cause",
	       strlen(": the cause") + 1);
	ck_assert_uint_eq(strlen(text), HC_ERROR_MSG_MAX - 1);
	sim_init(&s, &cfg);
	drive_to(&s, HC_CS_READING);
	for (k = 0; k <= cfg.read_retries; k++) {
		ck_assert(s.sample);
		s.sample = 0;
		ev.u.reading.id = s.sample_id;
		ev.u.reading.ok = 0;
		snprintf(ev.msg, sizeof(ev.msg), "%s", text);
		feed(&s, &ev);
	}
	ck_assert_int_eq(status(&s).fault, HC_FAULT_READ);
	snprintf(want, sizeof(want), "axis x pair 1 reading 1 rejected: %s", text);
	ck_assert_str_eq(status(&s).msg, want);
	ck_assert_int_eq(state(&s), HC_CS_ABORTING);
	answer_probe(&s, 0);
	ck_assert_int_eq(state(&s), HC_CS_IDLE);
	snprintf(want, sizeof(want),
		 "axis x pair 1 reading 1 rejected: %s; probe retraction failed", text);
	ck_assert_str_eq(status(&s).msg, want);
	/* as the daemon passes it on: whole */
	hc_cycle_event_text(&ev, text);
	ck_assert_str_eq(ev.msg, text);
	hc_cycle_event_text(&ev, NULL);
	ck_assert_str_eq(ev.msg, "");
	hc_cycle_event_text(&ev, "a\nb\x1b[2J\x7f");
	ck_assert_str_eq(ev.msg, "a?b?[2J?");
	hc_cycle_destroy(s.c);
}
END_TEST

/* A robot controller's text has no bound: a longer one than an event carries is cut, and says
 * so; the fault still names the move, and the controller's first words (what it refused) stay. */
START_TEST(controller_text_cut_marked)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct hc_cycle_event ev = {.type = HC_EV_MOVE_STATUS};
	char text[4000], want[64];
	const char *msg;
	struct sim s;
	uint32_t seq;
	size_t n;

	memset(text, 'c', sizeof(text) - 1);
	text[sizeof(text) - 1] = '\0';
	memcpy(text, "joint 2 limit:", strlen("joint 2 limit:"));
	sim_init(&s, &cfg);
	start(&s, 0, 0, -1, 1);
	answer_plan(&s);
	ck_assert_int_eq(state(&s), HC_CS_MOVING);
	seq = s.last_move.u.move.seq;
	ev.u.move.seq = seq;
	ev.u.move.status = HC_MOVE_FAILED;
	hc_cycle_event_text(&ev, text);
	n = strlen(ev.msg);
	ck_assert_uint_eq(n, HC_CYCLE_TEXT_MAX - 1);
	ck_assert_str_eq(ev.msg + n - 3, "...");
	feed(&s, &ev);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_MOVE_FAILED);
	msg = status(&s).msg;
	snprintf(want, sizeof(want), "move %u failed: joint 2 limit:ccc", seq);
	ck_assert_msg(!strncmp(msg, want, strlen(want)), "%s", msg);
	ck_assert_str_eq(msg + strlen(msg) - 4, "c...");
	hc_cycle_destroy(s.c);
}
END_TEST

/* The length of the well-formed UTF-8 sequence at s (shortest forms, no surrogates, up to
 * U+10FFFF), 0 when there is none. */
static size_t utf8_seq(const unsigned char *s)
{
	size_t n, k;
	unsigned cp;

	if (s[0] < 0x80)
		return 1;
	n = (s[0] & 0xe0) == 0xc0 ? 2 : (s[0] & 0xf0) == 0xe0 ? 3 : (s[0] & 0xf8) == 0xf0 ? 4 : 0;
	if (!n)
		return 0;
	cp = s[0] & (0x7f >> n);
	for (k = 1; k < n; k++) {
		if ((s[k] & 0xc0) != 0x80)
			return 0;
		cp = cp << 6 | (s[k] & 0x3f);
	}
	if ((n == 2 && cp < 0x80) || (n == 3 && cp < 0x800) || (n == 4 && cp < 0x10000) ||
	    (cp >= 0xd800 && cp < 0xe000) || cp > 0x10ffff)
		return 0;
	return n;
}

/* A controller's text in another language, cut: between two characters, wherever the cut
 * falls in a sequence of 2, 3 or 4 bytes; the text before "..." is its start, whole
 * characters only, at most 3 bytes shorter than an ASCII one. */
START_TEST(controller_text_cut_between_characters)
{
	static const char *const chars[] = {"\u00b5", "\u20ac", "\U0001F916"}; /* 2, 3, 4 bytes */
	struct hc_cycle_event ev = {.type = HC_EV_MOVE_STATUS};
	char text[2000];
	size_t c, pre, n, k, len;

	for (c = 0; c < sizeof(chars) / sizeof(chars[0]); c++)
		for (pre = 0; pre < strlen(chars[c]); pre++) {
			/* pre ASCII bytes, then that character over and over: the cut falls on
			 * every byte of a sequence in turn */
			memset(text, 'a', pre);
			for (len = pre; len + strlen(chars[c]) < sizeof(text);
			     len += strlen(chars[c]))
				memcpy(text + len, chars[c], strlen(chars[c]));
			text[len] = '\0';
			hc_cycle_event_text(&ev, text);
			n = strlen(ev.msg);
			ck_assert_msg(n >= 3 && !strcmp(ev.msg + n - 3, "..."), "%s", ev.msg);
			n -= 3;
			ck_assert_msg(n <= HC_CYCLE_TEXT_MAX - 4 && n >= HC_CYCLE_TEXT_MAX - 4 - 3,
				      "%zu-byte character after %zu: %zu bytes kept",
				      strlen(chars[c]), pre, n);
			ck_assert(!memcmp(ev.msg, text, n));
			for (k = 0; k < n;) {
				size_t w = utf8_seq((const unsigned char *)ev.msg + k);
				ck_assert_msg(
				    w && k + w <= n,
				    "%zu-byte character after %zu: not UTF-8 at byte %zu of "
				    "%zu",
				    strlen(chars[c]), pre, k, n);
				k += w;
			}
		}
}
END_TEST

/* After a start-up nobody knows whether a probe is out (headcald may have been killed with
 * one extended): the first start retracts every configured probe before anything moves, x
 * then y; a failure is a probe fault, and the next start tries again. */
START_TEST(probes_unknown_at_startup)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct sim s;

	cfg.has_probe[HC_AXIS_Y] = 1;
	sim_init(&s, &cfg);
	hc_cycle_probes_unknown(s.c);
	s.trace[0] = 0;
	start(&s, HC_AXIS_MASK(HC_AXIS_X), 1, HC_EVAL_HOLD, 1);
	ck_assert_int_eq(s.reply_ok, 1);
	ck_assert_str_eq(s.trace, "retract");
	ck_assert_int_eq(state(&s), HC_CS_RETRACTING);
	ck_assert_msg(strstr(status(&s).msg, "probe of axis x (its state is not known"), "%s",
		      status(&s).msg);
	answer_probe(&s, 1);
	/* then y's, though only x is measured: the arm passes the y sensor too */
	ck_assert_int_eq(state(&s), HC_CS_RETRACTING);
	ck_assert_msg(strstr(status(&s).msg, "probe of axis y (its state is not known"), "%s",
		      status(&s).msg);
	answer_probe(&s, 0);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_PROBE);
	ck_assert_msg(strstr(status(&s).msg, "probe of axis y (its state is not known since "
					     "headcald started) did not retract"),
		      "%s", status(&s).msg);
	ck_assert_int_eq(state(&s), HC_CS_ABORTING);
	answer_probe(&s, 0); /* the abort's retraction fails as well */
	ck_assert_int_eq(state(&s), HC_CS_IDLE);
	/* the next start tries y again (x is known to be in), then plans */
	s.trace[0] = 0;
	start(&s, HC_AXIS_MASK(HC_AXIS_X), 1, HC_EVAL_HOLD, 2);
	ck_assert_str_eq(s.trace, "retract");
	ck_assert_msg(strstr(status(&s).msg, "probe of axis y"), "%s", status(&s).msg);
	s.trace[0] = 0;
	answer_probe(&s, 1);
	ck_assert_str_eq(s.trace, "plan");
	ck_assert_int_eq(state(&s), HC_CS_PLANNING);
	hc_cycle_destroy(s.c);
}
END_TEST

START_TEST(non_finite_reading)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct hc_cycle_event ev = {.type = HC_EV_READING};
	struct sim s;

	cfg.read_retries = 0;
	sim_init(&s, &cfg);
	drive_to(&s, HC_CS_READING);
	ev.u.reading.id = s.sample_id;
	ev.u.reading.ok = 1;
	ev.u.reading.value = NAN;
	feed(&s, &ev);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_READ);
	ck_assert_ptr_nonnull(strstr(status(&s).msg, "non-finite"));
	hc_cycle_destroy(s.c);
}
END_TEST

START_TEST(moved_during_read)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct sim s;

	sim_init(&s, &cfg);
	drive_to(&s, HC_CS_READING);
	s.q[1] += 0.005 * DEG; /* within the tolerance: fine */
	joints(&s);
	ck_assert_int_eq(state(&s), HC_CS_READING);
	s.q[1] += 0.01 * DEG;
	joints(&s);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_MOVED_DURING_READ);
	ck_assert_ptr_nonnull(strstr(status(&s).msg, "joint 2 is 0.0150 deg"));
	ck_assert_int_eq(state(&s), HC_CS_ABORTING);
	hc_cycle_destroy(s.c);

	sim_init(&s, &cfg);
	drive_to(&s, HC_CS_READING);
	s.valid = 0x7;
	joints(&s);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_ENCODER);
	hc_cycle_destroy(s.c);
}
END_TEST

START_TEST(plan_outcomes)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct hc_cycle_event ev;
	struct sim s;

	sim_init(&s, &cfg);
	start(&s, 0, 0, -1, 1);
	memset(&ev, 0, sizeof(ev));
	ev.type = HC_EV_PLANNED;
	ev.u.planned.ok = 1;
	ev.u.planned.axis[0] = plan_of(0);
	ev.u.planned.axis[1] = plan_of(1);
	ev.u.planned.axis[1].reachable = 0;
	snprintf(ev.u.planned.axis[1].reason, sizeof(ev.u.planned.axis[1].reason),
		 "q3 limit excludes every point");
	feed(&s, &ev);
	ck_assert_int_eq(state(&s), HC_CS_IDLE);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_UNREACHABLE);
	ck_assert_str_eq(status(&s).msg, "axis y is unreachable: q3 limit excludes every point");

	/* only x asked: y's reachability does not matter */
	start(&s, HC_AXIS_MASK(HC_AXIS_X), 0, -1, 2);
	feed(&s, &ev);
	ck_assert_int_eq(state(&s), HC_CS_MOVING);
	command(&s, HC_EV_ABORT, 3);

	start(&s, 0, 0, -1, 4);
	ev.u.planned.axis[1] = plan_of(1);
	ev.u.planned.axis[1].q_station[1][2] = NAN;
	feed(&s, &ev);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_PLAN);

	start(&s, 0, 0, -1, 5);
	ev.u.planned.ok = 0;
	snprintf(ev.msg, sizeof(ev.msg), "NLopt failed");
	feed(&s, &ev);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_PLAN);
	ck_assert_str_eq(status(&s).msg, "planning failed: NLopt failed");
	/* a plan that comes when nobody asked is ignored */
	ck_assert_int_eq(feed(&s, &ev), 0);
	hc_cycle_destroy(s.c);
}
END_TEST

START_TEST(runner_faults)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct hc_cycle_event ev;
	struct sim s;

	sim_init(&s, &cfg);
	drive_to(&s, HC_CS_SETTLING);
	memset(&ev, 0, sizeof(ev));
	ev.type = HC_EV_FAULT;
	ev.u.fault.code = HC_FAULT_ENCODER;
	snprintf(ev.msg, sizeof(ev.msg), "encoder node 3: heartbeat lost");
	feed(&s, &ev);
	ck_assert_int_eq(state(&s), HC_CS_IDLE);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_ENCODER);
	ck_assert_str_eq(status(&s).msg, "encoder node 3: heartbeat lost");

	drive_to(&s, HC_CS_EXTENDING);
	ev.u.fault.code = 1000; /* nonsense code: internal */
	feed(&s, &ev);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_INTERNAL);
	ck_assert_int_eq(state(&s), HC_CS_ABORTING);
	/* faults while aborting do not restart the abort */
	ev.u.fault.code = HC_FAULT_SENSOR_BUS;
	ck_assert_int_eq(feed(&s, &ev), 0);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_INTERNAL);
	hc_cycle_destroy(s.c);
}
END_TEST

START_TEST(probe_failures)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct sim s;

	sim_init(&s, &cfg);
	drive_to(&s, HC_CS_EXTENDING);
	answer_probe(&s, 0);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_PROBE);
	ck_assert_ptr_nonnull(strstr(status(&s).msg, "did not extend"));
	ck_assert_int_eq(state(&s), HC_CS_ABORTING); /* retract it anyway */
	answer_probe(&s, 1);
	ck_assert_int_eq(state(&s), HC_CS_IDLE);

	drive_to(&s, HC_CS_RETRACTING);
	answer_probe(&s, 0);
	ck_assert_ptr_nonnull(strstr(status(&s).msg, "did not retract"));
	ck_assert_int_eq(state(&s), HC_CS_ABORTING);
	hc_cycle_destroy(s.c);
}
END_TEST

START_TEST(compute_and_store_failures)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct sim s;

	sim_init(&s, &cfg);
	drive_to(&s, HC_CS_COMPUTING);
	s.trace[0] = 0;
	answer_done(&s, HC_EV_COMPUTED, 0, "singular");
	ck_assert_int_eq(status(&s).fault, HC_FAULT_COMPUTE);
	ck_assert_ptr_nonnull(strstr(status(&s).msg, "singular"));
	ck_assert_str_eq(s.trace, "stop");

	drive_to(&s, HC_CS_STORING);
	ck_assert_int_eq(s.n_publish, 1);
	answer_done(&s, HC_EV_STORED, 0, "No space left on device");
	ck_assert_int_eq(state(&s), HC_CS_IDLE);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_STORE);
	ck_assert_str_eq(status(&s).msg,
			 "the result was published but not stored: No space left on device");
	ck_assert(!status(&s).last_ok);
	/* late answers are ignored */
	ck_assert_int_eq(0, (answer_done(&s, HC_EV_STORED, 1, ""), state(&s)));
	ck_assert(!status(&s).last_ok);
	hc_cycle_destroy(s.c);
}
END_TEST

START_TEST(status_and_progress)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct hc_cycle_status st;
	struct sim s;
	int statuses;

	sim_init(&s, &cfg);
	st = status(&s);
	ck_assert_int_eq(st.state, HC_CS_IDLE);
	ck_assert_int_eq(st.axis, -1);
	ck_assert_str_eq(hc_cycle_state_name(HC_CS_WAIT_CONFIRM), "wait-confirm");
	ck_assert_str_eq(hc_fault_name(HC_FAULT_MOVED_DURING_READ), "moved-during-read");
	ck_assert_str_eq(hc_fault_name(HC_FAULT_COUNT), "?");
	ck_assert_str_eq(hc_motion_mode_name(HC_MOTION_MANUAL), "manual");
	drive_to(&s, HC_CS_MOVING);
	statuses = s.n_status;
	/* an encoder snapshot that changes nothing publishes no status */
	joints(&s);
	ck_assert_int_eq(s.n_status, statuses);
	drive_to(&s, HC_CS_READING);
	st = status(&s);
	ck_assert_int_eq(st.axis, HC_AXIS_X);
	ck_assert_int_eq(st.pair, 1);
	ck_assert_int_eq(st.repeats, 2);
	ck_assert_int_eq(st.readings_total, 8);
	ck_assert_double_eq(st.progress, 0);
	answer_sample(&s, 1, 0);
	ck_assert_int_eq(status(&s).readings_done, 0); /* the probe is still out */
	answer_probe(&s, 1);
	st = status(&s);
	ck_assert_int_eq(st.readings_done, 1);
	ck_assert_double_eq(st.progress, 1.0 / 8);
	ck_assert_int_eq(st.side, 1);
	ck_assert_int_gt(s.n_status, statuses);
	hc_cycle_destroy(s.c);
}
END_TEST

START_TEST(bad_config)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct hc_error err;

	hc_error_clear(&err);
	cfg.n_joints = 0;
	ck_assert_ptr_null(hc_cycle_create(&cfg, &err));
	ck_assert_ptr_nonnull(strstr(err.msg, "joints"));
	cfg = base_cfg();
	cfg.read_timeout_ns = 0;
	hc_error_clear(&err);
	ck_assert_ptr_null(hc_cycle_create(&cfg, &err));
	ck_assert_ptr_nonnull(strstr(err.msg, "timeout"));
	cfg = base_cfg();
	cfg.tol_rad = NAN;
	hc_error_clear(&err);
	ck_assert_ptr_null(hc_cycle_create(&cfg, &err));
	hc_cycle_destroy(NULL);
}
END_TEST

/* [cycle] target_sigma_um: each axis stops at the target, at the predicted floor or at
 * max_repeats, and the record says which; a start with its own repeats is fixed. */
START_TEST(accuracy_stop)
{
	struct hc_cycle_cfg cfg = base_cfg();
	const struct hc_cycle_record *r;
	struct hc_cycle_status st;
	struct sim s;
	int a;

	cfg.has_probe[0] = 0;
	cfg.target_sigma = 1e-6;
	cfg.max_repeats = 6;
	memset(&plan_station, 0, sizeof(plan_station));

	/* pairs that agree: two are enough (the observed scatter alone decides, no station) */
	pair_step = 1e-7;
	sim_init(&s, &cfg);
	start(&s, 0, 0, -1, 1);
	ck_assert(s.reply_ok);
	ck_assert_ptr_nonnull(strstr(s.reply_msg, "2 to 6 repeats until 1.000 um"));
	ck_assert_int_eq(status(&s).readings_total, 2 * 6 * 2);
	run_to_idle(&s);
	ck_assert_str_eq(s.trace, "plan approach:x station:x read turn:x read turn:x read turn:x "
				  "read depart:x approach:y station:y read turn:y read turn:y read "
				  "turn:y read depart:y compute publish store");
	r = hc_cycle_record(s.c);
	st = status(&s);
	ck_assert_int_eq(st.readings_done, 8);
	ck_assert_double_eq(st.progress, 1.0);
	ck_assert_double_eq(r->target_sigma, 1e-6);
	for (a = 0; a < 2; a++) {
		ck_assert_int_eq(r->n_pairs[a], 2);
		ck_assert_int_eq(r->stop[a], HC_STOP_TARGET);
		ck_assert_double_eq_tol(r->sigma_offset[a], 0, 1e-15);
		/* std of (0, 1e-7) over sqrt(2) */
		ck_assert_double_eq_tol(r->sigma_zero[a], 1e-7 / M_SQRT2 / M_SQRT2, 1e-15);
	}
	ck_assert_str_eq(hc_cycle_stop_name(r->stop[0]), "target");

	/* a registration that walks 10 um per pair never gets there: max_repeats */
	pair_step = 1e-5;
	memset(s.trace, 0, sizeof(s.trace));
	start(&s, HC_AXIS_MASK(HC_AXIS_Y), 0, -1, 2);
	run_to_idle(&s);
	r = hc_cycle_record(s.c);
	ck_assert_int_eq(r->n_pairs[HC_AXIS_Y], 6);
	ck_assert_int_eq(r->stop[HC_AXIS_Y], HC_STOP_MAX_REPEATS);
	ck_assert_double_gt(r->sigma_zero[HC_AXIS_Y], 1e-6);
	ck_assert_int_eq(status(&s).readings_done, 12);

	/* a start with its own repeats is fixed */
	start(&s, HC_AXIS_MASK(HC_AXIS_Y), 3, -1, 3);
	ck_assert_ptr_nonnull(strstr(s.reply_msg, "3 repeats"));
	run_to_idle(&s);
	r = hc_cycle_record(s.c);
	ck_assert_int_eq(r->n_pairs[HC_AXIS_Y], 3);
	ck_assert_int_eq(r->stop[HC_AXIS_Y], HC_STOP_FIXED);
	ck_assert_double_eq(r->target_sigma, 0);
	hc_cycle_destroy(s.c);

	/* the prediction decides when the pairs agree better than the sensor noise says they
	 * can: sigma_u 2.5 um predicts 2.5 / sqrt(2 n) um for the mean, within 1 um from n = 4 */
	pair_step = 0;
	plan_station.n_joints = 4;
	plan_station.turn_joint = 3;
	plan_station.sigma_u = 2.5e-6;
	sim_init(&s, &cfg);
	start(&s, HC_AXIS_MASK(HC_AXIS_X), 0, -1, 4);
	run_to_idle(&s);
	r = hc_cycle_record(s.c);
	ck_assert_int_eq(r->n_pairs[HC_AXIS_X], 4);
	ck_assert_int_eq(r->stop[HC_AXIS_X], HC_STOP_TARGET);
	ck_assert_double_eq_tol(r->sigma_offset[HC_AXIS_X], 2.5e-6 / sqrt(8), 1e-12);

	/* hold mode: an arm joint's error (0.3 m x 0.1 mrad = 30 um on the registration) is
	 * common to every reading of the station; no number of pairs gets below it */
	plan_station.ja[1] = 0.3;
	plan_station.sigma_q[1] = 1e-4;
	start(&s, HC_AXIS_MASK(HC_AXIS_X), 0, HC_EVAL_HOLD, 5);
	run_to_idle(&s);
	r = hc_cycle_record(s.c);
	ck_assert_int_eq(r->n_pairs[HC_AXIS_X], 2);
	ck_assert_int_eq(r->stop[HC_AXIS_X], HC_STOP_FLOOR);
	ck_assert_double_ge(r->sigma_zero[HC_AXIS_X], 3e-5);
	/* in reapproach mode the same error is fresh per pair: it averages, up to max_repeats */
	start(&s, HC_AXIS_MASK(HC_AXIS_X), 0, HC_EVAL_REAPPROACH, 6);
	run_to_idle(&s);
	r = hc_cycle_record(s.c);
	ck_assert_int_eq(r->n_pairs[HC_AXIS_X], 6);
	ck_assert_int_eq(r->stop[HC_AXIS_X], HC_STOP_MAX_REPEATS);
	hc_cycle_destroy(s.c);
	memset(&plan_station, 0, sizeof(plan_station));
	pair_step = 1e-5;

	/* check_cfg: a target needs 2..100 pairs at most */
	{
		struct hc_error err;
		cfg.max_repeats = 1;
		hc_error_clear(&err);
		ck_assert_ptr_null(hc_cycle_create(&cfg, &err));
		ck_assert_ptr_nonnull(strstr(err.msg, "max repeats"));
		cfg.target_sigma = -1;
		cfg.max_repeats = 6;
		ck_assert_ptr_null(hc_cycle_create(&cfg, &err));
	}
}
END_TEST

/* extend_while_settling: the extension is asked when the settle window starts, the reading
 * waits for both; a late answer is waited for in extending; a failed one faults; an abort
 * while settling retracts the probe asked for. */
/* Start a one-axis hold calibration (request id) and take it to its first station: the approach
 * settled, the station reached and 20 ms there with the encoders read, the extension asked. */
static void to_first_station(struct sim *s, int64_t id)
{
	start(s, HC_AXIS_MASK(HC_AXIS_X), 1, HC_EVAL_HOLD, id);
	answer_plan(s);
	answer_move(s);
	settle(s, 2000);
	answer_move(s);
	s->now += 20 * MS;
	joints(s);
}

START_TEST(extend_while_settling)
{
	struct hc_cycle_cfg cfg = base_cfg();
	struct sim s;
	int64_t t_window;

	cfg.extend_while_settling = 1;
	sim_init(&s, &cfg);
	start(&s, HC_AXIS_MASK(HC_AXIS_X), 1, HC_EVAL_HOLD, 1);
	answer_plan(&s);
	answer_move(&s); /* approach: no probe while settling there */
	settle(&s, 2000);
	ck_assert(!s.probe);
	ck_assert_int_eq(state(&s), HC_CS_MOVING);
	answer_move(&s); /* the station */
	ck_assert_int_eq(state(&s), HC_CS_SETTLING);
	ck_assert(!s.probe);
	s.now += 20 * MS;
	joints(&s); /* within tolerance: the window starts, the extension is asked */
	t_window = s.now;
	ck_assert(s.probe);
	ck_assert(s.probe_extend);
	ck_assert_int_eq(state(&s), HC_CS_SETTLING);
	answer_probe(&s, 1);
	ck_assert_int_eq(state(&s), HC_CS_SETTLING); /* the window still runs */
	settle(&s, 2000);
	ck_assert_int_eq(state(&s), HC_CS_READING); /* straight to the reading */
	ck_assert_int_ge(s.now - t_window, cfg.settle_ns);
	ck_assert_int_le(s.now - t_window, cfg.settle_ns + 20 * MS);
	answer_sample(&s, 1, 1e-6);
	ck_assert_int_eq(state(&s), HC_CS_RETRACTING);
	answer_probe(&s, 1);
	/* the turned station: the answer comes after the window */
	answer_move(&s);
	settle(&s, 2000);
	ck_assert(s.probe);
	ck_assert_int_eq(state(&s), HC_CS_EXTENDING);
	ck_assert(s.timer_armed);
	answer_probe(&s, 1);
	ck_assert_int_eq(state(&s), HC_CS_READING);
	run_to_idle(&s);
	ck_assert(status(&s).last_ok);
	ck_assert_str_eq(s.trace,
			 "plan approach:x station:x extend read retract turn:x extend read "
			 "retract depart:x compute publish store");

	/* a failed early extension faults and retracts */
	to_first_station(&s, 2);
	ck_assert(s.probe);
	answer_probe(&s, 0);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_PROBE);
	ck_assert_int_eq(state(&s), HC_CS_ABORTING);
	ck_assert(s.probe && !s.probe_extend);
	answer_probe(&s, 1);
	ck_assert_int_eq(state(&s), HC_CS_IDLE);

	/* an abort while settling with the extension asked retracts it */
	to_first_station(&s, 3);
	ck_assert(s.probe && s.probe_extend);
	command(&s, HC_EV_ABORT, 4);
	ck_assert_int_eq(state(&s), HC_CS_ABORTING);
	ck_assert(s.probe && !s.probe_extend);
	answer_probe(&s, 1);
	ck_assert_int_eq(state(&s), HC_CS_IDLE);
	ck_assert_int_eq(status(&s).fault, HC_FAULT_ABORTED);
	hc_cycle_destroy(s.c);
}
END_TEST

/* The observed scatter is taken after the first-order correction for where the encoders put
 * the end-link axis: an arm that comes back 10 um elsewhere each pair, and readings that
 * follow it, scatter by nothing. */
START_TEST(accuracy_sigma_corrects_the_arm)
{
	static struct hc_cycle_record rec;
	double so, sz, fl, d[4] = {0, 1e-5, -2e-5, 0.5e-5};
	int k, i, j;

	memset(&rec, 0, sizeof(rec));
	rec.mode = HC_EVAL_REAPPROACH;
	rec.plan[0] = plan_of(0);
	rec.plan[0].station.n_joints = 4;
	rec.plan[0].station.turn_joint = 3;
	rec.plan[0].station.ja[0] = 1.0; /* q1, prismatic: the axis point moves with it */
	for (k = 0; k < 4; k++)
		for (i = 0; i < 2; i++) {
			struct hc_cycle_reading *r = &rec.reading[0][k][i];
			for (j = 0; j < 4; j++)
				r->q[j] = rec.plan[0].q_station[i][j];
			r->q[0] += d[k];
			r->value = (i ? -0.03 : 0.03) + d[k];
		}
	hc_cycle_axis_sigma(&rec, 0, 4, &so, &sz, &fl);
	ck_assert_double_eq_tol(so, 0, 1e-15);
	ck_assert_double_eq_tol(sz, 0, 1e-15);
	ck_assert_double_eq_tol(fl, 0, 1e-15);
	/* without the station the same pairs scatter by the arm's motion */
	rec.plan[0].station.n_joints = 0;
	hc_cycle_axis_sigma(&rec, 0, 4, &so, &sz, &fl);
	ck_assert_double_eq_tol(so, 0, 1e-15);
	ck_assert_double_gt(sz, 5e-6);
	ck_assert(isnan(fl));
	hc_cycle_axis_sigma(&rec, 0, 1, &so, &sz, &fl);
	ck_assert(isnan(so) && isnan(sz)); /* one pair: no scatter yet */
}
END_TEST

static int parse(const char *text, struct hc_cycle_cfg *cfg, struct hc_error *err)
{
	struct hc_robot r;
	struct hc_ini *ini;
	int rc;

	memset(&r, 0, sizeof(r));
	r.n_joints = 4;
	r.joint[0].type = HC_JOINT_PRISMATIC;
	hc_error_clear(err);
	ini = hc_ini_parse("c.conf", text, strlen(text), err);
	ck_assert_ptr_nonnull(ini);
	rc = hc_cycle_cfg_parse(ini, &r, cfg, err);
	if (rc == 0)
		rc = hc_ini_check_all_used(ini, err);
	hc_ini_destroy(ini);
	return rc;
}

START_TEST(config_sections)
{
	struct hc_cycle_cfg cfg;
	struct hc_error err;
	char *buf = NULL;
	size_t len = 0;
	FILE *f;

	ck_assert_int_eq(parse("", &cfg, &err), 0);
	ck_assert_int_eq(cfg.repeats, 3);
	ck_assert_int_eq(cfg.mode, HC_EVAL_HOLD);
	ck_assert_int_eq(cfg.motion, HC_MOTION_LCM);
	ck_assert_int_eq(cfg.settle_ns, 300 * MS);
	ck_assert_double_eq_tol(cfg.approach_m, 0.010, 1e-15);
	ck_assert_uint_eq(cfg.prismatic_mask, 1);
	ck_assert_uint_eq(cfg.encoder_mask, 0xf);
	hc_error_clear(&err);
	{
		struct hc_cycle *c = hc_cycle_create(&cfg, &err);
		ck_assert_msg(c != NULL, "defaults must make a valid cycle: %s", err.msg);
		hc_cycle_destroy(c);
	}

	ck_assert_int_eq(parse("[cycle]\nmode = reapproach\nrepeats = 5\nsensor_sigma_um = 2\n"
			       "[motion]\nmode = manual\nconfirm_timeout_s = 1.5\n",
			       &cfg, &err),
			 0);
	ck_assert_int_eq(cfg.mode, HC_EVAL_REAPPROACH);
	ck_assert_int_eq(cfg.motion, HC_MOTION_MANUAL);
	ck_assert_int_eq(cfg.repeats, 5);
	ck_assert_double_eq_tol(cfg.sensor_sigma, 2e-6, 1e-18);
	ck_assert_int_eq(cfg.confirm_timeout_ns, 1500 * MS);

	f = open_memstream(&buf, &len);
	hc_cycle_cfg_print(f, &cfg);
	fclose(f);
	ck_assert_ptr_nonnull(strstr(buf, "[motion]\nmode = manual\n"));
	ck_assert_ptr_nonnull(strstr(buf, "repeats = 5\n"));
	/* what it prints parses back to the same values */
	{
		struct hc_cycle_cfg again;
		ck_assert_int_eq(parse(buf, &again, &err), 0);
		ck_assert_int_eq(again.confirm_timeout_ns, cfg.confirm_timeout_ns);
		ck_assert_double_eq_tol(again.sensor_sigma, cfg.sensor_sigma, 1e-18);
	}
	free(buf);

	ck_assert_double_eq(cfg.target_sigma, 0);
	ck_assert_int_eq(parse("[cycle]\ntarget_sigma_um = 0.5\nmax_repeats = 8\n", &cfg, &err), 0);
	ck_assert_double_eq_tol(cfg.target_sigma, 5e-7, 1e-18);
	ck_assert_int_eq(cfg.max_repeats, 8);
	ck_assert_int_lt(parse("[cycle]\ntarget_sigma_um = 1\nmax_repeats = 1\n", &cfg, &err), 0);
	ck_assert_str_eq(err.msg, "c.conf:3: [cycle] max_repeats = 1 is out of range [2, 100]");
	ck_assert_int_lt(parse("[cycle]\nrepeats = 0\n", &cfg, &err), 0);
	ck_assert_str_eq(err.msg, "c.conf:2: [cycle] repeats = 0 is out of range [1, 100]");
	ck_assert_int_lt(parse("[motion]\n\nmode = robot\n", &cfg, &err), 0);
	ck_assert_str_eq(err.msg, "c.conf:3: [motion] mode: 'robot' is not one of lcm|manual");
	ck_assert_int_lt(parse("[cycle]\nsettle_time = 1\n", &cfg, &err), 0);
	ck_assert_str_eq(err.msg, "c.conf:2: [cycle] unknown key 'settle_time'");
}
END_TEST

int main(void)
{
	Suite *s = suite_create("cycle");
	TCase *tc = tcase_create("core");

	tcase_add_test(tc, hold_two_axes);
	tcase_add_test(tc, reapproach_mode);
	tcase_add_test(tc, manual_mode);
	tcase_add_test(tc, commands_rejected);
	tcase_add_test(tc, start_needs_encoders);
	tcase_add_test(tc, abort_everywhere);
	tcase_add_test(tc, timeouts);
	tcase_add_test(tc, confirm_timeout);
	tcase_add_test(tc, move_failed_and_stale_status);
	tcase_add_test(tc, settling_rules);
	tcase_add_test(tc, settle_timeout_names_joint);
	tcase_add_test(tc, every_done_waits_for_the_encoders);
	tcase_add_test(tc, settle_timeout_after_approach_and_depart);
	tcase_add_test(tc, plan_outside_joint_limits);
	tcase_add_test(tc, joint_limits_edges);
	tcase_add_test(tc, failed_retraction_moves_nothing);
	tcase_add_test(tc, read_retries_and_rejection);
	tcase_add_test(tc, longest_fault_texts_kept);
	tcase_add_test(tc, controller_text_cut_marked);
	tcase_add_test(tc, controller_text_cut_between_characters);
	tcase_add_test(tc, probes_unknown_at_startup);
	tcase_add_test(tc, non_finite_reading);
	tcase_add_test(tc, moved_during_read);
	tcase_add_test(tc, plan_outcomes);
	tcase_add_test(tc, runner_faults);
	tcase_add_test(tc, probe_failures);
	tcase_add_test(tc, compute_and_store_failures);
	tcase_add_test(tc, status_and_progress);
	tcase_add_test(tc, bad_config);
	tcase_add_test(tc, config_sections);
	tcase_add_test(tc, accuracy_stop);
	tcase_add_test(tc, accuracy_sigma_corrects_the_arm);
	tcase_add_test(tc, extend_while_settling);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
