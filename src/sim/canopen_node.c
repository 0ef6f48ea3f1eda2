/* The emulated CiA 406 encoder: frames in, frames out, as a real one answers; its object
 * dictionary is one table, read by the SDO server and by the EDS writer alike. */
#include "hc_canopen.h"
#include "hc_clock.h"
#include "hc_canopen_node.h"

#include <errno.h>
#include <poll.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define MS	     1000000LL
#define NODE_MAX_OUT 8
#define NODE_MAX_IN  64

#define VENDOR_ID   0x00000000u /* no CiA vendor id: a simulated device */
#define REVISION    0x00010000u /* 1.0 */
#define SERIAL_BASE 0x48430000u /* "HC" and the node id */
#define DEVICE_NAME "headcal simulated CiA 406 encoder"
#define SW_VERSION  "headcal " HEADCAL_VERSION

/* ---- the object dictionary ---- */

enum od_kind { OD_VAR, OD_RECORD, OD_SUB }; /* a record's subs follow its header */
enum od_type { T_U8 = 0x0005, T_U16 = 0x0006, T_U32 = 0x0007, T_STR = 0x0009 };
enum od_access { A_RO, A_RW, A_CONST };

#define F_PDO	 0x01 /* a PDO parameter: written in pre-operational only */
#define F_MAP	 0x02 /* may be mapped into the TPDO */
#define F_ROTARY 0x04 /* rotary encoders only */
#define F_LINEAR 0x08 /* linear encoders only */
#define F_NODEID 0x10 /* EDS: the default is relative to the node id */

struct od_entry {
	uint16_t index; /* TPDO 1's for the TPDO objects; the node adds tpdo - 1 */
	uint8_t sub;
	uint8_t kind;
	uint16_t type;
	uint8_t access;
	uint8_t flags;
	const char *name;
};

static const struct od_entry od[] = {
    {0x1000, 0, OD_VAR, T_U32, A_RO, 0, "Device type"},
    {0x1001, 0, OD_VAR, T_U8, A_RO, F_MAP, "Error register"},
    {0x1008, 0, OD_VAR, T_STR, A_CONST, 0, "Manufacturer device name"},
    {0x100A, 0, OD_VAR, T_STR, A_CONST, 0, "Manufacturer software version"},
    {0x1017, 0, OD_VAR, T_U16, A_RW, 0, "Producer heartbeat time"},
    {0x1018, 0, OD_RECORD, 0, 0, 0, "Identity object"},
    {0x1018, 0, OD_SUB, T_U8, A_RO, 0, "Highest sub-index supported"},
    {0x1018, 1, OD_SUB, T_U32, A_RO, 0, "Vendor-ID"},
    {0x1018, 2, OD_SUB, T_U32, A_RO, 0, "Product code"},
    {0x1018, 3, OD_SUB, T_U32, A_RO, 0, "Revision number"},
    {0x1018, 4, OD_SUB, T_U32, A_RO, F_NODEID, "Serial number"},
    {0x1800, 0, OD_RECORD, 0, 0, 0, "TPDO communication parameter"},
    {0x1800, 0, OD_SUB, T_U8, A_RO, 0, "Highest sub-index supported"},
    {0x1800, 1, OD_SUB, T_U32, A_RW, F_PDO | F_NODEID, "COB-ID used by TPDO"},
    {0x1800, 2, OD_SUB, T_U8, A_RW, F_PDO, "Transmission type"},
    {0x1800, 3, OD_SUB, T_U16, A_RW, F_PDO, "Inhibit time"},
    {0x1800, 5, OD_SUB, T_U16, A_RW, F_PDO, "Event timer"},
    {0x1A00, 0, OD_RECORD, 0, 0, 0, "TPDO mapping parameter"},
    {0x1A00, 0, OD_SUB, T_U8, A_RW, F_PDO, "Number of mapped application objects in PDO"},
    {0x1A00, 1, OD_SUB, T_U32, A_RW, F_PDO, "Application object 1"},
    {0x1A00, 2, OD_SUB, T_U32, A_RW, F_PDO, "Application object 2"},
    {0x1A00, 3, OD_SUB, T_U32, A_RW, F_PDO, "Application object 3"},
    {0x1A00, 4, OD_SUB, T_U32, A_RW, F_PDO, "Application object 4"},
    {0x1A00, 5, OD_SUB, T_U32, A_RW, F_PDO, "Application object 5"},
    {0x1A00, 6, OD_SUB, T_U32, A_RW, F_PDO, "Application object 6"},
    {0x1A00, 7, OD_SUB, T_U32, A_RW, F_PDO, "Application object 7"},
    {0x1A00, 8, OD_SUB, T_U32, A_RW, F_PDO, "Application object 8"},
    {0x6001, 0, OD_VAR, T_U32, A_RO, F_ROTARY, "Measuring units per revolution"},
    {0x6002, 0, OD_VAR, T_U32, A_RO, F_ROTARY, "Total measuring range in measuring units"},
    {0x6004, 0, OD_VAR, T_U32, A_RO, F_MAP, "Position value"},
    {0x6005, 0, OD_RECORD, 0, 0, F_LINEAR, "Linear encoder measuring step settings"},
    {0x6005, 0, OD_SUB, T_U8, A_RO, F_LINEAR, "Highest sub-index supported"},
    {0x6005, 1, OD_SUB, T_U32, A_RO, F_LINEAR, "Position step setting"},
};

