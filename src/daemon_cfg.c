/* [daemon] and [lcm]: the runner's own keys. */
#include <headcal/hc_daemon_cfg.h>
#include "hc_store.h"

#include <ctype.h>
#include <errno.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#define NOKEY -1
#define N(a)  (sizeof(a) / sizeof((a)[0]))

static const char *const lcm_command_names[] = {"none", "abort", NULL};

static const char *const level_names[] = {"emerg",  "alert", "crit",  "err", "warning",
					  "notice", "info",  "debug", NULL};

/* clang-format off */
static const struct hc_cfg_key daemon_keys[] = {
	{.name = "state_dir", .type = HC_CFG_STRING, .offset = offsetof(struct hc_daemon_cfg, state_dir),
	 .size = HC_DAEMON_PATH_MAX, .def_str = HC_STORE_DEFAULT_DIR, .present_offset = NOKEY,
	 .help = "directory of the stored results (one JSON file per calibration)"},
	{.name = "log_level", .type = HC_CFG_ENUM, .offset = offsetof(struct hc_daemon_cfg, log_level),
	 .choices = level_names, .def = 6, .present_offset = NOKEY,
	 .help = "err | warning | notice | info | debug"},
	{.name = "joints_hz", .type = HC_CFG_DOUBLE, .offset = offsetof(struct hc_daemon_cfg, joints_hz),
	 .def = 50, .min = 0.1, .max = 1000, .present_offset = NOKEY,
	 .help = "rate of the joint state on LCM, Hz"},
	{.name = "status_hz", .type = HC_CFG_DOUBLE, .offset = offsetof(struct hc_daemon_cfg, status_hz),
	 .def = 10, .min = 0.1, .max = 1000, .present_offset = NOKEY,
	 .help = "rate of the cycle status on LCM (also sent on every change), Hz"},
	{.name = "encoder_timeout_s", .type = HC_CFG_DOUBLE,
	 .offset = offsetof(struct hc_daemon_cfg, encoder_timeout_s), .def = 30, .min = 0.1,
	 .max = 3600, .present_offset = NOKEY,
	 .help = "at start, the encoders must answer within this (else exit), s"},
	{.name = "stall_ms", .type = HC_CFG_DOUBLE, .offset = offsetof(struct hc_daemon_cfg, stall_ms),
	 .def = 500, .min = 1, .max = 60000, .present_offset = NOKEY,
	 .help = "no joint snapshot for this long: the acquisition thread is stalled (no "
		 "WATCHDOG=1), ms"},
	{.name = "encoder_grace_ms", .type = HC_CFG_DOUBLE,
	 .offset = offsetof(struct hc_daemon_cfg, encoder_grace_ms), .def = 200, .min = 0,
	 .max = 60000, .present_offset = NOKEY,
	 .help = "an encoder without a valid position for longer than this stops a calibration "
		 "(shorter gaps are waited out), ms"},
	{.name = "control_socket", .type = HC_CFG_STRING,
	 .offset = offsetof(struct hc_daemon_cfg, control_socket), .size = HC_DAEMON_PATH_MAX,
	 .def_str = HC_CONTROL_DEFAULT_SOCKET, .present_offset = NOKEY,
	 .help = "the operator's socket: start, abort and confirm (docs/security.md)"},
	{.name = "operator_group", .type = HC_CFG_STRING,
	 .offset = offsetof(struct hc_daemon_cfg, operator_group), .size = 64,
	 .def_str = "headcal", .present_offset = NOKEY,
	 .help = "the group whose members may use the control socket"},
	{.name = "lcm_ring_slots", .type = HC_CFG_INT,
	 .offset = offsetof(struct hc_daemon_cfg, ring_slots), .def = 64, .min = 4, .max = 4096,
	 .present_offset = NOKEY, .help = "LCM messages queued for the publisher thread"},
};
/* clang-format on */

/* clang-format off */
static const struct hc_cfg_key lcm_keys[] = {
	{.name = "url", .type = HC_CFG_STRING, .offset = offsetof(struct hc_daemon_cfg, lcm_url),
	 .size = 256, .def_str = "", .present_offset = NOKEY,
	 .help = "LCM provider URL; empty: LCM_DEFAULT_URL or LCM's default"},
	{.name = "ttl", .type = HC_CFG_INT, .offset = offsetof(struct hc_daemon_cfg, lcm_ttl),
	 .def = 0, .min = 0, .max = 255,
	 .present_offset = offsetof(struct hc_daemon_cfg, lcm_ttl_given),
	 .help = "multicast TTL: 0 keeps the messages on this host"},
	{.name = "commands", .type = HC_CFG_ENUM, .offset = offsetof(struct hc_daemon_cfg, lcm_commands),
	 .choices = lcm_command_names, .def = HC_LCM_COMMANDS_NONE, .present_offset = NOKEY,
	 .help = "none | abort: an abort on the COMMAND channel is obeyed (an HMI stop button); "
		 "start and confirm come only from the control socket"},
};
/* clang-format on */

int hc_daemon_cfg_parse(struct hc_ini *ini, struct hc_daemon_cfg *cfg, struct hc_error *err)
{
	int rc;

	memset(cfg, 0, sizeof(*cfg));
	rc = hc_cfg_apply(ini, hc_ini_find_section(ini, "daemon"), "daemon", daemon_keys,
			  N(daemon_keys), cfg, err);
	if (rc == 0)
		rc = hc_cfg_apply(ini, hc_ini_find_section(ini, "lcm"), "lcm", lcm_keys,
				  N(lcm_keys), cfg, err);
	if (rc == 0 && cfg->state_dir[0] != '/') {
		int line = 0;
		hc_ini_get(ini, hc_ini_find_section(ini, "daemon"), "state_dir", &line);
		return hc_error_set(err, -EINVAL,
				    "%s:%d: [daemon] state_dir must be an absolute path",
				    hc_ini_name(ini), line);
	}
	if (rc == 0 && cfg->control_socket[0] != '/') {
		int line = 0;
		hc_ini_get(ini, hc_ini_find_section(ini, "daemon"), "control_socket", &line);
		return hc_error_set(err, -EINVAL,
				    "%s:%d: [daemon] control_socket must be an absolute path",
				    hc_ini_name(ini), line);
	}
	if (rc == 0 && cfg->log_level < 3)
		cfg->log_level = 3;
	return rc;
}

void hc_daemon_cfg_print(FILE *out, const struct hc_daemon_cfg *cfg)
{
	hc_cfg_print(out, "daemon", daemon_keys, N(daemon_keys), cfg);
	hc_cfg_print(out, "lcm", lcm_keys, N(lcm_keys), cfg);
}

void hc_daemon_lcm_url(const struct hc_daemon_cfg *cfg, char *out, size_t len)
{
	const char *url = cfg->lcm_url[0] ? cfg->lcm_url : getenv("LCM_DEFAULT_URL");

	if (!url || !*url)
		url = "udpm://239.255.76.67:7667";
	if (cfg->lcm_ttl_given && !strstr(url, "ttl="))
		snprintf(out, len, "%s%cttl=%d", url, strchr(url, '?') ? '&' : '?', cfg->lcm_ttl);
	else
		snprintf(out, len, "%s", url);
}

void hc_channel(char *out, size_t len, const char *robot, const char *what)
{
	size_t n = 0, i;
	char up[80];

	for (i = 0; robot[i] && n + 1 < sizeof(up); i++)
		up[n++] = robot[i] == '-' ? '_' : (char)toupper((unsigned char)robot[i]);
	up[n] = '\0';
	snprintf(out, len, "HEADCAL_%s_%s", up, what);
}
