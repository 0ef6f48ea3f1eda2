/* headcald's runner: the poll loop, the execution of the cycle's actions, and the LCM callbacks
 * that hand messages to the pure translation of daemon_msg.h. */
#define _GNU_SOURCE /* pthread_setattr_default_np */
#include "daemon_private.h"
#include "hc_lcm_check.h"

#include <errno.h>
#include <math.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#define TAG_PROBE (1ULL << 32)

const char *const hcd_counter_names[HCD_COUNTERS] = {
    [HCD_C_LCM_REFUSED] = "lcm_commands_refused",
    [HCD_C_LINK_BAD_TAG] = "link_bad_tag",
    [HCD_C_LINK_OTHER_SESSION] = "link_other_session",
    [HCD_C_LINK_STALE_NONCE] = "link_stale_nonce",
    [HCD_C_LINK_OLD_SEQ] = "link_old_seq",
    [HCD_C_LINK_FUTURE_SEQ] = "link_future_seq",
    [HCD_C_STOPS_REPEATED] = "stops_repeated",
    [HCD_C_CONTROL_REFUSED] = "control_refused",
    [HCD_C_TARGETS_REFUSED] = "targets_refused",
};

#define UNAUTHENTICATED                                                                            \
	"the controller link is not authenticated ([motion] authenticate = false): anyone on "     \
	"the LCM network can move the robot"

static void queue_event(struct hcd *d, const struct hc_cycle_event *ev)
{
	if (d->evq_n >= HCD_EVQ) {
		hc_log(HC_LOG_ERR, "internal: event queue full, event %d dropped", ev->type);
		return;
	}
	d->evq[d->evq_n++] = *ev;
}

/* --- LCM out --- */

/* Publish the status; request_id/message override the cycle's (command answers). */
static void publish_status(struct hcd *d, int64_t request_id, const char *message)
{
	const struct hc_robot *r = &d->cfg.robot;
	struct hc_cycle_status st;
	struct hcd_status_words w;
	headcal_cycle_status_t msg;
	char *names[HC_MAX_JOINTS];
	double target[HC_MAX_JOINTS];
	int j;

	hc_cycle_get_status(d->cycle, &st);
	hcd_status_words(&st, d->target_kind, &w);
	memset(&msg, 0, sizeof(msg));
	msg.utime = hc_clock_utime();
	msg.robot = (char *)r->name;
	msg.request_id = message ? request_id : st.request_id;
	msg.state = w.state;
	msg.state_name = (char *)hc_cycle_state_name(st.state);
	msg.step = w.step;
	msg.num_steps = w.num_steps;
	msg.progress = st.progress;
	msg.axis = w.axis;
	msg.repeat = w.repeat;
	msg.reading = w.reading;
	msg.station = st.axis >= 0 ? hc_cycle_record(d->cycle)->plan[st.axis].station_s : 0;
	if (st.state != HC_CS_IDLE && d->target_n > 0) {
		msg.num_joints = d->target_n;
		for (j = 0; j < d->target_n; j++) {
			names[j] = (char *)r->joint[j].name;
			target[j] = d->target[j];
		}
		msg.joint_name = names;
		msg.target = target;
	}
	msg.message = (char *)(message ? message : st.msg);
	msg.fault = w.fault;
	msg.warning =
	    (char *)(d->cfg.cycle.motion == HC_MOTION_LCM && !d->authenticate ? UNAUTHENTICATED
									      : "");
	msg.num_counters = HCD_COUNTERS;
	msg.counter_name = (char **)hcd_counter_names;
	msg.counter = d->counters;
	msg.drift = d->drift;
	if (hc_lcmpub_publish(d->pub, d->ch_status, &hc_lcmpub_cycle_status, &msg) < 0)
		hc_log_limited(&d->rl_pub, HC_LOG_WARNING, "status not published: LCM ring full");
	d->last_status_pub = hc_clock_mono_ns();
}

static void notify_status(struct hcd *d)
{
	struct hc_cycle_status st;
	char line[HC_CYCLE_MSG_MAX + 8];

	hc_cycle_get_status(d->cycle, &st);
	if (st.state == HC_CS_IDLE)
		snprintf(line, sizeof(line), "idle%s%s", st.fault ? ": " : "",
			 st.fault ? st.msg : "");
	else
		snprintf(line, sizeof(line), "%s, axis %s, reading %d of %d",
			 hc_cycle_state_name(st.state), hc_axis_name(st.axis), st.readings_done + 1,
			 st.readings_total);
	/* the fault's message may hold a controller's text: one STATUS= line, nothing more */
	hc_log_sanitize(line);
	if (strcmp(line, d->last_status_line)) {
		snprintf(d->last_status_line, sizeof(d->last_status_line), "%s", line);
		sd_notifyf(0, "STATUS=%s", line);
	}
}

static void publish_joints(struct hcd *d)
{
	const struct hc_robot *r = &d->cfg.robot;
	headcal_joint_state_t msg;
	char *names[HC_MAX_JOINTS];
	int8_t valid[HC_MAX_JOINTS];
	int j;

	if (!d->have_snap)
		return;
	memset(&msg, 0, sizeof(msg));
	msg.utime = hc_clock_utime();
	msg.robot = (char *)r->name;
	msg.sync_counter = (int16_t)d->snap.sync;
	msg.sync_seq = (int64_t)d->snap.seq;
	msg.num_joints = r->n_joints;
	for (j = 0; j < r->n_joints; j++) {
		names[j] = (char *)r->joint[j].name;
		valid[j] = (d->valid >> j) & 1u;
	}
	msg.name = names;
	msg.position = d->q;
	msg.velocity = d->qd;
	msg.valid = valid;
	hc_lcmpub_publish(d->pub, d->ch_joints, &hc_lcmpub_joint_state, &msg);
}

/* --- actions --- */

static void send_move(struct hcd *d, uint32_t cycle_seq, const double *target, int n,
		      const char *what);

/* The cycle's move failed before it left: it sees a FAILED status for its seq. */
static void move_failed(struct hcd *d, uint32_t cycle_seq, const char *why)
{
	struct hc_cycle_event ev = {.type = HC_EV_MOVE_STATUS};

	hc_log(HC_LOG_ERR, "move %u not sent: %s", cycle_seq, why);
	ev.u.move.seq = cycle_seq;
	ev.u.move.status = HC_MOVE_FAILED;
	hc_cycle_event_text(&ev, why);
	queue_event(d, &ev);
}

static void do_move(struct hcd *d, const struct hc_cycle_action *a)
{
	const struct hc_robot *r = &d->cfg.robot;
	int j;

	d->target_n = a->u.move.n;
	d->target_kind = a->u.move.kind;
	memcpy(d->target, a->u.move.q, sizeof(d->target));
	if (a->u.move.manual) {
		char buf[256];
		size_t n = 0;
		/* the last check before a target leaves (the cycle checked the plan already) */
		if (hc_robot_check_target(r, a->u.move.q, a->u.move.n, buf, sizeof(buf)) < 0) {
			d->counters[HCD_C_TARGETS_REFUSED]++;
			d->target_n = 0; /* not shown to the operator either */
			move_failed(d, a->u.move.seq, buf);
			return;
		}
		for (j = 0; j < r->n_joints && n < sizeof(buf); j++)
			n += (size_t)snprintf(
			    buf + n, sizeof(buf) - n, " %s=%.4f", r->joint[j].name,
			    r->joint[j].type == HC_JOINT_REVOLUTE ? a->u.move.q[j] * 180 / M_PI
								  : a->u.move.q[j] * 1e3);
		hc_log(HC_LOG_NOTICE, "%s:%s (deg/mm); then 'headcal confirm'", a->msg, buf);
		return;
	}
	send_move(d, a->u.move.seq, a->u.move.q, a->u.move.n, a->msg);
}