#define OD_N (sizeof(od) / sizeof(od[0]))

/* The objects a mapping entry may name: 6004h:00 (32 bits) and 1001h:00 (8 bits). */
static int map_bits(uint32_t entry)
{
	if (entry == HC_CO_MAP_POSITION)
		return 32;
	if (entry == 0x10010008u)
		return 8;
	return -1;
}

struct seg {
	int active, upload, toggle;
	uint16_t index; /* as the client named it */
	uint8_t sub;
	const struct od_entry *e;
	uint8_t buf[64];
	int len, pos;
};

struct hc_co_node {
	struct hc_co_node_cfg cfg;
	int state;
	uint32_t position;
	unsigned faults;
	uint32_t syncs;
	int booted;
	hc_co_node_sample_fn sample;
	void *sample_ctx;
	/* the writable objects */
	uint16_t hb_ms;
	uint32_t cob_id;
	uint8_t ttype;
	uint16_t inhibit, event_ms;
	uint8_t n_map;
	uint32_t map[HC_CO_NODE_MAP_MAX];
	/* timers: a restart flag asks the next tick to schedule from its own clock */
	int64_t next_hb, next_tpdo;
	int hb_restart, tpdo_restart;
	int sync_div;
	uint32_t last_sent;
	int sent_once;
	struct seg seg;
};

static uint32_t device_type(const struct hc_co_node_cfg *c)
{
	uint32_t t = c->linear			 ? HC_CIA406_LINEAR
		     : c->range == c->resolution ? HC_CIA406_SINGLE_TURN
						 : HC_CIA406_MULTI_TURN;

	return t << 16 | HC_CO_PROFILE_406;
}

static uint32_t default_cob_id(const struct hc_co_node_cfg *c)
{
	return (uint32_t)HC_CO_TPDO(c->tpdo, c->node_id);
}

static void power_on(struct hc_co_node *n)
{
	const struct hc_co_node_cfg *c = &n->cfg;
	int i;

	n->hb_ms = (uint16_t)c->heartbeat_ms;
	n->cob_id = default_cob_id(c);
	n->ttype = (uint8_t)(c->tpdo_type ? c->tpdo_type : HC_CO_TT_SYNC);
	n->inhibit = 0;
	n->event_ms = (uint16_t)c->event_timer_ms;
	memset(n->map, 0, sizeof(n->map));
	if (c->n_map) {
		n->n_map = (uint8_t)c->n_map;
		for (i = 0; i < c->n_map; i++)
			n->map[i] = c->map[i];
	} else {
		n->n_map = 1;
		n->map[0] = HC_CO_MAP_POSITION;
	}
	n->hb_restart = n->tpdo_restart = 1;
	n->sync_div = 0;
	n->sent_once = 0;
	memset(&n->seg, 0, sizeof(n->seg));
}

void hc_co_node_factory_cfg(struct hc_co_node_cfg *c, int node_id, int linear)
{
	memset(c, 0, sizeof(*c));
	c->node_id = node_id;
	c->tpdo = 1;
	c->linear = linear;
	if (linear) {
		c->step_nm = 1000;
	} else {
		c->resolution = 8192;
		c->range = 8192u * 4096u;
	}
	c->heartbeat_ms = 0;
	c->tpdo_type = HC_CO_TT_EVENT;
	c->event_timer_ms = 100;
}

struct hc_co_node *hc_co_node_create(const struct hc_co_node_cfg *cfg)
{
	struct hc_co_node *n;
	int i, bits = 0;

	if (cfg->node_id < 1 || cfg->node_id > 127 || cfg->tpdo < 1 || cfg->tpdo > 4 ||
	    cfg->heartbeat_ms < 0 || cfg->heartbeat_ms > 65535 || cfg->event_timer_ms < 0 ||
	    cfg->event_timer_ms > 65535 || cfg->tpdo_type < 0 ||
	    (cfg->tpdo_type > 240 && cfg->tpdo_type < 254) || cfg->tpdo_type > 255 ||
	    cfg->n_map < 0 || cfg->n_map > HC_CO_NODE_MAP_MAX) {
		errno = EINVAL;
		return NULL;
	}
	for (i = 0; i < cfg->n_map; i++) {
		int b = map_bits(cfg->map[i]);
		if (b < 0 || (bits += b) > 64) {
			errno = EINVAL;
			return NULL;
		}
	}
	n = calloc(1, sizeof(*n));
	if (!n)
		return NULL;
	n->cfg = *cfg;
	n->state = HC_NMT_BOOTUP;
	n->next_hb = n->next_tpdo = INT64_MAX;
	power_on(n);
	return n;
}

void hc_co_node_destroy(struct hc_co_node *n)
{
	free(n);
}

