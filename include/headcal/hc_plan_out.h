/* Presenting plans: the JSON form of `headcal plan --json`, the human report, the error plot
 * along an axis and the workspace map. Init only (allocates; PLplot and json-c). */
#ifndef HC_PLAN_OUT_H
#define HC_PLAN_OUT_H

#include <stdio.h>

#include <headcal/hc_plan.h>

#ifdef __cplusplus
extern "C" {
#endif

struct json_object;

/* One station as {"s_m", "elbow", "q": {name: deg|m}, "error_m", ...}. */
struct json_object *hc_station_json(const struct hc_robot *r, const struct hc_station *st);
/* One axis plan as in `headcal plan --json` ("axis", "reachable", "optimum", "equivalent",
 * "equivalent_found", "equivalent_omitted", "worst", "analytic", or "reason" when
 * unreachable). */
struct json_object *hc_axis_plan_json(const struct hc_robot *r, const struct hc_axis_plan *p);

/* The human report of one axis plan. */
void hc_axis_plan_print(FILE *out, const struct hc_robot *r, const struct hc_planner_cfg *cfg,
			const struct hc_axis_plan *p);

/* Plot the error along each planned axis to a PNG or SVG chosen by the file's extension: a
 * SCARA's two elbow branches (elbow -1 dashed over elbow +1, and a note where they coincide),
 * a chain's branches through the optimum, its equivalent stations and the worst point (traced
 * with hc_chain_station); admissible stretches thick, the rest thin grey, optimum, worst point
 * and analytic zeros labelled inside the box, the legend above it. 0 or a negative errno with
 * err set. */
int hc_plan_plot(const char *path, const struct hc_robot *r, const struct hc_planner_cfg *cfg,
		 const struct hc_axis_plan *plans, int nplans, struct hc_error *err);

/* Map of the error along x0 and along y0 over the reachable workspace (the best admissible
 * elbow at each point), to a PNG or SVG. SCARA robots. 0 or a negative errno. DH chains: the
 * error along each axis on that axis (every branch of stations at the measuring height with
 * the end-link axis vertical, docs/planner-chain.md) above the two maps of the plane at that
 * height (the flange's position; the best admissible branch). */
int hc_map_plot(const char *path, const struct hc_robot *r, const struct hc_planner_cfg *cfg,
		int grid, struct hc_error *err);

/* The numbers of the map: the error along axis at each of the n points xy[i] (the end-link
 * axis, base frame, m) of the measuring plane, the least over the admissible branches, NAN
 * where none is; e holds n values, m. 0, or a negative errno with err set (-ENOTSUP: a chain
 * without a first revolute joint about the base z axis). Init only (allocates). */
int hc_map_errors(const struct hc_robot *r, const struct hc_planner_cfg *cfg, enum hc_axis axis,
		  const double (*xy)[2], int n, double *e, struct hc_error *err);

#ifdef __cplusplus
}
#endif
#endif
