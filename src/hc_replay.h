/* Re-solving a stored calibration from its recorded readings (docs/method.md, "From readings
 * to the answer"; headcal replay): the evaluation input rebuilt from a result document and a
 * config (the sensors' decoding, the kinematics and the joint errors of that config) by the
 * daemon's own builder (hc_eval_input.h), solved by the daemon's own hc_eval_run, and every
 * stored quantity compared with the new one. Init and event-loop thread only (it allocates
 * JSON). */
#ifndef HC_REPLAY_H
#define HC_REPLAY_H

#include <json-c/json.h>

#include <headcal/hc_config.h>
#include <headcal/hc_eval.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_REPLAY_MAX_QUANTITIES 40

struct hc_replay {
	struct hc_eval_input in;
	struct hc_eval_result res;
	int n_pairs[2];
	double scale_ratio[2]; /* new sensor scale / recorded one per axis (1: unchanged) */
	int redecoded[2];      /* the readings were decoded again with the config's sensor */
	int have_sensor[2];    /* the config's sensor of the axis: */
	double sensor[2][3];   /* its scale, offset (m) and direction: the replay's decoding */
	char note[512];	       /* what the replay could not take from the record, or "" */
};

/* One quantity of the result, stored and replayed (NAN: null or absent). */
struct hc_replay_quantity {
	char name[64]; /* its JSON path: offset.tx_m, axes.x.sensor_zero_m, ... */
	double old_v, new_v;
};

/* Rebuild the input from result (a stored result, or one hc_replay_from_lcm made) with cfg and
 * solve it. 0, or a negative errno with err saying what is missing or why the solve failed. */
int hc_replay_run(struct json_object *result, const struct hc_config *cfg, struct hc_replay *rp,
		  struct hc_error *err);

/* Every quantity the result stores, old and new; returns how many (at most max). */
int hc_replay_compare(struct json_object *result, const struct hc_replay *rp,
		      struct hc_replay_quantity *out, int max);

/* A new result document: a copy of result with the replayed values and readings, "replay_of"
 * (the old id), "replay_config" and "utime" set and "id" removed (hc_store_save gives one). */
struct json_object *hc_replay_document(struct json_object *result, const struct hc_replay *rp,
				       const char *replay_of, const char *config_path,
				       int64_t utime);

/* A result document from the fields of one headcal result_t message (decoded from an
 * lcm-logger log): what the message carries of the record (readings, end-link angles, the
 * first reading's joints, raw counts), the axis coordinates from the message's joints and
 * cfg's kinematics. The caller owns it. */
struct _headcal_result_t;
struct json_object *hc_replay_from_lcm(const struct _headcal_result_t *msg,
				       const struct hc_config *cfg);

#ifdef __cplusplus
}
#endif
#endif
