/* The daemon's translation between messages and the cycle (src/headcald/daemon_msg.h): the
 * command intake's refusals word for word and its events field by field, the answers kept
 * for resent commands, the status words, and what a reload applies. No sockets, no LCM. */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <lcmtypes/headcal_cycle_status_t.h>

#include <headcal/hc_kin.h>

#include "daemon_msg.h"

#define MS 1000000LL

static struct hcd_intake_ctx ctx_both(void)
{
	struct hcd_intake_ctx c = {.robot = "cell1", .sensor_of_axis = {0, 1}, .stopping = 0};
	return c;
}

static struct hcd_cmd start_cmd(int64_t id)
{
	struct hcd_cmd c = {.robot = "cell1", .request_id = id, .type = HCD_CMD_START};
	c.mode = HCD_MODE_DEFAULT;
	return c;
}

/* The intake's verdict; its reason is always terminated, and empty when it gives an event. */
static int intake(const struct hcd_intake_ctx *ctx, const struct hcd_cmd *cmd,
		  struct hc_cycle_event *ev, char *why)
{
	int rc;

	memset(ev, 0x5a, sizeof(*ev));
	memset(why, 0x5a, HC_CYCLE_MSG_MAX);
	rc = hcd_intake(ctx, cmd, ev, why, HC_CYCLE_MSG_MAX);
	ck_assert_ptr_nonnull(memchr(why, '\0', HC_CYCLE_MSG_MAX));
	if (rc == 0)
		ck_assert_str_eq(why, "");
	return rc;
}

static void expect_refusal(const struct hcd_intake_ctx *ctx, const struct hcd_cmd *cmd,
			   const char *want)
{
	struct hc_cycle_event ev;
	char why[HC_CYCLE_MSG_MAX], answer[HCD_ANSWER_MAX], full[HCD_ANSWER_MAX];

	ck_assert_int_eq(intake(ctx, cmd, &ev, why), -EINVAL);
	ck_assert_str_eq(why, want);
	/* the answer on STATUS, as test_live_faults.c reads it */
	hcd_answer(answer, sizeof(answer), 0, why);
	snprintf(full, sizeof(full), "rejected: %s", want);
	ck_assert_str_eq(answer, full);
}

START_TEST(intake_refusals)
{
	struct hcd_intake_ctx ctx = ctx_both();
	struct hcd_cmd c;

	c = start_cmd(1);
	c.type = -1; /* what the LCM translation makes of a code it does not know */
	expect_refusal(&ctx, &c, "unknown command");
	c.type = 0;
	expect_refusal(&ctx, &c, "unknown command");
	c.type = HCD_CMD_CONFIRM + 1;
	expect_refusal(&ctx, &c, "unknown command");

	c = start_cmd(2);
	c.mode = -1;
	expect_refusal(&ctx, &c, "unknown measuring mode");
	c.mode = HCD_MODE_REAPPROACH + 1;
	expect_refusal(&ctx, &c, "unknown measuring mode");

	c = start_cmd(3);
	c.n_axes = 3;
	expect_refusal(&ctx, &c, "num_axes must be 0, 1 or 2");
	c.n_axes = -1;
	expect_refusal(&ctx, &c, "num_axes must be 0, 1 or 2");

	c = start_cmd(4);
	c.n_axes = 1;
	c.axes[0] = -1; /* the LCM translation's z */
	expect_refusal(&ctx, &c, "only the x and y axes are measured");
	c.axes[0] = 2;
	expect_refusal(&ctx, &c, "only the x and y axes are measured");
	c.n_axes = 2;
	c.axes[0] = HC_AXIS_X;
	c.axes[1] = -1;
	expect_refusal(&ctx, &c, "only the x and y axes are measured");
	c.axes[1] = HC_AXIS_X;
	expect_refusal(&ctx, &c, "an axis is given twice");
	c.axes[0] = c.axes[1] = HC_AXIS_Y;
	expect_refusal(&ctx, &c, "an axis is given twice");

	/* the order of the checks: the mode, the number of axes, each axis, the sensors, the
	 * stop; the first that fails is the answer */
	c = start_cmd(5);
	c.mode = 7;
	c.n_axes = 3;
	expect_refusal(&ctx, &c, "unknown measuring mode");
	c.mode = HCD_MODE_HOLD;
	expect_refusal(&ctx, &c, "num_axes must be 0, 1 or 2");
	c.n_axes = 2;
	c.axes[0] = 5;
	c.axes[1] = 5;
	expect_refusal(&ctx, &c, "only the x and y axes are measured");
	ctx.stopping = 1;
	ctx.sensor_of_axis[HC_AXIS_Y] = -1;
	c.axes[0] = HC_AXIS_X;
	c.axes[1] = HC_AXIS_Y;
	expect_refusal(&ctx, &c, "no [sensor] is configured for axis y");
	c.n_axes = 1;
	expect_refusal(&ctx, &c, "the daemon is stopping");
}
END_TEST

START_TEST(intake_sensors_and_stop)
{
	struct hcd_intake_ctx ctx = ctx_both();
	struct hc_cycle_event ev;
	char why[HC_CYCLE_MSG_MAX];
	struct hcd_cmd c = start_cmd(7);

	/* no sensor on y: both axes (0 of them named) and y are refused, x alone is not */
	ctx.sensor_of_axis[HC_AXIS_Y] = -1;
	expect_refusal(&ctx, &c, "no [sensor] is configured for axis y");
	c.n_axes = 1;
	c.axes[0] = HC_AXIS_Y;
	expect_refusal(&ctx, &c, "no [sensor] is configured for axis y");
	c.axes[0] = HC_AXIS_X;
	ck_assert_int_eq(intake(&ctx, &c, &ev, why), 0);
	ck_assert_uint_eq(ev.u.start.axes, HC_AXIS_MASK(HC_AXIS_X));
	ctx = ctx_both();
	ctx.sensor_of_axis[HC_AXIS_X] = -1;
	c.n_axes = 0;
	expect_refusal(&ctx, &c, "no [sensor] is configured for axis x");
	/* a sensor index other than 0 and 1 is still a sensor */
	ctx.sensor_of_axis[HC_AXIS_X] = 3;
	ck_assert_int_eq(intake(&ctx, &c, &ev, why), 0);

	/* stopping: no new start, but an abort or a confirm still reaches the cycle */
	ctx = ctx_both();
	ctx.stopping = 1;
	expect_refusal(&ctx, &c, "the daemon is stopping");
	c.type = HCD_CMD_ABORT;
	ck_assert_int_eq(intake(&ctx, &c, &ev, why), 0);
	ck_assert_int_eq(ev.type, HC_EV_ABORT);
	c.type = HCD_CMD_CONFIRM;
	ck_assert_int_eq(intake(&ctx, &c, &ev, why), 0);
	ck_assert_int_eq(ev.type, HC_EV_CONFIRM);
}
END_TEST

