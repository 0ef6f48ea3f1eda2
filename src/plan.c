/* hc_plan_axis: the planner for either kinematics kind. */
#include <errno.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <headcal/hc_plan.h>

int hc_plan_axis(const struct hc_robot *r, const struct hc_planner_cfg *cfg, enum hc_axis axis,
		 struct hc_axis_plan *out, struct hc_error *err)
{
	if (!r || !cfg || !out)
		return hc_error_set(err, -EINVAL, "planner: missing robot, settings or result");
	if (axis != HC_AXIS_X && axis != HC_AXIS_Y)
		return hc_error_set(err, -EINVAL, "planner: axis must be x or y");
	switch (r->kind) {
	case HC_KIN_SCARA:
		return hc_plan_scara(r, cfg, axis, out, err);
	case HC_KIN_DH:
		return hc_plan_chain(r, cfg, axis, out, err);
	}
	return hc_error_set(err, -EINVAL, "planner: unknown kinematics kind %d", (int)r->kind);
}

int hc_approach_pose(const struct hc_robot *r, const struct hc_planner_cfg *pc, enum hc_axis axis,
		     const struct hc_station *station, double approach_m, double *q, char *why,
		     size_t len)
{
	struct hc_station st;
	double sgn = station->s < 0 ? -1 : 1;
	double s_app = station->s - sgn * approach_m;
	char sub[HC_PLAN_TEXT_MAX] = "";
	int adm = 0, rc;

	memcpy(q, station->q, sizeof(station->q));
	if (approach_m == 0)
		return 0;
	/* the same branch as the station, backed off along the sensor axis: a SCARA's elbow, a
	 * chain's pose continued from the station's */
	if (r->kind == HC_KIN_SCARA)
		rc = hc_scara_station(r, pc, axis, s_app, station->elbow, &st, &adm, sub,
				      sizeof(sub));
	else
		rc = hc_chain_station(r, pc, axis, s_app, station->q, &st, &adm, sub, sizeof(sub));
	if (rc < 0 || !adm) {
		snprintf(why, len,
			 "the approach pose %.1f mm from the station is not admissible: %s",
			 approach_m * 1e3, sub[0] ? sub : strerror(-rc));
		return rc < 0 ? rc : -EDOM;
	}
	memcpy(q, st.q, sizeof(st.q));
	/* the end link keeps the station's angle while approaching */
	q[r->n_joints - 1] = station->q[r->n_joints - 1];
	return 0;
}
