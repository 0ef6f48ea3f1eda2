/* The CAN layer and the CANopen master on the real kernel CAN stack (vcan0, vcan1), run by
 * tests/vcan/run-in-vm. Peers are other sockets and another process (can_node); interface
 * changes go through ip(8), queues through tc(8). Usage: vcan_can_test PATH-TO-can_node.
 * CK_RUN_CASE=layer|master|enobufs selects a part. */
#include <check.h>
#include "../harness_suite.h"
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <linux/can/error.h>

#include "hc_acq.h"
#include "hc_can.h"
#include "hc_canopen.h"

#define MS  1000000LL
#define DEG (M_PI / 180.0)

static const char *node_prog;

static int64_t mono(void)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

static int64_t real_ns(void)
{
	struct timespec t;

	clock_gettime(CLOCK_REALTIME, &t);
	return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

static void sh(const char *cmd)
{
	int rc = system(cmd);

	ck_assert_msg(rc == 0, "'%s' exited with %d", cmd, rc);
}

static struct hc_can *open_if(const char *ifname, const struct can_filter *f, int n,
			      can_err_mask_t em, int rcvbuf)
{
	struct hc_can_opts o = {.backend = HC_CAN_SOCKETCAN, .err_mask = em, .rcvbuf = rcvbuf};
	struct hc_error err = {0};
	struct hc_can *c;

	snprintf(o.name, sizeof(o.name), "%s", ifname);
	c = hc_can_open(&o, f, n, &err);
	ck_assert_msg(c != NULL, "%s", err.msg);
	return c;
}

/* Next frame within timeout_ms (poll, then read): 1, or 0 on timeout; other results of
 * hc_can_recv (-ENETDOWN) are returned as they are. */
static int recv_wait(struct hc_can *c, struct hc_can_rx *rx, int timeout_ms)
{
	int64_t deadline = mono() + timeout_ms * MS;

	for (;;) {
		struct pollfd p = {.fd = hc_can_fd(c), .events = POLLIN};
		int64_t left = (deadline - mono()) / MS;
		int rc = hc_can_recv(c, rx);
		if (rc != 0)
			return rc;
		if (left <= 0)
			return 0;
		poll(&p, p.fd >= 0 ? 1 : 0, (int)(left < 200 ? left : 200));
	}
}

static struct can_frame data_frame(canid_t id, uint8_t tag)
{
	struct can_frame f = {.can_id = id, .can_dlc = 4, .data = {tag, 2, 3, 4}};
	return f;
}

static void send_all(struct hc_can *c, const struct can_frame *f)
{
	int64_t deadline = mono() + 30000 * MS;

	ck_assert_int_eq(hc_can_send(c, f), 0);
	while (hc_can_flush(c) > 0 && mono() < deadline) {
		struct pollfd p = {.fd = hc_can_fd(c), .events = POLLOUT};
		poll(&p, 1, 10);
	}
	ck_assert_int_eq(hc_can_flush(c), 0);
}

START_TEST(kernel_filters_and_timestamps)
{
	struct can_filter f = {.can_id = 0x182,
			       .can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG};
	struct hc_can *a = open_if("vcan0", &f, 1, 0, 0);
	struct hc_can *b = open_if("vcan0", NULL, 0, 0, 0);
	struct can_frame fr;
	struct hc_can_rx rx;
	struct hc_can_stats st;
	int64_t before = real_ns();

	fr = data_frame(0x183, 1);
	send_all(b, &fr);
	fr = data_frame(0x182 | CAN_EFF_FLAG, 2);
	send_all(b, &fr);
	fr = data_frame(0x182, 3);
	send_all(b, &fr);
	fr = data_frame(0x182, 0xee); /* end marker */
	send_all(b, &fr);
	ck_assert_int_eq(recv_wait(a, &rx, 30000), 1);
	ck_assert_uint_eq(rx.frame.can_id, 0x182);
	ck_assert_int_eq(rx.frame.data[0], 3); /* 0x183 and the 29-bit 0x182 were filtered */
	ck_assert(rx.flags & HC_CAN_RX_KERNTS);
	{
		int64_t ts = (int64_t)rx.ts.tv_sec * 1000000000LL + rx.ts.tv_nsec;
		ck_assert(ts >= before && ts <= real_ns());
	}
	ck_assert_int_eq(recv_wait(a, &rx, 30000), 1);
	ck_assert_int_eq(rx.frame.data[0], 0xee);
	hc_can_get_stats(a, &st);
	ck_assert_uint_eq(st.rx_frames, 2);
	ck_assert_uint_eq(st.rx_drops, 0);
	hc_can_close(a);
	hc_can_close(b);
}
END_TEST

START_TEST(error_frames_reported)
{
	struct hc_can *a = open_if("vcan0", NULL, 0, CAN_ERR_MASK, 0);
	struct hc_can *quiet = open_if("vcan0", NULL, 0, 0, 0);
	struct hc_can *inj = open_if("vcan0", NULL, 0, 0, 0);
	struct can_frame busoff = {.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF, .can_dlc = CAN_ERR_DLC};
	struct can_frame ctrl = {.can_id = CAN_ERR_FLAG | CAN_ERR_CRTL | CAN_ERR_CNT,
				 .can_dlc = CAN_ERR_DLC,
				 .data = {0, CAN_ERR_CRTL_RX_PASSIVE, 0, 0, 0, 0, 12, 130}};
	struct can_frame end = data_frame(0x100, 0xee);
	struct hc_can_rx rx;
	struct hc_can_stats st;
	struct hc_can_err e;
	char buf[256];

	/* vcan carries what a raw socket sends, CAN_ERR_FLAG frames included: that stands in
	 * for a controller's error reports, which vcan cannot produce itself */
	send_all(inj, &busoff);
	send_all(inj, &ctrl);
	send_all(inj, &end);
	ck_assert_int_eq(recv_wait(a, &rx, 30000), 1);
	ck_assert(rx.flags & HC_CAN_RX_ERR);
	ck_assert_int_eq(hc_can_err_decode(&rx.frame, &e), 0);
	ck_assert_ptr_nonnull(strstr(hc_can_err_describe(&e, buf, sizeof(buf)), "bus-off"));
	ck_assert_int_eq(recv_wait(a, &rx, 30000), 1);
	ck_assert_int_eq(hc_can_err_decode(&rx.frame, &e), 0);
	hc_can_err_describe(&e, buf, sizeof(buf));
	ck_assert_msg(strstr(buf, "rx error passive") && strstr(buf, "tx 12 rx 130"), "%s", buf);
	ck_assert_int_eq(recv_wait(a, &rx, 30000), 1);
	ck_assert_int_eq(rx.frame.data[0], 0xee);
	hc_can_get_stats(a, &st);
	ck_assert_uint_eq(st.rx_err_frames, 2);
	ck_assert_uint_eq(st.bus_off, 1);
	ck_assert_uint_eq(st.ctrl_errors, 1);
	/* a socket without an error mask sees only the data frame */
	ck_assert_int_eq(recv_wait(quiet, &rx, 30000), 1);
	ck_assert_int_eq(rx.frame.data[0], 0xee);
	hc_can_close(a);
	hc_can_close(quiet);
	hc_can_close(inj);
}
END_TEST

START_TEST(drops_counted)
{
	struct hc_can *a = open_if("vcan0", NULL, 0, 0, 1); /* the kernel's smallest buffer */
	struct hc_can *b = open_if("vcan0", NULL, 0, 0, 0);
	struct hc_can_rx rx;
	struct hc_can_stats st;
	const int n = 1000;
	int i, got = 0;
	struct can_frame f;

	for (i = 0; i < n; i++) {
		f = data_frame(0x200, (uint8_t)i);
		send_all(b, &f);
	}
	while (hc_can_recv(a, &rx) == 1)
		got++;
	/* the drop count rides on the next frame queued: send one and read it */
	f = data_frame(0x201, 0xee);
	send_all(b, &f);
	ck_assert_int_eq(recv_wait(a, &rx, 30000), 1);
	ck_assert_uint_eq(rx.frame.can_id, 0x201);
	hc_can_get_stats(a, &st);
	ck_assert_msg(st.rx_drops > 0, "no drop with a minimal receive buffer (%d read)", got);
	ck_assert_msg(got + (int)st.rx_drops == n, "read %d + dropped %llu != sent %d", got,
		      (unsigned long long)st.rx_drops, n);
	hc_can_close(a);
	hc_can_close(b);
}
END_TEST

START_TEST(interface_down_up_survived)
{
	struct hc_can *a = open_if("vcan0", NULL, 0, 0, 0);
	struct hc_can *b;
	struct hc_can_rx rx;
	struct hc_can_stats st;
	struct can_frame f = data_frame(0x300, 1);
	int rc;

	sh("ip link set vcan0 down");
	rc = recv_wait(a, &rx, 30000);
	ck_assert_int_eq(rc, -ENETDOWN);
	ck_assert_int_eq(hc_can_send(a, &f), -ENETDOWN);
	hc_can_get_stats(a, &st);
	ck_assert_int_eq(st.up, 0);
	ck_assert_uint_ge(st.link_down, 1);
	ck_assert_uint_ge(st.tx_dropped, 1);
	sh("ip link set vcan0 up");
	b = open_if("vcan0", NULL, 0, 0, 0);
	f = data_frame(0x300, 2);
	send_all(b, &f);
	ck_assert_int_eq(recv_wait(a, &rx, 30000), 1); /* the same socket, working again */
	ck_assert_int_eq(rx.frame.data[0], 2);
	f = data_frame(0x301, 3);
	ck_assert_int_eq(hc_can_send(a, &f), 0);
	ck_assert_int_eq(recv_wait(b, &rx, 30000), 1);
	ck_assert_uint_eq(rx.frame.can_id, 0x301);
	hc_can_get_stats(a, &st);
	ck_assert_int_eq(st.up, 1);
	ck_assert_uint_eq(st.reopens, 0);
	hc_can_close(a);
	hc_can_close(b);
}
END_TEST

START_TEST(interface_removed_and_recreated)
{
	struct hc_can *a = open_if("vcan1", NULL, 0, 0, 0);
	struct hc_can *b;
	struct hc_can_rx rx;
	struct hc_can_stats st;
	struct can_frame f = data_frame(0x310, 7);
	int64_t deadline;

	sh("ip link del vcan1");
	ck_assert_int_eq(recv_wait(a, &rx, 30000), -ENETDOWN);
	ck_assert_int_eq(hc_can_fd(a), -1); /* closed; reopened from recv/send later */
	sh("ip link add vcan1 type vcan && ip link set vcan1 txqueuelen 1000 up");
	deadline = mono() + 60000 * MS;
	do {
		recv_wait(a, &rx, 100);
		hc_can_get_stats(a, &st);
	} while (st.reopens == 0 && mono() < deadline);
	ck_assert_uint_eq(st.reopens, 1);
	b = open_if("vcan1", NULL, 0, 0, 0);
	send_all(b, &f);
	ck_assert_int_eq(recv_wait(a, &rx, 30000), 1);
	ck_assert_int_eq(rx.frame.data[0], 7);
	hc_can_close(a);
	hc_can_close(b);
}
END_TEST

/* A raw (non-CANopen) linear encoder driven by can-utils' cansend: an independent peer. */
START_TEST(raw_encoder_from_cansend)
{
	struct hc_can_cfg c;
	struct hc_error err = {0};
	struct hc_canopen *co;
	struct hc_can *a;
	struct can_filter f[4];
	struct hc_can_rx rx;
	struct hc_joint_state j;
	static const struct {
		const char *cmd;
		int64_t counts;
	} steps[] = {
	    {"cansend vcan0 1A0#AA55FFFFFE", -2}, /* bytes 2..4 big-endian, signed */
	    {"cansend vcan0 1A0#AA55012345", 0x012345},
	    {"cansend vcan0 1A0#AA55800000", -8388608},
	};
	size_t i;
	int n;

	memset(&c, 0, sizeof(c));
	c.present = 1;
	c.n_encoders = 1;
	c.heartbeat_timeout_ms = 1000;
	hc_encoder_canopen_defaults(&c.enc[0], "q1", 1, 1, 1);
	c.enc[0].kind = HC_ENC_RAW;
	c.enc[0].prismatic = 1;
	c.enc[0].counts_per_unit = 200000; /* 5 um */
	c.enc[0].offset = 0.125;
	c.enc[0].range = 0;
	c.enc[0].map = (struct hc_raw_map){
	    .can_id = 0x1a0, .byte_offset = 2, .width_bits = 24, .big_endian = 1, .is_signed = 1};
	co = hc_canopen_create(&c, &err);
	ck_assert_msg(co != NULL, "%s", err.msg);
	n = hc_canopen_filters(co, f, 4);
	ck_assert_int_eq(n, 1);
	a = open_if("vcan0", f, n, 0, 0);
	for (i = 0; i < sizeof(steps) / sizeof(steps[0]); i++) {
		sh(steps[i].cmd);
		ck_assert_int_eq(recv_wait(a, &rx, 30000), 1);
		ck_assert_int_eq(hc_canopen_rx(co, &rx, mono()), 0);
		hc_canopen_joint(co, 0, &j);
		ck_assert_int_eq(j.raw, steps[i].counts);
		ck_assert_double_eq_tol(j.pos, steps[i].counts / 200000.0 + 0.125, 1e-15);
	}
	hc_can_close(a);
	hc_canopen_destroy(co);
}
END_TEST

/* ---- the master against can_node in another process ---- */

struct proc {
	pid_t pid;
};

static struct proc spawn_node(const char *const *args)
{
	int p[2];
	struct proc pr;
	char line[64] = "";
	FILE *in;

	ck_assert_int_eq(pipe(p), 0);
	pr.pid = fork();
	ck_assert_int_ge(pr.pid, 0);
	if (pr.pid == 0) {
		const char *argv[32];
		int i = 0;
		argv[i++] = node_prog;
		while (*args && i < 31)
			argv[i++] = *args++;
		argv[i] = NULL;
		dup2(p[1], 1);
		close(p[0]);
		execv(node_prog, (char *const *)argv);
		_exit(127);
	}
	close(p[1]);
	in = fdopen(p[0], "r");
	ck_assert_msg(fgets(line, sizeof(line), in) && !strncmp(line, "READY", 5),
		      "can_node did not start ('%s')", line);
	fclose(in); /* the node writes nothing more */
	return pr;
}

static void stop_node(struct proc *pr)
{
	int st;

	kill(pr->pid, SIGTERM);
	ck_assert_int_eq(waitpid(pr->pid, &st, 0), pr->pid);
	ck_assert_msg(WIFEXITED(st) && WEXITSTATUS(st) == 0, "can_node status 0x%x", st);
}

static void vcan_cfg(struct hc_can_cfg *c, int hb_ms)
{
	memset(c, 0, sizeof(*c));
	c->present = 1;
	c->backend = HC_CAN_SOCKETCAN;
	snprintf(c->interface, sizeof(c->interface), "vcan0");
	c->sync_period_ms = 10;
	c->heartbeat_timeout_ms = hb_ms;
	c->sdo_timeout_ms = 10000; /* a slow VM */
	c->nmt_start = 1;
	c->rcvbuf = 1 << 20;
	c->n_encoders = 2;
	hc_encoder_canopen_defaults(&c->enc[0], "q2", 2, 4096, 1);
	c->enc[0].joint_index = 1;
	c->enc[0].min = -140 * DEG;
	c->enc[0].max = 140 * DEG;
	c->enc[0].heartbeat_timeout_ms = hb_ms;
	hc_encoder_canopen_defaults(&c->enc[1], "q3", 3, 8192, 16);
	c->enc[1].joint_index = 2;
	c->enc[1].direction = -1;
	c->enc[1].heartbeat_timeout_ms = hb_ms;
	/* start-up writes 1017h: the 50 ms can_node is started with (--hb 50) */
	c->enc[0].heartbeat_ms = c->enc[1].heartbeat_ms = 50;
}

struct master {
	struct hc_canopen *co;
	struct hc_can *can;
	struct hc_acq *acq;
};

static int master_open(struct master *m, const struct hc_can_cfg *c, struct hc_error *err)
{
	struct can_filter f[32];
	int n;
	struct hc_can_opts o = {
	    .backend = HC_CAN_SOCKETCAN, .err_mask = CAN_ERR_MASK, .rcvbuf = c->rcvbuf};

	m->co = hc_canopen_create(c, err);
	ck_assert_msg(m->co != NULL, "%s", err->msg);
	n = hc_canopen_filters(m->co, f, 32);
	snprintf(o.name, sizeof(o.name), "%s", c->interface);
	m->can = hc_can_open(&o, f, n, err);
	ck_assert_msg(m->can != NULL, "%s", err->msg);
	return hc_canopen_startup(m->co, m->can, err);
}

static void master_run(struct master *m, const struct hc_can_cfg *c)
{
	struct hc_acq_cfg a;
	struct hc_error err = {0};
	struct hc_acq_rt rt;

	hc_acq_cfg_from_can(&a, c);
	a.rt_priority = 0;
	a.lock_memory = 0;
	m->acq = hc_acq_create(&a, m->can, m->co, &err);
	ck_assert_msg(m->acq != NULL, "%s", err.msg);
	ck_assert_msg(hc_acq_start(m->acq, &rt, &err) == 0, "%s", err.msg);
}

static void master_close(struct master *m)
{
	hc_acq_destroy(m->acq);
	hc_can_close(m->can);
	hc_canopen_destroy(m->co);
}

static int next_snapshot(struct master *m, struct hc_acq_snapshot *s)
{
	struct pollfd p = {.fd = hc_acq_eventfd(m->acq), .events = POLLIN};
	uint64_t v;

	if (poll(&p, 1, 10000) != 1 || read(p.fd, &v, sizeof(v)) != sizeof(v))
		return -ETIMEDOUT;
	return hc_acq_snapshot(m->acq, s);
}

START_TEST(positions_exact_from_another_process)
{
	const char *args[] = {"--if",	"vcan0",
			      "--hb",	"50",
			      "--rt",	"10",
			      "--node", "2:4096:4096:1000:3",
			      "--node", "3:8192:131072:50000:101",
			      NULL};
	struct proc node = spawn_node(args);
	struct hc_can_cfg c;
	struct master m = {0};
	struct hc_error err = {0};
	struct hc_acq_snapshot s;
	int exact[2] = {0, 0}, behind = 0;
	int64_t deadline;

	vcan_cfg(&c, 2000);
	ck_assert_msg(master_open(&m, &c, &err) == 0, "%s", err.msg); /* SDO 6001h/6002h, NMT */
	master_run(&m, &c);
	deadline = mono() + 240000 * MS;
	while ((exact[0] < 100 || exact[1] < 100) && mono() < deadline) {
		int i;
		if (next_snapshot(&m, &s) < 0)
			continue;
		for (i = 0; i < 2; i++) {
			const struct hc_joint_state *j = &s.joint[i];
			uint32_t want;
			if (!(j->flags & HC_JS_FRESH) || j->sync != s.sync)
				continue;
			want = i == 0 ? 1000 + 3 * j->sync : 50000 + 101 * j->sync;
			/* An answer later than a whole period cannot be told from the next one's
			 * (a TPDO does not carry the SYNC counter). A real encoder answers within
			 * microseconds; the emulator in a slow VM sometimes does not: count those.
			 */
			if (j->raw == want - (i == 0 ? 3 : 101)) {
				behind++;
				continue;
			}
			ck_assert_msg(j->raw == want, "joint %d sync %u: raw %lld, want %u", i,
				      j->sync, (long long)j->raw, want);
			ck_assert_double_eq_tol(
			    j->pos, i == 0 ? want / 4096.0 * 2 * M_PI : -(want / 8192.0) * 2 * M_PI,
			    1e-12);
			ck_assert(j->ts_ns > 0);
			exact[i]++;
		}
	}
	/* a controller's bus-off report (injected: vcan has no controller) reaches the snapshot */
	{
		struct hc_can *inj = open_if("vcan0", NULL, 0, 0, 0);
		struct can_frame bo = {.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF,
				       .can_dlc = CAN_ERR_DLC};
		send_all(inj, &bo);
		deadline = mono() + 60000 * MS;
		while (mono() < deadline && (next_snapshot(&m, &s) < 0 || s.bus.bus_off == 0))
			;
		hc_can_close(inj);
		ck_assert_uint_eq(s.bus.bus_off, 1);
		ck_assert_uint_eq(s.can.bus_off, 1);
		ck_assert_int_eq(s.bus.last_err.bus_off, 1);
	}
	master_close(&m);
	stop_node(&node);
	ck_assert_int_ge(exact[0], 100);
	ck_assert_int_ge(exact[1], 100);
	ck_assert_msg(behind * 20 <= exact[0] + exact[1], "%d of %d answers a period late", behind,
		      exact[0] + exact[1] + behind);
	ck_assert_uint_eq(s.can.rx_drops, 0);
}
END_TEST

START_TEST(heartbeat_loss_detected_within_timeout)
{
	const char *args[] = {"--if",
			      "vcan0",
			      "--hb",
			      "50",
			      "--node",
			      "2:4096:4096:1000:3",
			      "--node",
			      "3:8192:131072:50000:101",
			      "--stop-heartbeat",
			      "3:50",
			      "--rt",
			      "10",
			      NULL};
	struct proc node = spawn_node(args);
	struct hc_can_cfg c;
	struct master m = {0};
	struct hc_error err = {0};
	struct hc_acq_snapshot s;
	int64_t deadline, t_sync50 = 0, detected = 0;
	const int timeout_ms = 500;

	vcan_cfg(&c, timeout_ms);
	ck_assert_msg(master_open(&m, &c, &err) == 0, "%s", err.msg);
	master_run(&m, &c);
	deadline = mono() + 240000 * MS;
	while (!detected && mono() < deadline) {
		if (next_snapshot(&m, &s) < 0)
			continue;
		if (!t_sync50 && s.sync >= 50)
			t_sync50 = s.sync_mono_ns; /* the node stops when it sees SYNC 50 */
		if (t_sync50 && !(s.joint[1].flags & HC_JS_HEARTBEAT))
			detected = s.pub_mono_ns;
	}
	master_close(&m);
	stop_node(&node);
	ck_assert_msg(detected, "the loss of node 3's heartbeat was not seen");
	ck_assert_uint_eq(s.joint[1].hb_losses, 1);
	ck_assert(s.joint[0].flags & HC_JS_HEARTBEAT);
	/* its last heartbeat was at most 50 ms (+ slow-VM slack) before SYNC 50 */
	ck_assert_msg(detected - t_sync50 >= (timeout_ms - 50 - 100) * MS &&
			  detected - t_sync50 <= (timeout_ms + 1000) * MS,
		      "detected %.0f ms after SYNC 50 (timeout %d ms)", (detected - t_sync50) / 1e6,
		      timeout_ms);
}
END_TEST

/* The acquisition thread keeps going while vcan0 is down and decodes again when it is up. */
START_TEST(acquisition_survives_interface_down_up)
{
	const char *args[] = {"--if",	"vcan0",
			      "--hb",	"50",
			      "--rt",	"10",
			      "--node", "2:4096:4096:1000:3",
			      "--node", "3:8192:131072:50000:101",
			      NULL};
	struct proc node = spawn_node(args);
	struct hc_can_cfg c;
	struct master m = {0};
	struct hc_error err = {0};
	struct hc_acq_snapshot s;
	int64_t deadline;
	int phase = 0, fresh_after = 0;
	uint32_t down_sync = 0;
	int64_t first_off = 0;

	vcan_cfg(&c, 1000);
	ck_assert_msg(master_open(&m, &c, &err) == 0, "%s", err.msg);
	master_run(&m, &c);
	deadline = mono() + 300000 * MS;
	while (phase < 3 && mono() < deadline) {
		if (next_snapshot(&m, &s) < 0)
			continue;
		if (phase == 0 && (s.joint[0].flags & HC_JS_FRESH) && s.sync > 20) {
			sh("ip link set vcan0 down");
			phase = 1;
		} else if (phase == 1 && s.can.link_down >= 1 && !s.can.up) {
			down_sync = s.sync;
			sh("ip link set vcan0 up");
			phase = 2;
		} else if (phase == 2 && s.sync > down_sync && (s.joint[0].flags & HC_JS_FRESH) &&
			   s.joint[0].sync == s.sync) {
			/* the node missed the SYNCs sent while the link was down, so its count is
			 * behind ours by a constant: 3 counts per SYNC again, from one offset */
			int64_t off = s.joint[0].raw - 3 * (int64_t)s.sync;
			if (!fresh_after)
				first_off = off;
			else
				ck_assert_int_eq(off, first_off);
			if (++fresh_after >= 10)
				phase = 3;
		}
	}
	master_close(&m);
	stop_node(&node);
	ck_assert_msg(phase == 3, "stopped in phase %d (link_down %llu, up %d)", phase,
		      (unsigned long long)s.can.link_down, s.can.up);
	ck_assert_uint_ge(s.can.tx_dropped, 1); /* SYNCs while it was down */
	ck_assert_int_eq(s.can.up, 1);
}
END_TEST

START_TEST(startup_mismatch_over_vcan)
{
	const char *args[] = {
	    "--if", "vcan0", "--node", "2:8192:8192:0:1", "--node", "3:8192:131072:0:1", NULL};
	struct proc node = spawn_node(args);
	struct hc_can_cfg c;
	struct master m = {0};
	struct hc_error err = {0};

	vcan_cfg(&c, 2000);
	ck_assert_int_eq(master_open(&m, &c, &err), -EINVAL);
	ck_assert_msg(strstr(err.msg, "encoder q2 (node 2): resolution (counts per revolution) "
				      "6001h = 8192") &&
			  strstr(err.msg, "counts_per_rev = 4096"),
		      "%s", err.msg);
	hc_can_close(m.can);
	hc_canopen_destroy(m.co);
	stop_node(&node);
}
END_TEST

/* ---- ENOBUFS: the send retry queue behind a slow transmit queue ---- */

/* vcan has no queue of its own; a token bucket makes one: 20 kbit/s is about 156 frames of
 * 16 bytes a second, burst 200 bytes is 12 frames at once, latency 100 ms some 28 frames of
 * backlog. A full tbf drops the frame (NET_XMIT_DROP), which CAN_RAW reports as ENOBUFS. */
#define TBF	   "tbf rate 20kbit burst 200 latency 100ms"
#define ENOBUFS_ID 0x123

struct qdisc_stats {
	unsigned long long sent, dropped, backlog;
};

static void qdisc_stats(const char *ifname, struct qdisc_stats *q)
{
	char cmd[128], line[256];
	FILE *p;
	int found = 0;

	snprintf(cmd, sizeof(cmd), "tc -s qdisc show dev %s", ifname);
	p = popen(cmd, "r");
	ck_assert_ptr_nonnull(p);
	while (fgets(line, sizeof(line), p)) {
		unsigned long long b;
		if (sscanf(line, " Sent %llu bytes %llu pkt (dropped %llu", &b, &q->sent,
			   &q->dropped) == 3)
			found |= 1;
		else if (sscanf(line, " backlog %llub %llup", &b, &q->backlog) == 2)
			found |= 2;
	}
	ck_assert_int_eq(pclose(p), 0);
	ck_assert_msg(found == 3, "no counters in '%s'", cmd);
}

static struct can_frame seq_frame(uint16_t seq)
{
	struct can_frame f = {.can_id = ENOBUFS_ID,
			      .can_dlc = 8,
			      .data = {(uint8_t)(seq >> 8), (uint8_t)seq, 0xa5, 0x5a, 1, 2, 3, 4}};
	return f;
}

/* Read whatever rx has into got[] (sequence numbers in arrival order). */
static void drain_rx(struct hc_can *rx, uint16_t *got, int *ngot, int max)
{
	struct hc_can_rx r;

	while (hc_can_recv(rx, &r) == 1) {
		ck_assert_uint_eq(r.frame.can_id, ENOBUFS_ID);
		ck_assert_int_lt(*ngot, max);
		got[(*ngot)++] = (uint16_t)(r.frame.data[0] << 8 | r.frame.data[1]);
	}
}

/* Flush tx until its retry queue is empty, reading rx on the way. The kernel takes a queued
 * frame only when the token bucket has let one out, and nothing signals that to the sender
 * (POLLOUT is about the socket buffer, always ready here), so this retries every 2 ms, as
 * the acquisition thread retries every cycle; rx frames end the wait early. */
static void flush_all(struct hc_can *tx, struct hc_can *rx, uint16_t *got, int *ngot, int max)
{
	int64_t deadline = mono() + 60000 * MS;

	while (hc_can_flush(tx) > 0 && mono() < deadline) {
		struct pollfd p = {.fd = hc_can_fd(rx), .events = POLLIN};
		drain_rx(rx, got, ngot, max);
		poll(&p, 1, 2);
	}
	ck_assert_int_eq(hc_can_flush(tx), 0);
}

/* Read rx until want frames arrived (or a generous timeout). */
static void wait_rx(struct hc_can *rx, uint16_t *got, int *ngot, int max, int want)
{
	int64_t deadline = mono() + 60000 * MS;

	drain_rx(rx, got, ngot, max);
	while (*ngot < want && mono() < deadline) {
		struct pollfd p = {.fd = hc_can_fd(rx), .events = POLLIN};
		poll(&p, 1, 200);
		drain_rx(rx, got, ngot, max);
	}
}

START_TEST(enobufs_retried_in_order)
{
	struct can_filter f = {.can_id = ENOBUFS_ID, .can_mask = CAN_SFF_MASK | CAN_EFF_FLAG};
	struct hc_can *tx = open_if("vcan1", NULL, 0, 0, 0);
	struct hc_can *rx = open_if("vcan1", &f, 1, 0, 1 << 20);
	enum { MAX = 1024, BURST = 300 };
	static uint16_t got[MAX], accepted[MAX];
	int ngot = 0, nacc = 0, enospc = 0, first_enospc = -1, maxq = 0, i, rc;
	uint16_t seq = 0;
	struct hc_can_stats st, rst;
	struct qdisc_stats q0, q1;
	int64_t deadline;

	sh("tc qdisc replace dev vcan1 root " TBF);
	qdisc_stats("vcan1", &q0);

	/* 1. A burst that overflows the kernel's queue but not ours: send until 20 frames went
	 * to the retry queue. None may be refused; all arrive, in order. */
	deadline = mono() + 60000 * MS;
	do {
		struct can_frame fr = seq_frame(seq);
		rc = hc_can_send(tx, &fr);
		ck_assert_msg(rc == 0, "send %u: %d (%s)", seq, rc, strerror(-rc));
		accepted[nacc++] = seq++;
		hc_can_get_stats(tx, &st);
		if (st.txq_len > maxq)
			maxq = st.txq_len;
	} while (st.tx_queued < 20 && mono() < deadline);
	ck_assert_msg(st.tx_queued == 20, "no ENOBUFS after %u frames behind '%s'", seq, TBF);
	ck_assert_uint_eq(st.tx_dropped, 0);
	ck_assert_int_gt(maxq, 0);
	printf("enobufs: phase 1: ENOBUFS after %llu frames; %d sent, 20 queued, queue up to "
	       "%d\n",
	       (unsigned long long)st.tx_frames, nacc, maxq);
	flush_all(tx, rx, got, &ngot, MAX);
	wait_rx(rx, got, &ngot, MAX, nacc);
	hc_can_get_stats(tx, &st);
	ck_assert_int_eq(st.txq_len, 0);
	ck_assert_uint_eq(st.tx_dropped, 0);
	ck_assert_uint_eq(st.tx_frames, (uint64_t)nacc);
	ck_assert_int_eq(ngot, nacc);
	for (i = 0; i < ngot; i++)
		ck_assert_msg(got[i] == accepted[i], "frame %d arrived as %u, sent as %u", i,
			      got[i], accepted[i]);

	/* 2. A burst larger than both queues, without waiting: the retry queue fills, the
	 * frames beyond it are refused with -ENOSPC and counted, and exactly the accepted ones
	 * arrive, in order. */
	for (i = 0; i < BURST; i++) {
		struct can_frame fr = seq_frame(seq);
		rc = hc_can_send(tx, &fr);
		if (rc == 0) {
			accepted[nacc++] = seq;
		} else {
			ck_assert_msg(rc == -ENOSPC, "send %u: %d (%s)", seq, rc, strerror(-rc));
			if (first_enospc < 0) {
				hc_can_get_stats(tx, &st);
				ck_assert_int_eq(st.txq_len,
						 HC_CAN_TXQ_LEN); /* reported when full */
				first_enospc = i;
			}
			enospc++;
		}
		seq++;
	}
	hc_can_get_stats(tx, &st);
	ck_assert_msg(enospc > 0, "%d frames at once behind '%s' and no -ENOSPC", BURST, TBF);
	ck_assert_uint_eq(st.tx_dropped, (uint64_t)enospc); /* what was refused, counted */
	ck_assert_uint_gt(st.tx_queued, 20);
	printf("enobufs: phase 2: %d frames at once: %d accepted, %d refused (-ENOSPC, first at "
	       "%d), %llu to the retry queue in all\n",
	       BURST, BURST - enospc, enospc, first_enospc, (unsigned long long)st.tx_queued);
	flush_all(tx, rx, got, &ngot, MAX);
	wait_rx(rx, got, &ngot, MAX, nacc);
	/* the qdisc's own count: every accepted frame went through it (or waits in it), and
	 * every ENOBUFS was one of its drops */
	qdisc_stats("vcan1", &q1);
	printf("enobufs: tbf: %llu frames sent, %llu in its backlog, %llu dropped (ENOBUFS "
	       "answers, retries included)\n",
	       q1.sent - q0.sent, q1.backlog, q1.dropped - q0.dropped);
	ck_assert_uint_eq(q1.sent - q0.sent + q1.backlog, (uint64_t)nacc);
	ck_assert_uint_ge(q1.dropped - q0.dropped, 20);
	/* one more after the end: nothing beyond the accepted frames is still coming */
	sh("tc qdisc del dev vcan1 root");
	{
		struct can_frame fr = seq_frame(0xffff);
		ck_assert_int_eq(hc_can_send(tx, &fr), 0);
		accepted[nacc++] = 0xffff;
	}
	wait_rx(rx, got, &ngot, MAX, nacc);
	hc_can_get_stats(tx, &st);
	hc_can_get_stats(rx, &rst);
	ck_assert_int_eq(st.txq_len, 0);
	ck_assert_uint_eq(st.tx_dropped, (uint64_t)enospc);
	ck_assert_uint_eq(st.tx_frames, (uint64_t)nacc);
	ck_assert_uint_eq(rst.rx_drops, 0);
	ck_assert_msg(ngot == nacc, "%d frames arrived, %d accepted (%u sent, %d refused)", ngot,
		      nacc, seq, enospc);
	ck_assert_int_eq(ngot + enospc, (int)seq + 1); /* arrived + refused = all, marker too */
	for (i = 0; i < ngot; i++)
		ck_assert_msg(got[i] == accepted[i], "frame %d arrived as %u, sent as %u", i,
			      got[i], accepted[i]);
	hc_can_close(tx);
	hc_can_close(rx);
}
END_TEST

/* A failed test may leave an interface down or gone: every test starts with both up. */
static void links_up(void)
{
	if (system("ip link show vcan1 >/dev/null 2>&1 || ip link add vcan1 type vcan; "
		   "ip link set vcan0 up && ip link set vcan1 up; "
		   "tc qdisc del dev vcan1 root 2>/dev/null; true") != 0)
		fprintf(stderr, "vcan_can_test: could not bring vcan0/vcan1 up\n");
}

static Suite *suite(void)
{
	Suite *s = suite_create("vcan");
	TCase *l = tcase_create("layer");
	TCase *m = tcase_create("master");
	TCase *q = tcase_create("enobufs");

	tcase_add_test(l, kernel_filters_and_timestamps);
	tcase_add_test(l, error_frames_reported);
	tcase_add_test(l, drops_counted);
	tcase_add_test(l, interface_down_up_survived);
	tcase_add_test(l, interface_removed_and_recreated);
	tcase_add_test(l, raw_encoder_from_cansend);
	tcase_set_timeout(l, 300);
	tcase_add_checked_fixture(l, links_up, NULL);
	tcase_add_checked_fixture(m, links_up, NULL);
	tcase_add_test(m, positions_exact_from_another_process);
	tcase_add_test(m, heartbeat_loss_detected_within_timeout);
	tcase_add_test(m, acquisition_survives_interface_down_up);
	tcase_add_test(m, startup_mismatch_over_vcan);
	tcase_set_timeout(m, 600);
	tcase_add_checked_fixture(q, links_up, NULL);
	tcase_add_test(q, enobufs_retried_in_order);
	tcase_set_timeout(q, 600);
	suite_add_tcase(s, l);
	suite_add_tcase(s, q);
	suite_add_tcase(s, m);
	return s;
}

int main(int argc, char **argv)
{
	if (argc != 2) {
		fprintf(stderr, "usage: vcan_can_test PATH-TO-can_node\n");
		return 2;
	}
	node_prog = argv[1];
	return harness_run_suite(suite());
}
