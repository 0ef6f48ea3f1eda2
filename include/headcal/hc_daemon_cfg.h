/* The daemon's own config: [daemon] (state directory, logging, live-state rates, the
 * encoders' grace times) and [lcm] (URL, channels), and the channel names every LCM peer
 * derives from the robot's name (src/daemon_cfg.c). Init only. */
#ifndef HC_DAEMON_CFG_H
#define HC_DAEMON_CFG_H

#include <stdio.h>

#include <headcal/hc_error.h>
#include <headcal/hc_ini.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_DAEMON_PATH_MAX	  512
#define HC_CONTROL_DEFAULT_SOCKET "/run/headcald/control"

/* [lcm] commands: start and confirm come only from the control socket; an abort on LCM is
 * obeyed where a site wants a stop button on the network. */
enum hc_lcm_commands { HC_LCM_COMMANDS_NONE = 0, HC_LCM_COMMANDS_ABORT = 1 };

/* [daemon] and [lcm]. */
struct hc_daemon_cfg {
	char state_dir[HC_DAEMON_PATH_MAX]; /* results, one JSON file each */
	int log_level;			    /* 3 err .. 7 debug */
	double joints_hz, status_hz;	    /* live state rates */
	double encoder_timeout_s;	    /* READY waits this long for the encoders */
	double stall_ms;		    /* the acquisition thread is stalled past this */
	double encoder_grace_ms;	    /* invalid encoders for longer than this: a fault */
	char lcm_url[256];		    /* empty: LCM_DEFAULT_URL or LCM's default */
	int lcm_ttl;			    /* multicast TTL (0: this host only) */
	int lcm_ttl_given;
	int ring_slots;				 /* publisher ring: messages in flight */
	char control_socket[HC_DAEMON_PATH_MAX]; /* the operator's socket */
	char operator_group[64];		 /* who may use it */
	enum hc_lcm_commands lcm_commands;	 /* what the COMMAND channel may still do */
};

/* Read [daemon] and [lcm] (claiming them). 0 or -EINVAL with err naming file:line. */
int hc_daemon_cfg_parse(struct hc_ini *ini, struct hc_daemon_cfg *cfg, struct hc_error *err);
void hc_daemon_cfg_print(FILE *out, const struct hc_daemon_cfg *cfg);

/* The LCM URL the daemon and the tools use: the configured one, or LCM_DEFAULT_URL, with the
 * TTL applied when it was configured. Any thread. */
void hc_daemon_lcm_url(const struct hc_daemon_cfg *cfg, char *out, size_t len);

/* Channel names: HEADCAL_<ROBOT>_<what>, the robot name in upper case ('-' becomes '_'). */
void hc_channel(char *out, size_t len, const char *robot, const char *what);

#ifdef __cplusplus
}
#endif
#endif
