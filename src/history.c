/* The quantities of stored results and their comparison: what headcal verify judges a check
 * by, and what headcal history draws and flags (hc_history.h). */
#include "hc_history.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static int num(struct json_object *o, const char *key, double *v)
{
	struct json_object *x;

	if (!o || !json_object_object_get_ex(o, key, &x) ||
	    !(json_object_is_type(x, json_type_double) || json_object_is_type(x, json_type_int)))
		return -EINVAL;
	*v = json_object_get_double(x);
	return isfinite(*v) ? 0 : -EINVAL;
}

static void add(struct hc_hist_point *p, const char *name, double value, double sigma)
{
	struct hc_hist_quantity *q;

	if (p->n >= HC_HIST_MAX_Q)
		return;
	q = &p->q[p->n++];
	snprintf(q->name, sizeof(q->name), "%s", name);
	q->value = value;
	q->sigma = sigma;
}

int hc_hist_point_from_json(struct json_object *r, struct hc_hist_point *p)
{
	struct json_object *x, *off, *axes;
	double v, s;
	size_t i;

	memset(p, 0, sizeof(*p));
	p->passed = -1;
	p->station[0] = p->station[1] = NAN;
	if (!json_object_is_type(r, json_type_object) || !json_object_object_get_ex(r, "id", &x) ||
	    !json_object_is_type(x, json_type_string))
		return -EINVAL;
	snprintf(p->id, sizeof(p->id), "%s", json_object_get_string(x));
	if (json_object_object_get_ex(r, "utime", &x))
		p->utime = json_object_get_int64(x);
	if (json_object_object_get_ex(r, "kind", &x) && json_object_is_type(x, json_type_string) &&
	    !strcmp(json_object_get_string(x), "verify")) {
		struct json_object *vf, *y;
		p->verify = 1;
		p->passed = 0;
		if (json_object_object_get_ex(r, "verify", &vf)) {
			if (json_object_object_get_ex(vf, "reference", &y))
				snprintf(p->reference, sizeof(p->reference), "%s",
					 json_object_get_string(y));
			if (json_object_object_get_ex(vf, "passed", &y))
				p->passed = json_object_get_boolean(y);
		}
	}
	if (json_object_object_get_ex(r, "replay_of", &x) &&
	    json_object_is_type(x, json_type_string)) {
		p->replay = 1;
		snprintf(p->replay_of, sizeof(p->replay_of), "%s", json_object_get_string(x));
	}
	if (!json_object_object_get_ex(r, "offset", &off) ||
	    !json_object_object_get_ex(r, "axes", &axes) ||
	    !json_object_is_type(axes, json_type_array))
		return -EINVAL;
	if (json_object_object_get_ex(off, "solved", &x) && json_object_get_boolean(x)) {
		if (num(off, "tx_m", &v) == 0 && num(off, "tx_sigma_m", &s) == 0)
			add(p, "tx", v, s);
		if (num(off, "ty_m", &v) == 0 && num(off, "ty_sigma_m", &s) == 0)
			add(p, "ty", v, s);
	}
	for (i = 0; i < json_object_array_length(axes); i++) {
		struct json_object *a = json_object_array_get_idx(axes, i);
		const char *name =
		    json_object_object_get_ex(a, "axis", &x) ? json_object_get_string(x) : "";
		int k = !strcmp(name, "x") ? 0 : !strcmp(name, "y") ? 1 : -1;
		char q[HC_HIST_NAME_MAX];
		if (k < 0)
			continue;
		if (num(a, "station_m", &v) == 0)
			p->station[k] = v;
		snprintf(q, sizeof(q), "registration_%s", name);
		if (num(a, "sensor_zero_m", &v) == 0 && num(a, "sensor_zero_sigma_m", &s) == 0)
			add(p, q, v, s);
		snprintf(q, sizeof(q), "offset_%s", name);
		if (num(a, "offset_component_m", &v) == 0 &&
		    num(a, "offset_component_sigma_m", &s) == 0)
			add(p, q, v, s);
	}
	return p->n > 0 ? 0 : -EINVAL;
}

int hc_hist_redundant(const struct hc_hist_point *p, const char *name)
{
	return !strncmp(name, "offset_", 7) && hc_hist_find(p, "tx") && hc_hist_find(p, "ty");
}

const struct hc_hist_quantity *hc_hist_find(const struct hc_hist_point *p, const char *name)
{
	int i;

	for (i = 0; i < p->n; i++)
		if (!strcmp(p->q[i].name, name))
			return &p->q[i];
	return NULL;
}

double hc_hist_sidak_k(double rate, int n)
{
	double each, lo = 0, hi = 40;
	int i;

	if (!(rate > 0 && rate < 1) || n < 1)
		return NAN;
	each = -expm1(log1p(-rate) / n); /* 1 - (1 - rate)^(1/n), without the cancellation */
	/* P(|z| > k) = erfc(k / sqrt 2) falls with k: halve [0, 40] to the last bit */
	for (i = 0; i < 200 && hi - lo > 1e-12; i++) {
		double mid = 0.5 * (lo + hi);
		if (erfc(mid / M_SQRT2) > each)
			lo = mid;
		else
			hi = mid;
	}
	return 0.5 * (lo + hi);
}

void hc_hist_compare(const struct hc_hist_point *ref, const struct hc_hist_point *p, double tol_m,
		     double rate, struct hc_hist_compare *out)
{
	double combined[HC_HIST_MAX_Q];
	int i;

	memset(out, 0, sizeof(*out));
	out->passed = 1;
	for (i = 0; i < p->n; i++) {
		const struct hc_hist_quantity *q = &p->q[i], *r = hc_hist_find(ref, q->name);
		struct hc_hist_diff *d;
		if (!r || (hc_hist_redundant(ref, q->name) && hc_hist_redundant(p, q->name)))
			continue;
		combined[out->n] = sqrt(q->sigma * q->sigma + r->sigma * r->sigma);
		d = &out->d[out->n++];
		snprintf(d->name, sizeof(d->name), "%s", q->name);
		d->value = q->value;
		d->reference = r->value;
		d->difference = q->value - r->value;
	}
	/* the tolerance once the quantities compared are known: k depends on how many */
	if (tol_m <= 0)
		out->k =
		    rate > 0 ? hc_hist_sidak_k(rate, out->n > 0 ? out->n : 1) : HC_HIST_LIMIT_K;
	for (i = 0; i < out->n; i++) {
		struct hc_hist_diff *d = &out->d[i];
		d->tolerance = tol_m > 0 ? tol_m : out->k * combined[i];
		d->within = fabs(d->difference) <= d->tolerance;
		if (!d->within)
			out->passed = 0;
	}
	if (out->n == 0)
		out->passed = 0;
}

void hc_hist_flags(const struct hc_hist_compare *c, char *buf, size_t len)
{
	size_t at = 0;
	int i;

	if (len)
		buf[0] = '\0';
	for (i = 0; i < c->n; i++) {
		int n;
		if (c->d[i].within)
			continue;
		n = snprintf(buf + at, len - at, "%s%s", at ? "," : "", c->d[i].name);
		if (n < 0 || (size_t)n >= len - at)
			return;
		at += (size_t)n;
	}
}