/* Send (or send again, under a new wire seq) the cycle's move cycle_seq to target. */
static void send_move(struct hcd *d, uint32_t cycle_seq, const double *target, int n,
		      const char *what)
{
	const struct hc_robot *r = &d->cfg.robot;
	headcal_move_request_t msg;
	char *names[HC_MAX_JOINTS];
	double q[HC_MAX_JOINTS];
	uint8_t tag[HC_LINK_TAG_LEN];
	char why[256];
	int j;

	if (hc_robot_check_target(r, target, n, why, sizeof(why)) < 0) {
		d->counters[HCD_C_TARGETS_REFUSED]++;
		move_failed(d, cycle_seq, why);
		return;
	}
	memset(&msg, 0, sizeof(msg));
	msg.utime = hc_clock_utime();
	msg.robot = (char *)r->name;
	msg.seq = d->wire_seq + 1;
	msg.num_joints = n;
	for (j = 0; j < n; j++) {
		names[j] = (char *)r->joint[j].name;
		q[j] = target[j];
	}
	msg.joint_name = names;
	msg.target = q;
	if (d->authenticate) {
		if (!d->link.peer_nonce || d->stop_pending) {
			/* the controller announces itself twice a second: a move asked for
			 * before the first announcement (just after the start) waits for it,
			 * for a while (nonce_tick); one asked while a stop is unanswered waits
			 * for its answer, which carries the nonce the controller drew on going
			 * idle (the session's first request is a stop) */
			if (!d->nonce_wait_since)
				d->nonce_wait_since = hc_clock_mono_ns();
			d->nonce_wait_seq = cycle_seq;
			hc_log(HC_LOG_INFO, "move %u waits for the controller's %s", cycle_seq,
			       d->link.peer_nonce ? "answer to the stop" : "announcement");
			return;
		}
		hc_link_daemon_stamp(&d->link, &msg);
		if (hc_link_sign_request(&d->key, &msg, tag) < 0) {
			move_failed(d, cycle_seq, "the move request could not be signed");
			return;
		}
	}
	hc_log(HC_LOG_INFO, "move %u (seq %lld): %s", cycle_seq, (long long)msg.seq, what);
	if (hc_lcmpub_publish(d->pub, d->ch_move_req, &hc_lcmpub_move_request, &msg) < 0) {
		move_failed(d, cycle_seq, "the move request could not be queued");
		return;
	}
	d->wire_seq = msg.seq;
	d->moved = 1;
	d->move_wire = msg.seq;
	d->move_cycle_seq = cycle_seq;
	d->move_nonce = msg.nonce;
	d->move_taken = 0;
	d->move_sent = hc_clock_mono_ns();
}

/* Send a stop (a request without joints) through the publisher's urgent mailbox, which no
 * full ring refuses, and again from stop_tick until the controller answers it (or a later
 * request): pending before it is published, so that a stop that could not be sent is sent
 * again too. Every stop has a seq of its own. */
static void send_stop(struct hcd *d, int again)
{
	headcal_move_request_t m = {.utime = hc_clock_utime(), .robot = d->cfg.robot.name};
	uint8_t tag[HC_LINK_TAG_LEN];
	int64_t now = hc_clock_mono_ns();
	int rc;

	if (!d->stop_pending) {
		d->stop_pending = 1;
		d->stop_since = now;
		d->stop_relearn = 0;
	}
	d->stop_sent = now;
	d->moved = 0;
	m.seq = d->wire_seq + 1;
	d->wire_seq = d->stop_wire = m.seq; /* one that fails is not sent: the next one is */
	if (d->authenticate) {
		hc_link_daemon_stamp(&d->link, &m);
		if (hc_link_sign_request(&d->key, &m, tag) < 0) {
			hc_log_limited(&d->rl_stop, HC_LOG_ERR,
				       "stop request %lld could not be signed; trying again",
				       (long long)m.seq);
			return;
		}
	}
	rc = hc_lcmpub_publish_urgent(d->pub, d->ch_move_req, &hc_lcmpub_move_request, &m);
	if (rc < 0) {
		hc_log_limited(&d->rl_stop, HC_LOG_ERR,
			       "stop request %lld not sent: %s; trying again", (long long)m.seq,
			       strerror(-rc));
		return;
	}
	if (again)
		d->counters[HCD_C_STOPS_REPEATED]++;
	if (!again)
		hc_log(HC_LOG_INFO, "stop requested (seq %lld)", (long long)m.seq);
	else if (now - d->stop_since < 1000000000LL)
		hc_log(HC_LOG_NOTICE, "stop requested again (seq %lld): not answered yet",
		       (long long)m.seq);
	else
		hc_log_limited(&d->rl_stop, HC_LOG_WARNING,
			       "stop requested again (seq %lld): not answered for %.1f s (is the "
			       "robot controller running, with the same key?)",
			       (long long)m.seq, (now - d->stop_since) / 1e9);
}

/* Has every joint with an encoder stood still (below the settling speed) lately? */
static int at_rest(const struct hcd *d)
{
	const struct hc_robot *r = &d->cfg.robot;
	int j;

	if (!d->have_snap || hc_clock_mono_ns() - d->last_snap_mono > 100000000LL)
		return 0;
	for (j = 0; j < r->n_joints; j++) {
		double lim = r->joint[j].type == HC_JOINT_PRISMATIC ? d->cfg.cycle.speed_m
								    : d->cfg.cycle.speed_rad;
		if (!((d->cfg.cycle.encoder_mask >> j) & 1u))
			continue;
		if (!((d->valid >> j) & 1u) || fabs(d->qd[j]) > lim)
			return 0;
	}
	return 1;
}

/* An unanswered stop is sent again, every 250 ms for the first 2 s and while the encoders show
 * motion, then every 2 s, until the controller answers one (or a later request): the encoders at
 * rest are no answer, since a stop the controller never took leaves its last request replayable.
 * After 1 s without an answer the controller may have lost the daemon's session (it restarted), and
 * its nonce is learnt again from the next announcement. */
static void stop_tick(struct hcd *d, int64_t now)
{
	int64_t since, every;

	if (!d->stop_pending)
		return;
	since = now - d->stop_since;
	/* every 250 ms while the robot may move (anyone can flood LCM, and each stop the
	 * controller drops costs a period); once the encoders show rest, every 2 s */
	every = since < 2000000000LL || !at_rest(d) ? 250000000LL : 2000000000LL;
	if (d->authenticate && since > 1000000000LL && !d->stop_relearn) {
		d->stop_relearn = 1;
		hc_link_daemon_relearn(&d->link);
	}
	if (now - d->stop_sent >= every)
		send_stop(d, 1);
}

/* A move the controller has not taken 1 s after it went out (its nonce drawn again while the
 * daemon did not hear it, or a restarted controller): the next announcement teaches the nonce
 * again, and on_move_status sends the move under it. */
static void move_tick(struct hcd *d, int64_t now)
{
	if (d->authenticate && d->move_wire && !d->move_taken && d->move_sent &&
	    now - d->move_sent > 1000000000LL) {
		d->move_sent = 0; /* once per request */
		hc_link_daemon_relearn(&d->link);
	}
}

