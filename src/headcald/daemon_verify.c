/* headcald's short checks (headcal verify) and drift: a check is a start at the stations of
 * the last full calibration, with its measuring mode and the [verify] defaults, whose result
 * is compared with that calibration (hc_history.h) and stored as kind "verify"; after every
 * stored result, and at start, the newest result is held against the first calibration with
 * headcal history's control limits, and what lies outside them goes into the cycle status.
 * The store is read once, at start; after that the daemon keeps the first and the newest
 * calibration from what it stores itself, so nothing here reads every result again. */
#include "daemon_private.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The ids in the store, oldest first: *n of them (free the array). NULL when none. */
static struct hc_store_entry *list_all(struct hcd *d, int *n)
{
	struct hc_store_entry *e;
	struct hc_error err;
	int total, got;

	*n = 0;
	hc_error_clear(&err);
	total = hc_store_list(d->store, NULL, 0, NULL, NULL, &err);
	if (total <= 0)
		return NULL;
	e = calloc((size_t)total, sizeof(*e));
	if (!e)
		return NULL;
	got = hc_store_list(d->store, e, total, NULL, NULL, &err);
	*n = got < 0 ? 0 : got < total ? got : total;
	return e;
}

/* The point of stored result id, with its mode when asked. 0 or a negative errno. */
static int load_point(struct hcd *d, const char *id, struct hc_hist_point *p, int *mode)
{
	struct hc_error err;
	struct json_object *o, *x;
	int rc;

	hc_error_clear(&err);
	o = hc_store_load(d->store, id, &err);
	if (!o)
		return -ENOENT;
	rc = hc_hist_point_from_json(o, p);
	if (rc == 0 && mode)
		*mode = json_object_object_get_ex(o, "mode", &x) &&
				!strcmp(json_object_get_string(x), "reapproach")
			    ? HCD_MODE_REAPPROACH
			    : HCD_MODE_HOLD;
	json_object_put(o);
	return rc;
}

/* The newest (newest != 0) or the oldest full calibration of the n entries e: a measurement,
 * not a check, nor a replay of one (headcal replay --store: the same readings again). */
static int find_calibration(struct hcd *d, const struct hc_store_entry *e, int n, int newest,
			    struct hc_hist_point *p, int *mode)
{
	int i;

	for (i = 0; i < n; i++)
		if (load_point(d, e[newest ? n - 1 - i : i].id, p, mode) == 0 && !p->verify &&
		    !p->replay)
			return 0;
	return -ENOENT;
}

/* What a result says for the drift: the newest against the first calibration. */
static void drift_of(struct hcd *d, const struct hc_hist_point *p)
{
	struct hcd_history *h = &d->hist;
	struct hc_hist_compare c;
	char flags[sizeof(d->drift)] = "";

	if (h->have_base && strcmp(h->base.id, p->id)) {
		hc_hist_compare(&h->base, p, d->cfg.verify.limit_m, 0, &c);
		hc_hist_flags(&c, flags, sizeof(flags));
	}
	if (strcmp(flags, d->drift) && flags[0])
		hc_log(HC_LOG_WARNING,
		       "drift: %s of result %s outside the control limits of calibration %s "
		       "(headcal history)",
		       flags, p->id, h->base.id);
	snprintf(d->drift, sizeof(d->drift), "%s", flags);
}

void hcd_history_open(struct hcd *d)
{
	struct hcd_history *h = &d->hist;
	struct hc_hist_point last;
	struct hc_store_entry *e;
	int n, i;

	/* one look at the store at start: the results after it are the daemon's own */
	memset(h, 0, sizeof(*h));
	e = list_all(d, &n);
	h->have_base = find_calibration(d, e, n, 0, &h->base, NULL) == 0;
	h->have_last_cal = find_calibration(d, e, n, 1, &h->last_cal, &h->last_cal_mode) == 0;
	for (i = n - 1; i >= 0; i--)
		if (load_point(d, e[i].id, &last, NULL) == 0) {
			drift_of(d, &last);
			break;
		}
	free(e);
}

void hcd_history_stored(struct hcd *d)
{
	struct hcd_history *h = &d->hist;
	struct hc_hist_point p;

	if (!d->result || hc_hist_point_from_json(d->result, &p) < 0)
		return;
	if (!p.verify) {
		h->last_cal = p;
		h->last_cal_mode = hc_cycle_record(d->cycle)->mode == HC_EVAL_REAPPROACH
				       ? HCD_MODE_REAPPROACH
				       : HCD_MODE_HOLD;
		h->have_last_cal = 1;
		if (!h->have_base) {
			h->base = p;
			h->have_base = 1;
		}
	}
	drift_of(d, &p);
}

