/* CiA 301 frames: the predefined connection set, NMT and SDO codes, and the pure frame
 * builders and parsers (src/canopen_frame.c) that the master (hc_canopen.h) and the simulated
 * encoder nodes share. Every function is real-time safe. */
#ifndef HC_CANOPEN_FRAME_H
#define HC_CANOPEN_FRAME_H

#include <stdint.h>

#include <linux/can.h>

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

/* CiA 301 objects the master reads or writes at start-up. */
#define HC_CO_OBJ_DEVICE_TYPE	 0x1000 /* UNSIGNED32: profile (bits 0-15), type (16-31) */
#define HC_CO_OBJ_ERROR_REGISTER 0x1001 /* UNSIGNED8 */
#define HC_CO_OBJ_DEVICE_NAME	 0x1008 /* VISIBLE_STRING */
#define HC_CO_OBJ_SW_VERSION	 0x100A /* VISIBLE_STRING */
#define HC_CO_OBJ_HEARTBEAT	 0x1017 /* producer heartbeat time, UNSIGNED16, ms */
#define HC_CO_OBJ_IDENTITY	 0x1018 /* :01 vendor, :02 product, :03 revision, :04 serial */
#define HC_CO_OBJ_TPDO_COMM(k)	 (0x1800 + (k)-1) /* :01 COB-ID, :02 type, :03, :05 */
#define HC_CO_OBJ_TPDO_MAP(k)	 (0x1A00 + (k)-1) /* :00 count, :01.. entries */

/* PDO COB-ID bits (1800h:01) and the mapping entry of the position value. */
#define HC_CO_COBID_INVALID 0x80000000u /* the PDO does not exist (disabled) */
#define HC_CO_COBID_NO_RTR  0x40000000u /* no RTR allowed on this PDO */
#define HC_CO_COBID_29BIT   0x20000000u /* extended frame */
#define HC_CO_MAP_POSITION  0x60040020u /* 6004h:00, 32 bits */
#define HC_CO_TT_SYNC	    1		/* transmission type: on every SYNC */
#define HC_CO_TT_EVENT	    254		/* event-driven, manufacturer-specific (event timer) */
#define HC_CO_TT_EVENT_DEV  255		/* event-driven, device profile (event timer) */

/* CiA 406 objects checked at start-up, and its device types (1000h bits 16-31). */
#define HC_CO_OBJ_RESOLUTION  0x6001 /* measuring units per revolution, UNSIGNED32 */
#define HC_CO_OBJ_RANGE	      0x6002 /* total measuring range in measuring units, UNSIGNED32 */
#define HC_CO_OBJ_POSITION    0x6004 /* position value, UNSIGNED32 (INTEGER32 on some) */
#define HC_CO_OBJ_LINEAR_STEP 0x6005 /* :01 position step setting, UNSIGNED32, nm */
#define HC_CO_PROFILE_406     0x0196
#define HC_CIA406_SINGLE_TURN 0x0001 /* absolute rotary encoder, single-turn */
#define HC_CIA406_MULTI_TURN  0x0002 /* absolute rotary encoder, multi-turn */
#define HC_CIA406_SINGLE_ETC  0x0003 /* single-turn with electronic turn count */
#define HC_CIA406_LINEAR      0x0008 /* absolute linear encoder */
#define HC_CIA406_LINEAR_CYC  0x0009 /* absolute linear encoder with cyclic coding */

/* Some SDO abort codes (CiA 301 table 22). */
#define HC_SDO_ABORT_TOGGLE	   0x05030000u
#define HC_SDO_ABORT_TIMEOUT	   0x05040000u
#define HC_SDO_ABORT_BAD_CS	   0x05040001u
#define HC_SDO_ABORT_UNSUPPORTED   0x06010000u
#define HC_SDO_ABORT_READ_ONLY	   0x06010002u
#define HC_SDO_ABORT_NO_OBJECT	   0x06020000u
#define HC_SDO_ABORT_NOT_MAPPABLE  0x06040041u
#define HC_SDO_ABORT_PDO_LENGTH	   0x06040042u
#define HC_SDO_ABORT_LENGTH	   0x06070010u
#define HC_SDO_ABORT_LENGTH_HIGH   0x06070012u
#define HC_SDO_ABORT_LENGTH_LOW	   0x06070013u
#define HC_SDO_ABORT_NO_SUBINDEX   0x06090011u
#define HC_SDO_ABORT_INVALID_VALUE 0x06090030u
#define HC_SDO_ABORT_GENERAL	   0x08000000u
#define HC_SDO_ABORT_DEVICE_STATE  0x08000022u

/* ---- pure frame builders and parsers, real-time safe ---- */

void hc_co_nmt_frame(struct can_frame *f, enum hc_nmt_cmd cmd, int node); /* node 0: all */
void hc_co_sync_frame(struct can_frame *f);
void hc_co_heartbeat_frame(struct can_frame *f, int node, enum hc_nmt_state state);
void hc_co_sdo_upload_request(struct can_frame *f, int node, uint16_t index, uint8_t sub);
/* Expedited upload answer of size 1..4 bytes (server side). */
void hc_co_sdo_upload_answer(struct can_frame *f, int node, uint16_t index, uint8_t sub,
			     uint32_t value, int size);
/* Expedited download request of size 1..4 bytes (client side), and its answer (server). */
void hc_co_sdo_download_request(struct can_frame *f, int node, uint16_t index, uint8_t sub,
				uint32_t value, int size);
void hc_co_sdo_download_answer(struct can_frame *f, int node, uint16_t index, uint8_t sub);
/* Abort transfer; from_server selects 0x580+node (server) or 0x600+node (client). */
void hc_co_sdo_abort_frame(struct can_frame *f, int node, int from_server, uint16_t index,
			   uint8_t sub, uint32_t code);

struct hc_sdo_answer {
	int node;
	uint16_t index;
	uint8_t sub;
	int aborted; /* 1: abort_code holds the reason */
	uint32_t abort_code;
	int downloaded; /* 1: the answer to an initiate download (no value) */
	uint32_t value; /* expedited upload data */
	int size;	/* bytes of value (4 when the server did not say) */
};

/* Parse an SDO server answer (0x581..0x5ff): 0, -EINVAL when f is not one, -ENOTSUP for a
 * valid answer that is not an expedited upload, a download answer or an abort (segments,
 * block transfers). */
int hc_co_sdo_parse(const struct can_frame *f, struct hc_sdo_answer *out);
/* Parse a heartbeat (0x701..0x77f, 1 byte): 0 or -EINVAL. */
int hc_co_heartbeat_parse(const struct can_frame *f, int *node, int *state);
/* What an SDO abort code means (CiA 301), e.g. "object does not exist in the object
 * dictionary"; "unknown abort code" when not listed. Any thread. */
const char *hc_co_sdo_abort_name(uint32_t code);
/* What a CiA 406 device type (1000h) says, e.g. "CiA 406 multi-turn absolute rotary
 * encoder", or "not a CiA 406 device". Any thread. */
const char *hc_co_device_type_name(uint32_t device_type);
/* "operational", "pre-operational", "stopped", "boot-up", "unknown". Any thread. */
const char *hc_co_nmt_state_name(int state);

#ifdef __cplusplus
}
#endif
#endif
