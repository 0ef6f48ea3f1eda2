/* [sim], [sim joint <q>] and [sim sensor <name>]: the simulated cell's own keys. */
#include <headcal/hc_sim_cfg.h>

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <string.h>

#define DEG   (M_PI / 180.0)
#define NOKEY -1
#define N(a)  (sizeof(a) / sizeof((a)[0]))

/* Staging struct in the user's units for the present flags of the head offset. */
struct sim_user {
	struct hc_sim_cfg c;
	int head_given[3];
};

#define S(field) offsetof(struct sim_user, c.field)

static const struct hc_cfg_key sim_keys[] = {
    {.name = "seed",
     .type = HC_CFG_INT,
     .offset = S(seed),
     .def = 1,
     .min = 0,
     .max = 2147483647,
     .present_offset = NOKEY,
     .help = "seed of every random draw (per-move errors, servo, sensor noise)"},
    {.name = "l2_error_mm",
     .type = HC_CFG_DOUBLE,
     .offset = S(l2_error),
     .min = -10,
     .max = 10,
     .scale = 1e-3,
     .present_offset = NOKEY,
     .help = "true minus nominal length of link 2, mm"},
    {.name = "l3_error_mm",
     .type = HC_CFG_DOUBLE,
     .offset = S(l3_error),
     .min = -10,
     .max = 10,
     .scale = 1e-3,
     .present_offset = NOKEY,
     .help = "true minus nominal length of link 3, mm"},
    {.name = "head_x_mm",
     .type = HC_CFG_DOUBLE,
     .offset = S(head[0]),
     .min = -1000,
     .max = 1000,
     .scale = 1e-3,
     .present_offset = offsetof(struct sim_user, head_given[0]),
     .help = "true head offset x in the end link's own frame, mm (default: [tool])"},
    {.name = "head_y_mm",
     .type = HC_CFG_DOUBLE,
     .offset = S(head[1]),
     .min = -1000,
     .max = 1000,
     .scale = 1e-3,
     .present_offset = offsetof(struct sim_user, head_given[1]),
     .help = "true head offset y, mm (default: [tool])"},
    {.name = "head_z_mm",
     .type = HC_CFG_DOUBLE,
     .offset = S(head[2]),
     .min = -1000,
     .max = 1000,
     .scale = 1e-3,
     .present_offset = offsetof(struct sim_user, head_given[2]),
     .help = "true head offset z, mm (default: [tool])"},
    {.name = "head_radius_mm",
     .type = HC_CFG_DOUBLE,
     .offset = S(head_radius),
     .min = 0,
     .max = 100,
     .scale = 1e-3,
     .present_offset = NOKEY,
     .help = "ball probe radius, mm"},
    {.name = "speed_deg_s",
     .type = HC_CFG_DOUBLE,
     .offset = S(speed_rad),
     .def = 180,
     .min = 0.01,
     .max = 10000,
     .scale = DEG,
     .present_offset = NOKEY,
     .help = "velocity limit of the revolute joints, deg/s"},
    {.name = "accel_deg_s2",
     .type = HC_CFG_DOUBLE,
     .offset = S(accel_rad),
     .def = 720,
     .min = 0.01,
     .max = 1e6,
     .scale = DEG,
     .present_offset = NOKEY,
     .help = "acceleration limit of the revolute joints, deg/s^2"},
    {.name = "speed_mm_s",
     .type = HC_CFG_DOUBLE,
     .offset = S(speed_m),
     .def = 200,
     .min = 0.01,
     .max = 1e5,
     .scale = 1e-3,
     .present_offset = NOKEY,
     .help = "velocity limit of the prismatic joint, mm/s"},
    {.name = "accel_mm_s2",
     .type = HC_CFG_DOUBLE,
     .offset = S(accel_m),
     .def = 1000,
     .min = 0.01,
     .max = 1e7,
     .scale = 1e-3,
     .present_offset = NOKEY,
     .help = "acceleration limit of the prismatic joint, mm/s^2"},
    {.name = "overshoot_pct",
     .type = HC_CFG_DOUBLE,
     .offset = S(overshoot),
     .def = 1,
     .min = 0,
     .max = 50,
     .scale = 0.01,
     .present_offset = NOKEY,
     .help = "a move overshoots its target by this share of its length, %"},
    {.name = "overshoot_max_deg",
     .type = HC_CFG_DOUBLE,
     .offset = S(overshoot_max_rad),
     .def = 0.05,
     .min = 0,
     .max = 10,
     .scale = DEG,
     .present_offset = NOKEY,
     .help = "at most this much, deg"},
    {.name = "overshoot_max_mm",
     .type = HC_CFG_DOUBLE,
     .offset = S(overshoot_max_m),
     .def = 0.05,
     .min = 0,
     .max = 100,
     .scale = 1e-3,
     .present_offset = NOKEY,
     .help = "at most this much, mm"},
    {.name = "ring_hz",
     .type = HC_CFG_DOUBLE,
     .offset = S(ring_hz),
     .def = 4,
     .min = 0.1,
     .max = 1000,
     .present_offset = NOKEY,
     .help = "frequency of the oscillation about the target, Hz"},
    {.name = "settle_tau_s",
     .type = HC_CFG_DOUBLE,
     .offset = S(settle_tau),
     .def = 0.08,
     .min = 0.001,
     .max = 60,
     .present_offset = NOKEY,
     .help = "its decay time constant, s"},
    {.name = "inpos_deg",
     .type = HC_CFG_DOUBLE,
     .offset = S(inpos_rad),
     .def = 0.005,
     .min = 1e-7,
     .max = 10,
     .scale = DEG,
     .present_offset = NOKEY,
     .help = "the controller answers done once within this of the target, deg"},
    {.name = "inpos_mm",
     .type = HC_CFG_DOUBLE,
     .offset = S(inpos_m),
     .def = 0.005,
     .min = 1e-7,
     .max = 100,
     .scale = 1e-3,
     .present_offset = NOKEY,
     .help = "the same for the prismatic joint, mm"},
    {.name = "truth_file",
     .type = HC_CFG_STRING,
     .offset = S(truth_file),
     .size = HC_SIM_PATH_MAX,
     .def_str = "",
     .present_offset = NOKEY,
     .help = "where the ground truth is written (JSON); empty: nowhere"},
};

