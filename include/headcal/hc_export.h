/* The calibrated tool frame in a robot controller's own convention (docs/export.md): the
 * [export] section (how the controller's flange frame sits in the end-link frame the encoders
 * define, and the names and load data the formats need), the [tool] orientation keys, the
 * rotation conventions (fixed-axis x-y-z angles, quaternion, rotation vector) and the writers
 * of each format. Pure functions over plain structs except the writers, which print to a
 * FILE. Any thread; the parser is init only. */
#ifndef HC_EXPORT_H
#define HC_EXPORT_H

#include <stdio.h>

#include <headcal/hc_error.h>
#include <headcal/hc_ini.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_EXPORT_NAME_MAX 64

/* [export] and the [tool] orientation keys (lengths in m, angles in rad). Rotations are
 * roll, pitch, yaw about the fixed x, y, z axes: R = Rz(yaw) Ry(pitch) Rx(roll). */
struct hc_export_cfg {
	double tool_rpy[3];   /* [tool] roll_deg, pitch_deg, yaw_deg: tool axes in the end link */
	double flange_xyz[3]; /* [export] flange_x_m ..: the flange origin in the end-link frame */
	double flange_rpy[3]; /* [export] flange_roll_deg ..: the flange axes in the end link */
	int tool_number;      /* $TOOL_DATA[N], UTOOL[N] */
	char tool_name[HC_EXPORT_NAME_MAX];    /* ABB tooldata, URDF joint */
	char parent_frame[HC_EXPORT_NAME_MAX]; /* URDF parent link, ROS frame_id */
	char child_frame[HC_EXPORT_NAME_MAX];  /* URDF child link, ROS child_frame_id */
	double mass_kg;			       /* ABB load data */
	double cog[3];			       /* ABB load data: centre of gravity, flange frame */
	int present;			       /* an [export] section was given */
};

/* Read [export] and the orientation keys of [tool] (claiming [export]; [tool]'s position keys
 * belong to hc_robot_parse). 0 or -EINVAL with err naming file:line. Init only. */
int hc_export_cfg_parse(struct hc_ini *ini, struct hc_export_cfg *cfg, struct hc_error *err);
/* Print the effective [export] section and the [tool] orientation keys. */
void hc_export_cfg_print(FILE *out, const struct hc_export_cfg *cfg);

/* Rotation matrices are row-major 3 x 3. */
void hc_rot_from_rpy(const double rpy[3], double R[9]);
/* Fixed-axis x-y-z angles (roll, pitch, yaw), pitch in [-pi/2, pi/2]; at pitch = +-pi/2
 * roll is 0. */
void hc_rot_to_rpy(const double R[9], double rpy[3]);
/* Unit quaternion w, x, y, z with w >= 0. */
void hc_rot_to_quat(const double R[9], double q[4]);
void hc_rot_from_quat(const double q[4], double R[9]);
/* Rotation vector (axis times angle, angle in [0, pi]). */
void hc_rot_to_rotvec(const double R[9], double v[3]);

/* The tool frame in the controller's flange frame, and what the comment says about it. */
struct hc_export_frame {
	double p[3];	 /* tool origin in the flange frame, m */
	double R[9];	 /* tool axes in the flange frame */
	double sigma[3]; /* 1 sigma of p[], m; NAN where not calibrated (z: nominal) */
};

/* The tool frame from the end-link head offset t (tx, ty calibrated, tz nominal), the
 * covariance of (tx, ty) (var tx, cov, var ty; NAN entries: not known) and the mapping. */
void hc_export_frame_make(const struct hc_export_cfg *cfg, const double t[3], const double t_cov[3],
			  struct hc_export_frame *out);

enum hc_export_format {
	HC_EXPORT_KUKA = 0,
	HC_EXPORT_ABB,
	HC_EXPORT_FANUC,
	HC_EXPORT_UR,
	HC_EXPORT_URDF,
	HC_EXPORT_ROS,
	HC_EXPORT_JSON,
	HC_EXPORT_COUNT,
};

/* What the output's opening comment names. */
struct hc_export_meta {
	const char *id, *robot, *date; /* date: ISO 8601 UTC */
	const char *config;	       /* the config file the mapping came from ("" none) */
	int tool_number;	       /* overrides cfg->tool_number when > 0 */
	const char *name;	       /* overrides cfg->tool_name when non-NULL */
};

/* Is s usable as a tool name (frame 0: a RAPID/URDF identifier, letter then letters, digits,
 * '_', at most 32) or a frame name (frame 1: also '/', '-', '.')? */
int hc_export_valid_name(const char *s, int frame);

/* -1 for an unknown name. */
int hc_export_format_parse(const char *name);
const char *hc_export_format_name(enum hc_export_format f);

/* Write the frame in format f to out, opening with a comment in that language's syntax. 0 or
 * -EINVAL (unknown format), -EIO (write failed). */
int hc_export_write(FILE *out, enum hc_export_format f, const struct hc_export_cfg *cfg,
		    const struct hc_export_meta *meta, const struct hc_export_frame *fr);

#ifdef __cplusplus
}
#endif
#endif