START_TEST(intake_other_robot)
{
	struct hcd_intake_ctx ctx = ctx_both();
	struct hc_cycle_event ev;
	char why[HC_CYCLE_MSG_MAX];
	struct hcd_cmd c = start_cmd(8);

	c.robot = "cell2";
	ck_assert_int_eq(intake(&ctx, &c, &ev, why), -ENOENT);
	ck_assert_str_eq(why, "command for robot 'cell2' ignored (this is cell1)");
	/* checked before anything else: a bad command for another robot is not refused */
	c.type = 9;
	ck_assert_int_eq(intake(&ctx, &c, &ev, why), -ENOENT);
	c.robot = NULL;
	ck_assert_int_eq(intake(&ctx, &c, &ev, why), -ENOENT);
	ck_assert_str_eq(why, "command for robot '' ignored (this is cell1)");
	c.robot = "";
	ck_assert_int_eq(intake(&ctx, &c, &ev, why), -ENOENT);
	c.robot = "cell1 ";
	ck_assert_int_eq(intake(&ctx, &c, &ev, why), -ENOENT);
	c.robot = "CELL1";
	ck_assert_int_eq(intake(&ctx, &c, &ev, why), -ENOENT);
	/* a sender's long name is cut at 32 characters in the log line */
	c.robot = "abcdefghijklmnopqrstuvwxyz0123456789ABCDEF";
	ck_assert_int_eq(intake(&ctx, &c, &ev, why), -ENOENT);
	ck_assert_str_eq(
	    why, "command for robot 'abcdefghijklmnopqrstuvwxyz012345' ignored (this is cell1)");
	/* a short buffer: cut, still terminated */
	{
		char small[8];
		ck_assert_int_eq(hcd_intake(&ctx, &c, &ev, small, sizeof(small)), -ENOENT);
		ck_assert_str_eq(small, "command");
	}
}
END_TEST

START_TEST(intake_events)
{
	struct hcd_intake_ctx ctx = ctx_both();
	struct hc_cycle_event ev, zero;
	char why[HC_CYCLE_MSG_MAX];
	struct hcd_cmd c = start_cmd(42);

	/* the defaults: both axes, the configured repeats and mode */
	ck_assert_int_eq(intake(&ctx, &c, &ev, why), 0);
	ck_assert_int_eq(ev.type, HC_EV_START);
	ck_assert_int_eq(ev.now_ns, 0); /* the runner stamps it */
	ck_assert_int_eq(ev.u.start.request_id, 42);
	ck_assert_uint_eq(ev.u.start.axes, 0);
	ck_assert_int_eq(ev.u.start.repeats, 0);
	ck_assert_int_eq(ev.u.start.mode, -1);
	ck_assert_str_eq(ev.msg, "");
	/* everything else zeroed, as the cycle expects of an event */
	memset(&zero, 0, sizeof(zero));
	zero.type = HC_EV_START;
	zero.u.start.request_id = 42;
	zero.u.start.mode = -1;
	ck_assert_mem_eq(&ev, &zero, sizeof(ev));

	c.mode = HCD_MODE_HOLD;
	c.repeats = 5;
	c.n_axes = 1;
	c.axes[0] = HC_AXIS_Y;
	ck_assert_int_eq(intake(&ctx, &c, &ev, why), 0);
	ck_assert_int_eq(ev.u.start.mode, HC_EVAL_HOLD);
	ck_assert_int_eq(ev.u.start.repeats, 5);
	ck_assert_uint_eq(ev.u.start.axes, HC_AXIS_MASK(HC_AXIS_Y));

	c.mode = HCD_MODE_REAPPROACH;
	c.n_axes = 2;
	c.axes[0] = HC_AXIS_Y;
	c.axes[1] = HC_AXIS_X;
	ck_assert_int_eq(intake(&ctx, &c, &ev, why), 0);
	ck_assert_int_eq(ev.u.start.mode, HC_EVAL_REAPPROACH);
	ck_assert_uint_eq(ev.u.start.axes, HC_AXES_ALL);

	/* repeats go to the cycle as sent, out of range or not: it checks them (repeats_once) */
	c.repeats = HC_EVAL_MAX_PAIRS + 1;
	ck_assert_int_eq(intake(&ctx, &c, &ev, why), 0);
	ck_assert_int_eq(ev.u.start.repeats, HC_EVAL_MAX_PAIRS + 1);
	c.repeats = -3;
	ck_assert_int_eq(intake(&ctx, &c, &ev, why), 0);
	ck_assert_int_eq(ev.u.start.repeats, -3);

	/* abort and confirm carry only their id; the start's fields are not read */
	c = start_cmd(-7);
	c.type = HCD_CMD_ABORT;
	c.mode = 99;
	c.n_axes = 9;
	ck_assert_int_eq(intake(&ctx, &c, &ev, why), 0);
	memset(&zero, 0, sizeof(zero));
	zero.type = HC_EV_ABORT;
	zero.u.command.request_id = -7;
	ck_assert_mem_eq(&ev, &zero, sizeof(ev));
	c.type = HCD_CMD_CONFIRM;
	c.request_id = 0;
	ck_assert_int_eq(intake(&ctx, &c, &ev, why), 0);
	ck_assert_int_eq(ev.type, HC_EV_CONFIRM);
	ck_assert_int_eq(ev.u.command.request_id, 0);
}
END_TEST

/* A cycle that has seen the encoders, to hand the intake's starts to. */
static struct hc_cycle *cycle_ready(void)
{
	struct hc_cycle_cfg c;
	struct hc_cycle_event ev = {.type = HC_EV_JOINTS, .now_ns = 1000 * MS};
	struct hc_cycle_actions out;
	struct hc_error err;
	struct hc_cycle *cy;

