/* headcald's internals, shared by src/headcald/daemon*.c only. */
#ifndef HCD_DAEMON_PRIVATE_H
#define HCD_DAEMON_PRIVATE_H

#include <json-c/json.h>
#include <lcm/lcm.h>
#include <poll.h>

#include "hc_acq.h"
#include "hc_can.h"
#include "hc_canopen.h"
#include "hc_co_reconf.h"
#include "hc_clock.h"
#include <headcal/hc_config.h>
#include "hc_control.h"
#include "hc_cycle.h"
#include <headcal/hc_daemon_cfg.h>
#include <headcal/hc_link.h>

#include "daemon.h"
#include "daemon_msg.h"
#include <headcal/hc_eval.h>
#include "hc_lcmpub.h"
#include "hc_log.h"
#include "hc_modbus.h"
#include <headcal/hc_plan.h>
#include "hc_history.h"
#include "hc_store.h"

#include <lcmtypes/headcal_command_t.h>
#include <lcmtypes/headcal_cycle_status_t.h>
#include <lcmtypes/headcal_joint_state_t.h>
#include <lcmtypes/headcal_move_request_t.h>
#include <lcmtypes/headcal_move_status_t.h>
#include <lcmtypes/headcal_plan_t.h>
#include <lcmtypes/headcal_result_t.h>
#include <lcmtypes/headcal_sensor_reading_t.h>

#define HCD_EVQ 32
/* The control socket (docs/security.md, "Who may start a calibration"): connections at once; the
 * last free slot is kept for an abort, so connections that have not sent their request hold at most
 * HCD_CONN - 1 */
#define HCD_CONN	     8
#define HCD_REQUEST_NS	     2000000000LL /* a connection's time to send its request */
#define HCD_ACCEPTS_PER_TURN 16		  /* connections accepted per turn of the loop */

/* What the daemon counts and publishes in the cycle status (counter_name[]). */
enum hcd_counter {
	HCD_C_LCM_REFUSED = 0, /* start/confirm (or abort, with [lcm] commands = none) on LCM */
	HCD_C_LINK_BAD_TAG,    /* move status dropped, by hc_link_verdict */
	HCD_C_LINK_OTHER_SESSION,
	HCD_C_LINK_STALE_NONCE,
	HCD_C_LINK_OLD_SEQ,
	HCD_C_LINK_FUTURE_SEQ,
	HCD_C_STOPS_REPEATED,  /* a stop sent again: not answered yet */
	HCD_C_CONTROL_REFUSED, /* control-socket peers outside the operator group */
	HCD_C_TARGETS_REFUSED, /* moves not sent: a target outside the joint limits */
	HCD_COUNTERS
};
extern const char *const hcd_counter_names[HCD_COUNTERS];

/* One connection on the control socket: one command, its answer, a followed start's
 * progress and end. */
struct hcd_conn {
	int fd;	       /* -1: free */
	int64_t since; /* accepted (monotonic ns): its request is due HCD_REQUEST_NS later */
	int last_slot; /* it took the last free slot: an abort only */
	struct hc_control_peer peer;
	char buf[HC_CONTROL_LINE_MAX + 1];
	size_t len;
	int64_t request_id; /* the command it carried (0: none read yet) */
	int type;	    /* enum hcd_cmd_type */
	int follow;	    /* a start whose progress goes back on the connection */
	int answered, seen_busy;
};

struct hcd {
	struct hc_config cfg;
	char url[320];
	char ch_status[96], ch_joints[96], ch_plan[96], ch_result[96], ch_command[96];
	char ch_move_req[96], ch_move_status[96], ch_sensors[96];

