// The axis-error metrics of docs/method.md ("Metrics"), shared by every kinematics kind.
#include <headcal/hc_kin.h>

#include <Eigen/Dense>
#include <cmath>

extern "C" double hc_axis_error(const struct hc_robot *r, const double *J, const double a[3],
				enum hc_metric m)
{
	const Eigen::Vector3d av(a[0], a[1], a[2]);
	double sum = 0.0, abs_sum = 0.0, sq_sum = 0.0;

	for (int j = 0; j < r->n_joints; j++) {
		const Eigen::Map<const Eigen::Vector3d> col(J + 3 * j);
		const double c = av.dot(col) * r->joint[j].error;
		sum += c;
		abs_sum += std::fabs(c);
		sq_sum += c * c;
	}
	switch (m) {
	case HC_METRIC_PATENT:
		return std::fabs(sum);
	case HC_METRIC_WORST:
		return abs_sum;
	case HC_METRIC_RMS:
		return std::sqrt(sq_sum);
	}
	return NAN;
}

extern "C" double hc_scara_axis_error_at(const struct hc_robot *r, double x, double e3)
{
	const double l2 = r->l2, l3 = r->l3;
	const double x2 = x * x;
	// Heron, docs/method.md (10): sqrt(2x^2(l2^2+l3^2) - x^4 - (l3^2-l2^2)^2) / (2x)
	const double d = l3 * l3 - l2 * l2;
	const double rad = 2.0 * x2 * (l2 * l2 + l3 * l3) - x2 * x2 - d * d;

	if (!(x > 0.0) || rad <= 0.0)
		return 0.0;
	return std::sqrt(rad) / (2.0 * x) * e3;
}