int hcd_verify_prepare(struct hcd *d, const struct hc_control_request *q, struct hcd_cmd *cmd,
		       char *why, size_t len)
{
	struct hcd_verify *v = &d->verify;
	unsigned have = 0, want = 0;
	int a, i;

	memset(v, 0, sizeof(*v));
	if (!d->hist.have_last_cal) {
		snprintf(why, len,
			 "there is no calibration in %s to verify: run headcal start first",
			 hc_store_dir(d->store));
		return -ENOENT;
	}
	v->ref = d->hist.last_cal;
	for (a = 0; a < 2; a++)
		if (!isnan(v->ref.station[a]))
			have |= HC_AXIS_MASK(a);
	for (i = 0; i < q->n_axes; i++)
		want |= HC_AXIS_MASK(q->axes[i]);
	if (!want)
		want = hc_verify_cfg_axes(&d->cfg.verify);
	if (!want)
		want = have;
	if (want & ~have) {
		snprintf(why, len, "calibration %s measured only %s: a check measures where it did",
			 v->ref.id, have == HC_AXIS_MASK(HC_AXIS_X) ? "x" : "y");
		return -EINVAL;
	}
	cmd->type = HCD_CMD_START;
	cmd->mode = d->hist.last_cal_mode;
	cmd->repeats = q->repeats ? q->repeats : d->cfg.verify.pairs;
	cmd->n_axes = 0;
	for (a = 0; a < 2; a++)
		if (want & HC_AXIS_MASK(a))
			cmd->axes[cmd->n_axes++] = a;
	v->tolerance_m = q->tolerance_um > 0 ? q->tolerance_um * 1e-6 : d->cfg.verify.tolerance_m;
	v->request_id = cmd->request_id;
	return 0;
}

int hcd_verifying(const struct hcd *d)
{
	return d->verify.request_id &&
	       hc_cycle_record(d->cycle)->request_id == d->verify.request_id;
}

void hcd_verify_plan(struct hcd *d, struct hc_cycle_event *ev)
{
	int a;

	if (!hcd_verifying(d) || !ev->u.planned.ok)
		return;
	/* the planner is deterministic: another station means another config, and a check
	 * there would compare other things */
	for (a = 0; a < 2; a++) {
		const struct hc_cycle_axis_plan *p = &ev->u.planned.axis[a];
		double ref = d->verify.ref.station[a];
		if (!d->have_plan[a] || !p->reachable || isnan(ref) ||
		    fabs(p->station_s - ref) <= 1e-6)
			continue;
		ev->u.planned.ok = 0;
		snprintf(ev->msg, sizeof(ev->msg),
			 "axis %s: the station is %.6f m now, %.6f m in calibration %s (the config "
			 "changed?): run a full calibration",
			 hc_axis_name(a), p->station_s, ref, d->verify.ref.id);
		return;
	}
}

/* The check's verdict: the reference, passed, with the default tolerance its multiple of the
 * combined sigma and the whole check's false alarm rate, and each quantity's difference,
 * tolerance and whether within; full (the result's "verify"): also the tolerance asked for and each
 * value and reference value. */
static struct json_object *verdict(const struct hcd_verify *v, int full)
{
	struct json_object *vf = json_object_new_object(), *qs = json_object_new_array();
	int i;

	json_object_object_add(vf, "reference", json_object_new_string(v->ref.id));
	if (full && v->tolerance_m > 0)
		json_object_object_add(vf, "tolerance_m", json_object_new_double(v->tolerance_m));
	else if (full)
		json_object_object_add(vf, "tolerance_m", NULL);
	json_object_object_add(vf, "passed", json_object_new_boolean(v->cmp.passed));
	if (v->cmp.k > 0) { /* the default tolerance: how many sigma, and what that means */
		json_object_object_add(vf, "sigma_k", json_object_new_double(v->cmp.k));
		json_object_object_add(vf, "false_alarm_rate",
				       json_object_new_double(HC_VERIFY_FALSE_ALARM));
	}
	for (i = 0; i < v->cmp.n; i++) {
		const struct hc_hist_diff *x = &v->cmp.d[i];
		struct json_object *e = json_object_new_object();
		json_object_object_add(e, "name", json_object_new_string(x->name));
		if (full) {
			json_object_object_add(e, "value_m", json_object_new_double(x->value));
			json_object_object_add(e, "reference_m",
					       json_object_new_double(x->reference));
		}
		json_object_object_add(e, "difference_m", json_object_new_double(x->difference));
		json_object_object_add(e, "tolerance_m", json_object_new_double(x->tolerance));
		json_object_object_add(e, "within", json_object_new_boolean(x->within));
		json_object_array_add(qs, e);
	}
	json_object_object_add(vf, "quantities", qs);
	return vf;
}

void hcd_verify_result(struct hcd *d)
{
	struct hcd_verify *v = &d->verify;
	struct json_object *o = d->result;
	struct hc_hist_point p;

	if (!o)
		return;
	if (!hcd_verifying(d)) {
		json_object_object_add(o, "kind", json_object_new_string("calibration"));
		return;
	}
	json_object_object_add(o, "kind", json_object_new_string("verify"));
	/* the result has no id yet: the point takes one for the comparison only */
	json_object_object_add(o, "id", json_object_new_string(""));
	memset(&v->cmp, 0, sizeof(v->cmp));
	if (hc_hist_point_from_json(o, &p) == 0)
		hc_hist_compare(&v->ref, &p, v->tolerance_m, HC_VERIFY_FALSE_ALARM, &v->cmp);
	json_object_object_del(o, "id");
	json_object_object_add(o, "verify", verdict(v, 1));
	hc_log(HC_LOG_NOTICE, "check of calibration %s: %s", v->ref.id,
	       v->cmp.passed ? "within tolerance" : "OUT OF TOLERANCE");
}

struct json_object *hcd_verify_end(const struct hcd *d, int64_t request_id)
{
	const struct hcd_verify *v = &d->verify;

	if (!v->request_id || request_id != v->request_id)
		return NULL;
	return verdict(v, 0);
}
