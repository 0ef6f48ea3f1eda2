/* The simulated robot (a SCARA or any DH chain): per-joint velocity-limited moves with
 * overshoot, the errors between encoder and link, and the true pose. One mutex: the controller
 * moves it, the encoder and sensor threads sample it. */
#include <headcal/hc_kin.h>
#include "hc_sim.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

struct hc_sim_robot {
	pthread_mutex_t lock;
	struct hc_robot nominal, truth;
	struct hc_sim_cfg cfg;
	int n;
	int64_t t0[HC_MAX_JOINTS]; /* start of each joint's current move */
	struct hc_sim_profile prof[HC_MAX_JOINTS];
	double target[HC_MAX_JOINTS]; /* the commanded target (before servo error) */
	double e_old[HC_MAX_JOINTS], e_new[HC_MAX_JOINTS]; /* per-move error, taken up in a move */
	struct hc_sim_rng rng;
	unsigned long moves;
};

struct hc_sim_robot *hc_sim_robot_create(const struct hc_robot *nominal,
					 const struct hc_sim_cfg *cfg, const double *q0,
					 int64_t now_ns)
{
	struct hc_sim_robot *r;
	int j;

	if (nominal->n_joints < 1 || nominal->n_joints > HC_MAX_JOINTS ||
	    (nominal->kind == HC_KIN_SCARA && nominal->n_joints != 4) ||
	    (nominal->kind != HC_KIN_SCARA && nominal->kind != HC_KIN_DH)) {
		errno = EINVAL;
		return NULL;
	}
	r = calloc(1, sizeof(*r));
	if (!r)
		return NULL;
	pthread_mutex_init(&r->lock, NULL);
	r->nominal = *nominal;
	r->cfg = *cfg;
	r->n = nominal->n_joints;
	hc_sim_robot_true_model(r, &r->truth);
	hc_sim_rng_seed(&r->rng, (uint64_t)cfg->seed, 1);
	for (j = 0; j < r->n; j++) {
		r->t0[j] = now_ns;
		r->target[j] = q0[j];
		hc_sim_profile_plan(&r->prof[j], q0[j], q0[j], 1, 1, 0, 0, 1, 1, 1);
		r->e_old[j] = r->e_new[j] = hc_sim_rng_gauss(&r->rng, cfg->joint[j].sigma);
	}
	return r;
}

void hc_sim_robot_destroy(struct hc_sim_robot *r)
{
	if (!r)
		return;
	pthread_mutex_destroy(&r->lock);
	free(r);
}

void hc_sim_robot_true_model(const struct hc_sim_robot *r, struct hc_robot *out)
{
	*out = r->nominal;
	if (r->nominal.kind == HC_KIN_SCARA) {
		out->l2 += r->cfg.l2_error;
		out->l3 += r->cfg.l3_error;
	}
	/* a chain's true geometry differs by its joints' offsets (applied to q_link) and the
	 * head */
	memcpy(out->tool, r->cfg.head, sizeof(out->tool));
}

static double progress(const struct hc_sim_profile *p, double t)
{
	if (p->t_end <= 0 || t >= p->t_end)
		return 1;
	return t <= 0 ? 0 : t / p->t_end;
}

/* Joint j at now: encoder value, speed, per-move error. Under the lock. */
static void joint_at(const struct hc_sim_robot *r, int j, int64_t now_ns, double *q, double *qd,
		     double *e)
{
	double t = (double)(now_ns - r->t0[j]) * 1e-9;

	*q = hc_sim_profile_pos(&r->prof[j], t, qd);
	*e = r->e_old[j] + (r->e_new[j] - r->e_old[j]) * progress(&r->prof[j], t);
}

static int64_t inpos_ns(const struct hc_sim_robot *r, int j)
{
	return r->t0[j] + (int64_t)(r->prof[j].t_inpos * 1e9);
}

