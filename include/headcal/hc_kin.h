/* Kinematics (C++ with Eigen behind this C API; nothing here throws or allocates).
 * Frames: base frame x0 y0 z0 of the robot; the end link's rotation axis is the last joint's
 * axis; the "flange" is the point of that axis at the end of the chain (for a SCARA, the
 * end-link axis in the plane); the head is the flange plus the tool offset in the end-link
 * frame. Joint values: rad (revolute) or m (prismatic), in chain order. */
#ifndef HC_KIN_H
#define HC_KIN_H

#include <headcal/hc_robot.h>

#ifdef __cplusplus
extern "C" {
#endif

/* --- SCARA (q1 prismatic z, q2 shoulder, q3 elbow, q4 end link) --- */

/* End-link axis position in the plane: xy = l2 [cos q2, sin q2] + l3 [cos(q2+q3), sin(q2+q3)].
 * Real-time safe. */
void hc_scara_axis(const struct hc_robot *r, const double q[4], double xy[2]);

/* Head point in the base frame: axis + Rz(q2+q3+q4) tool, z = q1 + tool z. Real-time safe. */
void hc_scara_head(const struct hc_robot *r, const double q[4], double p[3]);

/* Inverse kinematics of the end-link axis for one elbow branch (elbow = +1: q3 >= 0,
 * -1: q3 <= 0). Writes q2 in (-pi, pi] and q3 in [0, pi] or [-pi, 0]; 0, or -EDOM when (x, y)
 * is out of reach (a relative 1e-12 of slack admits the boundary itself). Real-time safe. */
int hc_scara_ik(const struct hc_robot *r, double x, double y, int elbow, double q23[2]);

/* Position Jacobian (3 x 4, column-major: J[3*j + row]) of the point with offset p_end
 * (end-link frame) at q. p_end = {0,0,0} is the end-link axis. Real-time safe. */
void hc_scara_jacobian(const struct hc_robot *r, const double q[4], const double p_end[3],
		       double J[12]);

/* --- Standard DH chain --- */

/* Forward kinematics: T (4x4, column-major) of the last frame in the base frame. Real-time safe. */
void hc_dh_fk(const struct hc_robot *r, const double *q, double T[16]);

/* Analytic position Jacobian (3 x n, column-major) of the point p_end given in the last
 * frame, from the joint axes: z_{i-1} x (p - o_{i-1}) for revolute, z_{i-1} for prismatic.
 * Real-time safe. */
void hc_dh_jacobian(const struct hc_robot *r, const double *q, const double p_end[3], double *J);

/* Every frame's z axis and origin in the base frame, frames 0..n (z and o hold 3(n+1)
 * doubles): joint i turns about, or slides along, z_i through o_i. Real-time safe. */
void hc_dh_axes(const struct hc_robot *r, const double *q, double *z, double *o);

/* The SCARA r written as a standard DH chain: joint 1 prismatic z (d = q1), joints 2..4
 * revolute about z with a = l2, l3, 0; limits, errors, tool and names kept. Any thread. */
void hc_scara_as_dh(const struct hc_robot *scara, struct hc_robot *dh);

/* --- Either kind --- */

/* Flange (end-link axis point) position in the base frame. SCARA: (hc_scara_axis, q1);
 * DH: the last joint's axis point at the end of the chain, o_n - a_n x_n (o_n when a_n = 0).
 * Real-time safe. */
void hc_robot_flange(const struct hc_robot *r, const double *q, double p[3]);
/* Jacobian of the flange (3 x n_joints, column-major). Real-time safe. */
void hc_robot_jacobian(const struct hc_robot *r, const double *q, double *J);

/* The head's height along the end link's axis: how far from the flange, along the last
 * joint's axis, the point of that axis at the head's level lies (the tool's component along
 * it; the tool is given in the last frame, so a last twist alpha_n gives ty sin alpha_n +
 * tz cos alpha_n). SCARA: tool z. Any thread. */
double hc_robot_head_height(const struct hc_robot *r);

/* The measuring point: the end-link axis's point at the head's height, flange + h z_axis
 * (docs/method.md, "Which point the planner judges"). The half-sum of a pair of readings
 * carries the arm's error there, whatever the head's sideways offset, so this is the point
 * whose error along the axis the planner minimises. Its position and Jacobian (3 x n_joints,
 * column-major). The same as the flange's for a SCARA (every joint axis vertical) and for a
 * head level with the flange. Real-time safe. */
void hc_robot_axis_point(const struct hc_robot *r, const double *q, double p[3]);
void hc_robot_axis_point_jacobian(const struct hc_robot *r, const double *q, double *J);

/* Error along the unit vector a of the point whose Jacobian is J (3 x n), for the joints'
 * error values of r, under metric m (see enum hc_metric). Real-time safe. */
double hc_axis_error(const struct hc_robot *r, const double *J, const double a[3],
		     enum hc_metric m);

/* SCARA closed forms (docs/method.md, care points 1-3), for positive axis distance x:
 * on-axis error l2 l3 |sin q3| / x * e3 (0 outside the annulus). Real-time safe. */
double hc_scara_axis_error_at(const struct hc_robot *r, double x, double e3);

#ifdef __cplusplus
}
#endif
#endif
