/* The plan's pictures (PLplot, PNG or SVG), for a SCARA: the error along each axis on both
 * elbow branches with the optimum, the worst point and what is inadmissible, and the workspace
 * map of the axis error. */
#include <headcal/hc_kin.h>
#include <headcal/hc_plan_out.h>

#include <errno.h>
#include <math.h>
#include <plplot/plplot.h>
#include <stdlib.h>
#include <string.h>

#define NSAMPLES 1201

static int device_for(const char *path, const char **dev, struct hc_error *err)
{
	const char *dot = strrchr(path, '.');

	if (dot && !strcasecmp(dot, ".png"))
		*dev = "pngcairo";
	else if (dot && !strcasecmp(dot, ".svg"))
		*dev = "svgcairo";
	else
		return hc_error_set(err, -EINVAL, "%s: plot file must end in .png or .svg", path);
	return 0;
}

static void begin(const char *dev, const char *path, int nsub)
{
	plsdev(dev);
	plsfnam(path);
	plsetopt("geometry", nsub > 1 ? "1400x560" : "900x560");
	plscol0(0, 255, 255, 255); /* background */
	plscol0(1, 0, 0, 0);	   /* axes, labels */
	plscol0(2, 31, 119, 180);  /* elbow +1 */
	plscol0(3, 214, 39, 40);   /* elbow -1 */
	plscol0(4, 44, 160, 44);   /* optimum */
	plscol0(5, 148, 103, 189); /* worst */
	plscol0(6, 170, 170, 170); /* inadmissible */
	plscol0(7, 255, 127, 14);  /* zeros */
	plstar(nsub, 1);
}

static void plot_axis(const struct hc_robot *r, const struct hc_planner_cfg *cfg,
		      const struct hc_axis_plan *p)
{
	static PLFLT s[NSAMPLES], e[2][NSAMPLES];
	static int ok[2][NSAMPLES];
	const double reach = r->l2 + r->l3;
	double emax = 0;
	char title[128], label[64];
	int b, i;

	for (b = 0; b < 2; b++) {
		int elbow = b == 0 ? 1 : -1;
		for (i = 0; i < NSAMPLES; i++) {
			struct hc_station st;
			char why[HC_PLAN_TEXT_MAX];
			int adm = 0;
			s[i] = -reach + 2 * reach * i / (NSAMPLES - 1);
			if (hc_scara_station(r, cfg, p->axis, s[i], elbow, &st, &adm, why,
					     sizeof(why)) < 0) {
				e[b][i] = NAN;
				ok[b][i] = 0;
				continue;
			}
			e[b][i] = st.error * 1e6;
			ok[b][i] = adm;
			if (e[b][i] > emax)
				emax = e[b][i];
		}
	}
	if (!(emax > 0))
		emax = 1;
	plcol0(1);
	plenv(-reach, reach, 0, emax * 1.8, 0, 0);
	snprintf(title, sizeof(title), "%s: error along %s0 (%s metric)", r->name,
		 hc_axis_name(p->axis), hc_metric_name(cfg->metric));
	snprintf(label, sizeof(label), "end-link axis on %s0, s [m]", hc_axis_name(p->axis));
	pllab(label, "error along the axis [#gmm]", title);
	for (b = 0; b < 2; b++) {
		/* whole branch thin and grey, admissible stretches thick in the branch colour */
		for (i = 1; i < NSAMPLES; i++) {
			if (isnan(e[b][i - 1]) || isnan(e[b][i]))
				continue;
			int adm = ok[b][i - 1] && ok[b][i];
			plcol0(adm ? 2 + b : 6);
			plwidth(adm ? 3.0 : 1.0);
			pljoin(s[i - 1], e[b][i - 1], s[i], e[b][i]);
		}
	}
	plwidth(1.0);
	if (p->reachable) {
		PLFLT x = p->optimum.s, y = p->optimum.error * 1e6;
		plcol0(4);
		plssym(0, 2.0);
		plpoin(1, &x, &y, 17);
		snprintf(label, sizeof(label), " optimum %.6f m, %.3f #gmm", p->optimum.s, y);
		plptex(x, y + emax * 0.05, 1, 0, x > 0 ? 1.0 : 0.0, label);
		x = p->worst.s;
		y = p->worst.error * 1e6;
		plcol0(5);
		plpoin(1, &x, &y, 17);
		snprintf(label, sizeof(label), "worst %.5f m, %.2f #gmm", p->worst.s, y);
		plptex(x, y + emax * 0.05, 1, 0, 0.5, label);
	}
	if (p->has_analytic) {
		plcol0(7);
		for (i = 0; i < p->n_zeros; i++) {
			PLFLT zx[2] = {p->zeros[i], -p->zeros[i]}, zy[2] = {0, 0};
			plpoin(2, zx, zy, 5);
		}
	}
	plcol0(2);
	plmtex("t", -1.5, 0.02, 0.0, "elbow +1");
	plcol0(3);
	plmtex("t", -3.0, 0.02, 0.0, "elbow -1");
	plcol0(6);
	plmtex("t", -4.5, 0.02, 0.0, "grey: outside limits or margins");
	plcol0(7);
	plmtex("t", -6.0, 0.02, 0.0, "x: analytic zeros");
}

