/* The CANopen master against recorded frames (NMT, SYNC, TPDO, heartbeat, EMCY, error
 * frames), its start-up (SDO checks, NMT start) against the CiA 406 node emulator on a local
 * bus, the emulator itself, and the [can]/[encoder] config errors with file:line. */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <linux/can/error.h>

#include "hc_can.h"
#include "hc_canopen.h"
#include "hc_canopen_node.h"
#include "hc_co_reconf.h"
#include <headcal/hc_can_cfg.h>
#include <headcal/hc_ini.h>
#include <headcal/hc_robot.h>

#include "can_frames.h"
#include "can_node_thread.h"
#include "hc_clock.h"

#define DEG (M_PI / 180.0)
#define MS  1000000LL

/* q2: node 2, 4096 counts single-turn; q3: node 3, 8192 x 16 turns, direction -1. */
static void two_encoders(struct hc_can_cfg *c)
{
	memset(c, 0, sizeof(*c));
	c->present = 1;
	c->backend = HC_CAN_LOCAL;
	c->sync_period_ms = 10;
	c->heartbeat_timeout_ms = 100;
	c->sdo_timeout_ms = 500;
	c->nmt_start = 1;
	c->n_encoders = 2;
	hc_encoder_canopen_defaults(&c->enc[0], "q2", 2, 4096, 1);
	c->enc[0].joint_index = 1;
	c->enc[0].min = -140 * DEG;
	c->enc[0].max = 140 * DEG;
	hc_encoder_canopen_defaults(&c->enc[1], "q3", 3, 8192, 16);
	c->enc[1].joint_index = 2;
	c->enc[1].direction = -1;
	c->enc[1].heartbeat_timeout_ms = 50;
}

static void feed(struct hc_canopen *co, const char *rec, int64_t t_ns)
{
	struct hc_can_rx rx = {.frame = frame_of(rec), .flags = HC_CAN_RX_KERNTS};

	rx.ts.tv_sec = t_ns / 1000000000LL;
	rx.ts.tv_nsec = t_ns % 1000000000LL;
	hc_canopen_rx(co, &rx, t_ns);
}

START_TEST(recorded_session)
{
	struct hc_can_cfg c;
	struct hc_error err = {0};
	struct hc_canopen *co;
	struct hc_joint_state q2, q3;
	struct hc_canopen_bus bus;
	struct can_filter f[16];
	struct can_frame tx;
	int n;

	two_encoders(&c);
	co = hc_canopen_create(&c, &err);
	ck_assert_msg(co != NULL, "%s", err.msg);
	n = hc_canopen_filters(co, f, 16);
	ck_assert_int_eq(n, 8); /* TPDO, heartbeat, SDO answer, EMCY for two nodes */
	ck_assert_uint_eq(f[0].can_id, 0x182);
	ck_assert_uint_eq(f[1].can_id, 0x702);
	ck_assert_uint_eq(f[2].can_id, 0x582);
	ck_assert_uint_eq(f[3].can_id, 0x082);
	ck_assert_int_eq(hc_canopen_filters(co, f, 3), -ENOSPC);

	/* a recorded start: boot-up, pre-operational heartbeats, then operational */
	feed(co, "702#00", 1 * MS);
	feed(co, "703#00", 1 * MS);
	feed(co, "702#7F", 5 * MS);
	hc_canopen_tick(co, 6 * MS);
	hc_canopen_joint(co, 0, &q2);
	ck_assert_int_eq(q2.nmt_state, HC_NMT_PREOPERATIONAL);
	ck_assert(q2.flags & HC_JS_HEARTBEAT);
	ck_assert(!(q2.flags & HC_JS_VALID));
	feed(co, "702#05", 10 * MS);
	feed(co, "703#05", 10 * MS);

	/* SYNC 1: both answer */
	hc_canopen_sync_sent(co, 1, 20 * MS, 20 * MS);
	ck_assert(!hc_canopen_all_fresh(co));
	feed(co, "182#000C0000", 20 * MS + 200000); /* 3072 counts = 270 deg -> -90 deg */
	ck_assert(!hc_canopen_all_fresh(co));
	/* 81920 = 10 turns, direction -1: -10 turns, which a 16-turn count cannot tell from
	 * +6; without limits the first sample is taken in [-8, 8] turns */
	feed(co, "183#00400100", 20 * MS + 300000);
	ck_assert(hc_canopen_all_fresh(co));
	hc_canopen_tick(co, 21 * MS);
	hc_canopen_joint(co, 0, &q2);
	hc_canopen_joint(co, 1, &q3);
	ck_assert_double_eq_tol(q2.pos, -90 * DEG, 1e-12);
	ck_assert_int_eq(q2.raw, 3072);
	ck_assert_uint_eq(q2.sync, 1);
	ck_assert_uint_eq(q2.flags &
			      (HC_JS_VALID | HC_JS_FRESH | HC_JS_HEARTBEAT | HC_JS_OPERATIONAL),
			  HC_JS_VALID | HC_JS_FRESH | HC_JS_HEARTBEAT | HC_JS_OPERATIONAL);
	ck_assert_double_eq_tol(q3.pos, 6 * 2 * M_PI, 1e-9);

	/* SYNC 2: q2 crosses its wrap forward (4000 -> 100 would be the short way), 10 ms later */
	hc_canopen_sync_sent(co, 2, 30 * MS, 30 * MS);
	feed(co, "182#00100000", 30 * MS + 200000); /* 4096 = 0 counts (wrap) */
	feed(co, "183#00400100", 30 * MS + 300000);
	hc_canopen_joint(co, 0, &q2);
	ck_assert_double_eq_tol(q2.pos, 0.0, 1e-12); /* 3072 -> 0 is +1024 counts, forward */
	ck_assert_int_eq(q2.flags & HC_JS_OUT_OF_RANGE, HC_JS_OUT_OF_RANGE); /* 4096 >= range */
	/* velocity from the SYNCs the samples answer: +1024 counts (90 deg) in 10 ms */
	ck_assert_double_eq_tol(q2.vel, (M_PI / 2) / 0.010, 1e-9);

	/* SYNC 3: q3 stays silent -> a miss when SYNC 4 goes out */
	hc_canopen_sync_sent(co, 3, 40 * MS, 40 * MS);
	feed(co, "182#00040000", 40 * MS + 200000);
	hc_canopen_sync_sent(co, 4, 50 * MS, 50 * MS);
	hc_canopen_joint(co, 1, &q3);
	ck_assert_uint_eq(q3.missed, 1);
	ck_assert(!(q3.flags & HC_JS_FRESH));

	/* q3's answer to SYNC 3 arrives (kernel time) before SYNC 4 went out: late, not fresh */
	feed(co, "183#00400100", 49 * MS);
	hc_canopen_joint(co, 1, &q3);
	ck_assert_uint_eq(q3.late, 1);
	ck_assert_uint_eq(q3.sync, 3);
	ck_assert(!(q3.flags & HC_JS_FRESH));
	ck_assert(!hc_canopen_all_fresh(co));

	/* a garbled TPDO (dlc 2) is counted, the position kept */
	feed(co, "182#0004", 50 * MS + 100000);
	hc_canopen_joint(co, 0, &q2);
	ck_assert_uint_eq(q2.garbled, 1);
	ck_assert_double_eq_tol(q2.pos, 90 * DEG, 1e-12);
	ck_assert_double_eq_tol(q2.vel, (M_PI / 2) / 0.010, 1e-9); /* 0 -> 1024 in SYNC 2..3 */

	/* q3's heartbeat (timeout 50 ms, last at 10 ms) lapses at 61 ms; q2's (100 ms) holds */
	feed(co, "702#05", 55 * MS);
	hc_canopen_tick(co, 59 * MS);
	hc_canopen_joint(co, 1, &q3);
	ck_assert(q3.flags & HC_JS_HEARTBEAT);
	hc_canopen_tick(co, 61 * MS);
	hc_canopen_joint(co, 0, &q2);
	hc_canopen_joint(co, 1, &q3);
	ck_assert(!(q3.flags & HC_JS_HEARTBEAT));
	ck_assert(!(q3.flags & HC_JS_VALID));
	ck_assert_uint_eq(q3.hb_losses, 1);
	ck_assert(q2.flags & HC_JS_HEARTBEAT);
	hc_canopen_tick(co, 70 * MS); /* a loss is counted once */
	hc_canopen_joint(co, 1, &q3);
	ck_assert_uint_eq(q3.hb_losses, 1);

	/* EMCY 0x7300 (sensor) from node 2, then its reset */
	feed(co, "082#0073110000000000", 71 * MS);
	hc_canopen_joint(co, 0, &q2);
	ck_assert(q2.flags & HC_JS_EMCY);
	ck_assert_uint_eq(q2.emcy_code, 0x7300);
	feed(co, "082#0000000000000000", 72 * MS);
	hc_canopen_joint(co, 0, &q2);
	ck_assert(!(q2.flags & HC_JS_EMCY));

	/* error frames: bus-off and controller problems */
	feed(co, "20000040#0000000000000000", 73 * MS);
	feed(co, "20000004#0004000000000000", 74 * MS);
	hc_canopen_bus(co, &bus);
	ck_assert_uint_eq(bus.err_frames, 2);
	ck_assert_uint_eq(bus.bus_off, 1);
	ck_assert_int_eq(bus.last_err.warning, 1);

	/* a frame nobody configured */
	feed(co, "184#00000000", 75 * MS);
	hc_canopen_bus(co, &bus);
	ck_assert_uint_eq(bus.unexpected, 1);

	/* no boot-up restart before start-up; nothing to send */
	ck_assert_int_eq(hc_canopen_next_tx(co, &tx), 0);
	hc_canopen_destroy(co);
}
END_TEST

static struct hc_can *local(const char *bus, const struct can_filter *f, int n, can_err_mask_t em)
{
	struct hc_can_opts o = {.backend = HC_CAN_LOCAL, .err_mask = em};
	struct hc_error err = {0};
	struct hc_can *c;

	snprintf(o.name, sizeof(o.name), "%s", bus);
	c = hc_can_open(&o, f, n, &err);
	ck_assert_msg(c != NULL, "%s", err.msg);
	return c;
}