	memset(&c, 0, sizeof(c));
	c.motion = HC_MOTION_LCM;
	c.mode = HC_EVAL_HOLD;
	c.repeats = 2;
	c.samples = 8;
	c.read_retries = 1;
	c.max_spread = 5e-6;
	c.tol_rad = c.manual_tol_rad = 1e-3;
	c.tol_m = c.manual_tol_m = 1e-5;
	c.speed_rad = 1e-3;
	c.speed_m = 5e-5;
	c.settle_ns = 300 * MS;
	c.plan_timeout_ns = c.move_timeout_ns = c.settle_timeout_ns = 30000 * MS;
	c.confirm_timeout_ns = c.probe_timeout_ns = c.read_timeout_ns = 30000 * MS;
	c.compute_timeout_ns = 30000 * MS;
	c.n_joints = 4;
	c.prismatic_mask = 1u;
	c.encoder_mask = 0xfu;
	hc_error_clear(&err);
	cy = hc_cycle_create(&c, &err);
	ck_assert_msg(cy != NULL, "%s", err.msg);
	ev.u.joints.n = 4;
	ev.u.joints.valid_mask = 0xf;
	ev.u.joints.q[0] = 0.1, ev.u.joints.q[1] = 0.2, ev.u.joints.q[2] = 0.3;
	hc_cycle_step(cy, &ev, &out);
	return cy;
}

/* The cycle's answer to what the intake made of cmd, as the daemon publishes it. */
static void cycle_answer(struct hc_cycle *cy, const struct hcd_cmd *cmd, char *answer)
{
	struct hcd_intake_ctx ctx = ctx_both();
	struct hc_cycle_event ev;
	struct hc_cycle_actions out;
	char why[HC_CYCLE_MSG_MAX];
	int i;

	ck_assert_int_eq(intake(&ctx, cmd, &ev, why), 0);
	ev.now_ns = 2000 * MS;
	hc_cycle_step(cy, &ev, &out);
	for (i = 0; i < out.n; i++)
		if (out.a[i].type == HC_ACT_REPLY) {
			ck_assert_int_eq(out.a[i].u.reply.request_id, cmd->request_id);
			hcd_answer(answer, HCD_ANSWER_MAX, out.a[i].u.reply.ok, out.a[i].msg);
			return;
		}
	ck_abort_msg("no reply");
}

START_TEST(repeats_once)
{
	struct hc_cycle *cy = cycle_ready();
	char answer[HCD_ANSWER_MAX];
	struct hcd_cmd c = start_cmd(10);
	static const int bad[] = {-1, -100, HC_EVAL_MAX_PAIRS + 1, 1 << 30};
	size_t i;

	/* the range is the cycle's; the answer is the one headcald has always given */
	for (i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		c.repeats = bad[i];
		cycle_answer(cy, &c, answer);
		ck_assert_str_eq(answer,
				 "rejected: repeats out of range (0 for the default, 1..100)");
		ck_assert(!hc_cycle_busy(cy));
	}
	c.repeats = HC_EVAL_MAX_PAIRS;
	c.request_id = 11;
	cycle_answer(cy, &c, answer);
	ck_assert_str_eq(answer, "accepted: started: axes x,y, 100 repeats, hold");
	hc_cycle_destroy(cy);

	cy = cycle_ready();
	c.repeats = 0; /* the configured 2 */
	c.n_axes = 1;
	c.axes[0] = HC_AXIS_X;
	c.mode = HCD_MODE_REAPPROACH;
	cycle_answer(cy, &c, answer);
	ck_assert_str_eq(answer, "accepted: started: axes x, 2 repeats, reapproach");
	/* a calibration is running: that is the answer, whatever the repeats */
	c.request_id = 12;
	c.repeats = -1;
	cycle_answer(cy, &c, answer);
	ck_assert_str_eq(answer,
			 "rejected: a calibration is already running (planning); abort it first");
	hc_cycle_destroy(cy);
}
END_TEST

START_TEST(answers)
{
	char buf[HCD_ANSWER_MAX], longmsg[HC_CYCLE_MSG_MAX], small[12];

	hcd_answer(buf, sizeof(buf), 1, "aborting");
	ck_assert_str_eq(buf, "accepted: aborting");
	hcd_answer(buf, sizeof(buf), 0, "no calibration is running");
	ck_assert_str_eq(buf, "rejected: no calibration is running");
	hcd_answer(buf, sizeof(buf), 5, "x"); /* any true ok */
	ck_assert_str_eq(buf, "accepted: x");
	/* the longest message a cycle reply holds fits whole */
	memset(longmsg, 'm', sizeof(longmsg) - 1);
	longmsg[sizeof(longmsg) - 1] = '\0';
	hcd_answer(buf, sizeof(buf), 0, longmsg);
	ck_assert_uint_eq(strlen(buf), strlen("rejected: ") + sizeof(longmsg) - 1);
	hcd_answer(small, sizeof(small), 0, "no calibration is running");
	ck_assert_str_eq(small, "rejected: n");
}
END_TEST

