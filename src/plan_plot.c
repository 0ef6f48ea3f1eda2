/* The plan's pictures (PLplot, PNG or SVG), for a SCARA: the error along each axis on both
 * elbow branches with the optimum, the worst point and what is inadmissible, and the workspace
 * map of the axis error. */
#include <headcal/hc_kin.h>
#include <headcal/hc_plan.h>
#include <headcal/hc_plan_out.h>

#include <errno.h>
#include <math.h>
#include <plplot/plplot.h>
#include <stdint.h>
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

/* A legend's entries: lines (a branch, what is inadmissible) or symbols (the points). */
#define LEGEND_MAX (MAX_CURVES + 4)
struct legend {
	int n;
	PLINT opt[LEGEND_MAX], tcol[LEGEND_MAX], lcol[LEGEND_MAX], lsty[LEGEND_MAX];
	PLINT scol[LEGEND_MAX], snum[LEGEND_MAX];
	PLFLT lw[LEGEND_MAX], ssc[LEGEND_MAX];
	const char *text[LEGEND_MAX], *sym[LEGEND_MAX];
};

static void legend_line(struct legend *l, const char *text, int col, int style, double width)
{
	int i = l->n++;

	l->opt[i] = PL_LEGEND_LINE, l->text[i] = text, l->tcol[i] = 1;
	l->lcol[i] = col, l->lsty[i] = style, l->lw[i] = width;
	l->scol[i] = 1, l->snum[i] = 0, l->sym[i] = "", l->ssc[i] = 1;
}

static void legend_symbol(struct legend *l, const char *text, int col, const char *sym)
{
	int i = l->n++;

	l->opt[i] = PL_LEGEND_SYMBOL, l->text[i] = text, l->tcol[i] = 1;
	l->lcol[i] = 1, l->lsty[i] = 1, l->lw[i] = 1;
	l->scol[i] = col, l->snum[i] = 1, l->sym[i] = sym, l->ssc[i] = 1.4;
}

#define LEGEND_ROWS  4	  /* rows of full-size text the band between title and box holds */
#define LEGEND_GAP   0.03 /* between the two legends, a fraction of the box's width */
#define LEGEND_LIFT  0.07 /* from the box's top to the legends' lowest row */
#define LEGEND_SCALE 0.85 /* full-size legend text */
#define PLOT_SCALE   0.72 /* the plot's own text (plot_curves) */

/* Draw l with its top-left (side < 0) or top-right (side > 0) corner at the box's edge, top at
 * LEGEND_LIFT + top above the box, its text at scale (its rows and gaps shrink with it); ink 0
 * draws it in the background colour, on a subpage where nothing is drawn yet: only its size
 * (*w, *h, fractions of the box) is wanted. */
static void legend_draw(const struct legend *l, int side, int ncol, double scale, double top,
			int ink, PLFLT *w, PLFLT *h)
{
	PLINT tcol[LEGEND_MAX], lcol[LEGEND_MAX], scol[LEGEND_MAX];
	int i;

	for (i = 0; i < l->n; i++) {
		tcol[i] = ink ? l->tcol[i] : 0;
		lcol[i] = ink ? l->lcol[i] : 0;
		scol[i] = ink ? l->scol[i] : 0;
	}
	plcol0(ink ? 1 : 0);
	plschr(0, PLOT_SCALE * scale / LEGEND_SCALE); /* pllegend's rows and gaps */
	pllegend(w, h, PL_LEGEND_NONE,
		 PL_POSITION_TOP | PL_POSITION_INSIDE | PL_POSITION_VIEWPORT |
		     (side < 0 ? PL_POSITION_LEFT : PL_POSITION_RIGHT),
		 0.0, -(LEGEND_LIFT + top), 0.06, 0, 0, 1, (l->n + ncol - 1) / ncol, ncol, l->n,
		 l->opt, 0.6, scale, 1.9, 0.0, tcol, l->text, NULL, NULL, NULL, NULL, lcol, l->lsty,
		 l->lw, scol, l->ssc, l->snum, l->sym);
	plschr(0, PLOT_SCALE);
	plcol0(1);
}

