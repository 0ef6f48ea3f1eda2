/* Config parsing: the INI layer (lines, duplicates, junk) and the robot/planner tables. */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <headcal/hc_config.h>
#include <headcal/hc_ini.h>
#include <headcal/hc_robot.h>

#define DEG (M_PI / 180.0)

static const char *example = "[robot]\n"
			     "name = scara1\n"
			     "kinematics = scara          ; scara | dh\n"
			     "l2_m = 0.30\n"
			     "l3_m = 0.20\n"
			     "\n"
			     "[joint q2]\n"
			     "min_deg = -140\n"
			     "max_deg = 140\n"
			     "error_deg = 0.01\n"
			     "\n"
			     "[joint q3]\n"
			     "min_deg = -150\n"
			     "max_deg = 150\n"
			     "error_deg = 0.01\n"
			     "\n"
			     "[planner]\n"
			     "metric = patent\n"
			     "singularity_margin_deg = 5\n"
			     "reach_margin_m = 0\n";

/* Parse text as a whole config (robot tables, then the unknown-key check). */
static int parse_text(const char *text, struct hc_robot *r, struct hc_planner_cfg *p,
		      struct hc_error *err)
{
	struct hc_ini *ini;
	int rc;

	hc_error_clear(err);
	ini = hc_ini_parse("t.conf", text, strlen(text), err);
	if (!ini)
		return err->code ? err->code : -EINVAL;
	rc = hc_robot_parse(ini, r, p, err);
	if (rc == 0)
		rc = hc_ini_check_all_used(ini, err);
	hc_ini_destroy(ini);
	return rc;
}

/* Replace the first occurrence of from with to in the example. */
static char *edit(const char *from, const char *to)
{
	const char *at = strstr(example, from);
	size_t n = strlen(example) - strlen(from) + strlen(to) + 1;
	char *out = malloc(n);

	ck_assert_ptr_nonnull(at);
	memcpy(out, example, (size_t)(at - example));
	strcpy(out + (at - example), to);
	strcat(out, at + strlen(from));
	return out;
}

static void expect_error(const char *text, const char *needle)
{
	struct hc_robot r;
	struct hc_planner_cfg p;
	struct hc_error err;
	int rc = parse_text(text, &r, &p, &err);

	ck_assert_int_lt(rc, 0);
	ck_assert_msg(strstr(err.msg, needle) != NULL, "error '%s' lacks '%s'", err.msg, needle);
}

START_TEST(example_parses)
{
	struct hc_robot r;
	struct hc_planner_cfg p;
	struct hc_error err;

	ck_assert_int_eq(parse_text(example, &r, &p, &err), 0);
	ck_assert_str_eq(r.name, "scara1");
	ck_assert_int_eq(r.kind, HC_KIN_SCARA);
	ck_assert_int_eq(r.n_joints, 4);
	ck_assert_double_eq_tol(r.l2, 0.30, 1e-15);
	ck_assert_double_eq_tol(r.l3, 0.20, 1e-15);
	ck_assert_double_eq_tol(r.joint[HC_Q2].min, -140 * DEG, 1e-15);
	ck_assert_double_eq_tol(r.joint[HC_Q3].max, 150 * DEG, 1e-15);
	ck_assert_double_eq_tol(r.joint[HC_Q3].error, 0.01 * DEG, 1e-18);
	ck_assert_int_eq(r.joint[HC_Q2].line, 7);
	/* joints and keys left out: no limit, zero error */
	ck_assert(isinf(r.joint[HC_Q4].min) && r.joint[HC_Q4].min < 0);
	ck_assert(isinf(r.joint[HC_Q1].max));
	ck_assert_double_eq(r.joint[HC_Q4].error, 0);
	ck_assert_int_eq(r.joint[HC_Q1].type, HC_JOINT_PRISMATIC);
	ck_assert_int_eq(p.metric, HC_METRIC_PATENT);
	ck_assert_double_eq_tol(p.singularity_margin, 5 * DEG, 1e-15);
	ck_assert_double_eq(p.reach_margin, 0);
}
END_TEST

