/* A minimal CANopen (CiA 301) master for absolute encoders (CiA 406): start-up over SDO
 * (expedited) that checks each node against its [encoder] section (1000h device type,
 * 6001h/6002h or 6005h), reads its identity (1018h) and configures what the master relies on
 * (1017h heartbeat, the TPDO on every SYNC, optionally its mapping; docs/can.md), NMT start of
 * the configured nodes, a SYNC producer (driven by the acquisition thread, src/acq.c), the
 * position value 6004h decoded from the configured TPDO, a heartbeat consumer with a timeout
 * per node, EMCY counted. Raw-mapped (non-CANopen) encoders go through the same path.
 *
 * The frame builders and parsers are pure (hc_canopen_frame.h). The master keeps preallocated
 * state only: after hc_canopen_create() nothing allocates. */
#ifndef HC_CANOPEN_H
#define HC_CANOPEN_H

#include <stdint.h>

#include <linux/can.h>

#include "hc_can.h"
#include <headcal/hc_can_cfg.h>
#include "hc_canopen_frame.h"
#include <headcal/hc_error.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- the master ---- */

/* Per-joint state flags. */
#define HC_JS_VALID	   0x01 /* a position is known and not stale */
#define HC_JS_FRESH	   0x02 /* answered the latest SYNC (raw: a frame within one period) */
#define HC_JS_HEARTBEAT	   0x04 /* heartbeat within its timeout (raw: frames within it) */
#define HC_JS_OPERATIONAL  0x08 /* node reports NMT operational (raw: always set) */
#define HC_JS_OUT_OF_RANGE 0x10 /* last raw value outside the configured range */
#define HC_JS_EMCY	   0x20 /* an EMCY with a non-zero code is pending */
#define HC_JS_RECONFIG	   0x40 /* rebooted after start-up: not configured again yet */

struct hc_joint_state {
	double pos;	    /* rad or m */
	double vel;	    /* rad/s or m/s, from successive samples and their timestamps */
	int64_t raw;	    /* last raw value */
	int64_t ts_ns;	    /* kernel receive time of that sample, CLOCK_REALTIME ns */
	int64_t mono_ns;    /* CLOCK_MONOTONIC time it was handled */
	uint32_t sync;	    /* SYNC counter the sample answered */
	unsigned flags;	    /* HC_JS_* */
	int nmt_state;	    /* enum hc_nmt_state */
	uint16_t emcy_code; /* last EMCY error code */
	uint64_t samples;   /* samples decoded */
	uint64_t missed;    /* SYNCs left unanswered */
	uint64_t late;	    /* TPDOs that arrived after the next SYNC went out */
	uint64_t hb_losses; /* heartbeat timeouts seen */
	uint64_t garbled;   /* frames on the id that did not decode (short dlc, RTR) */
	uint64_t boots;	    /* boot-ups (0x700+n data 00) seen after start-up: reboots */
};

/* Bus-level events seen by the master (error frames). */
struct hc_canopen_bus {
	uint64_t err_frames;
	uint64_t bus_off;
	struct hc_can_err last_err; /* the latest error frame, decoded */
	uint64_t unexpected;	    /* frames that no configured object explains */
};

/* What a node said about itself at start-up. */
struct hc_co_identity {
	int read;	       /* 1: start-up read 1000h and 1018h */
	uint32_t device_type;  /* 1000h */
	uint32_t vendor_id;    /* 1018h:01 */
	uint32_t product_code; /* 1018h:02; 0 when the node has no such sub-index */
	uint32_t revision;     /* 1018h:03; likewise */
	uint32_t serial;       /* 1018h:04; likewise */
};

struct hc_canopen;

/* Build a master for the configured encoders. NULL on error (err says why). Init only. */
struct hc_canopen *hc_canopen_create(const struct hc_can_cfg *cfg, struct hc_error *err);
/* Accepts NULL. Init only. */
void hc_canopen_destroy(struct hc_canopen *co);

/* The kernel filters the master needs: TPDOs (raw ids), heartbeats, SDO answers, EMCY.
 * Returns the count written (at most max) or -ENOSPC. Init only. */
int hc_canopen_filters(const struct hc_canopen *co, struct can_filter *out, int max);

/* Start-up, blocking up to sdo_timeout_ms per request, for every CANopen encoder in turn:
 *   check_sdo or configure: read 1000h (CiA 406, and the type the config describes: rotary
 *     single-turn, multi-turn, linear) and 1018h:00-04 (hc_canopen_identity);
 *   check_sdo: rotary 6001h against counts_per_rev and 6002h against counts_per_rev *
 *     multiturn, linear 6005h:01 (nm) against counts_per_m;
 *   configure: NMT pre-operational (when nmt_start), write 1017h = heartbeat_ms, then the
 *     TPDO as CiA 301 orders it: 1800h:01 disabled, 1800h:02 = 1 (every SYNC), with map_tpdo
 *     1A00h:00 = 0, 1A00h:01 = 6004h:00/32, 1A00h:00 = 1, then 1800h:01 enabled; read each
 *     back, and the mapping (6004h must be first);
 * then NMT start of each configured node when nmt_start. A mismatch names the joint, the
 * node, both values and the config line of the key; an abort names the object and its code.
 * 0 or negative errno. Init only. */
int hc_canopen_startup(struct hc_canopen *co, struct hc_can *can, struct hc_error *err);