void hc_co_node_set_position(struct hc_co_node *n, uint32_t counts)
{
	n->position =
	    !n->cfg.linear && n->cfg.range ? (uint32_t)((uint64_t)counts % n->cfg.range) : counts;
}

uint32_t hc_co_node_position(const struct hc_co_node *n)
{
	return n->position;
}

void hc_co_node_set_sampler(struct hc_co_node *n, hc_co_node_sample_fn fn, void *ctx)
{
	n->sample = fn;
	n->sample_ctx = ctx;
}

void hc_co_node_set_faults(struct hc_co_node *n, unsigned faults)
{
	n->faults = faults;
}

int hc_co_node_state(const struct hc_co_node *n)
{
	return n->state;
}

uint32_t hc_co_node_syncs(const struct hc_co_node *n)
{
	return n->syncs;
}

int hc_co_node_id(const struct hc_co_node *n)
{
	return n->cfg.node_id;
}

int hc_co_node_heartbeat_ms(const struct hc_co_node *n)
{
	return n->hb_ms;
}

uint32_t hc_co_node_tpdo_cob_id(const struct hc_co_node *n)
{
	return n->cob_id;
}

int hc_co_node_tpdo_type(const struct hc_co_node *n)
{
	return n->ttype;
}

static int present(const struct hc_co_node_cfg *c, const struct od_entry *e)
{
	if (e->flags & F_ROTARY)
		return !c->linear;
	if (e->flags & F_LINEAR)
		return c->linear;
	return 1;
}

/* The table's index of an object as the node numbers it (its TPDO's objects move with it). */
static uint16_t od_index(const struct hc_co_node_cfg *c, uint16_t index)
{
	if (index == HC_CO_OBJ_TPDO_COMM(c->tpdo))
		return 0x1800;
	if (index == HC_CO_OBJ_TPDO_MAP(c->tpdo))
		return 0x1A00;
	if ((index >= 0x1800 && index <= 0x1803) || (index >= 0x1A00 && index <= 0x1A03))
		return 0; /* another TPDO's: this node has one */
	return index;
}

/* The entry for index:sub, or NULL with *abort set. */
static const struct od_entry *lookup(const struct hc_co_node_cfg *c, uint16_t index, uint8_t sub,
				     uint32_t *abort)
{
	uint16_t ix = od_index(c, index);
	int seen = 0;
	size_t i;

	for (i = 0; ix && i < OD_N; i++) {
		const struct od_entry *e = &od[i];
		if (e->index != ix || !present(c, e) || e->kind == OD_RECORD)
			continue;
		seen = 1;
		if (e->sub == sub)
			return e;
	}
	*abort = seen ? HC_SDO_ABORT_NO_SUBINDEX : HC_SDO_ABORT_NO_OBJECT;
	return NULL;
}

static int type_size(uint16_t t)
{
	return t == T_U8 ? 1 : t == T_U16 ? 2 : t == T_U32 ? 4 : 0;
}

static const char *od_string(const struct od_entry *e)
{
	return e->index == HC_CO_OBJ_DEVICE_NAME ? DEVICE_NAME : SW_VERSION;
}

/* A numeric object's present value. */
static uint32_t od_value(const struct hc_co_node *n, const struct od_entry *e)
{
	const struct hc_co_node_cfg *c = &n->cfg;

	switch (e->index << 8 | e->sub) {
	case 0x100000:
		return device_type(c);
	case 0x100100:
		return 0;
	case 0x101700:
		return n->hb_ms;
	case 0x101800:
		return 4;
	case 0x101801:
		return VENDOR_ID;
	case 0x101802:
		return 0x04060000u | (device_type(c) >> 16);
	case 0x101803:
		return REVISION;
	case 0x101804:
		return c->serial ? c->serial : SERIAL_BASE + (uint32_t)c->node_id;
	case 0x180000:
		return 5;
	case 0x180001:
		return n->cob_id;
	case 0x180002:
		return n->ttype;
	case 0x180003:
		return n->inhibit;
	case 0x180005:
		return n->event_ms;
	case 0x1A0000:
		return n->n_map;
	case 0x600100:
		return c->resolution;
	case 0x600200:
		return c->range;
	case 0x600400:
		return n->position;
	case 0x600500:
		return 1;
	case 0x600501:
		return c->step_nm;
	}
	if (e->index == 0x1A00)
		return n->map[e->sub - 1];
	return 0;
}

/* The COB-IDs CiA 301 restricts: no PDO may use them. */
static int restricted_cob_id(uint32_t id)
{
	return id == 0 || (id >= 0x001 && id <= 0x07f) || (id >= 0x101 && id <= 0x180) ||
	       (id >= 0x581 && id <= 0x5ff) || (id >= 0x601 && id <= 0x67f) ||
	       (id >= 0x6e0 && id <= 0x6ff) || (id >= 0x701 && id <= 0x77f) || id >= 0x780;
}

