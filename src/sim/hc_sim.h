/* The simulated cell (`headcal sim`): a SCARA or any DH chain whose true geometry differs from
 * the nominal one, its joint encoders as CiA 406 CANopen nodes on the configured CAN bus, its
 * displacement sensors as Modbus servers with a contact model, its controller answering move
 * requests over LCM, and its ground truth in a file. It speaks the same frames, registers and
 * messages as the real devices, through the same encoding code (hc_canopen_node.h,
 * hc_sensor_server.h, the LCM types), so the daemon under test cannot tell it from a cell.
 *
 * Model (per joint j, rad or m):
 *   q_enc(t)  where the encoder is: a velocity-limited move to the target plus a servo error
 *             the encoder sees, with a damped overshoot before it settles;
 *   q_link(t) = q_enc(t) + offset_j + e_j(t): where the link really is. offset_j is constant
 *             (the encoder's zero is off); e_j is the transmission's backlash and compliance,
 *             Gaussian, drawn afresh at every commanded move of that joint and taken up
 *             during the move. Neither is seen by the encoder.
 *   counts    the encoder reports q_enc quantised to its resolution ([encoder q] section).
 *   head      true kinematics at q_link (a SCARA: l2 + l2_error, l3 + l3_error; a chain: its
 *             nominal DH parameters, hc_dh_fk, its offsets being the joints'), plus the true
 *             head offset in the end link's own frame.
 *   sensor    reading = how far the head surface pushes the probe along the sensor axis,
 *             within the stroke, while the probe is extended and the head is on its face;
 *             Gaussian noise; otherwise "no target" (the in-range input reads 0).
 *
 * Config: [sim], [sim joint <q>] and [sim sensor <name>] in the same file as the daemon's
 * (the daemon ignores them). Config parsing is init only; the pure functions (profile,
 * contact, counts) are real-time safe and thread-safe. */
#ifndef HC_SIM_H
#define HC_SIM_H

#include <stdint.h>
#include <stdio.h>
#include <sys/types.h>

#include <headcal/hc_can_cfg.h>
#include <headcal/hc_sim_cfg.h>
#include <headcal/hc_error.h>
#include <headcal/hc_ini.h>
#include <headcal/hc_robot.h>
#include <headcal/hc_sensor.h>

#include "hc_rng.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- pure models, real-time safe ---- */

/* One joint's move: a trapezoidal velocity profile from p0 to p1 (triangular when short),
 * then a damped oscillation amp * exp(-t/tau) * sin(2 pi f t) about p1. Times in s from the
 * start of the move. */
struct hc_sim_profile {
	double p0, p1;
	double v, a;	/* the limits used */
	double t_acc;	/* end of the acceleration phase */
	double t_end;	/* the profile reaches p1 */
	double amp;	/* signed overshoot amplitude */
	double omega;	/* rad/s */
	double tau;	/* s */
	double t_inpos; /* from here on |pos - p1| stays inside the in-position window */
};

/* Plan a move. vmax, amax > 0; overshoot fraction of |p1 - p0| capped at overshoot_max. */
void hc_sim_profile_plan(struct hc_sim_profile *p, double p0, double p1, double vmax, double amax,
			 double overshoot, double overshoot_max, double ring_hz, double tau,
			 double inpos);

/* Position (and velocity, when vel is not NULL) t s after the start. */
double hc_sim_profile_pos(const struct hc_sim_profile *p, double t, double *vel);

/* The counts an encoder configured as c sends (6004h) for joint value q: the inverse of
 * hc_enc_update(), rounded to the nearest count, reduced modulo the range. */
uint32_t hc_sim_encoder_counts(const struct hc_encoder_cfg *c, double q);

/* One sensor in the cell: where it is and how its probe relates to its reading. */
struct hc_sim_contact {
	enum hc_axis axis;
	int side;	    /* +1: the sensor sits on the + side of the head, facing -a */
	double tip;	    /* m along a: the probe tip, extended and untouched */
	double lateral;	    /* m across a */
	double face_radius; /* m */
	double head_radius; /* m */
	double retract;	    /* m */
	double stroke_min, stroke, offset; /* from the sensor's config, m */
	int direction;			   /* from the sensor's config */
};

/* Place a sensor so that the head surface at coordinate mid (m along a) holds the probe at
 * mid-stroke. */
void hc_sim_contact_place(struct hc_sim_contact *c, const struct hc_sensor_cfg *s, int side,
			  double mid, double lateral, double face_radius, double head_radius,
			  double retract);

/* The sensor's reading (m, what hc_sensor_decode() gives as .m) with the head centre at
 * head[3] and the probe extended or not; NaN when nothing touches the probe. A reading past
 * the end of the stroke (the head pushes the probe home) is returned as it is: the device
 * flags it out of range. Noise is not added here. */
double hc_sim_contact_reading(const struct hc_sim_contact *c, const double head[3], int extended);

/* The sensor's zero z_a in the base frame: its reading, as a coordinate along +a
 * (hc_eval_axis_coord), is the head centre's coordinate minus z_a while in contact. */
double hc_sim_contact_zero(const struct hc_sim_contact *c);

/* A seeded generator for the per-move errors and the sensor noise: the core's xoshiro256**
 * (src/hc_rng.h), seeded per (seed, stream), Gaussians by Box-Muller. */
