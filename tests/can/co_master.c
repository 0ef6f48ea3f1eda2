/* co_master: the CANopen master's start-up and SYNC cycle against whatever nodes are on the
 * bus, for tests/can/canopen_peers.py (nodes of an independent CANopen stack). Loads a whole
 * config file, runs hc_canopen_startup (configuring the nodes), prints each encoder's identity,
 * then sends SYNCS SYNCs at [can] sync_period_ms and prints every decoded sample and a summary.
 *
 *   co_master CONFIG SYNCS
 *   IDENTITY joint node device_type vendor product revision serial   (hex)
 *   STARTED
 *   SAMPLE joint sync raw
 *   STATS joint samples missed late heartbeat(0/1) nmt_state
 * Exit 0; 1 with "ERROR message" when the config or start-up fails. */
#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hc_can.h"
#include "hc_canopen.h"
#include "hc_clock.h"
#include <headcal/hc_config.h>

#define MS 1000000LL

int main(int argc, char **argv)
{
	static struct hc_config cfg;
	struct hc_error err = {0};
	struct can_filter f[64];
	struct hc_can_opts o;
	struct hc_canopen *co;
	struct hc_can *can;
	int i, n, nsync, s;
	int64_t period, next;

	if (argc != 3) {
		fprintf(stderr, "usage: co_master CONFIG SYNCS\n");
		return 2;
	}
	nsync = atoi(argv[2]);
	if (hc_config_load(argv[1], &cfg, &err) < 0) {
		printf("ERROR %s\n", err.msg);
		return 1;
	}
	co = hc_canopen_create(&cfg.can, &err);
	if (!co) {
		printf("ERROR %s\n", err.msg);
		return 1;
	}
	n = hc_canopen_filters(co, f, 64);
	hc_can_opts_from_cfg(&o, &cfg.can);
	can = n < 0 ? NULL : hc_can_open(&o, f, n, &err);
	if (!can) {
		printf("ERROR %s\n", err.msg);
		return 1;
	}
	if (hc_canopen_startup(co, can, &err) < 0) {
		printf("ERROR %s\n", err.msg);
		fflush(stdout);
		hc_can_close(can);
		hc_canopen_destroy(co);
		return 1;
	}
	for (i = 0; i < hc_canopen_joint_count(co); i++) {
		struct hc_co_identity id;
		hc_canopen_identity(co, i, &id);
		printf("IDENTITY %s %d 0x%08X 0x%08X 0x%08X 0x%08X 0x%08X\n",
		       hc_canopen_joint_name(co, i), cfg.can.enc[i].node_id, id.device_type,
		       id.vendor_id, id.product_code, id.revision, id.serial);
	}
	printf("STARTED\n");
	fflush(stdout);
	period = (int64_t)(cfg.can.sync_period_ms * 1e6);
	next = hc_clock_mono_ns();
	for (s = 1; s <= nsync; s++) {
		struct can_frame sync;
		int64_t end;

		hc_co_sync_frame(&sync);
		hc_canopen_sync_sent(co, (uint32_t)s, hc_clock_mono_ns(), hc_clock_utime() * 1000);
		hc_can_send(can, &sync);
		next += period;
		end = next;
		for (;;) {
			struct pollfd p = {.fd = hc_can_fd(can), .events = POLLIN};
			struct hc_can_rx rx;
			struct can_frame tx;
			int64_t left = end - hc_clock_mono_ns();
			int j;

			hc_can_flush(can);
			while (hc_can_recv(can, &rx) == 1) {
				j = hc_canopen_rx(co, &rx, hc_clock_mono_ns());
				if (j >= 0) {
					struct hc_joint_state st;
					hc_canopen_joint(co, j, &st);
					printf("SAMPLE %s %u %lld\n", hc_canopen_joint_name(co, j),
					       st.sync, (long long)st.raw);
				}
			}
			while (hc_canopen_next_tx(co, &tx))
				hc_can_send(can, &tx);
			hc_canopen_tick(co, hc_clock_mono_ns());
			if (left <= 0)
				break;
			poll(&p, 1, (int)((left + MS - 1) / MS));
		}
	}
	for (i = 0; i < hc_canopen_joint_count(co); i++) {
		struct hc_joint_state st;
		hc_canopen_joint(co, i, &st);
		printf("STATS %s %llu %llu %llu %d %d\n", hc_canopen_joint_name(co, i),
		       (unsigned long long)st.samples, (unsigned long long)st.missed,
		       (unsigned long long)st.late, (st.flags & HC_JS_HEARTBEAT) ? 1 : 0,
		       st.nmt_state);
	}
	hc_can_close(can);
	hc_canopen_destroy(co);
	return 0;
}