/* Write a value of len bytes: 0 or the abort code. */
static uint32_t od_write(struct hc_co_node *n, const struct od_entry *e, const uint8_t *d, int len)
{
	int size = type_size(e->type), valid = !(n->cob_id & HC_CO_COBID_INVALID), i, bits;
	uint32_t v = 0;

	if (e->access != A_RW)
		return HC_SDO_ABORT_READ_ONLY;
	if (len > size)
		return HC_SDO_ABORT_LENGTH_HIGH;
	if (len < size)
		return HC_SDO_ABORT_LENGTH_LOW;
	for (i = 0; i < len; i++)
		v |= (uint32_t)d[i] << (8 * i);
	if ((e->flags & F_PDO) && n->state == HC_NMT_OPERATIONAL)
		return HC_SDO_ABORT_DEVICE_STATE;
	switch (e->index << 8 | e->sub) {
	case 0x101700:
		n->hb_ms = (uint16_t)v;
		n->hb_restart = 1;
		return 0;
	case 0x180001:
		if ((v & HC_CO_COBID_29BIT) || (v & 0x1ffff800u))
			return HC_SDO_ABORT_INVALID_VALUE;
		if (!(v & HC_CO_COBID_INVALID) && restricted_cob_id(v & 0x7ff))
			return HC_SDO_ABORT_INVALID_VALUE;
		/* bits 0-29 change only while the PDO does not exist (CiA 301; docs/can.md) */
		if (valid && !(v & HC_CO_COBID_INVALID) && (v & 0x7ff) != (n->cob_id & 0x7ff))
			return HC_SDO_ABORT_INVALID_VALUE;
		n->cob_id = v;
		n->tpdo_restart = 1;
		return 0;
	case 0x180002:
		if (v > 240 && v < HC_CO_TT_EVENT)
			return HC_SDO_ABORT_INVALID_VALUE; /* reserved, or RTR-only (not supported)
							    */
		n->ttype = (uint8_t)v;
		n->sync_div = 0;
		n->tpdo_restart = 1;
		return 0;
	case 0x180003:
		if (valid)
			return HC_SDO_ABORT_INVALID_VALUE;
		n->inhibit = (uint16_t)v;
		return 0;
	case 0x180005:
		n->event_ms = (uint16_t)v;
		n->tpdo_restart = 1;
		return 0;
	case 0x1A0000:
		/* the mapping changes only while the PDO is disabled (CiA 301; docs/can.md) */
		if (valid)
			return HC_SDO_ABORT_UNSUPPORTED;
		if (v > HC_CO_NODE_MAP_MAX)
			return HC_SDO_ABORT_PDO_LENGTH;
		for (i = 0, bits = 0; i < (int)v; i++) {
			int b = map_bits(n->map[i]);
			if (b < 0)
				return HC_SDO_ABORT_NOT_MAPPABLE;
			bits += b;
		}
		if (bits > 64)
			return HC_SDO_ABORT_PDO_LENGTH;
		n->n_map = (uint8_t)v;
		return 0;
	}
	if (e->index == 0x1A00) {
		if (valid || n->n_map != 0)
			return HC_SDO_ABORT_UNSUPPORTED; /* disable the PDO, then set 00h to 0 */
		if (v != 0 && map_bits(v) < 0)
			return HC_SDO_ABORT_NOT_MAPPABLE;
		n->map[e->sub - 1] = v;
		return 0;
	}
	return HC_SDO_ABORT_READ_ONLY;
}

/* ---- SDO server ---- */

static void put_le(uint8_t *p, uint32_t v, int size)
{
	int i;

	for (i = 0; i < size; i++)
		p[i] = (uint8_t)(v >> (8 * i));
}

static void sdo_frame(struct can_frame *f, const struct hc_co_node *n, uint8_t cmd, uint16_t index,
		      uint8_t sub)
{
	memset(f, 0, sizeof(*f));
	f->can_id = HC_CO_SDO_TX(n->cfg.node_id);
	f->can_dlc = 8;
	f->data[0] = cmd;
	f->data[1] = (uint8_t)index;
	f->data[2] = (uint8_t)(index >> 8);
	f->data[3] = sub;
}

static int sdo_abort(struct hc_co_node *n, struct can_frame *out, uint16_t index, uint8_t sub,
		     uint32_t code)
{
	n->seg.active = 0;
	hc_co_sdo_abort_frame(out, n->cfg.node_id, 1, index, sub, code);
	return 1;
}

static int sdo_upload(struct hc_co_node *n, uint16_t index, uint8_t sub, struct can_frame *out)
{
	uint32_t abort = 0;
	const struct od_entry *e = lookup(&n->cfg, index, sub, &abort);
	const char *s;
	int len;

	if (!e)
		return sdo_abort(n, out, index, sub, abort);
	if (e->type != T_STR) {
		if (e->index == HC_CO_OBJ_POSITION && n->sample)
			n->sample(n->sample_ctx, n); /* the joint's position now */
		hc_co_sdo_upload_answer(out, n->cfg.node_id, index, sub, od_value(n, e),
					type_size(e->type));
		return 1;
	}
	s = od_string(e);
	len = (int)strlen(s);
	if (len > (int)sizeof(n->seg.buf))
		len = (int)sizeof(n->seg.buf);
	if (len <= 4) {
		uint32_t v = 0;
		int i;
		for (i = 0; i < len; i++)
			v |= (uint32_t)(uint8_t)s[i] << (8 * i);
		hc_co_sdo_upload_answer(out, n->cfg.node_id, index, sub, v, len);
		return 1;
	}
	n->seg = (struct seg){.active = 1, .upload = 1, .index = index, .sub = sub, .e = e};
	memcpy(n->seg.buf, s, (size_t)len);
	n->seg.len = len;
	sdo_frame(out, n, 0x41, index, sub); /* scs 2, s = 1: segmented, size in bytes 4-7 */
	put_le(&out->data[4], (uint32_t)len, 4);
	return 1;
}

