/* Joint encoders: one [encoder <joint>] section's values, and the pure decoding from a CAN
 * frame to a joint value (src/encoder.c), shared by the CANopen master, the acquisition thread
 * and the simulated encoder nodes. The [can] section that holds them is hc_can_cfg.h.
 *
 *   [encoder q2]
 *   node_id = 2                 ; CANopen CiA 406, position 6004h in TPDO1 (0x182), or
 *   ; can_id = 0x1a0 / byte_offset / width_bits / endian / signed for a raw encoder
 *   counts_per_rev = 131072     ; or counts_per_m for a linear encoder
 *   multiturn = 4096            ; revolutions counted before the value wraps (1: single-turn)
 *   offset_deg = -12.5          ; joint = direction * counts / counts_per_rev * 360 + offset
 *   direction = 1
 *
 * The decoding functions are real-time safe. */
#ifndef HC_ENCODER_H
#define HC_ENCODER_H

#include <stdint.h>

#include <linux/can.h>

#include <headcal/hc_robot.h>

#ifdef __cplusplus
extern "C" {
#endif

enum hc_enc_kind { HC_ENC_CANOPEN = 0, HC_ENC_RAW = 1 };

/* Where the position sits in a frame. CANopen 6004h in a TPDO is {0x180+node, 0, 32, little,
 * unsigned}. The value is the low width_bits of the ceil(width_bits/8) bytes at byte_offset,
 * read in the given byte order. */
struct hc_raw_map {
	canid_t can_id;	 /* 11-bit, or 29-bit with CAN_EFF_FLAG */
	int byte_offset; /* 0..7 */
	int width_bits;	 /* 1..64; byte_offset + ceil(width_bits/8) <= 8 */
	int big_endian;	 /* 0: little-endian (CANopen), 1: big-endian */
	int is_signed;	 /* two's complement in width_bits */
};

struct hc_encoder_cfg {
	char joint[16];	 /* joint name as in the robot model ("q2", "1") */
	int joint_index; /* index in struct hc_robot.joint[] */
	int line;	 /* config line of the section */
	enum hc_enc_kind kind;
	int node_id;		  /* CANopen node 1..127 (kind CANOPEN) */
	int tpdo;		  /* which TPDO carries 6004h: 1..4 (COB-ID 0x80+0x100*n+node) */
	struct hc_raw_map map;	  /* filled for both kinds */
	int prismatic;		  /* 1: counts_per_m, offset in m; 0: per revolution, rad */
	double counts_per_unit;	  /* counts per revolution or per metre */
	uint32_t multiturn;	  /* revolutions counted before the value wraps (rotary) */
	uint64_t range;		  /* counts before the value wraps; 0: it does not wrap */
	double offset;		  /* rad or m, added after direction and scale */
	int direction;		  /* 1 or -1 */
	int unwrap;		  /* 1: continuous value across wraps; 0: value from raw alone */
	int check_sdo;		  /* CANopen: check 1000h and 6001h/6002h or 6005h at start-up */
	double min, max;	  /* joint limits (rad or m, +-inf): place the first sample */
	int heartbeat_timeout_ms; /* CANopen: heartbeat; raw: frame age before "stale" */
	int configure;		  /* CANopen: write 1017h and the TPDO at start-up (docs/can.md) */
	int heartbeat_ms;	  /* CANopen: the producer heartbeat time written to 1017h */
	int map_tpdo;		  /* CANopen: also write the TPDO's mapping (6004h alone) */
	/* config lines of the keys the start-up checks name (the section's when not given) */
	int line_scale;	    /* counts_per_rev or counts_per_m */
	int line_multiturn; /* multiturn */
	int line_heartbeat; /* heartbeat_ms */
	int line_tpdo;	    /* tpdo */
	int line_node;	    /* node_id */
};

/* Fill c for a CANopen node with 6004h in TPDO tpdo (helper for tests and the simulated
 * cell); the other keys keep their defaults (direction 1, unwrap on, configure on with a
 * 25 ms heartbeat, 100 ms timeout). Any thread. */
void hc_encoder_canopen_defaults(struct hc_encoder_cfg *c, const char *joint, int node_id,
				 double counts_per_rev, uint32_t multiturn);

/* ---- pure decoding, real-time safe ---- */

/* Take the raw value out of a frame: 0, or -EINVAL when the id differs or the frame is too
 * short (dlc) for the mapping, or it is an RTR/error frame. */
int hc_raw_extract(const struct hc_raw_map *m, const struct can_frame *f, int64_t *out);

/* Put value v into a frame with mapping m (the encoder side; tests, node emulator). */
void hc_raw_insert(const struct hc_raw_map *m, struct can_frame *f, int64_t v);

/* Continuous decoding state of one encoder. Zero it to start. */
struct hc_enc_state {
	int have;	  /* a first sample was taken */
	int64_t last;	  /* last raw value */
	int64_t acc;	  /* continuous counts (unwrapped) */
	double shift;	  /* k*2pi placing a single-turn first sample inside the limits */
	uint64_t wraps;	  /* wraps crossed */
	int out_of_range; /* last raw value was outside [0, range) */
};

/* Feed one raw sample; returns the joint value (rad or m): direction * counts / scale (*2pi)
 * + offset, continuous across wraps when unwrap is on (steps larger than half the range are
 * taken as the shorter way round). Real-time safe. */
double hc_enc_update(const struct hc_encoder_cfg *c, struct hc_enc_state *s, int64_t raw);

#ifdef __cplusplus
}
#endif
#endif
