/* The measurement cycle's config: the [cycle] and [motion] sections (src/cycle_cfg.c), copied
 * into the cycle (hc_cycle.h) at create time. Init only. */
#ifndef HC_CYCLE_CFG_H
#define HC_CYCLE_CFG_H

#include <stdint.h>
#include <stdio.h>

#include <headcal/hc_error.h>
#include <headcal/hc_eval.h>
#include <headcal/hc_ini.h>
#include <headcal/hc_robot.h>

#ifdef __cplusplus
extern "C" {
#endif

enum hc_motion_mode { HC_MOTION_LCM = 0, HC_MOTION_MANUAL = 1 };

#define HC_CYCLE_PATH_MAX 512

/* Copied at create time; the cycle never looks config up. Times in ns. */
struct hc_cycle_cfg {
	enum hc_motion_mode motion;
	enum hc_eval_mode mode;	   /* default measuring mode */
	int repeats;		   /* default pairs per axis */
	int samples;		   /* sensor samples per reading (0 in the sample action: the
				    * sensor's own count) */
	int read_retries;	   /* further attempts when a reading is rejected */
	double max_spread;	   /* m: a reading whose samples spread more is rejected */
	double tol_rad, tol_m;	   /* settled: every joint within this of the target */
	double speed_rad, speed_m; /* settled: every joint slower than this (per s) */
	int64_t settle_ns;	   /* settled: both held this long */
	double manual_tol_rad, manual_tol_m; /* manual confirm accepted within this */
	int64_t plan_timeout_ns, move_timeout_ns, settle_timeout_ns, confirm_timeout_ns;
	int64_t probe_timeout_ns, read_timeout_ns, compute_timeout_ns;
	int has_probe[2];    /* the axis's sensor has a probe-extend coil */
	double approach_m;   /* the runner's: approach pose this far from the station, m */
	double sensor_sigma; /* the runner's: 1 sigma of an averaged reading, m */
	/* the runner's: the robot-controller link (docs/security.md) */
	char key_file[HC_CYCLE_PATH_MAX]; /* empty: none */
	int authenticate;		  /* sign requests, take only signed status */
	int mode_line, key_line;	  /* where [motion] mode and key_file are (0: absent) */
	/* from the robot */
	int n_joints;
	unsigned prismatic_mask; /* bit j: joint j is prismatic */
	unsigned encoder_mask;	 /* bit j: joint j has an encoder (checked when settling) */
	/* every move target is checked against these before the move is asked for */
	char joint_name[HC_MAX_JOINTS][16];
	double q_min[HC_MAX_JOINTS], q_max[HC_MAX_JOINTS]; /* rad or m; +-INFINITY: none */
	/* stop when the accuracy is reached (docs/daemon.md, "Stopping at an accuracy"): with
	 * target_sigma > 0 a start without its own repeats measures 2 to max_repeats pairs per
	 * axis, until the axis's half-difference and registration are known to target_sigma */
	double target_sigma; /* m, 1 sigma; 0: fixed repeats */
	int max_repeats;     /* pairs per axis at most, when target_sigma > 0 */
	/* extend the probe as soon as the encoders are within tolerance at a station, while
	 * the settle window runs, instead of after it (where the sensor and the fixture allow
	 * a probe out while the arm comes to rest) */
	int extend_while_settling;
};

/* Config: [cycle] and [motion] sections (table-driven, file:line errors), claiming them; the
 * robot-derived fields (n_joints, masks, joint names and limits) are filled from r; has_probe[] is
 * left 0 for the sensor module to set and encoder_mask all joints for the encoder module to narrow.
 * Init only. */
int hc_cycle_cfg_parse(struct hc_ini *ini, const struct hc_robot *r, struct hc_cycle_cfg *cfg,
		       struct hc_error *err);
void hc_cycle_cfg_print(FILE *out, const struct hc_cycle_cfg *cfg);

#ifdef __cplusplus
}
#endif
#endif
