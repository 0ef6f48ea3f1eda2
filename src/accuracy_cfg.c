/* [accuracy]: the error model of `headcal accuracy`, as a table like src/robot_cfg.c. */
#include <headcal/hc_accuracy.h>

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <string.h>

#define DEG   (M_PI / 180.0)
#define UM    1e-6
#define NOKEY -1
#define N(a)  (sizeof(a) / sizeof((a)[0]))

static const struct hc_cfg_key accuracy_keys[] = {
    {.name = "move_sigma_q2_deg",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_accuracy_cfg, move_sigma[0]),
     .def = 0.005,
     .min = 0,
     .max = 10,
     .scale = DEG,
     .present_offset = NOKEY,
     .help = "1 sigma of the per-move q2 error the encoders do not see, deg"},
    {.name = "move_sigma_q3_deg",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_accuracy_cfg, move_sigma[1]),
     .def = 0.005,
     .min = 0,
     .max = 10,
     .scale = DEG,
     .present_offset = NOKEY,
     .help = "1 sigma of the per-move q3 error the encoders do not see, deg"},
    {.name = "move_sigma_q4_deg",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_accuracy_cfg, move_sigma[2]),
     .def = 0.005,
     .min = 0,
     .max = 10,
     .scale = DEG,
     .present_offset = NOKEY,
     .help = "1 sigma of the per-move q4 error the encoders do not see, deg"},
    {.name = "encoder_bits",
     .type = HC_CFG_INT,
     .offset = offsetof(struct hc_accuracy_cfg, encoder_bits),
     .def = 20,
     .min = 0,
     .max = 40,
     .present_offset = NOKEY,
     .help = "encoder resolution (bits per turn): uniform +-0.5 LSB per reading; 0: none"},
    {.name = "offset_sigma_deg",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_accuracy_cfg, offset_sigma),
     .def = 0,
     .min = 0,
     .max = 10,
     .scale = DEG,
     .present_offset = NOKEY,
     .help = "1 sigma of constant per-robot offsets of q2, q3, q4, deg (--offsets-deg)"},
    {.name = "sensor_noise_um",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_accuracy_cfg, sensor_noise),
     .def = 0.3,
     .min = 0,
     .max = 10000,
     .scale = UM,
     .present_offset = NOKEY,
     .help = "1 sigma Gaussian noise of a sensor reading, um"},
    {.name = "sensor_resolution_um",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_accuracy_cfg, sensor_resolution),
     .def = 1,
     .min = 0,
     .max = 10000,
     .scale = UM,
     .present_offset = NOKEY,
     .help = "a reading is rounded to this step, um; 0: no rounding"},
    {.name = "angle_x_deg",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_accuracy_cfg, angle[0]),
     .def = 0,
     .min = -360,
     .max = 360,
     .scale = DEG,
     .present_offset = NOKEY,
     .help = "end-link angle q2+q3+q4 at the x0-axis stations, deg"},
    {.name = "angle_y_deg",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_accuracy_cfg, angle[1]),
     .def = 0,
     .min = -360,
     .max = 360,
     .scale = DEG,
     .present_offset = NOKEY,
     .help = "end-link angle q2+q3+q4 at the y0-axis stations, deg"},
    {.name = "touch_um",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_accuracy_cfg, touch),
     .def = 1,
     .min = 0,
     .max = 10000,
     .scale = UM,
     .present_offset = NOKEY,
     .help = "4-point method: 1 sigma per coordinate of a touch of the fixed point, um"},
    {.name = "trials",
     .type = HC_CFG_INT,
     .offset = offsetof(struct hc_accuracy_cfg, trials),
     .def = 20000,
     .min = 1,
     .max = HC_ACC_MAX_TRIALS,
     .present_offset = NOKEY,
     .help = "Monte Carlo trials (--trials)"},
    {.name = "seed",
     .type = HC_CFG_INT,
     .offset = offsetof(struct hc_accuracy_cfg, seed),
     .def = 1,
     .min = 0,
     .max = 2147483647,
     .present_offset = NOKEY,
     .help = "seed of the random streams (--seed)"},
    {.name = "move_sigma_chain_deg",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct hc_accuracy_cfg, move_chain),
     .def = 0.005,
     .min = 0,
     .max = 10,
     .scale = DEG,
     .present_offset = offsetof(struct hc_accuracy_cfg, move_chain_set),
     .help = "DH chains: 1 sigma of every revolute joint's per-move error, deg; absent: each "
	     "joint's [joint N] error_deg"},
};

int hc_accuracy_parse(struct hc_ini *ini, struct hc_accuracy_cfg *cfg, struct hc_error *err)
{
	memset(cfg, 0, sizeof(*cfg));
	return hc_cfg_apply(ini, hc_ini_find_section(ini, "accuracy"), "accuracy", accuracy_keys,
			    N(accuracy_keys), cfg, err);
}

void hc_accuracy_defaults(struct hc_accuracy_cfg *cfg)
{
	size_t k;

	memset(cfg, 0, sizeof(*cfg));
	for (k = 0; k < N(accuracy_keys); k++) {
		const struct hc_cfg_key *d = &accuracy_keys[k];
		char *dst = (char *)cfg + d->offset;

		if (d->type == HC_CFG_DOUBLE)
			*(double *)dst = d->def * (d->scale != 0 ? d->scale : 1.0);
		else
			*(int *)dst = (int)d->def;
	}
}

void hc_accuracy_print(FILE *out, const struct hc_accuracy_cfg *cfg)
{
	/* move_sigma_chain_deg (the table's last key) only when given: absent, a chain's joints
	 * keep their own errors, and a printed default read back would replace them */
	hc_cfg_print(out, "accuracy", accuracy_keys,
		     N(accuracy_keys) - (cfg->move_chain_set ? 0 : 1), cfg);
}