int hc_plan_plot(const char *path, const struct hc_robot *r, const struct hc_planner_cfg *cfg,
		 const struct hc_axis_plan *plans, int nplans, struct hc_error *err)
{
	const char *dev;
	int i, rc;

	if (r->kind != HC_KIN_SCARA)
		return hc_error_set(
		    err, -ENOTSUP,
		    "%s: plots of the error along an axis are drawn for scara robots "
		    "(use --json for a dh chain)",
		    path);
	rc = device_for(path, &dev, err);
	if (rc < 0)
		return rc;
	begin(dev, path, nplans);
	for (i = 0; i < nplans; i++)
		plot_axis(r, cfg, &plans[i]);
	plend();
	return 0;
}

/* Error along a at (x, y), the least over the admissible elbow branches; NAN if none. */
static double map_error(const struct hc_robot *r, const struct hc_planner_cfg *cfg, double x,
			double y, const double a[3])
{
	double best = NAN;
	int elbow;

	for (elbow = 1; elbow >= -1; elbow -= 2) {
		double q[4] = {cfg->height, 0, 0, 0}, J[12];
		double q23[2], e;
		if (hc_scara_ik(r, x, y, elbow, q23) < 0)
			continue;
		q[1] = q23[0];
		q[2] = q23[1];
		if (!hc_joint_admissible(&r->joint[HC_Q2], q[1], 1e-9) ||
		    !hc_joint_admissible(&r->joint[HC_Q3], q[2], 1e-9) ||
		    fabs(sin(q[2])) < sin(cfg->singularity_margin))
			continue;
		hc_scara_jacobian(r, q, (const double[3]){0, 0, 0}, J);
		e = hc_axis_error(r, J, a, cfg->metric);
		if (isnan(best) || e < best)
			best = e;
	}
	return best;
}

int hc_map_plot(const char *path, const struct hc_robot *r, const struct hc_planner_cfg *cfg,
		int grid, struct hc_error *err)
{
	const double reach = r->l2 + r->l3;
	const double axes[2][3] = {{1, 0, 0}, {0, 1, 0}};
	const char *dev;
	PLFLT **z = NULL;
	double zmax = 0;
	int rc, k, i, j;

	if (r->kind != HC_KIN_SCARA)
		return hc_error_set(err, -ENOTSUP,
				    "%s: the workspace map is drawn for scara robots", path);
	rc = device_for(path, &dev, err);
	if (rc < 0)
		return rc;
	plAlloc2dGrid(&z, grid, grid);
	if (!z)
		return hc_error_set(err, -ENOMEM, "out of memory");
	begin(dev, path, 2);
	{
		/* viridis anchors: perceptually even, readable in grey */
		PLFLT pos[] = {0, 0.25, 0.5, 0.75, 1};
		PLFLT rr[] = {0.267, 0.229, 0.128, 0.369, 0.993};
		PLFLT gg[] = {0.005, 0.322, 0.567, 0.789, 0.906};
		PLFLT bb[] = {0.329, 0.546, 0.551, 0.383, 0.144};
		plscmap1n(256);
		plscmap1l(1, 5, pos, rr, gg, bb, NULL);
	}
	for (k = 0; k < 2; k++) {
		char title[128];
		zmax = 0;
		for (i = 0; i < grid; i++)
			for (j = 0; j < grid; j++) {
				double x = -reach + 2 * reach * (i + 0.5) / grid;
				double y = -reach + 2 * reach * (j + 0.5) / grid;
				double e = map_error(r, cfg, x, y, axes[k]) * 1e6;
				z[i][j] = isnan(e) ? 1e30 : e;
				if (!isnan(e) && e > zmax)
					zmax = e;
			}
		if (!(zmax > 0))
			zmax = 1;
		plcol0(1);
		pladv(0);
		plvpor(0.14, 0.78, 0.14, 0.9);
		plwind(-reach, reach, -reach, reach);
		plbox("bcnst", 0, 0, "bcnstv", 0, 0);
		snprintf(title, sizeof(title), "%s: error along %s0 [#gmm], best elbow", r->name,
			 k == 0 ? "x" : "y");
		pllab("x0 [m]", "y0 [m]", title);
		/* unreachable cells (1e30) lie above zmax and are left blank */
		plimagefr((PLFLT_MATRIX)z, grid, grid, -reach, reach, -reach, reach, 0, zmax, 0,
			  zmax, NULL, NULL);
		{
			PLFLT cw, ch, vals[] = {0, zmax}, ticks[] = {0};
			PLINT nvals[] = {2}, subticks[] = {0};
			PLINT lopt[] = {PL_COLORBAR_LABEL_BOTTOM};
			const char *lab[] = {"#gmm"};
			const char *aopt[] = {"bcvtm"};
			const PLFLT *vv[] = {vals};

			plcol0(1);
			plcolorbar(&cw, &ch, PL_COLORBAR_GRADIENT, PL_POSITION_RIGHT, 0.02, 0, 0.04,
				   0.8, 0, 1, 0, 0, 0, 0, 0, 1, lopt, lab, 1, aopt, ticks, subticks,
				   nvals, (PLFLT_MATRIX)vv);
		}
	}
	plend();
	plFree2dGrid(z, grid, grid);
	return 0;
}
