/* headcald's end of the operator's control socket (hc_control.h): connections accepted from
 * members of the operator group only, one command each through the same intake as every
 * command, the answer on the connection that asked, and a followed start's progress and end.
 * Everything is non-blocking: a client that stops reading loses progress lines, never stalls
 * the loop. No client can hold the socket shut: a connection has HCD_REQUEST_NS to send its
 * request, the last free slot takes only an abort, a turn of the loop accepts at most
 * HCD_ACCEPTS_PER_TURN connections, and user names are looked up off the loop. */
#define _GNU_SOURCE /* accept4 */
#include "daemon_private.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

int hcd_control_open(struct hcd *d, struct hc_error *err)
{
	int i, fd;

	for (i = 0; i < HCD_CONN; i++)
		d->conn[i].fd = -1;
	if (hc_control_group(d->cfg.daemon.operator_group, &d->operator_gid, err) < 0)
		return -ENOENT;
	fd = hc_control_listen(d->cfg.daemon.control_socket, d->operator_gid, err);
	if (fd < 0)
		return fd;
	d->listen_fd = fd;
	d->names = hcd_names_start(d->operator_gid, err);
	if (!d->names)
		return -ENOMEM;
	/* unique and rising across restarts: a request id names one command in the logs */
	d->next_request_id = hc_clock_utime() * 16;
	hc_log(HC_LOG_INFO, "control socket %s (group %s)", d->cfg.daemon.control_socket,
	       d->cfg.daemon.operator_group);
	return 0;
}

static void conn_close(struct hcd_conn *c)
{
	if (c->fd >= 0)
		close(c->fd);
	memset(c, 0, sizeof(*c));
	c->fd = -1;
}

/* The end of a calibration is one line: the status message JSON-escaped (at most two characters
 * for one: '/' and '"' are escaped, control characters never reach it, hc_cycle_event_text)
 * beside a few short fields, the result's id, and for a check its verify object. A line too
 * long would be dropped, and the client left waiting. The bounds below count every byte of
 * those fields: the strings escaped (two bytes a byte at most; ids and quantity names hold no
 * control characters), a number as json-c writes a double ("%.17g", at most
 * "-2.2250738585072014e-308", 24 bytes, or ".0" appended to a shorter one), and the keys and
 * punctuation with room to spare. */
#define HCD_JSON_DOUBLE_MAX 26
/* verdict(v, 0) in daemon_verify.c: {"reference":"ID","passed":B,"sigma_k":D,
 * "false_alarm_rate":D,"quantities":[...]} (78 bytes of keys and punctuation), and per quantity
 * {"name":"N","difference_m":D,"tolerance_m":D,"within":B}, (58) */
#define HCD_VERIFY_END_MAX                                                                         \
	(2 * HC_HIST_ID_MAX + 2 * HCD_JSON_DOUBLE_MAX + 96 +                                       \
	 HC_HIST_MAX_Q * (2 * HC_HIST_NAME_MAX + 2 * HCD_JSON_DOUBLE_MAX + 64))
/* {"end":"fault","fault":"NAME","result":"ID","verify":V,"message":"M"}\n: under 128 bytes
 * beside the result's id, the verify object and the message */
_Static_assert(2 * HC_CYCLE_MSG_MAX + 2 * HC_STORE_ID_MAX + 128 + HCD_VERIFY_END_MAX <=
		   HC_CONTROL_LINE_MAX,
	       "a check's end line with the longest message and verify object fits one control "
	       "line");
/* {"status":{"state":"S","step":N,"num_steps":N,"progress":D,"message":"M"}}\n */
_Static_assert(2 * HC_CYCLE_MSG_MAX + 128 + HCD_JSON_DOUBLE_MAX <= HC_CONTROL_LINE_MAX,
	       "a status with the longest message fits one control line");

/* One line to the client; a full socket drops it (the next status says as much). */
static int conn_send(struct hcd_conn *c, struct json_object *o)
{
	const char *s = json_object_to_json_string_ext(o, JSON_C_TO_STRING_PLAIN);
	char line[HC_CONTROL_LINE_MAX];
	int n = snprintf(line, sizeof(line), "%s\n", s);

	if (n <= 0 || (size_t)n >= sizeof(line))
		return -EMSGSIZE;
	return send(c->fd, line, (size_t)n, MSG_DONTWAIT | MSG_NOSIGNAL) == n ? 0 : -EAGAIN;
}

