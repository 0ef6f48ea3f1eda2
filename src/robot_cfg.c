/* [robot], [joint ...], [tool] and [planner] as config tables: the robot model and the planner's
 * settings in metres and radians; and the joint-limit rules (admissible mod 360, wrapping). */
#include <headcal/hc_robot.h>

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#define DEG   (M_PI / 180.0)
#define NOKEY -1

static const char *const kinematics_names[] = {"scara", "dh", NULL};
static const char *const metric_names[] = {"patent", "worst", "rms", NULL};
static const char *const joint_type_names[] = {"revolute", "prismatic", NULL};

static const struct hc_cfg_key robot_keys[] = {
    {.name = "name",
     .type = HC_CFG_STRING,
     .offset = offsetof(struct hc_robot, name),
     .size = 33,
     .required = 1,
     .present_offset = NOKEY,
     .help = "robot name: letters, digits, '_' or '-'; it names the LCM channels"},
    {.name = "kinematics",
     .type = HC_CFG_ENUM,
     .offset = offsetof(struct hc_robot, kind),
     .choices = kinematics_names,
     .required = 1,
     .present_offset = NOKEY,
     .help = "scara | dh"},
};

static const struct hc_cfg_key scara_keys[] = {
    {.name = "l2_m",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_robot, l2),
     .min = 1e-4,
     .max = 100,
     .required = 1,
     .present_offset = NOKEY,
     .help = "length of link 2 (shoulder to elbow), m"},
    {.name = "l3_m",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_robot, l3),
     .min = 1e-4,
     .max = 100,
     .required = 1,
     .present_offset = NOKEY,
     .help = "length of link 3 (elbow to end-link axis), m"},
};

static const struct hc_cfg_key tool_keys[] = {
    {.name = "x_m",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_robot, tool[0]),
     .min = -10,
     .max = 10,
     .present_offset = NOKEY,
     .help = "head offset x, end-link frame, m"},
    {.name = "y_m",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_robot, tool[1]),
     .min = -10,
     .max = 10,
     .present_offset = NOKEY,
     .help = "head offset y, end-link frame, m"},
    {.name = "z_m",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_robot, tool[2]),
     .min = -10,
     .max = 10,
     .present_offset = NOKEY,
     .help = "head offset z, end-link frame, m"},
};

static const struct hc_cfg_key planner_keys[] = {
    {.name = "metric",
     .type = HC_CFG_ENUM,
     .offset = offsetof(struct hc_planner_cfg, metric),
     .choices = metric_names,
     .def = HC_METRIC_PATENT,
     .present_offset = NOKEY,
     .help = "patent | worst | rms"},
    {.name = "singularity_margin_deg",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_planner_cfg, singularity_margin),
     .def = 5,
     .min = 0,
     .max = 89,
     .scale = DEG,
     .present_offset = NOKEY,
     .help = "keep |sin(elbow angle)| >= sin(margin)"},
    {.name = "reach_margin_m",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_planner_cfg, reach_margin),
     .def = 0,
     .min = 0,
     .max = 10,
     .present_offset = NOKEY,
     .help = "distance kept from full reach and from the inner hole, m"},
    {.name = "height_m",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_planner_cfg, height),
     .def = 0,
     .min = -100,
     .max = 100,
     .present_offset = NOKEY,
     .help = "height of the measuring plane (dh); q1 at the stations (scara), m"},
    {.name = "starts",
     .type = HC_CFG_INT,
     .offset = offsetof(struct hc_planner_cfg, starts),
     .def = 24,
     .min = 1,
     .max = 10000,
     .present_offset = NOKEY,
     .help = "multistart count of the numerical planner"},
    {.name = "seed",
     .type = HC_CFG_INT,
     .offset = offsetof(struct hc_planner_cfg, seed),
     .def = 1,
     .min = 0,
     .max = 2147483647,
     .present_offset = NOKEY,
     .help = "seed of the numerical planner's starts"},
};

#define N(a) (sizeof(a) / sizeof((a)[0]))

/* Joint keys are read into this staging struct in the user's units, then checked. */
struct joint_cfg {
	int type;
	double min, max, error;
	int has_min, has_max;
	double a, alpha, d, theta;
};

