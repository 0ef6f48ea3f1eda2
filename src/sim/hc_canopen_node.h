/* A CiA 406 absolute encoder, emulated as a CiA 301 slave: the frames a real encoder sends and
 * the object dictionary a real one has, for tests and the simulated cell.
 *
 *   1000h device type (CiA 406 rotary single-turn, multi-turn, or linear), 1001h error
 *   register, 1008h device name, 100Ah software version, 1017h producer heartbeat time
 *   (writable; the heartbeat follows it), 1018h:00-04 identity, the TPDO's communication
 *   parameters 1800h:01-03,05 and mapping 1A00h:00-08 (for TPDO k: 1800h + k - 1, 1A00h + k - 1;
 *   writable in pre-operational only, in the order CiA 301 prescribes), 6001h and 6002h
 *   (rotary) or 6005h:01 (linear), and 6004h, the position, live whenever it is read.
 *   SDO: expedited and segmented upload and download; block transfers and everything else
 *   are answered with the CiA 301 abort codes. NMT: start, stop, pre-operational, resets
 *   (a reset restores the power-on values). TPDO: on SYNC (transmission types 0-240) or on
 *   its event timer (254, 255), with the mapped objects.
 *
 * The object dictionary is one table (src/sim/canopen_node.c); the EDS file that describes it
 * (hc_co_node_write_eds) is written from that table, so the two cannot disagree. Fault switches
 * make it stop its heartbeat, stop its TPDO, garble the TPDO (wrong length) or ignore SDO.
 *
 * The node is a pure state machine (frames in, frames out); hc_co_node_run() drives a set of
 * nodes on one CAN handle. */
#ifndef HC_CANOPEN_NODE_H
#define HC_CANOPEN_NODE_H

#include <stdint.h>
#include <stdio.h>

#include <linux/can.h>

#include "hc_can.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HC_CO_NODE_MAP_MAX 8

/* What the node is at power-on. Zero-initialised fields mean: rotary, TPDO type 1 (every SYNC),
 * no event timer, the mapping 6004h alone, the serial number derived from the node id. */
struct hc_co_node_cfg {
	int node_id;	     /* 1..127 */
	int tpdo;	     /* 1..4: COB-ID 0x80 + 0x100*tpdo + node */
	uint32_t resolution; /* rotary 6001h: counts per revolution */
	uint32_t range;	     /* rotary 6002h: total range in counts (resolution * turns) */
	int heartbeat_ms;    /* 1017h producer heartbeat time; 0: none */
	int autostart;	     /* go operational by itself after boot-up (no NMT needed) */
	int linear;	     /* 1: absolute linear encoder (6005h), 0: rotary (6001h, 6002h) */
	uint32_t step_nm;    /* linear 6005h:01: measuring step, nm */
	int tpdo_type;	     /* 1800h:02: 1..240, 254, 255; 0 here means 1 */
	int event_timer_ms;  /* 1800h:05 */
	int n_map;	     /* 1A00h:00; 0 here means the mapping 6004h alone */
	uint32_t map[HC_CO_NODE_MAP_MAX]; /* 1A00h:01.., each 6004h:00/32 or 1001h:00/8 */
	uint32_t serial;		  /* 1018h:04; 0: 0x48430000 + node id */
};

/* What a real encoder ships with, as this emulator's EDS describes it: heartbeat off, TPDO on
 * a 100 ms event timer (type 254); a rotary 13-bit x 12-bit multi-turn or a 1 um linear
 * encoder. Any thread. */
void hc_co_node_factory_cfg(struct hc_co_node_cfg *cfg, int node_id, int linear);

/* Fault switches (hc_co_node_set_faults). */
#define HC_NODE_FAULT_NO_HEARTBEAT 0x1 /* stop producing heartbeats */
#define HC_NODE_FAULT_NO_TPDO	   0x2 /* ignore SYNC and the event timer */
#define HC_NODE_FAULT_GARBLE	   0x4 /* TPDO with dlc 2 */
#define HC_NODE_FAULT_NO_SDO	   0x8 /* do not answer SDO requests */

struct hc_co_node;

/* NULL on a bad config (errno EINVAL). Init only. */
struct hc_co_node *hc_co_node_create(const struct hc_co_node_cfg *cfg);
void hc_co_node_destroy(struct hc_co_node *node);

/* Position value (counts, reduced modulo range) sent in the next TPDO. Any thread that
 * owns the node. */
void hc_co_node_set_position(struct hc_co_node *node, uint32_t counts);
uint32_t hc_co_node_position(const struct hc_co_node *node);
/* Called whenever the node needs its position outside a SYNC (an SDO upload of 6004h, an
 * event-timer TPDO): it calls hc_co_node_set_position with the position at that moment. NULL:
 * the last position set. */
typedef void (*hc_co_node_sample_fn)(void *ctx, struct hc_co_node *node);
void hc_co_node_set_sampler(struct hc_co_node *node, hc_co_node_sample_fn fn, void *ctx);
void hc_co_node_set_faults(struct hc_co_node *node, unsigned faults);
int hc_co_node_state(const struct hc_co_node *node);	  /* enum hc_nmt_state */
uint32_t hc_co_node_syncs(const struct hc_co_node *node); /* SYNCs seen */
int hc_co_node_id(const struct hc_co_node *node);
/* The present 1017h, 1800h:01 and 1800h:02 (for tests). */
int hc_co_node_heartbeat_ms(const struct hc_co_node *node);
uint32_t hc_co_node_tpdo_cob_id(const struct hc_co_node *node);
int hc_co_node_tpdo_type(const struct hc_co_node *node);

/* Power on at mono_ns: writes the boot-up frame into out; returns frames written. */
int hc_co_node_boot(struct hc_co_node *node, int64_t mono_ns, struct can_frame *out, int max);
/* Handle one received frame; writes the answers (at most max) and returns their count. */
int hc_co_node_handle(struct hc_co_node *node, const struct can_frame *in, struct can_frame *out,
		      int max);
/* Produce what is due at mono_ns (heartbeat, event-timer TPDO); returns frames written (at
 * most 2). */
int hc_co_node_tick(struct hc_co_node *node, int64_t mono_ns, struct can_frame *out, int max);
/* When the node next needs hc_co_node_tick (INT64_MAX: never). */
int64_t hc_co_node_next_due(const struct hc_co_node *node);

/* Write the EDS (CiA 306) of a node with this power-on config: every object of the table with
 * its access, type and default value (node-id-relative values as $NODEID+...). 0 or negative
 * errno. Init only. */
int hc_co_node_write_eds(FILE *out, const struct hc_co_node_cfg *cfg, const char *file_name);

/* Called by hc_co_node_run for every SYNC before the TPDOs are produced (set positions). */
typedef void (*hc_co_node_sync_fn)(void *ctx, struct hc_co_node *node, uint32_t sync_count);

/* Boot the nodes, then serve them on can until stop_fd becomes readable (an eventfd or a
 * pipe; -1: forever). Of several SYNCs found waiting at once only the last is answered (a
 * real encoder has no backlog; a late answer would be taken for the next SYNC's). 0 on stop,
 * negative errno on a CAN failure other than a link going down. Blocking; runs on its own thread or
 * process. */
int hc_co_node_run(struct hc_co_node **nodes, int n, struct hc_can *can, int stop_fd,
		   hc_co_node_sync_fn on_sync, void *ctx);

#ifdef __cplusplus
}
#endif
#endif
