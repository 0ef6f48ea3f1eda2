/* Plans as the user reads them: the JSON of `headcal plan --json` (json-c) and the human
 * report. */
#include <headcal/hc_plan_out.h>

#include <json-c/json.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define DEG (180.0 / M_PI)

static double user_value(const struct hc_joint *j, double q)
{
	return j->type == HC_JOINT_REVOLUTE ? q * DEG : q;
}

/* Joint names in the JSON: SCARA "q1".."q4", DH chains "q1".."qn" as well, so both kinds read
 * alike ("1" alone would be an odd key). */
static void joint_key(const struct hc_robot *r, int i, char *buf, size_t len)
{
	if (r->kind == HC_KIN_SCARA)
		snprintf(buf, len, "%s", r->joint[i].name);
	else
		snprintf(buf, len, "q%s", r->joint[i].name);
}

struct json_object *hc_station_json(const struct hc_robot *r, const struct hc_station *st)
{
	struct json_object *o = json_object_new_object();
	struct json_object *q = json_object_new_object();
	int i;

	json_object_object_add(o, "s_m", json_object_new_double(st->s));
	json_object_object_add(o, "elbow", json_object_new_int(st->elbow));
	for (i = 0; i < r->n_joints; i++) {
		char key[24];
		joint_key(r, i, key, sizeof(key));
		json_object_object_add(q, key,
				       json_object_new_double(user_value(&r->joint[i], st->q[i])));
	}
	json_object_object_add(o, "q", q);
	json_object_object_add(o, "error_m", json_object_new_double(st->error));
	json_object_object_add(o, "singular", json_object_new_boolean(st->singular));
	json_object_object_add(o, "decided_by", json_object_new_string(st->decided_by));
	return o;
}

/* tying stations found beyond those listed */
static int omitted(const struct hc_axis_plan *p)
{
	return p->reachable && p->n_equivalent_found > p->n_equivalent
		   ? p->n_equivalent_found - p->n_equivalent
		   : 0;
}

struct json_object *hc_axis_plan_json(const struct hc_robot *r, const struct hc_axis_plan *p)
{
	struct json_object *o = json_object_new_object();
	int i;

	json_object_object_add(o, "axis", json_object_new_string(hc_axis_name(p->axis)));
	json_object_object_add(o, "reachable", json_object_new_boolean(p->reachable));
	if (!p->reachable) {
		json_object_object_add(o, "reason", json_object_new_string(p->reason));
	} else {
		struct json_object *eq = json_object_new_array();
		json_object_object_add(o, "optimum", hc_station_json(r, &p->optimum));
		for (i = 0; i < p->n_equivalent; i++)
			json_object_array_add(eq, hc_station_json(r, &p->equivalent[i]));
		json_object_object_add(o, "equivalent", eq);
		/* more ties than a plan lists: how many, and how many were left out */
		json_object_object_add(o, "equivalent_found",
				       json_object_new_int(p->n_equivalent_found > p->n_equivalent
							       ? p->n_equivalent_found
							       : p->n_equivalent));
		json_object_object_add(o, "equivalent_omitted", json_object_new_int(omitted(p)));
		json_object_object_add(o, "worst", hc_station_json(r, &p->worst));
		json_object_object_add(o, "singular_optimum",
				       json_object_new_boolean(p->optimum.singular));
	}
	if (p->has_analytic) {
		struct json_object *a = json_object_new_object();
		struct json_object *z = json_object_new_array();
		struct json_object *za = json_object_new_array();
		for (i = 0; i < p->n_zeros; i++) {
			json_object_array_add(z, json_object_new_double(p->zeros[i]));
			json_object_array_add(za, json_object_new_boolean(p->zero_admissible[i]));
		}
		json_object_object_add(a, "zeros_m", z);
		json_object_object_add(a, "zeros_admissible", za);
		json_object_object_add(a, "worst_m", json_object_new_double(p->worst_analytic));
		json_object_object_add(a, "worst_admissible",
				       json_object_new_boolean(p->worst_admissible));
		json_object_object_add(o, "analytic", a);
	}
	return o;
}

static void print_station(FILE *out, const struct hc_robot *r, const char *label,
			  const struct hc_station *st)
{
	int i;

	fprintf(out, "  %-10s s = %+.6f m", label, st->s);
	if (st->elbow)
		fprintf(out, "  elbow %+d", st->elbow);
	fprintf(out, "  error %.3f um\n             ", st->error * 1e6);
	for (i = 0; i < r->n_joints; i++) {
		const struct hc_joint *j = &r->joint[i];
		char key[24];
		joint_key(r, i, key, sizeof(key));
		fprintf(out, " %s = %.3f %s", key, user_value(j, st->q[i]),
			j->type == HC_JOINT_REVOLUTE ? "deg" : "m");
	}
	fprintf(out, "\n");
	if (st->decided_by[0])
		fprintf(out, "             decided by: %s\n", st->decided_by);
	if (st->singular)
		fprintf(out, "             note: a singular pose on the reach boundary; set "
			     "singularity_margin_deg or reach_margin_m to stay clear of it\n");
}

void hc_axis_plan_print(FILE *out, const struct hc_robot *r, const struct hc_planner_cfg *cfg,
			const struct hc_axis_plan *p)
{
	int i;

	fprintf(out, "%s0 axis (%s metric):\n", hc_axis_name(p->axis), hc_metric_name(cfg->metric));
	if (!p->reachable) {
		fprintf(out, "  unreachable: %s\n", p->reason);
	} else {
		print_station(out, r, "optimum", &p->optimum);
		for (i = 0; i < p->n_equivalent; i++) {
			const struct hc_station *e = &p->equivalent[i];
			if (!memcmp(e->q, p->optimum.q, sizeof(e->q)) && e->s == p->optimum.s)
				continue;
			print_station(out, r, "equivalent", e);
		}
		if (omitted(p) > 0)
			fprintf(
			    out,
			    "  %d equivalent stations found, the first %d listed: %d not listed\n",
			    p->n_equivalent_found, p->n_equivalent, omitted(p));
		print_station(out, r, "worst", &p->worst);
		if (p->optimum.error > 0)
			fprintf(out,
				"  the optimum is %.1fx more accurate along the axis than the "
				"worst admissible point\n",
				p->worst.error / p->optimum.error);
	}
	if (p->has_analytic) {
		fprintf(out, "  analytic zeros (|s|, unconstrained):");
		for (i = 0; i < p->n_zeros; i++)
			fprintf(out, " %.6f m (%s)", p->zeros[i],
				p->zero_admissible[i] ? "admissible" : "not admissible");
		fprintf(out, "\n  analytic worst point: |s| = %.5f m (%s)\n", p->worst_analytic,
			p->worst_admissible ? "admissible" : "not admissible");
	}
	fprintf(out, "\n");
}