/* A move that waited 1.5 s (three announcements) for the controller fails. */
static void nonce_tick(struct hcd *d, int64_t now)
{
	struct hc_cycle_event ev = {.type = HC_EV_MOVE_STATUS};

	if (!d->nonce_wait_since || now - d->nonce_wait_since < 1500000000LL)
		return;
	d->nonce_wait_since = 0;
	ev.u.move.seq = d->nonce_wait_seq;
	ev.u.move.status = HC_MOVE_FAILED;
	if (d->link.peer_nonce)
		snprintf(ev.msg, sizeof(ev.msg),
			 "the robot controller has not answered the stop (seq %lld) on %.60s (is "
			 "it running, with the same key?)",
			 (long long)d->stop_wire, d->ch_move_status);
	else
		snprintf(ev.msg, sizeof(ev.msg),
			 "the robot controller has not announced itself: no authenticated status "
			 "on %.60s (is it running, with the same key?)",
			 d->ch_move_status);
	hc_log(HC_LOG_ERR, "move %u not sent: %s", d->nonce_wait_seq, ev.msg);
	hcd_feed(d, &ev);
}

static void do_modbus(struct hcd *d, const struct hc_cycle_action *a)
{
	struct hc_modbus_request req = {0};
	int sensor = a->axis >= 0 ? d->sensor_of_axis[a->axis] : -1;
	int probe = a->type == HC_ACT_PROBE;
	uint32_t id = probe ? a->u.probe.id : a->u.sample.id;
	struct hc_cycle_event ev = {.type = probe ? HC_EV_PROBE_DONE : HC_EV_READING};
	int rc = -ENODEV;

	if (sensor >= 0 && d->mb) {
		req.sensor = sensor;
		req.op = !probe		     ? HC_MODBUS_SAMPLE
			 : a->u.probe.extend ? HC_MODBUS_EXTEND
					     : HC_MODBUS_RETRACT;
		req.samples = 0;
		req.tag = (probe ? TAG_PROBE : 0) | id;
		rc = hc_modbus_submit(d->mb, &req);
		if (rc == 0)
			return;
	}
	if (probe) {
		ev.u.probe.id = id;
		ev.u.probe.ok = 0;
		ev.u.probe.extended = a->u.probe.extend ? 0 : 1;
	} else {
		ev.u.reading.id = id;
	}
	snprintf(ev.msg, sizeof(ev.msg), "sensor request for axis %s not queued: %s",
		 hc_axis_name(a->axis), strerror(-rc));
	queue_event(d, &ev);
}

static void do_timer(struct hcd *d, int64_t ns)
{
	struct itimerspec its = {0};

	if (ns > 0) {
		its.it_value.tv_sec = ns / 1000000000LL;
		its.it_value.tv_nsec = ns % 1000000000LL;
		if (its.it_value.tv_sec == 0 && its.it_value.tv_nsec == 0)
			its.it_value.tv_nsec = 1;
	}
	timerfd_settime(d->tfd_cycle, 0, &its, NULL);
}

static void do_store(struct hcd *d)
{
	struct hc_cycle_event ev = {.type = HC_EV_STORED};
	struct hc_error err;

	hc_error_clear(&err);
	d->result_id[0] = '\0';
	if (hc_store_save(d->store, d->result, hc_clock_utime(), d->result_id, sizeof(d->result_id),
			  &err) == 0) {
		ev.u.done.ok = 1;
		snprintf(ev.msg, sizeof(ev.msg), "result %s stored", d->result_id);
		hc_log(HC_LOG_NOTICE, "result %s stored in %s", d->result_id,
		       hc_store_dir(d->store));
		hcd_history_stored(d);
	} else {
		hc_cycle_event_text(&ev, err.msg);
		hc_log(HC_LOG_ERR, "%s", err.msg);
	}
	queue_event(d, &ev);
}

static void execute(struct hcd *d, const struct hc_cycle_actions *out)
{
	int i;

	for (i = 0; i < out->n; i++) {
		const struct hc_cycle_action *a = &out->a[i];
		struct hc_cycle_event ev;
		struct hc_error err;

		switch (a->type) {
		case HC_ACT_REPLY: {
			char msg[HCD_ANSWER_MAX], what[HC_CYCLE_MSG_MAX];
			if (a->u.reply.ok && d->verify.request_id == a->u.reply.request_id)
				snprintf(what, sizeof(what), "check of calibration %s: %.180s",
					 d->verify.ref.id, a->msg);
			else
				snprintf(what, sizeof(what), "%s", a->msg);
			hcd_answer(msg, sizeof(msg), a->u.reply.ok, what);
			hc_log(a->u.reply.ok ? HC_LOG_INFO : HC_LOG_NOTICE, "command %lld %s",
			       (long long)a->u.reply.request_id, msg);
			hcd_seen_answer(&d->seen, a->u.reply.request_id, msg);
			publish_status(d, a->u.reply.request_id, msg);
			hcd_control_answer(d, a->u.reply.request_id, a->u.reply.ok, msg);
			break;
		}
		case HC_ACT_STATUS: {
			struct hc_cycle_status st;
			int64_t now = hc_clock_mono_ns();
			hc_cycle_get_status(d->cycle, &st);
			if (st.state != d->state_last) {
				if (d->state_last == HC_CS_IDLE)
					memset(d->state_s, 0, sizeof(d->state_s));
				else
					d->state_s[d->state_last] += (now - d->state_since) / 1e9;
				d->state_last = st.state;
				d->state_since = now;
			}
			if (st.state == HC_CS_IDLE && st.fault)
				hc_log(HC_LOG_ERR, "calibration stopped (%s): %s",
				       hc_fault_name(st.fault), st.msg);
			else
				hc_log(HC_LOG_DEBUG, "%s: %s", hc_cycle_state_name(st.state),
				       st.msg);
			publish_status(d, 0, NULL);
			notify_status(d);
			hcd_control_status(d);
			break;
		}
		case HC_ACT_PLAN:
			hcd_plan(d, a->u.plan.axes, &ev);
			hcd_verify_plan(d, &ev);
			hcd_publish_plan(d, hc_cycle_record(d->cycle)->request_id);
			ev.now_ns = hc_clock_mono_ns();
			queue_event(d, &ev);
			break;
		case HC_ACT_MOVE:
			do_move(d, a);
			break;
		case HC_ACT_STOP_MOTION:
			d->target_n = 0;
			d->nonce_wait_since = 0; /* a move that never left */
			/* also after a move was answered: a failed move may leave other joints
			 * moving, a done one may not have settled, and the cycle does not stop
			 * without a reason (tests/faults/test_live_faults.c) */
			if (d->cfg.cycle.motion == HC_MOTION_LCM &&
			    (d->move_wire || d->stop_pending || d->moved)) {
				/* its answers (FAILED: stopped) are expected, not counted as old */
				d->prev_move_wire = d->move_wire ? d->move_wire : d->prev_move_wire;
				d->move_wire = 0;
				send_stop(d, 0);
			}
			break;
		case HC_ACT_PROBE:
		case HC_ACT_SAMPLE:
			do_modbus(d, a);
			break;
		case HC_ACT_TIMER:
			d->timer_token = a->u.timer.token;
			do_timer(d, a->u.timer.timeout_ns);
			break;
		case HC_ACT_TIMER_CANCEL:
			do_timer(d, 0);
			break;
		case HC_ACT_COMPUTE:
			memset(&ev, 0, sizeof(ev));
			ev.type = HC_EV_COMPUTED;
			ev.u.done.ok = hcd_compute(d, &err) == 0;
			if (!ev.u.done.ok)
				hc_cycle_event_text(&ev, err.msg);
			queue_event(d, &ev);
			break;
		case HC_ACT_PUBLISH_RESULT:
			/* stored first, so that the message carries the id of the file */
			do_store(d);
			hcd_publish_result(d);
			break;
		case HC_ACT_STORE:
			break; /* done with the publication, HC_EV_STORED is queued */
		case HC_ACT_COUNT:
			break;
		}
	}
}

