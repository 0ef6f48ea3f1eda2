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

/* One curve of the error along the axis: s ascending, error in um (NAN: no pose), and
 * whether each sample is admissible. */
struct curve {
	int n;
	PLFLT s[NSAMPLES], e[NSAMPLES];
	int ok[NSAMPLES];
};

#define MAX_CURVES 6

/* Draw c's admissible runs (thick, colour col, dashed when asked) or its inadmissible runs
 * (thin grey), as polylines so a dash pattern runs on along them. */
static void draw_runs(const struct curve *c, int admissible, int col, int dashed, double width)
{
	static PLFLT x[NSAMPLES], y[NSAMPLES];
	int i, n = 0;

	plcol0(admissible ? col : 6);
	plwidth(admissible ? width : 1.0);
	pllsty(admissible && dashed ? 2 : 1);
	for (i = 0; i <= c->n; i++) {
		int in = i < c->n && !isnan(c->e[i]) && (admissible ? c->ok[i] : 1) &&
			 /* a grey run reaches into its admissible neighbours: no gaps */
			 (admissible || !c->ok[i] || (i > 0 && !c->ok[i - 1]) ||
			  (i + 1 < c->n && !c->ok[i + 1]));
		if (in) {
			x[n] = c->s[i];
			y[n] = c->e[i];
			n++;
			continue;
		}
		if (n > 1)
			plline(n, x, y);
		n = 0;
	}
	pllsty(1);
	plwidth(1.0);
}

/* A point's label inside the box: slid along x so it never leaves it (left-justified at the
 * left edge, right-justified at the right); below a minimum (the curves rise from it) when
 * there is room, above a maximum when there is room. */
static void point_label(double x, double y, double xmin, double xmax, double ymax, int below,
			const char *text)
{
	double just = (x - xmin) / (xmax - xmin);
	int room_above = y + ymax * 0.09 < ymax, room_below = y - ymax * 0.09 > 0;
	double dy = (below && room_below) || !room_above ? -ymax * 0.075 : ymax * 0.045;

	if (just < 0.02)
		just = 0;
	if (just > 0.98)
		just = 1;
	plptex(x, y + dy, 1, 0, just, text);
}

/* Do two curves coincide (within 0.5% of the scale) over a stretch both are admissible on? */
static int coincide(const struct curve *a, const struct curve *b, double emax)
{
	int i, n = 0;

	if (a->n != b->n)
		return 0;
	for (i = 0; i < a->n; i++)
		if (a->ok[i] && b->ok[i] && fabs(a->e[i] - b->e[i]) < 5e-3 * emax &&
		    fabs(a->s[i] - b->s[i]) < 1e-12)
			n++;
	return n > a->n / 50;
}

