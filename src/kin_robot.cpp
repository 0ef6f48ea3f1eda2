// Flange position and Jacobian for either kinematics kind.
#include <headcal/hc_kin.h>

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
	const double p_end[3] = {-r->joint[r->n_joints - 1].a, 0.0, 0.0};
	hc_dh_jacobian(r, q, p_end, J);
}
