/* CiA 301 frames: NMT, SYNC, heartbeat and expedited SDO builders and parsers, and the
 * names of abort codes, CiA 406 device types and NMT states (pure, real-time safe), shared by the
 * master and the simulated encoder nodes. */
#include "hc_canopen_frame.h"

#include <errno.h>
#include <string.h>

static void put_le16(uint8_t *p, uint16_t v)
{
	p[0] = (uint8_t)v;
	p[1] = (uint8_t)(v >> 8);
}

static void put_le32(uint8_t *p, uint32_t v)
{
	p[0] = (uint8_t)v;
	p[1] = (uint8_t)(v >> 8);
	p[2] = (uint8_t)(v >> 16);
	p[3] = (uint8_t)(v >> 24);
}

static uint32_t get_le32(const uint8_t *p)
{
	return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

void hc_co_nmt_frame(struct can_frame *f, enum hc_nmt_cmd cmd, int node)
{
	memset(f, 0, sizeof(*f));
	f->can_id = HC_CO_NMT;
	f->can_dlc = 2;
	f->data[0] = (uint8_t)cmd;
	f->data[1] = (uint8_t)node;
}

void hc_co_sync_frame(struct can_frame *f)
{
	memset(f, 0, sizeof(*f));
	f->can_id = HC_CO_SYNC;
	f->can_dlc = 0;
}

void hc_co_heartbeat_frame(struct can_frame *f, int node, enum hc_nmt_state state)
{
	memset(f, 0, sizeof(*f));
	f->can_id = HC_CO_HB(node);
	f->can_dlc = 1;
	f->data[0] = (uint8_t)state;
}

void hc_co_sdo_upload_request(struct can_frame *f, int node, uint16_t index, uint8_t sub)
{
	memset(f, 0, sizeof(*f));
	f->can_id = HC_CO_SDO_RX(node);
	f->can_dlc = 8;
	f->data[0] = 0x40; /* ccs 2: initiate upload */
	put_le16(&f->data[1], index);
	f->data[3] = sub;
}

void hc_co_sdo_upload_answer(struct can_frame *f, int node, uint16_t index, uint8_t sub,
			     uint32_t value, int size)
{
	memset(f, 0, sizeof(*f));
	f->can_id = HC_CO_SDO_TX(node);
	f->can_dlc = 8;
	/* scs 2, n = 4 - size unused bytes, e = 1, s = 1 */
	f->data[0] = (uint8_t)(0x43 | ((4 - size) & 3) << 2);
	put_le16(&f->data[1], index);
	f->data[3] = sub;
	put_le32(&f->data[4], value);
	if (size < 4)
		memset(&f->data[4 + size], 0, (size_t)(4 - size));
}

void hc_co_sdo_download_request(struct can_frame *f, int node, uint16_t index, uint8_t sub,
				uint32_t value, int size)
{
	memset(f, 0, sizeof(*f));
	f->can_id = HC_CO_SDO_RX(node);
	f->can_dlc = 8;
	/* ccs 1: initiate download, n = 4 - size unused bytes, e = 1, s = 1 */
	f->data[0] = (uint8_t)(0x23 | ((4 - size) & 3) << 2);
	put_le16(&f->data[1], index);
	f->data[3] = sub;
	put_le32(&f->data[4], value);
	if (size < 4)
		memset(&f->data[4 + size], 0, (size_t)(4 - size));
}

void hc_co_sdo_download_answer(struct can_frame *f, int node, uint16_t index, uint8_t sub)
{
	memset(f, 0, sizeof(*f));
	f->can_id = HC_CO_SDO_TX(node);
	f->can_dlc = 8;
	f->data[0] = 0x60; /* scs 3: initiate download response */
	put_le16(&f->data[1], index);
	f->data[3] = sub;
}

void hc_co_sdo_abort_frame(struct can_frame *f, int node, int from_server, uint16_t index,
			   uint8_t sub, uint32_t code)
{
	memset(f, 0, sizeof(*f));
	f->can_id = from_server ? HC_CO_SDO_TX(node) : HC_CO_SDO_RX(node);
	f->can_dlc = 8;
	f->data[0] = 0x80;
	put_le16(&f->data[1], index);
	f->data[3] = sub;
	put_le32(&f->data[4], code);
}

int hc_co_sdo_parse(const struct can_frame *f, struct hc_sdo_answer *a)
{
	uint8_t cmd;

	memset(a, 0, sizeof(*a));
	if (f->can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG))
		return -EINVAL;
	if (f->can_id < HC_CO_SDO_TX(1) || f->can_id > HC_CO_SDO_TX(127) || f->can_dlc != 8)
		return -EINVAL;
	cmd = f->data[0];
	a->node = (int)(f->can_id - 0x580);
	a->index = (uint16_t)(f->data[1] | f->data[2] << 8);
	a->sub = f->data[3];
	if (cmd == 0x80) {
		a->aborted = 1;
		a->abort_code = get_le32(&f->data[4]);
		return 0;
	}
	if (cmd == 0x60) {
		a->downloaded = 1;
		return 0;
	}
	if ((cmd & 0xe0) != 0x40)
		return -ENOTSUP; /* segments, blocks */
	if (!(cmd & 0x02))
		return -ENOTSUP; /* segmented upload: size in data, not the value */
	a->size = (cmd & 0x01) ? 4 - ((cmd >> 2) & 3) : 4;
	a->value = get_le32(&f->data[4]);
	if (a->size < 4)
		a->value &= (UINT32_C(1) << (8 * a->size)) - 1;
	return 0;
}

