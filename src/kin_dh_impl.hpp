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

// cos and sin of a link twist, exact for the usual multiples of 90 degrees (the config's
// 90 deg becomes pi/2 to the last bit, whose cosine is 6e-17, not 0), and without a call to
// the library for them.
inline void twist_cs(double alpha, double *c, double *s)
{
	if (alpha == 0.0) {
		*c = 1.0, *s = 0.0;
	} else if (alpha == M_PI / 2) {
		*c = 0.0, *s = 1.0;
	} else if (alpha == -M_PI / 2) {
		*c = 0.0, *s = -1.0;
	} else if (alpha == M_PI || alpha == -M_PI) {
		*c = -1.0, *s = 0.0;
	} else {
		*c = std::cos(alpha);
		*s = std::sin(alpha);
	}
}

// One link: R[i+1] = R[i] A with A = Rz(th) Rx(alpha), column by column: with u = ct R0 + st R1
// and v = ct R1 - st R0 (R's columns), A's columns give (u, ca v + sa R2, ca R2 - sa v); the
// origin moves by a u + d R2.
template <typename S>
void dh_link(DhFrames<S> &f, int i, const S &ct, const S &st, double ca, double sa, double a,
	     const S &d)
{
	const Mat3<S> &R = f.R[i];
	const Vec3<S> u = R.col(0) * ct + R.col(1) * st;
	const Vec3<S> v = R.col(1) * ct - R.col(0) * st;
	f.o[i + 1] = f.o[i] + u * S(a) + R.col(2) * d;
	f.R[i + 1].col(0) = u;
	f.R[i + 1].col(1) = v * S(ca) + R.col(2) * S(sa);
	f.R[i + 1].col(2) = R.col(2) * S(ca) - v * S(sa);
}

// Frames 0..links (links <= n; dh_frames: all of them).
template <typename S>
void dh_frames_upto(const struct hc_robot *r, const S *q, DhFrames<S> &f, int links)
{
	using std::cos;
	using std::sin;
	f.n = r->n_joints;
	f.R[0].setIdentity();
	f.o[0].setZero();
	for (int i = 0; i < links; i++) {
		const struct hc_joint &jt = r->joint[i];
		const bool rev = jt.type == HC_JOINT_REVOLUTE;
		const S th = rev ? S(jt.theta + q[i]) : S(jt.theta);
		const S d = rev ? S(jt.d) : S(jt.d + q[i]);
		double ca, sa;
		twist_cs(jt.alpha, &ca, &sa);
		dh_link(f, i, S(cos(th)), S(sin(th)), ca, sa, jt.a, d);
	}
}

template <typename S> void dh_frames(const struct hc_robot *r, const S *q, DhFrames<S> &f)
{
	dh_frames_upto(r, q, f, r->n_joints);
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
		twist_cs(j.alpha, &m.ca[i], &m.sa[i]);
		m.a[i] = j.a;
		m.d[i] = j.d;
		m.theta[i] = j.theta;
		m.prismatic[i] = j.type == HC_JOINT_PRISMATIC;
	}
}

// Frames from the cosine ct[i] and sine st[i] of each joint's angle theta_i (+ q_i when
// revolute) and, for a prismatic joint, its extension dq[i] (dq may be null without one): no
// trigonometry at all.
inline void dh_frames_cs(const DhModel &m, const double *ct, const double *st, const double *dq,
			 DhFrames<double> &f)
{
	f.n = m.n;
	f.R[0].setIdentity();
	f.o[0].setZero();
	for (int i = 0; i < m.n; i++)
		dh_link(f, i, ct[i], st[i], m.ca[i], m.sa[i], m.a[i],
			m.d[i] + (m.prismatic[i] ? dq[i] : 0.0));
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
