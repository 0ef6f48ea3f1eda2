/* The accuracy predictor (`headcal accuracy`): a Monte Carlo of the whole rotation measurement
 * (stations from the planner, the robot's joint errors, the sensor, the daemon's own evaluation
 * of the readings) at each station kind and measuring mode, and of the classic 4-point TCP
 * method under the same joint errors. Deterministic for a given seed. Init-time work (allocates);
 * never on the real-time path. docs/accuracy.md describes the model and its results. */
#ifndef HC_ACCURACY_H
#define HC_ACCURACY_H

#include <stdint.h>
#include <stdio.h>

#include <headcal/hc_error.h>
#include <headcal/hc_ini.h>
#include <headcal/hc_plan.h>
#include <headcal/hc_robot.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_ACC_MAX_TRIALS 1000000 /* about 224 MB of samples */

/* The error model: config section [accuracy]. Units inside: metres and radians. */
struct hc_accuracy_cfg {
	double move_sigma[3];	  /* 1 sigma of the per-move error on q2, q3, q4 that the
				     encoders do not see (backlash, compliance), rad */
	int encoder_bits;	  /* encoder resolution: uniform +-0.5 LSB per reading; 0: none */
	double offset_sigma;	  /* 1 sigma of constant per-robot offsets on q2, q3, q4, rad */
	double sensor_noise;	  /* 1 sigma Gaussian noise of a sensor reading, m */
	double sensor_resolution; /* readings are rounded to this step, m; 0: no rounding */
	double angle[2];	  /* end-link angle q2+q3+q4 at the x and y stations, rad */
	double touch;		  /* 4-point method: 1 sigma per coordinate of a touch, m */
	int trials;		  /* default trial count */
	int seed;		  /* default seed */
	/* DH chains (kinematics = dh): the per-move error of every revolute joint, rad, when
	 * move_chain_set; otherwise each joint's [joint N] error (as the daemon's prediction
	 * reads it). move_sigma[] is the SCARA's. */
	double move_chain;
	int move_chain_set;
};

/* Read [accuracy] (absent: the defaults) and claim it. 0 or -EINVAL with err naming file:line.
 * Init only. */
int hc_accuracy_parse(struct hc_ini *ini, struct hc_accuracy_cfg *cfg, struct hc_error *err);

/* The defaults of [accuracy], as if the section were absent. Any thread. */
void hc_accuracy_defaults(struct hc_accuracy_cfg *cfg);

/* Print the effective [accuracy] section in config syntax. */
void hc_accuracy_print(FILE *out, const struct hc_accuracy_cfg *cfg);

enum hc_acc_station {
	HC_ACC_OPTIMUM = 0, /* the planner's constrained optimum */
	HC_ACC_WORST = 1,   /* the planner's constrained worst point */
	HC_ACC_MIDDLE = 2,  /* the middle of the admissible stretch that holds the optimum */
	HC_ACC_N_STATIONS = 3,
};

enum hc_acc_mode {
	HC_ACC_HOLD = 0,       /* only q4 turns between the readings: one arm error for both */
	HC_ACC_REAPPROACH = 1, /* the arm moves away and back: a fresh arm error per reading */
	HC_ACC_N_MODES = 2,
};

enum hc_acc_method { HC_ACC_ROTATION = 0, HC_ACC_FOUR_POINT = 1 };

/* Rows: rotation rows at index station * HC_ACC_N_MODES + mode, then the four_point row. */
#define HC_ACC_N_ROTATION_ROWS (HC_ACC_N_STATIONS * HC_ACC_N_MODES)
#define HC_ACC_FOUR_POINT_ROW  HC_ACC_N_ROTATION_ROWS
#define HC_ACC_MAX_ROWS	       (HC_ACC_N_ROTATION_ROWS + 1)

/* Statistics of one error over the trials, m. */
struct hc_acc_stat {
	int n;	     /* samples */
	double mean; /* of the absolute value */
	double p95;  /* 95th percentile of the absolute value */
	double max;  /* largest absolute value */
	double bias; /* mean of the signed value (of the norm itself for norms) */
	double sd;   /* standard deviation of the signed value (of the norm for norms) */
};

