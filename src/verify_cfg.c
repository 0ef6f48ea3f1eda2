/* [verify]: the short check's defaults and the history's control limits, as a table like
 * src/daemon_cfg.c. */
#include <headcal/hc_verify_cfg.h>
#include <headcal/hc_robot.h>

#include <stddef.h>
#include <string.h>

#define UM    1e-6
#define NOKEY -1
#define N(a)  (sizeof(a) / sizeof((a)[0]))

static const char *const axes_names[] = {"calibration", "x", "y", "x,y", NULL};

/* clang-format off */
static const struct hc_cfg_key verify_keys[] = {
	{.name = "pairs", .type = HC_CFG_INT, .offset = offsetof(struct hc_verify_cfg, pairs),
	 .def = 1, .min = 1, .max = 100, .present_offset = NOKEY,
	 .help = "reading pairs per axis of a check (headcal verify --pairs)"},
	{.name = "tolerance_um", .type = HC_CFG_DOUBLE,
	 .offset = offsetof(struct hc_verify_cfg, tolerance_m), .def = 0, .min = 0, .max = 100000,
	 .scale = UM, .present_offset = NOKEY,
	 .help = "what a check may differ from the calibration in every quantity, um; 0: k "
		 "times the combined predicted 1 sigma of the check and the calibration, k for "
		 "a false alarm rate of 0.3 % for the whole check"},
	{.name = "axes", .type = HC_CFG_ENUM, .offset = offsetof(struct hc_verify_cfg, axes),
	 .choices = axes_names, .def = HC_VERIFY_AXES_CALIBRATION, .present_offset = NOKEY,
	 .help = "calibration | x | y | x,y: the axes a check measures (calibration: those of "
		 "the calibration checked)"},
	{.name = "limit_um", .type = HC_CFG_DOUBLE, .offset = offsetof(struct hc_verify_cfg, limit_m),
	 .def = 0, .min = 0, .max = 100000, .scale = UM, .present_offset = NOKEY,
	 .help = "headcal history's control limits: the first calibration's value +- this, um; "
		 "0: +- 3 combined predicted sigma"},
};
/* clang-format on */

int hc_verify_cfg_parse(struct hc_ini *ini, struct hc_verify_cfg *cfg, struct hc_error *err)
{
	memset(cfg, 0, sizeof(*cfg));
	return hc_cfg_apply(ini, hc_ini_find_section(ini, "verify"), "verify", verify_keys,
			    N(verify_keys), cfg, err);
}

unsigned hc_verify_cfg_axes(const struct hc_verify_cfg *cfg)
{
	switch (cfg->axes) {
	case HC_VERIFY_AXES_X:
		return 1u << HC_AXIS_X;
	case HC_VERIFY_AXES_Y:
		return 1u << HC_AXIS_Y;
	case HC_VERIFY_AXES_XY:
		return (1u << HC_AXIS_X) | (1u << HC_AXIS_Y);
	default:
		return 0;
	}
}

void hc_verify_cfg_print(FILE *out, const struct hc_verify_cfg *cfg)
{
	hc_cfg_print(out, "verify", verify_keys, N(verify_keys), cfg);
}
