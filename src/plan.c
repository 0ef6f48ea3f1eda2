/* hc_plan_axis: the planner for either kinematics kind. */
#include <errno.h>
#include <stddef.h>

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
