/* From the sensor readings to the answer (docs/method.md): half-differences and half-sums, each
 * pair corrected for an imperfect turn, the head offset by least squares, each sensor's
 * registration, and the predicted uncertainty. */
#include <headcal/hc_eval.h>

#include <errno.h>
#include <math.h>
#include <string.h>

#define DEG (M_PI / 180.0)

double hc_eval_axis_coord(double reading, int direction, double scale)
{
	return (direction < 0 ? -1.0 : 1.0) * scale * reading;
}

void hc_eval_pair_halves(const struct hc_eval_pair *p, double *half_diff, double *half_sum)
{
	if (half_diff)
		*half_diff = 0.5 * (p->u[0] - p->u[1]);
	if (half_sum)
		*half_sum = 0.5 * (p->u[0] + p->u[1]);
}

void hc_eval_stats(const double *v, int n, struct hc_eval_stats *out)
{
	double sum = 0.0, sq = 0.0, rmax = 0.0, rsum = 0.0;
	int i;

	out->n = n;
	if (n <= 0) {
		out->mean = out->std = out->max_resid = out->mean_resid = NAN;
		return;
	}
	for (i = 0; i < n; i++)
		sum += v[i];
	out->mean = sum / n;
	for (i = 0; i < n; i++) {
		double r = v[i] - out->mean;
		sq += r * r;
		rsum += fabs(r);
		if (fabs(r) > rmax)
			rmax = fabs(r);
	}
	out->std = n > 1 ? sqrt(sq / (n - 1)) : NAN;
	out->max_resid = rmax;
	out->mean_resid = rsum / n;
}

int hc_eval_solve_offset(double dx, double theta_x, double dy, double theta_y,
			 double min_conditioning, double t[2])
{
	/* [cos tx, -sin tx; sin ty, cos ty] has determinant cos(theta_x - theta_y) */
	double det = cos(theta_x - theta_y);

	if (!(fabs(det) >= min_conditioning) || det == 0.0)
		return -EDOM;
	t[0] = (cos(theta_y) * dx + sin(theta_x) * dy) / det;
	t[1] = (-sin(theta_y) * dx + cos(theta_x) * dy) / det;
	return 0;
}

/* (R(theta) t)_a for a = x (axis 0) or y (axis 1) */
static double rot_component(int axis, double theta, const double t[2])
{
	return axis == HC_AXIS_X ? t[0] * cos(theta) - t[1] * sin(theta)
				 : t[0] * sin(theta) + t[1] * cos(theta);
}

static double turn_eps(const struct hc_eval_pair *p)
{
	return remainder(p->theta[1] - p->theta[0] - M_PI, 2 * M_PI);
}

/* st zeroed, then r's joints and their errors, the turning joint (the last) and sigma_u. */
static void station_begin(struct hc_eval_station *st, const struct hc_robot *r, double sigma_u)
{
	int j;

	memset(st, 0, sizeof(*st));
	st->n_joints = r->n_joints;
	st->turn_joint = r->n_joints - 1;
	st->sigma_u = sigma_u;
	for (j = 0; j < r->n_joints && j < HC_MAX_JOINTS; j++)
		st->sigma_q[j] = r->joint[j].error;
}

void hc_eval_station_fill(struct hc_eval_station *st, const struct hc_robot *r,
			  const double *J_axis, const double *J_head, const double a[3],
			  double sigma_u)
{
	int j;

	station_begin(st, r, sigma_u);
	for (j = 0; j < r->n_joints && j < HC_MAX_JOINTS; j++) {
		const double *ca = J_axis + 3 * j, *ch = J_head + 3 * j;
		st->ja[j] = a[0] * ca[0] + a[1] * ca[1] + a[2] * ca[2];
		st->jt[j] =
		    a[0] * (ch[0] - ca[0]) + a[1] * (ch[1] - ca[1]) + a[2] * (ch[2] - ca[2]);
	}
}

void hc_eval_station_fill_turn(struct hc_eval_station *st, const struct hc_robot *r,
			       const double *J_head0, const double *J_head1, const double a[3],
			       double sigma_u)
{
	int j;

	station_begin(st, r, sigma_u);
	for (j = 0; j < r->n_joints && j < HC_MAX_JOINTS; j++) {
		const double *h0 = J_head0 + 3 * j, *h1 = J_head1 + 3 * j;
		const double u0 = a[0] * h0[0] + a[1] * h0[1] + a[2] * h0[2];
		const double u1 = a[0] * h1[0] + a[1] * h1[1] + a[2] * h1[2];
		st->ja[j] = 0.5 * (u0 + u1);
		st->jt[j] = 0.5 * (u0 - u1);
	}
}

