/* The calibrated tool frame in robot controllers' conventions (docs/export.md): the frame in
 * the controller's flange frame from the end-link head offset and the [export] mapping, the
 * rotation conventions, and one writer per format, each opening with a comment. */
#include <headcal/hc_export.h>

#include <errno.h>
#include <math.h>
#include <string.h>

#include <json-c/json.h>

#define DEG (M_PI / 180.0)

static const char *const format_names[HC_EXPORT_COUNT] = {"kuka", "abb", "fanuc", "ur",
							  "urdf", "ros", "json"};

int hc_export_format_parse(const char *name)
{
	int i;

	for (i = 0; name && i < HC_EXPORT_COUNT; i++)
		if (!strcmp(name, format_names[i]))
			return i;
	return -1;
}

const char *hc_export_format_name(enum hc_export_format f)
{
	return (unsigned)f < HC_EXPORT_COUNT ? format_names[f] : "?";
}

/* ---- rotations ---- */

void hc_rot_from_rpy(const double rpy[3], double R[9])
{
	double cr = cos(rpy[0]), sr = sin(rpy[0]), cp = cos(rpy[1]), sp = sin(rpy[1]);
	double cy = cos(rpy[2]), sy = sin(rpy[2]);

	/* Rz(yaw) Ry(pitch) Rx(roll) */
	R[0] = cy * cp, R[1] = cy * sp * sr - sy * cr, R[2] = cy * sp * cr + sy * sr;
	R[3] = sy * cp, R[4] = sy * sp * sr + cy * cr, R[5] = sy * sp * cr - cy * sr;
	R[6] = -sp, R[7] = cp * sr, R[8] = cp * cr;
}

void hc_rot_to_rpy(const double R[9], double rpy[3])
{
	double c = hypot(R[0], R[3]);

	rpy[1] = atan2(-R[6], c);
	if (c > 1e-12) {
		rpy[0] = atan2(R[7], R[8]);
		rpy[2] = atan2(R[3], R[0]);
	} else {
		/* gimbal lock: only yaw -+ roll is defined; roll 0 */
		rpy[0] = 0.0;
		rpy[2] = atan2(-R[1], R[4]);
	}
}

void hc_rot_to_quat(const double R[9], double q[4])
{
	double tr = R[0] + R[4] + R[8], s, n;
	int i;

	/* Shepperd: divide by the largest of the four candidates */
	if (tr >= R[0] && tr >= R[4] && tr >= R[8]) {
		s = 2.0 * sqrt(1.0 + tr);
		q[0] = s / 4, q[1] = (R[7] - R[5]) / s, q[2] = (R[2] - R[6]) / s;
		q[3] = (R[3] - R[1]) / s;
	} else if (R[0] >= R[4] && R[0] >= R[8]) {
		s = 2.0 * sqrt(1.0 + R[0] - R[4] - R[8]);
		q[0] = (R[7] - R[5]) / s, q[1] = s / 4, q[2] = (R[1] + R[3]) / s;
		q[3] = (R[2] + R[6]) / s;
	} else if (R[4] >= R[8]) {
		s = 2.0 * sqrt(1.0 + R[4] - R[0] - R[8]);
		q[0] = (R[2] - R[6]) / s, q[1] = (R[1] + R[3]) / s, q[2] = s / 4;
		q[3] = (R[5] + R[7]) / s;
	} else {
		s = 2.0 * sqrt(1.0 + R[8] - R[0] - R[4]);
		q[0] = (R[3] - R[1]) / s, q[1] = (R[2] + R[6]) / s, q[2] = (R[5] + R[7]) / s;
		q[3] = s / 4;
	}
	n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
	if (q[0] < 0)
		n = -n;
	for (i = 0; i < 4; i++)
		q[i] /= n;
}

void hc_rot_from_quat(const double q[4], double R[9])
{
	double w = q[0], x = q[1], y = q[2], z = q[3];

	R[0] = 1 - 2 * (y * y + z * z), R[1] = 2 * (x * y - w * z), R[2] = 2 * (x * z + w * y);
	R[3] = 2 * (x * y + w * z), R[4] = 1 - 2 * (x * x + z * z), R[5] = 2 * (y * z - w * x);
	R[6] = 2 * (x * z - w * y), R[7] = 2 * (y * z + w * x), R[8] = 1 - 2 * (x * x + y * y);
}