static int sdo_upload_segment(struct hc_co_node *n, const struct can_frame *in,
			      struct can_frame *out)
{
	struct seg *g = &n->seg;
	int t = (in->data[0] >> 4) & 1, k, last;

	if (!g->active || !g->upload)
		return sdo_abort(n, out, g->index, g->sub, HC_SDO_ABORT_BAD_CS);
	if (t != g->toggle)
		return sdo_abort(n, out, g->index, g->sub, HC_SDO_ABORT_TOGGLE);
	k = g->len - g->pos < 7 ? g->len - g->pos : 7;
	last = g->pos + k == g->len;
	memset(out, 0, sizeof(*out));
	out->can_id = HC_CO_SDO_TX(n->cfg.node_id);
	out->can_dlc = 8;
	/* scs 0, toggle, n = 7 - k unused bytes, c = last segment */
	out->data[0] = (uint8_t)(t << 4 | (7 - k) << 1 | last);
	memcpy(&out->data[1], g->buf + g->pos, (size_t)k);
	g->pos += k;
	g->toggle ^= 1;
	if (last)
		g->active = 0;
	return 1;
}

static int sdo_download(struct hc_co_node *n, const struct can_frame *in, uint16_t index,
			uint8_t sub, struct can_frame *out)
{
	uint8_t cmd = in->data[0];
	uint32_t abort = 0;
	const struct od_entry *e = lookup(&n->cfg, index, sub, &abort);
	int size;

	if (!e)
		return sdo_abort(n, out, index, sub, abort);
	if (e->access != A_RW)
		return sdo_abort(n, out, index, sub, HC_SDO_ABORT_READ_ONLY);
	if (cmd & 0x02) { /* expedited: s says whether n counts the unused bytes */
		int len = (cmd & 0x01) ? 4 - ((cmd >> 2) & 3) : type_size(e->type);
		abort = od_write(n, e, &in->data[4], len);
		if (abort)
			return sdo_abort(n, out, index, sub, abort);
		hc_co_sdo_download_answer(out, n->cfg.node_id, index, sub);
		return 1;
	}
	size = (cmd & 0x01) ? (int)(in->data[4] | in->data[5] << 8 | in->data[6] << 16 |
				    (uint32_t)in->data[7] << 24)
			    : -1;
	if (size > type_size(e->type))
		return sdo_abort(n, out, index, sub, HC_SDO_ABORT_LENGTH_HIGH);
	n->seg = (struct seg){.active = 1, .upload = 0, .index = index, .sub = sub, .e = e};
	hc_co_sdo_download_answer(out, n->cfg.node_id, index, sub);
	return 1;
}

static int sdo_download_segment(struct hc_co_node *n, const struct can_frame *in,
				struct can_frame *out)
{
	struct seg *g = &n->seg;
	uint8_t cmd = in->data[0];
	int t = (cmd >> 4) & 1, k = 7 - ((cmd >> 1) & 7);
	uint32_t abort;

	if (!g->active || g->upload)
		return sdo_abort(n, out, g->index, g->sub, HC_SDO_ABORT_BAD_CS);
	if (t != g->toggle)
		return sdo_abort(n, out, g->index, g->sub, HC_SDO_ABORT_TOGGLE);
	if (g->len + k > type_size(g->e->type))
		return sdo_abort(n, out, g->index, g->sub, HC_SDO_ABORT_LENGTH_HIGH);
	memcpy(g->buf + g->len, &in->data[1], (size_t)k);
	g->len += k;
	g->toggle ^= 1;
	if (cmd & 0x01) { /* the last segment */
		g->active = 0;
		abort = od_write(n, g->e, g->buf, g->len);
		if (abort)
			return sdo_abort(n, out, g->index, g->sub, abort);
	}
	memset(out, 0, sizeof(*out));
	out->can_id = HC_CO_SDO_TX(n->cfg.node_id);
	out->can_dlc = 8;
	out->data[0] = (uint8_t)(0x20 | t << 4); /* scs 1: download segment response */
	return 1;
}

