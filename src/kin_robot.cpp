// Flange position and Jacobian for either kinematics kind, and the measuring point's.
#include "kin_dh_impl.hpp"

#include <headcal/hc_kin.h>

namespace
{

// Frames 0..n-1 and the point of the last joint's axis `along` past the flange, o_{n-1} +
// (d_n + along) z_{n-1}: the flange needs no frame n (nor its joint's cosine and sine).
Eigen::Vector3d last_axis_point(const struct hc_robot *r, const double *q, double along,
				hc::DhFrames<double> &f)
{
	const int n = r->n_joints;
	const struct hc_joint &last = r->joint[n - 1];
	hc::dh_frames_upto(r, q, f, n - 1);
	const double d = last.d + (last.type == HC_JOINT_PRISMATIC ? q[n - 1] : 0.0);
	return f.o[n - 1] + (d + along) * f.R[n - 1].col(2);
}

// The position Jacobian of the base-frame point p (3 x n, column-major).
void columns(const struct hc_robot *r, const hc::DhFrames<double> &f, const Eigen::Vector3d &p,
	     double *J)
{
	for (int i = 0; i < r->n_joints; i++)
		Eigen::Map<Eigen::Vector3d>(J + 3 * i) = hc::dh_column(r, f, i, p);
}

} // namespace

extern "C" void hc_robot_flange(const struct hc_robot *r, const double *q, double p[3])
{
	if (r->kind == HC_KIN_SCARA) {
		hc_scara_axis(r, q, p);
		p[2] = q[HC_Q1];
		return;
	}
	double T[16];
	const double a = r->joint[r->n_joints - 1].a;
	hc_dh_fk(r, q, T);
	for (int k = 0; k < 3; k++)
		p[k] = T[12 + k] - a * T[k];
}

extern "C" void hc_robot_jacobian(const struct hc_robot *r, const double *q, double *J)
{
	if (r->kind == HC_KIN_SCARA) {
		static const double axis[3] = {0.0, 0.0, 0.0};
		hc_scara_jacobian(r, q, axis, J);
		return;
	}
	hc::DhFrames<double> f;
	columns(r, f, last_axis_point(r, q, 0.0, f), J);
}

extern "C" double hc_robot_head_height(const struct hc_robot *r)
{
	if (r->kind == HC_KIN_SCARA)
		return r->tool[2];
	// the last joint turns about z_{n-1}; in frame n that axis is (0, sin alpha_n, cos alpha_n)
	double ca, sa;
	hc::twist_cs(r->joint[r->n_joints - 1].alpha, &ca, &sa);
	return r->tool[1] * sa + r->tool[2] * ca;
}

extern "C" void hc_robot_axis_point(const struct hc_robot *r, const double *q, double p[3])
{
	if (r->kind == HC_KIN_SCARA) {
		hc_scara_axis(r, q, p);
		p[2] = q[HC_Q1] + r->tool[2];
		return;
	}
	hc::DhFrames<double> f;
	Eigen::Map<Eigen::Vector3d>{p} = last_axis_point(r, q, hc_robot_head_height(r), f);
}

extern "C" void hc_robot_axis_point_jacobian(const struct hc_robot *r, const double *q, double *J)
{
	if (r->kind == HC_KIN_SCARA) {
		const double axis[3] = {0.0, 0.0, r->tool[2]};
		hc_scara_jacobian(r, q, axis, J);
		return;
	}
	hc::DhFrames<double> f;
	columns(r, f, last_axis_point(r, q, hc_robot_head_height(r), f), J);
}
