/* A minimal CANopen (CiA 301) master for absolute encoders (CiA 406): NMT start of the
 * configured nodes, a SYNC producer (driven by the acquisition thread, src/acq.c), the
 * position value 6004h decoded from the configured TPDO, a heartbeat consumer with a timeout
 * per node, EMCY counted, and SDO expedited upload at start-up that checks resolution 6001h and
 * range 6002h against the config. Raw-mapped (non-CANopen) encoders go through the same path.
 *
 * The frame builders and parsers are pure (src/can_decode.c). The master keeps preallocated
 * state only: after hc_canopen_create() nothing allocates. */
#ifndef HC_CANOPEN_H
#define HC_CANOPEN_H

#include <stdint.h>

#include <linux/can.h>

#include <headcal/hc_can.h>
#include <headcal/hc_encoder_cfg.h>
#include <headcal/hc_error.h>

#ifdef __cplusplus
extern "C" {
#endif

/* COB-IDs of the predefined connection set. */
#define HC_CO_NMT	 0x000
#define HC_CO_SYNC	 0x080
#define HC_CO_EMCY(n)	 (0x080 + (n))
#define HC_CO_TPDO(k, n) (0x080 + 0x100 * (k) + (n)) /* k = 1..4 */
#define HC_CO_SDO_TX(n)	 (0x580 + (n))		     /* server -> client (answers) */
#define HC_CO_SDO_RX(n)	 (0x600 + (n))		     /* client -> server (requests) */
#define HC_CO_HB(n)	 (0x700 + (n))

enum hc_nmt_cmd {
	HC_NMT_START = 0x01,
	HC_NMT_STOP = 0x02,
	HC_NMT_ENTER_PREOP = 0x80,
	HC_NMT_RESET_NODE = 0x81,
	HC_NMT_RESET_COMM = 0x82,
};

enum hc_nmt_state {
	HC_NMT_UNKNOWN = -1, /* nothing heard */
	HC_NMT_BOOTUP = 0x00,
	HC_NMT_STOPPED = 0x04,
	HC_NMT_OPERATIONAL = 0x05,
	HC_NMT_PREOPERATIONAL = 0x7f,
};

/* CiA 406 objects checked at start-up. */
#define HC_CO_OBJ_RESOLUTION  0x6001 /* measuring units per revolution, UNSIGNED32 */
#define HC_CO_OBJ_RANGE	      0x6002 /* total measuring range in measuring units, UNSIGNED32 */
#define HC_CO_OBJ_POSITION    0x6004 /* position value, UNSIGNED32 (INTEGER32 on some) */
#define HC_CO_OBJ_DEVICE_TYPE 0x1000

/* Some SDO abort codes (CiA 301 table 22). */
#define HC_SDO_ABORT_TIMEOUT	 0x05040000u
#define HC_SDO_ABORT_BAD_CS	 0x05040001u
#define HC_SDO_ABORT_READ_ONLY	 0x06010002u
#define HC_SDO_ABORT_NO_OBJECT	 0x06020000u
#define HC_SDO_ABORT_NO_SUBINDEX 0x06090011u
#define HC_SDO_ABORT_GENERAL	 0x08000000u

/* ---- pure frame builders and parsers, real-time safe ---- */

void hc_co_nmt_frame(struct can_frame *f, enum hc_nmt_cmd cmd, int node); /* node 0: all */
void hc_co_sync_frame(struct can_frame *f);
void hc_co_heartbeat_frame(struct can_frame *f, int node, enum hc_nmt_state state);
void hc_co_sdo_upload_request(struct can_frame *f, int node, uint16_t index, uint8_t sub);
/* Expedited upload answer of size 1..4 bytes (server side). */
void hc_co_sdo_upload_answer(struct can_frame *f, int node, uint16_t index, uint8_t sub,
			     uint32_t value, int size);
/* Abort transfer; from_server selects 0x580+node (server) or 0x600+node (client). */
void hc_co_sdo_abort_frame(struct can_frame *f, int node, int from_server, uint16_t index,
			   uint8_t sub, uint32_t code);

struct hc_sdo_answer {
	int node;
	uint16_t index;
	uint8_t sub;
	int aborted; /* 1: abort_code holds the reason */
	uint32_t abort_code;
	uint32_t value; /* expedited upload data */
	int size;	/* bytes of value (4 when the server did not say) */
};

/* Parse an SDO server answer (0x581..0x5ff): 0, -EINVAL when f is not one, -ENOTSUP for a
 * valid answer that is not an expedited upload or an abort (segmented, download ack). */
int hc_co_sdo_parse(const struct can_frame *f, struct hc_sdo_answer *out);
/* Parse a heartbeat (0x701..0x77f, 1 byte): 0 or -EINVAL. */
int hc_co_heartbeat_parse(const struct can_frame *f, int *node, int *state);
/* What an SDO abort code means (CiA 301), e.g. "object does not exist in the object
 * dictionary"; "unknown abort code" when not listed. Any thread. */
const char *hc_co_sdo_abort_name(uint32_t code);
/* "operational", "pre-operational", "stopped", "boot-up", "unknown". Any thread. */
const char *hc_co_nmt_state_name(int state);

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

/* A SYNC went out at mono_ns carrying counter sync; joints still waiting for the previous one
 * count a miss. Real-time safe. */
void hc_canopen_sync_sent(struct hc_canopen *co, uint32_t sync, int64_t mono_ns);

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
