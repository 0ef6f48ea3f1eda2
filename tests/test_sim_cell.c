/* The simulated cell through real peers: its encoder frames decoded by the CANopen master
 * (the daemon's own code) to the joint values the encoders see (true minus unseen), its sensors
 * read by a bare libmodbus client, its controller answering move requests over LCM multicast.
 * The suite runs in a private network namespace with a multicast route on lo. */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>
#include <lcmtypes/headcal_move_request_t.h>
#include <lcmtypes/headcal_move_status_t.h>
#include <modbus/modbus.h>

#include "hc_can.h"
#include "hc_canopen.h"
#include <headcal/hc_config.h>
#include <headcal/hc_sensor.h>
#include "hc_sim_session.h"
#include "hc_clock.h"
#include <headcal/hc_link.h>

static struct hc_config cfg;
static char dir[64];

/* The example cell; factory: its encoder nodes power on as encoders ship (heartbeat off,
 * TPDO on a 100 ms event timer, 1001h mapped before 6004h) and the master is to map them. */
static struct hc_sim *cell_as(int factory)
{
	struct hc_error err = {0};
	char path[512];
	struct hc_sim_opts o = {0};
	struct hc_sim *s;
	const char *src = getenv("HEADCAL_SOURCE_DIR");
	int i;

	snprintf(path, sizeof(path), "%s/examples/cell.conf", src ? src : HEADCAL_SOURCE_DIR);
	ck_assert_msg(hc_config_load(path, &cfg, &err) == 0, "%s", err.msg);
	for (i = 0; factory && i < cfg.can.n_encoders; i++) {
		struct hc_sim_joint_cfg *sj = &cfg.sim.joint[cfg.can.enc[i].joint_index];
		sj->encoder_heartbeat_ms = 0;
		sj->encoder_tpdo_type = 254;
		sj->encoder_event_timer_ms = 100;
		sj->encoder_map_error_first = 1;
		cfg.can.enc[i].map_tpdo = 1;
	}
	snprintf(dir, sizeof(dir), "/tmp/test_sim_cell_XXXXXX");
	ck_assert_ptr_nonnull(mkdtemp(dir));
	snprintf(cfg.can.bus, sizeof(cfg.can.bus), "%s/can", dir);
	/* the controller takes only requests signed with the cell's link key */
	snprintf(cfg.cycle.key_file, sizeof(cfg.cycle.key_file), "%s/link.key", dir);
	ck_assert_msg(hc_link_key_create(cfg.cycle.key_file, &err) == 0, "%s", err.msg);
	snprintf(path, sizeof(path), "%s/truth.json", dir);
	o.truth_path = path;
	s = hc_sim_create(&cfg, &o, &err);
	ck_assert_msg(s != NULL, "%s", err.msg);
	return s;
}

static struct hc_sim *cell(void)
{
	return cell_as(0);
}

/* Move the simulated robot to q (encoder values) and wait until it is in position. */
static void move_and_wait(struct hc_sim *s, const double *q)
{
	int64_t done = hc_sim_robot_move(hc_sim_robot(s), q, 0xf, hc_clock_mono_ns());
	struct timespec ts = {.tv_sec = done / 1000000000LL, .tv_nsec = done % 1000000000LL};
	struct hc_sim_pose p;

	while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR)
		;
	hc_sim_robot_pose(hc_sim_robot(s), hc_clock_mono_ns(), &p);
	ck_assert_int_eq(p.moving, 0);
}

static int all_answered(struct hc_canopen *co, const uint64_t *before)
{
	int i;

	for (i = 0; i < hc_canopen_joint_count(co); i++) {
		struct hc_joint_state js;
		hc_canopen_joint(co, i, &js);
		if (js.samples <= before[i])
			return 0;
	}
	return 1;
}

