// Standard DH kinematics, templated on the scalar so that the planner can differentiate the
// very code the real-time path runs (Eigen's forward-mode AutoDiffScalar): one formula, exact
// derivatives, no finite differences. Private to the core library.
#ifndef HC_KIN_DH_IMPL_HPP
#define HC_KIN_DH_IMPL_HPP

#include <headcal/hc_robot.h>

#include <Eigen/Dense>
#include <cmath>

namespace hc
{

template <typename S> using Vec3 = Eigen::Matrix<S, 3, 1>;
template <typename S> using Mat3 = Eigen::Matrix<S, 3, 3>;

// Frames 0..n of the chain in the base frame: frame i's rotation R[i] and origin o[i].
// Joint i (0-based) turns about, or slides along, z of frame i (R[i].col(2)) through o[i].
template <typename S> struct DhFrames {
	int n;
	Mat3<S> R[HC_MAX_JOINTS + 1];
	Vec3<S> o[HC_MAX_JOINTS + 1];
};

template <typename S> void dh_frames(const struct hc_robot *r, const S *q, DhFrames<S> &f)
{
	using std::cos;
	using std::sin;
	f.n = r->n_joints;
	f.R[0].setIdentity();
	f.o[0].setZero();
	for (int i = 0; i < r->n_joints; i++) {
		const struct hc_joint &jt = r->joint[i];
		const bool rev = jt.type == HC_JOINT_REVOLUTE;
		const S th = rev ? S(jt.theta + q[i]) : S(jt.theta);
		const S d = rev ? S(jt.d) : S(jt.d + q[i]);
		const S ct = cos(th), st = sin(th);
		const double ca = std::cos(jt.alpha), sa = std::sin(jt.alpha);
		Mat3<S> A;
		A << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, S(0.0), S(sa), S(ca);
		const Vec3<S> t(jt.a * ct, jt.a * st, d);
		f.o[i + 1] = f.o[i] + f.R[i] * t;
		f.R[i + 1] = f.R[i] * A;
	}
}

// The constant part of a chain, computed once (the model of a model/data split): every
// alpha's cosine and sine, so that frames from given joint cosines and sines need no
// trigonometry at all.
struct DhModel {
	int n;
	double ca[HC_MAX_JOINTS], sa[HC_MAX_JOINTS], a[HC_MAX_JOINTS], d[HC_MAX_JOINTS];
	double theta[HC_MAX_JOINTS];
	bool prismatic[HC_MAX_JOINTS];
};

inline void dh_model(const struct hc_robot *r, DhModel &m)
{
	m.n = r->n_joints;
	for (int i = 0; i < m.n; i++) {
		const struct hc_joint &j = r->joint[i];
		m.ca[i] = std::cos(j.alpha);
		m.sa[i] = std::sin(j.alpha);
		m.a[i] = j.a;
		m.d[i] = j.d;
		m.theta[i] = j.theta;
		m.prismatic[i] = j.type == HC_JOINT_PRISMATIC;
	}
}

// Frames from the cosine ct[i] and sine st[i] of each joint's angle theta_i (+ q_i when
// revolute) and, for a prismatic joint, its extension dq[i] (dq may be null without one).
// R[i+1] = R[i] A_i column by column: with u = ct R0 + st R1 and v = ct R1 - st R0 (R's
// columns), A's columns give (u, ca v + sa R2, ca R2 - sa v).
inline void dh_frames_cs(const DhModel &m, const double *ct, const double *st, const double *dq,
			 DhFrames<double> &f)
{
	f.n = m.n;
	f.R[0].setIdentity();
	f.o[0].setZero();
	for (int i = 0; i < m.n; i++) {
		const Mat3<double> &R = f.R[i];
		const Vec3<double> u = ct[i] * R.col(0) + st[i] * R.col(1);
		const Vec3<double> v = ct[i] * R.col(1) - st[i] * R.col(0);
		const double d = m.d[i] + (m.prismatic[i] ? dq[i] : 0.0);
		f.o[i + 1] = f.o[i] + m.a[i] * u + d * R.col(2);
		f.R[i + 1].col(0) = u;
		f.R[i + 1].col(1) = m.ca[i] * v + m.sa[i] * R.col(2);
		f.R[i + 1].col(2) = m.ca[i] * R.col(2) - m.sa[i] * v;
	}
}

// Position Jacobian column of joint i at the base-frame point p.
template <typename S>
Vec3<S> dh_column(const struct hc_robot *r, const DhFrames<S> &f, int i, const Vec3<S> &p)
{
	const Vec3<S> z = f.R[i].col(2);
	if (r->joint[i].type == HC_JOINT_PRISMATIC)
		return z;
	return z.cross(p - f.o[i]);
}

// The flange: the point of the last joint's axis at the end of the chain, o_n - a_n x_n
// (o_n itself in the usual case a_n = 0).
template <typename S> Vec3<S> dh_flange(const struct hc_robot *r, const DhFrames<S> &f)
{
	const int n = f.n;
	return f.o[n] - Vec3<S>(f.R[n].col(0)) * S(r->joint[n - 1].a);
}

} // namespace hc

#endif
