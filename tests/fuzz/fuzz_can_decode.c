/* libFuzzer: every pure CAN/CANopen frame function (src/can.c, src/encoder.c, src/canopen_frame.c)
 * on arbitrary frames, filters and raw mappings, and the encoder value decoding (hc_enc_update)
 * over a run of samples with an encoder configuration inside the config's ranges. Properties: a raw
 * value that extracts re-inserts to the same bytes; heartbeat and SDO parsers accept only their
 * COB-ID ranges; the joint value stays finite. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "hc_can.h"
#include "hc_canopen.h"
#include <headcal/hc_can_cfg.h>

struct in {
	const uint8_t *p;
	size_t n;
};

static uint64_t take(struct in *in, int bytes)
{
	uint64_t v = 0;

	while (bytes-- > 0) {
		v = v << 8 | (in->n ? *in->p : 0);
		if (in->n) {
			in->p++;
			in->n--;
		}
	}
	return v;
}

static void take_frame(struct in *in, struct can_frame *f)
{
	memset(f, 0, sizeof(*f));
	f->can_id = (canid_t)take(in, 4);
	f->can_dlc = (uint8_t)take(in, 1);
	for (int i = 0; i < 8; i++)
		f->data[i] = (uint8_t)take(in, 1);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct in in = {data, size};
	struct can_frame f, g;
	struct can_filter filt[4];
	struct hc_raw_map m;
	struct hc_can_err e;
	struct hc_sdo_answer a;
	int64_t raw, raw2;
	int node, state, i, nf;
	char buf[256];

	take_frame(&in, &f);

	/* error frames */
	if (hc_can_err_decode(&f, &e) == 0) {
		hc_can_err_describe(&e, buf, sizeof(buf));
		hc_can_err_describe(&e, buf, 8); /* a short buffer truncates, never overruns */
	} else if (f.can_id & CAN_ERR_FLAG)
		abort();

	/* filters */
	nf = (int)take(&in, 1) % 5;
	for (i = 0; i < nf; i++) {
		filt[i].can_id = (canid_t)take(&in, 4);
		filt[i].can_mask = (canid_t)take(&in, 4);
	}
	(void)hc_can_filters_match(filt, nf, (can_err_mask_t)take(&in, 4), f.can_id);

	/* CANopen parsers */
	if (hc_co_heartbeat_parse(&f, &node, &state) == 0 &&
	    (node < 1 || node > 127 || state < 0 || state > 0x7f))
		abort();
	if (hc_co_sdo_parse(&f, &a) == 0) {
		/* an upload carries 1..4 bytes; a download answer and an abort none */
		if (a.node < 1 || a.node > 127 ||
		    (!a.aborted && !a.downloaded && (a.size < 1 || a.size > 4)))
			abort();
		(void)hc_co_sdo_abort_name(a.abort_code);
	}
	(void)hc_co_nmt_state_name((int8_t)take(&in, 1));

	/* raw mapping: arbitrary for extract (it validates), a valid one for insert */
	m.can_id = (canid_t)take(&in, 4) & (CAN_EFF_FLAG | CAN_EFF_MASK); /* as from config */
	m.byte_offset = (int8_t)take(&in, 1);
	m.width_bits = (int8_t)take(&in, 1);
	m.big_endian = (int)(take(&in, 1) & 1);
	m.is_signed = (int)(take(&in, 1) & 1);
	if (hc_raw_extract(&m, &f, &raw) == 0) {
		g = f;
		g.can_dlc = 0;
		memset(g.data, 0, sizeof(g.data));
		hc_raw_insert(&m, &g, raw);
		if (hc_raw_extract(&m, &g, &raw2) != 0 || raw2 != raw)
			abort();
	}

	/* encoder values: a configuration the config parser could give */
	{
		struct hc_encoder_cfg c;
		struct hc_enc_state s = {0};
		int k, samples;

		hc_encoder_canopen_defaults(&c, "q2", 2, (double)(1 + take(&in, 3)),
					    (uint32_t)(1 + take(&in, 2) % (1 << 16)));
		c.kind = (take(&in, 1) & 1) ? HC_ENC_RAW : HC_ENC_CANOPEN;
		c.map.width_bits = 1 + (int)(take(&in, 1) % 64);
		c.map.byte_offset = (int)(take(&in, 1) % (9 - (c.map.width_bits + 7) / 8));
		c.map.big_endian = (int)(take(&in, 1) & 1);
		c.map.is_signed = (int)(take(&in, 1) & 1);
		c.prismatic = (int)(take(&in, 1) & 1);
		if (c.prismatic) {
			c.counts_per_unit = 1e-3 + (double)take(&in, 4);
			c.range = 0;
			c.multiturn = 0;
		} else if (c.map.width_bits < 64 && c.range > (UINT64_C(1) << c.map.width_bits)) {
			c.range = UINT64_C(1) << c.map.width_bits; /* the parser refuses more */
		}
		c.direction = (take(&in, 1) & 1) ? -1 : 1;
		c.unwrap = (int)(take(&in, 1) & 1);
		c.offset = (double)(int16_t)take(&in, 2) * 1e-3;
		samples = (int)(take(&in, 1) % 16);
		for (k = 0; k < samples; k++) {
			struct can_frame s_f;
			double v;
			take_frame(&in, &s_f);
			s_f.can_id = c.map.can_id;
			s_f.can_dlc = 8;
			if (hc_raw_extract(&c.map, &s_f, &raw) != 0)
				abort();
			v = hc_enc_update(&c, &s, raw);
			if (!isfinite(v))
				abort();
		}
	}
	return 0;
}
