/* The measurement cycle as a pure state machine: state + event -> state + actions. It never
 * does I/O, reads a clock or allocates after create: the runner (the daemon) feeds it events
 * (commands, the plan, move status, encoder snapshots, probe and sensor results, timeouts)
 * and executes the actions it returns (move requests, probe coil, sensor sampling, timers,
 * status, compute, publish, store). Every transition is tested without threads or sockets.
 *
 * For each axis asked (x, then y): plan -> approach pose -> station -> settle -> extend probe
 * (when the axis has a probe coil) -> read -> retract -> turn the end link 180 deg -> settle ->
 * extend -> read -> retract, the pair repeated N times; after the axis the arm departs to the
 * approach pose; then compute, publish, store. Measuring modes (docs/method.md, care point 6): hold
 * (only the end link turns between readings) and reapproach (before every reading the arm
 * goes to the approach pose and back). Motion modes: lcm (move requests answered by move
 * status) and manual (the target is published, the operator jogs the robot there and
 * confirms; the confirm is accepted only when the encoders put the robot within tolerance).
 * Every wait has a timeout. An abort or a fault retracts the probe, stops motion, reports a
 * fault code and message, and returns to idle; when that retraction is not confirmed, the next
 * start retracts the probe again before anything moves. */
#ifndef HC_CYCLE_H
#define HC_CYCLE_H

#include <stdint.h>
#include <stdio.h>

#include <headcal/hc_error.h>
#include <headcal/hc_cycle_cfg.h>
#include <headcal/hc_eval.h>
#include <headcal/hc_ini.h>
#include <headcal/hc_robot.h>