/* SYNC, then feed the master until every joint answered it. */
/* SYNC, and wait for every joint's TPDO; returns when the SYNC was sent. */
static int64_t sync_once(struct hc_canopen *co, struct hc_can *can, uint32_t n)
{
	struct can_frame f;
	int64_t end = hc_clock_mono_ns() + 2000000000LL;
	uint64_t before[HC_MAX_JOINTS];
	struct hc_can_rx old;
	int64_t t_sent;
	int i;

	/* drain what came while we were not reading (heartbeats during a move): a full
	 * receive queue would drop the TPDOs that answer this SYNC */
	while (hc_can_recv(can, &old) == 1)
		hc_canopen_rx(co, &old, hc_clock_mono_ns());
	for (i = 0; i < hc_canopen_joint_count(co); i++) {
		struct hc_joint_state js;
		hc_canopen_joint(co, i, &js);
		before[i] = js.samples;
	}
	hc_co_sync_frame(&f);
	t_sent = hc_clock_mono_ns();
	ck_assert_int_eq(hc_can_send(can, &f), 0);
	hc_canopen_sync_sent(co, n, hc_clock_mono_ns(), hc_clock_mono_ns());
	while (!all_answered(co, before)) {
		struct pollfd pfd = {.fd = hc_can_fd(can), .events = POLLIN};
		struct hc_can_rx rx;
		ck_assert_msg(hc_clock_mono_ns() < end, "no TPDOs after SYNC %u", n);
		poll(&pfd, 1, 100);
		while (hc_can_recv(can, &rx) == 1)
			hc_canopen_rx(co, &rx, hc_clock_mono_ns());
	}
	return t_sent;
}

/* Move and wait as move_and_wait, reading the bus meanwhile as the daemon would (an unread
 * endpoint fills up and the nodes' frames are dropped). */
static void move_reading_bus(struct hc_sim *s, const double *q, struct hc_canopen *co,
			     struct hc_can *can)
{
	int64_t done = hc_sim_robot_move(hc_sim_robot(s), q, 0xf, hc_clock_mono_ns());
	struct hc_sim_pose p;

	while (hc_clock_mono_ns() < done) {
		struct pollfd pfd = {.fd = hc_can_fd(can), .events = POLLIN};
		struct hc_can_rx rx;
		int64_t left = (done - hc_clock_mono_ns()) / 1000000 + 1;
		poll(&pfd, 1, (int)left);
		while (hc_can_recv(can, &rx) == 1)
			hc_canopen_rx(co, &rx, hc_clock_mono_ns());
	}
	hc_sim_robot_pose(hc_sim_robot(s), hc_clock_mono_ns(), &p);
	ck_assert_int_eq(p.moving, 0);
}

