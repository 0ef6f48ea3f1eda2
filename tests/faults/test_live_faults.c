/* Faults against the running headcald, end to end: the robot controller that never
 * answers a move, answers it with a failure or reports done where the robot never settles;
 * commands out of order and duplicated (on the control socket, one a connection, and an abort
 * on LCM where [lcm] commands = abort, which a resend executes again), stale and misaddressed
 * move status; the Modbus sensor gateway that goes silent mid-read; an encoder whose heartbeat, or
 * whose TPDOs alone, stop mid-cycle; an encoder that reboots with its makers' defaults. After each
 * the daemon must be in a safe state (stop requested, probe retracted where it could be), have
 * published the fault code and message on its status channel and logged them, and calibrate again
 * without a restart once the fault has cleared.
 *
 * The peers are real processes and real protocols: headcald and `headcal sim`, real LCM
 * multicast in the network namespace ctest makes, CANopen frames on the local CAN bus, Modbus
 * TCP. The test stands between them where it injects faults:
 *   - it is the robot controller the daemon talks to on LCM (HEADCAL_CELL1_MOVE_*): it relays
 *     each move to the sim's controller, which runs under another robot name (cellsim), and
 *     the sim's answers back, or answers itself (not at all, failed, done off target). The
 *     link is signed both ways (docs/security.md) with the key the daemon and the sim share:
 *     towards the daemon the test is the controller (its own nonce, announced twice a second,
 *     every request checked), towards the sim it is the daemon (its own session and seq, the
 *     sim's nonce learnt from its announcements), so every answer it relays is re-signed;
 *   - it is a TCP relay between the daemon and the sim's Modbus sensor servers, which can stop
 *     passing anything on; it reads the write-coil answers to see the probe's coil state;
 *   - it serves the encoder of joint q1 (the z slide, which stays where the sim's q1 is) with
 *     the library's CiA 406 node emulator, whose heartbeat or TPDOs it can stop; the sim's q1 node
 * is moved to an unused node id. Processes are started and stopped by PID (hc_proc_*). */
#define _GNU_SOURCE /* accept4 */
#include <check.h>
#include "../harness_suite.h"
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>
#include <lcmtypes/headcal_command_t.h>
#include <lcmtypes/headcal_cycle_status_t.h>
#include <lcmtypes/headcal_move_request_t.h>
#include <lcmtypes/headcal_move_status_t.h>

#include <headcal/hc_config.h>
#include <headcal/hc_daemon_cfg.h>
#include <headcal/hc_link.h>
#include "hc_canopen_frame.h"
#include "hc_sim_session.h"

#include "../can_node_thread.h"
#include "../harness.h"
#include "hc_clock.h"

#define DEG (M_PI / 180.0)

/* ports inside the private network namespace: the daemon's (the relay) and the sim's */
#define PORT_X	   15120
#define PORT_Y	   15121
#define SIM_PORT_X 15220
#define SIM_PORT_Y 15221

/* ---- the Modbus TCP relay ---- */

struct relay {
	int lfd, sim_port;
	int down, up; /* the daemon's connection and ours to the sim; -1 when none */
	uint8_t rx[1024];
	size_t rn;
	atomic_int silent;    /* pass nothing on, answer nothing */
	atomic_int coil;      /* the last write-coil the sim acknowledged: 1 on, 0 off, -1 none */
	atomic_int coil_acks; /* write-coil answers seen */
	atomic_int accepts;
	/* a probe that goes out and never comes back: 1 armed, 2 (after an extend was
	 * acknowledged) the probe state the daemon reads at PROBE_STATE_INPUT says 1 while the
	 * coil is off */
	atomic_int stuck_out;
	int probe_tid; /* the transaction id of the daemon's last read of that input, -1 none */
};

#define PROBE_STATE_INPUT 1 /* examples/cell.conf: [sensor gauge_x] probe_state */

static struct relay relays[2];
static int relay_stop = -1;
static pthread_t relay_th;

static int listen_on(int port)
{
	struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
	int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0), one = 1;

	ck_assert_int_ge(fd, 0);
	a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
	setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
	ck_assert_msg(bind(fd, (struct sockaddr *)&a, sizeof(a)) == 0, "bind %d: %s", port,
		      strerror(errno));
	ck_assert_int_eq(listen(fd, 4), 0);
	return fd;
}

static void relay_close(struct relay *r)
{
	if (r->down >= 0)
		close(r->down);
	if (r->up >= 0)
		close(r->up);
	r->down = r->up = -1;
	r->rn = 0;
}

/* Modbus TCP frames from the sim: MBAP (transaction 2, protocol 2, length 2, unit 1), then the
 * function code; a write-single-coil (5) answer echoes the address and 0xff00 or 0x0000. */
static void relay_parse(struct relay *r, const uint8_t *p, size_t n)
{
	if (n > sizeof(r->rx) - r->rn)
		n = sizeof(r->rx) - r->rn;
	memcpy(r->rx + r->rn, p, n);
	r->rn += n;
	while (r->rn >= 8) {
		size_t len = 6 + ((size_t)r->rx[4] << 8 | r->rx[5]);
		if (len > sizeof(r->rx)) {
			r->rn = 0;
			return;
		}
		if (r->rn < len)
			return;
		if (r->rx[7] == 5 && len >= 12) {
			atomic_store(&r->coil, r->rx[10] == 0xff);
			atomic_fetch_add(&r->coil_acks, 1);
			if (r->rx[10] == 0xff && atomic_load(&r->stuck_out) == 1)
				atomic_store(&r->stuck_out, 2);
		}
		memmove(r->rx, r->rx + len, r->rn - len);
		r->rn -= len;
	}
}

/* The daemon's frames (whole ones, as loopback delivers them): note its reads of the probe
 * state input (function 2 at PROBE_STATE_INPUT). */
static void relay_requests(struct relay *r, const uint8_t *p, size_t n)
{
	size_t off = 0;

	while (off + 12 <= n) {
		size_t len = 6 + ((size_t)p[off + 4] << 8 | p[off + 5]);
		if (p[off + 7] == 2 && (p[off + 8] << 8 | p[off + 9]) == PROBE_STATE_INPUT)
			r->probe_tid = p[off] << 8 | p[off + 1];
		off += len;
	}
}

/* The sim's answers, before they go on: a stuck probe still reads extended. */
static void relay_answers(struct relay *r, uint8_t *p, size_t n)
{
	size_t off = 0;

	while (off + 10 <= n) {
		size_t len = 6 + ((size_t)p[off + 4] << 8 | p[off + 5]);
		if (off + len > n)
			break;
		if (p[off + 7] == 2 && p[off + 8] == 1 &&
		    r->probe_tid == (p[off] << 8 | p[off + 1]) && atomic_load(&r->stuck_out) == 2 &&
		    atomic_load(&r->coil) == 0)
			p[off + 9] |= 1;
		off += len;
	}
}

