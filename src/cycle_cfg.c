/* [cycle] and [motion]: the measurement cycle's keys, in the user's units. */
#include "hc_cycle.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <string.h>

#define DEG   (M_PI / 180.0)
#define NOKEY -1
#define N(a)  (sizeof(a) / sizeof((a)[0]))

static const char *const mode_names[] = {"hold", "reapproach", NULL};
static const char *const motion_names[] = {"lcm", "manual", NULL};

/* Staging struct: seconds as doubles, converted to ns after the table is applied. */
struct cycle_user {
	int mode, repeats, read_retries;
	double sensor_sigma, tol_rad, tol_m, speed_rad, speed_m, settle_s;
	double plan_s, settle_timeout_s, probe_s, read_s, compute_s;
	int motion;
	double move_s, confirm_s, manual_tol_rad, manual_tol_m, approach_m;
	char key_file[HC_CYCLE_PATH_MAX];
	int authenticate;
	double target_sigma;
	int max_repeats;
	int extend_while_settling;
};

#define D(field) offsetof(struct cycle_user, field)

static const struct hc_cfg_key cycle_keys[] = {
    {.name = "mode",
     .type = HC_CFG_ENUM,
     .offset = D(mode),
     .choices = mode_names,
     .def = HC_EVAL_HOLD,
     .present_offset = NOKEY,
     .help = "hold (only the end link turns) | reapproach (the arm moves away and back)"},
    {.name = "repeats",
     .type = HC_CFG_INT,
     .offset = D(repeats),
     .def = 3,
     .min = 1,
     .max = HC_EVAL_MAX_PAIRS,
     .present_offset = NOKEY,
     .help = "pairs of readings per axis"},
    {.name = "read_retries",
     .type = HC_CFG_INT,
     .offset = D(read_retries),
     .def = 2,
     .min = 0,
     .max = 20,
     .present_offset = NOKEY,
     .help = "further attempts when a reading is rejected"},
    {.name = "sensor_sigma_um",
     .type = HC_CFG_DOUBLE,
     .offset = D(sensor_sigma),
     .def = 0.5,
     .min = 0,
     .max = 1e4,
     .scale = 1e-6,
     .present_offset = NOKEY,
     .help = "noise of one averaged sensor reading (1 sigma), for the predicted uncertainty, um"},
    {.name = "settle_tolerance_deg",
     .type = HC_CFG_DOUBLE,
     .offset = D(tol_rad),
     .def = 0.01,
     .min = 1e-6,
     .max = 10,
     .scale = DEG,
     .present_offset = NOKEY,
     .help = "settled: every revolute joint within this of the target, deg"},
    {.name = "settle_tolerance_mm",
     .type = HC_CFG_DOUBLE,
     .offset = D(tol_m),
     .def = 0.01,
     .min = 1e-6,
     .max = 100,
     .scale = 1e-3,
     .present_offset = NOKEY,
     .help = "settled: every prismatic joint within this of the target, mm"},
    {.name = "settle_speed_deg_s",
     .type = HC_CFG_DOUBLE,
     .offset = D(speed_rad),
     .def = 0.05,
     .min = 1e-6,
     .max = 100,
     .scale = DEG,
     .present_offset = NOKEY,
     .help = "settled: every revolute joint slower than this, deg/s"},
    {.name = "settle_speed_mm_s",
     .type = HC_CFG_DOUBLE,
     .offset = D(speed_m),
     .def = 0.05,
     .min = 1e-6,
     .max = 1000,
     .scale = 1e-3,
     .present_offset = NOKEY,
     .help = "settled: every prismatic joint slower than this, mm/s"},
    {.name = "settle_time_s",
     .type = HC_CFG_DOUBLE,
     .offset = D(settle_s),
     .def = 0.3,
     .min = 0,
     .max = 60,
     .present_offset = NOKEY,
     .help = "settled: position and speed held this long, s"},
    {.name = "plan_timeout_s",
     .type = HC_CFG_DOUBLE,
     .offset = D(plan_s),
     .def = 30,
     .min = 0.01,
     .max = 3600,
     .present_offset = NOKEY,
     .help = "planning may take this, s"},
    {.name = "settle_timeout_s",
     .type = HC_CFG_DOUBLE,
     .offset = D(settle_timeout_s),
     .def = 20,
     .min = 0.01,
     .max = 3600,
     .present_offset = NOKEY,
     .help = "the robot must settle within this after a move, s"},
    {.name = "probe_timeout_s",
     .type = HC_CFG_DOUBLE,
     .offset = D(probe_s),
     .def = 5,
     .min = 0.01,
     .max = 600,
     .present_offset = NOKEY,
     .help = "the probe coil must report within this, s"},
    {.name = "read_timeout_s",
     .type = HC_CFG_DOUBLE,
     .offset = D(read_s),
     .def = 10,
     .min = 0.01,
     .max = 600,
     .present_offset = NOKEY,
     .help = "sampling a sensor may take this, s"},
    {.name = "compute_timeout_s",
     .type = HC_CFG_DOUBLE,
     .offset = D(compute_s),
     .def = 10,
     .min = 0.01,
     .max = 600,
     .present_offset = NOKEY,
     .help = "computing and storing the result may take this, s"},
    {.name = "target_sigma_um",
     .type = HC_CFG_DOUBLE,
     .offset = D(target_sigma),
     .def = 0,
     .min = 0,
     .max = 1e4,
     .scale = 1e-6,
     .present_offset = NOKEY,
     .help = "stop repeating pairs when each axis's half-difference and registration are "
	     "known to this (1 sigma, predicted and observed), um; 0: always `repeats` pairs"},
    {.name = "max_repeats",
     .type = HC_CFG_INT,
     .offset = D(max_repeats),
     .def = 10,
     .min = 2,
     .max = HC_EVAL_MAX_PAIRS,
     .present_offset = NOKEY,
     .help = "with target_sigma_um: pairs per axis at most"},
    {.name = "extend_while_settling",
     .type = HC_CFG_BOOL,
     .offset = D(extend_while_settling),
     .def = 0,
     .present_offset = NOKEY,
     .help = "extend the probe once the encoders are within tolerance at a station, while "
	     "the settle window runs (only where a probe may be out while the arm comes to rest)"},
};