START_TEST(encoder_frames_decode_to_seen_values)
{
	struct hc_sim *s = cell_as(_i);
	struct hc_error err = {0};
	struct hc_canopen *co = hc_canopen_create(&cfg.can, &err);
	struct can_filter f[32];
	struct hc_can_opts o = {.backend = HC_CAN_LOCAL};
	struct hc_can *can;
	const struct hc_sim_truth *t = hc_sim_truth(s);
	int n, k, i, checked = 0;

	ck_assert_msg(co != NULL, "%s", err.msg);
	n = hc_canopen_filters(co, f, 32);
	ck_assert_int_gt(n, 0);
	snprintf(o.name, sizeof(o.name), "%s", cfg.can.bus);
	can = hc_can_open(&o, f, n, &err);
	ck_assert_msg(can != NULL, "%s", err.msg);
	/* 6004h is the joint's position when read, before any SYNC (the robot is at rest) */
	for (i = 0; i < hc_canopen_joint_count(co); i++) {
		const struct hc_encoder_cfg *e = &cfg.can.enc[i];
		struct hc_sim_pose p;
		uint32_t v = 0, abort = 0;
		ck_assert_int_eq(
		    hc_canopen_sdo_upload(co, can, e->node_id, 0x6004, 0, 2000, &v, &abort), 0);
		hc_sim_robot_pose(hc_sim_robot(s), hc_clock_mono_ns(), &p);
		ck_assert_uint_eq(v, hc_sim_encoder_counts(e, p.q_enc[e->joint_index]));
	}
	/* start-up checks 1000h, 6001h/6002h or 6005h against the config over SDO, configures
	 * the nodes (from their factory defaults when _i is 1), then NMT start */
	ck_assert_msg(hc_canopen_startup(co, can, &err) == 0, "%s", err.msg);
	for (k = 0; k < 3; k++) {
		struct hc_sim_pose p0, p;
		int64_t t_sync;
		if (k == 1)
			move_reading_bus(s, t->sensor[0].q_station, co, can);
		if (k == 2)
			move_reading_bus(s, t->sensor[1].q_station, co, can);
		/* in position is not at rest: the joint still settles within its in-position
		 * window, so the node sampled it somewhere between the SYNC and now */
		t_sync = sync_once(co, can, (uint32_t)k + 1);
		hc_sim_robot_pose(hc_sim_robot(s), t_sync, &p0);
		hc_sim_robot_pose(hc_sim_robot(s), hc_clock_mono_ns(), &p);
		for (i = 0; i < hc_canopen_joint_count(co); i++) {
			struct hc_joint_state js;
			int j = hc_canopen_joint_index(co, i);
			const struct hc_encoder_cfg *e = &cfg.can.enc[i];
			double lsb = (e->prismatic ? 1.0 : 2 * M_PI) / e->counts_per_unit;
			/* what the encoder should see: the true link less what it cannot see */
			double seen = p.q_link[j] - t->joint_offset[j] -
				      (p.q_link[j] - p.q_enc[j] - t->joint_offset[j]);
			double seen0 = p0.q_link[j] - t->joint_offset[j] -
				       (p0.q_link[j] - p0.q_enc[j] - t->joint_offset[j]);

			hc_canopen_joint(co, i, &js);
			ck_assert_msg(js.flags & HC_JS_VALID, "joint %d flags %#x nmt %d k %d", i,
				      js.flags, js.nmt_state, k);
			ck_assert_msg(js.pos >= fmin(seen0, seen) - 0.5 * lsb - 1e-12 &&
					  js.pos <= fmax(seen0, seen) + 0.5 * lsb + 1e-12,
				      "joint %s: decoded %.9f, seen %.9f at the SYNC, %.9f after",
				      cfg.robot.joint[j].name, js.pos, seen0, seen);
			/* and it is not the true link angle when the link is off by more */
			if (fabs(p.q_link[j] - p.q_enc[j]) > lsb)
				ck_assert(fabs(js.pos - p.q_link[j]) > 0.5 * lsb);
			checked++;
		}
	}
	ck_assert_int_eq(checked, 12);
	hc_can_close(can);
	hc_canopen_destroy(co);
	hc_sim_destroy(s);
}
END_TEST

START_TEST(libmodbus_reads_the_contact)
{
	struct hc_sim *s = cell();
	const struct hc_sim_truth *t = hc_sim_truth(s);
	int i;

	for (i = 0; i < cfg.sensors.n_sensors; i++) {
		const struct hc_sensor_cfg *sc = &cfg.sensors.sensor[i];
		const struct hc_modbus_bus_cfg *b = &cfg.sensors.bus[sc->bus];
		modbus_t *mb = modbus_new_tcp(b->host, b->port);
		uint16_t regs[2];
		uint8_t in;
		struct hc_sensor_reading r;
		struct hc_sim_pose p;
		int a = sc->axis == HC_AXIS_X ? 0 : 1, k;

		ck_assert_ptr_nonnull(mb);
		modbus_set_slave(mb, sc->unit_id);
		ck_assert_int_eq(modbus_connect(mb), 0);
		/* away from the sensor: nothing touches the probe */
		ck_assert_int_eq(modbus_write_bit(mb, sc->extend_coil, 1), 1);
		ck_assert_int_eq(modbus_read_input_bits(mb, sc->in_range_input, 1, &in), 1);
		ck_assert_int_eq(in, 0);
		move_and_wait(s, t->sensor[i].q_station);
		for (k = 0; k < 5; k++) {
			int rc = sc->reg == HC_REG_HOLDING
				     ? modbus_read_registers(mb, sc->address, 2, regs)
				     : modbus_read_input_registers(mb, sc->address, 2, regs);
			ck_assert_int_eq(rc, 2);
			ck_assert_int_eq(hc_sensor_decode(sc, regs, &r), 0);
			ck_assert_int_eq(modbus_read_input_bits(mb, sc->in_range_input, 1, &in), 1);
			ck_assert_int_eq(in, 1);
			hc_sim_robot_pose(hc_sim_robot(s), hc_clock_mono_ns(), &p);
			/* along +a: the head centre less the sensor's zero, within noise and a
			 * count */
			ck_assert_msg(fabs(r.axis_m - (p.head[a] - t->sensor[i].zero)) <
					  5 * cfg.sim.sensor[i].noise + fabs(sc->fmt.scale),
				      "sensor %s: %.9f vs %.9f", sc->name, r.axis_m,
				      p.head[a] - t->sensor[i].zero);
			/* the end-link angle is 0 at the station: the reading sees the head's
			 * own offset along a (plus the small errors) */
			ck_assert(fabs(r.axis_m -
				       (p.axis[a] + cfg.sim.head[a] - t->sensor[i].zero)) < 20e-6);
		}
		/* retracted: no reading */
		ck_assert_int_eq(modbus_write_bit(mb, sc->extend_coil, 0), 1);
		ck_assert_int_eq(modbus_read_input_bits(mb, sc->in_range_input, 1, &in), 1);
		ck_assert_int_eq(in, 0);
		modbus_close(mb);
		modbus_free(mb);
	}
	hc_sim_destroy(s);
}
END_TEST