static void conn_reply(struct hcd_conn *c, int ok, const char *answer, int64_t request_id)
{
	struct json_object *o = json_object_new_object();

	json_object_object_add(o, "answer", json_object_new_string(ok ? "accepted" : "rejected"));
	json_object_object_add(o, "message", json_object_new_string(answer));
	if (request_id)
		json_object_object_add(o, "request_id", json_object_new_int64(request_id));
	conn_send(c, o);
	json_object_put(o);
}

int hcd_control_fds(const struct hcd *d, struct pollfd *pfd, int max)
{
	int i, n = 0;

	if (max < 1 + HCD_CONN)
		return 0;
	pfd[n++] = (struct pollfd){.fd = d->listen_fd, .events = POLLIN};
	for (i = 0; i < HCD_CONN; i++)
		pfd[n++] = (struct pollfd){.fd = d->conn[i].fd, .events = POLLIN};
	return n;
}

static void read_conn(struct hcd *d, struct hcd_conn *c);

#define TOO_MANY "rejected: too many connections, try again"

static void accept_all(struct hcd *d)
{
	int k;

	/* bounded: a connect flood waits in the listen backlog while the rest of the loop (the
	 * stops, the watchdog) gets its turn */
	for (k = 0; k < HCD_ACCEPTS_PER_TURN; k++) {
		struct hcd_conn *c = NULL;
		int fd = accept4(d->listen_fd, NULL, NULL, SOCK_NONBLOCK | SOCK_CLOEXEC), i,
		    n_free = 0, rc;
		char msg[256];

		if (fd < 0) {
			if (errno != EAGAIN && errno != EINTR)
				hc_log_limited(&d->rl_ctl, HC_LOG_WARNING, "control socket: %s",
					       strerror(errno));
			return;
		}
		for (i = 0; i < HCD_CONN; i++)
			if (d->conn[i].fd < 0) {
				n_free++;
				if (!c)
					c = &d->conn[i];
			}
		if (!c) {
			struct hcd_conn tmp = {.fd = fd};
			hc_log_limited(&d->rl_ctl, HC_LOG_WARNING,
				       "control socket: %d connections open: one more refused",
				       HCD_CONN);
			conn_reply(&tmp, 0, TOO_MANY, 0);
			close(fd);
			continue;
		}
		memset(c, 0, sizeof(*c));
		c->fd = fd;
		c->since = hc_clock_mono_ns();
		c->last_slot = n_free == 1;
		rc = hc_control_peer(fd, d->operator_gid, &c->peer);
		if (rc == 0 && !c->peer.in_group)
			hcd_names_get(d->names, c->peer.uid, c->peer.user, sizeof(c->peer.user));
		if (!hc_control_admit(rc, &c->peer, d->cfg.daemon.operator_group, msg,
				      sizeof(msg))) {
			d->counters[HCD_C_CONTROL_REFUSED]++;
			if (rc < 0) /* no pid either: the peer is unknown */
				hc_log_limited(&d->rl_ctl, HC_LOG_WARNING, "control socket: %s",
					       msg + 10);
			else
				hc_log_limited(&d->rl_ctl, HC_LOG_WARNING,
					       "control socket: %s (pid %d)", msg + 10,
					       (int)c->peer.pid);
			conn_reply(c, 0, msg, 0);
			conn_close(c);
			continue;
		}
		/* the name from the cache, or the uid until the lookup thread has it */
		hcd_names_get(d->names, c->peer.uid, c->peer.user, sizeof(c->peer.user));
		read_conn(d, c); /* a client sends its request with the connect: no second wakeup */
		if (c->fd >= 0 && c->last_slot && !c->request_id) {
			/* the last slot waits for nobody: an abort that brings its request gets it
			 */
			hc_log_limited(
			    &d->rl_ctl, HC_LOG_NOTICE,
			    "control socket: user %s (uid %u, pid %d) took the last free "
			    "slot (kept for an abort) without a request: refused",
			    c->peer.user, (unsigned)c->peer.uid, (int)c->peer.pid);
			conn_reply(c, 0, TOO_MANY, 0);
			conn_close(c);
		}
	}
}

/* Connections that did not send their request in time are closed. */
static void expire(struct hcd *d, int64_t now)
{
	int i;

	for (i = 0; i < HCD_CONN; i++) {
		struct hcd_conn *c = &d->conn[i];
		if (c->fd < 0 || c->request_id || now - c->since < HCD_REQUEST_NS)
			continue;
		hc_log_limited(&d->rl_ctl, HC_LOG_NOTICE,
			       "control socket: user %s (uid %u, pid %d) sent no request within "
			       "%.0f s: closed",
			       c->peer.user, (unsigned)c->peer.uid, (int)c->peer.pid,
			       HCD_REQUEST_NS / 1e9);
		conn_reply(c, 0, "rejected: no request within 2 s", 0);
		conn_close(c);
	}
}

