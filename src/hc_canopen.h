/* A minimal CANopen (CiA 301) master for absolute encoders (CiA 406): NMT start of the
 * configured nodes, a SYNC producer (driven by the acquisition thread, src/acq.c), the
 * position value 6004h decoded from the configured TPDO, a heartbeat consumer with a timeout
 * per node, EMCY counted, and SDO expedited upload at start-up that checks resolution 6001h and
 * range 6002h against the config. Raw-mapped (non-CANopen) encoders go through the same path.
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
};

/* Bus-level events seen by the master (error frames). */
struct hc_canopen_bus {
	uint64_t err_frames;
	uint64_t bus_off;
	struct hc_can_err last_err; /* the latest error frame, decoded */
	uint64_t unexpected;	    /* frames that no configured object explains */
};

struct hc_canopen;

/* Build a master for the configured encoders. NULL on error (err says why). Init only. */
struct hc_canopen *hc_canopen_create(const struct hc_can_cfg *cfg, struct hc_error *err);
/* Accepts NULL. Init only. */
void hc_canopen_destroy(struct hc_canopen *co);

/* The kernel filters the master needs: TPDOs (raw ids), heartbeats, SDO answers, EMCY.
 * Returns the count written (at most max) or -ENOSPC. Init only. */
int hc_canopen_filters(const struct hc_canopen *co, struct can_filter *out, int max);

/* Start-up, blocking up to sdo_timeout_ms per request: for every CANopen encoder with
 * check_sdo, upload 6001h and 6002h and compare with counts_per_rev and counts_per_rev *
 * multiturn (a mismatch names the joint, the node and both values; an abort names its code);
 * then NMT start of each configured node when nmt_start. 0 or negative errno. Init only. */
int hc_canopen_startup(struct hc_canopen *co, struct hc_can *can, struct hc_error *err);

/* One SDO expedited upload, blocking up to timeout_ms (frames for other objects are fed to
 * hc_canopen_rx meanwhile). 0, -ETIMEDOUT, or -EPROTO with *abort set. Init only. */
int hc_canopen_sdo_upload(struct hc_canopen *co, struct hc_can *can, int node, uint16_t index,
			  uint8_t sub, int timeout_ms, uint32_t *value, uint32_t *abort);

/* SYNC number sync is about to go out; mono_ns and real_ns are the clocks read just before
 * sending it (CLOCK_MONOTONIC, CLOCK_REALTIME). Joints still waiting for the previous one count
 * a miss; a TPDO whose kernel receive time is earlier than real_ns answers an older SYNC and
 * is counted late, not fresh. Real-time safe. */
void hc_canopen_sync_sent(struct hc_canopen *co, uint32_t sync, int64_t mono_ns, int64_t real_ns);

/* Feed one received frame (data or error) handled at mono_ns. Returns the joint index whose
 * position it updated, or -1. Real-time safe. */
int hc_canopen_rx(struct hc_canopen *co, const struct hc_can_rx *rx, int64_t mono_ns);

/* Age heartbeats and samples at mono_ns (sets/clears HC_JS_HEARTBEAT, HC_JS_VALID). Real-time
 * safe. */
void hc_canopen_tick(struct hc_canopen *co, int64_t mono_ns);

/* A frame the master wants sent now (an NMT start for a node that rebooted after start-up):
 * 1 with *out filled, or 0. Call after feeding frames. Real-time safe. */
int hc_canopen_next_tx(struct hc_canopen *co, struct can_frame *out);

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