struct hc_acc_row {
	enum hc_acc_method method;
	enum hc_acc_station station;	  /* rotation rows; four_point: HC_ACC_MIDDLE */
	enum hc_acc_mode mode;		  /* rotation rows */
	struct hc_acc_stat head_offset;	  /* |t_est - t| (2-D, end-link frame) */
	struct hc_acc_stat axis_position; /* rotation: |half-sum - nominal axis|, x and y pooled */
	struct hc_acc_stat axis[2];	  /* rotation: signed half-sum error on x, on y */
	struct hc_acc_stat half_diff[2];  /* rotation: signed error of the half-difference on x, y
					     against its true value (R(theta) t)_a */
	struct hc_acc_stat t[2];	  /* signed error of tx, ty (both methods) */
	struct hc_acc_stat point;	  /* four_point: |P_est - P| */
	/* rotation: the daemon's own predicted 1-sigma uncertainty (hc_eval_predict) for this
	 * station and mode, with the model's per-move errors and sensor noise and rounding: the
	 * Monte Carlo's t[].sd, axis[].sd and half_diff[].sd should agree with it when there
	 * are no constant offsets. */
	double predicted_t[2];	       /* tx, ty, m */
	double predicted_axis[2];      /* half-sum (registration) on x, y, m */
	double predicted_half_diff[2]; /* corrected half-difference on x, y, m */
};

/* The stations the rows were simulated at (commanded joints, end-link angle set). */
struct hc_acc_stations {
	struct hc_station st[HC_ACC_N_STATIONS][2]; /* [station kind][axis x, y] */
	double four_point[2];			    /* the touched point P, base frame, m */
	/* DH chains: the 4-point poses (end-link angles 0, 90, 180, 270 deg), every joint */
	double four_point_q[4][HC_MAX_JOINTS];
	/* non-zero when no point near the x0 stations can be touched from the four end-link
	 * angles within the joint limits: the rotation rows are simulated, the 4-point row is
	 * not, and four_point_why says why */
	int four_point_impossible;
	char four_point_why[HC_ERROR_MSG_MAX];
};

struct hc_accuracy_result {
	int trials;
	uint64_t seed;
	struct hc_accuracy_cfg model; /* the error model used */
	struct hc_acc_stations stations;
	int n_rows;
	struct hc_acc_row row[HC_ACC_MAX_ROWS];
};

/* Called now and then during a run with the trials done so far; return non-zero to stop (the
 * run then fails with -ECANCELED). */
typedef int (*hc_accuracy_progress_fn)(void *user, int done, int total);

/* Find the stations on both axes with the planner (SCARA: hc_plan_scara; DH chain:
 * hc_plan_chain, the middle station found by walking the optimum's branch along the axis with
 * hc_chain_station). 0; -EDOM with err naming the axis and the planner's reason when an axis
 * is unreachable; -EINVAL on a bad model. 4-point poses that cannot be reached are not an
 * error: out->four_point_impossible is set with the reason, and the run leaves that row out. */
int hc_accuracy_stations(const struct hc_robot *r, const struct hc_planner_cfg *plan,
			 const struct hc_accuracy_cfg *model, struct hc_acc_stations *out,
			 struct hc_error *err);

/* Run trials Monte Carlo trials at the given stations with the given seed. Trial i uses
 * random streams derived from (seed, i) only, so a result depends on nothing but its inputs.
 * progress may be NULL. 0, or a negative errno with err set. */
int hc_accuracy_simulate(const struct hc_robot *r, const struct hc_accuracy_cfg *model,
			 const struct hc_acc_stations *stations, int trials, uint64_t seed,
			 hc_accuracy_progress_fn progress, void *user,
			 struct hc_accuracy_result *out, struct hc_error *err);

/* Both of the above. */
int hc_accuracy_run(const struct hc_robot *r, const struct hc_planner_cfg *plan,
		    const struct hc_accuracy_cfg *model, int trials, uint64_t seed,
		    hc_accuracy_progress_fn progress, void *user, struct hc_accuracy_result *out,
		    struct hc_error *err);

/* The 4-point TCP solve: n >= 2 flange positions c[i] (base frame, m) and end-link angles
 * theta[i] (rad) of poses whose head touches one point P; least squares for the head offset t
 * (end-link frame) and P in c_i + R(theta_i) t = P. 0, or -EDOM when the angles do not
 * determine t (all equal). Any thread. */
int hc_four_point_solve(int n, const double (*c)[2], const double *theta, double t[2], double P[2]);

const char *hc_acc_station_name(enum hc_acc_station s);
const char *hc_acc_mode_name(enum hc_acc_mode m);

/* Output: the JSON document of docs/accuracy.md (json-c), the human table, and the PLplot bar chart
 * (PNG through the pngcairo driver). 0 or a negative errno with err set. */
int hc_accuracy_write_json(FILE *out, const struct hc_robot *r,
			   const struct hc_accuracy_result *res, struct hc_error *err);
void hc_accuracy_write_table(FILE *out, const struct hc_robot *r,
			     const struct hc_accuracy_result *res);
int hc_accuracy_plot(const char *path, const struct hc_robot *r,
		     const struct hc_accuracy_result *res, struct hc_error *err);

#ifdef __cplusplus
}
#endif
#endif
