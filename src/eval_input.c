/* The solve's input from a cycle's record: the builder headcald and headcal replay share
 * (src/hc_eval_input.h). */
#include "hc_eval_input.h"
#include <headcal/hc_kin.h>

#include <errno.h>
#include <math.h>
#include <string.h>

double hc_eval_end_angle(const struct hc_robot *r, const double *q)
{
	double T[16];

	if (r->kind == HC_KIN_SCARA)
		return q[HC_Q2] + q[HC_Q3] + q[HC_Q4];
	hc_dh_fk(r, q, T);
	return atan2(T[1], T[0]);
}

int hc_eval_end_handedness(const struct hc_robot *r, const double *q)
{
	double T[16];

	if (r->kind == HC_KIN_SCARA)
		return 1;
	hc_dh_fk(r, q, T);
	return T[10] < 0 ? -1 : 1;
}

unsigned hc_eval_held_mask(const struct hc_robot *r, const double *q_station,
			   const double *q_approach)
{
	unsigned mask = 0;
	int j;

	if (r->kind == HC_KIN_SCARA || !q_station || !q_approach)
		return 0;
	/* the simulated cell redraws a joint's error only when its target changes */
	for (j = 0; j < r->n_joints - 1 && j < HC_MAX_JOINTS; j++)
		if (fabs(q_approach[j] - q_station[j]) <= 1e-12)
			mask |= 1u << j;
	return mask;
}

static void head_jacobian(const struct hc_robot *r, const double *q, double *J)
{
	if (r->kind == HC_KIN_SCARA)
		hc_scara_jacobian(r, q, r->tool, J);
	else
		hc_dh_jacobian(r, q, r->tool, J);
}

int hc_eval_input_begin(struct hc_eval_input *in, const struct hc_robot *r, enum hc_eval_mode mode,
			const double *const q_first[2], int *hand_out, struct hc_error *err)
{
	int a, hand = 0;

	memset(in, 0, sizeof(*in));
	in->mode = mode;
	for (a = 0; a < 2; a++) {
		int h;
		if (!q_first[a])
			continue;
		h = hc_eval_end_handedness(r, q_first[a]);
		if (hand && h != hand)
			return hc_error_set(err, -EDOM,
					    "the end link's axis points up at one station and down "
					    "at the other: the head offset has no common frame");
		hand = h;
	}
	if (!hand)
		hand = 1;
	in->tool_prior[0] = r->tool[0];
	in->tool_prior[1] = hand * r->tool[1];
	*hand_out = hand;
	return 0;
}

void hc_eval_input_reading(struct hc_eval_input *in, const struct hc_robot *r, int a, int k, int s,
			   const double *q, double u)
{
	struct hc_eval_pair *p = &in->axis[a].pair[k];
	double f[3];

	hc_robot_flange(r, q, f);
	p->u[s] = u;
	p->theta[s] = hc_eval_end_angle(r, q);
	p->axis[s] = f[a];
}

void hc_eval_station_build(struct hc_eval_station *st, const struct hc_robot *r, int a,
			   const double *q0, const double *q1, const double *q_station,
			   const double *q_approach, double sigma_u)
{
	double Ja[3 * HC_MAX_JOINTS], Jh[3 * HC_MAX_JOINTS], av[3] = {a == 0, a == 1, 0};

	if (r->kind == HC_KIN_SCARA) {
		hc_robot_jacobian(r, q0, Ja);
		head_jacobian(r, q0, Jh);
		hc_eval_station_fill(st, r, Ja, Jh, av, sigma_u);
		return;
	}
	/* a chain: the head's Jacobian before and after the turn, since the part of the offset
	 * along the end-link axis (the tool's z) does not turn while the joints that tilt that
	 * axis move it */
	head_jacobian(r, q0, Jh);
	head_jacobian(r, q1, Ja);
	hc_eval_station_fill_turn(st, r, Jh, Ja, av, sigma_u);
	/* a joint the approach does not move (a wrist that keeps its roll while the arm backs
	 * off along the axis) keeps its error through the reapproaches */
	st->held_mask = hc_eval_held_mask(r, q_station, q_approach);
}

void hc_eval_input_station(struct hc_eval_input *in, const struct hc_robot *r, int a,
			   const double *q0, const double *q1, const double *q_station,
			   const double *q_approach, double sigma_u)
{
	hc_eval_station_build(&in->axis[a].station, r, a, q0, q1, q_station, q_approach, sigma_u);
}

void hc_eval_result_unmirror(struct hc_eval_result *res, int hand)
{
	if (hand >= 0)
		return;
	/* back from (tx, -ty) to the end-link frame's (tx, ty) */
	res->t[1] = -res->t[1];
	res->ty.mean = -res->ty.mean;
	res->predicted.t_cov[1] = -res->predicted.t_cov[1];
}