void hcd_feed(struct hcd *d, const struct hc_cycle_event *ev0)
{
	struct hc_cycle_actions out;
	struct hc_cycle_event ev = *ev0;

	if (!ev.now_ns)
		ev.now_ns = hc_clock_mono_ns();
	hc_cycle_step(d->cycle, &ev, &out);
	execute(d, &out);
	if (d->feeding)
		return;
	d->feeding = 1;
	while (d->evq_n > 0) {
		struct hc_cycle_event next = d->evq[0];
		memmove(d->evq, d->evq + 1, sizeof(d->evq[0]) * (size_t)(d->evq_n - 1));
		d->evq_n--;
		if (!next.now_ns)
			next.now_ns = hc_clock_mono_ns();
		hc_cycle_step(d->cycle, &next, &out);
		execute(d, &out);
	}
	d->feeding = 0;
}

/* --- LCM in --- */

static void reject(struct hcd *d, int64_t id, const char *why)
{
	char msg[HCD_ANSWER_MAX];

	hcd_answer(msg, sizeof(msg), 0, why);
	hc_log_limited(&d->rl_cmd, HC_LOG_NOTICE, "command %lld %s", (long long)id, msg);
	publish_status(d, id, msg); /* not kept: a refused command resent is refused again */
}

/* headcal_command_t in the words of the intake (daemon_msg.h): codes it does not name -1. */
static void command_from_lcm(const headcal_command_t *m, struct hcd_cmd *c)
{
	int i;

	memset(c, 0, sizeof(*c));
	c->robot = m->robot;
	c->request_id = m->request_id;
	c->type = m->command == HEADCAL_COMMAND_T_START	    ? HCD_CMD_START
		  : m->command == HEADCAL_COMMAND_T_ABORT   ? HCD_CMD_ABORT
		  : m->command == HEADCAL_COMMAND_T_CONFIRM ? HCD_CMD_CONFIRM
							    : -1;
	c->repeats = m->repeats;
	c->mode = m->mode == HEADCAL_COMMAND_T_MODE_DEFAULT	 ? HCD_MODE_DEFAULT
		  : m->mode == HEADCAL_COMMAND_T_MODE_HOLD	 ? HCD_MODE_HOLD
		  : m->mode == HEADCAL_COMMAND_T_MODE_REAPPROACH ? HCD_MODE_REAPPROACH
								 : -1;
	c->n_axes = m->num_axes;
	for (i = 0; i < m->num_axes && i < 2; i++)
		c->axes[i] = m->axes[i] == HEADCAL_COMMAND_T_AXIS_X   ? HC_AXIS_X
			     : m->axes[i] == HEADCAL_COMMAND_T_AXIS_Y ? HC_AXIS_Y
								      : -1;
}

static void on_command(const lcm_recv_buf_t *rbuf, const char *channel, const headcal_command_t *m,
		       void *user)
{
	struct hcd *d = user;
	struct hcd_intake_ctx ctx = {.robot = d->cfg.robot.name, .stopping = d->stop_requested};
	struct hcd_cmd cmd;
	struct hc_cycle_event ev;
	const char *answer;
	char why[HC_CYCLE_MSG_MAX];

	(void)rbuf;
	(void)channel;
	ctx.sensor_of_axis[0] = d->sensor_of_axis[0];
	ctx.sensor_of_axis[1] = d->sensor_of_axis[1];
	command_from_lcm(m, &cmd);
	switch (hcd_lcm_intake(&ctx, d->cfg.daemon.lcm_commands, &d->seen, &cmd, &ev, &answer, why,
			       sizeof(why))) {
	case HCD_LCM_OTHER_ROBOT:
		hc_log_limited(&d->rl_cmd, HC_LOG_NOTICE, "%s", why);
		return;
	case HCD_LCM_REPEAT:
		/* a resend (its answer was lost) or a late duplicate of an executed command: not
		 * executed again, the first answer repeated */
		hc_log(HC_LOG_DEBUG, "command %lld seen before: not executed again, answer '%s'",
		       (long long)cmd.request_id, answer);
		if (answer[0])
			publish_status(d, cmd.request_id, answer);
		return;
	case HCD_LCM_POLICY:
		d->counters[HCD_C_LCM_REFUSED]++;
		/* fall through */
	case HCD_LCM_REFUSED:
		reject(d, cmd.request_id, why);
		return;
	case HCD_LCM_EXECUTE:
		break;
	}
	hcd_feed(d, &ev);
}

static void on_move_status(const lcm_recv_buf_t *rbuf, const char *channel,
			   const headcal_move_status_t *m, void *user)
{
	struct hcd *d = user;
	struct hc_cycle_event ev = {.type = HC_EV_MOVE_STATUS};

	(void)rbuf;
	(void)channel;
	if (!d->authenticate && (!m->robot || strcmp(m->robot, d->cfg.robot.name)))
		return;
	if (d->authenticate) {
		/* checked against the seq it names when that is one the daemon expects answers
		 * for (the move in flight, a stop, the move a stop superseded); otherwise against
		 * the one outstanding, which tells an old seq from a future one */
		int64_t expect = d->stop_pending ? d->stop_wire : d->move_wire;
		enum hc_link_verdict v;

		if (m->seq > 0 && (m->seq == d->move_wire || m->seq == d->prev_move_wire ||
				   (d->stop_pending && m->seq == d->stop_wire)))
			expect = m->seq;
		v = hc_link_daemon_check(&d->link, &d->key, m, expect);
		if (v == HC_LINK_OTHER_ROBOT)
			return; /* another robot's, on a shared channel name */
		if (v != HC_LINK_OK) {
			d->counters[HCD_C_LINK_BAD_TAG + (v - HC_LINK_BAD_TAG)]++;
			hc_log_limited(&d->rl_link, HC_LOG_WARNING,
				       "move status (seq %lld, status %d) dropped: %s",
				       (long long)m->seq, m->status, hc_link_verdict_name(v));
			return;
		}
	}
	if (m->seq == 0 && m->status == HEADCAL_MOVE_STATUS_T_IDLE) {
		/* the session's first request is a stop: the controller follows this session
		 * before anything moves, and stops it whatever nonce a replay teaches us */
		if (d->authenticate && d->link.peer_nonce && d->wire_seq == 0) {
			send_stop(d, 0);
			return;
		}
		if (d->nonce_wait_since && d->link.peer_nonce &&
		    !d->stop_pending) { /* the move that waited */
			d->nonce_wait_since = 0;
			send_move(d, d->nonce_wait_seq, d->target, d->target_n,
				  "sent once the controller announced itself");
			return;
		}
		/* the controller's nonce changed while a request it has not taken is out (it
		 * went out with the old one): send it again under the new one */
		if (d->authenticate && d->move_wire && !d->move_taken &&
		    d->link.peer_nonce != d->move_nonce) {
			hc_log(HC_LOG_NOTICE,
			       "move %u (seq %lld) not taken by the controller: its "
			       "nonce changed; sending it again",
			       d->move_cycle_seq, (long long)d->move_wire);
			d->prev_move_wire = d->move_wire;
			send_move(d, d->move_cycle_seq, d->target, d->target_n, "again");
		}
		return;
	}
	if (m->seq <= 0 || m->status < HEADCAL_MOVE_STATUS_T_ACCEPTED ||
	    m->status > HEADCAL_MOVE_STATUS_T_FAILED)
		return; /* nothing we know */
	if (d->stop_pending && m->seq >= d->stop_wire) {
		/* the controller took the stop, or a request after it: nothing before it can
		 * be taken any more */
		hc_log(HC_LOG_INFO, "stop (seq %lld) answered%s: %s", (long long)d->stop_wire,
		       m->seq > d->stop_wire ? " by a later request's status" : "",
		       m->status == HEADCAL_MOVE_STATUS_T_FAILED ? "failed" : "done");
		d->stop_pending = 0;
		if (d->nonce_wait_since && d->link.peer_nonce) { /* the move that waited */
			d->nonce_wait_since = 0;
			send_move(d, d->nonce_wait_seq, d->target, d->target_n,
				  "sent once the controller answered the stop");
		}
		if (m->seq == d->stop_wire)
			return;
	}
	if (!d->move_wire || m->seq != d->move_wire)
		return; /* a superseded move's answer, or another's */
	d->move_taken = 1;
	ev.u.move.seq = d->move_cycle_seq;
	ev.u.move.status = m->status == HEADCAL_MOVE_STATUS_T_ACCEPTED ? HC_MOVE_ACCEPTED
			   : m->status == HEADCAL_MOVE_STATUS_T_MOVING ? HC_MOVE_MOVING
			   : m->status == HEADCAL_MOVE_STATUS_T_DONE   ? HC_MOVE_DONE
								       : HC_MOVE_FAILED;
	if (ev.u.move.status == HC_MOVE_DONE || ev.u.move.status == HC_MOVE_FAILED)
		d->move_wire = 0;	      /* answered: a repeat of it is old from now on */
	hc_cycle_event_text(&ev, m->message); /* the controller's words */
	hcd_feed(d, &ev);
}