/* The simulated encoder node's power-on settings, the same keys for both kinds of joint (what
 * real encoders ship with, so that the master's configuring is tested: docs/can.md). */
#define ENCODER_NODE_KEYS                                                                          \
	{.name = "encoder_heartbeat_ms",                                                           \
	 .type = HC_CFG_INT,                                                                       \
	 .offset = offsetof(struct hc_sim_joint_cfg, encoder_heartbeat_ms),                        \
	 .def = -1,                                                                                \
	 .min = -1,                                                                                \
	 .max = 65535,                                                                             \
	 .present_offset = NOKEY,                                                                  \
	 .help = "the encoder node's heartbeat (1017h) at power-on, ms; 0: off, as many ship; "    \
		 "-1: a quarter of its [encoder] heartbeat_timeout_ms"},                           \
	    {.name = "encoder_tpdo_type",                                                          \
	     .type = HC_CFG_INT,                                                                   \
	     .offset = offsetof(struct hc_sim_joint_cfg, encoder_tpdo_type),                       \
	     .def = 1,                                                                             \
	     .min = 1,                                                                             \
	     .max = 255,                                                                           \
	     .present_offset = NOKEY,                                                              \
	     .help =                                                                               \
		 "its TPDO transmission type (1800h:02) at power-on: 1-240 every n-th SYNC, 254 "  \
		 "or 255 on the event timer"},                                                     \
	    {.name = "encoder_event_timer_ms",                                                     \
	     .type = HC_CFG_INT,                                                                   \
	     .offset = offsetof(struct hc_sim_joint_cfg, encoder_event_timer_ms),                  \
	     .def = 0,                                                                             \
	     .min = 0,                                                                             \
	     .max = 65535,                                                                         \
	     .present_offset = NOKEY,                                                              \
	     .help = "its TPDO event timer (1800h:05) at power-on, ms"},                           \
	{                                                                                          \
		.name = "encoder_map_error_first", .type = HC_CFG_BOOL,                            \
		.offset = offsetof(struct hc_sim_joint_cfg, encoder_map_error_first), .def = 0,    \
		.present_offset = NOKEY,                                                           \
		.help = "its TPDO maps 1001h before 6004h at power-on (the master needs map_tpdo " \
			"= yes)"                                                                   \
	}

