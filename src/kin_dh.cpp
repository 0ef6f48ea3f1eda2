// Standard DH chain: forward kinematics and the analytic position Jacobian. Fixed-size Eigen
// only (HC_MAX_JOINTS frames on the stack): no heap allocation, real-time safe.
#include "kin_dh_impl.hpp"

#include <headcal/hc_kin.h>

extern "C" void hc_dh_fk(const struct hc_robot *r, const double *q, double T[16])
{
	hc::DhFrames<double> f;
	Eigen::Map<Eigen::Matrix4d> M(T);

	hc::dh_frames(r, q, f);
	M.setIdentity();
	M.topLeftCorner<3, 3>() = f.R[f.n];
	M.topRightCorner<3, 1>() = f.o[f.n];
}

extern "C" void hc_dh_jacobian(const struct hc_robot *r, const double *q, const double p_end[3],
			       double *J)
{
	hc::DhFrames<double> f;

	hc::dh_frames(r, q, f);
	const Eigen::Vector3d p =
	    f.o[f.n] + f.R[f.n] * Eigen::Vector3d(p_end[0], p_end[1], p_end[2]);
	for (int i = 0; i < f.n; i++)
		Eigen::Map<Eigen::Vector3d>(J + 3 * i) = hc::dh_column(r, f, i, p);
}

extern "C" void hc_dh_axes(const struct hc_robot *r, const double *q, double *z, double *o)
{
	hc::DhFrames<double> f;

	hc::dh_frames(r, q, f);
	for (int i = 0; i <= f.n; i++) {
		Eigen::Map<Eigen::Vector3d>(z + 3 * i) = f.R[i].col(2);
		Eigen::Map<Eigen::Vector3d>(o + 3 * i) = f.o[i];
	}
}

extern "C" void hc_scara_as_dh(const struct hc_robot *scara, struct hc_robot *dh)
{
	*dh = *scara;
	dh->kind = HC_KIN_DH;
	dh->n_joints = 4;
	for (int i = 0; i < 4; i++) {
		struct hc_joint *j = &dh->joint[i];
		j->type = i == HC_Q1 ? HC_JOINT_PRISMATIC : HC_JOINT_REVOLUTE;
		j->a = i == HC_Q2 ? scara->l2 : i == HC_Q3 ? scara->l3 : 0.0;
		j->alpha = 0.0;
		j->d = 0.0;
		j->theta = 0.0;
	}
}
