/* [export] and the [tool] orientation keys, the rotation conventions (round trips, the gimbal
 * lock, the quaternion sign), the tool frame in the flange frame, and every format parsed back
 * (the cross-check against an independent library is tests/export/export_scipy.py). */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <headcal/hc_config.h>
#include <headcal/hc_export.h>
#include <json-c/json.h>

#define DEG (M_PI / 180.0)

static int parse(const char *text, struct hc_export_cfg *cfg, struct hc_error *err)
{
	struct hc_ini *ini;
	int rc;

	hc_error_clear(err);
	ini = hc_ini_parse("e.conf", text, strlen(text), err);
	ck_assert_ptr_nonnull(ini);
	rc = hc_export_cfg_parse(ini, cfg, err);
	if (rc == 0) {
		/* [tool]'s position keys belong to the robot's table: claim them as it would */
		int sec = hc_ini_find_section(ini, "tool");
		if (sec >= 0) {
			hc_ini_get(ini, sec, "x_m", NULL);
			hc_ini_get(ini, sec, "z_m", NULL);
		}
		rc = hc_ini_check_all_used(ini, err);
	}
	hc_ini_destroy(ini);
	return rc;
}

START_TEST(config_defaults_and_errors)
{
	struct hc_export_cfg c;
	struct hc_error err;
	int i;

	ck_assert_int_eq(parse("", &c, &err), 0);
	for (i = 0; i < 3; i++) {
		ck_assert_double_eq(c.tool_rpy[i], 0);
		ck_assert_double_eq(c.flange_rpy[i], 0);
		ck_assert_double_eq(c.flange_xyz[i], 0);
	}
	ck_assert_int_eq(c.tool_number, 1);
	ck_assert_str_eq(c.tool_name, "tHeadcal");
	ck_assert_str_eq(c.parent_frame, "flange");
	ck_assert(!c.present);

	ck_assert_int_eq(parse("[tool]\nz_m = 0.1\nyaw_deg = 90\n[export]\nflange_roll_deg = "
			       "180\ntool_number = 4\nparent_frame = tool0\n",
			       &c, &err),
			 0);
	ck_assert(c.present);
	ck_assert_double_eq_tol(c.tool_rpy[2], M_PI / 2, 1e-15);
	ck_assert_double_eq_tol(c.flange_rpy[0], M_PI, 1e-15);
	ck_assert_int_eq(c.tool_number, 4);
	ck_assert_str_eq(c.parent_frame, "tool0");

	ck_assert_int_eq(parse("[export]\n\nflange_spin_deg = 3\n", &c, &err), -EINVAL);
	ck_assert_ptr_nonnull(strstr(err.msg, "e.conf:3"));
	ck_assert_int_eq(parse("[tool]\nroll_deg = 400\n", &c, &err), -ERANGE);
	ck_assert_ptr_nonnull(strstr(err.msg, "e.conf:2"));
	ck_assert_int_eq(parse("[export]\ntool_name = 9lives\n", &c, &err), -EINVAL);
	ck_assert_ptr_nonnull(strstr(err.msg, "e.conf:2"));
	ck_assert_int_eq(parse("[export]\nchild_frame = a b\n", &c, &err), -EINVAL);
	ck_assert_int_eq(parse("[export]\ntool_number = 0\n", &c, &err), -ERANGE);
}
END_TEST

static void rot_eq(const double *A, const double *B, double tol)
{
	int i;
	for (i = 0; i < 9; i++)
		ck_assert_double_eq_tol(A[i], B[i], tol);
}

START_TEST(rotation_round_trips)
{
	/* a grid of angles, the poles included */
	static const double a[] = {-179, -120, -90, -45, -1e-7, 0, 30, 89.999, 90, 135, 180};
	size_t i, j, k;

	for (i = 0; i < sizeof(a) / sizeof(a[0]); i++)
		for (j = 0; j < sizeof(a) / sizeof(a[0]); j++)
			for (k = 0; k < sizeof(a) / sizeof(a[0]); k++) {
				double rpy[3] = {a[i] * DEG, a[j] * DEG / 2, a[k] * DEG};
				double R[9], R2[9], out[3], q[4], v[3], n;
				hc_rot_from_rpy(rpy, R);
				hc_rot_to_rpy(R, out);
				ck_assert(out[1] >= -M_PI / 2 && out[1] <= M_PI / 2);
				hc_rot_from_rpy(out, R2);
				rot_eq(R, R2, 1e-9);
				hc_rot_to_quat(R, q);
				ck_assert(q[0] >= 0);
				ck_assert_double_eq_tol(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] +
							    q[3] * q[3],
							1, 1e-14);
				hc_rot_from_quat(q, R2);
				rot_eq(R, R2, 1e-12);
				hc_rot_to_rotvec(R, v);
				n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
				ck_assert(n <= M_PI + 1e-12);
				if (n > 1e-9) {
					/* the rotation vector's angle from the quaternion */
					ck_assert_double_eq_tol(n, 2 * acos(fmin(1, q[0])), 1e-7);
				}
			}
}
END_TEST