static void plot_curves(const struct hc_robot *r, const struct hc_planner_cfg *cfg,
			const struct hc_axis_plan *p, const struct curve *c, int nc,
			const char *const *names, double smin, double smax)
{
	static const int colour[MAX_CURVES] = {2, 3, 8, 9, 10, 11};
	double emax = 0, ymax;
	char title[160], label[96];
	int b, i, same = 0;

	for (b = 0; b < nc; b++)
		for (i = 0; i < c[b].n; i++)
			if (c[b].e[i] > emax)
				emax = c[b].e[i];
	if (!(emax > 0))
		emax = 1;
	ymax = emax * 1.12;
	for (b = 1; b < nc; b++)
		same |= coincide(&c[0], &c[b], emax);

	pladv(0);
	plschr(0, 0.72);
	plvpor(0.15, 0.96, 0.13, 0.68); /* the top third: title and legend, off the curves */
	plwind(smin, smax, 0, ymax);
	plcol0(1);
	plbox("bcnst", 0, 0, "bcnstv", 0, 0);
	snprintf(title, sizeof(title), "%s: error along %s0 (%s metric)", r->name,
		 hc_axis_name(p->axis), hc_metric_name(cfg->metric));
	snprintf(label, sizeof(label), "end-link axis on %s0, s [m]", hc_axis_name(p->axis));
	pllab(label, "error along the axis [#gmm]", "");
	plschr(0, 0.85);
	plmtex("t", 9.2, 0.5, 0.5, title);
	plschr(0, 0.72);

	/* inadmissible first, then the branches, the first solid and wide, the others dashed
	 * and narrower on top: where they coincide both stay visible */
	for (b = 0; b < nc; b++)
		draw_runs(&c[b], 0, 0, 0, 1.0);
	for (b = 0; b < nc; b++)
		draw_runs(&c[b], 1, colour[b], b > 0, b == 0 ? 5.0 : 2.5);

	if (p->has_analytic) {
		plcol0(7);
		plssym(0, 1.4);
		for (i = 0; i < p->n_zeros; i++) {
			PLFLT zx[2] = {p->zeros[i], -p->zeros[i]}, zy[2] = {0, 0};
			plpoin(2, zx, zy, 5);
		}
	}
	if (p->reachable) {
		PLFLT x = p->optimum.s, y = p->optimum.error * 1e6;
		plssym(0, 1.6);
		plcol0(4);
		plpoin(1, &x, &y, 17);
		snprintf(label, sizeof(label), "optimum %.6f m: %.3f #gmm", p->optimum.s, y);
		point_label(x, y, smin, smax, ymax, 1, label);
		x = p->worst.s;
		y = p->worst.error * 1e6;
		plcol0(5);
		plpoin(1, &x, &y, 17);
		snprintf(label, sizeof(label), "worst %.5f m: %.2f #gmm", p->worst.s, y);
		point_label(x, y, smin, smax, ymax, 0, label);
		plssym(0, 1.0);
	}

	/* the legend, above the box */
	{
		PLINT opt[MAX_CURVES + 4], tcol[MAX_CURVES + 4], lcol[MAX_CURVES + 4];
		PLINT lsty[MAX_CURVES + 4], scol[MAX_CURVES + 4], snum[MAX_CURVES + 4];
		PLFLT lw[MAX_CURVES + 4], ssc[MAX_CURVES + 4], lgw, lgh;
		const char *text[MAX_CURVES + 4], *sym[MAX_CURVES + 4];
		static char sametext[96];
		int n = 0;

		if (same && nc > 1)
			snprintf(sametext, sizeof(sametext), "%s dashed on %s: they coincide there",
				 names[1], names[0]);
		for (b = 0; b < nc; b++, n++) {
			opt[n] = PL_LEGEND_LINE;
			text[n] = names[b];
			lcol[n] = colour[b];
			lsty[n] = b > 0 ? 2 : 1;
			lw[n] = b == 0 ? 5.0 : 2.5;
		}
		opt[n] = PL_LEGEND_LINE, text[n] = "outside limits or margins", lcol[n] = 6;
		lsty[n] = 1, lw[n] = 1.0, n++;
		opt[n] = PL_LEGEND_SYMBOL, text[n] = "optimum", scol[n] = 4, snum[n] = 1;
		sym[n] = "#(850)", ssc[n] = 1.4, n++;
		opt[n] = PL_LEGEND_SYMBOL, text[n] = "worst admissible", scol[n] = 5, snum[n] = 1;
		sym[n] = "#(850)", ssc[n] = 1.4, n++;
		if (p->has_analytic) {
			opt[n] = PL_LEGEND_SYMBOL, text[n] = "analytic zeros", scol[n] = 7;
			snum[n] = 1, sym[n] = "#(227)", ssc[n] = 1.4, n++;
		}
		for (i = 0; i < n; i++) {
			tcol[i] = 1;
			if (opt[i] == PL_LEGEND_LINE)
				scol[i] = 1, snum[i] = 0, sym[i] = "", ssc[i] = 1;
			else
				lcol[i] = 1, lsty[i] = 1, lw[i] = 1;
		}
		plcol0(1);
		/* one column: the branches and what is inadmissible; another: the points */
		pllegend(&lgw, &lgh, PL_LEGEND_NONE, PL_POSITION_TOP | PL_POSITION_OUTSIDE, 0.0,
			 0.07, 0.06, 0, 0, 1, (n + 1) / 2, 2, n, opt, 0.6, 0.85, 1.9, 0.0, tcol,
			 text, NULL, NULL, NULL, NULL, lcol, lsty, lw, scol, ssc, snum, sym);
		if (same && nc > 1) {
			/* say so where the eye looks for the missing branch */
			plcol0(3);
			plmtex("t", 0.7, 0.5, 0.5, sametext);
		}
	}
}

static void scara_curves(const struct hc_robot *r, const struct hc_planner_cfg *cfg,
			 const struct hc_axis_plan *p, struct curve *c)
{
	const double reach = r->l2 + r->l3;
	int b, i;

	for (b = 0; b < 2; b++) {
		int elbow = b == 0 ? 1 : -1;
		c[b].n = NSAMPLES;
		for (i = 0; i < NSAMPLES; i++) {
			struct hc_station st;
			char why[HC_PLAN_TEXT_MAX];
			int adm = 0;
			c[b].s[i] = -reach + 2 * reach * i / (NSAMPLES - 1);
			if (hc_scara_station(r, cfg, p->axis, c[b].s[i], elbow, &st, &adm, why,
					     sizeof(why)) < 0) {
				c[b].e[i] = NAN;
				c[b].ok[i] = 0;
				continue;
			}
			c[b].e[i] = st.error * 1e6;
			c[b].ok[i] = adm;
		}
	}
}