void hc_eval_station_encoders(struct hc_eval_station *st, const double *J_axis,
			      const double *dtheta, const double offset[2], const double a[3],
			      const double *sigma_enc)
{
	/* d (R(theta) t) / d theta is the offset turned by 90 degrees */
	const double perp = a[0] * -offset[1] + a[1] * offset[0];
	int j;

	for (j = 0; j < st->n_joints && j < HC_MAX_JOINTS; j++) {
		const double *c = J_axis + 3 * j;
		st->ea[j] = a[0] * c[0] + a[1] * c[1] + a[2] * c[2];
		st->et[j] = dtheta[j] * perp;
		st->sigma_enc[j] = sigma_enc[j];
	}
}

/* Variances of one axis's mean corrected half-difference and mean registration over n pairs.
 * A reading's error is sum_j (ja_j + s jt_j) e_j + sum_j (ea_j + s et_j) d_j + noise (d: the
 * encoders' own errors, fresh at every reading), s = +1 before and -1 after the
 * turn (the offset term changes sign with the turn, the axis term does not). In hold mode
 * the arm joints keep one error for the whole station: it cancels from the half-difference
 * through ja, survives through jt (it turns the offset), and is not averaged down; so does, in
 * reapproach mode, a joint in held_mask (the approach does not move it). */
static void axis_variance(enum hc_eval_mode mode, const struct hc_eval_station *st, int n,
			  double *var_d, double *var_z)
{
	double common_d = 0.0, common_z = 0.0, per_pair = st->sigma_u * st->sigma_u / 2.0;
	int j;

	for (j = 0; j < st->n_joints; j++) {
		double s2 = st->sigma_q[j] * st->sigma_q[j];
		int held = (mode == HC_EVAL_HOLD && j != st->turn_joint) ||
			   (mode == HC_EVAL_REAPPROACH && ((st->held_mask >> j) & 1u));
		if (held) {
			common_d += st->jt[j] * st->jt[j] * s2;
			common_z += st->ja[j] * st->ja[j] * s2;
		} else {
			per_pair += (st->ja[j] * st->ja[j] + st->jt[j] * st->jt[j]) * s2 / 2.0;
		}
		/* the encoders' own error is fresh at every reading */
		per_pair += (st->ea[j] * st->ea[j] + st->et[j] * st->et[j]) * st->sigma_enc[j] *
			    st->sigma_enc[j] / 2.0;
	}
	*var_d = common_d + per_pair / n;
	*var_z = common_z + per_pair / n;
}

void hc_eval_predict(enum hc_eval_mode mode, const struct hc_eval_station st[2],
		     const int n_pairs[2], const double theta[2], struct hc_eval_prediction *out)
{
	double var_d[2] = {NAN, NAN};
	int a;

	for (a = 0; a < 2; a++) {
		double vz = NAN;
		if (n_pairs[a] > 0 && st[a].n_joints > 0)
			axis_variance(mode, &st[a], n_pairs[a], &var_d[a], &vz);
		out->offset[a] = sqrt(var_d[a]);
		out->zero[a] = sqrt(vz);
	}
	out->conditioning = fabs(cos(theta[0] - theta[1]));
	if (isnan(var_d[0]) || isnan(var_d[1]) || out->conditioning == 0.0) {
		out->t[0] = out->t[1] = NAN;
		out->t_cov[0] = out->t_cov[1] = out->t_cov[2] = NAN;
		return;
	}
	{
		/* t = M^-1 d, M = [cos x, -sin x; sin y, cos y]; cov = M^-1 diag(var) M^-T */
		double det = cos(theta[0] - theta[1]);
		double m00 = cos(theta[1]) / det, m01 = sin(theta[0]) / det;
		double m10 = -sin(theta[1]) / det, m11 = cos(theta[0]) / det;
		out->t_cov[0] = m00 * m00 * var_d[0] + m01 * m01 * var_d[1];
		out->t_cov[1] = m00 * m10 * var_d[0] + m01 * m11 * var_d[1];
		out->t_cov[2] = m10 * m10 * var_d[0] + m11 * m11 * var_d[1];
		out->t[0] = sqrt(out->t_cov[0]);
		out->t[1] = sqrt(out->t_cov[1 + 1]);
	}
}

