/* headcald's translation between messages and the cycle: command intake, the answers kept for
 * resent commands, the status words, and the reload decision. Pure: daemon.c does the I/O. */
#include "daemon_msg.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include <lcmtypes/headcal_cycle_status_t.h>

static int refuse(char *why, size_t len, const char *msg)
{
	snprintf(why, len, "%s", msg);
	return -EINVAL;
}

/* The start's own fields; its repeats go to the cycle as sent (the cycle knows the default). */
static int intake_start(const struct hcd_intake_ctx *ctx, const struct hcd_cmd *cmd,
			struct hc_cycle_event *ev, char *why, size_t len)
{
	unsigned axes;
	int i;

	ev->type = HC_EV_START;
	ev->u.start.request_id = cmd->request_id;
	ev->u.start.repeats = cmd->repeats;
	switch (cmd->mode) {
	case HCD_MODE_DEFAULT:
		ev->u.start.mode = -1;
		break;
	case HCD_MODE_HOLD:
		ev->u.start.mode = HC_EVAL_HOLD;
		break;
	case HCD_MODE_REAPPROACH:
		ev->u.start.mode = HC_EVAL_REAPPROACH;
		break;
	default:
		return refuse(why, len, "unknown measuring mode");
	}
	if (cmd->n_axes < 0 || cmd->n_axes > 2)
		return refuse(why, len, "num_axes must be 0, 1 or 2");
	for (i = 0; i < cmd->n_axes; i++) {
		int a = cmd->axes[i];
		if (a != HC_AXIS_X && a != HC_AXIS_Y)
			return refuse(why, len, "only the x and y axes are measured");
		if (ev->u.start.axes & HC_AXIS_MASK(a))
			return refuse(why, len, "an axis is given twice");
		ev->u.start.axes |= HC_AXIS_MASK(a);
	}
	axes = ev->u.start.axes ? ev->u.start.axes : HC_AXES_ALL;
	for (i = 0; i < 2; i++)
		if ((axes & HC_AXIS_MASK(i)) && ctx->sensor_of_axis[i] < 0) {
			snprintf(why, len, "no [sensor] is configured for axis %s",
				 hc_axis_name((enum hc_axis)i));
			return -EINVAL;
		}
	if (ctx->stopping)
		return refuse(why, len, "the daemon is stopping");
	return 0;
}

int hcd_intake(const struct hcd_intake_ctx *ctx, const struct hcd_cmd *cmd,
	       struct hc_cycle_event *ev, char *why, size_t len)
{
	memset(ev, 0, sizeof(*ev));
	if (len)
		why[0] = '\0';
	if (!cmd->robot || strcmp(cmd->robot, ctx->robot)) {
		snprintf(why, len, "command for robot '%.32s' ignored (this is %s)",
			 cmd->robot ? cmd->robot : "", ctx->robot);
		return -ENOENT;
	}
	switch (cmd->type) {
	case HCD_CMD_START:
		return intake_start(ctx, cmd, ev, why, len);
	case HCD_CMD_ABORT:
		ev->type = HC_EV_ABORT;
		ev->u.command.request_id = cmd->request_id;
		return 0;
	case HCD_CMD_CONFIRM:
		ev->type = HC_EV_CONFIRM;
		ev->u.command.request_id = cmd->request_id;
		return 0;
	default:
		return refuse(why, len, "unknown command");
	}
}

void hcd_answer(char *buf, size_t len, int ok, const char *msg)
{
	snprintf(buf, len, "%s: %s", ok ? "accepted" : "rejected", msg);
}

const char *hcd_seen_check(const struct hcd_seen *t, int64_t id, int type)
{
	int i;

	if (id == 0 || type == HCD_CMD_ABORT)
		return NULL; /* each one is new: a sender that does not number, and every abort */
	for (i = 0; i < t->n; i++)
		if (t->id[i] == id && t->type[i] == type)
			return t->answer[i];
	return NULL;
}

void hcd_seen_record(struct hcd_seen *t, int64_t id, int type)
{
	int i;

	if (id == 0 || type == HCD_CMD_ABORT)
		return;
	if (t->n < HCD_SEEN_IDS) {
		i = t->n++;
	} else {
		memmove(t->id, t->id + 1, sizeof(t->id[0]) * (HCD_SEEN_IDS - 1));
		memmove(t->type, t->type + 1, sizeof(t->type[0]) * (HCD_SEEN_IDS - 1));
		memmove(t->answer, t->answer + 1, sizeof(t->answer[0]) * (HCD_SEEN_IDS - 1));
		i = HCD_SEEN_IDS - 1;
	}
	t->id[i] = id;
	t->type[i] = type;
	t->answer[i][0] = '\0';
}

