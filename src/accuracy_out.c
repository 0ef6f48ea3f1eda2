/* Output of `headcal accuracy`: JSON (json-c), the human table, and the bar chart (PLplot). */
#include <headcal/hc_accuracy.h>
#include <headcal/hc_eval.h>

#include <errno.h>
#include <json-c/json.h>
#include <math.h>
#include <plplot/plplot.h>
#include <stdio.h>
#include <string.h>

#define DEG (M_PI / 180.0)
#define UM  1e-6

/* A number with a fixed number of significant digits, so the JSON is not full of 17-digit
 * noise; the value keeps full precision when parsed back to that many digits. */
static json_object *num(double v, int digits)
{
	char buf[48];

	if (!isfinite(v))
		return NULL; /* JSON null */
	snprintf(buf, sizeof(buf), "%.*g", digits, v);
	return json_object_new_double_s(v, buf);
}

static json_object *stat_um(const struct hc_acc_stat *s, int signed_too)
{
	json_object *o = json_object_new_object();

	json_object_object_add(o, "mean", num(s->mean / UM, 6));
	json_object_object_add(o, "p95", num(s->p95 / UM, 6));
	json_object_object_add(o, "max", num(s->max / UM, 6));
	if (signed_too) {
		json_object_object_add(o, "bias", num(s->bias / UM, 6));
		json_object_object_add(o, "sd", num(s->sd / UM, 6));
	}
	return o;
}

/* 1 sigma of joint j's per-move error in the model (rad or m), as src/accuracy.c uses it. */
static double model_sigma(const struct hc_robot *r, const struct hc_accuracy_cfg *m, int j)
{
	if (r->kind != HC_KIN_DH)
		return j >= HC_Q2 && j <= HC_Q4 ? m->move_sigma[j - HC_Q2] : 0.0;
	if (m->move_chain_set && r->joint[j].type == HC_JOINT_REVOLUTE)
		return m->move_chain;
	return r->joint[j].error;
}

static int n_station_joints(const struct hc_robot *r)
{
	return r->kind == HC_KIN_DH ? r->n_joints : 4;
}

static json_object *station_json(const struct hc_robot *r, const struct hc_station *st)
{
	json_object *o = json_object_new_object(), *q = json_object_new_array();
	int j;

	json_object_object_add(o, "s_m", num(st->s, 9));
	json_object_object_add(o, "elbow", json_object_new_int(st->elbow));
	/* SCARA: q1 in m, q2..q4 in deg; a chain: every joint, revolute in deg, prismatic in m */
	for (j = 0; j < n_station_joints(r); j++)
		json_object_array_add(
		    q, num(r->joint[j].type == HC_JOINT_PRISMATIC ? st->q[j] : st->q[j] / DEG, 9));
	json_object_object_add(o, "q", q);
	json_object_object_add(o, "planned_error_um", num(st->error / UM, 6));
	json_object_object_add(o, "decided_by", json_object_new_string(st->decided_by));
	return o;
}

static json_object *model_json(const struct hc_robot *r, const struct hc_accuracy_cfg *m)
{
	json_object *o = json_object_new_object(), *a = json_object_new_array();
	int j;

	/* SCARA: q2, q3, q4; a chain: every joint (a prismatic one's in m) */
	if (r->kind == HC_KIN_DH)
		for (j = 0; j < r->n_joints; j++)
			json_object_array_add(
			    a, num(model_sigma(r, m, j) /
				       (r->joint[j].type == HC_JOINT_PRISMATIC ? 1.0 : DEG),
				   6));
	else
		for (j = 0; j < 3; j++)
			json_object_array_add(a, num(m->move_sigma[j] / DEG, 6));
	json_object_object_add(o, "move_sigma_deg", a);
	json_object_object_add(o, "encoder_bits", json_object_new_int(m->encoder_bits));
	json_object_object_add(o, "offset_sigma_deg", num(m->offset_sigma / DEG, 6));
	json_object_object_add(o, "sensor_noise_um", num(m->sensor_noise / UM, 6));
	json_object_object_add(o, "sensor_resolution_um", num(m->sensor_resolution / UM, 6));
	json_object_object_add(o, "angle_x_deg", num(m->angle[0] / DEG, 9));
	json_object_object_add(o, "angle_y_deg", num(m->angle[1] / DEG, 9));
	json_object_object_add(o, "touch_um", num(m->touch / UM, 6));
	return o;
}