static const struct hc_cfg_key joint_revolute_keys[] = {
    {.name = "min_deg",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct joint_cfg, min),
     .min = -3600,
     .max = 3600,
     .present_offset = offsetof(struct joint_cfg, has_min),
     .help = "lower limit, deg (inclusive)"},
    {.name = "max_deg",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct joint_cfg, max),
     .min = -3600,
     .max = 3600,
     .present_offset = offsetof(struct joint_cfg, has_max),
     .help = "upper limit, deg (inclusive)"},
    {.name = "error_deg",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct joint_cfg, error),
     .min = 0,
     .max = 90,
     .present_offset = NOKEY,
     .help = "joint error, deg: bound (patent, worst) or 1 sigma (rms)"},
};

static const struct hc_cfg_key joint_prismatic_keys[] = {
    {.name = "min_m",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct joint_cfg, min),
     .min = -100,
     .max = 100,
     .present_offset = offsetof(struct joint_cfg, has_min),
     .help = "lower limit, m (inclusive)"},
    {.name = "max_m",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct joint_cfg, max),
     .min = -100,
     .max = 100,
     .present_offset = offsetof(struct joint_cfg, has_max),
     .help = "upper limit, m (inclusive)"},
    {.name = "error_m",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct joint_cfg, error),
     .min = 0,
     .max = 1,
     .present_offset = NOKEY,
     .help = "joint error, m: bound (patent, worst) or 1 sigma (rms)"},
};

static const struct hc_cfg_key joint_dh_keys[] = {
    {.name = "type",
     .type = HC_CFG_ENUM,
     .offset = offsetof(struct joint_cfg, type),
     .choices = joint_type_names,
     .required = 1,
     .present_offset = NOKEY,
     .help = "revolute | prismatic"},
    {.name = "a_m",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct joint_cfg, a),
     .min = -100,
     .max = 100,
     .present_offset = NOKEY,
     .help = "DH link length a, m"},
    {.name = "alpha_deg",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct joint_cfg, alpha),
     .min = -360,
     .max = 360,
     .present_offset = NOKEY,
     .help = "DH link twist alpha, deg"},
    {.name = "d_m",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct joint_cfg, d),
     .min = -100,
     .max = 100,
     .present_offset = NOKEY,
     .help = "DH link offset d, m"},
    {.name = "theta_deg",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct joint_cfg, theta),
     .min = -360,
     .max = 360,
     .present_offset = NOKEY,
     .help = "DH joint angle offset, deg"},
};

/* A key that belongs to the other joint type gets a message that says so, not "unknown". */
static int wrong_unit_key(struct hc_ini *ini, int sec, const char *secname, int type,
			  struct hc_error *err)
{
	const struct hc_cfg_key *other =
	    type == HC_JOINT_REVOLUTE ? joint_prismatic_keys : joint_revolute_keys;
	size_t k;

	for (k = 0; k < N(joint_revolute_keys); k++) {
		int line;
		if (hc_ini_get(ini, sec, other[k].name, &line))
			return hc_error_set(err, -EINVAL,
					    "%s:%d: [%s] %s is for %s joints; this joint is %s",
					    hc_ini_name(ini), line, secname, other[k].name,
					    type == HC_JOINT_REVOLUTE ? "prismatic" : "revolute",
					    joint_type_names[type]);
	}
	return 0;
}

static int parse_joint(struct hc_ini *ini, const char *secname, int dh, int fixed_type,
		       struct hc_joint *j, struct hc_error *err)
{
	int sec = hc_ini_find_section(ini, secname);
	struct joint_cfg c = {0};
	const struct hc_cfg_key *lim;
	double scale;
	int rc;