static void handle_request(struct hcd *d, struct hcd_conn *c)
{
	static const char *const names[] = {"", "start", "abort", "confirm", "verify"};
	struct hcd_intake_ctx ctx = {.robot = d->cfg.robot.name, .stopping = d->stop_requested};
	struct hc_control_request q;
	struct hc_cycle_event ev;
	struct hcd_cmd cmd;
	char why[HC_CYCLE_MSG_MAX], answer[HCD_ANSWER_MAX];
	int i;

	if (hc_control_parse_request(c->buf, c->len, &q, why, sizeof(why)) < 0) {
		hcd_answer(answer, sizeof(answer), 0, why);
		hc_log_limited(&d->rl_ctl, HC_LOG_NOTICE,
			       "control socket: from user %s (uid %u, pid %d): %s", c->peer.user,
			       (unsigned)c->peer.uid, (int)c->peer.pid, answer);
		conn_reply(c, 0, answer, 0);
		conn_close(c);
		return;
	}
	if (c->last_slot && q.command != HC_CONTROL_ABORT) {
		hc_log_limited(&d->rl_ctl, HC_LOG_NOTICE,
			       "control socket: user %s (uid %u, pid %d): the last free slot is "
			       "kept for an abort: %s refused",
			       c->peer.user, (unsigned)c->peer.uid, (int)c->peer.pid,
			       names[q.command]);
		conn_reply(c, 0, TOO_MANY, 0);
		conn_close(c);
		return;
	}
	memset(&cmd, 0, sizeof(cmd));
	cmd.robot = d->cfg.robot.name;
	cmd.request_id = ++d->next_request_id;
	cmd.type = q.command == HC_CONTROL_START    ? HCD_CMD_START
		   : q.command == HC_CONTROL_ABORT  ? HCD_CMD_ABORT
		   : q.command == HC_CONTROL_VERIFY ? HCD_CMD_START
						    : HCD_CMD_CONFIRM;
	cmd.repeats = q.repeats;
	cmd.mode = q.mode;
	cmd.n_axes = q.n_axes;
	for (i = 0; i < q.n_axes; i++)
		cmd.axes[i] = q.axes[i];
	if (q.command == HC_CONTROL_VERIFY) {
		/* stopping or busy: the intake and the cycle refuse it, in their words, and a
		 * check running keeps what it checks against */
		if (!d->stop_requested && !hc_cycle_busy(d->cycle) &&
		    hcd_verify_prepare(d, &q, &cmd, why, sizeof(why)) < 0) {
			hcd_answer(answer, sizeof(answer), 0, why);
			hc_log(HC_LOG_NOTICE, "command %lld (verify) %s", (long long)cmd.request_id,
			       answer);
			conn_reply(c, 0, answer, cmd.request_id);
			conn_close(c);
			return;
		}
		cmd.type = HCD_CMD_START;
	}
	c->request_id = cmd.request_id;
	c->type = cmd.type;
	c->follow = cmd.type == HCD_CMD_START && q.follow;
	hc_log(HC_LOG_NOTICE,
	       "command %lld: %s from user %s (uid %u, pid %d) on the control socket",
	       (long long)cmd.request_id, names[q.command], c->peer.user, (unsigned)c->peer.uid,
	       (int)c->peer.pid);
	ctx.sensor_of_axis[0] = d->sensor_of_axis[0];
	ctx.sensor_of_axis[1] = d->sensor_of_axis[1];
	if (hcd_intake(&ctx, &cmd, &ev, why, sizeof(why)) < 0) {
		hcd_answer(answer, sizeof(answer), 0, why);
		hc_log(HC_LOG_NOTICE, "command %lld %s", (long long)cmd.request_id, answer);
		conn_reply(c, 0, answer, cmd.request_id);
		conn_close(c);
		return;
	}
	hcd_feed(d, &ev); /* the cycle answers through HC_ACT_REPLY: hcd_control_answer */
	if (c->fd >= 0 && !c->answered) {
		/* the cycle always answers a command; guard against a silent one all the same */
		hcd_answer(answer, sizeof(answer), 0, "internal: the command got no answer");
		conn_reply(c, 0, answer, cmd.request_id);
		conn_close(c);
	}
}