static void *relay_main(void *arg)
{
	(void)arg;
	for (;;) {
		struct pollfd p[7];
		int i, n = 0;

		p[n++] = (struct pollfd){.fd = relay_stop, .events = POLLIN};
		for (i = 0; i < 2; i++) {
			p[n++] = (struct pollfd){.fd = relays[i].lfd, .events = POLLIN};
			p[n++] = (struct pollfd){.fd = relays[i].down, .events = POLLIN};
			p[n++] = (struct pollfd){.fd = relays[i].up, .events = POLLIN};
		}
		if (poll(p, (nfds_t)n, 200) < 0 && errno != EINTR)
			return NULL;
		if (p[0].revents)
			return NULL;
		for (i = 0; i < 2; i++) {
			struct relay *r = &relays[i];
			struct pollfd *q = &p[1 + 3 * i];
			uint8_t buf[2048];
			ssize_t k;

			if (q[0].revents & POLLIN) {
				int fd = accept4(r->lfd, NULL, NULL, SOCK_CLOEXEC);
				struct sockaddr_in a = {.sin_family = AF_INET,
							.sin_port = htons((uint16_t)r->sim_port)};
				if (fd < 0)
					continue;
				relay_close(r); /* the daemon reconnected: the old pair is dead */
				r->down = fd;
				a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
				r->up = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
				if (connect(r->up, (struct sockaddr *)&a, sizeof(a)) < 0)
					relay_close(r);
				atomic_fetch_add(&r->accepts, 1);
				continue;
			}
			if (q[1].revents & (POLLIN | POLLHUP | POLLERR)) {
				k = read(r->down, buf, sizeof(buf));
				if (k <= 0) {
					relay_close(r);
					continue;
				}
				relay_requests(r, buf, (size_t)k);
				if (!atomic_load(&r->silent) && write(r->up, buf, (size_t)k) != k)
					relay_close(r);
			}
			if (r->up >= 0 && (q[2].revents & (POLLIN | POLLHUP | POLLERR))) {
				k = read(r->up, buf, sizeof(buf));
				if (k <= 0) {
					relay_close(r);
					continue;
				}
				if (atomic_load(&r->silent))
					continue;
				relay_parse(r, buf, (size_t)k);
				relay_answers(r, buf, (size_t)k);
				if (write(r->down, buf, (size_t)k) != k)
					relay_close(r);
			}
		}
	}
}

static void relays_start(void)
{
	int i;

	relay_stop = eventfd(0, EFD_CLOEXEC);
	for (i = 0; i < 2; i++) {
		struct relay *r = &relays[i];
		memset(r, 0, sizeof(*r));
		r->down = r->up = -1;
		r->sim_port = i ? SIM_PORT_Y : SIM_PORT_X;
		r->lfd = listen_on(i ? PORT_Y : PORT_X);
		atomic_store(&r->coil, -1);
		r->probe_tid = -1;
	}
	ck_assert_int_eq(pthread_create(&relay_th, NULL, relay_main, NULL), 0);
}

static void relays_stop(void)
{
	uint64_t one = 1;
	int i;

	ck_assert_int_eq(write(relay_stop, &one, sizeof(one)), sizeof(one));
	pthread_join(relay_th, NULL);
	for (i = 0; i < 2; i++) {
		relay_close(&relays[i]);
		close(relays[i].lfd);
	}
	close(relay_stop);
}

/* ---- the encoder of q1 ---- */

static struct node_thread q1;
static const struct hc_encoder_cfg *q1_enc;
static _Atomic double q1_pos; /* where the sim's q1 is: the last target it was sent */
static atomic_uint q1_faults; /* HC_NODE_FAULT_* to apply at the next SYNC */
static int q1_factory;	      /* q1's node powers on as encoders ship: heartbeat off, event timer */

static void q1_on_sync(void *ctx, struct hc_co_node *node, uint32_t count)
{
	(void)ctx;
	(void)count;
	hc_co_node_set_faults(node, atomic_load(&q1_faults));
	hc_co_node_set_position(node, hc_sim_encoder_counts(q1_enc, atomic_load(&q1_pos)));
}

/* ---- the cell ---- */

enum ctl_mode {
	CTL_RELAY = 0, /* pass moves to the sim and its answers back */
	CTL_IGNORE,    /* the faulted move: never answered */
	CTL_FAIL,      /* the faulted move: accepted, then failed */
	CTL_OFFSET,    /* the faulted move: done, but q4 stops 0.5 deg off the target */
	CTL_STALE,     /* every move: stale, future and misaddressed answers first, then the
			* real one twice, 300 ms late */
};

struct answer {
	int64_t id;
	char msg[256];
};

/* The sim's seq of a relayed request -> the daemon's (the sim's seqs run 1, 2, ...). */
#define RELAYED 256

struct cell {
	char dir[64], dconf[256], sconf[256], state_dir[256], dlog[256], slog[256];
	char control[300];
	struct hc_config cfg;
	struct hc_proc sim, daemon;
	lcm_t *lcm;
	headcal_cycle_status_t_subscription_t *sub_status;
	headcal_move_request_t_subscription_t *sub_req;
	headcal_move_status_t_subscription_t *sub_mstatus;
	char ch_cmd[96], ch_status[96], ch_req[96], ch_mstatus[96];
	char ch_sim_req[96], ch_sim_status[96];

	/* the controller: the daemon's peer (ctl) and the sim's (up) */
	struct hc_link_key key;
	struct hc_link_ctrl ctl;
	int dropped; /* the daemon's requests that failed the controller's check */
	double next_announce;
	struct harness_link up;
	int64_t relayed[RELAYED];
	enum ctl_mode mode;
	int fault_move;	  /* which move of the cycle (1-based) the fault hits */
	int moves;	  /* move requests of the current cycle */
	int64_t last_seq; /* the daemon's last move request with joints */
	int64_t stop_seq; /* its last stop request (a request without joints), 0 none */
	int64_t faulted_seq;
	int64_t held_seq; /* CTL_STALE: the move held back, 0 none */
	double held_until;
	headcal_move_request_t held;
	double held_q[8];
	char held_name[8][16];
	char *held_names[8];
	int coil_first_move; /* the probe coil of axis x at the cycle's first move request */
	int violations;	     /* the daemon went on before the real done */
	char violation[256];

	/* what the daemon says */
	int64_t old_seq, future_seq; /* its counters link_old_seq, link_future_seq */
	struct answer ans[64];
	int n_ans;
	int64_t cur_id;
	int busy_seen, ended;
	int state, axis, fault;
	char msg[256];
	int end_fault;
	char end_msg[256];

	/* a fault to inject when the daemon reaches a state on an axis */
	int trig_state, trig_axis;
	double trig_delay, trig_at;
	void (*trig_fn)(struct cell *c);
	int triggered;
};

static void assert_logged(const struct cell *c, const char *what)
{
	char *log = harness_slurp(c->dlog, NULL);

	ck_assert_msg(strstr(log, what) != NULL, "'%s' is not in %s", what, c->dlog);
	free(log);
}

static void assert_running(struct cell *c)
{
	ck_assert_msg(!hc_proc_reap(&c->daemon), "headcald exited (status 0x%x); see %s",
		      c->daemon.status, c->dlog);
}

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const headcal_cycle_status_t *m,
		      void *user)
{
	struct cell *c = user;

	(void)rb;
	(void)ch;
	if (m->message &&
	    (!strncmp(m->message, "accepted:", 9) || !strncmp(m->message, "rejected:", 9))) {
		if (c->n_ans < (int)(sizeof(c->ans) / sizeof(c->ans[0]))) {
			c->ans[c->n_ans].id = m->request_id;
			snprintf(c->ans[c->n_ans].msg, sizeof(c->ans[0].msg), "%s", m->message);
			c->n_ans++;
		}
		return;
	}
	for (int i = 0; i < m->num_counters; i++) {
		if (!strcmp(m->counter_name[i], "link_old_seq"))
			c->old_seq = m->counter[i];
		if (!strcmp(m->counter_name[i], "link_future_seq"))
			c->future_seq = m->counter[i];
	}
	c->state = m->state;
	c->axis = m->axis;
	c->fault = m->fault;
	snprintf(c->msg, sizeof(c->msg), "%s", m->message ? m->message : "");
	if (c->cur_id && m->request_id == c->cur_id) {
		if (m->state != HEADCAL_CYCLE_STATUS_T_STATE_IDLE)
			c->busy_seen = 1;
		else if (c->busy_seen && !c->ended) {
			c->ended = 1;
			c->end_fault = m->fault;
			snprintf(c->end_msg, sizeof(c->end_msg), "%s", c->msg);
		}
	}
	if (c->held_seq && m->state != HEADCAL_CYCLE_STATUS_T_STATE_APPROACH &&
	    m->state != HEADCAL_CYCLE_STATUS_T_STATE_MOVING &&
	    m->state != HEADCAL_CYCLE_STATUS_T_STATE_TURNING && !c->violations++)
		snprintf(c->violation, sizeof(c->violation),
			 "the daemon went to %s while move %lld was not done", m->state_name,
			 (long long)c->held_seq);
	if (c->trig_fn && !c->triggered && !c->trig_at && m->state == c->trig_state &&
	    m->axis == c->trig_axis)
		c->trig_at = harness_now_s() + c->trig_delay;
}