/* LCM's generated subscription stubs decode without checking the lengths on the wire: one
 * crafted datagram crashes the daemon or makes it allocate gigabytes (hc_lcm_check.h,
 * tests/fuzz/fuzz_lcm_command). Decode through the checked decoders instead. */
static void on_command_raw(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
	struct hcd *d = user;
	headcal_command_t m;

	if (hc_lcm_decode_command(rbuf->data, rbuf->data_size, &m) < 0) {
		hc_log_limited(&d->rl_cmd, HC_LOG_NOTICE,
			       "malformed command on %s (%u bytes): ignored", channel,
			       rbuf->data_size);
		return;
	}
	on_command(rbuf, channel, &m, user);
	headcal_command_t_decode_cleanup(&m);
}

static void on_move_status_raw(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
	struct hcd *d = user;
	headcal_move_status_t m;

	if (hc_lcm_decode_move_status(rbuf->data, rbuf->data_size, &m) < 0) {
		hc_log_limited(&d->rl_link, HC_LOG_NOTICE,
			       "malformed move status on %s (%u bytes): ignored", channel,
			       rbuf->data_size);
		return;
	}
	on_move_status(rbuf, channel, &m, user);
	headcal_move_status_t_decode_cleanup(&m);
}

/* --- field I/O in --- */

/* Encoder i sent a boot-up after start-up: it lost power or reset, and came back with its
 * makers' defaults. A calibration that was running fails at once, whatever the node does
 * next; the reconfiguration thread configures it again (on_reconf says how that went). */
static void on_reboot(struct hcd *d, int i, uint64_t boots)
{
	const struct hc_encoder_cfg *c = &d->cfg.can.enc[i];
	char msg[HC_CYCLE_TEXT_MAX];

	d->boots[i] = boots;
	snprintf(msg, sizeof(msg), "encoder of joint %s (node %d) rebooted (boot-up)", c->joint,
		 c->node_id);
	hc_log(HC_LOG_WARNING, "%s; %s", msg,
	       c->configure ? "configuring it again" : "starting it again (configure = no)");
	if (hc_cycle_busy(d->cycle)) {
		struct hc_cycle_event f = {.type = HC_EV_FAULT};
		f.u.fault.code = HC_FAULT_ENCODER;
		snprintf(f.msg, sizeof(f.msg), "%s", msg);
		hcd_feed(d, &f);
	}
}

static void on_reconf(struct hcd *d)
{
	struct hc_co_reconf_result res;

	while (hc_co_reconf_result(d->reconf, &res) == 1) {
		const struct hc_encoder_cfg *c = &d->cfg.can.enc[res.encoder];

		if (res.rc < 0) {
			hc_log_limited(
			    &d->rl_enc, HC_LOG_ERR,
			    "encoder %s (node %d) after its reboot: %s (tried again every "
			    "%d ms)",
			    c->joint, c->node_id, res.msg, HC_CO_RECONF_RETRY_MS);
			continue;
		}
		hc_log(HC_LOG_NOTICE,
		       "encoder %s (node %d) configured again after its reboot and started "
		       "(%.0f ms)",
		       c->joint, c->node_id, res.took_ns / 1e6);
		/* the same device as at start-up (hc_canopen_reconfigure fails on another):
		 * results keep naming it rightly */
	}
}

static void on_snapshot(struct hcd *d)
{
	struct hc_cycle_event ev = {.type = HC_EV_JOINTS};
	const struct hc_robot *r = &d->cfg.robot;
	unsigned valid = 0, need = 0;
	char bad[128] = "";
	int i;

	if (hc_acq_snapshot(d->acq, &d->snap) < 0)
		return;
	if (d->snap.seq == d->last_snap_seq)
		return;
	d->last_snap_seq = d->snap.seq;
	d->have_snap = 1;
	if (d->stalled) { /* on_tick stopped feeding the watchdog; it feeds again from now */
		hc_log(HC_LOG_NOTICE,
		       "the acquisition thread publishes again after %.0f ms; the watchdog is "
		       "fed again",
		       (hc_clock_mono_ns() - d->last_snap_mono) / 1e6);
		d->stalled = 0;
	}
	d->last_snap_mono = hc_clock_mono_ns();
	for (i = 0; i < d->snap.n_joints; i++) {
		int j = d->snap.joint_index[i];
		const struct hc_joint_state *js = &d->snap.joint[i];
		if (js->boots != d->boots[i])
			on_reboot(d, i, js->boots);
		if (j < 0 || j >= r->n_joints)
			continue;
		need |= 1u << j;
		d->q[j] = js->pos;
		d->qd[j] = js->vel;
		if ((js->flags & HC_JS_VALID) && (js->flags & HC_JS_HEARTBEAT))
			valid |= 1u << j;
		else if (!bad[0])
			snprintf(bad, sizeof(bad), "encoder of joint %s: %s", r->joint[j].name,
				 !(js->flags & HC_JS_HEARTBEAT) ? "heartbeat lost"
								: "no valid position");
	}
	d->valid = valid;
	if (!d->ready && valid == need && need) {
		d->ready = 1;
		hc_log(HC_LOG_NOTICE, "encoders answer; ready");
		sd_notify(0, "READY=1\nSTATUS=idle");
	}
	if (d->ready && valid != need) {
		int64_t now = hc_clock_mono_ns();
		if (!d->invalid_since)
			d->invalid_since = now;
		if (now - d->invalid_since < (int64_t)(d->cfg.daemon.encoder_grace_ms * 1e6))
			return; /* a missed sample or two: wait it out, the cycle sees nothing */
		if (!d->enc_fault)
			hc_log(HC_LOG_WARNING, "%s", bad);
		d->enc_fault = 1;
		if (hc_cycle_busy(d->cycle)) {
			struct hc_cycle_event f = {.type = HC_EV_FAULT};
			f.u.fault.code = HC_FAULT_ENCODER;
			snprintf(f.msg, sizeof(f.msg), "%s", bad);
			hcd_feed(d, &f);
		}
	} else if (valid == need) {
		d->invalid_since = 0;
		if (d->enc_fault) {
			d->enc_fault = 0;
			hc_log(HC_LOG_NOTICE, "every encoder answers again");
		}
	}
	ev.u.joints.n = r->n_joints;
	ev.u.joints.valid_mask = valid;
	memcpy(ev.u.joints.q, d->q, sizeof(d->q));
	memcpy(ev.u.joints.qd, d->qd, sizeof(d->qd));
	hcd_feed(d, &ev);
}

