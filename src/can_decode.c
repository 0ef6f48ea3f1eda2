/* Pure frame decoding shared by every backend and by the master and the node emulator. */
#include <headcal/hc_can.h>
#include <headcal/hc_canopen.h>
#include <headcal/hc_encoder_cfg.h>

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <linux/can/error.h>

int hc_can_filter_match(const struct can_filter *f, canid_t id)
{
	int m = (id & f->can_mask) == ((f->can_id & ~CAN_INV_FILTER) & f->can_mask);

	return (f->can_id & CAN_INV_FILTER) ? !m : m;
}

int hc_can_filters_match(const struct can_filter *f, int count, can_err_mask_t err_mask, canid_t id)
{
	int i;

	if (id & CAN_ERR_FLAG)
		return (id & err_mask & CAN_ERR_MASK) != 0;
	if (count == 0)
		return 1;
	for (i = 0; i < count; i++)
		if (hc_can_filter_match(&f[i], id))
			return 1;
	return 0;
}

int hc_can_err_decode(const struct can_frame *f, struct hc_can_err *e)
{
	memset(e, 0, sizeof(*e));
	if (!(f->can_id & CAN_ERR_FLAG))
		return -EINVAL;
	e->class = f->can_id & CAN_ERR_MASK;
	e->bus_off = !!(e->class & CAN_ERR_BUSOFF);
	e->bus_error = !!(e->class & CAN_ERR_BUSERROR);
	e->restarted = !!(e->class & CAN_ERR_RESTARTED);
	e->lost_arb = !!(e->class & CAN_ERR_LOSTARB);
	e->no_ack = !!(e->class & CAN_ERR_ACK);
	e->tx_timeout = !!(e->class & CAN_ERR_TX_TIMEOUT);
	if (e->class & CAN_ERR_CRTL) {
		e->ctrl = f->data[1];
		e->warning = !!(e->ctrl & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING));
		e->passive = !!(e->ctrl & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE));
	}
	if (e->class & CAN_ERR_PROT) {
		e->prot_type = f->data[2];
		e->prot_loc = f->data[3];
	}
	if (e->class & CAN_ERR_TRX)
		e->trx = f->data[4];
	if (e->class & CAN_ERR_CNT) {
		e->tx_errors = f->data[6];
		e->rx_errors = f->data[7];
	}
	return 0;
}

static void add(char *buf, size_t len, size_t *at, const char *s)
{
	int n;

	if (*at >= len)
		return;
	n = snprintf(buf + *at, len - *at, "%s%s", *at ? ", " : "", s);
	if (n > 0)
		*at += (size_t)n;
}