START_TEST(errors_name_file_and_line)
{
	char *t;

	t = edit("l2_m = 0.30", "l2_m = -0.30");
	expect_error(t, "t.conf:4: [robot] l2_m = -0.3 is out of range");
	free(t);
	t = edit("l2_m = 0.30", "l2_m = 0.3x");
	expect_error(t, "t.conf:4: [robot] l2_m: '0.3x' is not a finite number");
	free(t);
	t = edit("max_deg = 140", "max_deg = -150");
	expect_error(t, "t.conf:9: [joint q2] max_deg = -150 is below min_deg = -140");
	free(t);
	t = edit("metric = patent", "metric = best");
	expect_error(t, "t.conf:18: [planner] metric: 'best' is not one of patent|worst|rms");
	free(t);
	t = edit("reach_margin_m = 0", "reach_margin_m = 0\nspeed = 3");
	expect_error(t, "t.conf:21: [planner] unknown key 'speed'");
	free(t);
	t = edit("[planner]", "[planer]");
	expect_error(t, "t.conf:17: unknown section [planer]");
	free(t);
	t = edit("l2_m = 0.30\n", "");
	expect_error(t, "t.conf:1: [robot] missing required key 'l2_m'");
	free(t);
	t = edit("min_deg = -140", "min_m = -140");
	expect_error(t, "t.conf:8: [joint q2] min_m is for prismatic joints");
	free(t);
	t = edit("error_deg = 0.01", "error_deg = 0.01\nerror_deg = 0.02");
	expect_error(t, "t.conf:11: [joint q2] key 'error_deg' given twice (first at line 10");
	free(t);
	t = edit("[joint q3]", "[joint q2]");
	expect_error(t, "t.conf:12: section [joint q2] given twice (first at line 7)");
	free(t);
	t = edit("kinematics = scara", "kinematics = delta");
	expect_error(t, "t.conf:3: [robot] kinematics: 'delta' is not one of scara|dh");
	free(t);
	t = edit("name = scara1", "name = scara 1/../x");
	expect_error(t, "t.conf:2: [robot] name 'scara 1/../x'");
	free(t);
	t = edit("[joint q3]", "[joint q5]");
	expect_error(t, "t.conf:12: unknown section [joint q5]");
	free(t);
	t = edit("l3_m = 0.20", "l3_m = 1e999");
	expect_error(t, "t.conf:5: [robot] l3_m: '1e999' is not a finite number");
	free(t);
}
END_TEST

START_TEST(syntax_and_junk)
{
	char junk[64];
	char longline[400];
	struct hc_error err;
	struct hc_ini *ini;

	expect_error("[robot]\nname = a\nthis line has no equals\n", "t.conf:3: syntax error");
	expect_error("name = a\n", "t.conf:1: key 'name' outside a [section]");
	expect_error("[robot\nname = a\n", "t.conf:1: section header without ']'");
	expect_error("", "missing section [robot]");
	memcpy(junk, "[robot]\nname = \0\x01\x02\xff\n", 20);
	hc_error_clear(&err);
	ini = hc_ini_parse("t.conf", junk, 20, &err);
	ck_assert_ptr_null(ini);
	ck_assert_msg(strstr(err.msg, "t.conf:2: line contains a NUL byte") != NULL, "%s", err.msg);
	memset(longline, 'a', sizeof(longline));
	memcpy(longline, "[robot]\nname = ", 15);
	longline[sizeof(longline) - 1] = '\0';
	expect_error(longline, "t.conf:2: line is too long");
}
END_TEST

