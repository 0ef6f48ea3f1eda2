/* [export] and the [tool] orientation keys as config tables: how the controller's flange frame
 * sits in the end-link frame, and the names and load data the export formats need
 * (docs/export.md). */
#include <headcal/hc_export.h>

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <string.h>

#define DEG   (M_PI / 180.0)
#define NOKEY -1
#define N(a)  (sizeof(a) / sizeof((a)[0]))

/* clang-format off */
static const struct hc_cfg_key tool_orientation_keys[] = {
	{.name = "roll_deg", .type = HC_CFG_DOUBLE, .offset = offsetof(struct hc_export_cfg, tool_rpy[0]),
	 .min = -360, .max = 360, .scale = DEG, .present_offset = NOKEY,
	 .help = "tool axes in the end-link frame: rotation about the fixed x axis, deg"},
	{.name = "pitch_deg", .type = HC_CFG_DOUBLE, .offset = offsetof(struct hc_export_cfg, tool_rpy[1]),
	 .min = -360, .max = 360, .scale = DEG, .present_offset = NOKEY,
	 .help = "then about the fixed y axis, deg"},
	{.name = "yaw_deg", .type = HC_CFG_DOUBLE, .offset = offsetof(struct hc_export_cfg, tool_rpy[2]),
	 .min = -360, .max = 360, .scale = DEG, .present_offset = NOKEY,
	 .help = "then about the fixed z axis, deg (R = Rz(yaw) Ry(pitch) Rx(roll))"},
};

static const struct hc_cfg_key export_keys[] = {
	{.name = "flange_x_m", .type = HC_CFG_DOUBLE, .offset = offsetof(struct hc_export_cfg, flange_xyz[0]),
	 .min = -10, .max = 10, .present_offset = NOKEY,
	 .help = "the controller's flange origin in the end-link frame, x, m"},
	{.name = "flange_y_m", .type = HC_CFG_DOUBLE, .offset = offsetof(struct hc_export_cfg, flange_xyz[1]),
	 .min = -10, .max = 10, .present_offset = NOKEY, .help = "flange origin, y, m"},
	{.name = "flange_z_m", .type = HC_CFG_DOUBLE, .offset = offsetof(struct hc_export_cfg, flange_xyz[2]),
	 .min = -10, .max = 10, .present_offset = NOKEY, .help = "flange origin, z, m"},
	{.name = "flange_roll_deg", .type = HC_CFG_DOUBLE, .offset = offsetof(struct hc_export_cfg, flange_rpy[0]),
	 .min = -360, .max = 360, .scale = DEG, .present_offset = NOKEY,
	 .help = "the flange axes in the end-link frame: about the fixed x axis, deg"},
	{.name = "flange_pitch_deg", .type = HC_CFG_DOUBLE, .offset = offsetof(struct hc_export_cfg, flange_rpy[1]),
	 .min = -360, .max = 360, .scale = DEG, .present_offset = NOKEY,
	 .help = "then about the fixed y axis, deg"},
	{.name = "flange_yaw_deg", .type = HC_CFG_DOUBLE, .offset = offsetof(struct hc_export_cfg, flange_rpy[2]),
	 .min = -360, .max = 360, .scale = DEG, .present_offset = NOKEY,
	 .help = "then about the fixed z axis (the end-link axis), deg"},
	{.name = "tool_number", .type = HC_CFG_INT, .offset = offsetof(struct hc_export_cfg, tool_number),
	 .def = 1, .min = 1, .max = 99, .present_offset = NOKEY,
	 .help = "N of $TOOL_DATA[N] (kuka) and UTOOL[N] (fanuc); --tool overrides it"},
	{.name = "tool_name", .type = HC_CFG_STRING, .offset = offsetof(struct hc_export_cfg, tool_name),
	 .size = 33, .def_str = "tHeadcal", .present_offset = NOKEY,
	 .help = "ABB tooldata and URDF joint name (an identifier); --name overrides it"},
	{.name = "parent_frame", .type = HC_CFG_STRING, .offset = offsetof(struct hc_export_cfg, parent_frame),
	 .size = HC_EXPORT_NAME_MAX, .def_str = "flange", .present_offset = NOKEY,
	 .help = "URDF parent link and ROS frame_id: the controller's flange frame"},
	{.name = "child_frame", .type = HC_CFG_STRING, .offset = offsetof(struct hc_export_cfg, child_frame),
	 .size = HC_EXPORT_NAME_MAX, .def_str = "headcal_tool", .present_offset = NOKEY,
	 .help = "URDF child link and ROS child_frame_id: the tool frame"},
	{.name = "mass_kg", .type = HC_CFG_DOUBLE, .offset = offsetof(struct hc_export_cfg, mass_kg),
	 .def = 0.1, .min = 0.001, .max = 1000, .present_offset = NOKEY,
	 .help = "tool mass for ABB's load data (it must be above 0), kg"},
	{.name = "cog_x_m", .type = HC_CFG_DOUBLE, .offset = offsetof(struct hc_export_cfg, cog[0]),
	 .min = -10, .max = 10, .present_offset = NOKEY,
	 .help = "tool centre of gravity in the flange frame (ABB load data), x, m"},
	{.name = "cog_y_m", .type = HC_CFG_DOUBLE, .offset = offsetof(struct hc_export_cfg, cog[1]),
	 .min = -10, .max = 10, .present_offset = NOKEY, .help = "centre of gravity, y, m"},
	{.name = "cog_z_m", .type = HC_CFG_DOUBLE, .offset = offsetof(struct hc_export_cfg, cog[2]),
	 .min = -10, .max = 10, .present_offset = NOKEY, .help = "centre of gravity, z, m"},
};
/* clang-format on */