static int sdo(struct hc_co_node *n, const struct can_frame *in, struct can_frame *out)
{
	uint8_t ccs = in->data[0] >> 5;
	uint16_t index = (uint16_t)(in->data[1] | in->data[2] << 8);
	uint8_t sub = in->data[3];

	if (in->can_dlc != 8 || (n->faults & HC_NODE_FAULT_NO_SDO))
		return 0;
	switch (ccs) {
	case 0:
		return sdo_download_segment(n, in, out);
	case 1:
		return sdo_download(n, in, index, sub, out);
	case 2:
		n->seg.active = 0;
		return sdo_upload(n, index, sub, out);
	case 3:
		return sdo_upload_segment(n, in, out);
	case 4:
		n->seg.active = 0; /* the client aborted: nothing to answer */
		return 0;
	default: /* block transfers (5, 6) and the rest */
		return sdo_abort(n, out, index, sub, HC_SDO_ABORT_BAD_CS);
	}
}

/* ---- NMT, SYNC, TPDO, heartbeat ---- */

static int tpdo_exists(const struct hc_co_node *n)
{
	return n->state == HC_NMT_OPERATIONAL && !(n->cob_id & HC_CO_COBID_INVALID) &&
	       n->n_map > 0 && !(n->faults & HC_NODE_FAULT_NO_TPDO);
}

static void tpdo_frame(struct hc_co_node *n, struct can_frame *out)
{
	int i, at = 0;

	memset(out, 0, sizeof(*out));
	out->can_id = n->cob_id & 0x7ff;
	for (i = 0; i < n->n_map; i++) {
		uint32_t v = n->map[i] == HC_CO_MAP_POSITION ? n->position : 0; /* 1001h: 0 */
		int bytes = map_bits(n->map[i]) / 8;
		put_le(&out->data[at], v, bytes);
		at += bytes;
	}
	out->can_dlc = (uint8_t)at;
	if (n->faults & HC_NODE_FAULT_GARBLE) {
		out->can_dlc = 2;
		memset(&out->data[2], 0, 6);
	}
	n->last_sent = n->position;
	n->sent_once = 1;
}

static void enter(struct hc_co_node *n, int state)
{
	if (state == HC_NMT_OPERATIONAL && n->state != HC_NMT_OPERATIONAL)
		n->tpdo_restart = 1;
	n->state = state;
}

int hc_co_node_boot(struct hc_co_node *n, int64_t mono_ns, struct can_frame *out, int max)
{
	if (max < 1)
		return 0;
	n->booted = 1;
	power_on(n);
	hc_co_heartbeat_frame(out, n->cfg.node_id, HC_NMT_BOOTUP);
	n->state = HC_NMT_PREOPERATIONAL;
	enter(n, n->cfg.autostart ? HC_NMT_OPERATIONAL : HC_NMT_PREOPERATIONAL);
	n->next_hb = n->hb_ms ? mono_ns + n->hb_ms * MS : INT64_MAX;
	n->hb_restart = 0;
	return 1;
}

int hc_co_node_handle(struct hc_co_node *n, const struct can_frame *in, struct can_frame *out,
		      int max)
{
	canid_t id = in->can_id;

	if (max < 1 || !n->booted || (id & (CAN_EFF_FLAG | CAN_ERR_FLAG | CAN_RTR_FLAG)))
		return 0;
	if (id == HC_CO_NMT && in->can_dlc >= 2 &&
	    (in->data[1] == 0 || in->data[1] == n->cfg.node_id)) {
		switch (in->data[0]) {
		case HC_NMT_START:
			enter(n, HC_NMT_OPERATIONAL);
			return 0;
		case HC_NMT_STOP:
			enter(n, HC_NMT_STOPPED);
			return 0;
		case HC_NMT_ENTER_PREOP:
			enter(n, HC_NMT_PREOPERATIONAL);
			return 0;
		case HC_NMT_RESET_NODE:
		case HC_NMT_RESET_COMM:
			power_on(n); /* every object of this node is in the communication area */
			hc_co_heartbeat_frame(out, n->cfg.node_id, HC_NMT_BOOTUP);
			n->state = HC_NMT_PREOPERATIONAL;
			enter(n, n->cfg.autostart ? HC_NMT_OPERATIONAL : HC_NMT_PREOPERATIONAL);
			return 1;
		}
		return 0;
	}
	if (id == HC_CO_SYNC) {
		n->syncs++;
		if (!tpdo_exists(n) || n->ttype > 240)
			return 0;
		if (n->ttype == 0) { /* acyclic synchronous: at a SYNC after a change */
			if (n->sent_once && n->position == n->last_sent)
				return 0;
		} else if (++n->sync_div < n->ttype) {
			return 0;
		}
		n->sync_div = 0;
		tpdo_frame(n, out);
		return 1;
	}
	if (id == (canid_t)HC_CO_SDO_RX(n->cfg.node_id) && n->state != HC_NMT_STOPPED)
		return sdo(n, in, out);
	return 0;
}

static int event_driven(const struct hc_co_node *n)
{
	return tpdo_exists(n) && n->ttype >= HC_CO_TT_EVENT && n->event_ms > 0;
}

