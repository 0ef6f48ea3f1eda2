/* The simulated cell's config: [sim], [sim joint <q>] and [sim sensor <name>] in the same file
 * as the daemon's (src/sim_cfg.c). The daemon validates and ignores them; `headcal sim`
 * (src/sim/) runs the cell they describe. Init only. */
#ifndef HC_SIM_CFG_H
#define HC_SIM_CFG_H

#include <stdio.h>

#include <headcal/hc_error.h>
#include <headcal/hc_ini.h>
#include <headcal/hc_robot.h>
#include <headcal/hc_sensor.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_SIM_PATH_MAX 512

struct hc_sim_joint_cfg {
	double offset;	    /* constant: link minus encoder, rad or m */
	double sigma;	    /* per-move error the encoder does not see, 1 sigma */
	double servo_sigma; /* where the servo stops around the target (seen), 1 sigma */
	/* the simulated encoder node at power-on (src/sim/hc_canopen_node.h) */
	int encoder_heartbeat_ms;    /* 1017h; -1: a quarter of the [encoder] timeout */
	int encoder_tpdo_type;	     /* 1800h:02: 1 (every SYNC), 254 or 255 (event timer) */
	int encoder_event_timer_ms;  /* 1800h:05 */
	int encoder_map_error_first; /* 1A00h: 1001h then 6004h (the position at byte 1) */
};

struct hc_sim_sensor_cfg {
	int position_given;
	double position;    /* m along the axis: head surface at mid-stroke (default: station) */
	double lateral;	    /* m: the sensor axis's offset across the base axis */
	double face_radius; /* m: contact only while the head is this close to the sensor axis */
	double noise;	    /* m: 1 sigma per reading */
	double retract;	    /* m: how far the probe draws back while the extend coil is off */
};

struct hc_sim_cfg {
	int present;		     /* a [sim] section was given */
	int seed;		     /* every random draw follows from it */
	double l2_error;	     /* true minus nominal link length, m */
	double l3_error;	     /* m */
	double head[3];		     /* true head offset in the end link's own frame, m */
	double head_radius;	     /* m: ball probe radius */
	double speed_rad, accel_rad; /* velocity and acceleration limits, revolute */
	double speed_m, accel_m;     /* prismatic */
	double overshoot;	     /* fraction of the move travelled beyond the target */
	double overshoot_max_rad, overshoot_max_m;
	double ring_hz;			  /* frequency of the settling oscillation */
	double settle_tau;		  /* s: its decay time constant */
	double inpos_rad, inpos_m;	  /* the controller answers done inside this window */
	char truth_file[HC_SIM_PATH_MAX]; /* empty: none unless given on the command line */
	struct hc_sim_joint_cfg joint[HC_MAX_JOINTS];
	struct hc_sim_sensor_cfg sensor[HC_SENSOR_MAX]; /* by index of hc_sensors_cfg */
};

/* Read [sim], [sim joint <q>] and [sim sensor <name>] (claiming them). No [sim] section:
 * present = 0 and the defaults (nominal geometry, true head = nominal tool). 0 or -EINVAL with
 * err naming file:line. Init only. */
int hc_sim_cfg_parse(struct hc_ini *ini, const struct hc_robot *robot,
		     const struct hc_sensors_cfg *sensors, struct hc_sim_cfg *out,
		     struct hc_error *err);

/* Print the effective [sim] sections in config syntax. Init only. */
void hc_sim_cfg_print(FILE *out, const struct hc_robot *robot, const struct hc_sensors_cfg *sensors,
		      const struct hc_sim_cfg *cfg);

#ifdef __cplusplus
}
#endif
#endif