char *hc_can_err_describe(const struct hc_can_err *e, char *buf, size_t len)
{
	static const struct {
		uint8_t bit;
		const char *what;
	} ctrl[] = {
	    {CAN_ERR_CRTL_RX_OVERFLOW, "controller: rx buffer overflow"},
	    {CAN_ERR_CRTL_TX_OVERFLOW, "controller: tx buffer overflow"},
	    {CAN_ERR_CRTL_RX_WARNING, "controller: rx error warning"},
	    {CAN_ERR_CRTL_TX_WARNING, "controller: tx error warning"},
	    {CAN_ERR_CRTL_RX_PASSIVE, "controller: rx error passive"},
	    {CAN_ERR_CRTL_TX_PASSIVE, "controller: tx error passive"},
	    {CAN_ERR_CRTL_ACTIVE, "controller: back to error active"},
	};
	static const struct {
		uint8_t bit;
		const char *what;
	} prot[] = {
	    {CAN_ERR_PROT_BIT, "protocol: single bit error"},
	    {CAN_ERR_PROT_FORM, "protocol: frame format error"},
	    {CAN_ERR_PROT_STUFF, "protocol: bit stuffing error"},
	    {CAN_ERR_PROT_BIT0, "protocol: unable to send dominant bit"},
	    {CAN_ERR_PROT_BIT1, "protocol: unable to send recessive bit"},
	    {CAN_ERR_PROT_OVERLOAD, "protocol: bus overload"},
	    {CAN_ERR_PROT_ACTIVE, "protocol: active error announcement"},
	    {CAN_ERR_PROT_TX, "protocol: error on transmission"},
	};
	size_t at = 0, i;
	char tmp[64];

	buf[0] = '\0';
	if (e->class & CAN_ERR_TX_TIMEOUT)
		add(buf, len, &at, "tx timeout");
	if (e->class & CAN_ERR_LOSTARB)
		add(buf, len, &at, "lost arbitration");
	if (e->class & CAN_ERR_CRTL) {
		for (i = 0; i < sizeof(ctrl) / sizeof(ctrl[0]); i++)
			if (e->ctrl & ctrl[i].bit)
				add(buf, len, &at, ctrl[i].what);
		if (!e->ctrl)
			add(buf, len, &at, "controller problem (unspecified)");
	}
	if (e->class & CAN_ERR_PROT) {
		for (i = 0; i < sizeof(prot) / sizeof(prot[0]); i++)
			if (e->prot_type & prot[i].bit)
				add(buf, len, &at, prot[i].what);
		if (e->prot_loc) {
			snprintf(tmp, sizeof(tmp), "protocol: location 0x%02x", e->prot_loc);
			add(buf, len, &at, tmp);
		}
	}
	if (e->class & CAN_ERR_TRX) {
		snprintf(tmp, sizeof(tmp), "transceiver status 0x%02x", e->trx);
		add(buf, len, &at, tmp);
	}
	if (e->class & CAN_ERR_ACK)
		add(buf, len, &at, "no ack on transmission");
	if (e->class & CAN_ERR_BUSOFF)
		add(buf, len, &at, "bus-off");
	if (e->class & CAN_ERR_BUSERROR)
		add(buf, len, &at, "bus error");
	if (e->class & CAN_ERR_RESTARTED)
		add(buf, len, &at, "controller restarted");
	if (e->class & CAN_ERR_CNT) {
		snprintf(tmp, sizeof(tmp), "error counters tx %u rx %u", e->tx_errors,
			 e->rx_errors);
		add(buf, len, &at, tmp);
	}
	if (!at)
		add(buf, len, &at, "error frame (no class bits)");
	return buf;
}

/* ---- encoder values ---- */

static int map_bytes(const struct hc_raw_map *m)
{
	return (m->width_bits + 7) / 8;
}

int hc_raw_extract(const struct hc_raw_map *m, const struct can_frame *f, int64_t *out)
{
	uint64_t v = 0;
	int n = map_bytes(m), i;

	if (f->can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG))
		return -EINVAL;
	if ((f->can_id & (CAN_EFF_FLAG | CAN_EFF_MASK)) !=
	    (m->can_id & (CAN_EFF_FLAG | CAN_EFF_MASK)))
		return -EINVAL;
	if (m->width_bits < 1 || m->width_bits > 64 || m->byte_offset < 0 ||
	    m->byte_offset + n > 8 || f->can_dlc < m->byte_offset + n)
		return -EINVAL;
	for (i = 0; i < n; i++) {
		int b = m->big_endian ? m->byte_offset + i : m->byte_offset + n - 1 - i;
		v = (v << 8) | f->data[b];
	}
	if (m->width_bits < 64) {
		uint64_t mask = (UINT64_C(1) << m->width_bits) - 1;
		v &= mask;
		if (m->is_signed && (v >> (m->width_bits - 1)) & 1)
			v |= ~mask;
	}
	*out = (int64_t)v;
	return 0;
}

void hc_raw_insert(const struct hc_raw_map *m, struct can_frame *f, int64_t value)
{
	uint64_t v = (uint64_t)value;
	int n = map_bytes(m), i;

	if (m->width_bits < 64)
		v &= (UINT64_C(1) << m->width_bits) - 1;

	f->can_id = m->can_id;
	if (f->can_dlc < m->byte_offset + n)
		f->can_dlc = (uint8_t)(m->byte_offset + n);
	for (i = 0; i < n; i++) {
		int b = m->big_endian ? m->byte_offset + n - 1 - i : m->byte_offset + i;
		f->data[b] = (uint8_t)(v & 0xff);
		v >>= 8;
	}
}

