// SCARA kinematics (q1 prismatic z, q2 shoulder, q3 elbow, q4 end link), fixed-size Eigen.
// Nothing here allocates or throws: the functions are safe on the real-time path.
#include <headcal/hc_kin.h>

#include <Eigen/Dense>
#include <cerrno>
#include <cmath>

namespace
{

using Vec2 = Eigen::Vector2d;

inline Vec2 unit(double a)
{
	return Vec2(std::cos(a), std::sin(a));
}

inline Vec2 elbow_point(const struct hc_robot *r, const double q[4])
{
	return r->l2 * unit(q[HC_Q2]);
}

inline Vec2 axis_point(const struct hc_robot *r, const double q[4])
{
	return elbow_point(r, q) + r->l3 * unit(q[HC_Q2] + q[HC_Q3]);
}

// Planar part of the point with offset p_end (end-link frame) in the base frame.
inline Vec2 point_xy(const struct hc_robot *r, const double q[4], const double p_end[3])
{
	const Eigen::Rotation2Dd R(q[HC_Q2] + q[HC_Q3] + q[HC_Q4]);
	return axis_point(r, q) + R * Vec2(p_end[0], p_end[1]);
}

// The planar velocity of point p for a rotation about the vertical axis through c.
inline Vec2 about(const Vec2 &p, const Vec2 &c)
{
	return Vec2(-(p.y() - c.y()), p.x() - c.x());
}

} // namespace

extern "C" void hc_scara_axis(const struct hc_robot *r, const double q[4], double xy[2])
{
	const Vec2 a = axis_point(r, q);
	xy[0] = a.x();
	xy[1] = a.y();
}

extern "C" void hc_scara_head(const struct hc_robot *r, const double q[4], double p[3])
{
	const Vec2 h = point_xy(r, q, r->tool);
	p[0] = h.x();
	p[1] = h.y();
	p[2] = q[HC_Q1] + r->tool[2];
}

extern "C" int hc_scara_ik(const struct hc_robot *r, double x, double y, int elbow, double q23[2])
{
	const double l2 = r->l2, l3 = r->l3;
	const double r2 = x * x + y * y;
	// A relative slack so that poses computed from the reach boundary itself still solve.
	const double tol = 1e-12;
	double c = (r2 - l2 * l2 - l3 * l3) / (2.0 * l2 * l3);

	if (!std::isfinite(c) || c > 1.0 + tol || c < -1.0 - tol)
		return -EDOM;
	c = std::fmin(1.0, std::fmax(-1.0, c));
	const double q3 = (elbow < 0 ? -1.0 : 1.0) * std::acos(c);
	// q2 = direction of the target minus the angle the forearm adds at the shoulder.
	const double q2 = std::remainder(
	    std::atan2(y, x) - std::atan2(l3 * std::sin(q3), l2 + l3 * std::cos(q3)), 2.0 * M_PI);
	q23[0] = q2;
	q23[1] = q3;
	return 0;
}

extern "C" void hc_scara_jacobian(const struct hc_robot *r, const double q[4],
				  const double p_end[3], double J[12])
{
	Eigen::Map<Eigen::Matrix<double, 3, 4>> Jm(J);
	const Vec2 p = point_xy(r, q, p_end);
	const Vec2 j2 = about(p, Vec2::Zero());
	const Vec2 j3 = about(p, elbow_point(r, q));
	const Vec2 j4 = about(p, axis_point(r, q));

	Jm.col(HC_Q1) << 0.0, 0.0, 1.0;
	Jm.col(HC_Q2) << j2.x(), j2.y(), 0.0;
	Jm.col(HC_Q3) << j3.x(), j3.y(), 0.0;
	Jm.col(HC_Q4) << j4.x(), j4.y(), 0.0;
}