static const struct hc_cfg_key motion_keys[] = {
    {.name = "mode",
     .type = HC_CFG_ENUM,
     .offset = D(motion),
     .choices = motion_names,
     .def = HC_MOTION_LCM,
     .present_offset = NOKEY,
     .help = "lcm (move requests to the controller) | manual (the operator jogs and "
	     "confirms)"},
    {.name = "move_timeout_s",
     .type = HC_CFG_DOUBLE,
     .offset = D(move_s),
     .def = 60,
     .min = 0.01,
     .max = 3600,
     .present_offset = NOKEY,
     .help = "a move request must be done within this, s"},
    {.name = "confirm_timeout_s",
     .type = HC_CFG_DOUBLE,
     .offset = D(confirm_s),
     .def = 600,
     .min = 0.01,
     .max = 86400,
     .present_offset = NOKEY,
     .help = "manual: the operator must confirm within this, s"},
    {.name = "confirm_tolerance_deg",
     .type = HC_CFG_DOUBLE,
     .offset = D(manual_tol_rad),
     .def = 0.05,
     .min = 1e-6,
     .max = 30,
     .scale = DEG,
     .present_offset = NOKEY,
     .help = "manual: a confirm is accepted with every revolute joint this close, deg"},
    {.name = "confirm_tolerance_mm",
     .type = HC_CFG_DOUBLE,
     .offset = D(manual_tol_m),
     .def = 0.05,
     .min = 1e-6,
     .max = 1000,
     .scale = 1e-3,
     .present_offset = NOKEY,
     .help = "manual: a confirm is accepted with every prismatic joint this close, mm"},
    {.name = "approach_mm",
     .type = HC_CFG_DOUBLE,
     .offset = D(approach_m),
     .def = 10,
     .min = -1000,
     .max = 1000,
     .scale = 1e-3,
     .present_offset = NOKEY,
     .help = "the approach pose lies this far from the station along the axis, towards "
	     "the base (negative: away from it), mm"},
    {.name = "key_file",
     .type = HC_CFG_STRING,
     .offset = D(key_file),
     .size = HC_CYCLE_PATH_MAX,
     .def_str = "",
     .present_offset = NOKEY,
     .help = "lcm: the robot-controller link key (headcal keygen FILE; docs/security.md)"},
    {.name = "authenticate",
     .type = HC_CFG_BOOL,
     .offset = D(authenticate),
     .def = 1,
     .present_offset = NOKEY,
     .help = "lcm: sign move requests and take only signed move status (no: anyone on the "
	     "LCM network can move the robot)"},
};

static int64_t ns(double s)
{
	return (int64_t)llround(s * 1e9);
}

int hc_cycle_cfg_parse(struct hc_ini *ini, const struct hc_robot *r, struct hc_cycle_cfg *cfg,
		       struct hc_error *err)
{
	struct cycle_user u;
	int rc, j;