void hcd_seen_answer(struct hcd_seen *t, int64_t id, const char *answer)
{
	int i;

	if (id == 0)
		return;
	for (i = t->n - 1; i >= 0; i--)
		if (t->id[i] == id) {
			snprintf(t->answer[i], sizeof(t->answer[i]), "%s", answer);
			return;
		}
}

enum hcd_lcm_verdict hcd_lcm_intake(const struct hcd_intake_ctx *ctx, enum hc_lcm_commands policy,
				    struct hcd_seen *seen, const struct hcd_cmd *cmd,
				    struct hc_cycle_event *ev, const char **answer, char *why,
				    size_t len)
{
	int rc = hcd_intake(ctx, cmd, ev, why, len);
	const char *a;

	*answer = NULL;
	if (rc == -ENOENT)
		return HCD_LCM_OTHER_ROBOT;
	/* an executed command resent: its first answer, even where it would now be refused */
	if ((a = hcd_seen_check(seen, cmd->request_id, cmd->type))) {
		*answer = a;
		return HCD_LCM_REPEAT;
	}
	if (rc < 0)
		return HCD_LCM_REFUSED;
	/* LCM is monitoring: anyone on the network, or a recorded log, can send there. Only an
	 * abort, where [lcm] commands = abort says so (docs/security.md). */
	if (cmd->type != HCD_CMD_ABORT || policy != HC_LCM_COMMANDS_ABORT) {
		refuse(why, len,
		       cmd->type == HCD_CMD_ABORT
			   ? "aborts on LCM are off ([lcm] commands = none): use headcal abort"
			   : "start and confirm are taken only on the control socket (headcal "
			     "start, headcal confirm)");
		return HCD_LCM_POLICY;
	}
	hcd_seen_record(seen, cmd->request_id, cmd->type);
	return HCD_LCM_EXECUTE;
}

int8_t hcd_status_state(enum hc_cycle_state s, enum hc_move_kind move)
{
	switch (s) {
	case HC_CS_IDLE:
		return HEADCAL_CYCLE_STATUS_T_STATE_IDLE;
	case HC_CS_PLANNING:
		return HEADCAL_CYCLE_STATUS_T_STATE_PLANNING;
	case HC_CS_MOVING:
		return move == HC_MOVE_APPROACH ? HEADCAL_CYCLE_STATUS_T_STATE_APPROACH
		       : move == HC_MOVE_TURN	? HEADCAL_CYCLE_STATUS_T_STATE_TURNING
						: HEADCAL_CYCLE_STATUS_T_STATE_MOVING;
	case HC_CS_WAIT_CONFIRM:
		return HEADCAL_CYCLE_STATUS_T_STATE_WAIT_CONFIRM;
	case HC_CS_SETTLING:
		return HEADCAL_CYCLE_STATUS_T_STATE_SETTLING;
	case HC_CS_EXTENDING:
		return HEADCAL_CYCLE_STATUS_T_STATE_EXTENDING;
	case HC_CS_READING:
		return HEADCAL_CYCLE_STATUS_T_STATE_READING;
	case HC_CS_RETRACTING:
		return HEADCAL_CYCLE_STATUS_T_STATE_RETRACTING;
	case HC_CS_COMPUTING:
	case HC_CS_STORING:
		return HEADCAL_CYCLE_STATUS_T_STATE_COMPUTING;
	case HC_CS_ABORTING:
		return HEADCAL_CYCLE_STATUS_T_STATE_ABORTING;
	default:
		return HEADCAL_CYCLE_STATUS_T_STATE_FAULT;
	}
}

int16_t hcd_status_fault(enum hc_fault f)
{
	switch (f) {
	case HC_FAULT_NONE:
		return HEADCAL_CYCLE_STATUS_T_FAULT_NONE;
	case HC_FAULT_ABORTED:
		return HEADCAL_CYCLE_STATUS_T_FAULT_ABORTED;
	case HC_FAULT_UNREACHABLE:
		return HEADCAL_CYCLE_STATUS_T_FAULT_UNREACHABLE;
	case HC_FAULT_MOVE_FAILED:
		return HEADCAL_CYCLE_STATUS_T_FAULT_MOTION;
	case HC_FAULT_MOVE_TIMEOUT:
	case HC_FAULT_SETTLE_TIMEOUT:
		return HEADCAL_CYCLE_STATUS_T_FAULT_TIMEOUT;
	case HC_FAULT_PROBE:
	case HC_FAULT_READ:
	case HC_FAULT_SENSOR_BUS:
		return HEADCAL_CYCLE_STATUS_T_FAULT_SENSOR;
	case HC_FAULT_MOVED_DURING_READ:
		return HEADCAL_CYCLE_STATUS_T_FAULT_TOLERANCE;
	case HC_FAULT_ENCODER:
		return HEADCAL_CYCLE_STATUS_T_FAULT_ENCODER;
	default:
		return HEADCAL_CYCLE_STATUS_T_FAULT_INTERNAL;
	}
}