START_TEST(rpy_is_fixed_axes_xyz)
{
	/* roll 90 then yaw 90 about the fixed axes: x -> x -> y; y -> z -> z; z -> -y -> x */
	double R[9], rpy[3] = {M_PI / 2, 0, M_PI / 2};
	const double want[9] = {0, 0, 1, 1, 0, 0, 0, 1, 0};

	hc_rot_from_rpy(rpy, R);
	rot_eq(R, want, 1e-15);
}
END_TEST

START_TEST(frame_mapping)
{
	struct hc_export_cfg c;
	struct hc_export_frame fr;
	struct hc_error err;
	const double t[3] = {0.004, 0.0025, 0.1}, cov[3] = {4e-14, 1e-14, 9e-14};

	/* identity: the tool frame is the head offset; sigma from the covariance */
	ck_assert_int_eq(parse("", &c, &err), 0);
	hc_export_frame_make(&c, t, cov, &fr);
	ck_assert_double_eq_tol(fr.p[0], 0.004, 1e-18);
	ck_assert_double_eq_tol(fr.p[2], 0.1, 1e-18);
	ck_assert_double_eq_tol(fr.sigma[0], 2e-7, 1e-20);
	ck_assert_double_eq_tol(fr.sigma[1], 3e-7, 1e-20);
	ck_assert_double_eq(fr.sigma[2], 0);

	/* flange turned 90 deg about the end-link axis and 1 cm down the axis: flange x is the
	 * end link's y, flange y its -x */
	ck_assert_int_eq(parse("[export]\nflange_yaw_deg = 90\nflange_z_m = 0.01\n", &c, &err), 0);
	hc_export_frame_make(&c, t, cov, &fr);
	ck_assert_double_eq_tol(fr.p[0], 0.0025, 1e-15);
	ck_assert_double_eq_tol(fr.p[1], -0.004, 1e-15);
	ck_assert_double_eq_tol(fr.p[2], 0.09, 1e-15);
	ck_assert_double_eq_tol(fr.sigma[0], 3e-7, 1e-15);
	ck_assert_double_eq_tol(fr.sigma[1], 2e-7, 1e-15);
	ck_assert_double_eq_tol(fr.R[1], 1, 1e-15); /* tool x (end link x) is flange -y */
	ck_assert_double_eq_tol(fr.R[3], -1, 1e-15);

	/* flange z flipped (roll 180): y and z change sign */
	ck_assert_int_eq(parse("[export]\nflange_roll_deg = 180\n", &c, &err), 0);
	hc_export_frame_make(&c, t, cov, &fr);
	ck_assert_double_eq_tol(fr.p[0], 0.004, 1e-15);
	ck_assert_double_eq_tol(fr.p[1], -0.0025, 1e-15);
	ck_assert_double_eq_tol(fr.p[2], -0.1, 1e-15);
}
END_TEST

/* Write format f into a buffer and return it (static). */
static const char *written(enum hc_export_format f, const struct hc_export_cfg *c,
			   const struct hc_export_frame *fr)
{
	static char buf[8192];
	struct hc_export_meta m = {.id = "20261217T101010Z-000",
				   .robot = "cell1",
				   .date = "2026-12-17T10:10:10Z",
				   .config = "e.conf"};
	FILE *f2 = fmemopen(buf, sizeof(buf), "w");

	ck_assert_ptr_nonnull(f2);
	ck_assert_int_eq(hc_export_write(f2, f, c, &m, fr), 0);
	fclose(f2);
	return buf;
}

/* The first line that does not start with the comment prefix. */
static const char *body(const char *text, const char *prefix)
{
	const char *p = text;

	while (*p && !strncmp(p, prefix, strlen(prefix))) {
		/* the opening comment names what the issue asks for */
		p = strchr(p, '\n');
		ck_assert_ptr_nonnull(p);
		p++;
	}
	return p;
}