int hc_accuracy_write_json(FILE *out, const struct hc_robot *r,
			   const struct hc_accuracy_result *res, struct hc_error *err)
{
	json_object *root = json_object_new_object(), *rows = json_object_new_array();
	json_object *stations = json_object_new_object(), *p = json_object_new_array();
	const char *text;
	int i, a, rc = 0;

	json_object_object_add(root, "trials", json_object_new_int(res->trials));
	json_object_object_add(root, "seed", json_object_new_int64((int64_t)res->seed));
	json_object_object_add(root, "robot", json_object_new_string(r->name));
	json_object_object_add(root, "frame", json_object_new_string(HC_EVAL_FRAME_NOTE));
	json_object_object_add(root, "model", model_json(r, &res->model));
	for (i = 0; i < HC_ACC_N_STATIONS; i++) {
		json_object *s = json_object_new_object();
		for (a = 0; a < 2; a++)
			json_object_object_add(s, hc_axis_name((enum hc_axis)a),
					       station_json(r, &res->stations.st[i][a]));
		json_object_object_add(stations, hc_acc_station_name(i), s);
	}
	json_object_object_add(root, "stations", stations);
	if (res->stations.four_point_impossible) {
		json_object_put(p);
		json_object_object_add(root, "four_point_point_m", NULL);
		json_object_object_add(root, "four_point_impossible",
				       json_object_new_string(res->stations.four_point_why));
	} else {
		json_object_array_add(p, num(res->stations.four_point[0], 9));
		json_object_array_add(p, num(res->stations.four_point[1], 9));
		json_object_object_add(root, "four_point_point_m", p);
	}

	for (i = 0; i < res->n_rows; i++) {
		const struct hc_acc_row *row = &res->row[i];
		json_object *o = json_object_new_object();

		if (row->method == HC_ACC_FOUR_POINT) {
			json_object_object_add(o, "method", json_object_new_string("four_point"));
			json_object_object_add(o, "station", json_object_new_string("middle"));
			json_object_object_add(o, "head_offset_um", stat_um(&row->head_offset, 0));
			json_object_object_add(o, "point_um", stat_um(&row->point, 0));
			json_object_object_add(o, "tx_um", stat_um(&row->t[0], 1));
			json_object_object_add(o, "ty_um", stat_um(&row->t[1], 1));
		} else {
			json_object_object_add(o, "method", json_object_new_string("rotation"));
			json_object_object_add(
			    o, "station",
			    json_object_new_string(hc_acc_station_name(row->station)));
			json_object_object_add(o, "mode",
					       json_object_new_string(hc_acc_mode_name(row->mode)));
			json_object_object_add(o, "head_offset_um", stat_um(&row->head_offset, 0));
			json_object_object_add(o, "axis_position_um",
					       stat_um(&row->axis_position, 0));
			json_object_object_add(o, "axis_x_um", stat_um(&row->axis[0], 1));
			json_object_object_add(o, "axis_y_um", stat_um(&row->axis[1], 1));
			json_object_object_add(o, "half_diff_x_um", stat_um(&row->half_diff[0], 1));
			json_object_object_add(o, "half_diff_y_um", stat_um(&row->half_diff[1], 1));
			json_object_object_add(o, "tx_um", stat_um(&row->t[0], 1));
			json_object_object_add(o, "ty_um", stat_um(&row->t[1], 1));
			{
				json_object *pr = json_object_new_object();
				json_object_object_add(pr, "tx_um",
						       num(row->predicted_t[0] / UM, 6));
				json_object_object_add(pr, "ty_um",
						       num(row->predicted_t[1] / UM, 6));
				json_object_object_add(pr, "axis_x_um",
						       num(row->predicted_axis[0] / UM, 6));
				json_object_object_add(pr, "axis_y_um",
						       num(row->predicted_axis[1] / UM, 6));
				json_object_object_add(pr, "half_diff_x_um",
						       num(row->predicted_half_diff[0] / UM, 6));
				json_object_object_add(pr, "half_diff_y_um",
						       num(row->predicted_half_diff[1] / UM, 6));
				/* the daemon's 1-sigma prediction, to set beside the sd above */
				json_object_object_add(o, "predicted_sd", pr);
			}
		}
		json_object_array_add(rows, o);
	}
	json_object_object_add(root, "rows", rows);

	text = json_object_to_json_string_ext(root, JSON_C_TO_STRING_PRETTY |
							JSON_C_TO_STRING_NOSLASHESCAPE);
	if (!text || fprintf(out, "%s\n", text) < 0 || fflush(out) != 0)
		rc = hc_error_set(err, -EIO, "accuracy: cannot write the JSON output");
	json_object_put(root);
	return rc;
}

static const struct hc_acc_row *find_row(const struct hc_accuracy_result *res,
					 enum hc_acc_station st, enum hc_acc_mode mode)
{
	int i;