int hc_export_valid_name(const char *s, int frame)
{
	size_t i, n = s ? strlen(s) : 0;

	if (n == 0 || n > (frame ? HC_EXPORT_NAME_MAX - 1 : 32))
		return 0;
	if (!frame && !isalpha((unsigned char)s[0]))
		return 0;
	for (i = 0; i < n; i++) {
		unsigned char c = (unsigned char)s[i];
		if (!isalnum(c) && c != '_' && !(frame && (c == '/' || c == '-' || c == '.')))
			return 0;
	}
	return 1;
}

static int check_name(struct hc_ini *ini, int sec, const char *key, const char *v, int frame,
		      struct hc_error *err)
{
	int line = 0;

	if (hc_export_valid_name(v, frame))
		return 0;
	hc_ini_get(ini, sec, key, &line);
	return hc_error_set(err, -EINVAL,
			    frame ? "%s:%d: [export] %s = '%s': a frame name is letters, digits, "
				    "'_', '/', '-' or '.'"
				  : "%s:%d: [export] %s = '%s': a tool name is a letter, then "
				    "letters, digits or '_' (at most 32)",
			    hc_ini_name(ini), line ? line : hc_ini_section_line(ini, sec), key, v);
}

int hc_export_cfg_parse(struct hc_ini *ini, struct hc_export_cfg *cfg, struct hc_error *err)
{
	int sec = hc_ini_find_section(ini, "export"), rc;

	memset(cfg, 0, sizeof(*cfg));
	cfg->present = sec >= 0;
	/* [tool] is claimed by the robot's table; these keys are only read here */
	rc = hc_cfg_apply(ini, hc_ini_find_section(ini, "tool"), "tool", tool_orientation_keys,
			  N(tool_orientation_keys), cfg, err);
	if (rc == 0)
		rc = hc_cfg_apply(ini, sec, "export", export_keys, N(export_keys), cfg, err);
	if (rc == 0)
		rc = check_name(ini, sec, "tool_name", cfg->tool_name, 0, err);
	if (rc == 0)
		rc = check_name(ini, sec, "parent_frame", cfg->parent_frame, 1, err);
	if (rc == 0)
		rc = check_name(ini, sec, "child_frame", cfg->child_frame, 1, err);
	return rc;
}

void hc_export_cfg_print(FILE *out, const struct hc_export_cfg *cfg)
{
	size_t k;

	/* [tool] was printed with the robot (a section appears once): its orientation here */
	fprintf(out, "# [tool] orientation:");
	for (k = 0; k < N(tool_orientation_keys); k++)
		fprintf(out, " %s = %.10g", tool_orientation_keys[k].name, cfg->tool_rpy[k] / DEG);
	fprintf(out, "\n");
	hc_cfg_print(out, "export", export_keys, N(export_keys), cfg);
}
