/* [verify]: the defaults of `headcal verify` (a short check that the last full calibration
 * still holds) and the control limits of `headcal history` (src/verify_cfg.c). Init only. */
#ifndef HC_VERIFY_CFG_H
#define HC_VERIFY_CFG_H

#include <stdio.h>

#include <headcal/hc_error.h>
#include <headcal/hc_ini.h>

#ifdef __cplusplus
extern "C" {
#endif

/* [verify] axes: the axes of the calibration checked, or the ones named. */
enum hc_verify_axes {
	HC_VERIFY_AXES_CALIBRATION = 0,
	HC_VERIFY_AXES_X,
	HC_VERIFY_AXES_Y,
	HC_VERIFY_AXES_XY,
};

struct hc_verify_cfg {
	int pairs;	    /* reading pairs per axis of a check (--pairs) */
	double tolerance_m; /* what a difference may be (--tolerance-um); 0: k combined sigma,
			     * k for the whole check's false alarm rate (hc_history.h) */
	int axes;	    /* enum hc_verify_axes (--axes) */
	double limit_m;	    /* history's control band about the first calibration; 0: 3 sigma */
};

/* Parse [verify] from ini (absent: the defaults). 0, or -EINVAL with err naming file:line.
 * Init only. */
int hc_verify_cfg_parse(struct hc_ini *ini, struct hc_verify_cfg *cfg, struct hc_error *err);
/* The axes of cfg as a mask of HC_AXIS_MASK bits, 0 for "calibration". Any thread. */
unsigned hc_verify_cfg_axes(const struct hc_verify_cfg *cfg);
/* Print the effective [verify] in config syntax. */
void hc_verify_cfg_print(FILE *out, const struct hc_verify_cfg *cfg);

#ifdef __cplusplus
}
#endif
#endif