	struct hc_cycle *cycle;
	struct hc_can *can;
	struct hc_canopen *co;
	struct hc_acq *acq;
	struct hc_co_reconf *reconf; /* NULL when the master configures no node */
	struct hc_modbus *mb;
	struct hc_lcmpub *pub;
	lcm_t *lcm;
	lcm_subscription_t *sub_cmd; /* raw: decoded by hc_lcm_decode_*() (hc_lcm_check.h) */
	lcm_subscription_t *sub_move;
	struct hc_store *store;
	int sfd, tfd_cycle, tfd_tick;
	uint32_t timer_token;
	/* the robot-controller link (docs/security.md): what goes out is signed, what comes in
	 * checked; the seq on the wire is the daemon's own, one per request */
	int authenticate;
	struct hc_link_key key;
	struct hc_link_daemon link;
	int64_t wire_seq;	  /* the last seq sent */
	int64_t move_wire;	  /* the move in flight (0: none) */
	uint32_t move_cycle_seq;  /* its seq in the cycle's numbering */
	int64_t move_nonce;	  /* the controller nonce it carried */
	int move_taken;		  /* the controller answered it */
	int64_t move_sent;	  /* when it went out (monotonic ns) */
	int64_t prev_move_wire;	  /* the last move a stop superseded: its answers are expected */
	int moved;		  /* a move went out since the last stop: a fault stops the robot,
				   * even when that move was answered (done, failed) */
	int stop_pending;	  /* a stop not yet answered with its seq or a later one: it is
				   * sent again (the session's first request is one) */
	int64_t nonce_wait_since; /* a move waits for the controller's first announcement, or
				   * for the answer to the stop before it */
	uint32_t nonce_wait_seq;  /* its seq in the cycle's numbering (target: target[]) */
	int64_t stop_wire, stop_since, stop_sent;
	int stop_relearn; /* the stop went unanswered so long that the nonce is learnt again */
	int64_t counters[HCD_COUNTERS];

	/* the operator's control socket */
	int listen_fd;
	gid_t operator_gid;
	struct hcd_conn conn[HCD_CONN];
	int64_t next_request_id;
	char requested_by[HC_CONTROL_NAME_MAX]; /* who started the calibration */
	int64_t requested_uid;
	struct hcd_names *names; /* user names, looked up off the loop (daemon_names.c) */
	int sensor_of_axis[2];	 /* sensor index, -1 when none */

	/* events produced while executing actions, fed after them */
	struct hc_cycle_event evq[HCD_EVQ];
	int evq_n;
	int feeding;

	/* live state */
	int have_snap;
	struct hc_acq_snapshot snap;
	int64_t last_snap_mono;
	uint64_t last_snap_seq;
	double q[HC_MAX_JOINTS], qd[HC_MAX_JOINTS];
	unsigned valid;
	uint64_t boots[HC_CAN_MAX_ENCODERS]; /* reboots seen per encoder (hc_joint_state) */
	int enc_fault;
	int64_t invalid_since; /* the encoders are invalid since (0: they are valid) */
	int ready, stop_requested;
	int64_t start_mono, stop_deadline;
	uint64_t ticks;
	int stalled;
	uint64_t watchdog_usec;
	int64_t last_watchdog;
	int64_t last_status_pub;

	/* what the cycle asked last */
	int target_n;
	double target[HC_MAX_JOINTS];
	enum hc_move_kind target_kind;
	struct hc_axis_plan plan[2];
	int have_plan[2];
	struct hc_eval_result eval;
	struct json_object *result;
	char result_id[HC_STORE_ID_MAX];
	char last_status_line[HC_CYCLE_MSG_MAX + 8]; /* the STATUS= line last sent */
	/* where the time of the cycle goes (s per state), for the result and the benchmark */
	double state_s[HC_CS_COUNT];
	int64_t state_since;
	enum hc_cycle_state state_last;

	struct hcd_seen seen; /* the last command ids and their answers (daemon_msg.h) */

	/* a short check (headcal verify): the calibration it checks (daemon_verify.c) */
	struct hcd_verify {
		int64_t request_id; /* of its start (0: none asked) */
		double tolerance_m; /* 0: 3 combined sigma */
		struct hc_hist_point ref;
		struct hc_hist_compare cmp; /* the last check's comparison */
	} verify;
	/* the first and the newest full calibration in the store (daemon_verify.c) */
	struct hcd_history {
		int have_base, have_last_cal;
		struct hc_hist_point base, last_cal;
		int last_cal_mode; /* enum hcd_cmd_mode of last_cal */
	} hist;
	/* the newest result's quantities outside headcal history's control limits ("": none) */
	char drift[128];

	/* log rate limits, one per fault path: encoders, LCM commands, the LCM ring, the control
	 * socket's refusals, the link's dropped move statuses, stops repeated unanswered (the
	 * controller gone) */
	struct hc_ratelimit rl_enc, rl_cmd, rl_pub, rl_ctl, rl_link, rl_stop;
};

