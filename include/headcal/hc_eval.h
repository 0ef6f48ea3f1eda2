/* Measurement evaluation (docs/method.md, "From readings to the answer"): from the sensor readings
 * taken before and after each 180 degree turn of the end link, the head offset t = (tx, ty) in
 * the end-link frame, the registration of each sensor in the robot's nominal base frame, the
 * scatter over repeats and the predicted uncertainty. Shared by the daemon and the accuracy
 * predictor. Pure functions over plain structs: no allocation, no I/O; any thread.
 *
 * Model of one reading i on base axis a (x0 or y0):
 *     u_i = A_i + (R(theta_i) t)_a - z_a
 * u_i: the sensor reading as a coordinate along +a (hc_eval_axis_coord), m;
 * A_i: the end-link axis coordinate along a from the encoders and the nominal kinematics, m;
 * theta_i: the end-link angle from the encoders (SCARA: q2 + q3 + q4), rad;
 * z_a: where the sensor's zero lies on the axis in the nominal base frame (the registration).
 * A ball probe's radius and the contact side are constant along a: they go into z_a.
 *
 * The patent's half-difference (u0 - u1)/2 = (R(theta) t)_a and half-sum (u0 + u1)/2 = A - z_a
 * hold when the turn is exactly pi and the arm does not move. The encoders tell how far that
 * was from true, so each pair is also corrected exactly: with eps = theta1 - theta0 - pi,
 *     D = ((u0 - u1) - (A0 - A1)) / (2 cos(eps/2)) = (R(theta0 + eps/2) t)_a
 * and z_a is taken from both readings with the solved t. Both are reported. */
#ifndef HC_EVAL_H
#define HC_EVAL_H

#include <headcal/hc_error.h>
#include <headcal/hc_robot.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_EVAL_MAX_PAIRS		 100
#define HC_EVAL_DEFAULT_MIN_CONDITIONING 0.1	      /* |cos(theta_x - theta_y)| below: refused */
#define HC_EVAL_DEFAULT_MAX_TURN_ERROR	 0.0872664626 /* 5 deg: a turn further from pi: refused */

/* docs/method.md, care point 7, for results and docs. */
#define HC_EVAL_FRAME_NOTE                                                                         \
	"axes x0, y0 are the robot's nominal kinematic axes (joint zeros as configured, "          \
	"angles from the encoders); the sensors' registration is given in that frame; "            \
	"constant joint offsets rotate the estimated head offset by about their sum"

enum hc_eval_mode {
	HC_EVAL_HOLD = 0,	/* only the end link turns between the readings */
	HC_EVAL_REAPPROACH = 1, /* the arm moves away and back before every reading */
};

/* One pair of readings: before (index 0) and after (index 1) the turn. */
struct hc_eval_pair {
	double u[2];	 /* reading as a coordinate along +a, m */
	double theta[2]; /* end-link angle from the encoders, rad */
	double axis[2];	 /* nominal end-link axis coordinate along a from the encoders, m */
};

/* What the uncertainty prediction needs to know about one axis's station: how each joint's
 * error moves a reading along a. Fill it with hc_eval_station_fill. */
struct hc_eval_station {
	int n_joints;		  /* 0: no prediction */
	double ja[HC_MAX_JOINTS]; /* a . J_axis column j: the end-link axis point, m per unit */
	double jt[HC_MAX_JOINTS]; /* a . (J_head - J_axis) column j at the first reading */
	double sigma_q[HC_MAX_JOINTS]; /* joint error, read as 1 sigma, rad or m */
	int turn_joint;		       /* the joint that turns (the end link): moves in hold mode */
	double sigma_u;		       /* noise of one averaged sensor reading, 1 sigma, m */
	/* The encoders' own reading error (quantisation), fresh at every reading: how joint j's
	 * encoder error moves what the evaluation computes from the encoders (the end-link axis
	 * coordinate, and the head offset turned by the end-link angle), and its 1 sigma. All
	 * zero (none) unless hc_eval_station_encoders fills them. */
	double ea[HC_MAX_JOINTS];	 /* a . J_axis column j */
	double et[HC_MAX_JOINTS];	 /* d theta / d q_j times d (R(theta) t)_a / d theta */
	double sigma_enc[HC_MAX_JOINTS]; /* rad or m */
	/* joints that keep one error for the whole station in reapproach mode too: their
	 * approach value is the station's, so backing off and coming back does not move them
	 * (bit j: joint j; 0: every joint moves) */
	unsigned held_mask;
};

struct hc_eval_axis_input {
	int n_pairs; /* 0: this axis was not measured */
	struct hc_eval_pair pair[HC_EVAL_MAX_PAIRS];
	struct hc_eval_station station;
};

struct hc_eval_input {
	enum hc_eval_mode mode;
	struct hc_eval_axis_input axis[2]; /* [HC_AXIS_X], [HC_AXIS_Y] */
	double tool_prior[2];	 /* t used for the registration when only one axis was measured */
	double min_conditioning; /* 0: HC_EVAL_DEFAULT_MIN_CONDITIONING */
	double max_turn_error;	 /* rad; 0: HC_EVAL_DEFAULT_MAX_TURN_ERROR */
};

/* Statistics of a quantity over the repeats. std is the sample standard deviation (n - 1;
 * NAN when n < 2); residuals are |value - mean|. */
struct hc_eval_stats {
	int n;
	double mean, std, max_resid, mean_resid;
};