static int recv_within(struct hc_can *c, struct hc_can_rx *rx, int ms)
{
	int64_t deadline = hc_clock_mono_ns() + ms * MS;
	int rc;

	while ((rc = hc_can_recv(c, rx)) == 0 && hc_clock_mono_ns() < deadline) {
		struct pollfd p = {.fd = hc_can_fd(c), .events = POLLIN};
		poll(&p, 1, 50);
	}
	return rc;
}

/* The local backend behaves as a bus: everyone but the sender hears a frame, filters and the
 * error mask as in CAN_RAW, receive timestamps, losses counted from sequence gaps. */
START_TEST(local_bus_semantics)
{
	char *bus = make_bus();
	struct can_filter only182 = {.can_id = 0x182,
				     .can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG};
	struct hc_can *a = local(bus, NULL, 0, 0);
	struct hc_can *b = local(bus, NULL, 0, CAN_ERR_BUSOFF);
	struct hc_can *c = local(bus, &only182, 1, 0);
	struct can_frame f = frame_of("183#01");
	struct can_frame e = frame_of("20000040#0000000000000000");
	struct hc_can_rx rx;
	struct hc_can_stats st;
	int i, got = 0;

	ck_assert_int_eq(hc_can_send(a, &f), 0);
	f = frame_of("182#02");
	ck_assert_int_eq(hc_can_send(a, &f), 0);
	ck_assert_int_eq(hc_can_send(a, &e), 0);
	ck_assert_int_eq(recv_within(b, &rx, 5000), 1);
	expect_frame(&rx.frame, "183#01");
	ck_assert(rx.flags & HC_CAN_RX_KERNTS);
	ck_assert_int_eq(recv_within(b, &rx, 5000), 1);
	expect_frame(&rx.frame, "182#02");
	ck_assert_int_eq(recv_within(b, &rx, 5000), 1);
	ck_assert(rx.flags & HC_CAN_RX_ERR);
	ck_assert_int_eq(recv_within(c, &rx, 5000), 1);
	expect_frame(&rx.frame, "182#02"); /* 0x183 filtered, error frame not wanted */
	ck_assert_int_eq(hc_can_recv(c, &rx), 0);
	ck_assert_int_eq(hc_can_recv(a, &rx), 0); /* not its own */
	hc_can_get_stats(b, &st);
	ck_assert_uint_eq(st.bus_off, 1);
	/* 100 frames to a reader that does not read: its queue overflows, it counts the gap */
	for (i = 0; i < 100; i++) {
		f = frame_of("200#00");
		f.data[0] = (uint8_t)i;
		hc_can_send(a, &f);
	}
	while (hc_can_recv(b, &rx) == 1)
		got++;
	f = frame_of("201#FF");
	hc_can_send(a, &f);
	ck_assert_int_eq(recv_within(b, &rx, 5000), 1);
	expect_frame(&rx.frame, "201#FF");
	hc_can_get_stats(b, &st);
	ck_assert_msg(st.rx_drops > 0 && got + (int)st.rx_drops == 100, "read %d dropped %llu", got,
		      (unsigned long long)st.rx_drops);
	hc_can_close(a);
	hc_can_close(b);
	hc_can_close(c);
	remove_bus(bus);
}
END_TEST

START_TEST(reboot_after_startup_restarts_node)
{
	char *bus = make_bus();
	struct hc_can_cfg c;
	struct hc_can_opts o = {.backend = HC_CAN_LOCAL};
	struct hc_error err = {0};
	struct hc_canopen *co;
	struct hc_can *can;
	struct can_frame tx;

	two_encoders(&c);
	c.enc[0].check_sdo = c.enc[1].check_sdo = 0;
	c.enc[0].configure = c.enc[1].configure = 0; /* no SDO at all */
	co = hc_canopen_create(&c, &err);
	snprintf(o.name, sizeof(o.name), "%s", bus);
	can = hc_can_open(&o, NULL, 0, &err);
	ck_assert_msg(can != NULL, "%s", err.msg);
	ck_assert_int_eq(hc_canopen_startup(co, can, &err), 0); /* NMT start to nobody: fine */
	feed(co, "703#00", 100 * MS);
	ck_assert_int_eq(hc_canopen_next_tx(co, &tx), 1);
	ck_assert_uint_eq(tx.can_id, 0x000);
	ck_assert_int_eq(tx.data[0], HC_NMT_START);
	ck_assert_int_eq(tx.data[1], 3);
	ck_assert_int_eq(hc_canopen_next_tx(co, &tx), 0);
	/* still pre-operational (the start was lost): started again, once per heartbeat */
	feed(co, "703#7F", 200 * MS);
	feed(co, "703#7F", 201 * MS);
	ck_assert_int_eq(hc_canopen_next_tx(co, &tx), 1);
	ck_assert_int_eq(tx.data[0], HC_NMT_START);
	ck_assert_int_eq(tx.data[1], 3);
	ck_assert_int_eq(hc_canopen_next_tx(co, &tx), 0);
	/* operational, or stopped by someone else: nothing is sent */
	feed(co, "703#05", 300 * MS);
	feed(co, "703#04", 400 * MS);
	ck_assert_int_eq(hc_canopen_next_tx(co, &tx), 0);
	hc_can_close(can);
	hc_canopen_destroy(co);
	remove_bus(bus);
}
END_TEST

static struct hc_co_node *node(int id, uint32_t res, uint32_t range, int hb_ms)
{
	struct hc_co_node_cfg nc = {
	    .node_id = id, .tpdo = 1, .resolution = res, .range = range, .heartbeat_ms = hb_ms};
	struct hc_co_node *n = hc_co_node_create(&nc);

	ck_assert_ptr_nonnull(n);
	return n;
}

/* Master endpoint first, then the nodes; start-up over the local bus. */
struct setup {
	char *bus;
	struct hc_can *can;
	struct hc_canopen *co;
	struct node_thread nt;
};

static void setup_open(struct setup *s, struct hc_can_cfg *c)
{
	struct hc_can_opts o = {.backend = HC_CAN_LOCAL};
	struct hc_error err = {0};
	struct can_filter f[32];
	int n;

	s->bus = make_bus();
	s->co = hc_canopen_create(c, &err);
	ck_assert_msg(s->co != NULL, "%s", err.msg);
	n = hc_canopen_filters(s->co, f, 32);
	ck_assert_int_gt(n, 0);
	snprintf(o.name, sizeof(o.name), "%s", s->bus);
	s->can = hc_can_open(&o, f, n, &err);
	ck_assert_msg(s->can != NULL, "%s", err.msg);
}

static void setup_close(struct setup *s)
{
	ck_assert_int_eq(node_thread_stop(&s->nt), 0);
	hc_can_close(s->can);
	hc_canopen_destroy(s->co);
	remove_bus(s->bus);
}

START_TEST(startup_checks_and_starts)
{
	struct hc_can_cfg c;
	struct setup s = {0};
	struct hc_error err = {0};
	int64_t deadline;
	struct hc_joint_state q2, q3;

	two_encoders(&c);
	setup_open(&s, &c);
	s.nt.node[0] = node(2, 4096, 4096, 20);
	s.nt.node[1] = node(3, 8192, 8192 * 16, 20);
	s.nt.n = 2;
	node_thread_start(&s.nt, s.bus);
	ck_assert_msg(hc_canopen_startup(s.co, s.can, &err) == 0, "%s", err.msg);
	/* both nodes report operational in their heartbeats */
	deadline = hc_clock_mono_ns() + 5000 * MS;
	do {
		struct pollfd p = {.fd = hc_can_fd(s.can), .events = POLLIN};
		struct hc_can_rx rx;
		poll(&p, 1, 100);
		while (hc_can_recv(s.can, &rx) == 1)
			hc_canopen_rx(s.co, &rx, hc_clock_mono_ns());
		hc_canopen_joint(s.co, 0, &q2);
		hc_canopen_joint(s.co, 1, &q3);
	} while ((q2.nmt_state != HC_NMT_OPERATIONAL || q3.nmt_state != HC_NMT_OPERATIONAL) &&
		 hc_clock_mono_ns() < deadline);
	ck_assert_int_eq(q2.nmt_state, HC_NMT_OPERATIONAL);
	ck_assert_int_eq(q3.nmt_state, HC_NMT_OPERATIONAL);
	setup_close(&s);
}
END_TEST

START_TEST(startup_resolution_mismatch_named)
{
	struct hc_can_cfg c;
	struct setup s = {0};
	struct hc_error err = {0};

	two_encoders(&c);
	c.enc[0].line = 12;
	c.enc[0].line_scale = 14; /* the key's line, not the section's */
	setup_open(&s, &c);
	s.nt.node[0] = node(2, 8192, 8192, 20); /* the config says 4096 */
	s.nt.node[1] = node(3, 8192, 8192 * 16, 20);
	s.nt.n = 2;
	node_thread_start(&s.nt, s.bus);
	ck_assert_int_eq(hc_canopen_startup(s.co, s.can, &err), -EINVAL);
	ck_assert_msg(strstr(err.msg, "encoder q2 (node 2): resolution (counts per revolution) "
				      "6001h = 8192, but the config (line 14) says counts_per_rev "
				      "= 4096"),
		      "%s", err.msg);
	setup_close(&s);
}
END_TEST

START_TEST(startup_range_mismatch_named)
{
	struct hc_can_cfg c;
	struct setup s = {0};
	struct hc_error err = {0};

	two_encoders(&c);
	setup_open(&s, &c);
	s.nt.node[0] = node(2, 4096, 4096, 20);
	s.nt.node[1] = node(3, 8192, 8192 * 4096u, 20); /* a 4096-turn encoder; config: 16 */
	s.nt.n = 2;
	node_thread_start(&s.nt, s.bus);
	ck_assert_int_eq(hc_canopen_startup(s.co, s.can, &err), -EINVAL);
	ck_assert_msg(strstr(err.msg, "encoder q3 (node 3): total measuring range (counts) 6002h "
				      "= 33554432") &&
			  strstr(err.msg, "counts_per_rev * multiturn = 131072"),
		      "%s", err.msg);
	setup_close(&s);
}
END_TEST