START_TEST(seen_table)
{
	struct hcd_seen *t = calloc(1, sizeof(*t));
	char answer[HCD_ANSWER_MAX + 40];
	const char *a;

	ck_assert_ptr_nonnull(t);
	/* looking up records nothing: only an executed command is kept */
	ck_assert_ptr_null(hcd_seen_check(t, 20, HCD_CMD_START));
	ck_assert_ptr_null(hcd_seen_check(t, 20, HCD_CMD_START));
	ck_assert_int_eq(t->n, 0);
	/* executed: its repeat finds it, without an answer until the cycle gives one */
	hcd_seen_record(t, 20, HCD_CMD_START);
	a = hcd_seen_check(t, 20, HCD_CMD_START);
	ck_assert_ptr_nonnull(a);
	ck_assert_str_eq(a, "");
	hcd_seen_answer(t, 20, "accepted: started: axes x, 2 repeats, hold");
	ck_assert_str_eq(hcd_seen_check(t, 20, HCD_CMD_START),
			 "accepted: started: axes x, 2 repeats, hold");
	ck_assert_int_eq(t->n, 1);
	/* the id alone is not the command: another type under the same id is new */
	ck_assert_ptr_null(hcd_seen_check(t, 20, HCD_CMD_CONFIRM));
	hcd_seen_record(t, 20, HCD_CMD_CONFIRM);
	ck_assert_str_eq(hcd_seen_check(t, 20, HCD_CMD_CONFIRM), "");
	hcd_seen_answer(t, 20, "rejected: nothing to confirm"); /* the newest entry of id 20 */
	ck_assert_str_eq(hcd_seen_check(t, 20, HCD_CMD_CONFIRM), "rejected: nothing to confirm");
	ck_assert_str_eq(hcd_seen_check(t, 20, HCD_CMD_START),
			 "accepted: started: axes x, 2 repeats, hold");
	ck_assert_int_eq(t->n, 2);
	/* an answer to an id never recorded is dropped */
	hcd_seen_answer(t, 21, "accepted: aborting");
	ck_assert_ptr_null(hcd_seen_check(t, 21, HCD_CMD_START));
	ck_assert_int_eq(t->n, 2);
	/* negative ids are ids like any other */
	hcd_seen_record(t, -5, HCD_CMD_START);
	ck_assert_ptr_nonnull(hcd_seen_check(t, -5, HCD_CMD_START));

	/* an abort is never kept, nor found: each one is executed (it is idempotent) */
	hcd_seen_record(t, 30, HCD_CMD_ABORT);
	ck_assert_int_eq(t->n, 3);
	ck_assert_ptr_null(hcd_seen_check(t, 30, HCD_CMD_ABORT));
	ck_assert_ptr_null(hcd_seen_check(t, 20, HCD_CMD_ABORT)); /* an executed start's id */

	/* id 0 is never remembered: every command 0 is executed and answered afresh */
	hcd_seen_record(t, 0, HCD_CMD_START);
	ck_assert_ptr_null(hcd_seen_check(t, 0, HCD_CMD_START));
	hcd_seen_answer(t, 0, "accepted: started");
	ck_assert_ptr_null(hcd_seen_check(t, 0, HCD_CMD_START));
	ck_assert_int_eq(t->n, 3);

	/* an answer longer than the table keeps is cut, terminated */
	memset(answer, 'a', sizeof(answer) - 1);
	answer[sizeof(answer) - 1] = '\0';
	hcd_seen_answer(t, -5, answer);
	ck_assert_uint_eq(strlen(hcd_seen_check(t, -5, HCD_CMD_START)), HCD_ANSWER_MAX - 1);
	free(t);
}
END_TEST

START_TEST(seen_overflow)
{
	struct hcd_seen *t = calloc(1, sizeof(*t));
	char answer[HCD_ANSWER_MAX];
	int64_t id;

	ck_assert_ptr_nonnull(t);
	for (id = 1; id <= HCD_SEEN_IDS; id++) {
		ck_assert_ptr_null(hcd_seen_check(t, id, HCD_CMD_START));
		hcd_seen_record(t, id, HCD_CMD_START);
		snprintf(answer, sizeof(answer), "accepted: %lld", (long long)id);
		hcd_seen_answer(t, id, answer);
	}
	ck_assert_int_eq(t->n, HCD_SEEN_IDS);
	for (id = 1; id <= HCD_SEEN_IDS; id++)
		ck_assert_ptr_nonnull(hcd_seen_check(t, id, HCD_CMD_START));
	/* one more: the oldest is forgotten, the others keep their answers */
	hcd_seen_record(t, 100, HCD_CMD_START);
	ck_assert_int_eq(t->n, HCD_SEEN_IDS);
	ck_assert_str_eq(hcd_seen_check(t, 100, HCD_CMD_START), "");
	ck_assert_ptr_null(hcd_seen_check(t, 1, HCD_CMD_START));
	for (id = 2; id <= HCD_SEEN_IDS; id++) {
		snprintf(answer, sizeof(answer), "accepted: %lld", (long long)id);
		ck_assert_str_eq(hcd_seen_check(t, id, HCD_CMD_START), answer);
	}
	hcd_seen_answer(t, 100, "rejected: one hundred");
	ck_assert_str_eq(hcd_seen_check(t, 100, HCD_CMD_START), "rejected: one hundred");
	/* the forgotten id is new again, and pushes out id 2; first in, first out */
	hcd_seen_record(t, 1, HCD_CMD_START);
	ck_assert_ptr_null(hcd_seen_check(t, 2, HCD_CMD_START));
	ck_assert_str_eq(hcd_seen_check(t, 3, HCD_CMD_START), "accepted: 3");
	ck_assert_str_eq(hcd_seen_check(t, 1, HCD_CMD_START), "");
	ck_assert_int_eq(t->n, HCD_SEEN_IDS);
	free(t);
}
END_TEST

/* The intake of commands on LCM (hcd_lcm_intake) for one command: its verdict, its reason. */
static enum hcd_lcm_verdict lcm_in(struct hcd_seen *t, enum hc_lcm_commands policy, int type,
				   int64_t id, char *why)
{
	struct hcd_intake_ctx ctx = ctx_both();
	struct hcd_cmd c = {.robot = "cell1", .request_id = id, .type = type};
	struct hc_cycle_event ev;
	const char *answer = "x";
	enum hcd_lcm_verdict v;

	memset(why, 0x5a, HC_CYCLE_MSG_MAX);
	v = hcd_lcm_intake(&ctx, policy, t, &c, &ev, &answer, why, HC_CYCLE_MSG_MAX);
	ck_assert_ptr_nonnull(memchr(why, '\0', HC_CYCLE_MSG_MAX));
	if (v == HCD_LCM_EXECUTE) {
		ck_assert_int_eq(ev.type, type == HCD_CMD_ABORT ? HC_EV_ABORT : HC_EV_CONFIRM);
		ck_assert_int_eq(ev.u.command.request_id, id);
	}
	if (v == HCD_LCM_REPEAT)
		ck_assert_ptr_nonnull(answer);
	else
		ck_assert_ptr_null(answer);
	return v;
}

