/* The whole config file in one pass: each module parses its own sections of one shared INI
 * document, in dependency order, and whatever no module claimed is an error. */
#include <headcal/hc_config.h>
#include <headcal/hc_ini.h>

#include <errno.h>
#include <stdlib.h>
#include <string.h>

/* What cannot be checked is not moved: in lcm motion mode the cycle judges every move by the
 * encoders (it settles on them after every done), so every joint needs an [encoder] section.
 * Only a config with [can] runs the cycle (headcald refuses one without); a config without it
 * (planning, accuracy) is not asked. The error points at the [motion] mode key, or at the
 * joint's section when the mode is lcm by default. */
static int check_motion_encoders(struct hc_ini *ini, const struct hc_config *cfg,
				 struct hc_error *err)
{
	const struct hc_robot *r = &cfg->robot;
	unsigned have = 0;
	int i, j, sec, line = 0;

	if (!cfg->can.present || cfg->cycle.motion != HC_MOTION_LCM)
		return 0;
	for (i = 0; i < cfg->can.n_encoders; i++)
		have |= 1u << cfg->can.enc[i].joint_index;
	for (j = 0; j < r->n_joints; j++) {
		if (have & (1u << j))
			continue;
		sec = hc_ini_find_section(ini, "motion");
		if (sec >= 0 && hc_ini_get(ini, sec, "mode", &line))
			return hc_error_set(err, -EINVAL,
					    "%s:%d: [motion] mode = lcm, but joint %s has no "
					    "[encoder %s] section: every move is checked on the "
					    "encoders (add it, or use mode = manual)",
					    hc_ini_name(ini), line, r->joint[j].name,
					    r->joint[j].name);
		line = r->joint[j].line;
		if (!line)
			line = hc_ini_section_line(ini, hc_ini_find_section(ini, "can"));
		return hc_error_set(
		    err, -EINVAL,
		    "%s:%d: joint %s has no [encoder %s] section, and [motion] mode "
		    "is lcm (the default): every move is checked on the encoders "
		    "(add it, or set [motion] mode = manual)",
		    hc_ini_name(ini), line, r->joint[j].name, r->joint[j].name);
	}
	return 0;
}

/* A probe's read-back (probe_timeout_ms, then extend_settle_ms) must end before the cycle
 * stops waiting for it ([cycle] probe_timeout_s): otherwise the cycle faults on its own
 * timeout and the bus's message, which says what the probe reads, comes too late. */
static int check_probe_timeouts(const struct hc_config *cfg, struct hc_error *err)
{
	int i;

	for (i = 0; i < cfg->sensors.n_sensors; i++) {
		const struct hc_sensor_cfg *s = &cfg->sensors.sensor[i];
		int64_t ms = (int64_t)s->probe_timeout_ms + s->extend_settle_ms;
		if (s->probe_state < 0 || ms * 1000000 < cfg->cycle.probe_timeout_ns)
			continue;
		return hc_error_set(err, -EINVAL,
				    "%s:%d: [sensor %s] probe_timeout_ms = %d and "
				    "extend_settle_ms = %d take %.1f s, not less than [cycle] "
				    "probe_timeout_s = %.1f: the cycle would give up first",
				    cfg->path, s->line, s->name, s->probe_timeout_ms,
				    s->extend_settle_ms, ms / 1e3,
				    cfg->cycle.probe_timeout_ns / 1e9);
	}
	return 0;
}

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
		rc = hc_export_cfg_parse(ini, &cfg->export_cfg, err);
	if (rc == 0)
		rc = hc_verify_cfg_parse(ini, &cfg->verify, err);
	if (rc == 0)
		rc = hc_ini_check_all_used(ini, err);
	if (rc == 0)
		rc = check_motion_encoders(ini, cfg, err);
	if (rc == 0)
		rc = check_probe_timeouts(cfg, err);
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
	hc_export_cfg_print(out, &cfg->export_cfg);
	hc_verify_cfg_print(out, &cfg->verify);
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
