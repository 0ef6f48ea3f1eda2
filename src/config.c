/* The whole config file in one pass: each module parses its own sections of one shared INI
 * document, in dependency order, and whatever no module claimed is an error. */
#include <headcal/hc_config.h>
#include <headcal/hc_ini.h>

#include <errno.h>
#include <stdlib.h>
#include <string.h>

/* Every module reads its sections from ini, in dependency order; then whatever nobody
 * claimed is an error. Takes ini (destroys it). */
static int parse_modules(struct hc_ini *ini, struct hc_config *cfg, struct hc_error *err)
{
	int rc;

	rc = hc_robot_parse(ini, &cfg->robot, &cfg->planner, err);
	if (rc == 0)
		rc = hc_accuracy_parse(ini, &cfg->accuracy, err);
	if (rc == 0)
		rc = hc_can_cfg_parse(ini, &cfg->robot, &cfg->can, err);
	if (rc == 0)
		rc = hc_sensor_cfg_parse(ini, &cfg->sensors, err);
	if (rc == 0)
		rc = hc_sim_cfg_parse(ini, &cfg->robot, &cfg->sensors, &cfg->sim, err);
	if (rc == 0)
		rc = hc_cycle_cfg_parse(ini, &cfg->robot, &cfg->cycle, err);
	if (rc == 0)
		rc = hc_daemon_cfg_parse(ini, &cfg->daemon, err);
	if (rc == 0)
		rc = hc_ini_check_all_used(ini, err);
	hc_ini_destroy(ini);
	return rc;
}

int hc_config_load(const char *path, struct hc_config *cfg, struct hc_error *err)
{
	struct hc_ini *ini;

	memset(cfg, 0, sizeof(*cfg));
	snprintf(cfg->path, sizeof(cfg->path), "%s", path);
	ini = hc_ini_load(path, err);
	if (!ini)
		return err && err->code ? err->code : -EINVAL;
	return parse_modules(ini, cfg, err);
}

int hc_config_parse(const char *name, const char *text, size_t len, struct hc_config *cfg,
		    struct hc_error *err)
{
	struct hc_ini *ini;

	memset(cfg, 0, sizeof(*cfg));
	snprintf(cfg->path, sizeof(cfg->path), "%s", name ? name : "<config>");
	ini = hc_ini_parse(cfg->path, text, len, err);
	if (!ini)
		return err && err->code ? err->code : -EINVAL;
	return parse_modules(ini, cfg, err);
}

void hc_config_print(FILE *out, const struct hc_config *cfg)
{
	fprintf(out, "# effective configuration of %s\n", cfg->path);
	hc_robot_print(out, &cfg->robot, &cfg->planner);
	hc_accuracy_print(out, &cfg->accuracy);
	hc_can_cfg_print(out, &cfg->can);
	hc_sensor_cfg_print(out, &cfg->sensors);
	if (cfg->sim.present)
		hc_sim_cfg_print(out, &cfg->robot, &cfg->sensors, &cfg->sim);
	hc_cycle_cfg_print(out, &cfg->cycle);
	hc_daemon_cfg_print(out, &cfg->daemon);
}

int hc_config_check_motion(const struct hc_config *cfg, struct hc_error *err)
{
	if (cfg->cycle.motion != HC_MOTION_LCM)
		return 0;
	if (cfg->cycle.authenticate && !cfg->cycle.key_file[0])
		return hc_error_set(
		    err, -EINVAL,
		    "%s:%d: [motion] mode = lcm needs key_file (the robot-controller "
		    "link key: headcal keygen FILE), or authenticate = false",
		    cfg->path, cfg->cycle.mode_line);
	return 0;
}