START_TEST(lcm_policy)
{
	struct hcd_seen *t = calloc(1, sizeof(*t));
	char why[HC_CYCLE_MSG_MAX];

	ck_assert_ptr_nonnull(t);
	/* commands = none: nothing on LCM is executed, each refusal is counted */
	ck_assert_int_eq(lcm_in(t, HC_LCM_COMMANDS_NONE, HCD_CMD_ABORT, 1, why), HCD_LCM_POLICY);
	ck_assert_str_eq(why, "aborts on LCM are off ([lcm] commands = none): use headcal abort");
	ck_assert_int_eq(lcm_in(t, HC_LCM_COMMANDS_NONE, HCD_CMD_START, 2, why), HCD_LCM_POLICY);
	ck_assert_str_eq(why, "start and confirm are taken only on the control socket (headcal "
			      "start, headcal confirm)");
	/* commands = abort: only an abort */
	ck_assert_int_eq(lcm_in(t, HC_LCM_COMMANDS_ABORT, HCD_CMD_CONFIRM, 3, why), HCD_LCM_POLICY);
	ck_assert_int_eq(lcm_in(t, HC_LCM_COMMANDS_ABORT, HCD_CMD_ABORT, 4, why), HCD_LCM_EXECUTE);
	/* the intake's own refusals come first, and are not counted as the policy's */
	ck_assert_int_eq(lcm_in(t, HC_LCM_COMMANDS_ABORT, 9, 5, why), HCD_LCM_REFUSED);
	ck_assert_str_eq(why, "unknown command");
	/* the refused ones left nothing in the table */
	ck_assert_int_eq(t->n, 0);
	/* an executed command in the table (none on LCM today: only aborts are executed there,
	 * and they are not kept) is answered again from it, before any refusal */
	hcd_seen_record(t, 50, HCD_CMD_START);
	hcd_seen_answer(t, 50, "accepted: started");
	{
		struct hcd_intake_ctx ctx = ctx_both();
		struct hcd_cmd c = start_cmd(50);
		struct hc_cycle_event ev;
		const char *answer = NULL;
		ck_assert_int_eq(hcd_lcm_intake(&ctx, HC_LCM_COMMANDS_ABORT, t, &c, &ev, &answer,
						why, sizeof(why)),
				 HCD_LCM_REPEAT);
		ck_assert_str_eq(answer, "accepted: started");
	}
	free(t);
}
END_TEST

/* With [lcm] commands = abort, a sender who sends refused starts and confirms under the ids
 * the HMI will use next (the ids are in every public status) cannot make the HMI's abort
 * "seen before": it is executed, every time it is sent (docs/security.md, "An abort on LCM
 * is never suppressed"). */
START_TEST(lcm_abort_not_suppressed)
{
	struct hcd_seen *t = calloc(1, sizeof(*t));
	char why[HC_CYCLE_MSG_MAX];
	int64_t id;

	ck_assert_ptr_nonnull(t);
	/* the HMI's next ids, fewer than the table holds */
	for (id = 1000; id < 1000 + HCD_SEEN_IDS / 2; id++) {
		ck_assert_int_ne(lcm_in(t, HC_LCM_COMMANDS_ABORT, HCD_CMD_START, id, why),
				 HCD_LCM_EXECUTE);
		ck_assert_int_ne(lcm_in(t, HC_LCM_COMMANDS_ABORT, HCD_CMD_CONFIRM, id, why),
				 HCD_LCM_EXECUTE);
		ck_assert_int_ne(lcm_in(t, HC_LCM_COMMANDS_ABORT, 7, id, why), HCD_LCM_EXECUTE);
	}
	for (id = 1000; id < 1000 + HCD_SEEN_IDS / 2; id++)
		ck_assert_msg(lcm_in(t, HC_LCM_COMMANDS_ABORT, HCD_CMD_ABORT, id, why) ==
				  HCD_LCM_EXECUTE,
			      "the abort %lld was suppressed by refused commands under its id",
			      (long long)id);
	/* an abort resent under its own id is executed again (it is idempotent) */
	ck_assert_int_eq(lcm_in(t, HC_LCM_COMMANDS_ABORT, HCD_CMD_ABORT, 1000, why),
			 HCD_LCM_EXECUTE);
	ck_assert_int_eq(lcm_in(t, HC_LCM_COMMANDS_ABORT, HCD_CMD_ABORT, 1000, why),
			 HCD_LCM_EXECUTE);
	/* and a refused command resent is refused again, not answered from the table */
	ck_assert_int_eq(lcm_in(t, HC_LCM_COMMANDS_ABORT, HCD_CMD_START, 1000, why),
			 HCD_LCM_POLICY);
	ck_assert_int_eq(lcm_in(t, HC_LCM_COMMANDS_ABORT, HCD_CMD_CONFIRM, 1000, why),
			 HCD_LCM_POLICY);
	ck_assert_int_eq(t->n, 0);
	free(t);
}
END_TEST