void hc_rot_to_rotvec(const double R[9], double v[3])
{
	double q[4], s, angle;

	hc_rot_to_quat(R, q);
	s = sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
	angle = 2.0 * atan2(s, q[0]);
	if (s < 1e-15) {
		v[0] = 2 * q[1], v[1] = 2 * q[2], v[2] = 2 * q[3]; /* small-angle limit */
		return;
	}
	v[0] = q[1] / s * angle, v[1] = q[2] / s * angle, v[2] = q[3] / s * angle;
}

/* ---- the frame ---- */

void hc_export_frame_make(const struct hc_export_cfg *cfg, const double t[3], const double t_cov[3],
			  struct hc_export_frame *out)
{
	double Ref[9], Ret[9], d[3], C[9] = {0}, RC[9];
	int i, j, k;

	hc_rot_from_rpy(cfg->flange_rpy, Ref);
	hc_rot_from_rpy(cfg->tool_rpy, Ret);
	for (i = 0; i < 3; i++)
		d[i] = t[i] - cfg->flange_xyz[i];
	/* flange <- end link is Ref^T */
	for (i = 0; i < 3; i++) {
		out->p[i] = 0;
		for (k = 0; k < 3; k++)
			out->p[i] += Ref[3 * k + i] * d[k];
		for (j = 0; j < 3; j++) {
			out->R[3 * i + j] = 0;
			for (k = 0; k < 3; k++)
				out->R[3 * i + j] += Ref[3 * k + i] * Ret[3 * k + j];
		}
	}
	/* covariance of (tx, ty) in the flange frame: Ref^T C Ref (z is nominal: no term) */
	C[0] = t_cov[0], C[1] = C[3] = isfinite(t_cov[1]) ? t_cov[1] : 0.0, C[4] = t_cov[2];
	for (i = 0; i < 3; i++)
		for (j = 0; j < 3; j++) {
			RC[3 * i + j] = 0;
			for (k = 0; k < 3; k++)
				RC[3 * i + j] += Ref[3 * k + i] * C[3 * k + j];
		}
	for (i = 0; i < 3; i++) {
		double v = 0;
		for (k = 0; k < 3; k++)
			v += RC[3 * i + k] * Ref[3 * k + i];
		out->sigma[i] = sqrt(v);
	}
}

/* ---- writers ---- */

struct style {
	const char *open, *close; /* every comment line: open TEXT close */
	double len;		  /* output units per metre */
	const char *unit;
	const char *convention;
};

static const struct style styles[HC_EXPORT_COUNT] = {
    [HC_EXPORT_KUKA] = {"; ", "", 1e3, "mm",
			"$TOOL_DATA relative to the flange; mm, deg; A about z, B about y, C "
			"about x (R = Rz(A) Ry(B) Rx(C))"},
    [HC_EXPORT_ABB] = {"! ", "", 1e3, "mm",
		       "tooldata tframe in tool0 (the flange); mm; quaternion q1 = w, q2..q4 = x, "
		       "y, z"},
    [HC_EXPORT_FANUC] = {"! ", "", 1e3, "mm",
			 "UTOOL relative to the faceplate; mm, deg; W about x, P about y, R about "
			 "z, fixed axes (R = Rz(R) Ry(P) Rx(W))"},
    [HC_EXPORT_UR] = {"# ", "", 1.0, "m",
		      "TCP pose in the tool flange frame; m, rad; rotation vector (axis times "
		      "angle)"},
    [HC_EXPORT_URDF] = {"<!-- ", " -->", 1.0, "m",
			"fixed joint from the flange link; m, rad; rpy = roll, pitch, yaw about "
			"fixed x, y, z"},
    [HC_EXPORT_ROS] = {"# ", "", 1.0, "m",
		       "static transform flange -> tool; m; quaternion x, y, z, w"},
    [HC_EXPORT_JSON] = {"", "", 1.0, "m", "tool frame in the flange frame; m, rad"},
};