int hc_co_heartbeat_parse(const struct can_frame *f, int *node, int *state)
{
	if (f->can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG))
		return -EINVAL;
	if (f->can_id < HC_CO_HB(1) || f->can_id > HC_CO_HB(127) || f->can_dlc != 1)
		return -EINVAL;
	*node = (int)(f->can_id - 0x700);
	*state = f->data[0] & 0x7f; /* bit 7 is the node-guarding toggle */
	return 0;
}

const char *hc_co_sdo_abort_name(uint32_t code)
{
	static const struct {
		uint32_t code;
		const char *what;
	} t[] = {
	    {0x05030000, "toggle bit not alternated"},
	    {0x05040000, "SDO protocol timed out"},
	    {0x05040001, "client/server command specifier not valid or unknown"},
	    {0x05040002, "invalid block size"},
	    {0x05040003, "invalid sequence number"},
	    {0x05040004, "CRC error"},
	    {0x05040005, "out of memory"},
	    {0x06010000, "unsupported access to an object"},
	    {0x06010001, "attempt to read a write only object"},
	    {0x06010002, "attempt to write a read only object"},
	    {0x06020000, "object does not exist in the object dictionary"},
	    {0x06040041, "object cannot be mapped to the PDO"},
	    {0x06040042, "the number and length of the objects to be mapped would exceed PDO "
			 "length"},
	    {0x06040043, "general parameter incompatibility reason"},
	    {0x06040047, "general internal incompatibility in the device"},
	    {0x06060000, "access failed due to a hardware error"},
	    {0x06070010, "data type does not match, length of service parameter does not "
			 "match"},
	    {0x06070012, "data type does not match, length of service parameter too high"},
	    {0x06070013, "data type does not match, length of service parameter too low"},
	    {0x06090011, "sub-index does not exist"},
	    {0x06090030, "invalid value for parameter (download only)"},
	    {0x06090031, "value of parameter written too high (download only)"},
	    {0x06090032, "value of parameter written too low (download only)"},
	    {0x06090036, "maximum value is less than minimum value"},
	    {0x060a0023, "resource not available: SDO connection"},
	    {0x08000000, "general error"},
	    {0x08000020, "data cannot be transferred or stored to the application"},
	    {0x08000021, "data cannot be transferred or stored to the application because of "
			 "local control"},
	    {0x08000022, "data cannot be transferred or stored to the application because of "
			 "the present device state"},
	    {0x08000023, "object dictionary dynamic generation fails or no object dictionary "
			 "is present"},
	    {0x08000024, "no data available"},
	};
	size_t i;

	for (i = 0; i < sizeof(t) / sizeof(t[0]); i++)
		if (t[i].code == code)
			return t[i].what;
	return "unknown abort code";
}

const char *hc_co_device_type_name(uint32_t t)
{
	if ((t & 0xffff) != HC_CO_PROFILE_406)
		return "not a CiA 406 device";
	switch (t >> 16) {
	case HC_CIA406_SINGLE_TURN:
		return "CiA 406 single-turn absolute rotary encoder";
	case HC_CIA406_MULTI_TURN:
		return "CiA 406 multi-turn absolute rotary encoder";
	case HC_CIA406_SINGLE_ETC:
		return "CiA 406 single-turn absolute rotary encoder with electronic turn count";
	case 0x0004:
	case 0x0005:
		return "CiA 406 incremental rotary encoder";
	case 0x0006:
	case 0x0007:
		return "CiA 406 incremental linear encoder";
	case HC_CIA406_LINEAR:
		return "CiA 406 absolute linear encoder";
	case HC_CIA406_LINEAR_CYC:
		return "CiA 406 absolute linear encoder with cyclic coding";
	default:
		return "CiA 406 device of an unknown encoder type";
	}
}

const char *hc_co_nmt_state_name(int state)
{
	switch (state) {
	case HC_NMT_BOOTUP:
		return "boot-up";
	case HC_NMT_STOPPED:
		return "stopped";
	case HC_NMT_OPERATIONAL:
		return "operational";
	case HC_NMT_PREOPERATIONAL:
		return "pre-operational";
	default:
		return "unknown";
	}
}
