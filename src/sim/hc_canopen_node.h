/* A CiA 406 absolute encoder, emulated: the frames a real encoder sends, for tests and the
 * simulated cell. Boot-up heartbeat, NMT (start/stop/pre-op/reset), TPDO with the position
 * value 6004h (UNSIGNED32, little-endian, bytes 0..3) on every SYNC while operational
 * (transmission type 1), heartbeat producer, SDO expedited upload of 1000h, 6001h, 6002h,
 * 6004h (others: abort "object does not exist"; downloads: abort "attempt to write a read
 * only object"; segmented: abort "command specifier not valid"). Fault switches make it stop
 * its heartbeat, stop its TPDO, or garble the TPDO (wrong length).
 *
 * The node is a pure state machine (frames in, frames out); hc_co_node_run() drives a set of
 * nodes on one CAN handle. */
#ifndef HC_CANOPEN_NODE_H
#define HC_CANOPEN_NODE_H

#include <stdint.h>

#include <linux/can.h>

#include "hc_can.h"

#ifdef __cplusplus
extern "C" {
#endif

struct hc_co_node_cfg {
	int node_id;	     /* 1..127 */
	int tpdo;	     /* 1..4: COB-ID 0x80 + 0x100*tpdo + node */
	uint32_t resolution; /* 6001h: counts per revolution */
	uint32_t range;	     /* 6002h: total range in counts (resolution * turns) */
	int heartbeat_ms;    /* 1017h producer heartbeat time; 0: none */
	int autostart;	     /* go operational by itself after boot-up (no NMT needed) */
};

/* Fault switches (hc_co_node_set_faults). */
#define HC_NODE_FAULT_NO_HEARTBEAT 0x1 /* stop producing heartbeats */
#define HC_NODE_FAULT_NO_TPDO	   0x2 /* ignore SYNC */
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
void hc_co_node_set_faults(struct hc_co_node *node, unsigned faults);
int hc_co_node_state(const struct hc_co_node *node);	  /* enum hc_nmt_state */
uint32_t hc_co_node_syncs(const struct hc_co_node *node); /* SYNCs seen */
int hc_co_node_id(const struct hc_co_node *node);

/* Power on at mono_ns: writes the boot-up frame into out; returns frames written. */
int hc_co_node_boot(struct hc_co_node *node, int64_t mono_ns, struct can_frame *out, int max);
/* Handle one received frame; writes the answers (at most max) and returns their count. */
int hc_co_node_handle(struct hc_co_node *node, const struct can_frame *in, struct can_frame *out,
		      int max);
/* Produce what is due at mono_ns (heartbeat); returns frames written. */
int hc_co_node_tick(struct hc_co_node *node, int64_t mono_ns, struct can_frame *out, int max);
/* When the node next needs hc_co_node_tick (INT64_MAX: never). */
int64_t hc_co_node_next_due(const struct hc_co_node *node);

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