int hc_co_node_tick(struct hc_co_node *n, int64_t mono_ns, struct can_frame *out, int max)
{
	int k = 0;

	if (max < 1 || !n->booted)
		return 0;
	if (n->hb_restart) {
		n->hb_restart = 0;
		n->next_hb = n->hb_ms ? mono_ns + n->hb_ms * MS : INT64_MAX;
	}
	if (n->tpdo_restart) {
		n->tpdo_restart = 0;
		n->next_tpdo = mono_ns + n->event_ms * MS;
	}
	if (n->next_hb <= mono_ns) {
		while (n->next_hb <= mono_ns)
			n->next_hb += n->hb_ms * MS;
		if (!(n->faults & HC_NODE_FAULT_NO_HEARTBEAT))
			hc_co_heartbeat_frame(&out[k++], n->cfg.node_id,
					      (enum hc_nmt_state)n->state);
	}
	if (event_driven(n) && n->next_tpdo <= mono_ns && k < max) {
		while (n->next_tpdo <= mono_ns)
			n->next_tpdo += n->event_ms * MS;
		if (n->sample)
			n->sample(n->sample_ctx, n);
		tpdo_frame(n, &out[k++]);
	}
	return k;
}

int64_t hc_co_node_next_due(const struct hc_co_node *n)
{
	int64_t due = n->next_hb;

	if (n->hb_restart || n->tpdo_restart)
		return 0;
	if (event_driven(n) && n->next_tpdo < due)
		due = n->next_tpdo;
	return due;
}

/* ---- the EDS ---- */

static void eds_entry(FILE *f, const struct hc_co_node *n, const struct od_entry *e,
		      const char *section)
{
	static const char *const access[] = {"ro", "rw", "const"};
	uint32_t v;

	fprintf(f, "[%s]\nParameterName=%s\nObjectType=0x7\nDataType=0x%04X\nAccessType=%s\n",
		section, e->name, e->type, access[e->access]);
	if (e->type == T_STR) {
		fprintf(f, "DefaultValue=%s\n", od_string(e));
	} else {
		v = od_value(n, e);
		if ((e->flags & F_NODEID) && v >= (uint32_t)n->cfg.node_id)
			fprintf(f, "DefaultValue=$NODEID+0x%X\n", v - (uint32_t)n->cfg.node_id);
		else
			fprintf(f, "DefaultValue=0x%0*X\n", 2 * type_size(e->type), v);
	}
	fprintf(f, "PDOMapping=%d\n\n", (e->flags & F_MAP) ? 1 : 0);
}

int hc_co_node_write_eds(FILE *f, const struct hc_co_node_cfg *cfg, const char *file_name)
{
	struct hc_co_node *n = hc_co_node_create(cfg);
	uint16_t list[2][OD_N];
	int nl[2] = {0, 0};
	size_t i, k;

	if (!n)
		return -errno;
	/* CiA 306: 1000h, 1001h and 1018h are mandatory; the rest of 1000h-1FFFh and the profile
	 * area 6000h-9FFFh are optional objects */
	for (i = 0; i < OD_N; i++) {
		const struct od_entry *e = &od[i];
		uint16_t ix = e->index;
		int m = ix == 0x1000 || ix == 0x1001 || ix == 0x1018 ? 0 : 1;
		if (!present(cfg, e) || e->kind == OD_SUB)
			continue;
		if (ix == 0x1800 || ix == 0x1A00)
			ix = (uint16_t)(ix + cfg->tpdo - 1);
		list[m][nl[m]++] = ix;
	}
	fprintf(f,
		"; The object dictionary of headcal's simulated CiA 406 encoder (src/sim/"
		"canopen_node.c), written from the table the emulator serves.\n\n"
		"[FileInfo]\nFileName=%s\nFileVersion=1\nFileRevision=0\nEDSVersion=4.0\n"
		"Description=%s, %s\nCreatedBy=headcal %s\n\n",
		file_name, DEVICE_NAME, hc_co_device_type_name(device_type(cfg)) + 8,
		HEADCAL_VERSION);
	fprintf(f,
		"[DeviceInfo]\nVendorName=headcal (simulated)\nVendorNumber=0x%08X\n"
		"ProductName=%s\nProductNumber=0x%08X\nRevisionNumber=0x%08X\nOrderCode=\n"
		"BaudRate_10=0\nBaudRate_20=0\nBaudRate_50=0\nBaudRate_125=1\nBaudRate_250=1\n"
		"BaudRate_500=1\nBaudRate_800=0\nBaudRate_1000=1\nSimpleBootUpMaster=0\n"
		"SimpleBootUpSlave=1\nGranularity=8\nDynamicChannelsSupported=0\n"
		"GroupMessaging=0\nNrOfRXPDO=0\nNrOfTXPDO=1\nLSS_Supported=0\n\n",
		VENDOR_ID, DEVICE_NAME, 0x04060000u | (device_type(cfg) >> 16), REVISION);
	fprintf(f, "[DummyUsage]\n");
	for (k = 1; k <= 7; k++)
		fprintf(f, "Dummy%04zu=0\n", k);
	fprintf(f,
		"\n[Comments]\nLines=2\nLine1=The TPDO is TPDO%d; its objects are writable in "
		"pre-operational only.\nLine2=6004h is the joint's position whenever it is "
		"read.\n\n",
		cfg->tpdo);
	for (k = 0; k < 2; k++) {
		fprintf(f, "[%s]\nSupportedObjects=%d\n",
			k ? "OptionalObjects" : "MandatoryObjects", nl[k]);
		for (i = 0; i < (size_t)nl[k]; i++)
			fprintf(f, "%zu=0x%04X\n", i + 1, list[k][i]);
		fprintf(f, "\n");
	}
	fprintf(f, "[ManufacturerObjects]\nSupportedObjects=0\n\n");
	for (i = 0; i < OD_N; i++) {
		const struct od_entry *e = &od[i];
		uint16_t ix = e->index;
		char sec[24];
		if (!present(cfg, e))
			continue;
		if (ix == 0x1800 || ix == 0x1A00)
			ix = (uint16_t)(ix + cfg->tpdo - 1);
		if (e->kind == OD_VAR) {
			snprintf(sec, sizeof(sec), "%04X", ix);
			eds_entry(f, n, e, sec);
		} else if (e->kind == OD_RECORD) {
			int subs = 0;
			for (k = i + 1; k < OD_N && od[k].kind == OD_SUB && od[k].index == e->index;
			     k++)
				subs += present(cfg, &od[k]);
			fprintf(f, "[%04X]\nParameterName=%s\nObjectType=0x9\nSubNumber=%d\n\n", ix,
				e->name, subs);
		} else {
			snprintf(sec, sizeof(sec), "%04Xsub%X", ix, e->sub);
			eds_entry(f, n, e, sec);
		}
	}
	hc_co_node_destroy(n);
	return ferror(f) ? -EIO : 0;
}

