/* headcald's internals, shared by src/headcald/daemon*.c only. */
#ifndef HCD_DAEMON_PRIVATE_H
#define HCD_DAEMON_PRIVATE_H

#include <json-c/json.h>
#include <lcm/lcm.h>

#include "hc_acq.h"
#include "hc_can.h"
#include "hc_canopen.h"
#include <headcal/hc_config.h>
#include "hc_cycle.h"
#include <headcal/hc_daemon_cfg.h>

#include "daemon.h"
#include <headcal/hc_eval.h>
#include "hc_lcmpub.h"
#include "hc_log.h"
#include "hc_modbus.h"
#include <headcal/hc_plan.h>
#include "hc_store.h"

#include <lcmtypes/headcal_command_t.h>
#include <lcmtypes/headcal_cycle_status_t.h>
#include <lcmtypes/headcal_joint_state_t.h>
#include <lcmtypes/headcal_move_request_t.h>
#include <lcmtypes/headcal_move_status_t.h>
#include <lcmtypes/headcal_plan_t.h>
#include <lcmtypes/headcal_result_t.h>
#include <lcmtypes/headcal_sensor_reading_t.h>

#define HCD_EVQ	     32
#define HCD_SEEN_IDS 16

struct hcd {
	struct hc_config cfg;
	char url[320];
	char ch_status[96], ch_joints[96], ch_plan[96], ch_result[96], ch_command[96];
	char ch_move_req[96], ch_move_status[96], ch_sensors[96];

	struct hc_cycle *cycle;
	struct hc_can *can;
	struct hc_canopen *co;
	struct hc_acq *acq;
	struct hc_modbus *mb;
	struct hc_lcmpub *pub;
	lcm_t *lcm;
	lcm_subscription_t *sub_cmd; /* raw: decoded by hc_lcm_decode_*() (hc_lcm_check.h) */
	lcm_subscription_t *sub_move;
	struct hc_store *store;
	int sfd, tfd_cycle, tfd_tick;
	uint32_t timer_token;
	uint32_t last_move_seq; /* a move request that may still be executing */
	int sensor_of_axis[2];	/* sensor index, -1 when none */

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
	char last_status_line[320];
	/* where the time of the cycle goes (s per state), for the result and the benchmark */
	double state_s[HC_CS_COUNT];
	int64_t state_since;
	enum hc_cycle_state state_last;

	/* the last command ids and their answers: a repeat (a resend after a lost answer) gets
	 * the same answer again and is not executed twice */
	int64_t seen_ids[HCD_SEEN_IDS];
	char seen_answer[HCD_SEEN_IDS][HC_CYCLE_MSG_MAX + 16];
	int seen_n;

	struct hc_ratelimit rl_enc, rl_cmd, rl_pub;
};

int64_t hcd_mono_ns(void);
int64_t hcd_utime(void);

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

/* The end-link angle (SCARA: q2 + q3 + q4; DH: rotation of the last frame about z0). */
double hcd_end_angle(const struct hc_robot *r, const double *q);

#endif