START_TEST(status_states_and_faults)
{
	static const struct {
		enum hc_cycle_state s;
		int8_t want;
	} states[] = {
	    {HC_CS_IDLE, HEADCAL_CYCLE_STATUS_T_STATE_IDLE},
	    {HC_CS_PLANNING, HEADCAL_CYCLE_STATUS_T_STATE_PLANNING},
	    {HC_CS_WAIT_CONFIRM, HEADCAL_CYCLE_STATUS_T_STATE_WAIT_CONFIRM},
	    {HC_CS_SETTLING, HEADCAL_CYCLE_STATUS_T_STATE_SETTLING},
	    {HC_CS_EXTENDING, HEADCAL_CYCLE_STATUS_T_STATE_EXTENDING},
	    {HC_CS_READING, HEADCAL_CYCLE_STATUS_T_STATE_READING},
	    {HC_CS_RETRACTING, HEADCAL_CYCLE_STATUS_T_STATE_RETRACTING},
	    {HC_CS_COMPUTING, HEADCAL_CYCLE_STATUS_T_STATE_COMPUTING},
	    {HC_CS_STORING, HEADCAL_CYCLE_STATUS_T_STATE_COMPUTING},
	    {HC_CS_ABORTING, HEADCAL_CYCLE_STATUS_T_STATE_ABORTING},
	    {HC_CS_COUNT, HEADCAL_CYCLE_STATUS_T_STATE_FAULT},
	};
	static const struct {
		enum hc_fault f;
		int16_t want;
	} faults[] = {
	    {HC_FAULT_NONE, HEADCAL_CYCLE_STATUS_T_FAULT_NONE},
	    {HC_FAULT_ABORTED, HEADCAL_CYCLE_STATUS_T_FAULT_ABORTED},
	    {HC_FAULT_PLAN, HEADCAL_CYCLE_STATUS_T_FAULT_INTERNAL},
	    {HC_FAULT_UNREACHABLE, HEADCAL_CYCLE_STATUS_T_FAULT_UNREACHABLE},
	    {HC_FAULT_MOVE_FAILED, HEADCAL_CYCLE_STATUS_T_FAULT_MOTION},
	    {HC_FAULT_MOVE_TIMEOUT, HEADCAL_CYCLE_STATUS_T_FAULT_TIMEOUT},
	    {HC_FAULT_SETTLE_TIMEOUT, HEADCAL_CYCLE_STATUS_T_FAULT_TIMEOUT},
	    {HC_FAULT_PROBE, HEADCAL_CYCLE_STATUS_T_FAULT_SENSOR},
	    {HC_FAULT_READ, HEADCAL_CYCLE_STATUS_T_FAULT_SENSOR},
	    {HC_FAULT_MOVED_DURING_READ, HEADCAL_CYCLE_STATUS_T_FAULT_TOLERANCE},
	    {HC_FAULT_ENCODER, HEADCAL_CYCLE_STATUS_T_FAULT_ENCODER},
	    {HC_FAULT_SENSOR_BUS, HEADCAL_CYCLE_STATUS_T_FAULT_SENSOR},
	    {HC_FAULT_COMPUTE, HEADCAL_CYCLE_STATUS_T_FAULT_INTERNAL},
	    {HC_FAULT_STORE, HEADCAL_CYCLE_STATUS_T_FAULT_INTERNAL},
	    {HC_FAULT_INTERNAL, HEADCAL_CYCLE_STATUS_T_FAULT_INTERNAL},
	    {HC_FAULT_COUNT, HEADCAL_CYCLE_STATUS_T_FAULT_INTERNAL},
	};
	size_t i;

	/* each state but moving, whatever the move out */
	for (i = 0; i < sizeof(states) / sizeof(states[0]); i++) {
		ck_assert_int_eq(hcd_status_state(states[i].s, HC_MOVE_APPROACH), states[i].want);
		ck_assert_int_eq(hcd_status_state(states[i].s, HC_MOVE_TURN), states[i].want);
	}
	/* moving says which move */
	ck_assert_int_eq(hcd_status_state(HC_CS_MOVING, HC_MOVE_APPROACH),
			 HEADCAL_CYCLE_STATUS_T_STATE_APPROACH);
	ck_assert_int_eq(hcd_status_state(HC_CS_MOVING, HC_MOVE_STATION),
			 HEADCAL_CYCLE_STATUS_T_STATE_MOVING);
	ck_assert_int_eq(hcd_status_state(HC_CS_MOVING, HC_MOVE_TURN),
			 HEADCAL_CYCLE_STATUS_T_STATE_TURNING);
	ck_assert_int_eq(hcd_status_state(HC_CS_MOVING, HC_MOVE_DEPART),
			 HEADCAL_CYCLE_STATUS_T_STATE_MOVING);
	/* every fault the cycle has is in the table */
	ck_assert_int_eq(sizeof(faults) / sizeof(faults[0]), HC_FAULT_COUNT + 1);
	for (i = 0; i < sizeof(faults) / sizeof(faults[0]); i++)
		ck_assert_msg(hcd_status_fault(faults[i].f) == faults[i].want, "fault %s",
			      hc_fault_name(faults[i].f));
}
END_TEST

START_TEST(status_words)
{
	struct hc_cycle_status st;
	struct hcd_status_words w;

	memset(&st, 0, sizeof(st));
	st.state = HC_CS_IDLE;
	st.axis = -1;
	st.readings_total = 8;
	st.readings_done = 3;
	st.fault = HC_FAULT_READ;
	hcd_status_words(&st, HC_MOVE_APPROACH, &w);
	ck_assert_int_eq(w.state, HEADCAL_CYCLE_STATUS_T_STATE_IDLE);
	ck_assert_int_eq(w.fault, HEADCAL_CYCLE_STATUS_T_FAULT_SENSOR);
	ck_assert_int_eq(w.step, 0); /* idle: no step, whatever was done */
	ck_assert_int_eq(w.num_steps, 8);
	ck_assert_int_eq(w.axis, HEADCAL_CYCLE_STATUS_T_AXIS_NONE);
	ck_assert_int_eq(w.repeat, 0);
	ck_assert_int_eq(w.reading, 0);

	/* planning: step 1 of 8, outside an axis */
	st.state = HC_CS_PLANNING;
	st.fault = HC_FAULT_NONE;
	st.readings_done = 0;
	st.pair = 1;
	st.side = 1;
	hcd_status_words(&st, HC_MOVE_APPROACH, &w);
	ck_assert_int_eq(w.step, 1);
	ck_assert_int_eq(w.repeat, 0);
	ck_assert_int_eq(w.reading, 0);
	ck_assert_int_eq(w.fault, HEADCAL_CYCLE_STATUS_T_FAULT_NONE);

	/* the turn before the second reading of pair 2 on y */
	st.state = HC_CS_MOVING;
	st.axis = HC_AXIS_Y;
	st.pair = 2;
	st.side = 1;
	st.readings_done = 5;
	hcd_status_words(&st, HC_MOVE_TURN, &w);
	ck_assert_int_eq(w.state, HEADCAL_CYCLE_STATUS_T_STATE_TURNING);
	ck_assert_int_eq(w.step, 6);
	ck_assert_int_eq(w.axis, HEADCAL_CYCLE_STATUS_T_AXIS_Y);
	ck_assert_int_eq(w.repeat, 2);
	ck_assert_int_eq(w.reading, 2);
	st.side = 0;
	st.axis = HC_AXIS_X;
	hcd_status_words(&st, HC_MOVE_STATION, &w);
	ck_assert_int_eq(w.state, HEADCAL_CYCLE_STATUS_T_STATE_MOVING);
	ck_assert_int_eq(w.axis, HEADCAL_CYCLE_STATUS_T_AXIS_X);
	ck_assert_int_eq(w.reading, 1);

	/* every reading done (computing): the last step, not one past it */
	st.state = HC_CS_COMPUTING;
	st.axis = -1;
	st.readings_done = 8;
	hcd_status_words(&st, HC_MOVE_DEPART, &w);
	ck_assert_int_eq(w.state, HEADCAL_CYCLE_STATUS_T_STATE_COMPUTING);
	ck_assert_int_eq(w.step, 8);
	ck_assert_int_eq(w.num_steps, 8);
}
END_TEST