/* The legend above the box: the lines at its left edge, the points at its right, both inside
 * the box's width so that no text runs off the figure (an arm's three branches once pushed
 * "outside limits or margins" past the right edge). Measured first (PLplot gives a legend's
 * size only by drawing it, here in the background colour): full-size text in one column of
 * lines, or more, then smaller text (which takes more rows), until both fit side by side in
 * the band above the box. Call it before anything else is drawn on the subpage. */
static void legends_above(const struct legend *lines, const struct legend *points)
{
	PLFLT wl = 0, hl = 0, wp = 0, hp = 0;
	double scale;
	int ncol = 1;

	for (scale = LEGEND_SCALE; scale > 0.4; scale -= 0.05) {
		for (ncol = 1; ncol <= 3; ncol++) {
			int rows = (lines->n + ncol - 1) / ncol;
			if (points->n > rows)
				rows = points->n;
			if (rows * scale > LEGEND_ROWS * LEGEND_SCALE + 1e-9)
				continue;
			legend_draw(lines, -1, ncol, scale, 0, 0, &wl, &hl);
			legend_draw(points, 1, 1, scale, 0, 0, &wp, &hp);
			if (wl + wp + LEGEND_GAP <= 1.0)
				goto fits;
		}
	}
	scale += 0.05; /* nothing fitted: the smallest text tried, three columns */
	ncol = 3;
fits : {
	double top = hl > hp ? hl : hp;
	legend_draw(lines, -1, ncol, scale, top, 1, &wl, &hl);
	legend_draw(points, 1, 1, scale, top, 1, &wp, &hp);
}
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
	plschr(0, PLOT_SCALE);
	plvpor(0.15, 0.96, 0.13, 0.68); /* the top third: title and legend, off the curves */
	plwind(smin, smax, 0, ymax);
	/* the legend, above the box */
	{
		struct legend lines = {0}, points = {0};
		static char sametext[96];

		if (same && nc > 1)
			snprintf(sametext, sizeof(sametext), "%s dashed on %s: they coincide there",
				 names[1], names[0]);
		for (b = 0; b < nc; b++)
			legend_line(&lines, names[b], colour[b], b > 0 ? 2 : 1, b == 0 ? 5.0 : 2.5);
		legend_line(&lines, "outside limits or margins", 6, 1, 1.0);
		legend_symbol(&points, "optimum", 4, "#(850)");
		legend_symbol(&points, "worst admissible", 5, "#(850)");
		if (p->has_analytic)
			legend_symbol(&points, "analytic zeros", 7, "#(227)");
		legends_above(&lines, &points);
		if (same && nc > 1) {
			/* say so where the eye looks for the missing branch */
			plcol0(3);
			plmtex("t", 0.7, 0.5, 0.5, sametext);
		}
	}
	plcol0(1);
	plbox("bcnst", 0, 0, "bcnstv", 0, 0);
	snprintf(title, sizeof(title), "%s: error along %s0 (%s metric)", r->name,
		 hc_axis_name(p->axis), hc_metric_name(cfg->metric));
	snprintf(label, sizeof(label), "end-link axis on %s0, s [m]", hc_axis_name(p->axis));
	pllab(label, "error along the axis [#gmm]", "");
	plschr(0, 0.85);
	plmtex("t", 9.2, 0.5, 0.5, title);
	plschr(0, PLOT_SCALE);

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

/* --- The map of a DH chain. The stations at the measuring height with the end-link axis
 * vertical are found along the x0 axis by walking every branch with hc_chain_station; a chain's
 * first revolute joint turns the whole arm about the base z axis (standard DH: joint 1 turns
 * about z0; only prismatic joints along z0 may come first), so turning it by phi carries the
 * pose at s on x0 to the point (s cos phi, s sin phi) of the plane, its flange Jacobian turned by
 * phi: the error along a there is the error along Rz(-phi) a at s. A point is admissible when
 * the pose at s is (every limit and margin but the waist's) and the turned waist angle is
 * inside the waist's limits. --- */

#define MAP_MAX_CURVES	16
#define MAP_MAX_SAMPLES 1500

struct map_curve {
	int n;
	double s[MAP_MAX_SAMPLES];
	double q[MAP_MAX_SAMPLES][HC_MAX_JOINTS];
	double J[MAP_MAX_SAMPLES][3 * HC_MAX_JOINTS]; /* the measuring point's Jacobian */
	unsigned char adm[MAP_MAX_SAMPLES];	      /* every limit and margin but the waist's */
};

struct chain_map {
	struct hc_robot free_waist; /* the waist unlimited: the walk is not cut by its limits */
	int waist;		    /* the joint that turns the arm about z0 */
	double sgn;		    /* +1: it turns the arm counter-clockwise seen from above */
	int n_curves;
	struct map_curve c[MAP_MAX_CURVES];
	double smax; /* largest |s| reached */
};

/* The waist: the first revolute joint, its axis the base z line at random poses (prismatic
 * joints before it slide along z0). -1 when the chain has none. */
static int find_waist(const struct hc_robot *r, double *sgn)
{
	double z[3 * (HC_MAX_JOINTS + 1)], o[3 * (HC_MAX_JOINTS + 1)], q[HC_MAX_JOINTS];
	int k, t, j;

	for (k = 0; k < r->n_joints && r->joint[k].type != HC_JOINT_REVOLUTE; k++)
		;
	if (k == r->n_joints)
		return -1;
	for (t = 0; t < 5; t++) {
		for (j = 0; j < r->n_joints; j++)
			q[j] = 0.37 * (t + 1) * (j + 1) - 1.1 * t;
		hc_dh_axes(r, q, z, o);
		if (fabs(z[3 * k]) > 1e-9 || fabs(z[3 * k + 1]) > 1e-9 || fabs(o[3 * k]) > 1e-9 ||
		    fabs(o[3 * k + 1]) > 1e-9)
			return -1;
		for (j = 0; j < k; j++)
			if (fabs(z[3 * j]) > 1e-9 || fabs(z[3 * j + 1]) > 1e-9)
				return -1;
	}
	*sgn = z[3 * k + 2] > 0 ? 1.0 : -1.0;
	return k;
}

static void curve_add(struct chain_map *m, struct map_curve *c, const struct hc_station *st,
		      int adm)
{
	if (c->n >= MAP_MAX_SAMPLES)
		return;
	c->s[c->n] = st->s;
	memcpy(c->q[c->n], st->q, sizeof(c->q[0]));
	hc_robot_axis_point_jacobian(&m->free_waist, st->q, c->J[c->n]);
	c->adm[c->n] = (unsigned char)adm;
	if (fabs(st->s) > m->smax)
		m->smax = fabs(st->s);
	c->n++;
}

/* Walk the branch of seed along x0 in steps of h both ways until it ends, into a curve sorted
 * by s. */
static void walk_curve(struct chain_map *m, const struct hc_planner_cfg *cfg,
		       const struct hc_station *seed, double h, struct map_curve *c)
{
	static struct hc_station back[MAP_MAX_SAMPLES / 2];
	struct hc_station cur = *seed, st;
	int nb = 0, i, adm;

	/* backwards first, kept aside, then reversed in */
	while (nb < MAP_MAX_SAMPLES / 2 - 1 &&
	       hc_chain_station(&m->free_waist, cfg, HC_AXIS_X, cur.s - h, cur.q, &st, &adm, NULL,
				0) == 0) {
		back[nb++] = st;
		cur = st;
	}
	c->n = 0;
	for (i = nb - 1; i >= 0; i--) {
		char why[8];
		int a = 0;
		hc_chain_station(&m->free_waist, cfg, HC_AXIS_X, back[i].s, back[i].q, &st, &a, why,
				 sizeof(why));
		curve_add(m, c, &back[i], a);
	}
	if (hc_chain_station(&m->free_waist, cfg, HC_AXIS_X, seed->s, seed->q, &st, &adm, NULL,
			     0) == 0)
		curve_add(m, c, &st, adm);
	cur = *seed;
	while (c->n < MAP_MAX_SAMPLES && hc_chain_station(&m->free_waist, cfg, HC_AXIS_X, cur.s + h,
							  cur.q, &st, &adm, NULL, 0) == 0) {
		curve_add(m, c, &st, adm);
		cur = st;
	}
}

/* Is the pose at s on some curve already (the same branch walked from another seed)? */
static int on_known_curve(const struct chain_map *m, const struct hc_robot *r,
			  const struct hc_station *st)
{
	int k, i, j;

	for (k = 0; k < m->n_curves; k++)
		for (i = 0; i < m->c[k].n; i++) {
			int same = fabs(m->c[k].s[i] - st->s) < 1e-3;
			for (j = 0; same && j < r->n_joints - 1; j++) {
				double d = m->c[k].q[i][j] - st->q[j];
				if (r->joint[j].type == HC_JOINT_REVOLUTE)
					d = remainder(d, 2 * M_PI);
				same = fabs(d) < 2e-2;
			}
			if (same)
				return 1;
		}
	return 0;
}

static int chain_map_build(struct chain_map *m, const struct hc_robot *r,
			   const struct hc_planner_cfg *cfg, struct hc_error *err)
{
	struct hc_axis_plan *p = calloc(1, sizeof(*p));
	struct hc_station seeds[HC_PLAN_MAX_EQUIV + 2 + 32];
	double reach = 0, h;
	int ns = 0, i, j, rc;
	uint64_t x = 0x9e3779b97f4a7c15ULL;

	if (!p)
		return hc_error_set(err, -ENOMEM, "out of memory");
	memset(m, 0, sizeof(*m));
	m->waist = find_waist(r, &m->sgn);
	if (m->waist < 0) {
		free(p);
		return hc_error_set(err, -ENOTSUP,
				    "the map of a dh chain needs a first revolute joint that turns "
				    "the arm about the base z axis");
	}
	m->free_waist = *r;
	m->free_waist.joint[m->waist].min = -INFINITY;
	m->free_waist.joint[m->waist].max = INFINITY;
	for (j = 0; j < r->n_joints; j++)
		reach += fabs(r->joint[j].a) + fabs(r->joint[j].d);
	h = reach / 600;
	/* seeds: the planner's stations of x0, then poses found from pseudo-random joints */
	rc = hc_plan_chain(&m->free_waist, cfg, HC_AXIS_X, p, err);
	if (rc == 0 && p->reachable) {
		for (i = 0; i < p->n_equivalent; i++)
			seeds[ns++] = p->equivalent[i];
		seeds[ns++] = p->worst;
	}
	free(p);
	for (i = 0; i < 32; i++) {
		double q[HC_MAX_JOINTS], fl[3];
		int adm;
		for (j = 0; j < r->n_joints; j++) {
			const struct hc_joint *jj = &r->joint[j];
			double lo = isfinite(jj->min) ? jj->min : -M_PI;
			double hi = isfinite(jj->max) ? jj->max : M_PI;
			x ^= x << 13, x ^= x >> 7, x ^= x << 17;
			q[j] = lo + (hi - lo) * (double)(x >> 11) / 9007199254740992.0;
		}
		hc_robot_flange(r, q, fl);
		if (hc_chain_station(&m->free_waist, cfg, HC_AXIS_X, fabs(fl[0]) + fabs(fl[1]), q,
				     &seeds[ns], &adm, NULL, 0) == 0)
			ns++;
	}
	for (i = 0; i < ns && m->n_curves < MAP_MAX_CURVES; i++) {
		if (on_known_curve(m, r, &seeds[i]))
			continue;
		walk_curve(m, cfg, &seeds[i], h, &m->c[m->n_curves]);
		if (m->c[m->n_curves].n > 1)
			m->n_curves++;
	}
	if (m->n_curves == 0)
		return hc_error_set(err, -EDOM,
				    "no pose puts the flange on the x0 axis at the measuring "
				    "height with the end-link axis vertical");
	return 0;
}

/* The error along the base direction a at the point (rho cos phi, rho sin phi) from curve c's
 * sample nearest s = sign * rho, the arm turned by the waist; NAN when not admissible. */
static double chain_cell(const struct chain_map *m, const struct hc_robot *r,
			 const struct hc_planner_cfg *cfg, const struct map_curve *c, double s,
			 double phi, const double a[3], double tol)
{
	const struct hc_joint *w = &r->joint[m->waist];
	int lo = 0, hi = c->n - 1, i;
	double ar[3], qw;

	if (s < c->s[0] - tol || s > c->s[c->n - 1] + tol)
		return NAN;
	while (hi - lo > 1) {
		int mid = (lo + hi) / 2;
		if (c->s[mid] <= s)
			lo = mid;
		else
			hi = mid;
	}
	i = fabs(c->s[lo] - s) <= fabs(c->s[hi] - s) ? lo : hi;
	if (fabs(c->s[i] - s) > tol || !c->adm[i])
		return NAN;
	qw = c->q[i][m->waist] + m->sgn * phi;
	if (!hc_joint_admissible(w, qw, 1e-9))
		return NAN;
	ar[0] = cos(phi) * a[0] + sin(phi) * a[1];
	ar[1] = -sin(phi) * a[0] + cos(phi) * a[1];
	ar[2] = a[2];
	if (hi > lo && c->adm[lo] && c->adm[hi] && s >= c->s[lo] && s <= c->s[hi] &&
	    c->s[hi] > c->s[lo]) {
		/* between two admissible samples: the Jacobian interpolated */
		double J[3 * HC_MAX_JOINTS], f = (s - c->s[lo]) / (c->s[hi] - c->s[lo]);
		int k;
		for (k = 0; k < 3 * r->n_joints; k++)
			J[k] = (1 - f) * c->J[lo][k] + f * c->J[hi][k];
		return hc_axis_error(r, J, ar, cfg->metric);
	}
	return hc_axis_error(r, c->J[i], ar, cfg->metric);
}

/* The least error over every curve (best branch), NAN if none is admissible there. */
static double chain_map_error(const struct chain_map *m, const struct hc_robot *r,
			      const struct hc_planner_cfg *cfg, double x, double y,
			      const double a[3], double tol)
{
	const double rho = hypot(x, y), phi = atan2(y, x);
	double best = NAN;
	int k, sg;

	for (k = 0; k < m->n_curves; k++)
		for (sg = 0; sg < 2; sg++) {
			/* (x, y) is s = rho turned by phi, or s = -rho turned by phi + pi */
			double e = chain_cell(m, r, cfg, &m->c[k], sg ? -rho : rho,
					      sg ? phi + M_PI : phi, a, tol);
			if (!isnan(e) && (isnan(best) || e < best))
				best = e;
		}
	return best;
}

int hc_map_errors(const struct hc_robot *r, const struct hc_planner_cfg *cfg, enum hc_axis axis,
		  const double (*xy)[2], int n, double *e, struct hc_error *err)
{
	const double a[3] = {axis == HC_AXIS_X, axis == HC_AXIS_Y, 0};
	int i;

	if (r->kind == HC_KIN_DH) {
		struct chain_map *m = calloc(1, sizeof(*m));
		double reach = 0;
		int rc, j;
		if (!m)
			return hc_error_set(err, -ENOMEM, "out of memory");
		rc = chain_map_build(m, r, cfg, err);
		for (j = 0; j < r->n_joints; j++)
			reach += fabs(r->joint[j].a) + fabs(r->joint[j].d);
		for (i = 0; rc == 0 && i < n; i++)
			e[i] = chain_map_error(m, r, cfg, xy[i][0], xy[i][1], a, reach / 600);
		free(m);
		return rc;
	}
	for (i = 0; i < n; i++)
		e[i] = map_error(r, cfg, xy[i][0], xy[i][1], a);
	return 0;
}

static void map_colours(void)
{
	/* viridis anchors: perceptually even, readable in grey */
	PLFLT pos[] = {0, 0.25, 0.5, 0.75, 1};
	PLFLT rr[] = {0.267, 0.229, 0.128, 0.369, 0.993};
	PLFLT gg[] = {0.005, 0.322, 0.567, 0.789, 0.906};
	PLFLT bb[] = {0.329, 0.546, 0.551, 0.383, 0.144};
	plscmap1n(256);
	plscmap1l(1, 5, pos, rr, gg, bb, NULL);
}

/* The colour scale beside a map drawn in the viewport (0.16, 0.80) x (y0, y1) of the subpage: a
 * gradient image of its own with the values on the right. */
static void map_colorbar(double zmax, double y0, double y1)
{
	PLFLT **g = NULL;
	int i;

	plAlloc2dGrid(&g, 2, 256);
	if (!g)
		return;
	for (i = 0; i < 256; i++)
		g[0][i] = g[1][i] = zmax * i / 255.0;
	plvpor(0.83, 0.86, y0 + 0.05 * (y1 - y0), y1 - 0.05 * (y1 - y0));
	plwind(0, 1, 0, zmax);
	plimagefr((PLFLT_MATRIX)g, 2, 256, 0, 1, 0, zmax, 0, zmax, 0, zmax, NULL, NULL);
	plcol0(1);
	plbox("bc", 0, 0, "bcmstv", 0, 0);
	/* the unit above the bar: below it, it ran into the map's last x tick label */
	plmtex("t", 1.0, 0.5, 0.5, "#gmm");
	plFree2dGrid(g, 2, 256);
}

/* One axis's profile: the error along axis k at the points s of that axis, every branch,
 * admissible stretches thick, the rest grey; the planner's optimum and worst point. */
static void chain_profile(const struct chain_map *m, const struct hc_robot *r,
			  const struct hc_planner_cfg *cfg, int k, double lim)
{
	const double a[3] = {k == 0, k == 1, 0};
	const double phi = k == 0 ? 0 : M_PI / 2;
	struct hc_axis_plan *p = calloc(1, sizeof(*p));
	struct hc_error err;
	static const double x0[3] = {1, 0, 0};
	double emax = 0;
	char title[160], label[96];
	int c, i, mir, pass;

	for (c = 0; c < m->n_curves; c++)
		for (i = 0; i < m->c[c].n; i++) {
			double e = hc_axis_error(r, m->c[c].J[i], (const double[3]){1, 0, 0},
						 cfg->metric) *
				   1e6;
			if (e > emax)
				emax = e;
		}
	if (!(emax > 0))
		emax = 1;
	plcol0(1);
	plenv(-lim, lim, 0, emax * 1.6, 0, 0);
	/* the x label says the stations are on that axis; a longer title ran off the page */
	snprintf(title, sizeof(title), "%s: error along %s0 (%s metric)", r->name, k ? "y" : "x",
		 hc_metric_name(cfg->metric));
	snprintf(label, sizeof(label), "flange on %s0 at z0 = %.3f m, s [m]", k ? "y" : "x",
		 cfg->height);
	pllab(label, "error along the axis [#gmm]", title);
	/* grey first, so that the admissible stretches are drawn over it */
	for (pass = 0; pass < 2; pass++)
		for (c = 0; c < m->n_curves; c++)
			for (mir = 0; mir < 2; mir++) {
				/* the pose at s on x0 turned by phi is the pose at s on axis k;
				 * turned by phi + pi, the pose at -s */
				const struct map_curve *cv = &m->c[c];
				const double ph = phi + mir * M_PI, sg = mir ? -1 : 1;
				for (i = 1; i < cv->n; i++) {
					double e0 =
					    hc_axis_error(r, cv->J[i - 1], x0, cfg->metric) * 1e6;
					double e1 =
					    hc_axis_error(r, cv->J[i], x0, cfg->metric) * 1e6;
					int adm = !isnan(chain_cell(m, r, cfg, cv, cv->s[i - 1], ph,
								    a, 1e-9)) &&
						  !isnan(chain_cell(m, r, cfg, cv, cv->s[i], ph, a,
								    1e-9));
					if (adm != pass)
						continue;
					/* the second branch narrower, on the first where a half
					 * turn maps one onto the other: both stay visible */
					plcol0(adm ? 2 + c % 2 : 6);
					plwidth(adm ? (c % 2 ? 2.0 : 4.5) : 1.0);
					pljoin(sg * cv->s[i - 1], e0, sg * cv->s[i], e1);
				}
			}
	plwidth(1.0);
	if (p && hc_plan_chain(r, cfg, (enum hc_axis)k, p, &err) == 0 && p->reachable) {
		PLFLT x = p->optimum.s, y = p->optimum.error * 1e6;
		plcol0(4);
		plssym(0, 2.0);
		plpoin(1, &x, &y, 17);
		snprintf(label, sizeof(label), " optimum %.4f m, %.2f #gmm", x, y);
		/* below the least error there is room */
		plptex(x, y > 0.12 * emax ? y - 0.1 * emax : y + emax * 0.06, 1, 0,
		       x > 0.3 * lim	? 1.0
		       : x < -0.3 * lim ? 0.0
					: 0.5,
		       label);
		x = p->worst.s;
		y = p->worst.error * 1e6;
		plcol0(5);
		plpoin(1, &x, &y, 17);
		snprintf(label, sizeof(label), "worst %.4f m, %.2f #gmm", x, y);
		plptex(x, y + emax * 0.06, 1, 0,
		       x > 0.3 * lim	? 1.0
		       : x < -0.3 * lim ? 0.0
					: 0.5,
		       label);
	}
	free(p);
	plcol0(1);
	plmtex("t", -1.5, 0.02, 0.0, "thick: admissible (blue, red: the branches)");
	plcol0(6);
	plmtex("t", -3.0, 0.02, 0.0, "grey: outside limits or margins");
}

/* What a panel of the error maps draws: the error along a at (x, y), of the chain's map m
 * (within tol) or, m NULL, of the SCARA. */
struct map_cell {
	const struct chain_map *m;
	const struct hc_robot *r;
	const struct hc_planner_cfg *cfg;
	const double *a;
	double tol;
};

/* The maps' bottom and top edges, fractions of the panel: the x label below and the title above
 * keep 10 pixels from the page's edge (at 0.12 a chain map's "x0 [m] (flange)" ran off it). */
#define MAP_BOTTOM 0.16
#define MAP_TOP	   0.88 /* and the title above it as far from the top */

/* One panel of the error maps: the error [um] over the square [-lim, lim]^2, grid cells a side
 * (into z), as an image with its colour bar, the viewport's bottom at bottom. */
static void map_panel(PLFLT **z, int grid, double lim, const struct map_cell *c, double bottom,
		      const char *xlab, const char *title)
{
	double zmax = 0;
	int i, j;

	for (i = 0; i < grid; i++)
		for (j = 0; j < grid; j++) {
			double x = -lim + 2 * lim * (i + 0.5) / grid;
			double y = -lim + 2 * lim * (j + 0.5) / grid;
			double e = (c->m ? chain_map_error(c->m, c->r, c->cfg, x, y, c->a, c->tol)
					 : map_error(c->r, c->cfg, x, y, c->a)) *
				   1e6;
			z[i][j] = isnan(e) ? 1e30 : e;
			if (!isnan(e) && e > zmax)
				zmax = e;
		}
	if (!(zmax > 0))
		zmax = 1;
	plcol0(1);
	pladv(0);
	plvpor(0.18, 0.80, bottom, MAP_TOP); /* the y label clear of the left edge */
	plwind(-lim, lim, -lim, lim);
	plbox("bcnst", 0, 0, "bcnstv", 0, 0);
	pllab(xlab, "y0 [m]", title);
	/* unreachable cells (1e30) lie above zmax and are left blank */
	plimagefr((PLFLT_MATRIX)z, grid, grid, -lim, lim, -lim, lim, 0, zmax, 0, zmax, NULL, NULL);
	map_colorbar(zmax, bottom, MAP_TOP);
}

static int chain_map_plot(const char *path, const char *dev, const struct hc_robot *r,
			  const struct hc_planner_cfg *cfg, int grid, struct hc_error *err)
{
	const double axes[2][3] = {{1, 0, 0}, {0, 1, 0}};
	struct chain_map *m = calloc(1, sizeof(*m));
	PLFLT **z = NULL;
	double lim, tol;
	int rc, k;

	if (!m)
		return hc_error_set(err, -ENOMEM, "out of memory");
	rc = chain_map_build(m, r, cfg, err);
	if (rc < 0) {
		free(m);
		return rc;
	}
	lim = m->smax * 1.05;
	tol = 2 * lim / grid;
	plAlloc2dGrid(&z, grid, grid);
	if (!z) {
		free(m);
		return hc_error_set(err, -ENOMEM, "out of memory");
	}
	plsdev(dev);
	plsfnam(path);
	plsetopt("geometry", "1400x1120");
	plscol0(0, 255, 255, 255);
	plscol0(1, 0, 0, 0);
	plscol0(2, 31, 119, 180);
	plscol0(3, 214, 39, 40);
	plscol0(4, 44, 160, 44);
	plscol0(5, 148, 103, 189);
	plscol0(6, 170, 170, 170);
	plstar(2, 2);
	map_colours();
	for (k = 0; k < 2; k++)
		chain_profile(m, r, cfg, k, lim);
	for (k = 0; k < 2; k++) {
		const struct map_cell c = {m, r, cfg, axes[k], tol};
		char title[160];

		snprintf(title, sizeof(title), "%s: error along %s0 [#gmm], best branch", r->name,
			 k == 0 ? "x" : "y");
		map_panel(z, grid, lim, &c, MAP_BOTTOM, "x0 [m] (flange)", title);
	}
	plend();
	plFree2dGrid(z, grid, grid);
	free(m);
	return 0;
}

int hc_map_plot(const char *path, const struct hc_robot *r, const struct hc_planner_cfg *cfg,
		int grid, struct hc_error *err)
{
	const double reach = r->l2 + r->l3;
	const double axes[2][3] = {{1, 0, 0}, {0, 1, 0}};
	const char *dev;
	PLFLT **z = NULL;
	int rc, k;

	rc = device_for(path, &dev, err);
	if (rc < 0)
		return rc;
	if (r->kind == HC_KIN_DH)
		return chain_map_plot(path, dev, r, cfg, grid, err);
	plAlloc2dGrid(&z, grid, grid);
	if (!z)
		return hc_error_set(err, -ENOMEM, "out of memory");
	begin(dev, path, 2);
	map_colours();
	for (k = 0; k < 2; k++) {
		const struct map_cell c = {NULL, r, cfg, axes[k], 0};
		char title[128];

		snprintf(title, sizeof(title), "%s: error along %s0 [#gmm], best elbow", r->name,
			 k == 0 ? "x" : "y");
		map_panel(z, grid, reach, &c, MAP_BOTTOM, "x0 [m]", title);
	}
	plend();
	plFree2dGrid(z, grid, grid);
	return 0;
}
