/* libFuzzer: the CANopen master's frame handler (hc_canopen_rx) fed arbitrary frames
 * interleaved with SYNCs sent, ticks and time steps, on a master built from a config with
 * both encoder kinds (CiA 406 nodes and raw mappings, 11- and 29-bit, both byte orders).
 * Properties: rx returns -1 or a joint index; joint states stay finite and their flags
 * consistent; next_tx only ever asks for an NMT start of a configured node. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hc_canopen.h"
#include <headcal/hc_config.h>

static const char conf[] =
    "[robot]\nname = fz\nkinematics = scara\nl2_m = 0.3\nl3_m = 0.2\n"
    "[joint q1]\nmin_m = 0\nmax_m = 0.2\n"
    "[joint q2]\nmin_deg = -140\nmax_deg = 140\n"
    "[joint q3]\nmin_deg = -150\nmax_deg = 150\n"
    "[can]\nbackend = local\nbus = /nonexistent\nsync_period_ms = 1\n"
    "heartbeat_timeout_ms = 50\n"
    "[encoder q1]\ncan_id = 0x1234567\nbyte_offset = 1\nwidth_bits = 24\nendian = big\n"
    "signed = yes\ncounts_per_m = 1e6\noffset_m = 0.01\n"
    "[encoder q2]\nnode_id = 2\ncounts_per_rev = 131072\nmultiturn = 4096\n"
    "[encoder q3]\nnode_id = 3\ntpdo = 2\ncounts_per_rev = 8192\ndirection = -1\n"
    "offset_deg = 12.5\n"
    "[encoder q4]\ncan_id = 0x1a4\nwidth_bits = 16\ncounts_per_rev = 4096\nmultiturn = 16\n"
    "heartbeat_timeout_ms = 20\n";

static struct hc_config cfg;
static struct hc_canopen *co;

static uint64_t take(const uint8_t **p, size_t *n, int bytes)
{
	uint64_t v = 0;

	while (bytes-- > 0) {
		v = v << 8 | (*n ? **p : 0);
		if (*n) {
			(*p)++;
			(*n)--;
		}
	}
	return v;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct hc_error err = {0};
	int64_t now = 1000000000;
	uint32_t sync = 0;
	int i, n;

	if (!co) {
		if (hc_config_parse("fuzz.conf", conf, sizeof(conf) - 1, &cfg, &err) < 0) {
			fprintf(stderr, "%s\n", err.msg);
			abort();
		}
	}
	hc_canopen_destroy(co); /* a fresh master for every input */
	co = hc_canopen_create(&cfg.can, &err);
	if (!co)
		abort();
	n = hc_canopen_joint_count(co);
	while (size > 0) {
		int op = (int)take(&data, &size, 1);
		struct hc_can_rx rx;
		struct can_frame out;
		int r;

		switch (op & 3) {
		case 0: /* a frame, often on an id the master knows */
			memset(&rx, 0, sizeof(rx));
			rx.frame.can_id = (canid_t)take(&data, &size, 4);
			if (op & 4)
				rx.frame.can_id =
				    (rx.frame.can_id & 0x7f) | (canid_t)(0x80 * ((op >> 3) & 0xf));
			rx.frame.can_dlc = (uint8_t)take(&data, &size, 1);
			for (i = 0; i < 8; i++)
				rx.frame.data[i] = (uint8_t)take(&data, &size, 1);
			rx.ts.tv_sec = now / 1000000000;
			rx.ts.tv_nsec = now % 1000000000;
			r = hc_canopen_rx(co, &rx, now);
			if (r < -1 || r >= n)
				abort();
			break;
		case 1:
			hc_canopen_sync_sent(co, ++sync, now, now);
			break;
		case 2:
			now += (int64_t)take(&data, &size, 2) * 100000; /* up to 6.5 s */
			hc_canopen_tick(co, now);
			break;
		case 3:
			while (hc_canopen_next_tx(co, &out) == 1)
				if (out.can_id != HC_CO_NMT || out.can_dlc != 2 ||
				    out.data[0] != HC_NMT_START ||
				    (out.data[1] != 2 && out.data[1] != 3))
					abort();
			break;
		}
	}
	(void)hc_canopen_all_fresh(co);
	for (i = 0; i < n; i++) {
		struct hc_joint_state st;
		hc_canopen_joint(co, i, &st);
		if (!isfinite(st.pos) || !isfinite(st.vel))
			abort();
		if ((st.flags & HC_JS_VALID) && !st.samples)
			abort();
	}
	return 0;
}