static void read_conn(struct hcd *d, struct hcd_conn *c)
{
	for (;;) {
		ssize_t n;
		char *nl;

		if (c->request_id) { /* one command a connection: anything more ends it */
			char junk[256];
			n = recv(c->fd, junk, sizeof(junk), MSG_DONTWAIT);
			if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR))
				conn_close(c);
			else if (n > 0 && !c->follow)
				conn_close(c);
			return;
		}
		n = recv(c->fd, c->buf + c->len, sizeof(c->buf) - 1 - c->len, MSG_DONTWAIT);
		if (n < 0 && (errno == EAGAIN || errno == EINTR))
			return;
		if (n <= 0) {
			conn_close(c); /* gone before it said anything whole */
			return;
		}
		c->len += (size_t)n;
		c->buf[c->len] = '\0';
		nl = memchr(c->buf, '\n', c->len);
		if (nl) {
			c->len = (size_t)(nl - c->buf);
			*nl = '\0';
			handle_request(d, c);
			return;
		}
		if (c->len >= sizeof(c->buf) - 1) {
			conn_reply(c, 0, "rejected: the request is longer than 4096 bytes", 0);
			conn_close(c);
			return;
		}
	}
}

void hcd_control_ready(struct hcd *d, const struct pollfd *pfd, int n)
{
	int i;

	if (n < 1 + HCD_CONN)
		return;
	expire(d, hc_clock_mono_ns());
	if (pfd[0].revents & POLLIN)
		accept_all(d);
	for (i = 0; i < HCD_CONN; i++) {
		struct hcd_conn *c = &d->conn[i];
		if (c->fd >= 0 && pfd[1 + i].fd == c->fd &&
		    (pfd[1 + i].revents & (POLLIN | POLLHUP | POLLERR)))
			read_conn(d, c);
	}
}

void hcd_control_answer(struct hcd *d, int64_t request_id, int ok, const char *answer)
{
	int i;

	for (i = 0; i < HCD_CONN; i++) {
		struct hcd_conn *c = &d->conn[i];
		if (c->fd < 0 || c->request_id != request_id || c->answered)
			continue;
		c->answered = 1;
		if (ok && c->type == HCD_CMD_START) { /* the result records who asked */
			snprintf(d->requested_by, sizeof(d->requested_by), "%s", c->peer.user);
			d->requested_uid = c->peer.uid;
		}
		conn_reply(c, ok, answer, request_id);
		if (!ok || !c->follow)
			conn_close(c);
	}
}

void hcd_control_status(struct hcd *d)
{
	struct hc_cycle_status st;
	int i;

	hc_cycle_get_status(d->cycle, &st);
	for (i = 0; i < HCD_CONN; i++) {
		struct hcd_conn *c = &d->conn[i];
		struct json_object *o;

		if (c->fd < 0 || !c->follow || !c->answered || st.request_id != c->request_id)
			continue;
		o = json_object_new_object();
		if (st.state != HC_CS_IDLE) {
			struct json_object *s = json_object_new_object();
			c->seen_busy = 1;
			json_object_object_add(
			    s, "state", json_object_new_string(hc_cycle_state_name(st.state)));
			json_object_object_add(s, "step",
					       json_object_new_int(st.readings_done + 1));
			json_object_object_add(s, "num_steps",
					       json_object_new_int(st.readings_total));
			json_object_object_add(s, "progress", json_object_new_double(st.progress));
			json_object_object_add(s, "message", json_object_new_string(st.msg));
			json_object_object_add(o, "status", s);
			conn_send(c, o);
		} else if (c->seen_busy) {
			int ok = st.fault == HC_FAULT_NONE;
			json_object_object_add(o, "end",
					       json_object_new_string(ok ? "done" : "fault"));
			if (ok) {
				struct json_object *vf = hcd_verify_end(d, c->request_id);
				json_object_object_add(o, "result",
						       json_object_new_string(d->result_id));
				if (vf)
					json_object_object_add(o, "verify", vf);
			} else
				json_object_object_add(
				    o, "fault", json_object_new_string(hc_fault_name(st.fault)));
			json_object_object_add(o, "message", json_object_new_string(st.msg));
			conn_send(c, o);
			conn_close(c);
		}
		json_object_put(o);
	}
}

const char *hcd_control_requested_by(struct hcd *d)
{
	/* named by its number at the start when the lookup thread had not answered yet */
	if (d->requested_uid >= 0)
		hcd_names_get(d->names, (uid_t)d->requested_uid, d->requested_by,
			      sizeof(d->requested_by));
	return d->requested_by;
}

void hcd_control_close(struct hcd *d)
{
	int i;

	for (i = 0; i < HCD_CONN; i++)
		if (d->conn[i].fd >= 0)
			conn_close(&d->conn[i]);
}