/* Build the evaluation input from the cycle's record, run it, and make the JSON result.
 * 0, or a negative errno with err (the evaluation's refusal). */
int hcd_compute(struct hcd *d, struct hc_error *err);
/* Log each CANopen encoder's identity as start-up read it (1000h, 1018h). */
void hcd_log_encoders(const struct hcd *d);
/* Publish the last computed result as headcal_result_t. */
void hcd_publish_result(struct hcd *d);
/* Plan the axes asked into d->plan and the cycle's plan event. */
void hcd_plan(struct hcd *d, unsigned axes, struct hc_cycle_event *ev);
/* Publish the plan as headcal_plan_t. */
void hcd_publish_plan(struct hcd *d, int64_t request_id);

/* Feed an event to the cycle and execute what it asks, then the events that produced (daemon.c). */
void hcd_feed(struct hcd *d, const struct hc_cycle_event *ev);

/* --- the control socket (daemon_control.c) --- */
/* Open it: the group's gid, the listening socket. 0 or a negative errno with err. Init only. */
int hcd_control_open(struct hcd *d, struct hc_error *err);
/* The poll loop's part: fds (listening socket first, then one per connection slot, -1 when
 * free) for the pollfd array, and what to do when they are ready. */
int hcd_control_fds(const struct hcd *d, struct pollfd *pfd, int max);
void hcd_control_ready(struct hcd *d, const struct pollfd *pfd, int n);
/* The cycle answered command request_id: tell the connection that carried it. */
void hcd_control_answer(struct hcd *d, int64_t request_id, int ok, const char *answer);
/* The cycle's status changed: a followed start's progress, and its end. */
void hcd_control_status(struct hcd *d);
/* Close every connection (stopping). */
void hcd_control_close(struct hcd *d);
/* Who started the calibration: the user's name, looked up by now (the number otherwise). */
const char *hcd_control_requested_by(struct hcd *d);

/* --- user names off the loop (daemon_names.c) --- */
/* Start the lookup thread; the members of group are looked up first. NULL with err. Init
 * only. */
struct hcd_names *hcd_names_start(gid_t group, struct hc_error *err);
/* The name of uid into name: 1 when it is known, else 0 with the number, and the thread asked
 * to look it up. Never waits for the name service (a short mutex). Any thread. */
int hcd_names_get(struct hcd_names *n, uid_t uid, char *name, size_t len);
/* Stop the thread (NULL is fine); one hung in the name service is left behind. */
void hcd_names_stop(struct hcd_names *n);

/* --- short checks and drift (daemon_verify.c) --- */
/* A verify request: find the last full calibration, and make cmd (whose request_id is set)
 * the start that checks it: its mode, the axes asked or configured, the pairs. 0, or a
 * negative errno with why (no calibration, an axis it did not measure). */
int hcd_verify_prepare(struct hcd *d, const struct hc_control_request *q, struct hcd_cmd *cmd,
		       char *why, size_t len);
/* Is the cycle's current (or last) run a check? */
int hcd_verifying(const struct hcd *d);
/* A check's plan: its stations must be the calibration's (else the plan fails). */
void hcd_verify_plan(struct hcd *d, struct hc_cycle_event *ev);
/* Mark the computed result with its kind; a check's also with its comparison. */
void hcd_verify_result(struct hcd *d);
/* A check's verdict for the end line of its connection (the caller puts it), or NULL. */
struct json_object *hcd_verify_end(const struct hcd *d, int64_t request_id);
/* Read the store once (init only): its first and newest calibrations, and the drift of its
 * newest result (d->drift). */
void hcd_history_open(struct hcd *d);
/* The result d->result was stored: the newest calibration (when it is one), its drift. */
void hcd_history_stored(struct hcd *d);

/* The end-link angle (SCARA: q2 + q3 + q4; DH: rotation of the last frame about z0). */
double hcd_end_angle(const struct hc_robot *r, const double *q);
/* +1 when the end link's axis points up at q (a SCARA's always), -1 when down: then the
 * head's offset in the base plane is R(theta) (tx, -ty). Any thread. */
int hcd_end_handedness(const struct hc_robot *r, const double *q);

#endif