static int check_axis(const struct hc_eval_axis_input *ax, int a, double max_turn,
		      struct hc_error *err)
{
	int k, i;

	if (ax->n_pairs < 0 || ax->n_pairs > HC_EVAL_MAX_PAIRS)
		return hc_error_set(err, -EINVAL, "axis %s: %d pairs (at most %d)", hc_axis_name(a),
				    ax->n_pairs, HC_EVAL_MAX_PAIRS);
	for (k = 0; k < ax->n_pairs; k++) {
		const struct hc_eval_pair *p = &ax->pair[k];
		double eps;
		for (i = 0; i < 2; i++)
			if (!isfinite(p->u[i]) || !isfinite(p->theta[i]) || !isfinite(p->axis[i]))
				return hc_error_set(err, -EINVAL,
						    "axis %s pair %d: reading %d is not a finite "
						    "number",
						    hc_axis_name(a), k + 1, i + 1);
		eps = turn_eps(p);
		if (fabs(eps) > max_turn)
			return hc_error_set(err, -EINVAL,
					    "axis %s pair %d: the end link turned by %.3f deg, "
					    "more than %.3f deg from 180",
					    hc_axis_name(a), k + 1,
					    (p->theta[1] - p->theta[0]) / DEG, max_turn / DEG);
	}
	return 0;
}

/* Corrected half-difference D and its angle for pair p (see hc_eval.h). */
static void corrected(const struct hc_eval_pair *p, double *d, double *theta)
{
	double eps = turn_eps(p);

	*d = ((p->u[0] - p->u[1]) - (p->axis[0] - p->axis[1])) / (2.0 * cos(eps / 2.0));
	*theta = p->theta[0] + eps / 2.0;
}