START_TEST(dh_chain)
{
	const char *text = "[robot]\nname = arm\nkinematics = dh\n"
			   "[joint 1]\ntype = prismatic\nmin_m = 0\nmax_m = 0.2\nerror_m = 1e-6\n"
			   "[joint 2]\ntype = revolute\na_m = 0.3\nmin_deg = -140\nmax_deg = 140\n"
			   "[joint 3]\ntype = revolute\na_m = 0.2\nalpha_deg = 180\n"
			   "[joint 4]\ntype = revolute\n"
			   "[planner]\nheight_m = 0.1\n";
	struct hc_robot r;
	struct hc_planner_cfg p;
	struct hc_error err;
	char *t;

	ck_assert_int_eq(parse_text(text, &r, &p, &err), 0);
	ck_assert_int_eq(r.kind, HC_KIN_DH);
	ck_assert_int_eq(r.n_joints, 4);
	ck_assert_int_eq(r.joint[0].type, HC_JOINT_PRISMATIC);
	ck_assert_double_eq_tol(r.joint[0].max, 0.2, 1e-15);
	ck_assert_double_eq_tol(r.joint[2].alpha, M_PI, 1e-15);
	ck_assert_double_eq_tol(r.joint[1].a, 0.3, 1e-15);
	ck_assert_double_eq_tol(p.height, 0.1, 1e-15);
	t = strdup(text);
	*strstr(t, "type = revolute\na_m = 0.3") = 'T';
	expect_error(t, "t.conf:9: [joint 2] missing required key 'type'");
	free(t);
	expect_error(
	    "[robot]\nname = arm\nkinematics = dh\nl2_m = 0.3\n[joint 1]\ntype = revolute\n"
	    "[joint 2]\ntype = revolute\n",
	    "t.conf:4: [robot] unknown key 'l2_m'");
	expect_error("[robot]\nname = arm\nkinematics = dh\n[joint 1]\ntype = revolute\n"
		     "min_m = 0\n[joint 2]\ntype = revolute\n",
		     "t.conf:6: [joint 1] min_m is for prismatic joints; this joint is revolute");
}
END_TEST

START_TEST(integers_decimal_or_hex)
{
	long v;

	ck_assert_int_eq(hc_parse_long("0502", &v), 0);
	ck_assert_int_eq(v, 502);
	ck_assert_int_eq(hc_parse_long("08", &v), 0);
	ck_assert_int_eq(v, 8);
	ck_assert_int_eq(hc_parse_long("0x181", &v), 0);
	ck_assert_int_eq(v, 0x181);
	ck_assert_int_eq(hc_parse_long("-12", &v), 0);
	ck_assert_int_eq(v, -12);
	ck_assert_int_lt(hc_parse_long("12abc", &v), 0);
	ck_assert_int_lt(hc_parse_long("0x", &v), 0);
	ck_assert_int_lt(hc_parse_long("", &v), 0);
}
END_TEST

START_TEST(wrapped_limits)
{
	struct hc_joint j = {.type = HC_JOINT_REVOLUTE, .min = 100 * DEG, .max = 260 * DEG};

	ck_assert(hc_joint_admissible(&j, 180 * DEG, 0));
	ck_assert(hc_joint_admissible(&j, -180 * DEG, 0));
	ck_assert(hc_joint_admissible(&j, -100 * DEG, 0)); /* = 260 */
	ck_assert(hc_joint_admissible(&j, 100 * DEG, 0));
	ck_assert(!hc_joint_admissible(&j, 0, 0));
	ck_assert(!hc_joint_admissible(&j, -99 * DEG, 0));
	ck_assert(!hc_joint_admissible(&j, 99.999 * DEG, 0));
	ck_assert(hc_joint_admissible(&j, 99.999 * DEG, 0.002 * DEG));
	ck_assert_double_eq_tol(hc_joint_wrap(&j, -170 * DEG), 190 * DEG, 1e-12);
	j.min = -200 * DEG;
	j.max = 200 * DEG;
	ck_assert(hc_joint_admissible(&j, 0, 0) && hc_joint_admissible(&j, M_PI, 0));
	j.type = HC_JOINT_PRISMATIC;
	j.min = 0;
	j.max = 0.2;
	ck_assert(hc_joint_admissible(&j, 0.1, 0));
	ck_assert(!hc_joint_admissible(&j, 0.2 + 2 * M_PI, 0));
}
END_TEST

/* The last gate before a move request goes out: every joint inside its limits, as sent (no
 * wrapping); the refusal names the joint, its value and the limit in deg or mm. */