/* Two configs as a reload compares them: the running one and the same one loaded again. */
static void two_configs(struct hc_config **run, struct hc_config **next)
{
	struct hc_config *r = calloc(1, sizeof(*r));

	ck_assert_ptr_nonnull(r);
	snprintf(r->path, sizeof(r->path), "/etc/headcal/headcald.conf");
	snprintf(r->robot.name, sizeof(r->robot.name), "cell1");
	r->robot.kind = HC_KIN_SCARA;
	r->robot.n_joints = 4;
	r->robot.l2 = 0.325;
	r->robot.l3 = 0.275;
	r->planner.starts = 8;
	r->can.rcvbuf = 1 << 20;
	r->sensors.n_sensors = 2;
	r->cycle.repeats = 3;
	r->cycle.has_probe[HC_AXIS_X] = 1;
	r->cycle.encoder_mask = 0xf;
	snprintf(r->daemon.state_dir, sizeof(r->daemon.state_dir), "/var/lib/headcal");
	snprintf(r->daemon.lcm_url, sizeof(r->daemon.lcm_url), "udpm://239.255.76.67:7667");
	r->daemon.log_level = 6;
	r->daemon.joints_hz = 50;
	r->daemon.status_hz = 10;
	r->daemon.stall_ms = 200;
	r->daemon.encoder_grace_ms = 30;
	r->daemon.lcm_ttl = 0;
	*next = malloc(sizeof(**next));
	ck_assert_ptr_nonnull(*next);
	memcpy(*next, r, sizeof(*r));
	/* what the file says; the daemon derives these from the buses and sensors at start */
	(*next)->cycle.has_probe[HC_AXIS_X] = 0;
	(*next)->cycle.has_probe[HC_AXIS_Y] = 1;
	(*next)->cycle.encoder_mask = 0;
	*run = r;
}

static const char restart_warning[] =
    "SIGHUP: changes to the robot name, [can], [encoder], [modbus], [sensor], [lcm], "
    "state_dir, the control socket, its group, or the motion mode and its key need a restart; "
    "the running ones are kept";

START_TEST(reload_same_file)
{
	struct hc_config *run, *next;
	struct hcd_reload r;

	two_configs(&run, &next);
	next->cycle.repeats = 5;
	next->planner.starts = 16;
	next->robot.l2 = 0.33;
	next->daemon.log_level = 7;
	next->daemon.joints_hz = 100;
	next->daemon.status_hz = 5;
	next->daemon.stall_ms = 500;
	next->daemon.encoder_grace_ms = 99; /* not reloaded */
	memset(&r, 0x5a, sizeof(r));
	hcd_reload_check(run, next, &r);
	ck_assert_int_eq(r.restart_needed, 0);
	ck_assert_ptr_null(r.warning);
	ck_assert_int_eq(r.robot, 1);
	/* the derived values carried over: the cycle is reconfigured with the running ones */
	ck_assert_int_eq(next->cycle.has_probe[HC_AXIS_X], 1);
	ck_assert_int_eq(next->cycle.has_probe[HC_AXIS_Y], 0);
	ck_assert_uint_eq(next->cycle.encoder_mask, 0xf);
	ck_assert_int_eq(next->cycle.repeats, 5);

	hcd_reload_apply(run, next, &r);
	ck_assert_int_eq(run->cycle.repeats, 5);
	ck_assert_int_eq(run->cycle.has_probe[HC_AXIS_X], 1);
	ck_assert_uint_eq(run->cycle.encoder_mask, 0xf);
	ck_assert_int_eq(run->planner.starts, 16);
	ck_assert_double_eq(run->robot.l2, 0.33);
	ck_assert_int_eq(run->daemon.log_level, 7);
	ck_assert_double_eq(run->daemon.joints_hz, 100);
	ck_assert_double_eq(run->daemon.status_hz, 5);
	ck_assert_double_eq(run->daemon.stall_ms, 500);
	ck_assert_double_eq(run->daemon.encoder_grace_ms, 30);
	ck_assert_str_eq(run->path, "/etc/headcal/headcald.conf");
	free(run);
	free(next);
}
END_TEST

START_TEST(reload_needs_restart)
{
	struct hc_config *run, *next;
	struct hcd_reload r;
	int i, auth0;

	for (i = 0; i < 13; i++) {
		two_configs(&run, &next);
		switch (i) {
		case 0:
			snprintf(next->robot.name, sizeof(next->robot.name), "cell2");
			break;
		case 1:
			next->can.rcvbuf = 1 << 16;
			break;
		case 2:
			next->sensors.n_sensors = 1;
			break;
		case 3:
			snprintf(next->daemon.lcm_url, sizeof(next->daemon.lcm_url), "memq://");
			break;
		case 4:
			next->daemon.lcm_ttl = 1;
			break;
		case 5:
			snprintf(next->daemon.state_dir, sizeof(next->daemon.state_dir), "/tmp");
			break;
		case 6:
			snprintf(next->daemon.control_socket, sizeof(next->daemon.control_socket),
				 "/tmp/x");
			break;
		case 7:
			snprintf(next->daemon.operator_group, sizeof(next->daemon.operator_group),
				 "users");
			break;
		case 8:
			next->daemon.lcm_commands = HC_LCM_COMMANDS_ABORT;
			break;
		case 9:
			next->cycle.motion = HC_MOTION_MANUAL;
			break;
		case 10:
			snprintf(next->cycle.key_file, sizeof(next->cycle.key_file), "/tmp/k");
			break;
		case 11:
			next->cycle.authenticate = !run->cycle.authenticate;
			break;
		case 12:
			next->robot.l3 = 0.3; /* the geometry alone: no restart */
			break;
		}
		next->cycle.repeats = 4;
		auth0 = run->cycle.authenticate;
		hcd_reload_check(run, next, &r);
		ck_assert_msg(r.restart_needed == (i < 12), "change %d", i);
		ck_assert_int_eq(r.refused, 0);
		if (i < 12)
			ck_assert_str_eq(r.warning, restart_warning);
		else
			ck_assert_ptr_null(r.warning);
		ck_assert_int_eq(r.robot, 1);
		/* what can be applied still is; what needs a restart is kept */
		hcd_reload_apply(run, next, &r);
		ck_assert_int_eq(run->cycle.repeats, 4);
		ck_assert_str_eq(run->robot.name, "cell1");
		ck_assert_int_eq(run->can.rcvbuf, 1 << 20);
		ck_assert_int_eq(run->sensors.n_sensors, 2);
		ck_assert_str_eq(run->daemon.lcm_url, "udpm://239.255.76.67:7667");
		ck_assert_int_eq(run->daemon.lcm_ttl, 0);
		ck_assert_str_eq(run->daemon.state_dir, "/var/lib/headcal");
		ck_assert_double_eq(run->robot.l3, i == 12 ? 0.3 : 0.275);
		/* who may move the robot, and how, stays */
		ck_assert_int_eq(run->cycle.motion, HC_MOTION_LCM);
		ck_assert_str_eq(run->cycle.key_file, "");
		ck_assert_int_eq(run->cycle.authenticate, auth0);
		free(run);
		free(next);
	}
}
END_TEST