	memset(&u, 0, sizeof(u));
	memset(cfg, 0, sizeof(*cfg));
	rc = hc_cfg_apply(ini, hc_ini_find_section(ini, "cycle"), "cycle", cycle_keys,
			  N(cycle_keys), &u, err);
	if (rc == 0)
		rc = hc_cfg_apply(ini, hc_ini_find_section(ini, "motion"), "motion", motion_keys,
				  N(motion_keys), &u, err);
	if (rc < 0)
		return rc;
	cfg->motion = (enum hc_motion_mode)u.motion;
	cfg->mode = (enum hc_eval_mode)u.mode;
	cfg->repeats = u.repeats;
	/* the sensor module samples and applies each sensor's own spread limit */
	cfg->samples = 1;
	cfg->max_spread = INFINITY;
	cfg->read_retries = u.read_retries;
	cfg->sensor_sigma = u.sensor_sigma;
	cfg->tol_rad = u.tol_rad;
	cfg->tol_m = u.tol_m;
	cfg->speed_rad = u.speed_rad;
	cfg->speed_m = u.speed_m;
	cfg->settle_ns = ns(u.settle_s);
	cfg->manual_tol_rad = u.manual_tol_rad;
	cfg->manual_tol_m = u.manual_tol_m;
	cfg->plan_timeout_ns = ns(u.plan_s);
	cfg->move_timeout_ns = ns(u.move_s);
	cfg->settle_timeout_ns = ns(u.settle_timeout_s);
	cfg->confirm_timeout_ns = ns(u.confirm_s);
	cfg->probe_timeout_ns = ns(u.probe_s);
	cfg->read_timeout_ns = ns(u.read_s);
	cfg->compute_timeout_ns = ns(u.compute_s);
	cfg->approach_m = u.approach_m;
	snprintf(cfg->key_file, sizeof(cfg->key_file), "%s", u.key_file);
	cfg->authenticate = u.authenticate;
	cfg->target_sigma = u.target_sigma;
	cfg->max_repeats = u.max_repeats;
	cfg->extend_while_settling = u.extend_while_settling;
	hc_ini_get(ini, hc_ini_find_section(ini, "motion"), "mode", &cfg->mode_line);
	{
		int line = 0;
		hc_ini_get(ini, hc_ini_find_section(ini, "motion"), "key_file", &line);
		cfg->key_line = line;
	}
	cfg->n_joints = r->n_joints;
	for (j = 0; j < r->n_joints && j < HC_MAX_JOINTS; j++) {
		if (r->joint[j].type == HC_JOINT_PRISMATIC)
			cfg->prismatic_mask |= 1u << j;
		cfg->encoder_mask |= 1u << j;
		snprintf(cfg->joint_name[j], sizeof(cfg->joint_name[j]), "%s", r->joint[j].name);
		cfg->q_min[j] = r->joint[j].min;
		cfg->q_max[j] = r->joint[j].max;
	}
	return 0;
}

void hc_cycle_cfg_print(FILE *out, const struct hc_cycle_cfg *cfg)
{
	struct cycle_user u = {
	    .mode = cfg->mode,
	    .repeats = cfg->repeats,
	    .read_retries = cfg->read_retries,
	    .sensor_sigma = cfg->sensor_sigma,
	    .tol_rad = cfg->tol_rad,
	    .tol_m = cfg->tol_m,
	    .speed_rad = cfg->speed_rad,
	    .speed_m = cfg->speed_m,
	    .settle_s = cfg->settle_ns / 1e9,
	    .plan_s = cfg->plan_timeout_ns / 1e9,
	    .settle_timeout_s = cfg->settle_timeout_ns / 1e9,
	    .probe_s = cfg->probe_timeout_ns / 1e9,
	    .read_s = cfg->read_timeout_ns / 1e9,
	    .compute_s = cfg->compute_timeout_ns / 1e9,
	    .motion = cfg->motion,
	    .move_s = cfg->move_timeout_ns / 1e9,
	    .confirm_s = cfg->confirm_timeout_ns / 1e9,
	    .manual_tol_rad = cfg->manual_tol_rad,
	    .manual_tol_m = cfg->manual_tol_m,
	    .approach_m = cfg->approach_m,
	    .authenticate = cfg->authenticate,
	    .target_sigma = cfg->target_sigma,
	    .max_repeats = cfg->max_repeats,
	    .extend_while_settling = cfg->extend_while_settling,
	};

	snprintf(u.key_file, sizeof(u.key_file), "%s", cfg->key_file);

	hc_cfg_print(out, "cycle", cycle_keys, N(cycle_keys), &u);
	hc_cfg_print(out, "motion", motion_keys, N(motion_keys), &u);
}