START_TEST(check_target)
{
	struct hc_robot r;
	struct hc_planner_cfg p;
	struct hc_error err;
	double q[4] = {0.05, 10 * DEG, 149.9 * DEG, 400 * DEG};
	char why[160];

	ck_assert_int_eq(parse_text(example, &r, &p, &err), 0);
	/* q1 and q4 have no limits in the example: any finite value */
	ck_assert_int_eq(hc_robot_check_target(&r, q, 4, why, sizeof(why)), 0);
	q[2] = 150 * DEG; /* on the limit: inside */
	ck_assert_int_eq(hc_robot_check_target(&r, q, 4, why, sizeof(why)), 0);
	q[2] = 152 * DEG;
	ck_assert_int_eq(hc_robot_check_target(&r, q, 4, why, sizeof(why)), -ERANGE);
	ck_assert_str_eq(why, "q3 = 152.0000 deg is above its limit 150.0000 deg");
	q[2] = 0;
	q[1] = -140.01 * DEG;
	ck_assert_int_eq(hc_robot_check_target(&r, q, 4, why, sizeof(why)), -ERANGE);
	ck_assert_str_eq(why, "q2 = -140.0100 deg is below its limit -140.0000 deg");
	/* 220 deg is -140 mod 360, but the controller would go to 220: refused */
	q[1] = 220 * DEG;
	ck_assert_int_eq(hc_robot_check_target(&r, q, 4, why, sizeof(why)), -ERANGE);
	ck_assert_str_eq(why, "q2 = 220.0000 deg is above its limit 140.0000 deg");
	q[1] = 0;
	q[0] = NAN;
	ck_assert_int_eq(hc_robot_check_target(&r, q, 4, why, sizeof(why)), -ERANGE);
	ck_assert_str_eq(why, "q1 = nan is not a number");
	q[0] = 0;
	ck_assert_int_eq(hc_robot_check_target(&r, q, 3, why, sizeof(why)), -EINVAL);
	ck_assert_str_eq(why, "the target has 3 joints, robot scara1 has 4");

	/* a chain: joints named by number, a prismatic one in mm */
	ck_assert_int_eq(parse_text("[robot]\nname = arm\nkinematics = dh\n"
				    "[joint 1]\ntype = prismatic\nmin_m = 0\nmax_m = 0.2\n"
				    "[joint 2]\ntype = revolute\na_m = 0.3\n"
				    "[planner]\nheight_m = 0.1\n",
				    &r, &p, &err),
			 0);
	q[0] = 0.2005;
	q[1] = 1000 * DEG;
	ck_assert_int_eq(hc_robot_check_target(&r, q, 2, why, sizeof(why)), -ERANGE);
	ck_assert_str_eq(why, "joint 1 = 200.5000 mm is above its limit 200.0000 mm");
	q[0] = 0.2;
	ck_assert_int_eq(hc_robot_check_target(&r, q, 2, why, sizeof(why)), 0);
}
END_TEST

/* In lcm motion mode every joint needs an [encoder] section: the error names the joint and
 * points at the [motion] mode key, or at the joint's section when lcm is the default. */
