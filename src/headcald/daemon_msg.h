/* headcald's translation between messages and the cycle, as pure functions that daemon.c's
 * callbacks call: command intake (a command in, a cycle event or a refusal out), the answers
 * kept for resent commands, the answer and status words the status message carries, and what
 * a reload may apply. No I/O, no clock, no LCM handle: tests/test_daemon_msg.c drives them
 * like tests/test_cycle.c drives the cycle. */
#ifndef HCD_DAEMON_MSG_H
#define HCD_DAEMON_MSG_H

#include <stddef.h>
#include <stdint.h>

#include <headcal/hc_config.h>
#include <headcal/hc_daemon_cfg.h>
#include <headcal/hc_plan.h>

#include "hc_cycle.h"

#define HCD_SEEN_IDS   16
#define HCD_ANSWER_MAX (HC_CYCLE_MSG_MAX + 16) /* "accepted: " or "rejected: " and the reason */

/* --- command intake --- */

/* What a command asks, whatever carried it: daemon.c fills it from headcal_command_t, and a
 * control socket can fill it from its own messages. Values no enum below names are refused by
 * hcd_intake(), so a translator maps what it does not know to -1. */
enum hcd_cmd_type { HCD_CMD_START = 1, HCD_CMD_ABORT, HCD_CMD_CONFIRM };
enum hcd_cmd_mode { HCD_MODE_DEFAULT = 0, HCD_MODE_HOLD, HCD_MODE_REAPPROACH };

struct hcd_cmd {
	const char *robot;  /* NULL when the sender named none */
	int64_t request_id; /* the sender's; 0 is never deduplicated */
	int type;	    /* enum hcd_cmd_type */
	/* start only */
	int repeats; /* 0: the configured default; the cycle checks the range (hc_cycle.h) */
	int mode;    /* enum hcd_cmd_mode */
	int n_axes;  /* as sent: 0 for both axes; more than 2 is refused */
	int axes[2]; /* enum hc_axis, the first min(n_axes, 2) of those sent */
};

/* What the intake needs to know of the daemon. */
struct hcd_intake_ctx {
	const char *robot;     /* this daemon's robot name */
	int sensor_of_axis[2]; /* -1: no [sensor] for that axis */
	int stopping;	       /* SIGTERM seen: no new calibration */
};

/* A command in, the cycle's event out (now_ns left 0). 0 with ev; -EINVAL when refused, why
 * the reason (the answer is hcd_answer(0, why)); -ENOENT when the command names another
 * robot: it is not answered, why is the line to log. The cycle refuses what only it knows
 * (a calibration running, no encoder snapshot) and checks the repeats, whose default only it
 * knows: each field is checked in one place. Any thread. */
int hcd_intake(const struct hcd_intake_ctx *ctx, const struct hcd_cmd *cmd,
	       struct hc_cycle_event *ev, char *why, size_t len);

/* The answer as the status message carries it: "accepted: msg" or "rejected: msg". Any
 * thread. */
void hcd_answer(char *buf, size_t len, int ok, const char *msg);

/* --- the answers kept for resent commands --- */

/* The last HCD_SEEN_IDS commands executed (handed to the cycle), by id and type, and their
 * answers: a repeat (a resend after a lost answer, a late duplicate) gets the same answer again
 * and is not executed twice. Only executed commands are kept: a refused one is refused again
 * when it is resent, so that a sender who sends refused commands under the ids another sender
 * will use cannot make those commands "seen before" (the ids are public: every answer in the
 * status echoes its id). An abort is never kept (it is idempotent, and a stop must never be
 * suppressed), nor id 0. Zeroed is empty. */
struct hcd_seen {
	int64_t id[HCD_SEEN_IDS];
	int type[HCD_SEEN_IDS]; /* enum hcd_cmd_type */
	char answer[HCD_SEEN_IDS][HCD_ANSWER_MAX];
	int n;
};

/* Was command id of this type executed already? Its answer ("" while it has none), or NULL:
 * it is new (an abort and id 0 always are). Records nothing. Any thread (the caller's
 * table). */