static void sigma_text(const struct style *st, const struct hc_export_frame *fr, char *buf,
		       size_t len)
{
	static const char xyz[] = "xyz";
	size_t n = 0;
	int i;

	buf[0] = '\0';
	for (i = 0; i < 3 && n < len; i++) {
		if (fr->sigma[i] > 0)
			n += (size_t)snprintf(buf + n, len - n, "%s%c %.4g %s", i ? ", " : "",
					      xyz[i], fr->sigma[i] * st->len, st->unit);
		else
			n += (size_t)snprintf(buf + n, len - n, "%s%c not calibrated",
					      i ? ", " : "", xyz[i]);
	}
	if (n < len)
		snprintf(buf + n, len - n,
			 " (tx, ty calibrated; [tool] z_m and the orientation are nominal, "
			 "their sigma not included)");
}

static void header(FILE *out, enum hc_export_format f, const struct hc_export_meta *m,
		   const struct hc_export_frame *fr)
{
	const struct style *st = &styles[f];
	char sig[400];

	sigma_text(st, fr, sig, sizeof(sig));
	fprintf(out, "%sheadcal tool frame: calibration %s, robot %s, %s%s\n", st->open, m->id,
		m->robot, m->date, st->close);
	fprintf(out, "%sunits and convention: %s%s\n", st->open, st->convention, st->close);
	fprintf(out, "%sflange mapping: [export] of %s%s\n", st->open,
		m->config && m->config[0] ? m->config : "(defaults: identity)", st->close);
	fprintf(out, "%s1 sigma: %s%s\n", st->open, sig, st->close);
}

static int write_json(FILE *out, const struct hc_export_cfg *cfg, const struct hc_export_meta *m,
		      const struct hc_export_frame *fr)
{
	struct json_object *o = json_object_new_object(), *a;
	const struct style *st = &styles[HC_EXPORT_JSON];
	double q[4], rpy[3];
	char buf[1024], sig[400];
	int i, j, rc;

	hc_rot_to_quat(fr->R, q);
	hc_rot_to_rpy(fr->R, rpy);
	sigma_text(st, fr, sig, sizeof(sig));
	snprintf(buf, sizeof(buf),
		 "headcal tool frame: calibration %s, robot %s, %s; units and convention: %s; "
		 "flange mapping: [export] of %s; 1 sigma: %s",
		 m->id, m->robot, m->date, st->convention,
		 m->config && m->config[0] ? m->config : "(defaults: identity)", sig);
	json_object_object_add(o, "comment", json_object_new_string(buf));
	json_object_object_add(o, "id", json_object_new_string(m->id));
	json_object_object_add(o, "robot", json_object_new_string(m->robot));
	json_object_object_add(o, "date", json_object_new_string(m->date));
	json_object_object_add(o, "parent_frame", json_object_new_string(cfg->parent_frame));
	json_object_object_add(o, "child_frame", json_object_new_string(cfg->child_frame));
	a = json_object_new_array();
	for (i = 0; i < 3; i++)
		json_object_array_add(a, json_object_new_double(fr->p[i]));
	json_object_object_add(o, "translation_m", a);
	a = json_object_new_array();
	for (i = 0; i < 3; i++)
		json_object_array_add(
		    a, isfinite(fr->sigma[i]) ? json_object_new_double(fr->sigma[i]) : NULL);
	json_object_object_add(o, "translation_sigma_m", a);
	a = json_object_new_array();
	for (i = 0; i < 4; i++)
		json_object_array_add(a, json_object_new_double(q[i]));
	json_object_object_add(o, "quaternion_wxyz", a);
	a = json_object_new_array();
	for (i = 0; i < 3; i++)
		json_object_array_add(a, json_object_new_double(rpy[i]));
	json_object_object_add(o, "rpy_rad", a);
	a = json_object_new_array();
	for (i = 0; i < 3; i++) {
		struct json_object *row = json_object_new_array();
		for (j = 0; j < 3; j++)
			json_object_array_add(row, json_object_new_double(fr->R[3 * i + j]));
		json_object_array_add(a, row);
	}
	json_object_object_add(o, "rotation_matrix", a);
	rc = fprintf(out, "%s\n",
		     json_object_to_json_string_ext(o, JSON_C_TO_STRING_PRETTY |
							   JSON_C_TO_STRING_NOSLASHESCAPE)) < 0
		 ? -EIO
		 : 0;
	json_object_put(o);
	return rc;
}