START_TEST(lcm_needs_every_encoder)
{
	static const char *const base =
	    "[robot]\nname = r1\nkinematics = scara\nl2_m = 0.3\nl3_m = 0.2\n" /* 1-5 */
	    "[joint q1]\nmin_m = -0.1\nmax_m = 0.1\n"			       /* 6-8 */
	    "[joint q3]\nmin_deg = -150\nmax_deg = 150\n"		       /* 9-11 */
	    "[can]\nbackend = local\nbus = /tmp/x\n"			       /* 12-14 */
	    "[encoder q1]\nnode_id = 1\ncounts_per_m = 1e7\n"		       /* 15-17 */
	    "[encoder q2]\nnode_id = 2\ncounts_per_rev = 1048576\n"	       /* 18-20 */
	    "[encoder q4]\nnode_id = 4\ncounts_per_rev = 1048576\n";	       /* 21-23 */
	static struct hc_config cfg;
	struct hc_error err;
	char text[1024];

	/* q3 has no encoder; lcm is the default: at q3's section */
	hc_error_clear(&err);
	ck_assert_int_eq(hc_config_parse("m.conf", base, strlen(base), &cfg, &err), -EINVAL);
	ck_assert_str_eq(err.msg, "m.conf:9: joint q3 has no [encoder q3] section, and [motion] "
				  "mode is lcm (the default): every move is checked on the "
				  "encoders (add it, or set [motion] mode = manual)");
	/* said in so many words: at the key */
	snprintf(text, sizeof(text), "%s[motion]\n\nmode = lcm\n", base);
	hc_error_clear(&err);
	ck_assert_int_eq(hc_config_parse("m.conf", text, strlen(text), &cfg, &err), -EINVAL);
	ck_assert_str_eq(err.msg,
			 "m.conf:26: [motion] mode = lcm, but joint q3 has no [encoder q3] "
			 "section: every move is checked on the encoders (add it, or use "
			 "mode = manual)");
	/* manual mode: the operator's confirm is what moves on; no encoder needed for q3 */
	snprintf(text, sizeof(text), "%s[motion]\nmode = manual\n", base);
	hc_error_clear(&err);
	ck_assert_msg(hc_config_parse("m.conf", text, strlen(text), &cfg, &err) == 0, "%s",
		      err.msg);
	/* with q3's encoder, lcm loads */
	snprintf(text, sizeof(text), "%s[encoder q3]\nnode_id = 3\ncounts_per_rev = 1048576\n",
		 base);
	hc_error_clear(&err);
	ck_assert_msg(hc_config_parse("m.conf", text, strlen(text), &cfg, &err) == 0, "%s",
		      err.msg);
	ck_assert_int_eq(cfg.can.n_encoders, 4);
	/* q2 has no [joint] section: the error points at [can] */
	snprintf(text, sizeof(text), "%s", base);
	memcpy(strstr(text, "[encoder q2]"), "[encoder q3]", 12);
	hc_error_clear(&err);
	ck_assert_int_eq(hc_config_parse("m.conf", text, strlen(text), &cfg, &err), -EINVAL);
	ck_assert_msg(strstr(err.msg, "m.conf:12: joint q2 has no [encoder q2] section") != NULL,
		      "%s", err.msg);
	/* without [can] the config plans, it does not move: not asked */
	snprintf(text, sizeof(text), "%.*s", (int)(strstr(base, "[can]") - base), base);
	hc_error_clear(&err);
	ck_assert_msg(hc_config_parse("m.conf", text, strlen(text), &cfg, &err) == 0, "%s",
		      err.msg);
}
END_TEST

/* A probe read-back that may last longer than the cycle waits for it is a config error. */
START_TEST(probe_read_back_within_the_cycle_timeout)
{
	static const char *const base =
	    "[robot]\nname = r1\nkinematics = scara\nl2_m = 0.3\nl3_m = 0.2\n"		 /* 1-5 */
	    "[modbus gw]\ntype = tcp\nhost = 127.0.0.1\n"				 /* 6-8 */
	    "[sensor gx]\nbus = gw\naddress = 0\ntype = int32\nscale = 1e-7\naxis = x\n" /* 9-14 */
	    "stroke_m = 0.012\nextend_coil = 0\nprobe_state = 1\n"			 /* 15-17 */
	    "probe_timeout_ms = 1500\nextend_settle_ms = 500\n"				 /* 18-19 */
	    "[cycle]\nprobe_timeout_s = %s\n";
	static struct hc_config cfg;
	struct hc_error err;
	char text[1024];

	snprintf(text, sizeof(text), base, "2.5");
	hc_error_clear(&err);
	ck_assert_msg(hc_config_parse("p.conf", text, strlen(text), &cfg, &err) == 0, "%s",
		      err.msg);
	snprintf(text, sizeof(text), base, "2");
	hc_error_clear(&err);
	ck_assert_int_eq(hc_config_parse("p.conf", text, strlen(text), &cfg, &err), -EINVAL);
	ck_assert_str_eq(err.msg, "p.conf:9: [sensor gx] probe_timeout_ms = 1500 and "
				  "extend_settle_ms = 500 take 2.0 s, not less than [cycle] "
				  "probe_timeout_s = 2.0: the cycle would give up first");
}
END_TEST

int main(void)
{
	Suite *s = suite_create("config");
	TCase *tc = tcase_create("core");

	tcase_add_test(tc, example_parses);
	tcase_add_test(tc, errors_name_file_and_line);
	tcase_add_test(tc, syntax_and_junk);
	tcase_add_test(tc, dh_chain);
	tcase_add_test(tc, wrapped_limits);
	tcase_add_test(tc, integers_decimal_or_hex);
	tcase_add_test(tc, check_target);
	tcase_add_test(tc, lcm_needs_every_encoder);
	tcase_add_test(tc, probe_read_back_within_the_cycle_timeout);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