const char *hcd_seen_check(const struct hcd_seen *t, int64_t id, int type);
/* Record command id of this type as executed, the oldest forgotten when the table is full;
 * nothing for an abort or id 0. Any thread (the caller's table). */
void hcd_seen_record(struct hcd_seen *t, int64_t id, int type);
/* Keep the answer to command id (the newest entry of that id: the cycle answers a command
 * while it executes it) for its repeats; nothing when id is not in the table. Any thread (the
 * caller's table). */
void hcd_seen_answer(struct hcd_seen *t, int64_t id, const char *answer);

/* --- commands on LCM --- */

/* What the daemon does with a command that came on the LCM COMMAND channel. */
enum hcd_lcm_verdict {
	HCD_LCM_EXECUTE = 0, /* feed ev to the cycle: it is recorded in the table */
	HCD_LCM_REPEAT,	     /* executed before: *answer is its answer ("" none yet), sent again */
	HCD_LCM_REFUSED,     /* refused by the intake: why is the reason, answer it */
	HCD_LCM_POLICY,	     /* refused by [lcm] commands (count it): why is the reason */
	HCD_LCM_OTHER_ROBOT, /* not for this robot: not answered, why is the line to log */
};

/* The intake of a command on LCM: the intake's checks (hcd_intake), the [lcm] commands policy
 * (only an abort, and only with commands = abort: docs/security.md), then the table of executed
 * commands. Any thread (the caller's table). */
enum hcd_lcm_verdict hcd_lcm_intake(const struct hcd_intake_ctx *ctx, enum hc_lcm_commands policy,
				    struct hcd_seen *seen, const struct hcd_cmd *cmd,
				    struct hc_cycle_event *ev, const char **answer, char *why,
				    size_t len);

/* --- status words --- */

/* The numbers of headcal_cycle_status_t for a cycle status. */
struct hcd_status_words {
	int8_t state;	   /* STATE_* */
	int16_t fault;	   /* FAULT_* */
	int32_t step;	   /* 1-based reading, 0 when idle */
	int32_t num_steps; /* readings in the calibration */
	int8_t axis;	   /* AXIS_*, AXIS_NONE outside an axis */
	int32_t repeat;	   /* 1-based reading pair, 0 outside an axis */
	int8_t reading;	   /* 1 before the turn, 2 after, 0 outside an axis */
};

/* Map a cycle status (and the kind of the move out, for the moving state) to the words of
 * headcal_cycle_status_t. Any thread. */
void hcd_status_words(const struct hc_cycle_status *st, enum hc_move_kind move,
		      struct hcd_status_words *w);
/* STATE_* of a cycle state; move is the kind of the move out (HC_CS_MOVING only). */
int8_t hcd_status_state(enum hc_cycle_state s, enum hc_move_kind move);
/* FAULT_* of a cycle fault. */
int16_t hcd_status_fault(enum hc_fault f);

/* --- reload (SIGHUP) --- */

/* What a reload may apply of a newly loaded config. */
struct hcd_reload {
	/* another robot (kinematics, joint count, joint names or types): nothing is applied,
	 * the running configuration stays; warning says so */
	int refused;
	/* the robot name, the buses, the sensors, LCM, the state directory, the control
	 * socket or its group, the motion mode or its key changed: those need a restart and
	 * the running ones are kept; warning says so (NULL otherwise) */
	int restart_needed;
	const char *warning;
	/* the [robot] geometry is taken (the name is kept) */
	int robot;
};

/* Compare the running config with a newly loaded one. It carries over to next what the daemon
 * derived at start from the buses and sensors it keeps (which axes have a probe, which joints
 * an encoder), so that next->cycle is what the cycle is to be reconfigured with. Any
 * thread. */
void hcd_reload_check(const struct hc_config *run, struct hc_config *next, struct hcd_reload *r);
/* Apply to the running config what hcd_reload_check() allowed: the robot (if r->robot), the
 * planner, the cycle, the log level, live-state and status rates and stall limit of
 * [daemon], and [verify]. After the cycle took next->cycle. Any thread. */
void hcd_reload_apply(struct hc_config *run, const struct hc_config *next,
		      const struct hcd_reload *r);

#endif
