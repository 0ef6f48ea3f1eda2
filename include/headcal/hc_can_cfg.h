/* Joint encoders on CAN: the [can] section and one [encoder <joint>] section per joint read
 * over CAN (src/can_cfg.c). The values of one encoder and their decoding are hc_encoder.h.
 *
 *   [can]
 *   interface = can0            ; socketcan (production), or
 *   backend = local             ; with bus = /run/headcal/bus (simulated cell, demo)
 *   sync_period_ms = 1
 *   heartbeat_timeout_ms = 100
 *
 * Config parsing is init only. */
#ifndef HC_CAN_CFG_H
#define HC_CAN_CFG_H

#include <stdio.h>

#include <headcal/hc_encoder.h>
#include <headcal/hc_error.h>
#include <headcal/hc_ini.h>
#include <headcal/hc_robot.h>

#ifdef __cplusplus
extern "C" {
#endif

enum hc_can_backend { HC_CAN_SOCKETCAN = 0, HC_CAN_LOCAL = 1 };

#define HC_CAN_NAME_MAX 108 /* interface name or bus directory (sun_path size) */

struct hc_can_opts; /* hc_can.h */

#define HC_CAN_MAX_ENCODERS HC_MAX_JOINTS

struct hc_can_cfg {
	int present; /* a [can] section was given */
	enum hc_can_backend backend;
	char interface[HC_CAN_NAME_MAX]; /* socketcan */
	char bus[HC_CAN_NAME_MAX];	 /* local backend: bus directory */
	double sync_period_ms;		 /* SYNC period (0: no SYNC producer) */
	int heartbeat_timeout_ms;	 /* default for encoders */
	int rcvbuf;			 /* SO_RCVBUF bytes */
	int rt_priority;    /* SCHED_FIFO priority of the acquisition thread, 0: none */
	int cpu;	    /* CPU for the acquisition thread, -1: any */
	int rx_window_pct;  /* share of the period to wait for TPDOs after SYNC */
	int sdo_timeout_ms; /* start-up SDO answer timeout */
	int nmt_start;	    /* send NMT start to the configured nodes */
	int error_frames;   /* receive and report error frames */
	int n_encoders;
	struct hc_encoder_cfg enc[HC_CAN_MAX_ENCODERS];
};

/* Read [can] and [encoder <joint>] sections (claiming them). No [can] section: present = 0 and
 * any [encoder] section is an error. 0 or -EINVAL with err naming file:line. Init only. */
int hc_can_cfg_parse(struct hc_ini *ini, const struct hc_robot *robot, struct hc_can_cfg *out,
		     struct hc_error *err);

/* The backend options for cfg: backend, interface or bus, receive buffer, and every error
 * class when error_frames is on. Any thread. */
void hc_can_opts_from_cfg(struct hc_can_opts *o, const struct hc_can_cfg *cfg);

/* Print the effective [can] and [encoder] sections in config syntax. Init only. */
void hc_can_cfg_print(FILE *out, const struct hc_can_cfg *cfg);

#ifdef __cplusplus
}
#endif
#endif