START_TEST(startup_silent_node_times_out)
{
	struct hc_can_cfg c;
	struct setup s = {0};
	struct hc_error err = {0};
	int64_t t0;

	two_encoders(&c);
	c.sdo_timeout_ms = 100;
	setup_open(&s, &c);
	s.nt.node[0] = node(2, 4096, 4096, 20);
	hc_co_node_set_faults(s.nt.node[0], HC_NODE_FAULT_NO_SDO);
	s.nt.n = 1;
	node_thread_start(&s.nt, s.bus);
	t0 = hc_clock_mono_ns();
	ck_assert_int_eq(hc_canopen_startup(s.co, s.can, &err), -ETIMEDOUT);
	/* the read of 1000h:00 was asked three times, 100 ms each, before it gave up */
	ck_assert_int_ge(hc_clock_mono_ns() - t0, 300 * 1000000LL);
	ck_assert_msg(strstr(err.msg, "encoder q2 (node 2): no SDO answer to the upload of "
				      "1000h:00 (device type)") &&
			  strstr(err.msg, "within 100 ms, asked 3 times"),
		      "%s", err.msg);
	setup_close(&s);
}
END_TEST

START_TEST(sdo_abort_code_named)
{
	struct hc_can_cfg c;
	struct setup s = {0};
	uint32_t v = 0, abort = 0;

	two_encoders(&c);
	setup_open(&s, &c);
	s.nt.node[0] = node(2, 4096, 4096, 0);
	s.nt.n = 1;
	node_thread_start(&s.nt, s.bus);
	ck_assert_int_eq(hc_canopen_sdo_upload(s.co, s.can, 2, 0x6003, 0, 2000, &v, &abort),
			 -EPROTO);
	ck_assert_uint_eq(abort, HC_SDO_ABORT_NO_OBJECT);
	ck_assert_int_eq(hc_canopen_sdo_upload(s.co, s.can, 2, 0x6001, 1, 2000, &v, &abort),
			 -EPROTO);
	ck_assert_uint_eq(abort, HC_SDO_ABORT_NO_SUBINDEX);
	ck_assert_int_eq(hc_canopen_sdo_upload(s.co, s.can, 2, 0x6001, 0, 2000, &v, &abort), 0);
	ck_assert_uint_eq(v, 4096);
	setup_close(&s);
}
END_TEST

START_TEST(node_emulator_frames)
{
	struct hc_co_node *n = node(5, 4096, 4096 * 4, 50);
	struct can_frame in, out[4];

	ck_assert_int_eq(hc_co_node_boot(n, 0, out, 4), 1);
	expect_frame(&out[0], "705#00");
	ck_assert_int_eq(hc_co_node_state(n), HC_NMT_PREOPERATIONAL);
	in = frame_of("080#");
	ck_assert_int_eq(hc_co_node_handle(n, &in, out, 4), 0); /* no TPDO in pre-op */
	in = frame_of("000#0105");
	ck_assert_int_eq(hc_co_node_handle(n, &in, out, 4), 0);
	ck_assert_int_eq(hc_co_node_state(n), HC_NMT_OPERATIONAL);
	hc_co_node_set_position(n, 4096 * 4 + 0x1234); /* reduced modulo the range */
	in = frame_of("080#");
	ck_assert_int_eq(hc_co_node_handle(n, &in, out, 4), 1);
	expect_frame(&out[0], "185#34120000");
	hc_co_node_set_faults(n, HC_NODE_FAULT_GARBLE);
	ck_assert_int_eq(hc_co_node_handle(n, &in, out, 4), 1);
	expect_frame(&out[0], "185#3412");
	hc_co_node_set_faults(n, HC_NODE_FAULT_NO_TPDO);
	ck_assert_int_eq(hc_co_node_handle(n, &in, out, 4), 0);
	ck_assert_uint_eq(hc_co_node_syncs(n), 4);
	/* heartbeat every 50 ms with the NMT state */
	ck_assert_int_eq(hc_co_node_tick(n, 49 * MS, out, 4), 0);
	ck_assert_int_eq(hc_co_node_tick(n, 50 * MS, out, 4), 1);
	expect_frame(&out[0], "705#05");
	ck_assert(hc_co_node_next_due(n) == 100 * MS);
	hc_co_node_set_faults(n, HC_NODE_FAULT_NO_HEARTBEAT);
	ck_assert_int_eq(hc_co_node_tick(n, 100 * MS, out, 4), 0);
	/* SDO: upload answers, write refused, unknown object, other node ignored */
	in = frame_of("605#4002600000000000");
	ck_assert_int_eq(hc_co_node_handle(n, &in, out, 4), 1);
	expect_frame(&out[0], "585#4302600000400000");
	in = frame_of("605#2301600000100000");
	hc_co_node_handle(n, &in, out, 4);
	expect_frame(&out[0], "585#8001600002000106");
	in = frame_of("605#4000200000000000");
	hc_co_node_handle(n, &in, out, 4);
	expect_frame(&out[0], "585#8000200000000206");
	in = frame_of("606#4001600000000000");
	ck_assert_int_eq(hc_co_node_handle(n, &in, out, 4), 0);
	/* NMT stop (broadcast): no SDO either; reset: boot-up again */
	in = frame_of("000#0200");
	hc_co_node_handle(n, &in, out, 4);
	ck_assert_int_eq(hc_co_node_state(n), HC_NMT_STOPPED);
	in = frame_of("605#4001600000000000");
	ck_assert_int_eq(hc_co_node_handle(n, &in, out, 4), 0);
	in = frame_of("000#8105");
	ck_assert_int_eq(hc_co_node_handle(n, &in, out, 4), 1);
	expect_frame(&out[0], "705#00");
	hc_co_node_destroy(n);
}
END_TEST

/* One SDO request and the one answer it must get. */
static void exchange(struct hc_co_node *n, const char *req, const char *ans)
{
	struct can_frame in = frame_of(req), out[4];

	ck_assert_msg(hc_co_node_handle(n, &in, out, 4) == 1, "no answer to %s", req);
	expect_frame(&out[0], ans);
}

/* A segmented upload of index:sub, reassembled. */
static void upload_segmented(struct hc_co_node *n, uint16_t index, char *buf, size_t len)
{
	struct can_frame in, out[4];
	size_t at = 0;
	int t = 0, last = 0;

	hc_co_sdo_upload_request(&in, 5, index, 0);
	ck_assert_int_eq(hc_co_node_handle(n, &in, out, 4), 1);
	ck_assert_uint_eq(out[0].data[0], 0x41); /* segmented, size indicated */
	while (!last) {
		int k;
		memset(&in, 0, sizeof(in));
		in.can_id = 0x605;
		in.can_dlc = 8;
		in.data[0] = (uint8_t)(0x60 | t << 4);
		ck_assert_int_eq(hc_co_node_handle(n, &in, out, 4), 1);
		ck_assert_uint_eq(out[0].data[0] & 0xf0, t << 4);
		k = 7 - ((out[0].data[0] >> 1) & 7);
		last = out[0].data[0] & 1;
		ck_assert_uint_lt(at + (size_t)k, len);
		memcpy(buf + at, &out[0].data[1], (size_t)k);
		at += (size_t)k;
		t ^= 1;
	}
	buf[at] = '\0';
}

static int sampled;
static void sample_fixed(void *ctx, struct hc_co_node *n)
{
	(void)ctx;
	sampled++;
	hc_co_node_set_position(n, 0x1234 + (uint32_t)sampled);
}