static void on_modbus(struct hcd *d)
{
	struct hc_modbus_result res;

	while (hc_modbus_result(d->mb, &res) > 0) {
		struct hc_cycle_event ev;
		memset(&ev, 0, sizeof(ev));
		if (res.tag & TAG_PROBE) {
			ev.type = HC_EV_PROBE_DONE;
			ev.u.probe.id = (uint32_t)res.tag;
			ev.u.probe.ok = res.status == 0;
			ev.u.probe.extended =
			    res.op == HC_MODBUS_EXTEND ? res.status == 0 : res.status != 0;
		} else {
			const struct hc_sensor_cfg *s = &d->cfg.sensors.sensor[res.sensor];
			headcal_sensor_reading_t m;
			memset(&m, 0, sizeof(m));
			ev.type = HC_EV_READING;
			ev.u.reading.id = (uint32_t)res.tag;
			ev.u.reading.ok = res.status == 0;
			ev.u.reading.value = res.sample.axis_m;
			ev.u.reading.spread = res.sample.spread;
			ev.u.reading.n = res.sample.n;
			m.utime = hc_clock_utime();
			m.robot = d->cfg.robot.name;
			m.sensor_id = (char *)s->name;
			m.axis = (int8_t)s->axis;
			m.value = res.sample.mean;
			m.valid = res.status == 0;
			m.raw = s->fmt.scale != 0
				    ? llround((res.sample.mean - s->fmt.offset) / s->fmt.scale)
				    : 0;
			hc_lcmpub_publish(d->pub, d->ch_sensors, &hc_lcmpub_sensor_reading, &m);
		}
		if (res.status < 0) {
			hc_cycle_event_text(&ev, res.msg);
			hc_log_limited(&d->rl_enc, HC_LOG_WARNING, "%s", res.msg);
		}
		hcd_feed(d, &ev);
	}
}

/* --- signals and the periodic tick --- */

static void reload(struct hcd *d)
{
	struct hc_config *nc;
	struct hcd_reload what;
	struct hc_error err;

	if (hc_cycle_busy(d->cycle)) {
		hc_log(HC_LOG_WARNING, "SIGHUP: a calibration is running; the config is not "
				       "reloaded (send SIGHUP again when idle)");
		return;
	}
	nc = malloc(sizeof(*nc));
	if (!nc)
		return;
	hc_error_clear(&err);
	if (hc_config_load(d->cfg.path, nc, &err) < 0) {
		hc_log(HC_LOG_ERR, "SIGHUP: %s; keeping the running configuration", err.msg);
		free(nc);
		return;
	}
	hcd_reload_check(&d->cfg, nc, &what);
	if (what.refused) {
		hc_log(HC_LOG_ERR, "%s", what.warning);
		free(nc);
		return;
	}
	if (what.restart_needed)
		hc_log(HC_LOG_WARNING, "%s", what.warning);
	if (hc_cycle_reconfigure(d->cycle, &nc->cycle, &err) < 0) {
		hc_log(HC_LOG_ERR, "SIGHUP: %s", err.msg);
		free(nc);
		return;
	}
	hcd_reload_apply(&d->cfg, nc, &what);
	hc_log_set_level(nc->daemon.log_level);
	free(nc);
	hc_log(HC_LOG_NOTICE, "SIGHUP: configuration reloaded from %s", d->cfg.path);
}

static void on_signal(struct hcd *d)
{
	struct signalfd_siginfo si;

	while (read(d->sfd, &si, sizeof(si)) == sizeof(si)) {
		if (si.ssi_signo == SIGHUP) {
			reload(d);
			continue;
		}
		if (d->stop_requested)
			continue;
		d->stop_requested = 1;
		d->stop_deadline =
		    hc_clock_mono_ns() + d->cfg.cycle.probe_timeout_ns + 2000000000LL;
		if (hc_cycle_busy(d->cycle)) {
			struct hc_cycle_event ev = {.type = HC_EV_ABORT};
			hc_log(HC_LOG_NOTICE, "%s: aborting the calibration safely",
			       strsignal((int)si.ssi_signo));
			hcd_feed(d, &ev);
		} else {
			hc_log(HC_LOG_NOTICE, "%s: stopping", strsignal((int)si.ssi_signo));
		}
	}
}

static void on_tick(struct hcd *d)
{
	uint64_t n;
	int64_t now = hc_clock_mono_ns();
	int64_t status_ns = (int64_t)(1e9 / d->cfg.daemon.status_hz);

	if (read(d->tfd_tick, &n, sizeof(n)) != sizeof(n))
		return;
	d->ticks++;
	stop_tick(d, now);
	move_tick(d, now);
	nonce_tick(d, now);
	if (!d->ready)
		return; /* live state and status start with READY=1 */
	publish_joints(d);
	if (now - d->last_status_pub >= status_ns)
		publish_status(d, 0, NULL);
	/* the watchdog is fed only while the acquisition thread publishes too */
	if (d->ready) {
		int stalled = now - d->last_snap_mono > (int64_t)(d->cfg.daemon.stall_ms * 1e6);
		if (stalled && !d->stalled) {
			hc_log(HC_LOG_ERR,
			       "the acquisition thread has published nothing for %.0f ms; "
			       "the watchdog is no longer fed",
			       (now - d->last_snap_mono) / 1e6);
			if (hc_cycle_busy(d->cycle)) {
				struct hc_cycle_event ev = {.type = HC_EV_FAULT};
				ev.u.fault.code = HC_FAULT_ENCODER;
				snprintf(ev.msg, sizeof(ev.msg), "the acquisition thread stalled");
				hcd_feed(d, &ev);
			}
		}
		d->stalled = stalled;
		if (!stalled && d->watchdog_usec &&
		    now - d->last_watchdog >= (int64_t)d->watchdog_usec * 1000 / 2) {
			sd_notify(0, "WATCHDOG=1");
			d->last_watchdog = now;
		}
	}
}

static void set_tick(struct hcd *d)
{
	struct itimerspec its = {0};
	int64_t ns = (int64_t)(1e9 / d->cfg.daemon.joints_hz);

	its.it_interval.tv_sec = ns / 1000000000LL;
	its.it_interval.tv_nsec = ns % 1000000000LL;
	its.it_value = its.it_interval;
	timerfd_settime(d->tfd_tick, 0, &its, NULL);
}