START_TEST(reload_other_robot)
{
	struct hc_config *run, *next;
	struct hcd_reload r;
	int i;

	/* another joint count, kinematics, joint name or type: refused whole, nothing applied */
	for (i = 0; i < 4; i++) {
		two_configs(&run, &next);
		if (i == 0)
			next->robot.n_joints = 3;
		else if (i == 1)
			next->robot.kind = HC_KIN_DH;
		else if (i == 2)
			snprintf(next->robot.joint[2].name, sizeof(next->robot.joint[2].name),
				 "j3");
		else
			next->robot.joint[0].type = run->robot.joint[0].type == HC_JOINT_REVOLUTE
							? HC_JOINT_PRISMATIC
							: HC_JOINT_REVOLUTE;
		next->robot.l2 = 0.5;
		next->planner.starts = 2;
		hcd_reload_check(run, next, &r);
		ck_assert_msg(r.refused == 1, "change %d", i);
		ck_assert_ptr_nonnull(strstr(r.warning, "another robot"));
		ck_assert_int_eq(r.robot, 0);
		free(run);
		free(next);
	}
}
END_TEST

/* The approach pose: approach_m back along the axis from the station, on its branch, inside
 * every limit, a small move from the station; for a SCARA and for a six-joint DH arm. */
static void approach_of(const char *example, double approach_m)
{
	static struct hc_config cfg;
	struct hc_axis_plan plan;
	struct hc_error err = {0};
	char path[600], why[256];
	double q[HC_MAX_JOINTS], p[3], p0[3];
	int a, j, rc;

	snprintf(path, sizeof(path), "%s/examples/%s", getenv("HEADCAL_SOURCE_DIR"), example);
	ck_assert_msg(hc_config_load(path, &cfg, &err) == 0, "%s", err.msg);
	for (a = 0; a < 2; a++) {
		const struct hc_station *st = &plan.optimum;
		double sgn;

		ck_assert_msg(
		    hc_plan_axis(&cfg.robot, &cfg.planner, (enum hc_axis)a, &plan, &err) == 0, "%s",
		    err.msg);
		ck_assert(plan.reachable);
		sgn = st->s < 0 ? -1 : 1;
		rc = hc_approach_pose(&cfg.robot, &cfg.planner, (enum hc_axis)a, st, approach_m, q,
				      why, sizeof(why));
		ck_assert_msg(rc == 0, "%s axis %d: %s", example, a, why);
		hc_robot_flange(&cfg.robot, q, p);
		hc_robot_flange(&cfg.robot, st->q, p0);
		/* on the axis, approach_m nearer the base, at the station's height */
		ck_assert_msg(fabs(p[a] - (st->s - sgn * approach_m)) < 1e-7,
			      "%s axis %d: %.9f, want %.9f", example, a, p[a],
			      st->s - sgn * approach_m);
		ck_assert_msg(fabs(p[1 - a]) < 1e-7, "%s: %.3g off the axis", example, p[1 - a]);
		ck_assert_msg(fabs(p[2] - p0[2]) < 1e-7, "%s: height %.9f, station %.9f", example,
			      p[2], p0[2]);
		ck_assert_msg(
		    hc_robot_check_target(&cfg.robot, q, cfg.robot.n_joints, why, sizeof(why)) == 0,
		    "%s: %s", example, why);
		for (j = 0; j < cfg.robot.n_joints; j++)
			ck_assert_msg(fabs(q[j] - st->q[j]) < 0.5, "%s: joint %d moves %.3f rad",
				      example, j, q[j] - st->q[j]);
		ck_assert_double_eq(q[cfg.robot.n_joints - 1], st->q[cfg.robot.n_joints - 1]);
		/* none asked: the station itself; beyond the reach: refused, saying so */
		ck_assert_int_eq(hc_approach_pose(&cfg.robot, &cfg.planner, (enum hc_axis)a, st, 0,
						  q, why, sizeof(why)),
				 0);
		ck_assert_mem_eq(q, st->q, sizeof(double) * (size_t)cfg.robot.n_joints);
		ck_assert_int_lt(hc_approach_pose(&cfg.robot, &cfg.planner, (enum hc_axis)a, st,
						  -5.0, q, why, sizeof(why)),
				 0);
		ck_assert_msg(strstr(why, "the approach pose -5000.0 mm from the station is not "
					  "admissible"),
			      "%s", why);
	}
}

START_TEST(approach_pose_scara_and_chain)
{
	approach_of("cell.conf", 0.015);
	/* the six-joint optima lie near the base end of their branch: approached from outside */
	approach_of("arm6.conf", -0.010);
	approach_of("ur5.conf", -0.015);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("daemon_msg");
	TCase *tc = tcase_create("core");

	tcase_set_timeout(tc, 60); /* the approach poses plan six-joint arms: slow under ASan */
	tcase_add_test(tc, intake_refusals);
	tcase_add_test(tc, intake_sensors_and_stop);
	tcase_add_test(tc, intake_other_robot);
	tcase_add_test(tc, intake_events);
	tcase_add_test(tc, repeats_once);
	tcase_add_test(tc, answers);
	tcase_add_test(tc, seen_table);
	tcase_add_test(tc, seen_overflow);
	tcase_add_test(tc, lcm_policy);
	tcase_add_test(tc, lcm_abort_not_suppressed);
	tcase_add_test(tc, status_states_and_faults);
	tcase_add_test(tc, status_words);
	tcase_add_test(tc, reload_same_file);
	tcase_add_test(tc, reload_needs_restart);
	tcase_add_test(tc, reload_other_robot);
	tcase_add_test(tc, approach_pose_scara_and_chain);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