/* Encoder i's 1000h and 1018h as start-up read them (read = 0 when it did not). Any thread
 * once start-up returned: they do not change after. */
void hc_canopen_identity(const struct hc_canopen *co, int i, struct hc_co_identity *out);

/* One SDO expedited upload, blocking up to timeout_ms (frames for other objects are fed to
 * hc_canopen_rx meanwhile). 0, -ETIMEDOUT, or -EPROTO with *abort set. Init only. */
int hc_canopen_sdo_upload(struct hc_canopen *co, struct hc_can *can, int node, uint16_t index,
			  uint8_t sub, int timeout_ms, uint32_t *value, uint32_t *abort);
/* One SDO expedited download of size 1..4 bytes, likewise. Init only. */
int hc_canopen_sdo_download(struct hc_canopen *co, struct hc_can *can, int node, uint16_t index,
			    uint8_t sub, uint32_t value, int size, int timeout_ms, uint32_t *abort);

/* SYNC number sync is about to go out; mono_ns and real_ns are the clocks read just before
 * sending it (CLOCK_MONOTONIC, CLOCK_REALTIME). Joints still waiting for the previous one count
 * a miss; a TPDO whose kernel receive time is earlier than real_ns answers an older SYNC and
 * is counted late, not fresh. Real-time safe. */
void hc_canopen_sync_sent(struct hc_canopen *co, uint32_t sync, int64_t mono_ns, int64_t real_ns);

/* Feed one received frame (data or error) handled at mono_ns. Returns the joint index whose
 * position it updated, or -1. A node's boot-up makes its next position decode afresh, as the
 * first one at start-up (the turn from the limits; no speed across the outage), and the
 * positions of a node waiting for its reconfiguration (HC_JS_RECONFIG) are not decoded.
 * Real-time safe. */
int hc_canopen_rx(struct hc_canopen *co, const struct hc_can_rx *rx, int64_t mono_ns);

/* Age heartbeats and samples at mono_ns (sets/clears HC_JS_HEARTBEAT, HC_JS_VALID). Real-time
 * safe. */
void hc_canopen_tick(struct hc_canopen *co, int64_t mono_ns);

/* A frame the master wants sent now (an NMT start for a node that fell back to pre-operational,
 * or that rebooted and is not configured by the master): 1 with *out filled, or 0. Call after
 * feeding frames. Real-time safe. */
int hc_canopen_next_tx(struct hc_canopen *co, struct can_frame *out);

/* ---- configuring a rebooted node again ----
 *
 * A node comes back from a power cycle with its makers' defaults. When the master configures
 * it (configure = yes), its boot-up after start-up is not answered with an NMT start from the
 * acquisition thread: the joint is marked HC_JS_RECONFIG (never valid) and waits for the
 * reconfiguration thread (hc_co_reconf.h), which runs the SDO transfers of start-up on a master
 * of its own, starts the node and calls hc_canopen_reconf_done. Until then the acquisition
 * master sends it no NMT start, not even on a pre-operational heartbeat. */

/* 1 when encoder i rebooted after start-up and is not configured again yet, with *boot the
 * number of that boot-up (hand it to hc_canopen_reconf_done); 0 otherwise. Any thread. */
int hc_canopen_reconf_pending(const struct hc_canopen *co, int i, uint32_t *boot);
/* Encoder i was configured again and started after its boot-up number boot. A later boot-up
 * keeps it pending. Any thread. */
void hc_canopen_reconf_done(struct hc_canopen *co, int i, uint32_t boot);
/* Configure encoder i again as start-up did (NMT pre-operational, the checks, 1000h and 1018h,
 * the writes and read-backs), then NMT start when nmt_start; blocking, up to sdo_timeout_ms per
 * transfer. co must be a master of its own on a CAN handle of its own, not the one the
 * acquisition thread drives (its SDO state is not shared). Its identity (hc_canopen_identity)
 * is what the node says now. was (NULL: not checked): the identity read at start-up; a node
 * whose vendor-ID, product code or serial number differ from it is another device: it is
 * neither configured nor started (-ENODEV, err naming both). 0 or negative errno, err as at
 * start-up; -ECANCELED when the cancel fd became readable. Not real-time. */
int hc_canopen_reconfigure(struct hc_canopen *co, struct hc_can *can, int i,
			   const struct hc_co_identity *was, struct hc_error *err);
/* An fd (an eventfd) whose becoming readable makes the SDO transfers in progress and later ones
 * give up at once with -ECANCELED; -1 (the default): none. It is polled, never read. Init
 * only. */
void hc_canopen_set_cancel_fd(struct hc_canopen *co, int fd);

/* 1 when every SYNC-driven joint has answered the latest SYNC. Real-time safe. */
int hc_canopen_all_fresh(const struct hc_canopen *co);

/* Number of joints, and a copy of one joint's state. Real-time safe (same thread as rx). */
int hc_canopen_joint_count(const struct hc_canopen *co);
void hc_canopen_joint(const struct hc_canopen *co, int i, struct hc_joint_state *out);
/* The robot joint index of encoder i, and its name. */
int hc_canopen_joint_index(const struct hc_canopen *co, int i);
const char *hc_canopen_joint_name(const struct hc_canopen *co, int i);
void hc_canopen_bus(const struct hc_canopen *co, struct hc_canopen_bus *out);

#ifdef __cplusplus
}
#endif
#endif