int hcd_run(struct hcd *d)
{
	struct pollfd pfd[7 + 1 + HCD_CONN];
	int n = 0, i_sig, i_cyc, i_tick, i_acq, i_lcm, i_mb = -1, i_reconf = -1, i_ctl, n_ctl;

	d->start_mono = hc_clock_mono_ns();
	set_tick(d);
	i_sig = n, pfd[n++] = (struct pollfd){.fd = d->sfd, .events = POLLIN};
	i_cyc = n, pfd[n++] = (struct pollfd){.fd = d->tfd_cycle, .events = POLLIN};
	i_tick = n, pfd[n++] = (struct pollfd){.fd = d->tfd_tick, .events = POLLIN};
	i_acq = n, pfd[n++] = (struct pollfd){.fd = hc_acq_eventfd(d->acq), .events = POLLIN};
	i_lcm = n, pfd[n++] = (struct pollfd){.fd = lcm_get_fileno(d->lcm), .events = POLLIN};
	if (d->mb)
		i_mb = n, pfd[n++] = (struct pollfd){.fd = hc_modbus_fd(d->mb), .events = POLLIN};
	if (d->reconf)
		i_reconf = n,
		pfd[n++] = (struct pollfd){.fd = hc_co_reconf_fd(d->reconf), .events = POLLIN};
	i_ctl = n; /* the control socket and its connections, last: they change */

	for (;;) {
		int rc;

		n_ctl = hcd_control_fds(d, pfd + i_ctl, 1 + HCD_CONN);
		n = i_ctl + n_ctl;
		/* a stop still unanswered keeps the daemon until the deadline: the controller may
		 * not have taken it, and a request it never got stays valid until it does */
		if (d->stop_requested && ((!hc_cycle_busy(d->cycle) && !d->stop_pending) ||
					  hc_clock_mono_ns() > d->stop_deadline)) {
			if (hc_cycle_busy(d->cycle))
				hc_log(HC_LOG_ERR, "stopping before the abort finished: the probe "
						   "may still be extended");
			if (d->stop_pending)
				hc_log(HC_LOG_ERR,
				       "stopping with the stop request (seq %lld) not answered by "
				       "the robot controller",
				       (long long)d->stop_wire);
			publish_status(d, 0, NULL);
			hcd_control_status(d);
			hcd_control_close(d);
			sd_notify(0, "STOPPING=1\nSTATUS=stopping");
			return 0;
		}
		if (!d->ready && hc_clock_mono_ns() - d->start_mono >
				     (int64_t)(d->cfg.daemon.encoder_timeout_s * 1e9)) {
			hc_log(HC_LOG_ERR, "the encoders did not answer within %.1f s",
			       d->cfg.daemon.encoder_timeout_s);
			return -ETIMEDOUT;
		}
		rc = poll(pfd, (nfds_t)n, 1000);
		if (rc < 0) {
			if (errno == EINTR)
				continue;
			hc_log(HC_LOG_ERR, "poll: %s", strerror(errno));
			return -errno;
		}
		if (pfd[i_sig].revents & POLLIN)
			on_signal(d);
		if (pfd[i_acq].revents & POLLIN) {
			uint64_t v;
			if (read(pfd[i_acq].fd, &v, sizeof(v)) < 0 && errno != EAGAIN)
				hc_log(HC_LOG_ERR, "acquisition eventfd: %s", strerror(errno));
			on_snapshot(d);
		}
		if (pfd[i_lcm].revents & POLLIN)
			lcm_handle_timeout(d->lcm, 0);
		if (i_mb >= 0 && (pfd[i_mb].revents & POLLIN))
			on_modbus(d);
		if (i_reconf >= 0 && (pfd[i_reconf].revents & POLLIN))
			on_reconf(d);
		if (pfd[i_cyc].revents & POLLIN) {
			uint64_t v;
			if (read(d->tfd_cycle, &v, sizeof(v)) == sizeof(v)) {
				struct hc_cycle_event ev = {.type = HC_EV_TIMEOUT};
				ev.u.timeout.token = d->timer_token;
				hcd_feed(d, &ev);
			}
		}
		if (pfd[i_tick].revents & POLLIN)
			on_tick(d);
		hcd_control_ready(d, pfd + i_ctl, n_ctl);
	}
}

static int open_can(struct hcd *d, struct hc_error *err)
{
	const struct hc_can_cfg *c = &d->cfg.can;
	struct hc_can_opts o = {0};
	struct can_filter f[HC_CAN_MAX_FILTERS];
	struct hc_acq_cfg ac;
	struct hc_acq_rt rt;
	int n, rc;

	if (!c->present || c->n_encoders == 0)
		return hc_error_set(err, -EINVAL,
				    "%s: no [can] section with [encoder ...] sections: headcald "
				    "reads the joints itself",
				    d->cfg.path);
	d->co = hc_canopen_create(c, err);
	if (!d->co)
		return -EINVAL;
	n = hc_canopen_filters(d->co, f, HC_CAN_MAX_FILTERS);
	if (n < 0)
		return hc_error_set(err, n, "too many CAN filters");
	o.backend = c->backend;
	snprintf(o.name, sizeof(o.name), "%s", c->backend == HC_CAN_LOCAL ? c->bus : c->interface);
	o.rcvbuf = c->rcvbuf;
	o.err_mask = c->error_frames ? CAN_ERR_MASK : 0;
	d->can = hc_can_open(&o, f, n, err);
	if (!d->can)
		return -EIO;
	rc = hc_canopen_startup(d->co, d->can, err);
	if (rc < 0)
		return rc;
	hcd_log_encoders(d);
	/* SDO off the acquisition thread: a rebooted node is configured again from here */
	hc_error_clear(err); /* NULL with no error: nothing to configure again */
	d->reconf = hc_co_reconf_create(c, &o, d->co, err);
	if (!d->reconf && err->code)
		return err->code;
	if (d->reconf && (rc = hc_co_reconf_start(d->reconf, err)) < 0)
		return rc;
	hc_acq_cfg_from_can(&ac, c);
	d->acq = hc_acq_create(&ac, d->can, d->co, err);
	if (!d->acq)
		return -EINVAL;
	rc = hc_acq_start(d->acq, &rt, err);
	if (rc < 0)
		return rc;
	if (rt.msg[0])
		hc_log(HC_LOG_WARNING, "acquisition thread: %s", rt.msg);
	return 0;
}

/* The largest message headcald publishes, flattened as the LCM ring copies it (hc_lcmpub.h),
 * bounded from the config: a result of HC_EVAL_MAX_PAIRS pairs on both axes (a start may ask
 * for that many) with every string at its longest, then a quarter more and rounded up to
 * 4 KiB. With memory locked the ring is resident in full, lcm_ring_slots times this
 * (docs/daemon.md, "Memory"): 64 KiB slots held 4 MiB for messages of a few kB. */
static size_t lcm_slot_bytes(const struct hc_config *cfg)
{
	const size_t str = HC_NAME_MAX + 1, align = 16, nj = (size_t)cfg->robot.n_joints;
	const size_t pairs = HC_EVAL_MAX_PAIRS;
	size_t result, status, plan, big;

	/* robot, id, message, requested_by, frame_note; per axis: sensor id, joint names (a
	 * pointer and a copy each), q, then s1, s2, raw1, raw2, theta1, theta2 */
	result = sizeof(headcal_result_t) + 4 * str + sizeof(HC_EVAL_FRAME_NOTE) +
		 2 * (sizeof(headcal_result_axis_t) + HC_SENSOR_NAME_MAX + nj * (8 + 17 + 8) +
		      6 * pairs * 8) +
		 32 * align;
	/* robot, state, message and the rest short; joints; the counters' names and values */
	status = sizeof(headcal_cycle_status_t) + 6 * str + HC_CYCLE_MSG_MAX + nj * (8 + 17 + 8) +
		 HCD_COUNTERS * (8 + str + 8) + 32 * align;
	/* per axis: its note, joint names, q (the daemon sends no error curves) */
	plan = sizeof(headcal_plan_t) + 2 * str +
	       2 * (sizeof(headcal_plan_axis_t) + HC_CYCLE_MSG_MAX + nj * (8 + 17 + 8)) +
	       32 * align;
	big = result > status ? result : status;
	big = big > plan ? big : plan;
	big += big / 4;
	return (big + 4095) / 4096 * 4096;
}

struct hcd *hcd_create(const struct hc_config *cfg, struct hc_error *err)
{
	struct hcd *d = calloc(1, sizeof(*d));
	sigset_t mask;
	int i;