START_TEST(node_object_dictionary)
{
	struct hc_co_node *n = node(5, 4096, 4096 * 4, 50);
	struct can_frame in, out[4];
	char name[64];

	hc_co_node_boot(n, 0, out, 4);
	/* CiA 301 objects: device type (multi-turn), error register, heartbeat, identity */
	exchange(n, "605#4000100000000000", "585#4300100096010200");
	exchange(n, "605#4001100000000000", "585#4F01100000000000");
	exchange(n, "605#4017100000000000", "585#4B17100032000000");
	exchange(n, "605#4018100000000000", "585#4F18100004000000");
	exchange(n, "605#4018100100000000", "585#4318100100000000");
	exchange(n, "605#4018100200000000", "585#4318100202000604");
	exchange(n, "605#4018100300000000", "585#4318100300000100");
	exchange(n, "605#4018100400000000", "585#4318100405004348");
	exchange(n, "605#4018100500000000", "585#8018100511000906");
	/* the TPDO: COB-ID 0x185, every SYNC, 6004h alone; TPDO2's objects do not exist */
	exchange(n, "605#4000180000000000", "585#4F00180005000000");
	exchange(n, "605#4000180100000000", "585#4300180185010000");
	exchange(n, "605#4000180200000000", "585#4F00180201000000");
	exchange(n, "605#4000180400000000", "585#8000180411000906");
	exchange(n, "605#4000180500000000", "585#4B00180500000000");
	exchange(n, "605#4001180100000000", "585#8001180100000206");
	exchange(n, "605#40001A0000000000", "585#4F001A0001000000");
	exchange(n, "605#40001A0100000000", "585#43001A0120000460");
	/* CiA 406: 6001h, 6002h on a rotary node; no 6005h */
	exchange(n, "605#4002600000000000", "585#4302600000400000");
	exchange(n, "605#4005600000000000", "585#8005600000000206");
	/* 6004h is the joint's position when it is read, before any SYNC */
	hc_co_node_set_sampler(n, sample_fixed, NULL);
	sampled = 0;
	exchange(n, "605#4004600000000000", "585#4304600035120000");
	ck_assert_int_eq(sampled, 1);
	/* segmented upload of the device name; a wrong toggle is aborted */
	upload_segmented(n, 0x1008, name, sizeof(name));
	ck_assert_str_eq(name, "headcal simulated CiA 406 encoder");
	exchange(n, "605#4008100000000000", "585#4108100021000000");
	exchange(n, "605#7000000000000000", "585#8008100000000305");
	/* writes: read-only objects, wrong length, block transfers */
	exchange(n, "605#2301600000100000", "585#8001600002000106");
	exchange(n, "605#2317100014000000", "585#8017100012000706");
	exchange(n, "605#C000100000000000", "585#8000100001000405");
	/* 1017h: expedited, then segmented (2 bytes in one segment) */
	exchange(n, "605#2B17100014000000", "585#6017100000000000");
	ck_assert_int_eq(hc_co_node_heartbeat_ms(n), 20);
	exchange(n, "605#2117100002000000", "585#6017100000000000");
	exchange(n, "605#0B64000000000000", "585#2000000000000000");
	ck_assert_int_eq(hc_co_node_heartbeat_ms(n), 100);
	/* the PDO's order: its COB-ID changes only while disabled, its mapping likewise */
	exchange(n, "605#2300180185020000", "585#8000180130000906");
	exchange(n, "605#2F001A0000000000", "585#80001A0000000106");
	exchange(n, "605#2300180185010080", "585#6000180100000000"); /* disable */
	exchange(n, "605#23001A0108000110", "585#80001A0100000106"); /* 00h first */
	exchange(n, "605#2F001A0000000000", "585#60001A0000000000");
	exchange(n, "605#23001A0120000360", "585#80001A0141000406"); /* 6003h: not mappable */
	exchange(n, "605#23001A0108000110", "585#60001A0100000000"); /* 1001h:00, 8 bits */
	exchange(n, "605#23001A0220000460", "585#60001A0200000000"); /* 6004h:00, 32 bits */
	exchange(n, "605#2F001A0003000000", "585#80001A0041000406"); /* entry 3 is empty */
	exchange(n, "605#2F001A0002000000", "585#60001A0000000000");
	exchange(n, "605#2300180185020080", "585#6000180100000000");
	exchange(n, "605#2300180185020000", "585#6000180100000000"); /* enable on 0x285 */
	exchange(n, "605#2F00180203000000", "585#6000180200000000"); /* every 3rd SYNC */
	exchange(n, "605#2F001802F5000000", "585#8000180230000906"); /* 245: reserved */
	/* operational: the PDO's objects refuse writes; 1017h does not */
	in = frame_of("000#0105");
	hc_co_node_handle(n, &in, out, 4);
	exchange(n, "605#2F00180201000000", "585#8000180222000008");
	exchange(n, "605#2B17100032000000", "585#6017100000000000");
	hc_co_node_set_sampler(n, NULL, NULL);
	hc_co_node_set_position(n, 0x1234);
	in = frame_of("080#");
	ck_assert_int_eq(hc_co_node_handle(n, &in, out, 4), 0);
	ck_assert_int_eq(hc_co_node_handle(n, &in, out, 4), 0);
	ck_assert_int_eq(hc_co_node_handle(n, &in, out, 4), 1);
	expect_frame(&out[0], "285#0034120000");
	/* a reset restores the power-on values */
	in = frame_of("000#8205");
	ck_assert_int_eq(hc_co_node_handle(n, &in, out, 4), 1);
	exchange(n, "605#4000180100000000", "585#4300180185010000");
	exchange(n, "605#40001A0000000000", "585#4F001A0001000000");
	hc_co_node_destroy(n);
}
END_TEST

START_TEST(node_heartbeat_and_event_timer)
{
	struct hc_co_node_cfg nc;
	struct hc_co_node *n;
	struct can_frame in, out[4];

	/* as encoders ship: no heartbeat, TPDO on a 100 ms event timer */
	hc_co_node_factory_cfg(&nc, 7, 0);
	n = hc_co_node_create(&nc);
	ck_assert_ptr_nonnull(n);
	hc_co_node_boot(n, 0, out, 4);
	ck_assert_int_eq(hc_co_node_tick(n, 0, out, 4), 0);
	ck_assert(hc_co_node_next_due(n) == INT64_MAX); /* pre-operational, no heartbeat */
	/* the heartbeat follows 1017h from the write on */
	exchange(n, "607#2B17100014000000", "587#6017100000000000");
	ck_assert(hc_co_node_next_due(n) == 0);
	ck_assert_int_eq(hc_co_node_tick(n, 10 * MS, out, 4), 0);
	ck_assert(hc_co_node_next_due(n) == 30 * MS);
	ck_assert_int_eq(hc_co_node_tick(n, 30 * MS, out, 4), 1);
	expect_frame(&out[0], "707#7F");
	/* operational: a TPDO every 100 ms without SYNC, none on SYNC */
	in = frame_of("000#0107");
	hc_co_node_handle(n, &in, out, 4);
	hc_co_node_set_sampler(n, sample_fixed, NULL);
	sampled = 0;
	ck_assert_int_eq(hc_co_node_tick(n, 40 * MS, out, 4), 0);
	in = frame_of("080#");
	ck_assert_int_eq(hc_co_node_handle(n, &in, out, 4), 0);
	ck_assert_int_eq(hc_co_node_tick(n, 139 * MS, out, 4), 1); /* the heartbeat at 130 */
	expect_frame(&out[0], "707#05");
	ck_assert_int_eq(hc_co_node_tick(n, 140 * MS, out, 4), 1);
	expect_frame(&out[0], "187#35120000"); /* sampled at that moment */
	/* heartbeat off again */
	exchange(n, "607#2B17100000000000", "587#6017100000000000");
	ck_assert_int_eq(hc_co_node_tick(n, 141 * MS, out, 4), 0);
	ck_assert(hc_co_node_next_due(n) == 240 * MS);
	hc_co_node_destroy(n);

	/* a linear encoder: its own device type and 6005h, no 6001h/6002h */
	hc_co_node_factory_cfg(&nc, 8, 1);
	n = hc_co_node_create(&nc);
	hc_co_node_boot(n, 0, out, 4);
	exchange(n, "608#4000100000000000", "588#4300100096010800");
	exchange(n, "608#4005600000000000", "588#4F05600001000000");
	exchange(n, "608#4005600100000000", "588#43056001E8030000");
	exchange(n, "608#4001600000000000", "588#8001600000000206");
	exchange(n, "608#4002600000000000", "588#8002600000000206");
	hc_co_node_destroy(n);
}
END_TEST

/* The EDS written from the table says what the node answers: every [XXXX] and [XXXXsubN]
 * section's DefaultValue against an SDO upload from a node of the same config. */