struct hc_sim_rng {
	struct hc_rng g;
};
void hc_sim_rng_seed(struct hc_sim_rng *g, uint64_t seed, uint64_t stream);
double hc_sim_rng_uniform(struct hc_sim_rng *g);	     /* [0, 1) */
double hc_sim_rng_gauss(struct hc_sim_rng *g, double sigma); /* N(0, sigma^2) */

/* ---- the robot (motion and true pose), shared between threads ---- */

struct hc_sim_pose {
	int n;
	double q_enc[HC_MAX_JOINTS];  /* what the encoders see, rad or m */
	double qd_enc[HC_MAX_JOINTS]; /* their speed */
	double q_link[HC_MAX_JOINTS]; /* where the links are */
	double head[3];		      /* head centre, base frame, m */
	double axis[3];		      /* end-link axis point, base frame, m */
	int moving;		      /* the current move is not yet in position */
};

struct hc_sim_robot;

/* A robot at rest at q0 (encoder values). nominal is the daemon's model; the true one follows
 * from cfg. NULL on bad input (errno EINVAL: a SCARA of 4 joints or a DH chain) or no memory.
 * Init only. */
struct hc_sim_robot *hc_sim_robot_create(const struct hc_robot *nominal,
					 const struct hc_sim_cfg *cfg, const double *q0,
					 int64_t now_ns);
void hc_sim_robot_destroy(struct hc_sim_robot *r);

/* Start a move to target (encoder values) for the joints in mask (others keep theirs) at
 * now_ns, from where the robot is then. Returns when the move will be in position (ns).
 * Any thread. */
int64_t hc_sim_robot_move(struct hc_sim_robot *r, const double *target, unsigned mask,
			  int64_t now_ns);

/* Stop where the robot is at now_ns (a short move to there). Any thread. */
void hc_sim_robot_stop(struct hc_sim_robot *r, int64_t now_ns);

/* The pose at now_ns. Any thread. */
void hc_sim_robot_pose(struct hc_sim_robot *r, int64_t now_ns, struct hc_sim_pose *out);

/* The true geometry (link lengths, head) as a robot model. Any thread. */
void hc_sim_robot_true_model(const struct hc_sim_robot *r, struct hc_robot *out);

/* Number of moves started (each draws fresh per-move errors). Any thread. */
unsigned long hc_sim_robot_moves(struct hc_sim_robot *r);

/* ---- the cell ---- */

struct hc_config;

/* Ground truth for tests and the demo. */
struct hc_sim_truth_sensor {
	char name[HC_SENSOR_NAME_MAX];
	enum hc_axis axis;
	int side;
	double station_s;    /* m: the planned station the sensor was placed at (NaN: none) */
	double zero;	     /* z_a in the true base frame, m */
	double zero_nominal; /* z_a as the nominal kinematics see it at the station, m */
	double tip;	     /* m: the probe tip along a, extended */
	double q_station[HC_MAX_JOINTS]; /* the planned station's joints */
};

struct hc_sim_truth {
	char robot[HC_NAME_MAX];
	int seed;
	double head_link[3]; /* true head offset in the end link's own frame, m */
	double head[2];	     /* the same in the end-link frame the encoders define, m */
	double head_radius;
	double l2, l3; /* true link lengths, m (a SCARA's; NaN for a chain) */
	double l2_nominal, l3_nominal;
	int n_joints;
	char joint_name[HC_MAX_JOINTS][16];
	double joint_offset[HC_MAX_JOINTS]; /* rad or m */
	double joint_sigma[HC_MAX_JOINTS];
	int n_sensors;
	struct hc_sim_truth_sensor sensor[HC_SENSOR_MAX];
};

/* Write the truth as JSON, atomically (temporary file, fsync, rename, fsync of the directory).
 * 0 or a negative errno with err. Init only. */
int hc_sim_truth_write(const char *path, const struct hc_sim_truth *t, struct hc_error *err);
/* Read a truth file back. 0 or a negative errno with err. Init only. */
int hc_sim_truth_read(const char *path, struct hc_sim_truth *t, struct hc_error *err);

struct hc_sim_opts {
	const char *lcm_url;	/* NULL: the config's, or LCM_DEFAULT_URL */
	const char *truth_path; /* NULL: [sim] truth_file (empty: none) */
	FILE *log;		/* progress lines (NULL: none) */
};

struct hc_sim;

/* Bring the cell up: place the sensors, start the Modbus servers, the encoder nodes on the
 * CAN bus and the controller on LCM, and write the truth. NULL with err. Init only. */
/* The config's [motion] key_file under the daemon's rules (hc_link_key_load_for), the
 * operators' group refused where it exists on this machine: the simulated controller's and the
 * harness's key. 0, or a negative errno with err naming the file. Init only. */
struct hc_link_key;
int hc_sim_key_load(const struct hc_config *cfg, struct hc_link_key *key, struct hc_error *err);

struct hc_sim *hc_sim_create(const struct hc_config *cfg, const struct hc_sim_opts *opts,
			     struct hc_error *err);
/* Serve until stop_fd (a signalfd, eventfd or pipe) becomes readable. 0 or a negative errno.
 * Event-loop thread. */
int hc_sim_run(struct hc_sim *s, int stop_fd);
/* Stop every thread and close everything. Accepts NULL. */
void hc_sim_destroy(struct hc_sim *s);
/* The truth of this cell. Any thread. */
const struct hc_sim_truth *hc_sim_truth(const struct hc_sim *s);
/* The robot, for tests. */
struct hc_sim_robot *hc_sim_robot(struct hc_sim *s);

#ifdef __cplusplus
}
#endif
#endif
