/* The solve's input from a cycle's record (docs/method.md, "From readings to the answer"): the
 * one builder that headcald (hcd_compute) and headcal replay share, so a replayed result is
 * what the daemon computed. From each reading's joints and sensor value, the end-link angle and
 * the axis coordinate; from the station's poses, the prediction's sensitivities (a chain: the
 * head's Jacobian before and after the turn) and the joints the approach does not move
 * (held_mask); and the mirror of a chain whose flange faces down. Pure functions over plain
 * structs: no allocation, no I/O; any thread. */
#ifndef HC_EVAL_INPUT_H
#define HC_EVAL_INPUT_H

#include <headcal/hc_error.h>
#include <headcal/hc_eval.h>
#include <headcal/hc_robot.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The end link's angle about base z as the encoders give it: a SCARA's q2 + q3 + q4; a
 * chain's last frame's x axis against base x. Any thread. */
double hc_eval_end_angle(const struct hc_robot *r, const double *q);

/* +1 when the end link's own axis points up at q (its frame turns counter-clockwise seen from
 * above: a SCARA's always does), -1 when it points down (a six-axis arm's flange facing the
 * table). Pointing down, the head's offset in the base plane is R(theta) (tx, -ty): the
 * evaluation (R(theta) t) then solves for (tx, -ty). Any thread. */
int hc_eval_end_handedness(const struct hc_robot *r, const double *q);

/* The joints that keep one error through the reapproaches of a station: those (the end link's
 * excepted) whose approach value equals the station's, since the controller is sent the same
 * value (bit j: joint j; a SCARA or q_approach NULL: 0). Any thread. */
unsigned hc_eval_held_mask(const struct hc_robot *r, const double *q_station,
			   const double *q_approach);

/* Clear in for a solve in mode and set the prior head offset in the frame the evaluation
 * solves in. q_first[a] is the first reading's joints of axis a, NULL when a was not
 * measured. *hand: the handedness both axes share (+1, or -1: mirrored). 0, or -EDOM with err
 * set when the end link's axis points up at one station and down at the other. Any thread. */
int hc_eval_input_begin(struct hc_eval_input *in, const struct hc_robot *r, enum hc_eval_mode mode,
			const double *const q_first[2], int *hand, struct hc_error *err);

/* Reading s (0 before, 1 after the turn) of pair k on axis a: u the sensor value as a
 * coordinate along +a, q the joints the encoders gave. Any thread. */
void hc_eval_input_reading(struct hc_eval_input *in, const struct hc_robot *r, int a, int k, int s,
			   const double *q, double u);

/* A station's sensitivities on axis a for the prediction: q0 and q1 the joints before and after
 * the turn (a reading's, or the planned ones), q_station and q_approach the planned station and
 * approach poses (q_approach NULL when not known: every joint moves in reapproach mode),
 * sigma_u one reading's noise. A SCARA: hc_eval_station_fill at q0; a chain:
 * hc_eval_station_fill_turn and held_mask. Any thread. */
void hc_eval_station_build(struct hc_eval_station *st, const struct hc_robot *r, int a,
			   const double *q0, const double *q1, const double *q_station,
			   const double *q_approach, double sigma_u);

/* The same into in's axis a. Any thread. */
void hc_eval_input_station(struct hc_eval_input *in, const struct hc_robot *r, int a,
			   const double *q0, const double *q1, const double *q_station,
			   const double *q_approach, double sigma_u);

/* Back from the evaluation's frame to the end-link frame's (tx, ty) after hc_eval_run, for
 * the hand hc_eval_input_begin gave. Any thread. */
void hc_eval_result_unmirror(struct hc_eval_result *res, int hand);

#ifdef __cplusplus
}
#endif
#endif