/* A move status to the daemon, as its controller: its session, our nonce, signed. */
static void reply_move(struct cell *c, const char *robot, int64_t seq, int status, const char *msg)
{
	headcal_move_status_t m = {.utime = hc_clock_utime(),
				   .robot = (char *)robot,
				   .seq = seq,
				   .status = (int8_t)status,
				   .message = (char *)msg};
	uint8_t tag[HC_LINK_TAG_LEN];

	hc_link_ctrl_stamp(&c->ctl, &m);
	ck_assert_int_eq(hc_link_sign_status(&c->key, &m, tag), 0);
	headcal_move_status_t_publish(c->lcm, c->ch_mstatus, &m);
}

/* The controller's nonce, twice a second, as headcal sim announces its own: the daemon sends
 * nothing before it has heard one. */
static int quiet_controller; /* set: it does not announce itself */

static void announce(struct cell *c)
{
	if (quiet_controller || harness_now_s() < c->next_announce)
		return;
	c->next_announce = harness_now_s() + 0.5;
	reply_move(c, "cell1", 0, HEADCAL_MOVE_STATUS_T_IDLE, "");
}

/* Send a move request on to the sim's controller, under its robot name and our seq. */
static void forward(struct cell *c, const headcal_move_request_t *m, double q4_offset)
{
	headcal_move_request_t f = *m;
	double q[8];
	int64_t seq;
	int j;

	f.robot = (char *)"cellsim";
	for (j = 0; j < m->num_joints && j < 8; j++) {
		q[j] = m->target[j];
		if (!strcmp(m->joint_name[j], "q4"))
			q[j] += q4_offset;
		if (!strcmp(m->joint_name[j], "q1"))
			atomic_store(&q1_pos, q[j]);
	}
	f.target = m->num_joints ? q : NULL;
	seq = harness_link_sign(&c->up, &f);
	ck_assert_msg(seq > 0, "the sim's controller has not announced its nonce");
	c->relayed[seq % RELAYED] = m->seq;
	headcal_move_request_t_publish(c->lcm, c->ch_sim_req, &f);
}

static void on_daemon_move(const lcm_recv_buf_t *rb, const char *ch,
			   const headcal_move_request_t *m, void *user)
{
	struct cell *c = user;
	int faulted;

	(void)rb;
	(void)ch;
	if (hc_link_ctrl_check(&c->ctl, &c->key, m) != HC_LINK_OK) {
		c->dropped++; /* not the daemon's own, or not fresh: a controller ignores it */
		return;
	}
	if (m->num_joints == 0) { /* a stop: pass it on */
		c->stop_seq = m->seq;
		forward(c, m, 0);
		return;
	}
	if (c->held_seq && !c->violations++)
		snprintf(c->violation, sizeof(c->violation),
			 "move %lld was requested while move %lld was not done", (long long)m->seq,
			 (long long)c->held_seq);
	c->last_seq = m->seq;
	if (++c->moves == 1)
		c->coil_first_move = atomic_load(&relays[0].coil);
	faulted = c->moves == c->fault_move;
	if (faulted)
		c->faulted_seq = m->seq;
	switch (faulted || c->mode == CTL_STALE ? c->mode : CTL_RELAY) {
	case CTL_RELAY:
		forward(c, m, 0);
		break;
	case CTL_IGNORE:
		break;
	case CTL_FAIL:
		reply_move(c, "cell1", m->seq, HEADCAL_MOVE_STATUS_T_ACCEPTED, "");
		reply_move(c, "cell1", m->seq, HEADCAL_MOVE_STATUS_T_FAILED,
			   "drive q3: following error (servo off)");
		break;
	case CTL_OFFSET:
		forward(c, m, 0.5 * DEG);
		break;
	case CTL_STALE: {
		int j;
		/* the answers of an old move and of one not yet made, and another robot's */
		reply_move(c, "cell1", m->seq - 1, HEADCAL_MOVE_STATUS_T_DONE, "");
		reply_move(c, "cell1", m->seq - 1, HEADCAL_MOVE_STATUS_T_FAILED, "old");
		reply_move(c, "cell1", m->seq + 1, HEADCAL_MOVE_STATUS_T_DONE, "");
		reply_move(c, "cell2", m->seq, HEADCAL_MOVE_STATUS_T_DONE, "");
		reply_move(c, "cell2", m->seq, HEADCAL_MOVE_STATUS_T_FAILED, "not yours");
		c->held = *m;
		for (j = 0; j < m->num_joints && j < 8; j++) {
			c->held_q[j] = m->target[j];
			snprintf(c->held_name[j], sizeof(c->held_name[j]), "%s", m->joint_name[j]);
			c->held_names[j] = c->held_name[j];
		}
		c->held.target = c->held_q;
		c->held.joint_name = c->held_names;
		c->held_seq = m->seq;
		c->held_until = harness_now_s() + 0.3;
		break;
	}
	}
}

/* The sim's answers, checked as the daemon checks them, back to the daemon under its robot
 * name and seq (twice in CTL_STALE); its announcements teach us its nonce. */
static void on_sim_status(const lcm_recv_buf_t *rb, const char *ch, const headcal_move_status_t *m,
			  void *user)
{
	struct cell *c = user;
	int64_t seq = 0;

	(void)rb;
	(void)ch;
	if (m->seq > 0 && m->seq <= c->up.seq && m->seq > c->up.seq - RELAYED)
		seq = c->relayed[m->seq % RELAYED];
	if (harness_link_heard(&c->up, m, seq ? m->seq : 0) != HC_LINK_OK || !seq)
		return; /* an announcement, or not an answer to us */
	if (c->mode == CTL_OFFSET && seq == c->faulted_seq &&
	    m->status == HEADCAL_MOVE_STATUS_T_DONE)
		c->faulted_seq = -seq; /* done: the robot stands 0.5 deg off */
	if (seq == c->held_seq)
		return;
	reply_move(c, "cell1", seq, m->status, m->message);
	if (c->mode == CTL_STALE)
		reply_move(c, "cell1", seq, m->status, m->message);
}

/* Handle LCM and the timed actions for ms. */
static void pump(struct cell *c, int ms)
{
	double end = harness_now_s() + ms / 1000.0;

	do {
		lcm_handle_timeout(c->lcm, 20);
		announce(c);
		if (c->held_seq && harness_now_s() >= c->held_until) {
			/* the real move: stale answers must not have moved the daemon on */
			int64_t seq = c->held_seq;
			c->held_seq = 0;
			forward(c, &c->held, 0);
			(void)seq;
		}
		if (c->trig_at && harness_now_s() >= c->trig_at && !c->triggered) {
			c->triggered = 1;
			c->trig_fn(c);
		}
	} while (harness_now_s() < end);
}

/* A command on LCM (HEADCAL_CELL1_COMMAND), where only an abort may be taken. */
static void command(struct cell *c, int64_t id, int command, const char *robot, int8_t axis)
{
	int8_t axes[1] = {axis};
	headcal_command_t m = {.utime = hc_clock_utime(),
			       .robot = (char *)robot,
			       .request_id = id,
			       .command = (int8_t)command,
			       .num_axes = axis >= 0 ? 1 : 0,
			       .axes = axes};

	headcal_command_t_publish(c->lcm, c->ch_cmd, &m);
}