	j->line = hc_ini_section_line(ini, sec);
	if (dh) {
		if (sec < 0)
			return hc_error_set(err, -EINVAL, "%s: missing section [%s]",
					    hc_ini_name(ini), secname);
		rc = hc_cfg_apply(ini, sec, secname, joint_dh_keys, N(joint_dh_keys), &c, err);
		if (rc < 0)
			return rc;
	} else {
		c.type = fixed_type;
	}
	rc = wrong_unit_key(ini, sec, secname, c.type, err);
	if (rc < 0)
		return rc;
	lim = c.type == HC_JOINT_REVOLUTE ? joint_revolute_keys : joint_prismatic_keys;
	rc = hc_cfg_apply(ini, sec, secname, lim, N(joint_revolute_keys), &c, err);
	if (rc < 0)
		return rc;
	if (c.has_min && c.has_max && c.min > c.max) {
		int line = 0;
		hc_ini_get(ini, sec, lim[1].name, &line);
		return hc_error_set(err, -EINVAL, "%s:%d: [%s] %s = %g is below %s = %g",
				    hc_ini_name(ini), line, secname, lim[1].name, c.max,
				    lim[0].name, c.min);
	}
	scale = c.type == HC_JOINT_REVOLUTE ? DEG : 1.0;
	j->type = c.type;
	j->min = c.has_min ? c.min * scale : -INFINITY;
	j->max = c.has_max ? c.max * scale : INFINITY;
	j->error = c.error * scale;
	j->a = c.a;
	j->alpha = c.alpha * DEG;
	j->d = c.d;
	j->theta = c.theta * DEG;
	return 0;
}

static int check_name(struct hc_ini *ini, const struct hc_robot *r, struct hc_error *err)
{
	int sec = hc_ini_find_section(ini, "robot");
	int line = 0;
	const char *p;

	hc_ini_get(ini, sec, "name", &line);
	if (!r->name[0])
		return hc_error_set(err, -EINVAL, "%s:%d: [robot] name is empty", hc_ini_name(ini),
				    line);
	for (p = r->name; *p; p++)
		if (!isalnum((unsigned char)*p) && *p != '_' && *p != '-')
			return hc_error_set(err, -EINVAL,
					    "%s:%d: [robot] name '%s': use letters, digits, '_' "
					    "or '-' (it names the LCM channels)",
					    hc_ini_name(ini), line, r->name);
	return 0;
}

int hc_robot_parse(struct hc_ini *ini, struct hc_robot *robot, struct hc_planner_cfg *plan,
		   struct hc_error *err)
{
	int sec_robot = hc_ini_find_section(ini, "robot");
	int rc, i;

	memset(robot, 0, sizeof(*robot));
	memset(plan, 0, sizeof(*plan));
	if (sec_robot < 0)
		return hc_error_set(err, -EINVAL, "%s: missing section [robot]", hc_ini_name(ini));
	rc = hc_cfg_apply(ini, sec_robot, "robot", robot_keys, N(robot_keys), robot, err);
	if (rc < 0)
		return rc;
	rc = check_name(ini, robot, err);
	if (rc < 0)
		return rc;

	if (robot->kind == HC_KIN_SCARA) {
		static const char *const names[] = {"q1", "q2", "q3", "q4"};
		rc = hc_cfg_apply(ini, sec_robot, "robot", scara_keys, N(scara_keys), robot, err);
		if (rc < 0)
			return rc;
		robot->n_joints = 4;
		for (i = 0; i < 4; i++) {
			char secname[32];
			snprintf(robot->joint[i].name, sizeof(robot->joint[i].name), "%s",
				 names[i]);
			snprintf(secname, sizeof(secname), "joint %s", names[i]);
			rc = parse_joint(ini, secname, 0,
					 i == HC_Q1 ? HC_JOINT_PRISMATIC : HC_JOINT_REVOLUTE,
					 &robot->joint[i], err);
			if (rc < 0)
				return rc;
		}
	} else {
		int n = 0;
		for (i = 1; i <= HC_MAX_JOINTS + 1; i++) {
			char secname[32];
			snprintf(secname, sizeof(secname), "joint %d", i);
			if (hc_ini_find_section(ini, secname) < 0)
				break;
			if (i > HC_MAX_JOINTS)
				return hc_error_set(
				    err, -EINVAL, "%s:%d: [%s]: at most %d joints are supported",
				    hc_ini_name(ini),
				    hc_ini_section_line(ini, hc_ini_find_section(ini, secname)),
				    secname, HC_MAX_JOINTS);
			snprintf(robot->joint[n].name, sizeof(robot->joint[n].name), "%d", i);
			rc = parse_joint(ini, secname, 1, 0, &robot->joint[n], err);
			if (rc < 0)
				return rc;
			n++;
		}
		if (n < 2)
			return hc_error_set(
			    err, -EINVAL,
			    "%s:%d: [robot] kinematics = dh needs sections [joint 1], "
			    "[joint 2], ... in chain order (found %d)",
			    hc_ini_name(ini), hc_ini_section_line(ini, sec_robot), n);
		robot->n_joints = n;
	}

