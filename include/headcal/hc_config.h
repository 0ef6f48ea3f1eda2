/* The daemon's whole config file: every module's sections, read in one pass. Each module
 * parses its own sections from the shared struct hc_ini; whatever no module claimed is an
 * error naming file:line. Init only. */
#ifndef HC_CONFIG_H
#define HC_CONFIG_H

#include <stddef.h>
#include <stdio.h>

#include <headcal/hc_accuracy.h>
#include <headcal/hc_can_cfg.h>
#include <headcal/hc_cycle_cfg.h>
#include <headcal/hc_daemon_cfg.h>
#include <headcal/hc_error.h>
#include <headcal/hc_export.h>
#include <headcal/hc_paths.h>
#include <headcal/hc_robot.h>
#include <headcal/hc_sensor.h>
#include <headcal/hc_sim_cfg.h>
#include <headcal/hc_verify_cfg.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_DEFAULT_CONFIG HC_SYSCONFDIR "/headcald.conf"

struct hc_config {
	char path[4096];
	struct hc_robot robot;
	struct hc_planner_cfg planner;
	struct hc_accuracy_cfg accuracy; /* [accuracy]: the error model of headcal accuracy */
	struct hc_can_cfg can;		 /* [can], [encoder <joint>] */
	struct hc_sensors_cfg sensors;	 /* [modbus NAME], [sensor NAME] */
	struct hc_sim_cfg sim;		 /* [sim ...]: the simulated cell (the daemon ignores it) */
	struct hc_cycle_cfg cycle;	 /* [cycle], [motion] */
	struct hc_daemon_cfg daemon;	 /* [daemon], [lcm] */
	struct hc_export_cfg export_cfg; /* [export], [tool] orientation: headcal export */
	struct hc_verify_cfg verify;	 /* [verify]: headcal verify and history */
};

/* Load and validate path into cfg. 0, or a negative errno with err naming file:line. */
int hc_config_load(const char *path, struct hc_config *cfg, struct hc_error *err);

/* The same from text held in memory (len bytes, no NUL needed); name stands for the file in
 * cfg->path and in every error (name:line). 0 or a negative errno. Init only. */
int hc_config_parse(const char *name, const char *text, size_t len, struct hc_config *cfg,
		    struct hc_error *err);

/* What a program that moves the robot (headcald, headcal sim) needs beyond a valid file: in
 * lcm motion mode a [motion] key_file unless authenticate = false. 0, or -EINVAL with err
 * naming file:line. Init only. */
int hc_config_check_motion(const struct hc_config *cfg, struct hc_error *err);

/* Print the effective configuration (every key, defaults included) in config syntax. */
void hc_config_print(FILE *out, const struct hc_config *cfg);

#ifdef __cplusplus
}
#endif
#endif