/* Predicted standard uncertainty (1 sigma) of the results, from the stations' Jacobians, the
 * joint errors and the sensor noise; NAN where it cannot be predicted. */
struct hc_eval_prediction {
	double offset[2];    /* the mean corrected half-difference of each axis, m */
	double zero[2];	     /* the registration z_a of each axis, m */
	double t[2];	     /* tx, ty, m */
	double t_cov[3];     /* var tx, cov(tx, ty), var ty, m^2 */
	double conditioning; /* |cos(theta_x - theta_y)| */
};

struct hc_eval_axis_result {
	int measured;
	double theta;			/* circular mean of the pairs' angles theta0 + eps/2, rad */
	double axis_nominal;		/* mean nominal end-link axis coordinate, m */
	double turn_error_max;		/* largest |eps| of the pairs, rad */
	struct hc_eval_stats half_diff; /* the patent's (u0 - u1)/2, m */
	struct hc_eval_stats half_sum;	/* the patent's (u0 + u1)/2, m: axis relative to zero */
	struct hc_eval_stats offset;	/* corrected half-differences D, m */
	struct hc_eval_stats sensor_zero;     /* registration z_a per pair, m */
	double fit_resid_max, fit_resid_mean; /* |D_k - (R(theta_k) t)_a| over the pairs, m */
};

struct hc_eval_result {
	enum hc_eval_mode mode;
	int t_solved; /* both axes measured: t is the solution; else t = tool_prior */
	double t[2];  /* head offset in the end-link frame, m */
	struct hc_eval_stats tx, ty; /* per-repeat solutions (pair k of x with pair k of y) */
	double conditioning;	     /* |cos(theta_x - theta_y)| (NAN when not solved) */
	struct hc_eval_axis_result axis[2];
	struct hc_eval_prediction predicted;
};

/* A sensor reading (m, as the sensor reports it) as a coordinate along +a: direction is +1
 * when the reading grows as the head moves towards +a, -1 otherwise; scale a calibration
 * factor (1 when none). Any thread. */
double hc_eval_axis_coord(double reading, int direction, double scale);

/* The patent's half-difference and half-sum of one pair (no correction). Any thread. */
void hc_eval_pair_halves(const struct hc_eval_pair *p, double *half_diff, double *half_sum);

/* Mean, sample std and residuals of v[0..n-1]. Any thread. */
void hc_eval_stats(const double *v, int n, struct hc_eval_stats *out);

/* Solve tx cos(theta_x) - ty sin(theta_x) = dx, tx sin(theta_y) + ty cos(theta_y) = dy.
 * 0, or -EDOM when |cos(theta_x - theta_y)| < min_conditioning. Any thread. */
int hc_eval_solve_offset(double dx, double theta_x, double dy, double theta_y,
			 double min_conditioning, double t[2]);

/* Evaluate every pair of both axes: head offset, registration, repeats statistics, residuals
 * and the predicted uncertainty. 0; -EINVAL on bad input (no pairs, non-finite values, a turn
 * far from pi); -EDOM when the two axes' angles make the offset unsolvable. err says which
 * pair or why. Any thread. */
int hc_eval_run(const struct hc_eval_input *in, struct hc_eval_result *out, struct hc_error *err);

/* Fill a station's sensitivities from the Jacobians (3 x n, column-major, as hc_kin.h gives
 * them) of the end-link axis point (J_axis) and of the head (J_head) at the first reading's
 * pose, the unit axis a, the robot's joint errors and the sensor noise. Any thread. */
void hc_eval_station_fill(struct hc_eval_station *st, const struct hc_robot *r,
			  const double *J_axis, const double *J_head, const double a[3],
			  double sigma_u);

/* The same from the head's Jacobians at both readings' poses (J_head0 before the turn,
 * J_head1 after it; 3 x n, column-major): a reading's sensitivity to joint j is split into the
 * part both readings share, a . (J_head0 + J_head1)_j / 2, and the part the turn reverses,
 * a . (J_head0 - J_head1)_j / 2. Exact for any chain: hc_eval_station_fill assumes the turn
 * reverses the whole head offset from the end-link axis, which holds for a SCARA but not for
 * a chain whose joints tilt the end-link axis while the head sits off the flange along it
 * (a tool z offset: that part of the offset does not turn). Any thread. */
void hc_eval_station_fill_turn(struct hc_eval_station *st, const struct hc_robot *r,
			       const double *J_head0, const double *J_head1, const double a[3],
			       double sigma_u);

/* Add the encoders' reading error to a filled station: J_axis (3 x n) of the end-link axis
 * point, dtheta[j] = d theta / d q_j of the end-link angle, offset[2] the head's offset from
 * the end-link axis in the base plane at the first reading, a the unit axis, sigma_enc[j]
 * each encoder's 1 sigma (a uniform quantisation step q: q / sqrt(12)). Any thread. */
void hc_eval_station_encoders(struct hc_eval_station *st, const double *J_axis,
			      const double *dtheta, const double offset[2], const double a[3],
			      const double *sigma_enc);

/* Predicted uncertainty of the results for n_pairs[] pairs per axis at end-link angles
 * theta[] (an axis with n_pairs 0 or no station gives NAN). Any thread. */
void hc_eval_predict(enum hc_eval_mode mode, const struct hc_eval_station st[2],
		     const int n_pairs[2], const double theta[2], struct hc_eval_prediction *out);

const char *hc_eval_mode_name(enum hc_eval_mode m);

#ifdef __cplusplus
}
#endif
#endif
