/* The robot model (a const description, filled once from the config) and the planner's
 * settings. Units inside: metres and radians. */
#ifndef HC_ROBOT_H
#define HC_ROBOT_H

#include <stdio.h>

#include <headcal/hc_error.h>
#include <headcal/hc_ini.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_MAX_JOINTS 8
#define HC_NAME_MAX   64

enum hc_kinematics { HC_KIN_SCARA = 0, HC_KIN_DH = 1 };
enum hc_joint_type { HC_JOINT_REVOLUTE = 0, HC_JOINT_PRISMATIC = 1 };
/* Error along a base axis a for joint errors e_j (docs/method.md, "Metrics"):
 * patent: |sum_j a.J_j e_j|, the patent's formulas (5)/(6) with the given joint errors;
 * worst:  sum_j |a.J_j| e_j, the bound for independent errors;
 * rms:    sqrt(sum_j (a.J_j e_j)^2), e_j read as one sigma. */
enum hc_metric { HC_METRIC_PATENT = 0, HC_METRIC_WORST = 1, HC_METRIC_RMS = 2 };
enum hc_axis { HC_AXIS_X = 0, HC_AXIS_Y = 1 };

struct hc_joint {
	char name[16]; /* "q1".."q4" (scara) or "1".."n" (dh) */
	enum hc_joint_type type;
	double min, max;	   /* rad or m; -INFINITY/INFINITY when not given */
	double error;		   /* rad or m: bound (patent, worst) or 1 sigma (rms) */
	double a, alpha, d, theta; /* standard DH (dh only): m, rad, m, rad offset */
	int line;		   /* config line of the joint's section, 0 if absent */
};

struct hc_robot {
	char name[HC_NAME_MAX];
	enum hc_kinematics kind;
	double l2, l3; /* scara link lengths, m */
	int n_joints;  /* scara: 4 (q1 prismatic z, q2, q3, q4); dh: the chain */
	struct hc_joint joint[HC_MAX_JOINTS];
	double tool[3]; /* nominal head offset in the end-link frame, m */
};

struct hc_planner_cfg {
	enum hc_metric metric;
	double singularity_margin; /* rad: keep |sin(elbow)| >= sin(margin) */
	double reach_margin;	   /* m: distance kept from full reach and from the inner hole */
	double height;		   /* m: measuring plane (dh), q1 target (scara) */
	int starts;		   /* NLopt multistart count */
	int seed;		   /* NLopt multistart seed */
};

/* SCARA joint indices in struct hc_robot.joint[]. */
enum { HC_Q1 = 0, HC_Q2 = 1, HC_Q3 = 2, HC_Q4 = 3 };

/* Read [robot], [joint ...], [tool] and [planner] from a parsed config, claiming those
 * sections. 0 or -EINVAL with err naming file:line. Init only. */
int hc_robot_parse(struct hc_ini *ini, struct hc_robot *robot, struct hc_planner_cfg *plan,
		   struct hc_error *err);

/* Print the effective robot and planner configuration (user units). */
void hc_robot_print(FILE *out, const struct hc_robot *robot, const struct hc_planner_cfg *plan);

/* Is value q admissible for joint j? Revolute: q + k*2pi inside [min, max] for some k, with
 * tolerance tol (rad); prismatic: plain interval. Any thread, real-time safe. */
int hc_joint_admissible(const struct hc_joint *j, double q, double tol);

/* The representative of q (mod 2pi for revolute joints) that lies in [min, max], or q itself
 * when none does. Real-time safe. */
double hc_joint_wrap(const struct hc_joint *j, double q);
/* The same for any period: q + k * period in [min, max] (the lowest), or q when none is; in
 * [-period/2, period/2] without limits, at or above min (below max) with one. Real-time safe. */
double hc_wrap_period(double q, double period, double min, double max);

const char *hc_metric_name(enum hc_metric m);
const char *hc_axis_name(enum hc_axis a);

#ifdef __cplusplus
}
#endif
#endif