#ifdef __cplusplus
extern "C" {
#endif

/* A fault's text reaches the user whole (the log line, cycle_status on LCM, the control
 * socket's status): an event brings a text of at most HC_CYCLE_TEXT_MAX - 1 characters (a
 * sensor's or the planner's message, HC_ERROR_MSG_MAX, always fits; a robot controller's
 * longer text is cut by hc_cycle_event_text(), marked), and the cycle's own messages have room
 * for that text and the words it puts around it (which axis, pair and reading; a retraction
 * that failed too). */
#define HC_CYCLE_TEXT_MAX    640
#define HC_CYCLE_MSG_MAX     1024
#define HC_CYCLE_MAX_ACTIONS 12
#define HC_AXIS_MASK(a)	     (1u << (a))
#define HC_AXES_ALL	     (HC_AXIS_MASK(HC_AXIS_X) | HC_AXIS_MASK(HC_AXIS_Y))

enum hc_cycle_state {
	HC_CS_IDLE = 0,
	HC_CS_PLANNING,
	HC_CS_MOVING,	    /* a move request is out (lcm) */
	HC_CS_WAIT_CONFIRM, /* the operator is to jog the robot to the target (manual) */
	HC_CS_SETTLING,
	HC_CS_EXTENDING,
	HC_CS_READING,
	HC_CS_RETRACTING,
	HC_CS_COMPUTING,
	HC_CS_STORING,
	HC_CS_ABORTING, /* retracting the probe after an abort or a fault */
	HC_CS_COUNT
};

enum hc_fault {
	HC_FAULT_NONE = 0,
	HC_FAULT_ABORTED,	    /* an operator or a shutdown asked */
	HC_FAULT_PLAN,		    /* the planner failed */
	HC_FAULT_UNREACHABLE,	    /* an axis asked has no admissible station, or a pose of its
				     * plan lies outside a joint's limits */
	HC_FAULT_MOVE_FAILED,	    /* the controller answered failed */
	HC_FAULT_MOVE_TIMEOUT,	    /* no done in time (or the operator never confirmed) */
	HC_FAULT_SETTLE_TIMEOUT,    /* the encoders never settled on the target */
	HC_FAULT_PROBE,		    /* the probe coil could not be set or did not report */
	HC_FAULT_READ,		    /* the sensor failed, was out of range or too noisy */
	HC_FAULT_MOVED_DURING_READ, /* the encoders changed while the sensor was read */
	HC_FAULT_ENCODER,	    /* the runner reported an encoder fault */
	HC_FAULT_SENSOR_BUS,	    /* the runner reported a sensor bus fault */
	HC_FAULT_COMPUTE,	    /* the evaluation refused the readings */
	HC_FAULT_STORE,		    /* the result could not be stored (it was published) */
	HC_FAULT_INTERNAL,
	HC_FAULT_COUNT
};

enum hc_move_status { HC_MOVE_ACCEPTED = 0, HC_MOVE_MOVING, HC_MOVE_DONE, HC_MOVE_FAILED };

/* Which move of the sequence a move action is. */
enum hc_move_kind { HC_MOVE_APPROACH = 0, HC_MOVE_STATION, HC_MOVE_TURN, HC_MOVE_DEPART };

/* The plan the runner hands back for one axis. */
struct hc_cycle_axis_plan {
	int reachable;
	char reason[HC_CYCLE_MSG_MAX];
	double station_s;		    /* end-link axis coordinate on the axis, m */
	double predicted_error;		    /* the planner's axis error there, m */
	double q_approach[HC_MAX_JOINTS];   /* approach (and depart) pose */
	double q_station[2][HC_MAX_JOINTS]; /* before and after the turn */
	/* how each joint's error moves a reading at the station (hc_eval_station_fill); the
	 * accuracy stop predicts with it and corrects the pairs' scatter for the arm's motion
	 * through its ja[]. n_joints 0: none (the observed scatter alone decides) */
	struct hc_eval_station station;
};

enum hc_cycle_event_type {
	HC_EV_START = 0,   /* command: axes, repeats, mode */
	HC_EV_ABORT,	   /* command */
	HC_EV_CONFIRM,	   /* command (manual mode) */
	HC_EV_PLANNED,	   /* the plan (ok) or why it failed */
	HC_EV_MOVE_STATUS, /* from the controller: seq, status, message */
	HC_EV_JOINTS,	   /* an encoder snapshot */
	HC_EV_PROBE_DONE,  /* the coil was written: ok, extended */
	HC_EV_READING,	   /* the sampled sensor: ok, value, spread, count */
	HC_EV_TIMEOUT,	   /* the timer with this token expired */
	HC_EV_COMPUTED,	   /* ok or why not */
	HC_EV_STORED,	   /* ok or why not */
	HC_EV_FAULT,	   /* a fault seen by the runner (encoder or sensor bus) */
	HC_EV_COUNT
};

struct hc_cycle_event {
	enum hc_cycle_event_type type;
	int64_t now_ns; /* CLOCK_MONOTONIC of the event */
	union {
		struct {
			int64_t request_id;
			unsigned axes; /* HC_AXIS_MASK bits; 0: both */
			int repeats;   /* 0: the configured default, else 1..HC_EVAL_MAX_PAIRS */
			int mode;      /* enum hc_eval_mode; -1: the configured default */
		} start;
		struct {
			int64_t request_id;
		} command; /* abort, confirm */
		struct {
			int ok;
			struct hc_cycle_axis_plan axis[2];
		} planned;
		struct {
			uint32_t seq;
			enum hc_move_status status;
		} move;
		struct {
			int n;
			unsigned valid_mask;
			double q[HC_MAX_JOINTS];
			double qd[HC_MAX_JOINTS];
		} joints;
		struct {
			uint32_t id; /* of the probe action */
			int ok;
			int extended;
		} probe;
		struct {
			uint32_t id; /* of the sample action */
			int ok;
			double value;  /* m, as a coordinate along +a (direction applied) */
			double spread; /* m, max - min of the samples */
			int n;
		} reading;
		struct {
			uint32_t token;
		} timeout;
		struct {
			int ok;
		} done; /* computed, stored */
		struct {
			enum hc_fault code;
		} fault;
	} u;
	char msg[HC_CYCLE_TEXT_MAX]; /* a message that comes with the event (reason, error) */
};

enum hc_cycle_action_type {
	HC_ACT_REPLY = 0,   /* answer a command: request_id, ok, msg */
	HC_ACT_STATUS,	    /* the status changed: publish it */
	HC_ACT_PLAN,	    /* plan these axes, then feed HC_EV_PLANNED */
	HC_ACT_MOVE,	    /* lcm: send a move request; manual: publish the target */
	HC_ACT_STOP_MOTION, /* abandon the move requests out (lcm: a stop request) */
	HC_ACT_PROBE,	    /* set the axis's probe coil: extend or retract */
	HC_ACT_SAMPLE,	    /* sample the axis's sensor n times, then feed HC_EV_READING */
	HC_ACT_TIMER,	    /* (re)arm the one timer: token, after timeout_ns */
	HC_ACT_TIMER_CANCEL,
	HC_ACT_COMPUTE, /* evaluate hc_cycle_record(), then feed HC_EV_COMPUTED */
	HC_ACT_PUBLISH_RESULT,
	HC_ACT_STORE, /* store the result, then feed HC_EV_STORED */
	HC_ACT_COUNT
};

struct hc_cycle_action {
	enum hc_cycle_action_type type;
	int axis; /* enum hc_axis where it applies, else -1 */
	union {
		struct {
			int64_t request_id;
			int ok;
		} reply;
		struct {
			unsigned axes;
		} plan;
		struct {
			uint32_t seq;
			enum hc_move_kind kind;
			int manual;
			int n;
			double q[HC_MAX_JOINTS];
		} move;
		struct {
			uint32_t id; /* echo it in HC_EV_PROBE_DONE */
			int extend;
		} probe;
		struct {
			uint32_t id; /* echo it in HC_EV_READING */
			int n;
		} sample;
		struct {
			uint32_t token;
			int64_t timeout_ns;
		} timer;
	} u;
	char msg[HC_CYCLE_MSG_MAX]; /* reply reason, manual instructions */
};

struct hc_cycle_actions {
	int n;
	struct hc_cycle_action a[HC_CYCLE_MAX_ACTIONS];
};

struct hc_cycle_status {
	enum hc_cycle_state state;
	int axis;	   /* enum hc_axis being measured, -1 when none */
	int pair, repeats; /* pair being measured (1-based) of repeats */
	int side;	   /* 0 before, 1 after the turn */
	int readings_done, readings_total;
	double progress; /* 0..1 */
	enum hc_eval_mode mode;
	enum hc_motion_mode motion;
	enum hc_fault fault;	    /* of the last cycle, or the one being handled */
	int last_ok;		    /* the last cycle ended with a stored result */
	uint32_t move_seq;	    /* the move request outstanding, 0 when none */
	int64_t request_id;	    /* of the start command of this (or the last) cycle */
	char msg[HC_CYCLE_MSG_MAX]; /* a human message: what happens or what went wrong */
};

/* Why an axis stopped taking pairs. */
enum hc_cycle_stop {
	HC_STOP_FIXED = 0,   /* the repeats asked for (no accuracy target) */
	HC_STOP_TARGET,	     /* the target sigma was reached */
	HC_STOP_MAX_REPEATS, /* max_repeats pairs taken, the target not reached */
	HC_STOP_FLOOR,	     /* the predicted floor (errors repeats do not average, hold
			      * mode's arm joints) is above the target: more pairs cannot reach it */
	HC_STOP_COUNT
};

/* One reading as the cycle recorded it. */
struct hc_cycle_reading {
	double value;  /* m along +a */
	double spread; /* m */
	int n_samples;
	double q[HC_MAX_JOINTS]; /* the encoders while reading (mean of start and end) */
	int64_t t_ns;
};

/* Everything the compute step needs: what was asked, the plan, the readings. */
struct hc_cycle_record {
	unsigned axes;
	int repeats;
	enum hc_eval_mode mode;
	enum hc_motion_mode motion;
	int64_t request_id;
	int64_t started_ns, finished_ns;
	struct hc_cycle_axis_plan plan[2];
	int n_pairs[2]; /* complete pairs */
	struct hc_cycle_reading reading[2][HC_EVAL_MAX_PAIRS][2];
	/* the accuracy stop: target (m, 0: fixed repeats), why each axis stopped, and the
	 * axis's combined 1 sigma (the larger of the predicted one and the observed scatter
	 * over sqrt(pairs)) of its half-difference and registration when it stopped */
	double target_sigma;
	enum hc_cycle_stop stop[2];
	double sigma_offset[2], sigma_zero[2];
	/* the settles after the controller's done: how many, the time until the encoders were
	 * first within tolerance and slow for good (the arm coming to rest), and the time past
	 * settle_time the snapshot that ended each window came (the judgement's granularity) */
	int n_settles;
	int64_t settle_rest_ns, settle_late_ns;
};

struct hc_cycle;

/* Create a cycle in the idle state. NULL on bad config (err says what) or no memory.
 * Init only. */
struct hc_cycle *hc_cycle_create(const struct hc_cycle_cfg *cfg, struct hc_error *err);
/* Accepts NULL. Init only. */
void hc_cycle_destroy(struct hc_cycle *c);

/* Nobody knows whether the probes are in (headcald has just started, perhaps after a crash
 * with a probe out): the next start retracts every configured probe before anything moves,
 * and a failed retraction ends that start in a probe fault. Event-loop thread. */
void hc_cycle_probes_unknown(struct hc_cycle *c);

/* Take a new configuration; only when idle (-EBUSY otherwise, -EINVAL with err on bad
 * config). Event-loop thread. */
int hc_cycle_reconfigure(struct hc_cycle *c, const struct hc_cycle_cfg *cfg, struct hc_error *err);

/* Feed one event; the actions to execute, in order, are written to out (out->n of them).
 * Returns 1 when the state changed, 0 otherwise. No allocation, no I/O. Event-loop thread. */
int hc_cycle_step(struct hc_cycle *c, const struct hc_cycle_event *ev,
		  struct hc_cycle_actions *out);

/* The current status (for publishing and the CLI). Event-loop thread. */
void hc_cycle_get_status(const struct hc_cycle *c, struct hc_cycle_status *st);

/* Set ev->msg to text (NULL: empty): whole when it fits (every text headcal's own modules
 * make does), else its start and "...", so that what failed and where, which a message names
 * first, stays (cut between characters: a UTF-8 text stays valid UTF-8); control characters become
 * '?' (a message is one line, and its JSON on the control socket at most twice its length).
 * Real-time safe. */
void hc_cycle_event_text(struct hc_cycle_event *ev, const char *text);
/* The readings of the current (or last) cycle. Event-loop thread. */
const struct hc_cycle_record *hc_cycle_record(const struct hc_cycle *c);
/* Is a cycle running (any state but idle)? */
int hc_cycle_busy(const struct hc_cycle *c);

const char *hc_cycle_state_name(enum hc_cycle_state s);
const char *hc_fault_name(enum hc_fault f);
const char *hc_motion_mode_name(enum hc_motion_mode m);
/* "fixed", "target", "max-repeats", "floor". Any thread. */
const char *hc_cycle_stop_name(enum hc_cycle_stop s);

/* The accuracy an axis has after n complete pairs of rec (hc_cycle_record): the predicted
 * 1 sigma of its half-difference and registration (hc_eval_predict with the plan's station)
 * and the observed scatter of both over the pairs, divided by sqrt(n), combined as the larger
 * of the two; *floor_sigma gets the predicted part repeats cannot average down. NAN where n <
 * 2 leaves no scatter. Any thread. */
void hc_cycle_axis_sigma(const struct hc_cycle_record *rec, int axis, int n, double *sigma_offset,
			 double *sigma_zero, double *floor_sigma);

#ifdef __cplusplus
}
#endif
#endif
