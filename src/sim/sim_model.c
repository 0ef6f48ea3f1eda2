/* The simulated cell's pure models: motion profile, encoder counts, probe contact, random
 * numbers. */
#include "hc_sim.h"

#include <math.h>
#include <string.h>

void hc_sim_profile_plan(struct hc_sim_profile *p, double p0, double p1, double vmax, double amax,
			 double overshoot, double overshoot_max, double ring_hz, double tau,
			 double inpos)
{
	double d = fabs(p1 - p0), amp;

	memset(p, 0, sizeof(*p));
	p->p0 = p0;
	p->p1 = p1;
	p->v = vmax;
	p->a = amax;
	if (d <= vmax * vmax / amax) { /* triangular: never reaches vmax */
		p->t_acc = sqrt(d / amax);
		p->t_end = 2 * p->t_acc;
		p->v = amax * p->t_acc;
	} else {
		p->t_acc = vmax / amax;
		p->t_end = d / vmax + p->t_acc;
	}
	amp = fmin(overshoot * d, overshoot_max);
	p->amp = p1 >= p0 ? amp : -amp;
	p->omega = 2 * M_PI * ring_hz;
	p->tau = tau;
	/* the envelope |amp| exp(-t/tau) bounds the oscillation */
	p->t_inpos = p->t_end + (amp > inpos ? tau * log(amp / inpos) : 0);
}

double hc_sim_profile_pos(const struct hc_sim_profile *p, double t, double *vel)
{
	double sgn = p->p1 >= p->p0 ? 1 : -1, x, v;

	if (t <= 0) {
		x = p->p0;
		v = 0;
	} else if (t < p->t_acc) {
		x = p->p0 + sgn * 0.5 * p->a * t * t;
		v = sgn * p->a * t;
	} else if (t < p->t_end - p->t_acc) {
		x = p->p0 + sgn * (0.5 * p->a * p->t_acc * p->t_acc + p->v * (t - p->t_acc));
		v = sgn * p->v;
	} else if (t < p->t_end) {
		double r = p->t_end - t;
		x = p->p1 - sgn * 0.5 * p->a * r * r;
		v = sgn * p->a * r;
	} else {
		/* overshoot: a damped sine that starts at the target going on the same way */
		double s = t - p->t_end, e = exp(-s / p->tau);
		x = p->p1 + p->amp * e * sin(p->omega * s);
		v = p->amp * e * (p->omega * cos(p->omega * s) - sin(p->omega * s) / p->tau);
	}
	if (vel)
		*vel = v;
	return x;
}

uint32_t hc_sim_encoder_counts(const struct hc_encoder_cfg *c, double q)
{
	double unit = c->prismatic ? 1.0 : 2 * M_PI;
	double counts = nearbyint((q - c->offset) * c->direction / unit * c->counts_per_unit);
	uint64_t range = c->range ? c->range : (uint64_t)1 << 32;
	double r = fmod(counts, (double)range);

	if (r < 0)
		r += (double)range;
	return (uint32_t)(uint64_t)r;
}

void hc_sim_contact_place(struct hc_sim_contact *c, const struct hc_sensor_cfg *s, int side,
			  double mid, double lateral, double face_radius, double head_radius,
			  double retract)
{
	memset(c, 0, sizeof(*c));
	c->axis = s->axis;
	c->side = side >= 0 ? 1 : -1;
	c->lateral = lateral;
	c->face_radius = face_radius;
	c->head_radius = head_radius;
	c->retract = retract;
	c->stroke_min = s->stroke_min;
	c->stroke = s->stroke;
	c->offset = s->fmt.offset;
	c->direction = s->direction >= 0 ? 1 : -1;
	/* at mid-stroke the probe is pushed in by half the stroke */
	c->tip = mid - c->side * 0.5 * s->stroke;
}

/* Device reading for a push-in d: it grows with the head moving along +a when direction is
 * +1, so it grows with d when the sensor faces -a (side +1) and direction is +1. */
static int grows_with_push(const struct hc_sim_contact *c)
{
	return c->direction * c->side > 0;
}

double hc_sim_contact_reading(const struct hc_sim_contact *c, const double head[3], int extended)
{
	int a = c->axis == HC_AXIS_X ? 0 : 1;
	double across = head[1 - a] - c->lateral;
	double surface = head[a] + c->side * c->head_radius;
	/* retracted, the tip is drawn back into the housing, away from the head */
	double tip = c->tip + (extended ? 0 : c->side * c->retract);
	double d = c->side * (surface - tip); /* how far the probe is pushed in */
	double dev;

	if (d < 0 || fabs(across) > c->face_radius)
		return NAN; /* nothing touches the probe */
	dev = grows_with_push(c) ? c->stroke_min + d : c->stroke_min + c->stroke - d;
	return dev + c->offset;
}

double hc_sim_contact_zero(const struct hc_sim_contact *c)
{
	double end = grows_with_push(c) ? 0 : c->stroke;

	/* u = direction * (dev + offset) = head_a - zero while in contact */
	return c->tip - c->side * c->head_radius - c->direction * (c->stroke_min + c->offset + end);
}

void hc_sim_rng_seed(struct hc_sim_rng *g, uint64_t seed, uint64_t stream)
{
	hc_rng_seed(&g->g, seed * 0x100000001b3ULL ^ (stream + 1) * 0x9e3779b97f4a7c15ULL);
}

double hc_sim_rng_uniform(struct hc_sim_rng *g)
{
	return hc_rng_uniform(&g->g);
}

double hc_sim_rng_gauss(struct hc_sim_rng *g, double sigma)
{
	double u1, u2;

	if (sigma == 0)
		return 0;
	do
		u1 = hc_sim_rng_uniform(g);
	while (u1 <= 0);
	u2 = hc_sim_rng_uniform(g);
	return sigma * sqrt(-2 * log(u1)) * cos(2 * M_PI * u2);
}