static const struct hc_cfg_key joint_rev_keys[] = {
    {.name = "offset_deg",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_sim_joint_cfg, offset),
     .min = -10,
     .max = 10,
     .scale = DEG,
     .present_offset = NOKEY,
     .help = "constant: true link angle minus the encoder's, deg"},
    {.name = "error_sigma_deg",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_sim_joint_cfg, sigma),
     .def = 0.005,
     .min = 0,
     .max = 1,
     .scale = DEG,
     .present_offset = NOKEY,
     .help = "per-move error the encoder does not see (backlash, compliance), 1 sigma, deg"},
    {.name = "servo_sigma_deg",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_sim_joint_cfg, servo_sigma),
     .def = 0.001,
     .min = 0,
     .max = 1,
     .scale = DEG,
     .present_offset = NOKEY,
     .help = "where the servo stops around the target (the encoder sees it), 1 sigma, deg"},
    ENCODER_NODE_KEYS,
};

static const struct hc_cfg_key joint_pri_keys[] = {
    {.name = "offset_mm",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_sim_joint_cfg, offset),
     .min = -100,
     .max = 100,
     .scale = 1e-3,
     .present_offset = NOKEY,
     .help = "constant: true position minus the encoder's, mm"},
    {.name = "error_sigma_mm",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_sim_joint_cfg, sigma),
     .def = 0.005,
     .min = 0,
     .max = 10,
     .scale = 1e-3,
     .present_offset = NOKEY,
     .help = "per-move error the encoder does not see, 1 sigma, mm"},
    {.name = "servo_sigma_mm",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_sim_joint_cfg, servo_sigma),
     .def = 0.001,
     .min = 0,
     .max = 10,
     .scale = 1e-3,
     .present_offset = NOKEY,
     .help = "where the servo stops around the target, 1 sigma, mm"},
    ENCODER_NODE_KEYS,
};

_Static_assert(N(joint_rev_keys) == N(joint_pri_keys), "one count for both joint tables");

static const struct hc_cfg_key sensor_keys[] = {
    {.name = "position_mm",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_sim_sensor_cfg, position),
     .min = -1e5,
     .max = 1e5,
     .scale = 1e-3,
     .present_offset = offsetof(struct hc_sim_sensor_cfg, position_given),
     .help = "head surface coordinate along the axis at mid-stroke, mm (default: the "
	     "planned station, the sensor beyond the head facing it)"},
    {.name = "lateral_mm",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_sim_sensor_cfg, lateral),
     .min = -1e5,
     .max = 1e5,
     .scale = 1e-3,
     .present_offset = NOKEY,
     .help = "offset of the sensor axis across the base axis, mm"},
    {.name = "face_radius_mm",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_sim_sensor_cfg, face_radius),
     .def = 25,
     .min = 0,
     .max = 1000,
     .scale = 1e-3,
     .present_offset = NOKEY,
     .help = "the probe face touches the head only this close to its axis, mm"},
    {.name = "noise_um",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_sim_sensor_cfg, noise),
     .def = 0.3,
     .min = 0,
     .max = 1e4,
     .scale = 1e-6,
     .present_offset = NOKEY,
     .help = "Gaussian noise of one reading, 1 sigma, um"},
    {.name = "retract_mm",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_sim_sensor_cfg, retract),
     .def = 20,
     .min = 0,
     .max = 1000,
     .scale = 1e-3,
     .present_offset = NOKEY,
     .help = "how far the probe draws back while its extend coil is off, mm"},
};