struct runner {
	struct hc_sim *sim;
	int stop;
	pthread_t th;
	int rc;
};

static void *run_cell(void *arg)
{
	struct runner *r = arg;

	r->rc = hc_sim_run(r->sim, r->stop);
	return NULL;
}

struct statuses {
	int n;
	int64_t seq[16];
	int status[16];
	char msg[16][160];
	/* the test plays the daemon's side of the link */
	struct hc_link_daemon link;
	struct hc_link_key key;
	int announcements, unsigned_seen;
};

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const headcal_move_status_t *m,
		      void *user)
{
	struct statuses *st = user;

	(void)rb;
	(void)ch;
	if (m->tag_len != HC_LINK_TAG_LEN)
		st->unsigned_seen++;
	if (hc_link_daemon_check(&st->link, &st->key, m, m->seq) != HC_LINK_OK)
		return;
	if (m->status == HEADCAL_MOVE_STATUS_T_IDLE) {
		st->announcements++; /* the controller's nonce, learnt */
		return;
	}
	if (st->n < 16) {
		st->seq[st->n] = m->seq;
		st->status[st->n] = m->status;
		snprintf(st->msg[st->n], sizeof(st->msg[0]), "%s", m->message);
		st->n++;
	}
}

/* Wait until status holds want messages (or 10 s). */
static void wait_statuses(lcm_t *lcm, struct statuses *st, int want)
{
	int64_t end = hc_clock_mono_ns() + 10000000000LL;

	while (st->n < want && hc_clock_mono_ns() < end) {
		struct pollfd pfd = {.fd = lcm_get_fileno(lcm), .events = POLLIN};
		if (poll(&pfd, 1, 200) > 0)
			lcm_handle(lcm);
	}
	ck_assert_int_ge(st->n, want);
}

/* A request as the daemon sends it: its session, the controller's nonce, signed (key NULL:
 * unsigned). */
static void request_as(lcm_t *lcm, const struct statuses *st, const struct hc_link_key *key,
		       const char *robot, int64_t seq, int n, char **names, double *target)
{
	headcal_move_request_t m = {.utime = 1,
				    .robot = (char *)robot,
				    .seq = seq,
				    .num_joints = n,
				    .joint_name = names,
				    .target = target};
	uint8_t tag[HC_LINK_TAG_LEN];

	hc_link_daemon_stamp(&st->link, &m);
	if (key)
		ck_assert_int_eq(hc_link_sign_request(key, &m, tag), 0);
	ck_assert_int_eq(headcal_move_request_t_publish(lcm, "HEADCAL_CELL1_MOVE_REQUEST", &m), 0);
}

#define request(lcm, robot, seq, n, names, target)                                                 \
	request_as((lcm), &st, &st.key, (robot), (seq), (n), (names), (target))