int hc_eval_run(const struct hc_eval_input *in, struct hc_eval_result *out, struct hc_error *err)
{
	double min_cond =
	    in->min_conditioning > 0 ? in->min_conditioning : HC_EVAL_DEFAULT_MIN_CONDITIONING;
	double max_turn =
	    in->max_turn_error > 0 ? in->max_turn_error : HC_EVAL_DEFAULT_MAX_TURN_ERROR;
	double d[2][HC_EVAL_MAX_PAIRS], th[2][HC_EVAL_MAX_PAIRS], v[HC_EVAL_MAX_PAIRS];
	double n00 = 0, n01 = 0, n11 = 0, b0 = 0, b1 = 0;
	int a, k, rc, n_pairs[2];
	double theta[2];
	struct hc_eval_station st[2];

	memset(out, 0, sizeof(*out));
	out->mode = in->mode;
	out->conditioning = NAN;
	for (a = 0; a < 2; a++) {
		rc = check_axis(&in->axis[a], a, max_turn, err);
		if (rc < 0)
			return rc;
	}
	if (in->axis[0].n_pairs == 0 && in->axis[1].n_pairs == 0)
		return hc_error_set(err, -EINVAL, "no readings on either axis");
	if (!isfinite(in->tool_prior[0]) || !isfinite(in->tool_prior[1]))
		return hc_error_set(err, -EINVAL, "the prior head offset is not finite");

	for (a = 0; a < 2; a++) {
		const struct hc_eval_axis_input *ax = &in->axis[a];
		struct hc_eval_axis_result *r = &out->axis[a];
		double s = 0, c = 0, hs[HC_EVAL_MAX_PAIRS];

		r->measured = ax->n_pairs > 0;
		if (!r->measured) {
			r->theta = r->axis_nominal = r->turn_error_max = NAN;
			r->fit_resid_max = r->fit_resid_mean = NAN;
			hc_eval_stats(v, 0, &r->half_diff);
			hc_eval_stats(v, 0, &r->half_sum);
			hc_eval_stats(v, 0, &r->offset);
			hc_eval_stats(v, 0, &r->sensor_zero);
			continue;
		}
		r->axis_nominal = 0;
		for (k = 0; k < ax->n_pairs; k++) {
			const struct hc_eval_pair *p = &ax->pair[k];
			hc_eval_pair_halves(p, &v[k], &hs[k]);
			corrected(p, &d[a][k], &th[a][k]);
			s += sin(th[a][k]);
			c += cos(th[a][k]);
			r->axis_nominal += 0.5 * (p->axis[0] + p->axis[1]);
			if (fabs(turn_eps(p)) > r->turn_error_max)
				r->turn_error_max = fabs(turn_eps(p));
			if (a == HC_AXIS_X) {
				double cx = cos(th[a][k]), sx = -sin(th[a][k]);
				n00 += cx * cx, n01 += cx * sx, n11 += sx * sx;
				b0 += cx * d[a][k], b1 += sx * d[a][k];
			} else {
				double sy = sin(th[a][k]), cy = cos(th[a][k]);
				n00 += sy * sy, n01 += sy * cy, n11 += cy * cy;
				b0 += sy * d[a][k], b1 += cy * d[a][k];
			}
		}
		r->axis_nominal /= ax->n_pairs;
		r->theta = atan2(s, c);
		hc_eval_stats(v, ax->n_pairs, &r->half_diff);
		hc_eval_stats(hs, ax->n_pairs, &r->half_sum);
		hc_eval_stats(d[a], ax->n_pairs, &r->offset);
	}

	if (out->axis[0].measured && out->axis[1].measured) {
		double det = n00 * n11 - n01 * n01;
		int n = in->axis[0].n_pairs < in->axis[1].n_pairs ? in->axis[0].n_pairs
								  : in->axis[1].n_pairs;
		double tk[2][HC_EVAL_MAX_PAIRS];

		out->conditioning = fabs(cos(out->axis[0].theta - out->axis[1].theta));
		if (out->conditioning < min_cond || !(det > 0))
			return hc_error_set(
			    err, -EDOM,
			    "the end-link angles at the stations (x: %.2f deg, y: "
			    "%.2f deg) leave the offset unsolvable: |cos(difference)| "
			    "= %.3f < %.3f",
			    out->axis[0].theta / DEG, out->axis[1].theta / DEG, out->conditioning,
			    min_cond);
		out->t[0] = (n11 * b0 - n01 * b1) / det;
		out->t[1] = (n00 * b1 - n01 * b0) / det;
		out->t_solved = 1;
		for (k = 0; k < n; k++) {
			double t[2];
			if (hc_eval_solve_offset(d[0][k], th[0][k], d[1][k], th[1][k], 1e-9, t) < 0)
				t[0] = t[1] = NAN;
			tk[0][k] = t[0];
			tk[1][k] = t[1];
		}
		hc_eval_stats(tk[0], n, &out->tx);
		hc_eval_stats(tk[1], n, &out->ty);
	} else {
		out->t[0] = in->tool_prior[0];
		out->t[1] = in->tool_prior[1];
		hc_eval_stats(v, 0, &out->tx);
		hc_eval_stats(v, 0, &out->ty);
	}

	for (a = 0; a < 2; a++) {
		const struct hc_eval_axis_input *ax = &in->axis[a];
		struct hc_eval_axis_result *r = &out->axis[a];
		double rsum = 0;

		if (!r->measured)
			continue;
		r->fit_resid_max = 0;
		for (k = 0; k < ax->n_pairs; k++) {
			const struct hc_eval_pair *p = &ax->pair[k];
			double res = fabs(d[a][k] - rot_component(a, th[a][k], out->t));
			double z0 = p->axis[0] + rot_component(a, p->theta[0], out->t) - p->u[0];
			double z1 = p->axis[1] + rot_component(a, p->theta[1], out->t) - p->u[1];
			v[k] = 0.5 * (z0 + z1);
			rsum += res;
			if (res > r->fit_resid_max)
				r->fit_resid_max = res;
		}
		r->fit_resid_mean = rsum / ax->n_pairs;
		hc_eval_stats(v, ax->n_pairs, &r->sensor_zero);
	}

	for (a = 0; a < 2; a++) {
		st[a] = in->axis[a].station;
		n_pairs[a] = in->axis[a].n_pairs;
		theta[a] = out->axis[a].measured ? out->axis[a].theta : NAN;
	}
	hc_eval_predict(in->mode, st, n_pairs, theta, &out->predicted);
	return 0;
}

const char *hc_eval_mode_name(enum hc_eval_mode m)
{
	return m == HC_EVAL_HOLD ? "hold" : m == HC_EVAL_REAPPROACH ? "reapproach" : "?";
}