double hc_enc_update(const struct hc_encoder_cfg *c, struct hc_enc_state *s, int64_t raw)
{
	double unit = c->prismatic ? 1.0 : 2 * M_PI;
	double v;

	/* unsigned encoders count in [0, range); signed ones in [-range/2, range/2) */
	s->out_of_range = c->range && (raw >= (int64_t)c->range || raw < -(int64_t)(c->range / 2));
	if (!s->have || !c->unwrap) {
		s->acc = raw;
		s->shift = 0;
		s->have = 1;
		s->last = raw;
		v = c->direction * (double)s->acc / c->counts_per_unit * unit + c->offset;
		/* the count repeats every period (one turn single-turn, range/counts_per_rev
		 * turns multi-turn): take the representative inside the limits ((-P/2, P/2]
		 * without limits), so a joint just below the encoder's zero is not read as
		 * nearly the whole range ahead */
		if (!c->prismatic && c->unwrap) {
			double period = c->multiturn <= 1 ? 2 * M_PI
					: c->range ? (double)c->range / c->counts_per_unit * unit
						   : 0;
			double w = hc_wrap_period(v, period, c->min, c->max);
			double k;
			int64_t step, acc;

			/* outside the limits whatever the turn: the one nearest their middle */
			if (period > 0 && isfinite(c->min) && isfinite(c->max) &&
			    (w < c->min - 1e-12 || w > c->max + 1e-12))
				w = (c->min + c->max) / 2 +
				    remainder(v - (c->min + c->max) / 2, period);
			k = period > 0 ? round((w - v) / period) : 0;

			/* whole ranges into the count itself, not a float of thousands of radians
			 * added to every later value; where that would overflow (a 64-bit raw
			 * count: found by fuzz_can_decode) the float it is */
			if (k != 0 && c->multiturn > 1 && fabs(k) < 0x1p62 &&
			    c->range <= INT64_MAX &&
			    !__builtin_mul_overflow((int64_t)k * (c->direction < 0 ? -1 : 1),
						    (int64_t)c->range, &step) &&
			    !__builtin_add_overflow(s->acc, step, &acc)) {
				s->acc = acc;
				v = c->direction * (double)s->acc / c->counts_per_unit * unit +
				    c->offset;
			} else {
				s->shift = w - v;
				v = w;
			}
		}
		return v;
	}
	{
		/* modulo 2^64: a 64-bit raw value (width_bits = 64) may step anywhere, and
		 * raw - last in int64_t would overflow (UB; found by fuzz_can_decode) */
		int64_t step = (int64_t)((uint64_t)raw - (uint64_t)s->last);
		int64_t d = step;
		if (c->range && c->range <= INT64_MAX) {
			int64_t r = (int64_t)c->range;
			d %= r;
			if (d < 0)
				d += r;
			if (d > r / 2)
				d -= r;
			if (d != step)
				s->wraps++;
		}
		s->acc = (int64_t)((uint64_t)s->acc + (uint64_t)d);
		s->last = raw;
	}
	return c->direction * (double)s->acc / c->counts_per_unit * unit + c->offset + s->shift;
}

void hc_encoder_canopen_defaults(struct hc_encoder_cfg *c, const char *joint, int node_id,
				 double counts_per_rev, uint32_t multiturn)
{
	memset(c, 0, sizeof(*c));
	snprintf(c->joint, sizeof(c->joint), "%s", joint);
	c->kind = HC_ENC_CANOPEN;
	c->node_id = node_id;
	c->tpdo = 1;
	c->map = (struct hc_raw_map){.can_id = HC_CO_TPDO(1, node_id), .width_bits = 32};
	c->counts_per_unit = counts_per_rev;
	c->multiturn = multiturn;
	c->range = (uint64_t)(counts_per_rev * multiturn);
	c->direction = 1;
	c->unwrap = 1;
	c->check_sdo = 1;
	c->min = -INFINITY;
	c->max = INFINITY;
	c->heartbeat_timeout_ms = 100;
}

/* ---- CANopen frames ---- */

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
	if ((cmd & 0xe0) != 0x40)
		return -ENOTSUP; /* download answers, segments, blocks */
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
