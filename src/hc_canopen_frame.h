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

#ifdef __cplusplus
}
#endif
#endif