	rc = hc_cfg_apply(ini, hc_ini_find_section(ini, "tool"), "tool", tool_keys, N(tool_keys),
			  robot, err);
	if (rc < 0)
		return rc;
	rc = hc_cfg_apply(ini, hc_ini_find_section(ini, "planner"), "planner", planner_keys,
			  N(planner_keys), plan, err);
	if (rc < 0)
		return rc;
	return 0;
}

static void print_limit(FILE *out, const char *key, double v, double scale)
{
	if (isfinite(v))
		fprintf(out, "%s = %.10g\n", key, v / scale);
}

void hc_robot_print(FILE *out, const struct hc_robot *r, const struct hc_planner_cfg *plan)
{
	int i;

	hc_cfg_print(out, "robot", robot_keys, N(robot_keys), r);
	if (r->kind == HC_KIN_SCARA) {
		fprintf(out, "l2_m = %.10g\nl3_m = %.10g\n\n", r->l2, r->l3);
	}
	for (i = 0; i < r->n_joints; i++) {
		const struct hc_joint *j = &r->joint[i];
		int rev = j->type == HC_JOINT_REVOLUTE;
		double s = rev ? DEG : 1.0;

		fprintf(out, "[joint %s]\n", j->name);
		if (r->kind == HC_KIN_DH)
			fprintf(out,
				"type = %s\na_m = %.10g\nalpha_deg = %.10g\nd_m = %.10g\n"
				"theta_deg = %.10g\n",
				joint_type_names[j->type], j->a, j->alpha / DEG, j->d,
				j->theta / DEG);
		print_limit(out, rev ? "min_deg" : "min_m", j->min, s);
		print_limit(out, rev ? "max_deg" : "max_m", j->max, s);
		fprintf(out, "%s = %.10g\n\n", rev ? "error_deg" : "error_m", j->error / s);
	}
	hc_cfg_print(out, "tool", tool_keys, N(tool_keys), r);
	hc_cfg_print(out, "planner", planner_keys, N(planner_keys), plan);
}

int hc_joint_admissible(const struct hc_joint *j, double q, double tol)
{
	double k;

	if (!isfinite(q))
		return 0;
	if (j->type == HC_JOINT_PRISMATIC || !isfinite(j->min) || !isfinite(j->max)) {
		if (j->type == HC_JOINT_REVOLUTE && (!isfinite(j->min) || !isfinite(j->max)))
			return 1; /* an angle with an open side reaches every value mod 2pi */
		return q >= j->min - tol && q <= j->max + tol;
	}
	if (j->max - j->min >= 2 * M_PI - tol)
		return 1;
	/* smallest representative q + k 2pi that is >= min - tol */
	k = ceil((j->min - tol - q) / (2 * M_PI));
	q += k * 2 * M_PI;
	return q <= j->max + tol;
}

double hc_wrap_period(double q, double period, double min, double max)
{
	double k, r;

	if (!isfinite(q) || !(period > 0))
		return q;
	if (!isfinite(min) && !isfinite(max))
		return remainder(q, period);
	if (!isfinite(min) || !isfinite(max)) {
		double ref = isfinite(min) ? min : max - period;
		k = ceil((ref - q) / period);
		return q + k * period;
	}
	k = ceil((min - 1e-12 - q) / period);
	r = q + k * period;
	return r <= max + 1e-12 ? r : q;
}

double hc_joint_wrap(const struct hc_joint *j, double q)
{
	if (j->type == HC_JOINT_PRISMATIC)
		return q;
	return hc_wrap_period(q, 2 * M_PI, j->min, j->max);
}

const char *hc_metric_name(enum hc_metric m)
{
	return m >= HC_METRIC_PATENT && m <= HC_METRIC_RMS ? metric_names[m] : "?";
}

const char *hc_axis_name(enum hc_axis a)
{
	return a == HC_AXIS_X ? "x" : a == HC_AXIS_Y ? "y" : "?";
}