/* Every [sim joint X] / [sim sensor X] must name a joint / sensor of the config. */
static int check_names(struct hc_ini *ini, const struct hc_robot *robot,
		       const struct hc_sensors_cfg *sensors, struct hc_error *err)
{
	int sec, i;

	for (sec = 0; sec < hc_ini_section_count(ini); sec++) {
		const char *name = hc_ini_section_name(ini, sec);
		int found = 0;

		if (!strncmp(name, "sim joint ", 10)) {
			for (i = 0; i < robot->n_joints; i++)
				found |= !strcmp(robot->joint[i].name, name + 10);
			if (!found)
				return hc_error_set(err, -EINVAL,
						    "%s:%d: [%s]: the robot has no joint '%s'",
						    hc_ini_name(ini), hc_ini_section_line(ini, sec),
						    name, name + 10);
		} else if (!strncmp(name, "sim sensor ", 11)) {
			if (hc_sensor_cfg_find(sensors, name + 11) < 0)
				return hc_error_set(err, -EINVAL,
						    "%s:%d: [%s]: there is no [sensor %s]",
						    hc_ini_name(ini), hc_ini_section_line(ini, sec),
						    name, name + 11);
		} else if (!strncmp(name, "sim ", 4) || !strcmp(name, "sim.")) {
			return hc_error_set(err, -EINVAL,
					    "%s:%d: [%s]: the simulated cell's sections are [sim], "
					    "[sim joint <q>] and [sim sensor <name>]",
					    hc_ini_name(ini), hc_ini_section_line(ini, sec), name);
		}
	}
	return 0;
}

int hc_sim_cfg_parse(struct hc_ini *ini, const struct hc_robot *robot,
		     const struct hc_sensors_cfg *sensors, struct hc_sim_cfg *out,
		     struct hc_error *err)
{
	struct sim_user u;
	int sec = hc_ini_find_section(ini, "sim");
	int rc, i;

	memset(&u, 0, sizeof(u));
	rc = check_names(ini, robot, sensors, err);
	if (rc < 0)
		return rc;
	rc = hc_cfg_apply(ini, sec, "sim", sim_keys, N(sim_keys), &u, err);
	if (rc < 0)
		return rc;
	u.c.present = sec >= 0;
	for (i = 0; i < 3; i++)
		if (!u.head_given[i])
			u.c.head[i] = robot->tool[i];
	for (i = 0; i < robot->n_joints; i++) {
		char secname[40];
		const struct hc_cfg_key *keys =
		    robot->joint[i].type == HC_JOINT_REVOLUTE ? joint_rev_keys : joint_pri_keys;

		snprintf(secname, sizeof(secname), "sim joint %s", robot->joint[i].name);
		rc = hc_cfg_apply(ini, hc_ini_find_section(ini, secname), secname, keys,
				  N(joint_rev_keys), &u.c.joint[i], err);
		if (rc < 0)
			return rc;
	}
	for (i = 0; i < sensors->n_sensors; i++) {
		char secname[48];

		snprintf(secname, sizeof(secname), "sim sensor %s", sensors->sensor[i].name);
		rc = hc_cfg_apply(ini, hc_ini_find_section(ini, secname), secname, sensor_keys,
				  N(sensor_keys), &u.c.sensor[i], err);
		if (rc < 0)
			return rc;
	}
	*out = u.c;
	return 0;
}

void hc_sim_cfg_print(FILE *out, const struct hc_robot *robot, const struct hc_sensors_cfg *sensors,
		      const struct hc_sim_cfg *cfg)
{
	struct sim_user u;
	int i;

	memset(&u, 0, sizeof(u));
	u.c = *cfg;
	hc_cfg_print(out, "sim", sim_keys, N(sim_keys), &u);
	for (i = 0; i < robot->n_joints; i++) {
		char secname[40];

		snprintf(secname, sizeof(secname), "sim joint %s", robot->joint[i].name);
		hc_cfg_print(out, secname,
			     robot->joint[i].type == HC_JOINT_REVOLUTE ? joint_rev_keys
								       : joint_pri_keys,
			     N(joint_rev_keys), &cfg->joint[i]);
	}
	for (i = 0; i < sensors->n_sensors; i++) {
		char secname[48];

		snprintf(secname, sizeof(secname), "sim sensor %s", sensors->sensor[i].name);
		/* position_mm only when given: its absence means "at the planned station" */
		if (cfg->sensor[i].position_given) {
			hc_cfg_print(out, secname, sensor_keys, N(sensor_keys), &cfg->sensor[i]);
		} else {
			hc_cfg_print(out, secname, sensor_keys + 1, N(sensor_keys) - 1,
				     &cfg->sensor[i]);
		}
	}
}
