/* Joint encoder values: where a position sits in a CAN frame, and the decoding from a raw
 * count to a joint value, continuous across wraps (pure, real-time safe). */
#include <headcal/hc_encoder.h>

#include "hc_canopen_frame.h"

#include <errno.h>
#include <math.h>
#include <string.h>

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
	c->configure = 1;
	c->heartbeat_ms = 25;
}