/* The answers to id on LCM so far. */
static int answers(const struct cell *c, int64_t id, const char **first)
{
	int i, n = 0;

	for (i = 0; i < c->n_ans; i++)
		if (c->ans[i].id == id) {
			if (!n && first)
				*first = c->ans[i].msg;
			n++;
		}
	return n;
}

/* Send a command on LCM (once: LCM on lo does not lose it) and wait for its next answer. */
static const char *ask_lcm(struct cell *c, int64_t id, int cmd, int8_t axis)
{
	const char *a = NULL;
	double t0 = harness_now_s();
	int before = answers(c, id, NULL);

	command(c, id, cmd, "cell1", axis);
	while (answers(c, id, NULL) == before && harness_now_s() - t0 < 10)
		pump(c, 50);
	ck_assert_msg(answers(c, id, NULL) > before, "no answer to command %lld; see %s",
		      (long long)id, c->dlog);
	for (int i = c->n_ans - 1; i >= 0; i--)
		if (c->ans[i].id == id) {
			a = c->ans[i].msg;
			break;
		}
	fprintf(stderr, "LCM command %lld: %s\n", (long long)id, a ? a : "(no answer)");
	return a;
}

/* A request line on the control socket: its answer (valid until the next call), the
 * daemon's request id in *id when not NULL. */
static const char *ask_line(struct cell *c, const char *line, int64_t *id)
{
	static char msg[256];

	harness_control_line(c->control, line, msg, sizeof(msg), id);
	fprintf(stderr, "%s: %s\n", line, msg);
	return msg;
}

/* A command on the control socket, axis x for a start. */
static const char *ask(struct cell *c, enum hc_control_command cmd, int64_t *id)
{
	static const char *const names[] = {"", "start", "abort", "confirm"};
	struct hc_control_request q = {.command = cmd};
	static char msg[256];

	if (cmd == HC_CONTROL_START) {
		q.n_axes = 1;
		q.axes[0] = 0;
	}
	harness_control(c->control, &q, msg, sizeof(msg), id);
	fprintf(stderr, "%s: %s\n", names[cmd], msg);
	return msg;
}

/* Start a calibration of axis x with the controller in mode, the fault on move k. */
static void start(struct cell *c, enum ctl_mode mode, int fault_move)
{
	const char *a;

	c->mode = mode;
	c->fault_move = fault_move;
	c->moves = 0;
	c->faulted_seq = 0;
	c->stop_seq = 0;
	c->busy_seen = c->ended = 0;
	c->triggered = 0;
	c->trig_at = 0;
	a = ask(c, HC_CONTROL_START, &c->cur_id);
	ck_assert_msg(!strncmp(a, "accepted: started", 17), "start: %s", a);
}

/* Follow the cycle of cur_id to its end; returns its fault code. */
static int wait_end(struct cell *c, double timeout_s)
{
	double t0 = harness_now_s();

	while (!c->ended && harness_now_s() - t0 < timeout_s) {
		pump(c, 100);
		assert_running(c);
	}
	ck_assert_msg(c->ended, "calibration %lld did not end within %.0f s (%s: %s); see %s",
		      (long long)c->cur_id, timeout_s, c->msg, c->dlog, c->dlog);
	fprintf(stderr, "calibration %lld ended: fault %d, '%s' (%.1f s)\n", (long long)c->cur_id,
		c->end_fault, c->end_msg, harness_now_s() - t0);
	return c->end_fault;
}

/* A calibration that must work: the fault has cleared. */
static void calibrate_ok(struct cell *c)
{
	c->trig_fn = NULL;
	start(c, CTL_RELAY, 0);
	ck_assert_msg(wait_end(c, 120) == HEADCAL_CYCLE_STATUS_T_FAULT_NONE,
		      "calibration %lld after the fault: %s; see %s", (long long)c->cur_id,
		      c->end_msg, c->dlog);
	ck_assert_msg(strstr(c->end_msg, "calibration done: result") != NULL, "%s", c->end_msg);
}

static void daemon_start(struct cell *c)
{
	char exe[512];
	char *argv[] = {exe, "--config", c->dconf, NULL};
	struct hc_error err = {0};
	int fd = open(c->dlog, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);

	snprintf(exe, sizeof(exe), "%s", harness_bin("headcald"));
	ck_assert_int_eq(
	    hc_proc_start(&c->daemon, "headcald", argv, fd, HC_PROC_READY_NOTIFY, c->dir, &err), 0);
	close(fd);
	ck_assert_msg(hc_proc_wait_ready(&c->daemon, 60000, -1, &err) == 0, "%s; see %s", err.msg,
		      c->dlog);
	pump(c, 300); /* the first status */
}