void hcd_status_words(const struct hc_cycle_status *st, enum hc_move_kind move,
		      struct hcd_status_words *w)
{
	int in_axis = st->axis >= 0;

	w->state = hcd_status_state(st->state, move);
	w->fault = hcd_status_fault(st->fault);
	w->step = st->state == HC_CS_IDLE		   ? 0
		  : st->readings_done < st->readings_total ? st->readings_done + 1
							   : st->readings_total;
	w->num_steps = st->readings_total;
	w->axis = (int8_t)st->axis;
	w->repeat = in_axis ? st->pair : 0;
	w->reading = (int8_t)(in_axis ? st->side + 1 : 0);
}

/* Does next describe another robot: another kinematics kind, joint count or joint names? */
static int shape_changed(const struct hc_robot *run, const struct hc_robot *next)
{
	int j;

	if (next->kind != run->kind || next->n_joints != run->n_joints)
		return 1;
	for (j = 0; j < run->n_joints; j++)
		if (strcmp(next->joint[j].name, run->joint[j].name) ||
		    next->joint[j].type != run->joint[j].type)
			return 1;
	return 0;
}

void hcd_reload_check(const struct hc_config *run, struct hc_config *next, struct hcd_reload *r)
{
	memset(r, 0, sizeof(*r));
	if (shape_changed(&run->robot, &next->robot)) {
		r->refused = 1;
		r->warning = "SIGHUP: the new config describes another robot (kinematics, joint "
			     "count or joint names changed): refused, the running configuration "
			     "stays; restart headcald to take it";
		return;
	}
	next->cycle.has_probe[0] = run->cycle.has_probe[0];
	next->cycle.has_probe[1] = run->cycle.has_probe[1];
	next->cycle.encoder_mask = run->cycle.encoder_mask;
	if (strcmp(next->robot.name, run->robot.name) ||
	    memcmp(&next->can, &run->can, sizeof(next->can)) ||
	    memcmp(&next->sensors, &run->sensors, sizeof(next->sensors)) ||
	    strcmp(next->daemon.lcm_url, run->daemon.lcm_url) ||
	    next->daemon.lcm_ttl != run->daemon.lcm_ttl ||
	    strcmp(next->daemon.state_dir, run->daemon.state_dir) ||
	    strcmp(next->daemon.control_socket, run->daemon.control_socket) ||
	    strcmp(next->daemon.operator_group, run->daemon.operator_group) ||
	    next->daemon.lcm_commands != run->daemon.lcm_commands ||
	    next->cycle.motion != run->cycle.motion ||
	    strcmp(next->cycle.key_file, run->cycle.key_file) ||
	    next->cycle.authenticate != run->cycle.authenticate) {
		r->restart_needed = 1;
		r->warning = "SIGHUP: changes to the robot name, [can], [encoder], [modbus], "
			     "[sensor], [lcm], state_dir, the control socket, its group, or the "
			     "motion mode and its key need a restart; the running ones are kept";
	}
	/* who may move the robot, and how, never changes under a running daemon */
	next->cycle.motion = run->cycle.motion;
	memcpy(next->cycle.key_file, run->cycle.key_file, sizeof(next->cycle.key_file));
	next->cycle.authenticate = run->cycle.authenticate;
	r->robot = 1;
}

void hcd_reload_apply(struct hc_config *run, const struct hc_config *next,
		      const struct hcd_reload *r)
{
	if (r->robot) {
		char name[HC_NAME_MAX];
		memcpy(name, run->robot.name, sizeof(name));
		run->robot = next->robot;
		memcpy(run->robot.name, name, sizeof(name));
	}
	run->planner = next->planner;
	run->cycle = next->cycle;
	run->daemon.log_level = next->daemon.log_level;
	run->daemon.joints_hz = next->daemon.joints_hz;
	run->daemon.status_hz = next->daemon.status_hz;
	run->daemon.stall_ms = next->daemon.stall_ms;
	run->verify = next->verify;
}