int64_t hc_sim_robot_move(struct hc_sim_robot *r, const double *target, unsigned mask,
			  int64_t now_ns)
{
	int64_t done = now_ns;
	int j;

	pthread_mutex_lock(&r->lock);
	for (j = 0; j < r->n; j++) {
		int rev = r->nominal.joint[j].type == HC_JOINT_REVOLUTE;
		const struct hc_sim_joint_cfg *jc = &r->cfg.joint[j];
		double q, qd, e, to;

		if (!(mask & (1u << j)))
			continue;
		joint_at(r, j, now_ns, &q, &qd, &e);
		if (fabs(target[j] - r->target[j]) > 1e-12) {
			/* a move of this joint: fresh backlash and compliance, a new servo stop */
			r->e_old[j] = e;
			r->e_new[j] = hc_sim_rng_gauss(&r->rng, jc->sigma);
			to = target[j] + hc_sim_rng_gauss(&r->rng, jc->servo_sigma);
			r->target[j] = target[j];
			r->t0[j] = now_ns;
			hc_sim_profile_plan(
			    &r->prof[j], q, to, rev ? r->cfg.speed_rad : r->cfg.speed_m,
			    rev ? r->cfg.accel_rad : r->cfg.accel_m, r->cfg.overshoot,
			    rev ? r->cfg.overshoot_max_rad : r->cfg.overshoot_max_m, r->cfg.ring_hz,
			    r->cfg.settle_tau, rev ? r->cfg.inpos_rad : r->cfg.inpos_m);
		}
		if (inpos_ns(r, j) > done)
			done = inpos_ns(r, j);
	}
	r->moves++;
	pthread_mutex_unlock(&r->lock);
	return done;
}

void hc_sim_robot_stop(struct hc_sim_robot *r, int64_t now_ns)
{
	int j;

	pthread_mutex_lock(&r->lock);
	for (j = 0; j < r->n; j++) {
		double q, qd, e;

		joint_at(r, j, now_ns, &q, &qd, &e);
		/* a hard stop where it is: the error taken up so far stays */
		r->e_old[j] = r->e_new[j] = e;
		r->target[j] = q;
		r->t0[j] = now_ns;
		hc_sim_profile_plan(&r->prof[j], q, q, 1, 1, 0, 0, 1, 1, 1);
	}
	pthread_mutex_unlock(&r->lock);
}

void hc_sim_robot_pose(struct hc_sim_robot *r, int64_t now_ns, struct hc_sim_pose *out)
{
	double xy[2], T[16];
	int j;

	memset(out, 0, sizeof(*out));
	pthread_mutex_lock(&r->lock);
	out->n = r->n;
	for (j = 0; j < r->n; j++) {
		double e;

		joint_at(r, j, now_ns, &out->q_enc[j], &out->qd_enc[j], &e);
		out->q_link[j] = out->q_enc[j] + r->cfg.joint[j].offset + e;
		if (now_ns < inpos_ns(r, j))
			out->moving = 1;
	}
	pthread_mutex_unlock(&r->lock);
	if (r->truth.kind == HC_KIN_SCARA) {
		hc_scara_head(&r->truth, out->q_link, out->head);
		hc_scara_axis(&r->truth, out->q_link, xy);
		out->axis[0] = xy[0];
		out->axis[1] = xy[1];
		out->axis[2] = out->q_link[HC_Q1];
		return;
	}
	/* a chain: the head where the true forward kinematics put it, the tool in the last
	 * frame */
	hc_dh_fk(&r->truth, out->q_link, T);
	for (j = 0; j < 3; j++)
		out->head[j] = T[12 + j] + T[j] * r->truth.tool[0] + T[4 + j] * r->truth.tool[1] +
			       T[8 + j] * r->truth.tool[2];
	hc_robot_flange(&r->truth, out->q_link, out->axis);
}

unsigned long hc_sim_robot_moves(struct hc_sim_robot *r)
{
	unsigned long n;

	pthread_mutex_lock(&r->lock);
	n = r->moves;
	pthread_mutex_unlock(&r->lock);
	return n;
}