	for (i = 0; i < res->n_rows; i++)
		if (res->row[i].method == HC_ACC_ROTATION && res->row[i].station == st &&
		    res->row[i].mode == mode)
			return &res->row[i];
	return NULL;
}

/* For printing: no "-0.0000" for a value that is zero to the digits shown. */
static double clean(double v, double resolution)
{
	return fabs(v) < 0.5 * resolution ? 0.0 : v;
}

static double ratio(double a, double b)
{
	return b > 0 ? a / b : INFINITY;
}

/* The table's head for a chain: the model per joint, and every joint of each station. */
static void chain_header(FILE *out, const struct hc_robot *r, const struct hc_accuracy_result *res)
{
	const struct hc_accuracy_cfg *m = &res->model;
	int i, a, j;

	fprintf(out, "accuracy of robot %s (DH chain, %d joints), %d trials, seed %llu\n", r->name,
		r->n_joints, res->trials, (unsigned long long)res->seed);
	fprintf(out, "model: per-move error");
	for (j = 0; j < r->n_joints; j++)
		fprintf(out, "%s%.4g", j ? "/" : " ",
			model_sigma(r, m, j) /
			    (r->joint[j].type == HC_JOINT_PRISMATIC ? 1e-3 : DEG));
	fprintf(out,
		" (joints 1-%d, deg or mm, 1 sigma), encoders %d bit,\n       constant offsets "
		"%.4g deg, sensor noise %.3g um, steps %.3g um, 4-point touch %.3g um;\n       "
		"head offset (%.4g, %.4g, %.4g) mm\n",
		r->n_joints, m->encoder_bits, m->offset_sigma / DEG, m->sensor_noise / UM,
		m->sensor_resolution / UM, m->touch / UM, r->tool[0] * 1e3, r->tool[1] * 1e3,
		r->tool[2] * 1e3);
	fprintf(out, "\nstations (the flange on the axis; joints in deg or m):\n");
	for (i = 0; i < HC_ACC_N_STATIONS; i++)
		for (a = 0; a < 2; a++) {
			const struct hc_station *st = &res->stations.st[i][a];
			fprintf(out, "  %-8s %s = %+.4f m (", a ? "" : hc_acc_station_name(i),
				hc_axis_name((enum hc_axis)a), clean(st->s, 1e-4));
			for (j = 0; j < r->n_joints; j++)
				fprintf(out, "%s%.3f", j ? " " : "",
					r->joint[j].type == HC_JOINT_PRISMATIC
					    ? clean(st->q[j], 1e-6)
					    : clean(st->q[j] / DEG, 1e-3));
			fprintf(out, ")\n");
		}
}