START_TEST(formats_parse_back)
{
	struct hc_export_cfg c;
	struct hc_export_frame fr;
	struct hc_error err;
	const double t[3] = {0.00401974, -0.00246995, 0.0875}, cov[3] = {1e-13, 0, 2.5e-13};
	double x, y, z, a, b, cc, q[4], rpy[3], R[9], v[3];
	const char *s, *bd;
	int n;

	ck_assert_int_eq(parse("[tool]\nroll_deg = 10\npitch_deg = -20\nyaw_deg = 30\n", &c, &err),
			 0);
	hc_export_frame_make(&c, t, cov, &fr);
	hc_rot_to_rpy(fr.R, rpy);

	s = written(HC_EXPORT_KUKA, &c, &fr);
	ck_assert_ptr_nonnull(strstr(s, "; headcal tool frame: calibration 20261217T101010Z-000"));
	ck_assert_ptr_nonnull(strstr(s, "robot cell1"));
	ck_assert_ptr_nonnull(strstr(s, "mm, deg"));
	ck_assert_ptr_nonnull(strstr(s, "x 0.0003162 mm"));
	bd = body(s, ";");
	ck_assert_int_eq(sscanf(bd, "$TOOL_DATA[%d]={X %lf,Y %lf,Z %lf,A %lf,B %lf,C %lf}", &n, &x,
				&y, &z, &a, &b, &cc),
			 7);
	ck_assert_int_eq(n, 1);
	ck_assert_double_eq_tol(x, 4.01974, 1e-6);
	ck_assert_double_eq_tol(y, -2.46995, 1e-6);
	ck_assert_double_eq_tol(z, 87.5, 1e-6);
	ck_assert_double_eq_tol(a, 30, 1e-6);
	ck_assert_double_eq_tol(b, -20, 1e-6);
	ck_assert_double_eq_tol(cc, 10, 1e-6);

	s = written(HC_EXPORT_FANUC, &c, &fr);
	bd = body(s, "!");
	ck_assert_int_eq(sscanf(bd, "UTOOL[%d] X %lf Y %lf Z %lf W %lf P %lf R %lf", &n, &x, &y, &z,
				&a, &b, &cc),
			 7);
	ck_assert_double_eq_tol(a, 10, 1e-6);
	ck_assert_double_eq_tol(b, -20, 1e-6);
	ck_assert_double_eq_tol(cc, 30, 1e-6);

	s = written(HC_EXPORT_ABB, &c, &fr);
	bd = body(s, "!");
	ck_assert_int_eq(sscanf(bd,
				"PERS tooldata tHeadcal:=[TRUE,[[%lf,%lf,%lf],[%lf,%lf,%lf,%lf]]",
				&x, &y, &z, &q[0], &q[1], &q[2], &q[3]),
			 7);
	ck_assert_double_eq_tol(z, 87.5, 1e-6);
	hc_rot_from_quat(q, R);
	rot_eq(R, fr.R, 1e-8);

	s = written(HC_EXPORT_UR, &c, &fr);
	bd = body(s, "#");
	ck_assert_int_eq(
	    sscanf(bd, "p[%lf, %lf, %lf, %lf, %lf, %lf]", &x, &y, &z, &v[0], &v[1], &v[2]), 6);
	ck_assert_double_eq_tol(x, 0.00401974, 1e-9);
	{
		double th = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), h = th / 2;
		double qq[4] = {cos(h), sin(h) * v[0] / th, sin(h) * v[1] / th, sin(h) * v[2] / th};
		hc_rot_from_quat(qq, R);
		rot_eq(R, fr.R, 1e-8);
	}

	s = written(HC_EXPORT_URDF, &c, &fr);
	ck_assert_ptr_nonnull(strstr(s, "<!-- headcal tool frame"));
	bd = strstr(s, "<origin xyz=\"");
	ck_assert_ptr_nonnull(bd);
	ck_assert_int_eq(
	    sscanf(bd, "<origin xyz=\"%lf %lf %lf\" rpy=\"%lf %lf %lf\"", &x, &y, &z, &a, &b, &cc),
	    6);
	ck_assert_double_eq_tol(a, 10 * DEG, 1e-9);
	ck_assert_double_eq_tol(cc, 30 * DEG, 1e-9);
	ck_assert_ptr_nonnull(strstr(s, "<parent link=\"flange\"/>"));

	s = written(HC_EXPORT_ROS, &c, &fr);
	bd = strstr(s, "rotation: {");
	ck_assert_ptr_nonnull(bd);
	ck_assert_int_eq(
	    sscanf(bd, "rotation: {x: %lf, y: %lf, z: %lf, w: %lf}", &q[1], &q[2], &q[3], &q[0]),
	    4);
	hc_rot_from_quat(q, R);
	rot_eq(R, fr.R, 1e-8);

	s = written(HC_EXPORT_JSON, &c, &fr);
	{
		struct json_object *o = json_tokener_parse(s), *tr;
		ck_assert_ptr_nonnull(o);
		ck_assert(json_object_object_get_ex(o, "translation_m", &tr));
		ck_assert_double_eq(json_object_get_double(json_object_array_get_idx(tr, 0)),
				    fr.p[0]);
		ck_assert(json_object_object_get_ex(o, "comment", &tr));
		ck_assert_ptr_nonnull(strstr(json_object_get_string(tr), "20261217T101010Z-000"));
		json_object_put(o);
	}
	ck_assert_int_eq(hc_export_format_parse("kuka"), HC_EXPORT_KUKA);
	ck_assert_int_eq(hc_export_format_parse("staubli"), -1);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("export");
	TCase *tc = tcase_create("export");

	tcase_add_test(tc, config_defaults_and_errors);
	tcase_add_test(tc, rotation_round_trips);
	tcase_add_test(tc, rpy_is_fixed_axes_xyz);
	tcase_add_test(tc, frame_mapping);
	tcase_add_test(tc, formats_parse_back);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