/* ---- serving nodes on a CAN handle ---- */

static int send_all(struct hc_can *can, const struct can_frame *f, int k)
{
	int i, rc;

	for (i = 0; i < k; i++) {
		rc = hc_can_send(can, &f[i]);
		if (rc < 0 && rc != -ENETDOWN && rc != -ENOSPC)
			return rc;
	}
	return 0;
}

int hc_co_node_run(struct hc_co_node **nodes, int n, struct hc_can *can, int stop_fd,
		   hc_co_node_sync_fn on_sync, void *ctx)
{
	struct can_frame out[NODE_MAX_OUT];
	int i, k, rc;

	for (i = 0; i < n; i++) {
		k = hc_co_node_boot(nodes[i], hc_clock_mono_ns(), out, NODE_MAX_OUT);
		if ((rc = send_all(can, out, k)) < 0)
			return rc;
	}
	for (;;) {
		struct pollfd pfd[2] = {{.fd = hc_can_fd(can), .events = POLLIN},
					{.fd = stop_fd, .events = POLLIN}};
		int64_t due = INT64_MAX, now = hc_clock_mono_ns();
		int timeout, nin, last_sync;
		struct hc_can_rx in[NODE_MAX_IN];

		for (i = 0; i < n; i++)
			if (hc_co_node_next_due(nodes[i]) < due)
				due = hc_co_node_next_due(nodes[i]);
		timeout = due == INT64_MAX ? 200 : due <= now ? 0 : (int)((due - now) / MS + 1);
		if (timeout > 200)
			timeout = 200; /* look again for a reopened socket now and then */
		if (hc_can_flush(can) > 0 && timeout > 1)
			timeout = 1;
		rc = poll(pfd, stop_fd >= 0 ? 2 : 1, timeout);
		if (rc < 0 && errno != EINTR)
			return -errno;
		if (stop_fd >= 0 && (pfd[1].revents & (POLLIN | POLLHUP)))
			return 0;
		/* Read what is waiting first: a real encoder samples at the SYNC it sees and has
		 * no backlog, so of several queued SYNCs (this process was not scheduled in time)
		 * only the last is answered; the others are counted. */
		nin = 0;
		while (nin < NODE_MAX_IN && (rc = hc_can_recv(can, &in[nin])) == 1)
			nin++;
		last_sync = -1;
		for (k = 0; k < nin; k++)
			if (in[k].frame.can_id == HC_CO_SYNC)
				last_sync = k;
		for (k = 0; k < nin; k++) {
			int is_sync = in[k].frame.can_id == HC_CO_SYNC;
			for (i = 0; i < n; i++) {
				int m;
				if (is_sync && on_sync)
					on_sync(ctx, nodes[i], hc_co_node_syncs(nodes[i]) + 1);
				if (is_sync && k != last_sync) {
					nodes[i]->syncs++;
					continue;
				}
				m = hc_co_node_handle(nodes[i], &in[k].frame, out, NODE_MAX_OUT);
				if ((rc = send_all(can, out, m)) < 0)
					return rc;
			}
		}
		if (nin == NODE_MAX_IN)
			rc = 0;
		if (rc < 0 && rc != -ENETDOWN)
			return rc;
		now = hc_clock_mono_ns();
		for (i = 0; i < n; i++) {
			k = hc_co_node_tick(nodes[i], now, out, NODE_MAX_OUT);
			if ((rc = send_all(can, out, k)) < 0)
				return rc;
		}
	}
}