void hc_accuracy_write_table(FILE *out, const struct hc_robot *r,
			     const struct hc_accuracy_result *res)
{
	const struct hc_accuracy_cfg *m = &res->model;
	const struct hc_acc_row *oh, *wh, *orp, *wr;
	int i, a;

	if (r->kind == HC_KIN_DH) {
		chain_header(out, r, res);
	} else {
		fprintf(
		    out,
		    "accuracy of robot %s (SCARA l2 = %.4g m, l3 = %.4g m), %d trials, seed %llu\n",
		    r->name, r->l2, r->l3, res->trials, (unsigned long long)res->seed);
		fprintf(out,
			"model: per-move error %.4g/%.4g/%.4g deg (q2/q3/q4, 1 sigma), encoders %d "
			"bit, "
			"constant offsets %.4g deg,\n       sensor noise %.3g um, steps %.3g um, "
			"4-point touch %.3g um; head offset (%.4g, %.4g) mm\n",
			m->move_sigma[0] / DEG, m->move_sigma[1] / DEG, m->move_sigma[2] / DEG,
			m->encoder_bits, m->offset_sigma / DEG, m->sensor_noise / UM,
			m->sensor_resolution / UM, m->touch / UM, r->tool[0] * 1e3,
			r->tool[1] * 1e3);
		fprintf(out, "\nstations (end-link axis on the axis; q2, q3 in deg):\n");
		for (i = 0; i < HC_ACC_N_STATIONS; i++) {
			fprintf(out, "  %-8s", hc_acc_station_name(i));
			for (a = 0; a < 2; a++) {
				const struct hc_station *st = &res->stations.st[i][a];
				fprintf(out, "  %s = %+.4f m (q2 %+8.3f, q3 %+8.3f)",
					hc_axis_name((enum hc_axis)a), clean(st->s, 1e-4),
					clean(st->q[HC_Q2] / DEG, 1e-3),
					clean(st->q[HC_Q3] / DEG, 1e-3));
			}
			fputc('\n', out);
		}
	}
	if (res->stations.four_point_impossible)
		fprintf(out, "  4-point  not possible on this robot: %s\n",
			res->stations.four_point_why);
	else
		fprintf(out,
			"  4-point  the point P = (%.4f, %.4f) m, touched from 0, 90, 180, 270 "
			"deg\n",
			clean(res->stations.four_point[0], 1e-4),
			clean(res->stations.four_point[1], 1e-4));

	fprintf(out, "\n%-11s %-8s %-11s %21s   %21s\n", "", "", "", "head offset |t_est-t|",
		"axis position (x, y)");
	fprintf(out, "%-11s %-8s %-11s %10s %10s   %10s %10s\n", "method", "station", "mode",
		"mean um", "p95 um", "mean um", "p95 um");
	for (i = 0; i < res->n_rows; i++) {
		const struct hc_acc_row *row = &res->row[i];
		if (row->method == HC_ACC_FOUR_POINT) {
			fprintf(out, "%-11s %-8s %-11s %10.3f %10.3f   %10s %10s\n", "four_point",
				"middle", "-", row->head_offset.mean / UM,
				row->head_offset.p95 / UM, "-", "-");
			continue;
		}
		fprintf(out, "%-11s %-8s %-11s %10.3f %10.3f   %10.3f %10.3f\n", "rotation",
			hc_acc_station_name(row->station), hc_acc_mode_name(row->mode),
			row->head_offset.mean / UM, row->head_offset.p95 / UM,
			row->axis_position.mean / UM, row->axis_position.p95 / UM);
	}

	fprintf(out, "\nthe daemon's predicted 1 sigma (hc_eval) / the Monte Carlo's sd, um:\n");
	fprintf(out, "%-8s %-11s %15s %15s %15s %15s\n", "station", "mode", "tx", "ty", "axis x",
		"axis y");
	for (i = 0; i < res->n_rows; i++) {
		const struct hc_acc_row *row = &res->row[i];
		if (row->method != HC_ACC_ROTATION)
			continue;
		fprintf(out, "%-8s %-11s", hc_acc_station_name(row->station),
			hc_acc_mode_name(row->mode));
		for (a = 0; a < 4; a++) {
			char cell[64];
			snprintf(cell, sizeof(cell), "%.3f/%.3f",
				 (a < 2 ? row->predicted_t[a] : row->predicted_axis[a - 2]) / UM,
				 (a < 2 ? row->t[a].sd : row->axis[a - 2].sd) / UM);
			fprintf(out, " %15s", cell);
		}
		fputc('\n', out);
	}

	oh = find_row(res, HC_ACC_OPTIMUM, HC_ACC_HOLD);
	wh = find_row(res, HC_ACC_WORST, HC_ACC_HOLD);
	orp = find_row(res, HC_ACC_OPTIMUM, HC_ACC_REAPPROACH);
	wr = find_row(res, HC_ACC_WORST, HC_ACC_REAPPROACH);
	if (oh && wh && orp && wr) {
		const struct hc_acc_row *fp = &res->row[HC_ACC_FOUR_POINT_ROW];
		fprintf(out,
			"\nThe optimum gives the axis position (the registration to the sensors) "
			"%.1fx better than the\nworst point (p95, hold). The head offset: hold "
			"%.1fx, reapproach %.1fx (worst/optimum, p95)",
			ratio(wh->axis_position.p95, oh->axis_position.p95),
			ratio(wh->head_offset.p95, oh->head_offset.p95),
			ratio(wr->head_offset.p95, orp->head_offset.p95));
		if (res->n_rows > HC_ACC_FOUR_POINT_ROW)
			fprintf(
			    out,
			    ";\nagainst the 4-point method %.1fx better (p95, optimum, hold).\n",
			    ratio(fp->head_offset.p95, oh->head_offset.p95));
		else
			fprintf(out, ".\n");
	}
}

/* --- The chart: two panels of grouped bars (mean and p95) on a log scale. --- */

/* PLplot ends the process on a fatal error (plexit), whatever the handler returns; the handler
 * only sets the status, which is then the CLI's "runtime failure". The output file is checked
 * beforehand so that the common failure is reported properly instead. */
static int plot_exit_handler(const char *msg)
{
	(void)msg;
	return 1; /* HC_EXIT_FAIL */
}

static void bar(double x0, double x1, double y0, double y1, int colour)
{
	PLFLT x[4] = {x0, x1, x1, x0}, y[4] = {y0, y0, y1, y1};

	plcol0(colour);
	plfill(4, x, y);
	plcol0(1);
	plline(4, x, y);
	pljoin(x0, y0, x0, y1);
}