START_TEST(controller_answers_over_lcm)
{
	struct runner r = {.sim = cell()};
	lcm_t *lcm = lcm_create(NULL);
	struct statuses st = {0};
	char *names[3] = {"q2", "q3", "q4"}, *bad[1] = {"q7"};
	double q[3] = {0.2, 0.9, -1.0}, far[3] = {0.2, 3.0, 0};
	struct hc_sim_pose p;

	ck_assert_ptr_nonnull(lcm);
	headcal_move_status_t_subscription_t *sub =
	    headcal_move_status_t_subscribe(lcm, "HEADCAL_CELL1_MOVE_STATUS", on_status, &st);
	r.stop = eventfd(0, EFD_CLOEXEC);
	ck_assert_int_eq(hc_link_daemon_init(&st.link, "cell1"), 0);
	{
		struct hc_error err = {0};
		ck_assert_int_eq(hc_link_key_load(cfg.cycle.key_file, &st.key, &err), 0);
	}
	ck_assert_int_eq(pthread_create(&r.th, NULL, run_cell, &r), 0);
	/* the controller announces its nonce while idle; nothing is sent before */
	while (!st.announcements)
		lcm_handle_timeout(lcm, 100);
	ck_assert(st.link.peer_nonce != 0);
	/* unsigned, or signed under another key: not taken, not answered */
	{
		struct hc_link_key other = st.key;
		other.k[3] ^= 1;
		request_as(lcm, &st, NULL, "cell1", 5, 3, names, far);
		request_as(lcm, &st, &other, "cell1", 6, 3, names, far);
		lcm_handle_timeout(lcm, 300);
		ck_assert_int_eq(st.n, 0);
	}

	request(lcm, "cell1", 7, 3, names, q);
	wait_statuses(lcm, &st, 3);
	ck_assert_int_eq(st.seq[0], 7);
	ck_assert_int_eq(st.status[0], HEADCAL_MOVE_STATUS_T_ACCEPTED);
	ck_assert_int_eq(st.status[1], HEADCAL_MOVE_STATUS_T_MOVING);
	ck_assert_int_eq(st.status[2], HEADCAL_MOVE_STATUS_T_DONE);
	hc_sim_robot_pose(hc_sim_robot(r.sim), hc_clock_mono_ns(), &p);
	ck_assert_int_eq(p.moving, 0); /* done means in position */
	ck_assert(fabs(p.q_enc[2] - 0.9) < cfg.sim.inpos_rad + 5 * 0.001 * M_PI / 180);

	/* outside the limits, unknown joints, another robot's request */
	request(lcm, "cell1", 8, 3, names, far);
	request(lcm, "cell1", 9, 1, bad, q);
	request(lcm, "cell2", 10, 3, names, q);
	request(lcm, "cell1", 11, 0, NULL, NULL); /* a stop */
	wait_statuses(lcm, &st, 6);
	ck_assert_int_eq(st.seq[3], 8);
	ck_assert_int_eq(st.status[3], HEADCAL_MOVE_STATUS_T_FAILED);
	ck_assert_msg(strstr(st.msg[3], "joint q3") && strstr(st.msg[3], "outside"), "%s",
		      st.msg[3]);
	ck_assert_int_eq(st.seq[4], 9);
	ck_assert_int_eq(st.status[4], HEADCAL_MOVE_STATUS_T_FAILED);
	ck_assert_msg(strstr(st.msg[4], "q7"), "%s", st.msg[4]);
	ck_assert_int_eq(st.seq[5], 11); /* cell2's request was not this cell's to answer */
	ck_assert_int_eq(st.status[5], HEADCAL_MOVE_STATUS_T_DONE);
	ck_assert_int_eq(st.unsigned_seen, 0); /* every status it sent was signed */
	/* a replay of a request it took is refused (its nonce was drawn again) */
	{
		int before = st.n;
		request(lcm, "cell1", 7, 3, names, q);
		lcm_handle_timeout(lcm, 300);
		ck_assert_int_eq(st.n, before);
	}

	{
		uint64_t one = 1;
		ck_assert_int_eq(write(r.stop, &one, sizeof(one)), (int)sizeof(one));
	}
	pthread_join(r.th, NULL);
	ck_assert_int_eq(r.rc, 0);
	headcal_move_status_t_unsubscribe(lcm, sub);
	lcm_destroy(lcm);
	hc_sim_destroy(r.sim);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("sim_cell");
	TCase *tc = tcase_create("peers");
	struct hc_error err = {0};

	if (hc_sim_private_net(&err) < 0) {
		fprintf(stderr, "test_sim_cell: %s\n", err.msg);
		return EXIT_FAILURE;
	}
	tcase_set_timeout(tc, 60);
	tcase_add_loop_test(tc, encoder_frames_decode_to_seen_values, 0, 2);
	tcase_add_test(tc, libmodbus_reads_the_contact);
	tcase_add_test(tc, controller_answers_over_lcm);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