/* Below what the text format prints: 0, so that no "-0.000000" appears. */
static void tidy(double *v, int n, double tiny)
{
	int i;

	for (i = 0; i < n; i++)
		if (fabs(v[i]) < tiny)
			v[i] = 0.0;
}

int hc_export_write(FILE *out, enum hc_export_format f, const struct hc_export_cfg *cfg,
		    const struct hc_export_meta *m, const struct hc_export_frame *fr)
{
	int n = m->tool_number > 0 ? m->tool_number : cfg->tool_number;
	const char *name = m->name ? m->name : cfg->tool_name;
	double rpy[3], q[4], v[3], p[3], mm = 1e3;

	if ((unsigned)f >= HC_EXPORT_COUNT)
		return -EINVAL;
	if (f == HC_EXPORT_JSON)
		return write_json(out, cfg, m, fr);
	memcpy(p, fr->p, sizeof(p));
	hc_rot_to_rpy(fr->R, rpy);
	hc_rot_to_quat(fr->R, q);
	hc_rot_to_rotvec(fr->R, v);
	tidy(p, 3, 5e-13);
	tidy(rpy, 3, 5e-13);
	tidy(q, 4, 5e-13);
	tidy(v, 3, 5e-13);
	header(out, f, m, fr);
	switch (f) {
	case HC_EXPORT_KUKA:
		fprintf(out, "$TOOL_DATA[%d]={X %.6f,Y %.6f,Z %.6f,A %.6f,B %.6f,C %.6f}\n", n,
			p[0] * mm, p[1] * mm, p[2] * mm, rpy[2] / DEG, rpy[1] / DEG, rpy[0] / DEG);
		break;
	case HC_EXPORT_ABB:
		fprintf(out,
			"PERS tooldata %s:=[TRUE,[[%.6f,%.6f,%.6f],[%.9f,%.9f,%.9f,%.9f]],"
			"[%.6g,[%.6f,%.6f,%.6f],[1,0,0,0],0,0,0]];\n",
			name, p[0] * mm, p[1] * mm, p[2] * mm, q[0], q[1], q[2], q[3], cfg->mass_kg,
			cfg->cog[0] * mm, cfg->cog[1] * mm, cfg->cog[2] * mm);
		break;
	case HC_EXPORT_FANUC:
		fprintf(out, "UTOOL[%d] X %.6f Y %.6f Z %.6f W %.6f P %.6f R %.6f\n", n, p[0] * mm,
			p[1] * mm, p[2] * mm, rpy[0] / DEG, rpy[1] / DEG, rpy[2] / DEG);
		break;
	case HC_EXPORT_UR:
		fprintf(out, "p[%.9f, %.9f, %.9f, %.9f, %.9f, %.9f]\n", p[0], p[1], p[2], v[0],
			v[1], v[2]);
		break;
	case HC_EXPORT_URDF:
		fprintf(out,
			"<joint name=\"%s_joint\" type=\"fixed\">\n"
			"  <parent link=\"%s\"/>\n"
			"  <child link=\"%s\"/>\n"
			"  <origin xyz=\"%.9f %.9f %.9f\" rpy=\"%.9f %.9f %.9f\"/>\n"
			"</joint>\n"
			"<link name=\"%s\"/>\n",
			name, cfg->parent_frame, cfg->child_frame, p[0], p[1], p[2], rpy[0], rpy[1],
			rpy[2], cfg->child_frame);
		break;
	case HC_EXPORT_ROS:
		fprintf(out,
			"header:\n  frame_id: %s\nchild_frame_id: %s\ntransform:\n"
			"  translation: {x: %.9f, y: %.9f, z: %.9f}\n"
			"  rotation: {x: %.9f, y: %.9f, z: %.9f, w: %.9f}\n",
			cfg->parent_frame, cfg->child_frame, p[0], p[1], p[2], q[1], q[2], q[3],
			q[0]);
		break;
	default:
		return -EINVAL;
	}
	return ferror(out) ? -EIO : 0;
}