/* A chain's branch through a station: the poses hc_chain_station reaches from it, stepping
 * along the axis both ways until the branch ends. */
static void chain_curve(const struct hc_robot *r, const struct hc_planner_cfg *cfg,
			enum hc_axis axis, const struct hc_station *seed, double ds, int steps,
			struct curve *c)
{
	static PLFLT s[2][NSAMPLES], e[2][NSAMPLES];
	static int ok[2][NSAMPLES];
	int n[2] = {0, 0}, d, k, i;

	for (d = 0; d < 2; d++) {
		double q[HC_MAX_JOINTS];
		memcpy(q, seed->q, sizeof(q));
		for (k = 1; k <= steps && n[d] < NSAMPLES / 2; k++) {
			struct hc_station st;
			int adm = 0;
			double sk = seed->s + (d ? -ds : ds) * k;
			if (hc_chain_station(r, cfg, axis, sk, q, &st, &adm, NULL, 0) < 0)
				break;
			memcpy(q, st.q, sizeof(q));
			s[d][n[d]] = sk;
			e[d][n[d]] = st.error * 1e6;
			ok[d][n[d]] = adm;
			n[d]++;
		}
	}
	c->n = 0;
	for (i = n[1] - 1; i >= 0; i--, c->n++)
		c->s[c->n] = s[1][i], c->e[c->n] = e[1][i], c->ok[c->n] = ok[1][i];
	c->s[c->n] = seed->s, c->e[c->n] = seed->error * 1e6, c->ok[c->n] = 1, c->n++;
	for (i = 0; i < n[0]; i++, c->n++)
		c->s[c->n] = s[0][i], c->e[c->n] = e[0][i], c->ok[c->n] = ok[0][i];
}

static void plot_axis(const struct hc_robot *r, const struct hc_planner_cfg *cfg,
		      const struct hc_axis_plan *p)
{
	static struct curve c[MAX_CURVES];
	static const char *const elbows[] = {"elbow +1", "elbow -1"};
	static char names[MAX_CURVES][64];
	const char *np[MAX_CURVES] = {NULL};
	double smin = 0, smax = 0, reach = 0;
	int nc = 0, i, j;

	if (r->kind == HC_KIN_SCARA) {
		reach = r->l2 + r->l3;
		scara_curves(r, cfg, p, c);
		plot_curves(r, cfg, p, c, 2, elbows, -reach, reach);
		return;
	}
	/* a chain: one branch through the optimum, one through each equivalent station on
	 * another branch, one through the worst point */
	for (j = 0; j < r->n_joints; j++)
		reach += fabs(r->joint[j].a) + fabs(r->joint[j].d);
	if (!p->reachable) {
		plot_curves(r, cfg, p, c, 0, np, -reach, reach);
		return;
	}
	for (i = -1; i <= p->n_equivalent && nc < MAX_CURVES; i++) {
		const struct hc_station *st = i < 0		    ? &p->optimum
					      : i < p->n_equivalent ? &p->equivalent[i]
								    : &p->worst;
		int k, seen = 0;
		for (k = 0; k < nc && !seen; k++) {
			/* already on a traced branch: that branch passes through it */
			int m;
			for (m = 0; m < c[k].n; m++)
				if (fabs(c[k].s[m] - st->s) < 1e-3 &&
				    fabs(c[k].e[m] - st->error * 1e6) < 1e-2)
					seen = 1;
		}
		if (seen)
			continue;
		chain_curve(r, cfg, p->axis, st, reach / 300, 300, &c[nc]);
		snprintf(names[nc], sizeof(names[nc]), "through s = %+.3f m", st->s);
		np[nc] = names[nc];
		nc++;
	}
	for (i = 0; i < nc; i++)
		for (j = 0; j < c[i].n; j++) {
			if (c[i].s[j] < smin)
				smin = c[i].s[j];
			if (c[i].s[j] > smax)
				smax = c[i].s[j];
		}
	smin -= 0.02 * (smax - smin);
	smax += 0.02 * (smax - smin);
	plot_curves(r, cfg, p, c, nc, np, smin, smax);
}

int hc_plan_plot(const char *path, const struct hc_robot *r, const struct hc_planner_cfg *cfg,
		 const struct hc_axis_plan *plans, int nplans, struct hc_error *err)
{
	const char *dev;
	int i, rc;

	rc = device_for(path, &dev, err);
	if (rc < 0)
		return rc;
	begin(dev, path, nplans);
	plscol0(8, 23, 190, 207); /* further chain branches */
	plscol0(9, 140, 86, 75);
	plscol0(10, 227, 119, 194);
	plscol0(11, 127, 127, 127);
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