static void eds_agrees(int linear)
{
	struct hc_co_node_cfg nc;
	struct hc_co_node *n;
	char *text = NULL, *line, *save = NULL;
	size_t len = 0;
	unsigned index = 0, sub = 0;
	int in_obj = 0, checked = 0;
	FILE *f = open_memstream(&text, &len);
	struct can_frame out[4];

	hc_co_node_factory_cfg(&nc, 9, linear);
	ck_assert_int_eq(hc_co_node_write_eds(f, &nc, "t.eds"), 0);
	fclose(f);
	n = hc_co_node_create(&nc);
	hc_co_node_boot(n, 0, out, 4);
	for (line = strtok_r(text, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
		if (line[0] == '[') { /* [1000], [1018sub4]; not [FileInfo] and the like */
			char tail[8] = "";
			sub = 0;
			in_obj = strspn(line + 1, "0123456789ABCDEF") == 4 &&
				 sscanf(line, "[%4x%7s", &index, tail) == 2 &&
				 (!strcmp(tail, "]") || sscanf(tail, "sub%x]", &sub) == 1);
			continue;
		}
		if (in_obj && !strncmp(line, "DefaultValue=", 13)) {
			const char *v = line + 13;
			struct can_frame in;
			struct hc_sdo_answer a;
			uint32_t want;
			if (!strncmp(v, "$NODEID+", 8))
				want = (uint32_t)strtoul(v + 8, NULL, 0) + 9;
			else if (v[0] == '0' && v[1] == 'x')
				want = (uint32_t)strtoul(v, NULL, 0);
			else
				continue; /* strings: the segmented upload test reads them */
			hc_co_sdo_upload_request(&in, 9, (uint16_t)index, (uint8_t)sub);
			ck_assert_int_eq(hc_co_node_handle(n, &in, out, 4), 1);
			ck_assert_int_eq(hc_co_sdo_parse(&out[0], &a), 0);
			ck_assert_msg(!a.aborted && a.value == want,
				      "%04Xh:%02X: node 0x%X (abort 0x%08X), EDS %s", index, sub,
				      a.value, a.abort_code, v);
			checked++;
		}
	}
	ck_assert_int_ge(checked, 24);
	hc_co_node_destroy(n);
	free(text);
}

START_TEST(node_eds_agrees_with_its_answers)
{
	eds_agrees(0);
	eds_agrees(1);
}
END_TEST

static struct hc_co_node *factory_node(int id, uint32_t res, uint32_t range)
{
	struct hc_co_node_cfg nc;
	struct hc_co_node *n;

	hc_co_node_factory_cfg(&nc, id, 0);
	nc.resolution = res;
	nc.range = range;
	n = hc_co_node_create(&nc);
	ck_assert_ptr_nonnull(n);
	return n;
}

/* Feed what arrives for ms milliseconds, sending a SYNC every 10 ms. */
static void run_syncs(struct setup *s, int ms)
{
	int64_t end = hc_clock_mono_ns() + ms * MS, next = 0;
	uint32_t sync = 0;

	while (hc_clock_mono_ns() < end) {
		struct pollfd p = {.fd = hc_can_fd(s->can), .events = POLLIN};
		struct hc_can_rx rx;
		if (hc_clock_mono_ns() >= next) {
			struct can_frame f;
			hc_co_sync_frame(&f);
			hc_canopen_sync_sent(s->co, ++sync, hc_clock_mono_ns(), 0);
			hc_can_send(s->can, &f);
			next = hc_clock_mono_ns() + 10 * MS;
		}
		hc_can_flush(s->can);
		poll(&p, 1, 5);
		while (hc_can_recv(s->can, &rx) == 1)
			hc_canopen_rx(s->co, &rx, hc_clock_mono_ns());
		hc_canopen_tick(s->co, hc_clock_mono_ns());
	}
}

START_TEST(startup_configures_factory_nodes)
{
	struct hc_can_cfg c;
	struct setup s = {0};
	struct hc_error err = {0};
	struct hc_joint_state q2, q3;
	struct hc_co_identity id;

	two_encoders(&c);
	c.enc[1].heartbeat_ms = 12;
	setup_open(&s, &c);
	s.nt.node[0] = factory_node(2, 4096, 4096);
	s.nt.node[1] = factory_node(3, 8192, 8192 * 16);
	s.nt.n = 2;
	node_thread_start(&s.nt, s.bus);
	ck_assert_msg(hc_canopen_startup(s.co, s.can, &err) == 0, "%s", err.msg);
	run_syncs(&s, 300);
	hc_canopen_joint(s.co, 0, &q2);
	hc_canopen_joint(s.co, 1, &q3);
	/* heartbeats (25 and 12 ms, from off) and TPDOs on SYNC (from a 100 ms event timer) */
	ck_assert_msg(q2.flags & HC_JS_HEARTBEAT, "q2 flags 0x%x", q2.flags);
	ck_assert_msg(q3.flags & HC_JS_HEARTBEAT, "q3 flags 0x%x", q3.flags);
	ck_assert_int_eq(q2.nmt_state, HC_NMT_OPERATIONAL);
	ck_assert_uint_gt(q2.samples, 10);
	ck_assert_uint_gt(q3.samples, 10);
	hc_canopen_identity(s.co, 0, &id);
	ck_assert_int_eq(id.read, 1);
	ck_assert_uint_eq(id.device_type, 0x00010196);
	ck_assert_uint_eq(id.product_code, 0x04060001);
	ck_assert_uint_eq(id.revision, 0x00010000);
	ck_assert_uint_eq(id.serial, 0x48430002);
	hc_canopen_identity(s.co, 1, &id);
	ck_assert_uint_eq(id.device_type, 0x00020196);
	ck_assert_int_eq(node_thread_stop(&s.nt), 0);
	s.nt.n = 0;
	hc_can_close(s.can);
	hc_canopen_destroy(s.co);
	remove_bus(s.bus);
}
END_TEST

/* The acquisition side of the loop as src/acq.c runs it: SYNC, frames, the master's own
 * frames (its NMT starts, counted per node in nmt_starts), the tick. */
static void run_cycles(struct setup *s, int ms, int *nmt_starts, uint32_t *sync)
{
	int64_t end = hc_clock_mono_ns() + ms * MS, next = 0;

	while (hc_clock_mono_ns() < end) {
		struct pollfd p = {.fd = hc_can_fd(s->can), .events = POLLIN};
		struct hc_can_rx rx;
		struct can_frame f;
		if (hc_clock_mono_ns() >= next) {
			hc_co_sync_frame(&f);
			hc_canopen_sync_sent(s->co, ++*sync, hc_clock_mono_ns(), 0);
			hc_can_send(s->can, &f);
			next = hc_clock_mono_ns() + 10 * MS;
		}
		hc_can_flush(s->can);
		poll(&p, 1, 5);
		while (hc_can_recv(s->can, &rx) == 1)
			hc_canopen_rx(s->co, &rx, hc_clock_mono_ns());
		while (hc_canopen_next_tx(s->co, &f)) {
			if (f.can_id == 0 && f.data[0] == HC_NMT_START)
				nmt_starts[f.data[1] & 0x7f]++;
			hc_can_send(s->can, &f);
		}
		hc_canopen_tick(s->co, hc_clock_mono_ns());
	}
}

/* A configured node that reboots with its makers' defaults (an NMT reset here: the emulator
 * restores its power-on values and sends its boot-up) is marked, never started from the
 * acquisition side, configured again by the reconfiguration thread over its own endpoint,
 * then started: its heartbeat and SYNC TPDOs come back. */
START_TEST(reboot_configures_the_node_again)
{
	struct hc_can_cfg c;
	struct setup s = {0};
	struct hc_error err = {0};
	struct hc_can_opts o;
	struct hc_co_reconf *r;
	struct hc_co_reconf_result res = {.rc = 1};
	struct hc_joint_state q2, q3;
	struct can_frame f;
	int starts[128] = {0}, k, got = 0;
	uint32_t sync = 0, boot = 0, v = 99;
	uint64_t samples;

	two_encoders(&c);
	c.enc[1].heartbeat_ms = 12;
	setup_open(&s, &c);
	s.nt.node[0] = factory_node(2, 4096, 4096);
	s.nt.node[1] = factory_node(3, 8192, 8192 * 16);
	s.nt.n = 2;
	node_thread_start(&s.nt, s.bus);
	ck_assert_msg(hc_canopen_startup(s.co, s.can, &err) == 0, "%s", err.msg);
	hc_can_opts_from_cfg(&o, &c);
	snprintf(o.name, sizeof(o.name), "%s", s.bus);
	r = hc_co_reconf_create(&c, &o, s.co, &err);
	ck_assert_msg(r != NULL, "%s", err.msg);
	run_cycles(&s, 300, starts, &sync);
	hc_canopen_joint(s.co, 0, &q2);
	ck_assert_msg((q2.flags & HC_JS_VALID) && (q2.flags & HC_JS_HEARTBEAT), "q2 0x%x",
		      q2.flags);
	ck_assert_int_eq(hc_canopen_reconf_pending(s.co, 0, &boot), 0);

	/* node 2 resets: boot-up, heartbeat off, TPDO on its 100 ms event timer again */
	hc_co_nmt_frame(&f, HC_NMT_RESET_NODE, 2);
	ck_assert_int_eq(hc_can_send(s.can, &f), 0);
	for (k = 0; k < 40 && !q2.boots; k++) {
		run_cycles(&s, 50, starts, &sync);
		hc_canopen_joint(s.co, 0, &q2);
	}
	ck_assert_uint_eq(q2.boots, 1);
	ck_assert_int_eq(hc_canopen_reconf_pending(s.co, 0, &boot), 1);
	ck_assert_uint_eq(boot, 1);
	ck_assert_int_eq(hc_canopen_reconf_pending(s.co, 1, NULL), 0);
	/* a pre-operational heartbeat while it waits does not start it either */
	feed(s.co, "702#7F", hc_clock_mono_ns());
	run_cycles(&s, 300, starts, &sync);
	hc_canopen_joint(s.co, 0, &q2);
	ck_assert_msg((q2.flags & HC_JS_RECONFIG) && !(q2.flags & HC_JS_VALID), "q2 0x%x",
		      q2.flags);
	ck_assert_int_eq(starts[2], 0);
	ck_assert_int_eq(hc_canopen_sdo_upload(s.co, s.can, 2, 0x1017, 0, 500, &v, NULL), 0);
	ck_assert_uint_eq(v, 0); /* its default */

	/* the reconfiguration thread: configured, read back, started */
	ck_assert_msg(hc_co_reconf_start(r, &err) == 0, "%s", err.msg);
	for (k = 0; k < 100 && !got; k++) {
		run_cycles(&s, 50, starts, &sync);
		got = hc_co_reconf_result(r, &res);
	}
	ck_assert_msg(got == 1 && res.rc == 0, "rc %d: %s", res.rc, res.msg);
	ck_assert_int_eq(res.encoder, 0);
	ck_assert_uint_eq(res.boot, 1);
	ck_assert_uint_eq(res.id.serial, 0x48430002);
	ck_assert_int_eq(hc_canopen_reconf_pending(s.co, 0, NULL), 0);
	run_cycles(&s, 300, starts, &sync);
	hc_canopen_joint(s.co, 0, &q2);
	samples = q2.samples;
	run_cycles(&s, 300, starts, &sync);
	hc_canopen_joint(s.co, 0, &q2);
	hc_canopen_joint(s.co, 1, &q3);
	ck_assert_msg((q2.flags & HC_JS_VALID) && (q2.flags & HC_JS_HEARTBEAT) &&
			  !(q2.flags & HC_JS_RECONFIG) && q2.nmt_state == HC_NMT_OPERATIONAL,
		      "q2 0x%x state %d", q2.flags, q2.nmt_state);
	ck_assert_msg(q2.samples - samples >= 10, "%llu TPDOs in 300 ms",
		      (unsigned long long)(q2.samples - samples));
	ck_assert_uint_eq(q3.boots, 0);
	ck_assert_int_eq(hc_co_reconf_result(r, &res), 0); /* one attempt, no other */
	hc_co_reconf_destroy(r);
	/* what the node holds now: the master's values, not its defaults */
	ck_assert_int_eq(hc_canopen_sdo_upload(s.co, s.can, 2, 0x1017, 0, 500, &v, NULL), 0);
	ck_assert_uint_eq(v, (uint32_t)c.enc[0].heartbeat_ms);
	ck_assert_int_eq(hc_canopen_sdo_upload(s.co, s.can, 2, 0x1800, 2, 500, &v, NULL), 0);
	ck_assert_uint_eq(v, 1);
	ck_assert_int_eq(starts[2], 0); /* the reconfiguration thread started it, not this side */
	setup_close(&s);
}
END_TEST

/* The joint's position in counts, which the emulated node 2 reports (at a SYNC, for its event
 * timer, on an SDO upload of 6004h): written by the test, read on the node thread. */
static _Atomic uint32_t q2_counts;

static void q2_at_sync(void *ctx, struct hc_co_node *n, uint32_t sync)
{
	(void)ctx;
	(void)sync;
	if (hc_co_node_id(n) == 2)
		hc_co_node_set_position(n, atomic_load(&q2_counts));
}

static void q2_sample(void *ctx, struct hc_co_node *n)
{
	q2_at_sync(ctx, n, 0);
}

/* Wait for the reconfiguration thread's next outcome, running the acquisition side. */
static int next_result(struct setup *s, struct hc_co_reconf *r, int ms, int *starts, uint32_t *sync,
		       struct hc_co_reconf_result *res)
{
	int k;

	for (k = 0; k < ms / 50; k++) {
		run_cycles(s, 50, starts, sync);
		if (hc_co_reconf_result(r, res))
			return 1;
	}
	return 0;
}

/* Review 27 finding 1: a single-turn encoder (4096 counts, limits +-140 deg) is off while its
 * joint moves from +100 to -100 deg (200 deg, the long way for the count: +1820 counts is
 * the shorter); while it waits for its configuration, frames from its defaults (here
 * garbage stepping over a whole turn) arrive. After it is configured again it reads -100 deg
 * as start-up would, not +260 deg (the old turn count) nor whole turns more. */
START_TEST(reboot_decodes_the_position_afresh)
{
	struct hc_can_cfg c;
	struct setup s = {0};
	struct hc_error err = {0};
	struct hc_can_opts o;
	struct hc_co_reconf *r;
	struct hc_co_reconf_result res = {.rc = 1};
	struct hc_joint_state q2;
	struct can_frame f;
	int starts[128] = {0}, k;
	uint32_t sync = 0;

	two_encoders(&c);
	c.n_encoders = 1;
	setup_open(&s, &c);
	atomic_store(&q2_counts, 1138); /* 100 deg */
	s.nt.node[0] = factory_node(2, 4096, 4096);
	hc_co_node_set_sampler(s.nt.node[0], q2_sample, NULL);
	s.nt.on_sync = q2_at_sync;
	s.nt.n = 1;
	node_thread_start(&s.nt, s.bus);
	ck_assert_msg(hc_canopen_startup(s.co, s.can, &err) == 0, "%s", err.msg);
	hc_can_opts_from_cfg(&o, &c);
	snprintf(o.name, sizeof(o.name), "%s", s.bus);
	r = hc_co_reconf_create(&c, &o, s.co, &err);
	ck_assert_msg(r != NULL, "%s", err.msg);
	ck_assert_msg(hc_co_reconf_start(r, &err) == 0, "%s", err.msg);
	run_cycles(&s, 300, starts, &sync);
	hc_canopen_joint(s.co, 0, &q2);
	ck_assert_msg((q2.flags & HC_JS_VALID) && fabs(q2.pos - 100 * DEG) < 0.2 * DEG,
		      "flags 0x%x pos %.3f deg", q2.flags, q2.pos / DEG);

	/* it resets (its boot-up); the joint is at -100 deg when it answers again */
	hc_co_nmt_frame(&f, HC_NMT_RESET_NODE, 2);
	atomic_store(&q2_counts, 4096 - 1138);
	ck_assert_int_eq(hc_can_send(s.can, &f), 0);
	/* frames from its defaults while it waits (fed in the batch of its boot-up) */
	for (k = 0; k < 100 && !q2.boots; k++) {
		struct hc_can_rx rx;
		struct pollfd p = {.fd = hc_can_fd(s.can), .events = POLLIN};
		poll(&p, 1, 10);
		while (hc_can_recv(s.can, &rx) == 1) {
			hc_canopen_rx(s.co, &rx, hc_clock_mono_ns());
			hc_canopen_joint(s.co, 0, &q2);
			if (q2.boots) {
				feed(s.co, "182#00000000", hc_clock_mono_ns());
				feed(s.co, "182#DC050000", hc_clock_mono_ns());
				feed(s.co, "182#B80B0000", hc_clock_mono_ns());
				feed(s.co, "182#90010000", hc_clock_mono_ns());
				break;
			}
		}
	}
	ck_assert_uint_eq(q2.boots, 1);
	hc_canopen_joint(s.co, 0, &q2);
	ck_assert_msg(!(q2.flags & HC_JS_VALID), "flags 0x%x", q2.flags);

	ck_assert_msg(next_result(&s, r, 5000, starts, &sync, &res) && res.rc == 0, "rc %d: %s",
		      res.rc, res.msg);
	run_cycles(&s, 300, starts, &sync);
	hc_canopen_joint(s.co, 0, &q2);
	ck_assert_msg((q2.flags & HC_JS_VALID) && fabs(q2.pos - -100 * DEG) < 0.2 * DEG,
		      "after the reboot: flags 0x%x pos %.3f deg, not -100", q2.flags,
		      q2.pos / DEG);
	ck_assert_msg(fabs(q2.vel) < 1e-6, "vel %g rad/s", q2.vel);
	hc_co_reconf_destroy(r);
	setup_close(&s);
}
END_TEST

/* Review 27 findings 2 and 6: a node that went silent after its boot-up (no SDO answer; 3 s
 * per transfer, asked 3 times): a stop ends the attempt in progress at once. Its
 * pre-operational heartbeat and its boot-up in one batch send it no NMT start. */
START_TEST(reconf_stop_ends_the_attempt_at_once)
{
	struct hc_can_cfg c;
	struct setup s = {0};
	struct hc_error err = {0};
	struct hc_can_opts o;
	struct hc_co_reconf *r;
	struct hc_can *watch;
	struct hc_can_rx rx;
	struct can_frame f;
	int64_t t0, took;
	int seen = 0;

	two_encoders(&c);
	c.n_encoders = 1;
	c.sdo_timeout_ms = 3000;
	setup_open(&s, &c);
	s.nt.node[0] = factory_node(2, 4096, 4096);
	s.nt.n = 1;
	node_thread_start(&s.nt, s.bus);
	ck_assert_msg(hc_canopen_startup(s.co, s.can, &err) == 0, "%s", err.msg);
	ck_assert_int_eq(node_thread_stop(&s.nt), 0); /* gone silent */
	s.nt.n = 0;

	feed(s.co, "702#7F", hc_clock_mono_ns());
	feed(s.co, "702#00", hc_clock_mono_ns());
	ck_assert_int_eq(hc_canopen_next_tx(s.co, &f), 0);
	ck_assert_int_eq(hc_canopen_reconf_pending(s.co, 0, NULL), 1);

	watch = local(s.bus, NULL, 0, 0);
	hc_can_opts_from_cfg(&o, &c);
	snprintf(o.name, sizeof(o.name), "%s", s.bus);
	r = hc_co_reconf_create(&c, &o, s.co, &err);
	ck_assert_msg(r != NULL, "%s", err.msg);
	ck_assert_msg(hc_co_reconf_start(r, &err) == 0, "%s", err.msg);
	/* the attempt is under way: its first SDO request (1000h:00) is on the bus */
	while (!seen && recv_within(watch, &rx, 2000) == 1)
		seen = rx.frame.can_id == (canid_t)HC_CO_SDO_RX(2);
	ck_assert_msg(seen, "no SDO request from the reconfiguration thread");
	usleep(100 * 1000);
	t0 = hc_clock_mono_ns();
	hc_co_reconf_destroy(r);
	took = hc_clock_mono_ns() - t0;
	ck_assert_msg(took < 1000 * MS, "destroy took %.0f ms", took / 1e6);
	hc_can_close(watch);
	hc_can_close(s.can);
	hc_canopen_destroy(s.co);
	remove_bus(s.bus);
}
END_TEST

/* Review 27 finding 3: after the reboot node 2 answers with another serial number (another
 * device on its node id): not configured, nor started, the joint stays invalid, and it is
 * tried again. */
START_TEST(reboot_as_another_device_fails)
{
	struct hc_can_cfg c;
	struct setup s = {0};
	struct hc_error err = {0};
	struct hc_can_opts o;
	struct hc_co_reconf *r;
	struct hc_co_reconf_result res = {.rc = 1};
	struct hc_co_node_cfg nc;
	struct hc_joint_state q2;
	int starts[128] = {0};
	uint32_t sync = 0, v = 99;

	two_encoders(&c);
	c.n_encoders = 1;
	setup_open(&s, &c);
	s.nt.node[0] = factory_node(2, 4096, 4096);
	s.nt.n = 1;
	node_thread_start(&s.nt, s.bus);
	ck_assert_msg(hc_canopen_startup(s.co, s.can, &err) == 0, "%s", err.msg);
	hc_can_opts_from_cfg(&o, &c);
	snprintf(o.name, sizeof(o.name), "%s", s.bus);
	r = hc_co_reconf_create(&c, &o, s.co, &err);
	ck_assert_msg(r != NULL, "%s", err.msg);
	ck_assert_msg(hc_co_reconf_start(r, &err) == 0, "%s", err.msg);
	run_cycles(&s, 200, starts, &sync);

	/* another encoder of the same model is fitted: it boots with its own serial */
	ck_assert_int_eq(node_thread_stop(&s.nt), 0);
	hc_co_node_factory_cfg(&nc, 2, 0);
	nc.resolution = nc.range = 4096;
	nc.serial = 0x48430007;
	s.nt.node[0] = hc_co_node_create(&nc);
	ck_assert_ptr_nonnull(s.nt.node[0]);
	node_thread_start(&s.nt, s.bus);

	ck_assert_msg(next_result(&s, r, 5000, starts, &sync, &res), "no outcome");
	ck_assert_int_eq(res.rc, -ENODEV);
	ck_assert_msg(strstr(res.msg, "encoder q2 (node 2) is another device now: vendor-ID "
				      "0x00000000, product code 0x04060001, serial number "
				      "0x48430007 (at start-up 0x00000000, 0x04060001, "
				      "0x48430002)"),
		      "%s", res.msg);
	ck_assert_int_eq(hc_canopen_reconf_pending(s.co, 0, NULL), 1);
	hc_canopen_joint(s.co, 0, &q2);
	ck_assert_msg(!(q2.flags & HC_JS_VALID) && (q2.flags & HC_JS_RECONFIG), "flags 0x%x",
		      q2.flags);
	/* nothing written: its heartbeat is still its default (off), and it was not started */
	ck_assert_int_eq(hc_canopen_sdo_upload(s.co, s.can, 2, 0x1017, 0, 500, &v, NULL), 0);
	ck_assert_uint_eq(v, 0);
	ck_assert_int_eq(hc_co_node_state(s.nt.node[0]), HC_NMT_PREOPERATIONAL);
	/* tried again a second later, with the same outcome */
	ck_assert_msg(next_result(&s, r, 3000, starts, &sync, &res), "not tried again");
	ck_assert_int_eq(res.rc, -ENODEV);
	hc_canopen_joint(s.co, 0, &q2);
	ck_assert_msg(!(q2.flags & HC_JS_VALID), "flags 0x%x", q2.flags);
	hc_co_reconf_destroy(r);
	setup_close(&s);
}
END_TEST

START_TEST(startup_maps_the_tpdo_when_asked)
{
	struct hc_can_cfg c;
	struct hc_error err = {0};
	struct hc_co_node_cfg nc;
	int map;

	for (map = 0; map <= 1; map++) {
		struct setup s = {0};
		two_encoders(&c);
		c.n_encoders = 1;
		c.enc[0].map_tpdo = map;
		c.enc[0].line = 12;
		setup_open(&s, &c);
		hc_co_node_factory_cfg(&nc, 2, 0);
		nc.resolution = nc.range = 4096;
		nc.n_map = 2; /* the error register first: the position at byte 1 */
		nc.map[0] = 0x10010008;
		nc.map[1] = HC_CO_MAP_POSITION;
		s.nt.node[0] = hc_co_node_create(&nc);
		s.nt.n = 1;
		node_thread_start(&s.nt, s.bus);
		if (!map) {
			ck_assert_int_eq(hc_canopen_startup(s.co, s.can, &err), -EINVAL);
			ck_assert_msg(strstr(err.msg,
					     "encoder q2 (node 2): TPDO1 maps 2 objects, the "
					     "first 0x10010008") &&
					  strstr(err.msg, "set map_tpdo = yes in [encoder q2] "
							  "(line 12)"),
				      "%s", err.msg);
		} else {
			ck_assert_msg(hc_canopen_startup(s.co, s.can, &err) == 0, "%s", err.msg);
		}
		setup_close(&s);
	}
}
END_TEST

START_TEST(startup_device_type_and_linear_step_checked)
{
	struct hc_can_cfg c;
	struct setup s = {0}, t = {0};
	struct hc_error err = {0};
	struct hc_co_node_cfg nc;

	/* the config says single-turn (multiturn = 1 at line 15); the node is multi-turn */
	two_encoders(&c);
	c.n_encoders = 1;
	c.enc[0].line_multiturn = 15;
	setup_open(&s, &c);
	s.nt.node[0] = node(2, 4096, 4096 * 16, 20);
	s.nt.n = 1;
	node_thread_start(&s.nt, s.bus);
	ck_assert_int_eq(hc_canopen_startup(s.co, s.can, &err), -EINVAL);
	ck_assert_msg(strstr(err.msg, "encoder q2 (node 2): device type 1000h = 0x00020196 (CiA "
				      "406 multi-turn absolute rotary encoder), but the config "
				      "(line 15) describes a single-turn rotary encoder"),
		      "%s", err.msg);
	setup_close(&s);

	/* a linear encoder: 6005h:01 = 500 nm, the config says 1e6 counts per metre */
	two_encoders(&c);
	c.n_encoders = 1;
	c.enc[0].prismatic = 1;
	c.enc[0].counts_per_unit = 1e6;
	c.enc[0].multiturn = 0;
	c.enc[0].range = 0;
	c.enc[0].line_scale = 31;
	memset(&err, 0, sizeof(err));
	setup_open(&t, &c);
	hc_co_node_factory_cfg(&nc, 2, 1);
	nc.step_nm = 500;
	t.nt.node[0] = hc_co_node_create(&nc);
	t.nt.n = 1;
	node_thread_start(&t.nt, t.bus);
	ck_assert_int_eq(hc_canopen_startup(t.co, t.can, &err), -EINVAL);
	ck_assert_msg(strstr(err.msg, "encoder q2 (node 2): measuring step 6005h:01 = 500 nm "
				      "(2000000 counts per metre), but the config (line 31) says "
				      "counts_per_m = 1000000 (a step of 1000 nm)"),
		      "%s", err.msg);
	setup_close(&t);
}
END_TEST

START_TEST(startup_refusal_named)
{
	struct hc_can_cfg c;
	struct setup s = {0};
	struct hc_error err = {0};
	struct hc_co_node_cfg nc;

	/* a PLC started the node and the master does not send NMT: the PDO cannot change */
	two_encoders(&c);
	c.n_encoders = 1;
	c.nmt_start = 0;
	setup_open(&s, &c);
	hc_co_node_factory_cfg(&nc, 2, 0);
	nc.resolution = nc.range = 4096;
	nc.autostart = 1;
	s.nt.node[0] = hc_co_node_create(&nc);
	s.nt.n = 1;
	node_thread_start(&s.nt, s.bus);
	ck_assert_int_eq(hc_canopen_startup(s.co, s.can, &err), -EPROTO);
	ck_assert_msg(strstr(err.msg, "encoder q2 (node 2): SDO download of 1800h:01 (TPDO1 "
				      "COB-ID) = 0x80000182 aborted, code 0x08000022: data cannot "
				      "be transferred or stored to the application because of the "
				      "present device state"),
		      "%s", err.msg);
	setup_close(&s);
	/* configure = no: the same node passes the checks alone */
	memset(&s, 0, sizeof(s));
	memset(&err, 0, sizeof(err));
	c.enc[0].configure = 0;
	setup_open(&s, &c);
	nc.tpdo_type = 1;
	s.nt.node[0] = hc_co_node_create(&nc);
	s.nt.n = 1;
	node_thread_start(&s.nt, s.bus);
	ck_assert_msg(hc_canopen_startup(s.co, s.can, &err) == 0, "%s", err.msg);
	setup_close(&s);
}
END_TEST

/* ---- config ---- */

static const char *conf = "[robot]\n"		    /* 1 */
			  "name = scara1\n"	    /* 2 */
			  "kinematics = scara\n"    /* 3 */
			  "l2_m = 0.30\n"	    /* 4 */
			  "l3_m = 0.20\n"	    /* 5 */
			  "[joint q2]\n"	    /* 6 */
			  "min_deg = -140\n"	    /* 7 */
			  "max_deg = 140\n"	    /* 8 */
			  "[can]\n"		    /* 9 */
			  "interface = can0\n"	    /* 10 */
			  "sync_period_ms = 2\n"    /* 11 */
			  "[encoder q2]\n"	    /* 12 */
			  "node_id = 2\n"	    /* 13 */
			  "counts_per_rev = 4096\n" /* 14 */
			  "offset_deg = -12.5\n"    /* 15 */
			  "[encoder q1]\n"	    /* 16 */
			  "can_id = 0x1a0\n"	    /* 17 */
			  "width_bits = 24\n"	    /* 18 */
			  "endian = big\n"	    /* 19 */
			  "signed = yes\n"	    /* 20 */
			  "counts_per_m = 1e5\n"    /* 21 */
			  "direction = -1\n";	    /* 22 */

static int parse_conf(const char *text, struct hc_can_cfg *c, struct hc_error *err)
{
	struct hc_robot r;
	struct hc_planner_cfg p;
	struct hc_ini *ini;
	int rc;

	hc_error_clear(err);
	ini = hc_ini_parse("t.conf", text, strlen(text), err);
	if (!ini)
		return err->code ? err->code : -EINVAL;
	rc = hc_robot_parse(ini, &r, &p, err);
	ck_assert_msg(rc == 0, "%s", err->msg);
	rc = hc_can_cfg_parse(ini, &r, c, err);
	if (rc == 0)
		rc = hc_ini_check_all_used(ini, err);
	hc_ini_destroy(ini);
	return rc;
}

static char *edit(const char *from, const char *to)
{
	const char *at = strstr(conf, from);
	char *out;

	ck_assert_ptr_nonnull(at);
	out = malloc(strlen(conf) + strlen(to) + 1);
	memcpy(out, conf, (size_t)(at - conf));
	strcpy(out + (at - conf), to);
	strcat(out, at + strlen(from));
	return out;
}

static void expect_error(const char *from, const char *to, const char *needle)
{
	struct hc_can_cfg c;
	struct hc_error err;
	char *t = edit(from, to);
	int rc = parse_conf(t, &c, &err);

	ck_assert_int_lt(rc, 0);
	ck_assert_msg(strstr(err.msg, needle) != NULL, "error '%s' lacks '%s'", err.msg, needle);
	free(t);
}

START_TEST(config_parses)
{
	struct hc_can_cfg c;
	struct hc_error err;
	const struct hc_encoder_cfg *e;

	ck_assert_msg(parse_conf(conf, &c, &err) == 0, "%s", err.msg);
	ck_assert_int_eq(c.present, 1);
	ck_assert_int_eq(c.backend, HC_CAN_SOCKETCAN);
	ck_assert_str_eq(c.interface, "can0");
	ck_assert_double_eq(c.sync_period_ms, 2);
	ck_assert_int_eq(c.heartbeat_timeout_ms, 100);
	ck_assert_int_eq(c.n_encoders, 2);
	e = &c.enc[0];
	ck_assert_str_eq(e->joint, "q2");
	ck_assert_int_eq(e->joint_index, HC_Q2);
	ck_assert_int_eq(e->kind, HC_ENC_CANOPEN);
	ck_assert_uint_eq(e->map.can_id, 0x182);
	ck_assert_int_eq(e->map.width_bits, 32);
	ck_assert_uint_eq(e->range, 4096);
	ck_assert_double_eq_tol(e->offset, -12.5 * DEG, 1e-15);
	ck_assert_double_eq_tol(e->max, 140 * DEG, 1e-15);
	ck_assert_int_eq(e->line, 12);
	/* the start-up's defaults, and the lines its messages name */
	ck_assert_int_eq(e->check_sdo, 1);
	ck_assert_int_eq(e->configure, 1);
	ck_assert_int_eq(e->heartbeat_ms, 25);
	ck_assert_int_eq(e->map_tpdo, 0);
	ck_assert_int_eq(e->line_node, 13);
	ck_assert_int_eq(e->line_scale, 14);
	ck_assert_int_eq(e->line_multiturn, 14);
	ck_assert_int_eq(e->line_heartbeat, 12);
	e = &c.enc[1];
	ck_assert_int_eq(e->line_scale, 21);
	ck_assert_int_eq(e->kind, HC_ENC_RAW);
	ck_assert_int_eq(e->prismatic, 1);
	ck_assert_uint_eq(e->map.can_id, 0x1a0);
	ck_assert_int_eq(e->map.big_endian, 1);
	ck_assert_int_eq(e->map.is_signed, 1);
	ck_assert_int_eq(e->direction, -1);
	ck_assert_uint_eq(e->range, 0);
	ck_assert_int_eq(e->check_sdo, 0);
	{
		struct hc_can_opts o;
		hc_can_opts_from_cfg(&o, &c);
		ck_assert_int_eq(o.backend, HC_CAN_SOCKETCAN);
		ck_assert_str_eq(o.name, "can0");
		ck_assert_int_eq(o.rcvbuf, 262144);
		ck_assert_uint_eq(o.err_mask, CAN_ERR_MASK);
	}
}
END_TEST

START_TEST(config_local_backend)
{
	struct hc_can_cfg c;
	struct hc_error err;
	char *t = edit("interface = can0", "backend = local\nbus = /run/headcal/bus");

	ck_assert_msg(parse_conf(t, &c, &err) == 0, "%s", err.msg);
	ck_assert_int_eq(c.backend, HC_CAN_LOCAL);
	ck_assert_str_eq(c.bus, "/run/headcal/bus");
	free(t);
}
END_TEST

START_TEST(config_errors_name_file_and_line)
{
	/* the configuring keys: CANopen only, the heartbeat inside its timeout */
	expect_error("signed = yes\n", "signed = yes\nconfigure = no\n",
		     "t.conf:21: [encoder q1] configure is for a CANopen encoder (node_id)");
	expect_error("node_id = 2\n", "node_id = 2\nheartbeat_ms = 100\n",
		     "t.conf:14: [encoder q2] heartbeat_ms = 100 is not below "
		     "heartbeat_timeout_ms = 100");
	expect_error("node_id = 2\n", "node_id = 2\nmap_tpdo = maybe\n", "t.conf:14:");
	expect_error("interface = can0\n", "", "t.conf:9: [can] missing 'interface'");
	expect_error("interface = can0", "backend = local",
		     "t.conf:10: [can] backend = local needs 'bus'");
	expect_error("interface = can0", "interface = can0\nbus = /tmp/b",
		     "t.conf:11: [can] bus is for backend = local");
	expect_error("sync_period_ms = 2", "sync_period_ms = 0.01",
		     "t.conf:11: [can] sync_period_ms = 0.01: below 0.1 ms");
	expect_error("sync_period_ms = 2", "sync_period_ms = 2\nbitrate = 1000000",
		     "t.conf:12: [can] unknown key 'bitrate'");
	expect_error("node_id = 2", "node_id = 2\ncan_id = 0x182",
		     "t.conf:14: [encoder q2]: give node_id (a CANopen encoder) or can_id (a raw "
		     "mapping), not both");
	expect_error("node_id = 2\n", "", "t.conf:12: [encoder q2]: give node_id");
	expect_error("node_id = 2", "node_id = 128",
		     "t.conf:13: [encoder q2] node_id = 128 is "
		     "out of range [1, 127]");
	expect_error("node_id = 2", "node_id = 2\nwidth_bits = 16",
		     "t.conf:14: [encoder q2] width_bits belongs to a raw mapping");
	expect_error("[encoder q2]", "[encoder q7]",
		     "t.conf:12: [encoder q7]: the robot has no joint 'q7' (its joints: q1 q2 q3 "
		     "q4)");
	expect_error("counts_per_rev = 4096", "counts_per_m = 4096",
		     "t.conf:14: [encoder q2] counts_per_m is for linear encoders; joint q2 is "
		     "revolute");
	expect_error("counts_per_rev = 4096\n", "",
		     "t.conf:12: [encoder q2] missing required key 'counts_per_rev'");
	expect_error("counts_per_rev = 4096", "counts_per_rev = 4096.5",
		     "t.conf:14: [encoder q2] counts_per_rev = 4096.5 is not a whole number");
	expect_error("counts_per_rev = 4096", "counts_per_rev = 4096\nmultiturn = 2000000",
		     "t.conf:15: [encoder q2] counts_per_rev * multiturn = 8192000000 exceeds");
	expect_error("counts_per_m = 1e5", "counts_per_m = 1e5\nmultiturn = 2",
		     "t.conf:22: [encoder q1] multiturn is for rotary encoders; joint q1 is "
		     "prismatic");
	expect_error("direction = -1", "direction = 0",
		     "t.conf:22: [encoder q1] direction must be 1 or -1");
	expect_error("width_bits = 24", "width_bits = 24\nbyte_offset = 6",
		     "t.conf:18: [encoder q1] byte_offset 6 + width_bits 24 runs past");
	expect_error("can_id = 0x1a0", "can_id = 0x1a0\nextended = no\ncan_id = 1",
		     "t.conf:19: [encoder q1] key 'can_id' given twice (first at line 17");
	expect_error("can_id = 0x1a0", "can_id = 0x12345\nextended = no",
		     "t.conf:17: [encoder q1] can_id = 0x12345 does not fit 11 bits");
	expect_error("can_id = 0x1a0", "can_id = 0x182",
		     "t.conf:17: [encoder q1]: CAN id 0x182 is already used by [encoder q2] (line "
		     "12)");
	expect_error("[encoder q1]\ncan_id = 0x1a0\nwidth_bits = 24\nendian = big\nsigned = "
		     "yes\ncounts_per_m = 1e5\ndirection = -1\n",
		     "[encoder q3]\nnode_id = 2\ncounts_per_rev = 4096\n",
		     "t.conf:17: [encoder q3] node_id = 2 is already used by [encoder q2] (line "
		     "12)");
	expect_error("endian = big", "endian = middle",
		     "t.conf:19: [encoder q1] endian: 'middle' is not one of little|big");
}
END_TEST

START_TEST(config_raw_range_must_fit_width)
{
	struct hc_can_cfg c;
	struct hc_error err;
	char *t = edit("[encoder q1]\ncan_id = 0x1a0\nwidth_bits = 24\nendian = big\nsigned = "
		       "yes\ncounts_per_m = 1e5\ndirection = -1\n",
		       "[encoder q3]\ncan_id = 0x1a0\nwidth_bits = 12\ncounts_per_rev = 8192\n");

	ck_assert_int_lt(parse_conf(t, &c, &err), 0);
	ck_assert_msg(strstr(err.msg, "t.conf:18: [encoder q3] counts_per_rev * multiturn = 8192 "
				      "does not fit width_bits = 12"),
		      "%s", err.msg);
	free(t);
}
END_TEST

START_TEST(config_encoder_without_can)
{
	struct hc_can_cfg c;
	struct hc_error err;
	char *t = edit("[can]\ninterface = can0\nsync_period_ms = 2\n", "");

	ck_assert_int_lt(parse_conf(t, &c, &err), 0);
	ck_assert_msg(strstr(err.msg, "t.conf:9: [encoder q2] needs a [can] section"), "%s",
		      err.msg);
	free(t);
}
END_TEST

/* examples/can.conf.example, after a robot section, is a valid config. */
START_TEST(config_example_parses)
{
	const char *top = getenv("HEADCAL_SOURCE_DIR");
	const char *robot = "[robot]\nname = scara1\nkinematics = scara\nl2_m = 0.3\nl3_m = 0.2\n"
			    "[joint q1]\nmin_m = 0\nmax_m = 0.3\n";
	char path[4096], *text;
	struct hc_can_cfg c;
	struct hc_error err;
	FILE *f;
	long n;

	ck_assert_ptr_nonnull(top);
	snprintf(path, sizeof(path), "%s/examples/can.conf.example", top);
	f = fopen(path, "r");
	ck_assert_ptr_nonnull(f);
	fseek(f, 0, SEEK_END);
	n = ftell(f);
	rewind(f);
	text = calloc(1, strlen(robot) + (size_t)n + 1);
	strcpy(text, robot);
	ck_assert_int_eq(fread(text + strlen(robot), 1, (size_t)n, f), n);
	fclose(f);
	ck_assert_msg(parse_conf(text, &c, &err) == 0, "%s", err.msg);
	ck_assert_int_eq(c.n_encoders, 3);
	ck_assert_uint_eq(c.enc[0].range, 131072ull * 4096);
	ck_assert_int_eq(c.enc[1].direction, -1);
	ck_assert_int_eq(c.enc[2].kind, HC_ENC_RAW);
	ck_assert_double_eq_tol(c.enc[2].offset, 0.125, 1e-15);
	free(text);
}
END_TEST

static Suite *suite(void)
{
	Suite *s = suite_create("canopen");
	TCase *t = tcase_create("master");
	TCase *b = tcase_create("bus");
	TCase *cfg = tcase_create("config");

	tcase_add_test(t, recorded_session);
	tcase_add_test(t, node_emulator_frames);
	tcase_add_test(t, node_object_dictionary);
	tcase_add_test(t, node_heartbeat_and_event_timer);
	tcase_add_test(t, node_eds_agrees_with_its_answers);
	tcase_add_test(b, local_bus_semantics);
	tcase_add_test(b, reboot_after_startup_restarts_node);
	tcase_add_test(b, startup_checks_and_starts);
	tcase_add_test(b, startup_resolution_mismatch_named);
	tcase_add_test(b, startup_range_mismatch_named);
	tcase_add_test(b, startup_silent_node_times_out);
	tcase_add_test(b, sdo_abort_code_named);
	tcase_add_test(b, startup_configures_factory_nodes);
	tcase_add_test(b, reboot_configures_the_node_again);
	tcase_add_test(b, reboot_decodes_the_position_afresh);
	tcase_add_test(b, reconf_stop_ends_the_attempt_at_once);
	tcase_add_test(b, reboot_as_another_device_fails);
	tcase_add_test(b, startup_maps_the_tpdo_when_asked);
	tcase_add_test(b, startup_device_type_and_linear_step_checked);
	tcase_add_test(b, startup_refusal_named);
	tcase_set_timeout(b, 30);
	tcase_add_test(cfg, config_parses);
	tcase_add_test(cfg, config_local_backend);
	tcase_add_test(cfg, config_example_parses);
	tcase_add_test(cfg, config_errors_name_file_and_line);
	tcase_add_test(cfg, config_raw_range_must_fit_width);
	tcase_add_test(cfg, config_encoder_without_can);
	suite_add_tcase(s, t);
	suite_add_tcase(s, b);
	suite_add_tcase(s, cfg);
	return s;
}

int main(void)
{
	return harness_run_suite(suite());
}