static void cell_start(struct cell *c, const struct hc_cfg_override *extra, int n_extra)
{
	char src[512], bus[100], truth[256], px[16], py[16], sx[16], sy[16], exe[512];
	struct hc_cfg_override ov[32];
	struct hc_error err = {0};
	int n = 0, i, fd;

	memset(c, 0, sizeof(*c));
	c->state = -1;
	snprintf(c->dir, sizeof(c->dir), "/tmp/hc-live-XXXXXX");
	ck_assert_ptr_nonnull(mkdtemp(c->dir));
	snprintf(bus, sizeof(bus), "%s/bus", c->dir);
	ck_assert_int_eq(mkdir(bus, 0700), 0);
	snprintf(c->state_dir, sizeof(c->state_dir), "%s/state", c->dir);
	snprintf(truth, sizeof(truth), "%s/truth.json", c->dir);
	snprintf(c->dconf, sizeof(c->dconf), "%s/cell.conf", c->dir);
	snprintf(c->sconf, sizeof(c->sconf), "%s/sim.conf", c->dir);
	snprintf(c->dlog, sizeof(c->dlog), "%s/headcald.log", c->dir);
	snprintf(c->slog, sizeof(c->slog), "%s/sim.log", c->dir);
	snprintf(src, sizeof(src), "%s/examples/cell.conf", getenv("HEADCAL_SOURCE_DIR"));
	snprintf(px, sizeof(px), "%d", PORT_X);
	snprintf(py, sizeof(py), "%d", PORT_Y);
	snprintf(sx, sizeof(sx), "%d", SIM_PORT_X);
	snprintf(sy, sizeof(sy), "%d", SIM_PORT_Y);

	/* the daemon's config: quick cycles and timeouts; a loaded 2-core host can stall a
	 * process for a second, so the heartbeat and stall limits stay generous */
	{
		const struct hc_cfg_override def[] = {
		    {"can", "bus", bus},
		    {"can", "heartbeat_timeout_ms", "5000"},
		    {"can", "sdo_timeout_ms", "3000"},
		    {"daemon", "state_dir", c->state_dir},
		    {"daemon", "stall_ms", "5000"},
		    {"daemon", "encoder_grace_ms", "3000"},
		    {"modbus gw_x", "port", px},
		    {"modbus gw_y", "port", py},
		    {"cycle", "repeats", "1"},
		    {"cycle", "settle_time_s", "0.1"},
		    {"cycle", "settle_timeout_s", "3"},
		    {"cycle", "probe_timeout_s", "3"},
		    {"motion", "move_timeout_s", "3"},
		    {"sim", "speed_deg_s", "360"},
		    {"sim", "accel_deg_s2", "3000"},
		    {"sim", "truth_file", truth},
		    {"sim joint q1", "servo_sigma_mm", "0"},
		};
		int k;
		for (i = 0; i < (int)(sizeof(def) / sizeof(def[0])); i++) {
			for (k = 0; k < n_extra; k++)
				if (!strcmp(extra[k].section, def[i].section) &&
				    !strcmp(extra[k].key, def[i].key))
					break;
			if (k == n_extra) /* a test's own value wins */
				ov[n++] = def[i];
		}
	}
	for (i = 0; i < n_extra; i++)
		ov[n++] = extra[i];
	ck_assert_msg(hc_cfg_rewrite(src, c->dconf, ov, n, &err) == 0, "%s", err.msg);
	/* the link key (the sim's config below shares it) and the control socket */
	harness_trust(c->dconf, c->dir, c->control, sizeof(c->control));
	/* the sim's: its controller under another name (the test relays), its sensors on their
	 * own ports (the test relays), its q1 encoder out of the way (the test serves q1) */
	ov[n++] = (struct hc_cfg_override){"robot", "name", "cellsim"};
	ov[n++] = (struct hc_cfg_override){"modbus gw_x", "port", sx};
	ov[n++] = (struct hc_cfg_override){"modbus gw_y", "port", sy};
	ov[n++] = (struct hc_cfg_override){"encoder q1", "node_id", "9"};
	ck_assert_msg(hc_cfg_rewrite(c->dconf, c->sconf, ov + n - 4, 4, &err) == 0, "%s", err.msg);
	ck_assert_msg(hc_config_load(c->dconf, &c->cfg, &err) == 0, "%s", err.msg);
	ck_assert_msg(hc_link_key_load(c->cfg.cycle.key_file, &c->key, &err) == 0, "%s", err.msg);
	ck_assert_int_eq(hc_link_ctrl_init(&c->ctl, "cell1"), 0);
	harness_link_open(&c->up, c->cfg.cycle.key_file, "cellsim");

	hc_channel(c->ch_cmd, sizeof(c->ch_cmd), "cell1", "COMMAND");
	hc_channel(c->ch_status, sizeof(c->ch_status), "cell1", "STATUS");
	hc_channel(c->ch_req, sizeof(c->ch_req), "cell1", "MOVE_REQUEST");
	hc_channel(c->ch_mstatus, sizeof(c->ch_mstatus), "cell1", "MOVE_STATUS");
	hc_channel(c->ch_sim_req, sizeof(c->ch_sim_req), "cellsim", "MOVE_REQUEST");
	hc_channel(c->ch_sim_status, sizeof(c->ch_sim_status), "cellsim", "MOVE_STATUS");
	c->lcm = lcm_create(NULL);
	ck_assert_ptr_nonnull(c->lcm);
	c->sub_status = headcal_cycle_status_t_subscribe(c->lcm, c->ch_status, on_status, c);
	c->sub_req = headcal_move_request_t_subscribe(c->lcm, c->ch_req, on_daemon_move, c);
	c->sub_mstatus =
	    headcal_move_status_t_subscribe(c->lcm, c->ch_sim_status, on_sim_status, c);

	relays_start();
	/* q1: where the sim starts it (hc_sim.h: at the planner's height) */
	for (i = 0; i < c->cfg.can.n_encoders; i++)
		if (c->cfg.can.enc[i].joint_index == 0)
			q1_enc = &c->cfg.can.enc[i];
	ck_assert_ptr_nonnull(q1_enc);
	atomic_store(&q1_pos, c->cfg.planner.height);
	atomic_store(&q1_faults, 0);
	{
		/* q1 is prismatic: a CiA 406 linear encoder, its step (6005h:01) in nm */
		struct hc_co_node_cfg nc = {.node_id = q1_enc->node_id,
					    .tpdo = q1_enc->tpdo,
					    .linear = q1_enc->prismatic,
					    .step_nm =
						(uint32_t)(1e9 / q1_enc->counts_per_unit + 0.5),
					    .resolution = (uint32_t)q1_enc->counts_per_unit,
					    .range = (uint32_t)q1_enc->range,
					    .heartbeat_ms = q1_enc->heartbeat_timeout_ms / 4,
					    .autostart = !c->cfg.can.nmt_start};
		if (q1_factory) { /* the daemon must configure it, at start and after a reboot */
			nc.heartbeat_ms = 0;
			nc.tpdo_type = 254;
			nc.event_timer_ms = 100;
		}
		memset(&q1, 0, sizeof(q1));
		q1.node[0] = hc_co_node_create(&nc);
		ck_assert_ptr_nonnull(q1.node[0]);
		q1.n = 1;
		q1.on_sync = q1_on_sync;
		node_thread_start(&q1, bus);
	}

	snprintf(exe, sizeof(exe), "%s", harness_bin("headcal"));
	{
		char *argv[] = {exe, "sim", "--config", c->sconf, NULL};
		fd = open(c->slog, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
		ck_assert_int_eq(
		    hc_proc_start(&c->sim, "headcal-sim", argv, fd, HC_PROC_READY_FD, c->dir, &err),
		    0);
		close(fd);
		ck_assert_msg(hc_proc_wait_ready(&c->sim, 60000, -1, &err) == 0, "%s; see %s",
			      err.msg, c->slog);
	}
	{
		/* the sim's controller announces its nonce twice a second: nothing can be
		 * relayed before it has */
		double t0 = harness_now_s();
		while (!c->up.d.peer_nonce && harness_now_s() - t0 < 10)
			pump(c, 50);
		ck_assert_msg(c->up.d.peer_nonce, "no announcement from the sim; see %s", c->slog);
	}
	daemon_start(c);
}

static void cell_stop(struct cell *c)
{
	assert_running(c);
	ck_assert_msg(hc_proc_stop(&c->daemon, 20000) == 0, "headcald did not exit 0 on SIGTERM");
	hc_proc_stop(&c->sim, 10000);
	ck_assert_int_eq(node_thread_stop(&q1), 0);
	relays_stop();
	/* the generated stubs' subscriptions are freed only by their unsubscribe */
	headcal_cycle_status_t_unsubscribe(c->lcm, c->sub_status);
	headcal_move_request_t_unsubscribe(c->lcm, c->sub_req);
	headcal_move_status_t_unsubscribe(c->lcm, c->sub_mstatus);
	lcm_destroy(c->lcm);
	harness_remove_dir(c->dir);
}

/* The cycle's number of the move the daemon sent with seq on the wire: its log says
 * "move N (seq S): ..." for each. */
static long cycle_move(const struct cell *c, int64_t seq)
{
	char *log = harness_slurp(c->dlog, NULL), want[48];
	const char *p = log;
	long n = -1;

	snprintf(want, sizeof(want), " (seq %lld): ", (long long)seq);
	while ((p = strstr(p, "move ")) && n < 0) {
		long k;
		int used = 0;
		if (sscanf(p, "move %ld%n", &k, &used) == 1 &&
		    !strncmp(p + used, want, strlen(want)))
			n = k;
		p += 5;
	}
	free(log);
	ck_assert_msg(n > 0, "no move with seq %lld in %s", (long long)seq, c->dlog);
	return n;
}

/* The safe state after a motion fault: a stop request after the move out (a stop has a seq
 * of its own), the probe in. */
static void assert_stopped(struct cell *c, int64_t seq)
{
	pump(c, 200);
	ck_assert_msg(c->stop_seq > seq, "no stop request after move %lld (last stop: %lld)",
		      (long long)seq, (long long)c->stop_seq);
	ck_assert_msg(atomic_load(&relays[0].coil) != 1, "the probe of axis x was left extended");
	ck_assert_int_eq(c->state, HEADCAL_CYCLE_STATUS_T_STATE_IDLE);
}

/* ---- 1. motion ---- */

START_TEST(move_never_answered)
{
	struct cell c;
	char want[128];

	cell_start(&c, NULL, 0);
	start(&c, CTL_IGNORE, 2); /* the station move */
	ck_assert_int_eq(wait_end(&c, 30), HEADCAL_CYCLE_STATUS_T_FAULT_TIMEOUT);
	snprintf(want, sizeof(want),
		 "move %ld (axis x) not done in 3.0 s: the controller did not answer",
		 cycle_move(&c, c.faulted_seq));
	ck_assert_msg(strstr(c.end_msg, want) != NULL, "'%s', want '%s'", c.end_msg, want);
	assert_stopped(&c, c.faulted_seq);
	assert_logged(&c, "calibration stopped (move-timeout): ");
	assert_logged(&c, want);
	calibrate_ok(&c);
	cell_stop(&c);
}
END_TEST

START_TEST(move_failed)
{
	struct cell c;
	char want[160];

	cell_start(&c, NULL, 0);
	start(&c, CTL_FAIL, 3); /* the turn between the two readings */
	ck_assert_int_eq(wait_end(&c, 30), HEADCAL_CYCLE_STATUS_T_FAULT_MOTION);
	snprintf(want, sizeof(want), "move %ld failed: drive q3: following error (servo off)",
		 cycle_move(&c, c.faulted_seq));
	ck_assert_msg(strstr(c.end_msg, want) != NULL, "'%s', want '%s'", c.end_msg, want);
	assert_stopped(&c, c.faulted_seq);
	assert_logged(&c, "calibration stopped (move-failed): ");
	assert_logged(&c, want);
	/* the probe went out and in once before the turn: its coil answers were seen */
	ck_assert_int_ge(atomic_load(&relays[0].coil_acks), 2);
	calibrate_ok(&c);
	cell_stop(&c);
}
END_TEST

START_TEST(never_settles)
{
	struct cell c;
	const char *at;
	double off;

	cell_start(&c, NULL, 0);
	start(&c, CTL_OFFSET, 2); /* done at the station, but q4 0.5 deg off */
	ck_assert_int_eq(wait_end(&c, 30), HEADCAL_CYCLE_STATUS_T_FAULT_TIMEOUT);
	ck_assert_msg(c.faulted_seq < 0, "the controller never said done");
	ck_assert_msg(strstr(c.end_msg, "the robot did not settle at the station of axis x in "
					"3.0 s (joint 4 is ") != NULL,
		      "%s", c.end_msg);
	at = strstr(c.end_msg, "joint 4 is ");
	ck_assert_int_eq(sscanf(at, "joint 4 is %lf deg", &off), 1);
	ck_assert_msg(fabs(off - 0.5) < 0.01, "q4 is %.4f deg off, want 0.5", off);
	assert_stopped(&c, -c.faulted_seq);
	assert_logged(&c, "calibration stopped (settle-timeout): ");
	calibrate_ok(&c);
	cell_stop(&c);
}
END_TEST

/* A controller that has not announced its nonce when the first move is due: the move waits
 * for the announcement and goes out with it; a controller that never announces fails the
 * move after 1.5 s, and nothing goes out. */
START_TEST(controller_announces_late)
{
	struct cell c;
	const char *want = "move 1 failed: the robot controller has not announced itself: no "
			   "authenticated status on HEADCAL_CELL1_MOVE_STATUS";
	double t0;

	quiet_controller = 1;
	cell_start(&c, NULL, 0);
	start(&c, CTL_RELAY, 0);
	t0 = harness_now_s();
	ck_assert_int_eq(wait_end(&c, 30), HEADCAL_CYCLE_STATUS_T_FAULT_MOTION);
	ck_assert_msg(harness_now_s() - t0 > 1.2, "the move failed after %.3f s, not 1.5 s",
		      harness_now_s() - t0);
	ck_assert_msg(strstr(c.end_msg, want), "'%s', want '%s'", c.end_msg, want);
	ck_assert_int_eq(c.moves, 0);
	assert_logged(&c, want);
	/* a daemon started again, the controller heard only once the calibration runs */
	ck_assert_int_eq(hc_proc_stop(&c.daemon, 20000), 0);
	daemon_start(&c);
	start(&c, CTL_RELAY, 0);
	pump(&c, 500);
	ck_assert_int_eq(c.moves, 0);
	quiet_controller = 0;
	ck_assert_msg(wait_end(&c, 120) == HEADCAL_CYCLE_STATUS_T_FAULT_NONE, "%s; see %s",
		      c.end_msg, c.dlog);
	ck_assert_int_eq(c.moves, 4);
	assert_logged(&c, "move 1 waits for the controller's announcement");
	cell_stop(&c);
}
END_TEST

/* ---- 2. commands and move status out of order ---- */

static void assert_answer(struct cell *c, enum hc_control_command cmd, const char *want)
{
	const char *a = ask(c, cmd, NULL);

	ck_assert_msg(!strncmp(a, want, strlen(want)), "'%s', want '%s'", a, want);
}

static void assert_lcm_answer(struct cell *c, int64_t id, int cmd, int8_t axis, const char *want)
{
	const char *a = ask_lcm(c, id, cmd, axis);

	ck_assert_msg(!strncmp(a, want, strlen(want)), "command %lld: '%s', want '%s'",
		      (long long)id, a, want);
}

/* Wait until a calibration of cur_id has sent its first move. */
static void wait_first_move(struct cell *c)
{
	double t0 = harness_now_s();

	while (c->moves < 1 && harness_now_s() - t0 < 30)
		pump(c, 20);
	ck_assert_msg(c->moves >= 1, "no move request 30 s after the start; see %s", c->dlog);
}

START_TEST(commands_out_of_order)
{
	/* an HMI's stop button may abort on LCM here; start and confirm there never work */
	const struct hc_cfg_override ov[] = {{"lcm", "commands", "abort"}};
	struct cell c;
	const char *first = NULL;
	char line[2 * HC_CONTROL_LINE_MAX];
	int fd, n;

	cell_start(&c, ov, 1);
	/* on the control socket: commands that do not fit the state, or are not commands */
	assert_answer(&c, HC_CONTROL_ABORT, "rejected: no calibration is running");
	assert_answer(&c, HC_CONTROL_CONFIRM,
		      "rejected: no manual step is waiting for a confirm (idle)");
	first = ask_line(&c, "{\"command\":\"dance\"}", NULL);
	ck_assert_str_eq(first, "rejected: command must be \"start\", \"abort\", \"confirm\" or "
				"\"verify\"");
	first = ask_line(&c, "{\"command\":\"start\",\"axes\":[\"z\"]}", NULL);
	ck_assert_str_eq(first, "rejected: an axis is \"x\" or \"y\"");
	/* one command a connection: a second one behind the first is never executed */
	fd = hc_control_connect(c.control);
	ck_assert_int_ge(fd, 0);
	snprintf(line, sizeof(line), "{\"command\":\"abort\"}\n{\"command\":\"start\"}\n");
	ck_assert_int_eq(write(fd, line, strlen(line)), (ssize_t)strlen(line));
	n = hc_control_read_line(fd, line, sizeof(line), 10000);
	ck_assert_msg(n > 0 && strstr(line, "rejected: no calibration is running"), "%s", line);
	ck_assert_int_eq(hc_control_read_line(fd, line, sizeof(line), 10000), 0);
	close(fd);
	/* on LCM: a start is refused, and so is another robot's abort (two names that map to
	 * one channel) */
	assert_lcm_answer(&c, 11, HEADCAL_COMMAND_T_START, HEADCAL_COMMAND_T_AXIS_X,
			  "rejected: start and confirm are taken only on the control socket "
			  "(headcal start, headcal confirm)");
	command(&c, 15, HEADCAL_COMMAND_T_ABORT, "cell2", -1);
	pump(&c, 1000);
	ck_assert_int_eq(answers(&c, 15, NULL), 0);
	assert_logged(&c, "command for robot 'cell2' ignored (this is cell1)");
	assert_lcm_answer(&c, 12, HEADCAL_COMMAND_T_ABORT, -1,
			  "rejected: no calibration is running");
	ck_assert_int_eq(c.state, HEADCAL_CYCLE_STATUS_T_STATE_IDLE);
	ck_assert_int_eq(c.moves, 0);

	/* a calibration whose controller answers out of order: for every move first the old
	 * move's done and failed, the next one's done and another robot's done and failed,
	 * then 300 ms later the real answers, each twice */
	start(&c, CTL_STALE, 0);
	assert_answer(&c, HC_CONTROL_START, "rejected: a calibration is already running (");
	assert_answer(&c, HC_CONTROL_CONFIRM,
		      "rejected: no manual step is waiting for a confirm (");
	/* a late duplicate of a refused LCM command: refused again, in the same words, and
	 * nothing else happens (only executed commands are kept as seen; an abort is never
	 * deduplicated, so its late duplicate is not sent here: it would abort, below) */
	wait_first_move(&c);
	command(&c, 11, HEADCAL_COMMAND_T_START, "cell1", HEADCAL_COMMAND_T_AXIS_X);
	pump(&c, 1000);
	ck_assert_int_eq(answers(&c, 11, &first), 2);
	ck_assert_str_eq(c.ans[c.n_ans - 1].msg, first);
	ck_assert_msg(wait_end(&c, 60) == HEADCAL_CYCLE_STATUS_T_FAULT_NONE, "%s; see %s",
		      c.end_msg, c.dlog);
	ck_assert_msg(c.violations == 0, "%s", c.violation);
	ck_assert_int_eq(c.moves, 4); /* approach, station, turn, depart */
	/* the old and future answers were dropped and counted */
	pump(&c, 300);
	ck_assert_msg(c.old_seq >= 3 && c.future_seq >= 4,
		      "link_old_seq %lld, link_future_seq %lld", (long long)c.old_seq,
		      (long long)c.future_seq);
	ck_assert_int_eq(c.dropped, 0);

	/* an abort while a move is out, on the control socket */
	start(&c, CTL_RELAY, 0);
	wait_first_move(&c);
	assert_answer(&c, HC_CONTROL_ABORT, "accepted: aborting");
	ck_assert_int_eq(wait_end(&c, 30), HEADCAL_CYCLE_STATUS_T_FAULT_ABORTED);
	ck_assert_msg(!strncmp(c.end_msg, "aborted by request (", 20), "%s", c.end_msg);
	assert_stopped(&c, c.last_seq);
	assert_logged(&c, "calibration stopped (aborted): aborted by request");
	/* and on LCM; its resend under the same id later aborts again: an abort is idempotent
	 * and never deduplicated, so that nobody can make it "seen before" (docs/security.md) */
	start(&c, CTL_RELAY, 0);
	wait_first_move(&c);
	assert_lcm_answer(&c, 32, HEADCAL_COMMAND_T_ABORT, -1, "accepted: aborting");
	ck_assert_int_eq(wait_end(&c, 30), HEADCAL_CYCLE_STATUS_T_FAULT_ABORTED);
	assert_stopped(&c, c.last_seq);
	start(&c, CTL_RELAY, 0);
	wait_first_move(&c);
	assert_lcm_answer(&c, 32, HEADCAL_COMMAND_T_ABORT, -1, "accepted: aborting");
	ck_assert_int_eq(answers(&c, 32, NULL), 2);
	ck_assert_msg(wait_end(&c, 30) == HEADCAL_CYCLE_STATUS_T_FAULT_ABORTED,
		      "the resent abort did not abort: %s; see %s", c.end_msg, c.dlog);
	assert_stopped(&c, c.last_seq);
	cell_stop(&c);
}
END_TEST

/* ---- 3. the sensor and an encoder stop mid-cycle ---- */

static void go_silent(struct cell *c)
{
	(void)c;
	fprintf(stderr, "the Modbus gateway of axis x goes silent\n");
	atomic_store(&relays[0].silent, 1);
}

START_TEST(sensor_silent_mid_read)
{
	/* a reading of 50 samples 20 ms apart: the gateway stops answering inside it */
	const struct hc_cfg_override ov[] = {{"sensor gauge_x", "samples", "50"},
					     {"sensor gauge_x", "sample_interval_ms", "20"}};
	struct cell c;

	cell_start(&c, ov, 2);
	c.trig_state = HEADCAL_CYCLE_STATUS_T_STATE_READING;
	c.trig_axis = HEADCAL_CYCLE_STATUS_T_AXIS_X;
	c.trig_delay = 0.2;
	c.trig_fn = go_silent;
	start(&c, CTL_RELAY, 0);
	ck_assert_int_eq(wait_end(&c, 60), HEADCAL_CYCLE_STATUS_T_FAULT_SENSOR);
	ck_assert(c.triggered);
	ck_assert_msg(strstr(c.end_msg, "axis x pair 1 reading 1 rejected: sensor 'gauge_x'"), "%s",
		      c.end_msg);
	assert_logged(&c, "calibration stopped (read): axis x pair 1 reading 1 rejected");
	pump(&c, 200);
	ck_assert_int_gt(c.stop_seq, c.last_seq);
	/* the retraction could not reach the gateway: the probe is still out, and said */
	ck_assert_int_eq(atomic_load(&relays[0].coil), 1);
	ck_assert_msg(strstr(c.end_msg, "; probe retraction failed"), "%s", c.end_msg);
	/* the gateway answers again: the daemon reconnects, retracts that probe before the
	 * first move, and calibrates */
	atomic_store(&relays[0].silent, 0);
	calibrate_ok(&c);
	ck_assert_msg(c.coil_first_move == 0, "the robot was moved with the probe out (coil %d)",
		      c.coil_first_move);
	ck_assert_int_eq(atomic_load(&relays[0].coil), 0);
	cell_stop(&c);
}
END_TEST

/* The probe of axis x goes out, then never reads back retracted (examples/cell.conf reads
 * it back on discrete input 1; the relay makes that input say 1 once the coil is off): the
 * retraction after the reading fails with the bus's words, the robot is stopped and not moved
 * again; the next start tries the retraction first and moves nothing either; once the probe
 * reads back in, the daemon calibrates. */
START_TEST(probe_not_read_back_retracted)
{
	struct cell c;
	int moves;

	cell_start(&c, NULL, 0);
	atomic_store(&relays[0].stuck_out, 1);
	start(&c, CTL_RELAY, 0);
	ck_assert_int_eq(wait_end(&c, 60), HEADCAL_CYCLE_STATUS_T_FAULT_SENSOR);
	ck_assert_int_eq(atomic_load(&relays[0].stuck_out), 2);
	ck_assert_msg(strstr(c.end_msg, "the probe of axis x did not retract: sensor 'gauge_x' "
					"(bus 'gw_x'") != NULL,
		      "%s", c.end_msg);
	ck_assert_msg(
	    strstr(c.end_msg,
		   "probe not read back retracted within 1.0 s: discrete input 1 reads 1") != NULL,
	    "%s", c.end_msg);
	ck_assert_msg(strstr(c.end_msg, "; probe retraction failed"), "%s", c.end_msg);
	assert_logged(&c, "calibration stopped (probe): the probe of axis x did not retract");
	ck_assert_int_eq(c.moves, 2); /* approach, station: then the reading, then the fault */
	moves = c.moves;
	pump(&c, 2000);
	ck_assert_int_eq(c.moves, moves);
	ck_assert_int_gt(c.stop_seq, c.last_seq); /* a stop after the last move */
	/* the next start retracts first: still not read back, nothing moves */
	start(&c, CTL_RELAY, 0);
	ck_assert_int_eq(wait_end(&c, 60), HEADCAL_CYCLE_STATUS_T_FAULT_SENSOR);
	ck_assert_msg(strstr(c.end_msg, "the probe of axis x (left extended by the last "
					"calibration) did not retract") != NULL,
		      "%s", c.end_msg);
	pump(&c, 1000);
	ck_assert_int_eq(c.moves, 0);
	/* the probe reads back in again: the daemon calibrates */
	atomic_store(&relays[0].stuck_out, 0);
	calibrate_ok(&c);
	ck_assert_msg(c.coil_first_move == 0, "the robot was moved with the probe out (coil %d)",
		      c.coil_first_move);
	cell_stop(&c);
}
END_TEST

/* The fault the next trigger gives q1's node (HC_NODE_FAULT_*), and how it is told. */
static int q1_fault_to_inject;
static const char *q1_fault_words;

static void inject_q1_fault(struct cell *c)
{
	(void)c;
	fprintf(stderr, "the encoder of q1 %s\n", q1_fault_words);
	atomic_store(&q1_faults, q1_fault_to_inject);
}

/* q1's node stops something (fault) while the robot settles at the x station: the daemon must
 * fault with "encoder of joint q1: <why>", stop the robot, see the encoder come back once the
 * fault clears, and calibrate again. Detection: 1.5 s timeout, then 0.5 s of grace; a cycle
 * of 4 readings of 1 s each outlasts it. */
static void encoder_fault_mid_cycle(int fault, const char *words, const char *why)
{
	const struct hc_cfg_override ov[] = {
	    {"can", "heartbeat_timeout_ms", "1500"},
	    {"daemon", "encoder_grace_ms", "500"},
	    {"cycle", "repeats", "2"},
	    {"sensor gauge_x", "samples", "50"},
	    {"sensor gauge_x", "sample_interval_ms", "20"},
	};
	struct cell c;
	char msg[128], line[192];
	double t0;
	char *log = NULL;

	snprintf(msg, sizeof(msg), "encoder of joint q1: %s", why);
	snprintf(line, sizeof(line), "calibration stopped (encoder): %s", msg);
	q1_fault_to_inject = fault;
	q1_fault_words = words;
	cell_start(&c, ov, 5);
	c.trig_state = HEADCAL_CYCLE_STATUS_T_STATE_SETTLING;
	c.trig_axis = HEADCAL_CYCLE_STATUS_T_AXIS_X;
	c.trig_fn = inject_q1_fault;
	start(&c, CTL_RELAY, 0);
	ck_assert_int_eq(wait_end(&c, 60), HEADCAL_CYCLE_STATUS_T_FAULT_ENCODER);
	ck_assert_str_eq(c.end_msg, msg);
	assert_logged(&c, line);
	assert_stopped(&c, c.last_seq);
	atomic_store(&q1_faults, 0);
	t0 = harness_now_s();
	do {
		pump(&c, 200);
		free(log);
		log = harness_slurp(c.dlog, NULL);
	} while (!strstr(log, "every encoder answers again") && harness_now_s() - t0 < 15);
	ck_assert_msg(strstr(log, "every encoder answers again"), "q1 never came back; see %s",
		      c.dlog);
	free(log);
	calibrate_ok(&c);
	cell_stop(&c);
}

START_TEST(encoder_heartbeat_stops)
{
	encoder_fault_mid_cycle(HC_NODE_FAULT_NO_HEARTBEAT, "stops its heartbeat",
				"heartbeat lost");
}
END_TEST

/* TPDOs stop while the heartbeat goes on: the position is stale, not the node gone. */
START_TEST(encoder_tpdos_stop)
{
	encoder_fault_mid_cycle(HC_NODE_FAULT_NO_TPDO,
				"stops answering SYNC (its heartbeat goes on)",
				"no valid position");
}
END_TEST

/* q1's node resets (an NMT reset from another endpoint: the emulator restores its power-on
 * values, the makers' defaults here, and sends its boot-up) while the robot settles at the x
 * station: the calibration fails at once naming the node, the robot is stopped and the probe
 * retracted; the daemon configures the node again by itself (no restart) and calibrates. */
static void reset_q1(struct cell *c)
{
	struct hc_can_opts o = {.backend = HC_CAN_LOCAL};
	struct hc_error err = {0};
	struct hc_can *can;
	struct can_frame f;

	snprintf(o.name, sizeof(o.name), "%s/bus", c->dir);
	can = hc_can_open(&o, NULL, 0, &err);
	ck_assert_msg(can != NULL, "%s", err.msg);
	fprintf(stderr, "the encoder of q1 (node %d) resets\n", q1_enc->node_id);
	hc_co_nmt_frame(&f, HC_NMT_RESET_NODE, q1_enc->node_id);
	ck_assert_int_eq(hc_can_send(can, &f), 0);
	hc_can_close(can);
}

START_TEST(encoder_reboots)
{
	const struct hc_cfg_override ov[] = {
	    {"can", "heartbeat_timeout_ms", "1500"},
	    {"daemon", "encoder_grace_ms", "500"},
	    {"cycle", "repeats", "2"},
	    {"sensor gauge_x", "samples", "50"},
	    {"sensor gauge_x", "sample_interval_ms", "20"},
	};
	struct cell c;
	char msg[128], line[192], again[128];
	double t0;
	char *log = NULL;

	q1_factory = 1;
	cell_start(&c, ov, 5);
	snprintf(msg, sizeof(msg), "encoder of joint q1 (node %d) rebooted (boot-up)",
		 q1_enc->node_id);
	snprintf(line, sizeof(line), "calibration stopped (encoder): %s", msg);
	snprintf(again, sizeof(again), "encoder q1 (node %d) configured again after its reboot",
		 q1_enc->node_id);
	c.trig_state = HEADCAL_CYCLE_STATUS_T_STATE_SETTLING;
	c.trig_axis = HEADCAL_CYCLE_STATUS_T_AXIS_X;
	c.trig_fn = reset_q1;
	start(&c, CTL_RELAY, 0);
	ck_assert_int_eq(wait_end(&c, 60), HEADCAL_CYCLE_STATUS_T_FAULT_ENCODER);
	ck_assert_str_eq(c.end_msg, msg);
	assert_logged(&c, line);
	assert_stopped(&c, c.last_seq);
	t0 = harness_now_s();
	do {
		pump(&c, 200);
		free(log);
		log = harness_slurp(c.dlog, NULL);
	} while (!strstr(log, again) && harness_now_s() - t0 < 15);
	ck_assert_msg(strstr(log, again), "q1 was not configured again; see %s", c.dlog);
	free(log);
	/* its heartbeat is on again (1017h written) and its TPDO on SYNC: with its defaults the
	 * encoder would be lost after 1.5 s ("every encoder answers again" is logged only after
	 * a fault of the encoder's own: it was configured within the grace) */
	calibrate_ok(&c);
	q1_factory = 0;
	cell_stop(&c);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("live_faults");
	TCase *t = tcase_create("daemon");
	TCase *r = tcase_create("reboot");

	tcase_add_test(t, move_never_answered);
	tcase_add_test(t, move_failed);
	tcase_add_test(t, never_settles);
	tcase_add_test(t, controller_announces_late);
	tcase_add_test(t, commands_out_of_order);
	tcase_add_test(t, sensor_silent_mid_read);
	tcase_add_test(t, probe_not_read_back_retracted);
	tcase_add_test(t, encoder_heartbeat_stops);
	tcase_add_test(t, encoder_tpdos_stop);
	tcase_set_timeout(t, 240);
	suite_add_tcase(s, t);
	/* a case of its own, so that CK_RUN_CASE=reboot runs it alone */
	tcase_add_test(r, encoder_reboots);
	tcase_set_timeout(r, 240);
	suite_add_tcase(s, r);
	return harness_run_suite(s);
}