static void panel(const char *title, int n, const char *const *labels, const double *mean,
		  const double *p95)
{
	double lo = INFINITY, hi = -INFINITY, floor_um = 1e-3;
	int i;

	for (i = 0; i < n; i++) {
		double a = fmax(mean[i], floor_um), b = fmax(p95[i], floor_um);
		lo = fmin(lo, fmin(a, b));
		hi = fmax(hi, fmax(a, b));
	}
	lo = floor(log10(lo));
	hi = ceil(log10(hi));
	if (hi <= lo)
		hi = lo + 1;
	plcol0(1);
	plwind(0, n, lo, hi);
	plbox("bc", 1, 0, "bcgnstvl", 0, 0);
	for (i = 0; i < n; i++) {
		bar(i + 0.15, i + 0.5, lo, log10(fmax(mean[i], floor_um)), 9);
		bar(i + 0.5, i + 0.85, lo, log10(fmax(p95[i], floor_um)), 3);
		plcol0(1);
		plmtex("b", 1.2, (i + 0.5) / n, 0.5, labels[2 * i]);
		plmtex("b", 2.4, (i + 0.5) / n, 0.5, labels[2 * i + 1]);
	}
	plcol0(1);
	plmtex("l", 4.0, 0.5, 0.5, "error, #gmm (log scale)");
	plmtex("t", 1.0, 0.5, 0.5, title);
}

int hc_accuracy_plot(const char *path, const struct hc_robot *r,
		     const struct hc_accuracy_result *res, struct hc_error *err)
{
	const char *labels[2 * HC_ACC_MAX_ROWS];
	double hm[HC_ACC_MAX_ROWS], hp[HC_ACC_MAX_ROWS], am[HC_ACC_MAX_ROWS], ap[HC_ACC_MAX_ROWS];
	char title[160];
	int i, na = 0, nh = 0;
	FILE *f;

	/* PLplot reports an unwritable file only on stderr: find out first */
	f = fopen(path, "wb");
	if (!f)
		return hc_error_set(err, -errno, "%s: %s", path, strerror(errno));
	fclose(f);

	for (i = 0; i < res->n_rows; i++) {
		const struct hc_acc_row *row = &res->row[i];
		if (row->method == HC_ACC_FOUR_POINT) {
			labels[2 * nh] = "4-point";
			labels[2 * nh + 1] = "method";
		} else {
			labels[2 * nh] = hc_acc_station_name(row->station);
			labels[2 * nh + 1] = hc_acc_mode_name(row->mode);
			am[na] = row->axis_position.mean / UM;
			ap[na] = row->axis_position.p95 / UM;
			na++;
		}
		hm[nh] = row->head_offset.mean / UM;
		hp[nh] = row->head_offset.p95 / UM;
		nh++;
	}

	plsexit(plot_exit_handler);
	plsdev("pngcairo");
	plsfnam(path);
	plsetopt("geometry", "1100x900");
	plscolbg(255, 255, 255);
	plscol0(1, 0, 0, 0);	    /* axes and text */
	plscol0(9, 70, 130, 180);   /* mean */
	plscol0(3, 230, 140, 40);   /* p95 */
	plscol0(15, 200, 200, 200); /* grid */
	plssub(1, 2);
	plinit();
	plschr(0, 0.9);

	pladv(1);
	plvpor(0.1, 0.95, 0.18, 0.85);
	snprintf(title, sizeof(title), "%s: head offset |t#dest#u - t| over %d trials", r->name,
		 res->trials);
	panel(title, nh, labels, hm, hp);
	{
		PLINT opt[2] = {PL_LEGEND_COLOR_BOX, PL_LEGEND_COLOR_BOX};
		PLINT tcol[2] = {1, 1}, bcol[2] = {9, 3}, bpat[2] = {0, 0};
		PLFLT bscale[2] = {0.8, 0.8}, bw[2] = {1, 1};
		const char *text[2] = {"mean", "95th percentile"};
		PLFLT w, h;
		pllegend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
			 PL_POSITION_TOP | PL_POSITION_LEFT | PL_POSITION_INSIDE, 0.02, 0.02, 0.1,
			 0, 1, 1, 2, 1, 2, opt, 1.0, 0.8, 2.0, 0.0, tcol, text, bcol, bpat, bscale,
			 bw, NULL, NULL, NULL, NULL, NULL, NULL, NULL);
	}

	pladv(2);
	plvpor(0.1, 0.95, 0.18, 0.85);
	panel("axis position: half-sum minus the nominal end-link axis (x and y pooled)", na,
	      labels, am, ap);
	plend();
	return 0;
}