	if (!d) {
		hc_error_set(err, -ENOMEM, "out of memory");
		return NULL;
	}
	d->sfd = d->tfd_cycle = d->tfd_tick = d->listen_fd = -1;
	d->requested_uid = -1;
	d->cfg = *cfg;
	d->rl_enc = (struct hc_ratelimit){.interval_ns = 10000000000LL, .burst = 5};
	d->rl_cmd = (struct hc_ratelimit){.interval_ns = 10000000000LL, .burst = 10};
	d->rl_pub = (struct hc_ratelimit){.interval_ns = 10000000000LL, .burst = 3};
	d->rl_stop = (struct hc_ratelimit){.interval_ns = 60000000000LL, .burst = 3};
	/* each fault path its own budget: a flood of one (junk on the control socket, forged
	 * move statuses) must not silence the lines of another (an LCM command refused) */
	d->rl_ctl = (struct hc_ratelimit){.interval_ns = 10000000000LL, .burst = 10};
	d->rl_link = (struct hc_ratelimit){.interval_ns = 10000000000LL, .burst = 10};
	hc_log_set_level(cfg->daemon.log_level);
	hc_channel(d->ch_status, sizeof(d->ch_status), cfg->robot.name, "STATUS");
	hc_channel(d->ch_joints, sizeof(d->ch_joints), cfg->robot.name, "JOINTS");
	hc_channel(d->ch_plan, sizeof(d->ch_plan), cfg->robot.name, "PLAN");
	hc_channel(d->ch_result, sizeof(d->ch_result), cfg->robot.name, "RESULT");
	hc_channel(d->ch_command, sizeof(d->ch_command), cfg->robot.name, "COMMAND");
	hc_channel(d->ch_move_req, sizeof(d->ch_move_req), cfg->robot.name, "MOVE_REQUEST");
	hc_channel(d->ch_move_status, sizeof(d->ch_move_status), cfg->robot.name, "MOVE_STATUS");
	hc_channel(d->ch_sensors, sizeof(d->ch_sensors), cfg->robot.name, "SENSORS");

	/* signals first: a SIGTERM during start-up is not lost */
	sigemptyset(&mask);
	sigaddset(&mask, SIGTERM);
	sigaddset(&mask, SIGINT);
	sigaddset(&mask, SIGHUP);
	pthread_sigmask(SIG_BLOCK, &mask, NULL);
	signal(SIGPIPE, SIG_IGN);
	d->sfd = signalfd(-1, &mask, SFD_CLOEXEC | SFD_NONBLOCK);
	d->tfd_cycle = timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC | TFD_NONBLOCK);
	d->tfd_tick = timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC | TFD_NONBLOCK);
	if (d->sfd < 0 || d->tfd_cycle < 0 || d->tfd_tick < 0) {
		hc_error_set(err, -errno, "signalfd/timerfd: %s", strerror(errno));
		goto fail;
	}

	d->store = hc_store_open(cfg->daemon.state_dir, err);
	if (!d->store)
		goto fail;
	hcd_history_open(d); /* and what headcal status shows from the start */

	for (i = 0; i < 2; i++) {
		int s;
		d->sensor_of_axis[i] = -1;
		for (s = 0; s < cfg->sensors.n_sensors; s++)
			if ((int)cfg->sensors.sensor[s].axis == i) {
				d->sensor_of_axis[i] = s;
				break;
			}
		d->cfg.cycle.has_probe[i] =
		    d->sensor_of_axis[i] >= 0 &&
		    cfg->sensors.sensor[d->sensor_of_axis[i]].extend_coil >= 0;
	}
	d->cfg.cycle.encoder_mask = 0;
	for (i = 0; i < cfg->can.n_encoders; i++)
		d->cfg.cycle.encoder_mask |= 1u << cfg->can.enc[i].joint_index;
	d->cycle = hc_cycle_create(&d->cfg.cycle, err);
	if (!d->cycle)
		goto fail;
	hc_cycle_probes_unknown(d->cycle); /* a crash may have left one out */

	{
		/* threads others start for us (LCM's receive thread: a select() and a recvmsg()
		 * into buffers on the heap) get 256 KiB stacks, not 8 MiB: with mlockall every
		 * byte of a stack is locked resident (docs/daemon.md, "Memory") */
		pthread_attr_t attr;
		if (pthread_getattr_default_np(&attr) == 0) {
			pthread_attr_setstacksize(&attr, 256 * 1024);
			pthread_setattr_default_np(&attr);
			pthread_attr_destroy(&attr);
		}
	}
	/* the robot-controller link: the key, and this run's session */
	if (cfg->cycle.motion == HC_MOTION_LCM) {
		d->authenticate = cfg->cycle.authenticate;
		if (hc_link_daemon_init(&d->link, cfg->robot.name) < 0) {
			hc_error_set(err, -EIO, "getrandom: no session for the controller link");
			goto fail;
		}
		if (d->authenticate) {
			/* the key must be the daemon's alone: refused where the operators' group
			 * (the control socket's) may read it */
			gid_t operators;
			if (hc_control_group(cfg->daemon.operator_group, &operators, err) < 0 ||
			    hc_link_key_load_for(cfg->cycle.key_file, operators, &d->key, err) < 0)
				goto fail;
		}
		if (!d->authenticate)
			hc_log(HC_LOG_WARNING, "%s", UNAUTHENTICATED);
	}
	if (hcd_control_open(d, err) < 0)
		goto fail;

	hc_daemon_lcm_url(&cfg->daemon, d->url, sizeof(d->url));
	d->pub = hc_lcmpub_create_sized(d->url, cfg->daemon.ring_slots, lcm_slot_bytes(cfg), err);
	if (!d->pub || hc_lcmpub_start(d->pub, err) < 0)
		goto fail;
	d->lcm = lcm_create(d->url);
	if (!d->lcm) {
		hc_error_set(err, -EIO, "cannot join LCM at %s (is there a multicast route?)",
			     d->url);
		goto fail;
	}
	d->sub_cmd = lcm_subscribe(d->lcm, d->ch_command, on_command_raw, d);
	d->sub_move = lcm_subscribe(d->lcm, d->ch_move_status, on_move_status_raw, d);
	if (!d->sub_cmd || !d->sub_move) {
		hc_error_set(err, -EIO, "cannot subscribe to %s", d->ch_command);
		goto fail;
	}

	if (cfg->sensors.n_sensors > 0) {
		d->mb = hc_modbus_create(&cfg->sensors, err);
		if (!d->mb)
			goto fail;
	}
	if (open_can(d, err) < 0)
		goto fail;
	{
		uint64_t usec = 0;
		if (sd_watchdog_enabled(0, &usec) > 0)
			d->watchdog_usec = usec;
	}
	hc_log(HC_LOG_INFO, "robot %s: LCM %s, state in %s, motion %s, %d sensor(s), %d encoder(s)",
	       cfg->robot.name, d->url, cfg->daemon.state_dir,
	       hc_motion_mode_name(cfg->cycle.motion), cfg->sensors.n_sensors, cfg->can.n_encoders);
	return d;
fail:
	hcd_destroy(d);
	return NULL;
}

void hcd_destroy(struct hcd *d)
{
	if (!d)
		return;
	hc_co_reconf_destroy(d->reconf); /* before the master whose marks it reads */
	hc_acq_destroy(d->acq);
	hc_can_close(d->can);
	hc_canopen_destroy(d->co);
	hc_modbus_destroy(d->mb);
	if (d->lcm) {
		if (d->sub_cmd)
			lcm_unsubscribe(d->lcm, d->sub_cmd);
		if (d->sub_move)
			lcm_unsubscribe(d->lcm, d->sub_move);
		lcm_destroy(d->lcm);
	}
	hc_lcmpub_destroy(d->pub);
	hc_cycle_destroy(d->cycle);
	hc_store_close(d->store);
	json_object_put(d->result);
	hcd_control_close(d);
	hcd_names_stop(d->names);
	if (d->listen_fd >= 0) {
		close(d->listen_fd);
		unlink(d->cfg.daemon.control_socket);
	}
	explicit_bzero(&d->key, sizeof(d->key));
	if (d->sfd >= 0)
		close(d->sfd);
	if (d->tfd_cycle >= 0)
		close(d->tfd_cycle);
	if (d->tfd_tick >= 0)
		close(d->tfd_tick);
	free(d);
}
