/* Trusted control against the running daemon and simulated cell (docs/security.md, the threat
 * model's tests), each case in a private network namespace with real LCM multicast:
 *   control  a user outside the operator group is refused (exit 77), a member calibrates and
 *            the result names them; a peer that gets through the socket's mode is refused by
 *            the daemon's own check
 *   control_hold  8 clients that connect and send nothing do not keep headcal abort out:
 *            the robot stops; they are closed after 2 s
 *   lcm      start, confirm and abort on LCM refused and counted, or an abort obeyed with
 *            [lcm] commands = abort; a unicast command from a second network namespace
 *            changes nothing
 *   lcm_abort  with [lcm] commands = abort, refused commands sent under the HMI's next ids
 *            do not make its abort "seen before": the robot stops
 *   link     move statuses with a bad tag, another session, an old or a future seq dropped
 *            and counted; a forged DONE does not advance the cycle before the encoders do;
 *            forged and replayed move requests do not move the robot; no target outside the
 *            limits is ever published
 *   replay   a whole recorded calibration played back (lcm-logplayer) into a fresh daemon and
 *            cell moves nothing and stores nothing
 *   stop_replay  a move begins, an announcement of the daemon's previous run is replayed:
 *            headcal abort stops the robot as soon as without the replay (both times printed)
 *   stop_urgent  the daemon's LCM ring filled by a flood of refused commands (each publishes a
 *            status), then headcal abort: the stop goes out and is answered
 *   undelivered  a move request signed for the daemon's session but never delivered, replayed
 *            after the stop and an idle period, moves nothing
 *   key      the link key is the daemon's alone: the daemon does not start with a key that
 *            a member of the operator group can read (or that its group may write, or that
 *            another user owns), and its error says what to run; given to a group no operator
 *            is in, the daemon starts and the operator cannot read it
 * Needs root (users, network namespaces, veth). */
#define _GNU_SOURCE
#include <check.h>
#include "../harness_suite.h"
#include <errno.h>
#include <fcntl.h>
#include <grp.h>
#include <json-c/json.h>
#include <math.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <sys/ptrace.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <arpa/inet.h>
#include <netinet/in.h>

#include <lcm/lcm.h>
#include <lcmtypes/headcal_command_t.h>
#include <lcmtypes/headcal_cycle_status_t.h>
#include <lcmtypes/headcal_joint_state_t.h>
#include <lcmtypes/headcal_move_request_t.h>
#include <lcmtypes/headcal_move_status_t.h>

#include <headcal/hc_config.h>
#include <headcal/hc_link.h>
#include "hc_clock.h"
#include "hc_control.h"
#include "hc_cycle.h"
#include "hc_lcm_check.h"
#include "hc_sim_session.h"

#include "../harness.h"

#define DEG	   (M_PI / 180)
#define NOBODY	   65534
#define MAX_REQ	   256
#define CONN_SLOTS 8 /* the daemon's control-socket slots (docs/security.md) */

/* Quicker than the demo's robot, as in tests/e2e. */
static const struct hc_cfg_override fast[] = {
    {"sim", "speed_deg_s", "360"},     {"sim", "accel_deg_s2", "3000"},
    {"cycle", "repeats", "1"},	       {"can", "heartbeat_timeout_ms", "5000"},
    {"can", "sdo_timeout_ms", "3000"},
};
#define NFAST ((int)(sizeof(fast) / sizeof(fast[0])))

static struct hc_session *start(const char *tag, const struct hc_cfg_override *extra, int n)
{
	char name[64], work[256];
	struct hc_session *s;

	snprintf(name, sizeof(name), "headcal-sec-%s", tag);
	s = harness_session(name, fast, NFAST, extra, n, 120000, work, sizeof(work));
	chmod(work, 0755); /* other users reach the control socket and the config */
	return s;
}

static char *slurp(const char *path)
{
	FILE *f = fopen(path, "r");
	char *buf;
	long n;

	if (!f)
		return strdup("");
	fseek(f, 0, SEEK_END);
	n = ftell(f);
	rewind(f);
	buf = calloc(1, (size_t)n + 1);
	if (fread(buf, 1, (size_t)n, f) != (size_t)n)
		buf[0] = '\0';
	fclose(f);
	return buf;
}

static int count_in(const char *path, const char *needle)
{
	char *t = slurp(path), *p = t;
	int n = 0;

	while ((p = strstr(p, needle))) {
		n++;
		p += strlen(needle);
	}
	free(t);
	return n;
}

/* ---- what the cell's LCM network shows ---- */

struct req {
	double t;
	int64_t session, nonce, seq;
	int n;
	double q[8];
};

struct watch {
	const struct hc_config *cfg;
	lcm_t *lcm;
	lcm_subscription_t *subs[4];
	/* status */
	int have_status;
	int8_t state;
	int64_t request_id;
	char message[256], warning[256];
	char counter_name[16][48];
	int64_t counter[16];
	int n_counters;
	int64_t answered_id;
	char answer[256];
	/* move requests with joints, in order, and the controller's own DONEs */
	struct req req[MAX_REQ];
	int n_req, n_stop;
	double done_t[MAX_REQ]; /* by request index: when a DONE for its seq was seen */
	int outside_limits;
	/* joints */
	double q[8];
	int have_q;
	double q2_max;
	int64_t ctrl_nonce; /* the controller's, from its latest status */
	/* the daemon's latest request (stops too), and what the stop cases time */
	int64_t last_seq, session;
	int64_t moving_seq; /* the latest move the controller said MOVING for */
	double stop_mark;   /* stop_done_t: the first stop answer after this time */
	double stop_done_t;
	int record_ann; /* keep the next announcement's bytes */
	uint8_t ann[1024];
	int ann_len;
};

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const headcal_cycle_status_t *m,
		      void *user)
{
	struct watch *w = user;
	int i;

	(void)rb;
	(void)ch;
	if (m->message &&
	    (!strncmp(m->message, "accepted:", 9) || !strncmp(m->message, "rejected:", 9))) {
		w->answered_id = m->request_id;
		snprintf(w->answer, sizeof(w->answer), "%s", m->message);
	} else {
		w->state = m->state;
		w->request_id = m->request_id;
		snprintf(w->message, sizeof(w->message), "%s", m->message ? m->message : "");
	}
	snprintf(w->warning, sizeof(w->warning), "%s", m->warning ? m->warning : "");
	w->n_counters = m->num_counters < 16 ? m->num_counters : 16;
	for (i = 0; i < w->n_counters; i++) {
		snprintf(w->counter_name[i], sizeof(w->counter_name[i]), "%s", m->counter_name[i]);
		w->counter[i] = m->counter[i];
	}
	w->have_status = 1;
}
HC_LCM_CHECKED_HANDLER(on_status_raw, headcal_cycle_status_t, hc_lcm_decode_cycle_status, on_status,
		       NULL)

static void on_request(const lcm_recv_buf_t *rb, const char *ch, const headcal_move_request_t *m,
		       void *user)
{
	struct watch *w = user;
	const struct hc_robot *r = &w->cfg->robot;
	struct req *q;
	int j;

	(void)rb;
	(void)ch;
	if (m->utime == 1)
		return; /* the test's own forgeries, looped back */
	if (m->seq > w->last_seq) {
		w->last_seq = m->seq;
		w->session = m->session;
	}
	if (m->num_joints == 0) {
		w->n_stop++;
		return;
	}
	if (w->n_req >= MAX_REQ)
		return;
	q = &w->req[w->n_req];
	q->t = hc_clock_mono_s();
	q->session = m->session;
	q->nonce = m->nonce;
	q->seq = m->seq;
	q->n = m->num_joints < 8 ? m->num_joints : 8;
	for (j = 0; j < q->n; j++) {
		q->q[j] = m->target[j];
		if (j < r->n_joints && !hc_joint_admissible(&r->joint[j], m->target[j], 1e-9))
			w->outside_limits++;
	}
	w->n_req++;
}
HC_LCM_CHECKED_HANDLER(on_request_raw, headcal_move_request_t, hc_lcm_decode_move_request,
		       on_request, NULL)

static void on_move_status(const lcm_recv_buf_t *rb, const char *ch, const headcal_move_status_t *m,
			   void *user)
{
	struct watch *w = user;
	int i;

	(void)rb;
	(void)ch;
	if (m->utime != 1)
		w->ctrl_nonce = m->nonce; /* public: any status says it */
	if (m->status == HEADCAL_MOVE_STATUS_T_IDLE && m->seq == 0 && w->record_ann &&
	    m->utime != 1) {
		int n = headcal_move_status_t_encode(w->ann, 0, sizeof(w->ann), m);
		if (n > 0) {
			w->ann_len = n;
			w->record_ann = 0;
		}
	}
	if (m->status == HEADCAL_MOVE_STATUS_T_MOVING)
		w->moving_seq = m->seq;
	if (m->status != HEADCAL_MOVE_STATUS_T_DONE)
		return;
	if (w->stop_mark > 0 && !w->stop_done_t && m->message && !strcmp(m->message, "stopped"))
		w->stop_done_t = hc_clock_mono_s(); /* the controller's answer to a stop */
	/* the controller's own (the test's forgeries say utime 1) */
	for (i = 0; i < w->n_req; i++)
		if (w->req[i].seq == m->seq && !w->done_t[i] && m->utime != 1)
			w->done_t[i] = hc_clock_mono_s();
}
HC_LCM_CHECKED_HANDLER(on_move_status_raw, headcal_move_status_t, hc_lcm_decode_move_status,
		       on_move_status, NULL)

static void on_joints(const lcm_recv_buf_t *rb, const char *ch, const headcal_joint_state_t *m,
		      void *user)
{
	struct watch *w = user;
	int j;

	(void)rb;
	(void)ch;
	for (j = 0; j < m->num_joints && j < 8; j++)
		w->q[j] = m->position[j];
	if (m->num_joints > 1 && fabs(m->position[1]) > w->q2_max)
		w->q2_max = fabs(m->position[1]);
	w->have_q = 1;
}

static void channel(const struct watch *w, const char *what, char *out, size_t len)
{
	hc_channel(out, len, w->cfg->robot.name, what);
}

static void watch_open(struct watch *w, const struct hc_config *cfg)
{
	char url[320], ch[128];

	memset(w, 0, sizeof(*w));
	w->cfg = cfg;
	hc_daemon_lcm_url(&cfg->daemon, url, sizeof(url));
	w->lcm = lcm_create(url);
	ck_assert_ptr_nonnull(w->lcm);
	channel(w, "STATUS", ch, sizeof(ch));
	w->subs[0] = lcm_subscribe(w->lcm, ch, on_status_raw, w);
	channel(w, "MOVE_REQUEST", ch, sizeof(ch));
	w->subs[1] = lcm_subscribe(w->lcm, ch, on_request_raw, w);
	channel(w, "MOVE_STATUS", ch, sizeof(ch));
	w->subs[2] = lcm_subscribe(w->lcm, ch, on_move_status_raw, w);
	channel(w, "JOINTS", ch, sizeof(ch));
	w->subs[3] =
	    (lcm_subscription_t *)headcal_joint_state_t_subscribe(w->lcm, ch, on_joints, w);
}

static void watch_close(struct watch *w)
{
	int i;

	for (i = 0; i < 3; i++)
		if (w->subs[i])
			lcm_unsubscribe(w->lcm, w->subs[i]);
	headcal_joint_state_t_unsubscribe(w->lcm,
					  (headcal_joint_state_t_subscription_t *)w->subs[3]);
	lcm_destroy(w->lcm);
}

static void watch_for(struct watch *w, double seconds)
{
	double t0 = hc_clock_mono_s();

	while (hc_clock_mono_s() - t0 < seconds)
		lcm_handle_timeout(w->lcm, 20);
}

static int64_t counter(const struct watch *w, const char *name)
{
	int i;

	for (i = 0; i < w->n_counters; i++)
		if (!strcmp(w->counter_name[i], name))
			return w->counter[i];
	ck_abort_msg("no counter %s in the cycle status", name);
	return -1;
}

/* A fresh status (counters up to date): what was already queued is drained first. */
static void fresh_status(struct watch *w)
{
	watch_for(w, 0.25);
	w->have_status = 0;
	for (int i = 0; i < 200 && !w->have_status; i++)
		lcm_handle_timeout(w->lcm, 20);
	ck_assert_msg(w->have_status, "no cycle status for 4 s");
}

static void send_command(struct watch *w, int8_t command, int64_t id)
{
	char ch[128];
	headcal_command_t m = {.utime = hc_clock_utime(),
			       .robot = (char *)w->cfg->robot.name,
			       .request_id = id,
			       .command = command};

	channel(w, "COMMAND", ch, sizeof(ch));
	headcal_command_t_publish(w->lcm, ch, &m);
}

static void wait_answer(struct watch *w, int64_t id, const char *want)
{
	double t0 = hc_clock_mono_s();

	while (w->answered_id != id && hc_clock_mono_s() - t0 < 10)
		lcm_handle_timeout(w->lcm, 20);
	ck_assert_msg(w->answered_id == id, "no answer to LCM command %lld", (long long)id);
	ck_assert_msg(strstr(w->answer, want), "answer '%s', want '%s'", w->answer, want);
}

/* ---- a calibration on its own thread ---- */

struct calib {
	struct hc_session *s;
	struct hc_session_run run;
	struct json_object *res;
	struct hc_error err;
	pthread_t th;
	int done;
};

static void *calib_thread(void *arg)
{
	struct calib *c = arg;

	c->res = hc_session_calibrate(c->s, &c->run, &c->err);
	__atomic_store_n(&c->done, 1, __ATOMIC_RELEASE);
	return NULL;
}

static void calib_start(struct calib *c, struct hc_session *s, unsigned axes)
{
	memset(c, 0, sizeof(*c));
	c->s = s;
	c->run.axes = axes;
	c->run.mode = -1;
	c->run.timeout_s = 240;
	ck_assert_int_eq(pthread_create(&c->th, NULL, calib_thread, c), 0);
}

static void calib_wait(struct calib *c, struct watch *w)
{
	while (!__atomic_load_n(&c->done, __ATOMIC_ACQUIRE))
		lcm_handle_timeout(w->lcm, 20);
	pthread_join(c->th, NULL);
}

static int stored_results(const char *dir)
{
	char cmd[600];
	FILE *p;
	int n = -1;

	snprintf(cmd, sizeof(cmd), "ls %s 2>/dev/null | grep -c '\\.json$'", dir);
	p = popen(cmd, "r");
	if (p) {
		if (fscanf(p, "%d", &n) != 1)
			n = -1;
		pclose(p);
	}
	return n;
}

/* ---- control: who may start ---- */

/* Run `headcal ARGS...` as nobody (with the extra group when gid >= 0); its exit status, its
 * output in out. */
static int run_as_nobody(gid_t gid, int with_group, const char *out, char *const args[])
{
	pid_t pid = fork();
	int st;

	ck_assert_int_ge(pid, 0);
	if (pid == 0) {
		gid_t groups[1] = {gid};
		int fd = open(out, O_WRONLY | O_CREAT | O_TRUNC, 0644);
		if (fd < 0 || dup2(fd, 1) < 0 || dup2(fd, 2) < 0)
			_exit(120);
		if (setgroups(with_group ? 1 : 0, groups) < 0 || setgid(NOBODY) < 0 ||
		    setuid(NOBODY) < 0)
			_exit(121);
		execv(args[0], args);
		_exit(122);
	}
	ck_assert_int_eq(waitpid(pid, &st, 0), pid);
	return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

START_TEST(control)
{
	struct hc_session *s = start("control", NULL, 0);
	const struct hc_config *cfg = hc_session_config(s);
	char out[600], *text, state[600];
	const char *bin = getenv("HEADCAL_BIN");
	char *start_x[] = {(char *)bin, "start", "--config", (char *)hc_session_path(s, "config"),
			   "--axes",	"x",	 "--wait",   NULL};
	struct watch w;
	gid_t gid;
	int rc;

	ck_assert_ptr_nonnull(bin);
	gid = (gid_t)atoi(cfg->daemon.operator_group);
	snprintf(out, sizeof(out), "%s/outsider.out", hc_session_path(s, "dir"));
	snprintf(state, sizeof(state), "%s", hc_session_path(s, "state"));
	watch_open(&w, cfg);

	/* outside the group: the kernel refuses the connection; the CLI says what to do */
	rc = run_as_nobody(gid, 0, out, start_x);
	text = slurp(out);
	ck_assert_msg(rc == 77, "exit %d: %s", rc, text);
	ck_assert_msg(strstr(text, cfg->daemon.control_socket), "%s", text);
	ck_assert_msg(strstr(text, "adduser"), "%s", text);
	ck_assert_msg(strstr(text, cfg->daemon.operator_group), "%s", text);
	free(text);
	ck_assert_int_eq(stored_results(state), 0);

	/* a socket opened to everyone by mistake: the daemon checks the group itself */
	ck_assert_int_eq(chmod(cfg->daemon.control_socket, 0666), 0);
	rc = run_as_nobody(gid, 0, out, start_x);
	text = slurp(out);
	ck_assert_msg(rc == 1 && strstr(text, "is not in the operator group"), "exit %d: %s", rc,
		      text);
	free(text);
	fresh_status(&w);
	ck_assert_int_eq(counter(&w, "control_refused"), 1);
	ck_assert_int_eq(chmod(cfg->daemon.control_socket, 0660), 0);

	/* a member: the calibration runs, and the result names who asked */
	rc = run_as_nobody(gid, 1, out, start_x);
	text = slurp(out);
	ck_assert_msg(rc == 0, "exit %d: %s", rc, text);
	ck_assert_msg(strstr(text, "accepted:") && strstr(text, "result "), "%s", text);
	free(text);
	{
		char *log = slurp(hc_session_path(s, "headcald.log"));
		ck_assert_msg(strstr(log, "from user nobody (uid 65534, pid"), "%s", log);
		free(log);
	}
	{
		char cmd[700], id[128] = "", path[800];
		struct json_object *res, *who, *v;
		FILE *p;
		snprintf(cmd, sizeof(cmd), "ls %s | grep '\\.json$' | head -1", state);
		p = popen(cmd, "r");
		ck_assert_ptr_nonnull(fgets(id, sizeof(id), p));
		pclose(p);
		id[strcspn(id, "\n")] = '\0';
		snprintf(path, sizeof(path), "%s/%s", state, id);
		res = json_object_from_file(path);
		ck_assert_ptr_nonnull(res);
		ck_assert(json_object_object_get_ex(res, "requested_by", &who));
		ck_assert(json_object_object_get_ex(who, "user", &v));
		ck_assert_str_eq(json_object_get_string(v), "nobody");
		ck_assert(json_object_object_get_ex(who, "uid", &v));
		ck_assert_int_eq(json_object_get_int64(v), NOBODY);
		json_object_put(res);
	}
	watch_close(&w);
	hc_session_stop(s);
}
END_TEST

/* ---- lcm: what the COMMAND channel may still do ---- */

/* An LCM datagram for channel ch with payload, as udpm sends a short message (lcm_udpm.c):
 * magic "LC02", a sequence number, the channel with its NUL, the payload. */
static size_t lcm_datagram(uint8_t *buf, size_t cap, const char *ch, const void *payload, size_t n)
{
	size_t at = 0, cl = strlen(ch) + 1;
	uint32_t magic = htonl(0x4c433032), seq = htonl(1);

	ck_assert(8 + cl + n <= cap);
	memcpy(buf + at, &magic, 4);
	at += 4;
	memcpy(buf + at, &seq, 4);
	at += 4;
	memcpy(buf + at, ch, cl);
	at += cl;
	memcpy(buf + at, payload, n);
	return at + n;
}

/* A second network namespace joined to this one by a veth pair (host side 10.213.0.1, the
 * other 10.213.0.2, both only in namespaces this test made), which sends one unicast UDP
 * datagram to the daemon's LCM port. */
static void unicast_from_another_namespace(const uint8_t *msg, size_t len)
{
	int go[2], done[2], st;
	pid_t pid;
	char cmd[256];
	char c = 0;

	ck_assert_int_eq(pipe(go), 0);
	ck_assert_int_eq(pipe(done), 0);
	pid = fork();
	ck_assert_int_ge(pid, 0);
	if (pid == 0) {
		struct sockaddr_in to = {.sin_family = AF_INET, .sin_port = htons(7667)};
		int fd;
		if (unshare(CLONE_NEWNET) < 0 || write(done[1], "n", 1) != 1)
			_exit(1);
		if (read(go[0], &c, 1) != 1) /* the host side moved our end in */
			_exit(2);
		if (system("ip link set lo up && ip addr add 10.213.0.2/24 dev hcsecB && "
			   "ip link set hcsecB up") != 0)
			_exit(3);
		inet_pton(AF_INET, "10.213.0.1", &to.sin_addr);
		fd = socket(AF_INET, SOCK_DGRAM, 0);
		usleep(300000); /* the link comes up */
		for (int k = 0; k < 3; k++)
			if (sendto(fd, msg, len, 0, (struct sockaddr *)&to, sizeof(to)) !=
			    (ssize_t)len)
				_exit(4);
		_exit(0);
	}
	ck_assert_int_eq(read(done[0], &c, 1), 1);
	snprintf(cmd, sizeof(cmd),
		 "ip link add hcsecA type veth peer name hcsecB && ip link set hcsecB netns %d && "
		 "ip addr add 10.213.0.1/24 dev hcsecA && ip link set hcsecA up",
		 (int)pid);
	ck_assert_int_eq(system(cmd), 0);
	ck_assert_int_eq(write(go[1], "g", 1), 1);
	ck_assert_int_eq(waitpid(pid, &st, 0), pid);
	ck_assert_msg(WIFEXITED(st) && WEXITSTATUS(st) == 0, "sender exit %d", WEXITSTATUS(st));
	system("ip link del hcsecA 2>/dev/null");
	close(go[0]);
	close(go[1]);
	close(done[0]);
	close(done[1]);
}

START_TEST(lcm)
{
	struct hc_session *s = start("lcm", NULL, 0);
	struct watch w;
	struct calib c;
	int64_t refused;
	int copies = 0;

	/* a unicast datagram from another host's namespace, while the daemon's is the last
	 * socket bound to the LCM port (the kernel hands a unicast datagram to one socket
	 * only): it reaches the daemon, which refuses it, and nothing starts */
	{
		uint8_t payload[256], dgram[512];
		char ch[128];
		const struct hc_config *cfg = hc_session_config(s);
		headcal_command_t m = {.utime = hc_clock_utime(),
				       .robot = (char *)cfg->robot.name,
				       .request_id = 2002,
				       .command = HEADCAL_COMMAND_T_START};
		int n = headcal_command_t_encode(payload, 0, sizeof(payload), &m);
		double t0 = hc_clock_mono_s();
		hc_channel(ch, sizeof(ch), cfg->robot.name, "COMMAND");
		unicast_from_another_namespace(
		    dgram, lcm_datagram(dgram, sizeof(dgram), ch, payload, (size_t)n));
		while (!count_in(hc_session_path(s, "headcald.log"),
				 "command 2002 rejected: start and confirm") &&
		       hc_clock_mono_s() - t0 < 10)
			usleep(50000);
		usleep(500000); /* the other copies */
		/* sent three times (a datagram may be lost): each copy that arrived is refused
		 * and counted (a refused command is not kept as "seen": resent, it is refused
		 * again) */
		n = count_in(hc_session_path(s, "headcald.log"),
			     "command 2002 rejected: start and confirm");
		ck_assert_msg(n >= 1 && n <= 3,
			      "the unicast command did not reach the daemon (see %s)",
			      hc_session_path(s, "headcald.log"));
		copies = n;
	}
	watch_open(&w, hc_session_config(s));
	fresh_status(&w);
	refused = counter(&w, "lcm_commands_refused");
	ck_assert_int_eq(refused, copies);
	ck_assert_int_eq(w.state, HEADCAL_CYCLE_STATUS_T_STATE_IDLE);
	ck_assert_int_eq(stored_results(hc_session_path(s, "state")), 0);

	/* start and confirm on LCM: refused, counted, nothing starts */
	send_command(&w, HEADCAL_COMMAND_T_START, 1001);
	wait_answer(&w, 1001, "rejected: start and confirm are taken only on the control socket");
	send_command(&w, HEADCAL_COMMAND_T_CONFIRM, 1002);
	wait_answer(&w, 1002, "rejected: start and confirm");
	watch_for(&w, 1.0);
	ck_assert_int_eq(w.state, HEADCAL_CYCLE_STATUS_T_STATE_IDLE);
	fresh_status(&w);
	ck_assert_int_eq(counter(&w, "lcm_commands_refused"), copies + 2);

	watch_for(&w, 1.0);
	ck_assert_int_eq(w.state, HEADCAL_CYCLE_STATUS_T_STATE_IDLE);
	ck_assert_int_eq(stored_results(hc_session_path(s, "state")), 0);

	/* an abort on LCM with [lcm] commands = none (the default): refused, the calibration
	 * goes on to its result */
	calib_start(&c, s, HC_AXIS_MASK(HC_AXIS_X));
	while (w.state == HEADCAL_CYCLE_STATUS_T_STATE_IDLE && !c.done)
		lcm_handle_timeout(w.lcm, 20);
	send_command(&w, HEADCAL_COMMAND_T_ABORT, 1003);
	wait_answer(&w, 1003, "rejected: aborts on LCM are off");
	calib_wait(&c, &w);
	ck_assert_msg(c.res != NULL, "%s", c.err.msg);
	json_object_put(c.res);
	watch_close(&w);
	hc_session_stop(s);

	/* with [lcm] commands = abort, an HMI's abort on LCM is obeyed */
	{
		struct hc_cfg_override ov[] = {{"lcm", "commands", "abort"}};
		s = start("lcm-abort", ov, 1);
	}
	watch_open(&w, hc_session_config(s));
	calib_start(&c, s, HC_AXIS_MASK(HC_AXIS_X));
	while (w.state == HEADCAL_CYCLE_STATUS_T_STATE_IDLE && !c.done)
		lcm_handle_timeout(w.lcm, 20);
	send_command(&w, HEADCAL_COMMAND_T_ABORT, 1004);
	wait_answer(&w, 1004, "accepted: aborting");
	calib_wait(&c, &w);
	ck_assert_ptr_null(c.res);
	ck_assert_msg(strstr(c.err.msg, "abort"), "%s", c.err.msg);
	send_command(&w, HEADCAL_COMMAND_T_START, 1005); /* still only an abort */
	wait_answer(&w, 1005, "rejected: start and confirm");
	watch_close(&w);
	hc_session_stop(s);
}
END_TEST

/* ---- lcm_abort: refused commands under the HMI's ids do not suppress its abort ---- */

/* A command on LCM and its answer (a fresh one: an earlier answer under the same id does not
 * count). */
static void ask_lcm(struct watch *w, int8_t command, int64_t id, const char *want)
{
	w->answered_id = 0;
	send_command(w, command, id);
	wait_answer(w, id, want);
}

/* Until a calibration is moving the robot (a move request is out and the status says so). */
static void until_moving(struct watch *w, struct calib *c)
{
	while ((w->n_req < 1 || w->state == HEADCAL_CYCLE_STATUS_T_STATE_IDLE) && !c->done)
		lcm_handle_timeout(w->lcm, 20);
	ck_assert_msg(!c->done, "the calibration ended before it moved: %s", c->err.msg);
}

/* The calibration was aborted, a stop request went out after stops_before of them, and the
 * robot is at rest. */
static void aborted_and_at_rest(struct watch *w, struct calib *c, int stops_before)
{
	double q0[8];
	int j;

	calib_wait(c, w);
	ck_assert_msg(c->res == NULL, "the calibration ran to its result: the abort was lost");
	json_object_put(c->res);
	ck_assert_msg(strstr(c->err.msg, "abort"), "%s", c->err.msg);
	watch_for(w, 1.0);
	ck_assert_msg(w->n_stop > stops_before, "no stop request after the abort");
	memcpy(q0, w->q, sizeof(q0));
	watch_for(w, 1.0);
	for (j = 0; j < w->cfg->robot.n_joints && j < 8; j++)
		ck_assert_msg(fabs(w->q[j] - q0[j]) < 1e-4, "joint %d still moves (%g in 1 s)", j,
			      w->q[j] - q0[j]);
}

START_TEST(lcm_abort)
{
	struct hc_cfg_override ov[] = {{"lcm", "commands", "abort"}};
	struct hc_session *s = start("lcm-abort-ids", ov, 1);
	const int64_t next = 7000; /* the HMI's next ids, which its statuses make public */
	struct watch w;
	struct calib c;
	int64_t id;
	int stops;

	watch_open(&w, hc_session_config(s));
	fresh_status(&w);
	/* another sender on LCM: refused starts and confirms under the HMI's next 8 ids */
	for (id = next; id < next + 8; id++) {
		ask_lcm(&w, HEADCAL_COMMAND_T_START, id, "rejected: start and confirm");
		ask_lcm(&w, HEADCAL_COMMAND_T_CONFIRM, id, "rejected: start and confirm");
	}
	calib_start(&c, s, HC_AXIS_MASK(HC_AXIS_X));
	until_moving(&w, &c);
	stops = w.n_stop;
	/* the HMI's abort, under the first of them: obeyed, the robot stops */
	ask_lcm(&w, HEADCAL_COMMAND_T_ABORT, next, "accepted: aborting");
	aborted_and_at_rest(&w, &c, stops);

	/* and again, under an id the attacker used last: an abort is never "seen before", not
	 * even its own resend */
	calib_start(&c, s, HC_AXIS_MASK(HC_AXIS_X));
	until_moving(&w, &c);
	stops = w.n_stop;
	ask_lcm(&w, HEADCAL_COMMAND_T_ABORT, next + 7, "accepted: aborting");
	aborted_and_at_rest(&w, &c, stops);
	ask_lcm(&w, HEADCAL_COMMAND_T_ABORT, next + 7, "rejected: no calibration is running");
	watch_close(&w);
	hc_session_stop(s);
}
END_TEST

/* ---- control_hold: silent clients cannot hold the control socket shut ---- */

/* Run `headcal ARGS...` as root; its exit status, its output in out. */
static int run_cli(const char *out, char *const args[])
{
	pid_t pid = fork();
	int st;

	ck_assert_int_ge(pid, 0);
	if (pid == 0) {
		int fd = open(out, O_WRONLY | O_CREAT | O_TRUNC, 0644);
		if (fd < 0 || dup2(fd, 1) < 0 || dup2(fd, 2) < 0)
			_exit(120);
		execv(args[0], args);
		_exit(122);
	}
	ck_assert_int_eq(waitpid(pid, &st, 0), pid);
	return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

START_TEST(control_hold)
{
	struct hc_session *s = start("control-hold", NULL, 0);
	const struct hc_config *cfg = hc_session_config(s);
	const char *bin = getenv("HEADCAL_BIN");
	char *abort_argv[] = {(char *)bin, "abort", "--config",
			      (char *)hc_session_path(s, "config"), NULL};
	char out[600], line[HC_CONTROL_LINE_MAX], *text;
	int silent[CONN_SLOTS], k, rc, stops, refused_at_once = 0, closed = 0;
	struct watch w;
	struct calib c;
	double t0, took;

	ck_assert_ptr_nonnull(bin);
	snprintf(out, sizeof(out), "%s/abort.out", hc_session_path(s, "dir"));
	watch_open(&w, cfg);
	calib_start(&c, s, HC_AXIS_MASK(HC_AXIS_X));
	until_moving(&w, &c);

	/* 8 clients (an operator's, or hung ones) connect and say nothing; one of them sends
	 * half a request */
	for (k = 0; k < CONN_SLOTS; k++) {
		silent[k] = hc_control_connect(cfg->daemon.control_socket);
		ck_assert_msg(silent[k] >= 0, "connect %d: %s", k, strerror(-silent[k]));
	}
	ck_assert_int_eq(send(silent[0], "{\"command\":", 11, MSG_NOSIGNAL), 11);
	/* the daemon took them in: the last free slot waits for nobody (it is kept for an
	 * abort), so the last of them is refused at once, the others are held */
	for (k = 0; k < CONN_SLOTS; k++)
		if (hc_control_read_line(silent[k], line, sizeof(line),
					 k == CONN_SLOTS - 1 ? 1000 : 20) > 0) {
			refused_at_once++;
			ck_assert_msg(strstr(line, "too many connections"), "%s", line);
		}
	watch_for(&w, 0.2);

	/* headcal abort, while the other seven hold their slots: it gets through and the robot
	 * stops */
	stops = w.n_stop;
	t0 = hc_clock_mono_s();
	rc = run_cli(out, abort_argv);
	took = hc_clock_mono_s() - t0;
	text = slurp(out);
	ck_assert_msg(rc == 0 && strstr(text, "accepted: aborting"),
		      "headcal abort: exit %d after "
		      "%.2f s: %s",
		      rc, took, text);
	free(text);
	ck_assert_int_eq(refused_at_once, 1);
	fprintf(stderr,
		"control_hold: headcal abort answered in %.2f s beside %d silent "
		"connections\n",
		took, CONN_SLOTS - 1);
	aborted_and_at_rest(&w, &c, stops);

	/* the silent ones (and the half request) were closed after their 2 s, with a word */
	for (k = 0; k < CONN_SLOTS - 1; k++) {
		int n = hc_control_read_line(silent[k], line, sizeof(line), 4000);
		if (n > 0 && strstr(line, "no request within 2 s") &&
		    hc_control_read_line(silent[k], line, sizeof(line), 1000) == 0)
			closed++;
		close(silent[k]);
	}
	close(silent[CONN_SLOTS - 1]);
	ck_assert_int_eq(closed, CONN_SLOTS - 1);
	watch_close(&w);
	hc_session_stop(s);
}
END_TEST

/* ---- link: forged, replayed and out-of-order move messages ---- */

static void forge_status(struct watch *w, const struct hc_link_key *key, int64_t session,
			 int64_t seq, int8_t status)
{
	headcal_move_status_t m = {.utime = 1, /* tells the forgeries from the controller's */
				   .robot = (char *)w->cfg->robot.name,
				   .session = session,
				   .nonce = w->ctrl_nonce,
				   .seq = seq,
				   .status = status,
				   .message = ""};
	uint8_t tag[HC_LINK_TAG_LEN];
	char ch[128];

	ck_assert_int_eq(hc_link_sign_status(key, &m, tag), 0);
	channel(w, "MOVE_STATUS", ch, sizeof(ch));
	headcal_move_status_t_publish(w->lcm, ch, &m);
}

static void forge_request(struct watch *w, const struct hc_link_key *key, const struct req *like,
			  int64_t seq, double q2)
{
	char *names[] = {"q2"};
	double target[] = {q2};
	headcal_move_request_t m = {.utime = 1, /* tells the forgeries from the daemon's */
				    .robot = (char *)w->cfg->robot.name,
				    .session = like ? like->session : 0,
				    .nonce = like ? like->nonce : 0,
				    .seq = seq,
				    .num_joints = 1,
				    .joint_name = names,
				    .target = target};
	uint8_t tag[HC_LINK_TAG_LEN];
	char ch[128];

	if (key)
		ck_assert_int_eq(hc_link_sign_request(key, &m, tag), 0);
	channel(w, "MOVE_REQUEST", ch, sizeof(ch));
	headcal_move_request_t_publish(w->lcm, ch, &m);
}

START_TEST(link_messages)
{
	struct hc_session *s = start("link", NULL, 0);
	const struct hc_config *cfg = hc_session_config(s);
	struct hc_link_key key, wrong;
	struct hc_error err = {0};
	struct watch w;
	struct calib c;
	double forged_t = 0;
	int64_t old_before = 0, old_after = 0;
	int stage = 0, i;

	ck_assert_msg(hc_link_key_load(hc_session_path(s, "key"), &key, &err) == 0, "%s", err.msg);
	wrong = key;
	wrong.k[7] ^= 0x40;
	watch_open(&w, cfg);
	fresh_status(&w);
	ck_assert_str_eq(w.warning, "");
	calib_start(&c, s, HC_AXIS_MASK(HC_AXIS_X));
	while (!c.done) {
		lcm_handle_timeout(w.lcm, 10);
		if (stage == 0 && w.n_req >= 1 && w.ctrl_nonce) {
			/* the first move is out: a DONE under another key, one for another session,
			 * one for a seq not sent yet; then a genuine-looking DONE (our key, its
			 * session and seq) long before the robot can be there */
			const struct req *q = &w.req[0];
			forge_status(&w, &wrong, q->session, q->seq, HEADCAL_MOVE_STATUS_T_DONE);
			forge_status(&w, &key, q->session ^ 0x10, q->seq,
				     HEADCAL_MOVE_STATUS_T_DONE);
			forge_status(&w, &key, q->session, q->seq + 7, HEADCAL_MOVE_STATUS_T_DONE);
			forge_status(&w, &key, q->session, q->seq, HEADCAL_MOVE_STATUS_T_DONE);
			forged_t = hc_clock_mono_s();
			/* and move requests to the controller: unsigned, under another key, and a
			 * replay of the daemon's own first one, each sending q2 to 100 deg */
			forge_request(&w, NULL, q, q->seq + 1, 100 * DEG);
			forge_request(&w, &wrong, q, q->seq + 1, 100 * DEG);
			stage = 1;
		}
		if (stage == 1 && w.n_req >= 2) {
			/* an old seq: the first move's, now that the second is out (the
			 * controller's own late answers to the first move count as old too, so
			 * this one is counted by the difference it makes) */
			fresh_status(&w);
			old_before = counter(&w, "link_old_seq");
			forge_status(&w, &key, w.req[1].session, w.req[0].seq,
				     HEADCAL_MOVE_STATUS_T_DONE);
			forge_request(&w, &key, &w.req[0], w.req[0].seq, 100 * DEG);
			watch_for(&w, 0.3);
			fresh_status(&w);
			old_after = counter(&w, "link_old_seq");
			stage = 2;
		}
	}
	pthread_join(c.th, NULL);
	ck_assert_msg(c.res != NULL, "%s (logs in %s)", c.err.msg, hc_session_path(s, "dir"));
	json_object_put(c.res);
	ck_assert_int_eq(stage, 2);

	/* the forged DONE did not send the next move before the robot was there */
	ck_assert_msg(w.done_t[0] > 0,
		      "the controller never finished the first move: the next request superseded "
		      "it, %.3f s after the forged DONE",
		      w.req[1].t - forged_t);
	ck_assert_msg(w.done_t[0] - forged_t > 0.2,
		      "the forged DONE came only %.3f s before the real one: no proof",
		      w.done_t[0] - forged_t);
	ck_assert_msg(w.req[1].t >= w.done_t[0] - 0.02,
		      "the next move went %.3f s after the forged DONE, %.3f s before the robot "
		      "arrived",
		      w.req[1].t - forged_t, w.done_t[0] - w.req[1].t);

	/* what the daemon dropped, by reason: exactly what was forged */
	fresh_status(&w);
	ck_assert_int_eq(counter(&w, "link_bad_tag"), 1);
	ck_assert_int_eq(counter(&w, "link_other_session"), 1);
	ck_assert_int_eq(counter(&w, "link_future_seq"), 1);
	ck_assert_msg(old_after - old_before == 1, "old seq counted %lld times for one",
		      (long long)(old_after - old_before));
	/* the controller dropped the forged requests; the robot never went to 100 deg */
	ck_assert_msg(w.q2_max < 95 * DEG, "q2 reached %.1f deg", w.q2_max / DEG);
	i = count_in(hc_session_path(s, "sim.log"), "dropped (bad tag");
	ck_assert_msg(i == 2, "the controller dropped %d requests for a bad tag, want 2", i);
	i = count_in(hc_session_path(s, "sim.log"), "dropped (stale nonce") +
	    count_in(hc_session_path(s, "sim.log"), "dropped (old seq");
	ck_assert_msg(i >= 1, "the controller dropped %d replayed requests, want them all", i);
	/* and no target outside the limits went out, in any request */
	ck_assert_int_ge(w.n_req, 4);
	ck_assert_int_eq(w.outside_limits, 0);
	watch_close(&w);
	hc_session_stop(s);
}
END_TEST

/* ---- replay: a recorded calibration played into a fresh cell ---- */

START_TEST(replay)
{
	struct hc_session *a = start("replay-a", NULL, 0), *b;
	char log[600], url[320], keyopt[600];
	struct hc_proc logger = {0}, player = {0};
	struct hc_error err = {0};
	struct watch w;
	struct calib c;
	double q0[8];
	int j, rc;

	snprintf(log, sizeof(log), "%s/calibration.lcmlog", hc_session_path(a, "dir"));
	hc_daemon_lcm_url(&hc_session_config(a)->daemon, url, sizeof(url));
	{
		/* Debian's lcm-logger (1.3.1) takes no -l: the URL goes by LCM_DEFAULT_URL */
		char *argv[] = {"/usr/bin/lcm-logger", "-f", log, NULL};
		setenv("LCM_DEFAULT_URL", url, 1);
		ck_assert_msg(hc_proc_start(&logger, "lcm-logger", argv, -1, HC_PROC_READY_NONE,
					    hc_session_path(a, "dir"), &err) == 0,
			      "%s", err.msg);
	}
	watch_open(&w, hc_session_config(a));
	watch_for(&w, 0.5);
	calib_start(&c, a, HC_AXIS_MASK(HC_AXIS_X));
	calib_wait(&c, &w);
	ck_assert_msg(c.res != NULL, "%s", c.err.msg);
	json_object_put(c.res);
	watch_for(&w, 0.5);
	ck_assert_int_ge(w.n_req, 4); /* approach, station, turn, depart */
	watch_close(&w);
	hc_proc_stop(&logger, 5000);
	snprintf(keyopt, sizeof(keyopt), "%s", hc_session_path(a, "key"));
	hc_session_stop(a);

	/* a fresh daemon and cell, even with the same key */
	{
		struct hc_cfg_override ov[] = {{"motion", "key_file", keyopt}};
		b = start("replay-b", ov, 1);
	}
	watch_open(&w, hc_session_config(b));
	watch_for(&w, 1.0);
	ck_assert(w.have_q);
	memcpy(q0, w.q, sizeof(q0));
	{
		char *argv[] = {"/usr/bin/lcm-logplayer", "-s", "2", log, NULL};
		ck_assert_msg(hc_proc_start(&player, "lcm-logplayer", argv, -1, HC_PROC_READY_NONE,
					    hc_session_path(b, "dir"), &err) == 0,
			      "%s", err.msg);
	}
	{
		double t0 = hc_clock_mono_s();
		while (!hc_proc_reap(&player) && hc_clock_mono_s() - t0 < 120)
			lcm_handle_timeout(w.lcm, 20);
		rc = player.pid ? -1 : 0;
		hc_proc_stop(&player, 1000);
		ck_assert_msg(rc == 0, "lcm-logplayer did not finish in 120 s");
	}
	watch_for(&w, 1.0);
	/* nothing moved, nothing was stored */
	for (j = 0; j < hc_session_config(b)->robot.n_joints && j < 8; j++)
		ck_assert_msg(fabs(w.q[j] - q0[j]) < 1e-4, "joint %d moved by %g", j,
			      w.q[j] - q0[j]);
	ck_assert_int_eq(stored_results(hc_session_path(b, "state")), 0);
	j = count_in(hc_session_path(b, "sim.log"), "dropped (stale nonce");
	ck_assert_msg(j >= 4, "the cell dropped %d replayed requests as stale, want every one", j);
	ck_assert_int_eq(count_in(hc_session_path(b, "sim.log"), ": in position"), 0);
	{
		char *dlog = slurp(hc_session_path(b, "headcald.log"));
		ck_assert_msg(!strstr(dlog, "on the control socket"), "%s", dlog);
		ck_assert_msg(!strstr(dlog, "move 1"), "%s", dlog);
		free(dlog);
	}
	watch_close(&w);
	hc_session_stop(b);
}
END_TEST

/* ---- stops: a replayed announcement, a full ring, a request never delivered ---- */

/* Slower than `fast`: the first move lasts seconds, so that an abort lands in its middle. */
static struct hc_session *start_slow(const char *tag, const struct hc_cfg_override *extra, int n)
{
	struct hc_cfg_override ov[NFAST + 2];
	char name[64], work[256];
	struct hc_session *s;
	int i, k = 0;

	for (i = 0; i < NFAST; i++)
		if (strcmp(fast[i].section, "sim"))
			ov[k++] = fast[i];
	ov[k++] = (struct hc_cfg_override){"sim", "speed_deg_s", "15"};
	ov[k++] = (struct hc_cfg_override){"sim", "accel_deg_s2", "300"};
	snprintf(name, sizeof(name), "headcal-sec-%s", tag);
	s = harness_session(name, ov, k, extra, n, 120000, work, sizeof(work));
	chmod(work, 0755);
	return s;
}

/* `headcal abort` as an operator (nobody in the operator group), not waited for. */
static pid_t abort_async(struct hc_session *s, const char *out)
{
	const char *bin = getenv("HEADCAL_BIN");
	char *argv[] = {(char *)bin, "abort", "--config", (char *)hc_session_path(s, "config"),
			NULL};
	gid_t gid = (gid_t)atoi(hc_session_config(s)->daemon.operator_group);
	pid_t pid;

	ck_assert_ptr_nonnull(bin);
	pid = fork();
	ck_assert_int_ge(pid, 0);
	if (pid == 0) {
		gid_t groups[1] = {gid};
		int fd = open(out, O_WRONLY | O_CREAT | O_TRUNC, 0644);
		if (fd < 0 || dup2(fd, 1) < 0 || dup2(fd, 2) < 0)
			_exit(120);
		if (setgroups(1, groups) < 0 || setgid(NOBODY) < 0 || setuid(NOBODY) < 0)
			_exit(121);
		execv(argv[0], argv);
		_exit(122);
	}
	return pid;
}

static void abort_reap(pid_t pid, const char *out)
{
	int st;

	ck_assert_int_eq(waitpid(pid, &st, 0), pid);
	if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) {
		char *t = slurp(out);
		ck_abort_msg("headcal abort: exit %d: %s", WEXITSTATUS(st), t);
	}
}

/* Until the controller says MOVING for a move of the calibration c (60 s at most). */
static void wait_moving(struct watch *w, struct calib *c)
{
	double t0 = hc_clock_mono_s();

	w->moving_seq = 0;
	while (!w->moving_seq && !c->done && hc_clock_mono_s() - t0 < 60)
		lcm_handle_timeout(w->lcm, 10);
	ck_assert_msg(w->moving_seq, "no move began");
}

/* headcal abort while a move is under way: the seconds until the controller answered a stop
 * (its DONE "stopped"); limit when it never did. */
static double abort_and_time(struct hc_session *s, struct watch *w, double limit)
{
	char out[600];
	double t0;
	pid_t pid;

	snprintf(out, sizeof(out), "%s/abort.out", hc_session_path(s, "dir"));
	w->stop_done_t = 0;
	t0 = w->stop_mark = hc_clock_mono_s();
	pid = abort_async(s, out);
	while (!w->stop_done_t && hc_clock_mono_s() - t0 < limit)
		lcm_handle_timeout(w->lcm, 5);
	abort_reap(pid, out);
	return w->stop_done_t ? w->stop_done_t - t0 : limit;
}

/* The joints stand still (after the stop had 0.3 s to take). */
static void assert_still(struct watch *w)
{
	double q0[8];
	int j;

	watch_for(w, 0.3);
	memcpy(q0, w->q, sizeof(q0));
	watch_for(w, 0.7);
	for (j = 0; j < w->cfg->robot.n_joints && j < 8; j++)
		ck_assert_msg(fabs(w->q[j] - q0[j]) < 0.05 * DEG,
			      "joint %d still moves after the stop: %.3f deg in 0.7 s", j + 1,
			      (w->q[j] - q0[j]) / DEG);
}

START_TEST(stop_replay)
{
	struct hc_session *s = start_slow("stop-replay", NULL, 0);
	struct watch w;
	struct calib c;
	double t_plain, t_replay, t0;
	int64_t other0, other1;
	char ch[128];

	struct hc_error err = {0};

	watch_open(&w, hc_session_config(s));
	/* an announcement of the daemon's previous run: it names that run's session, and its
	 * nonce is stale once the daemon started again (the controller draws a new one when it
	 * follows a new session, and on every idle period) */
	w.record_ann = 1;
	t0 = hc_clock_mono_s();
	while (!w.ann_len && hc_clock_mono_s() - t0 < 5)
		lcm_handle_timeout(w.lcm, 20);
	ck_assert_msg(w.ann_len > 0, "no announcement from the controller in 5 s");
	ck_assert_msg(hc_session_restart_daemon(s, &err) == 0, "%s", err.msg);
	watch_for(&w, 1.0);

	/* without a replay */
	calib_start(&c, s, HC_AXIS_MASK(HC_AXIS_X));
	wait_moving(&w, &c);
	watch_for(&w, 0.3);
	t_plain = abort_and_time(s, &w, 15);
	ck_assert_msg(t_plain < 15, "the stop was never answered, even without a replay");
	assert_still(&w);
	calib_wait(&c, &w);
	ck_assert_msg(c.res == NULL && strstr(c.err.msg, "abort"), "%s", c.err.msg);

	/* the same with the old announcement replayed once the move has begun */
	fresh_status(&w);
	other0 = counter(&w, "link_other_session");
	calib_start(&c, s, HC_AXIS_MASK(HC_AXIS_X));
	wait_moving(&w, &c);
	channel(&w, "MOVE_STATUS", ch, sizeof(ch));
	for (int k = 0; k < 3; k++)
		ck_assert_int_eq(lcm_publish(w.lcm, ch, w.ann, w.ann_len), 0);
	watch_for(&w, 0.3);
	t_replay = abort_and_time(s, &w, 15);
	fprintf(stderr,
		"stop_replay: headcal abort to the controller's answer to the stop: %.3f s "
		"without the replay, %.3f s with it%s\n",
		t_plain, t_replay, t_replay >= 15 ? " (never answered)" : "");
	ck_assert_msg(t_replay < t_plain + 0.5,
		      "the replayed announcement delayed the stop: %.3f s, %.3f s without it",
		      t_replay, t_plain);
	assert_still(&w);
	calib_wait(&c, &w);
	ck_assert_msg(c.res == NULL && strstr(c.err.msg, "abort"), "%s", c.err.msg);
	fresh_status(&w);
	other1 = counter(&w, "link_other_session");
	fprintf(stderr, "stop_replay: announcements of another session dropped: %lld\n",
		(long long)(other1 - other0));
	ck_assert_msg(other1 - other0 >= 3, "the replayed announcement was not dropped as another "
					    "session's");
	watch_close(&w);
	hc_session_stop(s);
}
END_TEST

/* Refused start commands on LCM, as fast as they go: each refusal publishes a status. */
struct flood {
	const struct hc_config *cfg;
	lcm_t *lcm;
	pthread_t th;
	int stop;
	long sent;
};

static void *flood_main(void *arg)
{
	struct flood *f = arg;
	headcal_command_t m = {.robot = (char *)f->cfg->robot.name,
			       .command = HEADCAL_COMMAND_T_START};
	char ch[128];
	int64_t id = 500000;

	hc_channel(ch, sizeof(ch), f->cfg->robot.name, "COMMAND");
	while (!__atomic_load_n(&f->stop, __ATOMIC_ACQUIRE)) {
		m.utime = hc_clock_utime();
		m.request_id = id++;
		headcal_command_t_publish(f->lcm, ch, &m);
		f->sent++;
	}
	return NULL;
}

/* The daemon's thread named comm (/proc/PID/task/TID/comm), or -1. */
static pid_t daemon_thread(pid_t pid, const char *comm)
{
	char path[384], name[32];
	struct dirent *e;
	pid_t tid = -1;
	DIR *d;

	snprintf(path, sizeof(path), "/proc/%d/task", (int)pid);
	d = opendir(path);
	ck_assert_ptr_nonnull(d);
	while (tid < 0 && (e = readdir(d))) {
		FILE *f;
		if (e->d_name[0] == '.')
			continue;
		snprintf(path, sizeof(path), "/proc/%d/task/%s/comm", (int)pid, e->d_name);
		f = fopen(path, "r");
		if (f && fgets(name, sizeof(name), f)) {
			name[strcspn(name, "\n")] = '\0';
			if (!strcmp(name, comm))
				tid = (pid_t)atoi(e->d_name);
		}
		if (f)
			fclose(f);
	}
	closedir(d);
	return tid;
}

START_TEST(stop_urgent)
{
	struct hc_cfg_override ov[] = {{"daemon", "lcm_ring_slots", "4"}};
	struct hc_session *s = start_slow("stop-urgent", ov, 1);
	const char *dlog = hc_session_path(s, "headcald.log");
	struct flood f = {.cfg = hc_session_config(s)};
	char url[320], out[600];
	struct watch w;
	struct calib c;
	double t0, t_thaw = -1, t_stop = -1;
	int answered0, st;
	pid_t pid, pub;

	watch_open(&w, hc_session_config(s));
	fresh_status(&w);
	calib_start(&c, s, HC_AXIS_MASK(HC_AXIS_X));
	wait_moving(&w, &c);
	/* the publisher thread held (as a loaded machine may hold it), so that the flood fills
	 * the ring for certain: each refused command publishes a status */
	pub = daemon_thread(hc_session_pid(s, 1), "headcal-pub");
	ck_assert_msg(pub > 0, "no publisher thread (headcal-pub) in headcald %d",
		      (int)hc_session_pid(s, 1));
	ck_assert_int_eq(ptrace(PTRACE_SEIZE, pub, 0, 0), 0);
	ck_assert_int_eq(ptrace(PTRACE_INTERRUPT, pub, 0, 0), 0);
	ck_assert_int_eq(waitpid(pub, &st, __WALL), pub);
	hc_daemon_lcm_url(&f.cfg->daemon, url, sizeof(url));
	f.lcm = lcm_create(url);
	ck_assert_ptr_nonnull(f.lcm);
	ck_assert_int_eq(pthread_create(&f.th, NULL, flood_main, &f), 0);
	t0 = hc_clock_mono_s();
	while (!count_in(dlog, "LCM ring full") && hc_clock_mono_s() - t0 < 10)
		usleep(20000);
	ck_assert_msg(count_in(dlog, "LCM ring full") > 0,
		      "the flood (%ld commands) did not fill the daemon's ring in 10 s", f.sent);
	/* an abort in the flood, the ring full: the stop is taken all the same, and goes out
	 * first once the thread runs again */
	answered0 = count_in(dlog, ") answered");
	snprintf(out, sizeof(out), "%s/abort.out", hc_session_path(s, "dir"));
	t0 = hc_clock_mono_s();
	pid = abort_async(s, out);
	abort_reap(pid, out);
	usleep(300000);
	ck_assert_int_eq(ptrace(PTRACE_DETACH, pub, 0, 0), 0);
	t_thaw = hc_clock_mono_s() - t0;
	while (hc_clock_mono_s() - t0 < 10) {
		if (count_in(dlog, ") answered") > answered0) {
			t_stop = hc_clock_mono_s() - t0;
			break;
		}
		usleep(10000);
	}
	__atomic_store_n(&f.stop, 1, __ATOMIC_RELEASE);
	pthread_join(f.th, NULL);
	lcm_destroy(f.lcm);
	fprintf(stderr,
		"stop_urgent: %ld refused commands sent; headcal abort answered with the ring "
		"full, the publisher running again %.3f s later; the stop answered %.3f s after "
		"headcal abort%s\n",
		f.sent, t_thaw, t_stop, t_stop < 0 ? " (never)" : "");
	ck_assert_msg(t_stop >= 0, "the stop was not answered in 10 s (see %s)", dlog);
	ck_assert_msg(t_stop < t_thaw + 1.0, "the stop was answered %.3f s after the thread ran",
		      t_stop - t_thaw);
	assert_still(&w);
	calib_wait(&c, &w);
	ck_assert_msg(c.res == NULL && strstr(c.err.msg, "abort"), "%s", c.err.msg);
	watch_close(&w);
	hc_session_stop(s);
}
END_TEST

START_TEST(undelivered)
{
	struct hc_session *s = start_slow("undelivered", NULL, 0);
	const char *slog = hc_session_path(s, "sim.log");
	struct hc_link_key key;
	struct hc_error err = {0};
	struct watch w;
	struct calib c;
	char *names[] = {"q2"};
	double target[1], q0[8], t;
	uint8_t tag[HC_LINK_TAG_LEN], lost[1024];
	int64_t lost_seq;
	int n, stale0, j;
	char ch[128];

	ck_assert_msg(hc_link_key_load(hc_session_path(s, "key"), &key, &err) == 0, "%s", err.msg);
	watch_open(&w, hc_session_config(s));
	fresh_status(&w);
	calib_start(&c, s, HC_AXIS_MASK(HC_AXIS_X));
	wait_moving(&w, &c);
	{
		/* what a lost datagram leaves behind: a move request as the daemon signs it (its
		 * session, the controller's nonce of the moment, a seq above every one sent),
		 * recorded but never delivered: q2 40 degrees away */
		headcal_move_request_t m = {.utime = hc_clock_utime(),
					    .robot = (char *)w.cfg->robot.name,
					    .session = w.session,
					    .nonce = w.ctrl_nonce,
					    .seq = w.last_seq + 100,
					    .num_joints = 1,
					    .joint_name = names,
					    .target = target};
		target[0] = w.q[1] > 0 ? w.q[1] - 40 * DEG : w.q[1] + 40 * DEG;
		ck_assert_int_eq(hc_link_sign_request(&key, &m, tag), 0);
		n = headcal_move_request_t_encode(lost, 0, sizeof(lost), &m);
		ck_assert_int_gt(n, 0);
	}
	t = abort_and_time(s, &w, 15);
	ck_assert_msg(t < 15, "the stop was never answered");
	calib_wait(&c, &w);
	ck_assert_ptr_null(c.res);
	watch_for(&w, 1.5); /* an idle period: the controller announces */
	memcpy(q0, w.q, sizeof(q0));
	stale0 = count_in(slog, "dropped (stale nonce");
	channel(&w, "MOVE_REQUEST", ch, sizeof(ch));
	for (int k = 0; k < 3; k++)
		ck_assert_int_eq(lcm_publish(w.lcm, ch, lost, n), 0);
	watch_for(&w, 2.0);
	for (j = 0; j < w.cfg->robot.n_joints && j < 8; j++)
		ck_assert_msg(fabs(w.q[j] - q0[j]) < 0.05 * DEG,
			      "the undelivered request moved joint %d by %.2f deg", j + 1,
			      (w.q[j] - q0[j]) / DEG);
	fprintf(stderr, "undelivered: the replayed request dropped %d times as stale\n",
		count_in(slog, "dropped (stale nonce") - stale0);
	ck_assert_int_ge(count_in(slog, "dropped (stale nonce") - stale0, 1);

	/* the daemon gone (frozen: nothing more comes from it, no stop follows): a request
	 * recorded for its session and the nonce the controller announces now, replayed once the
	 * controller has idled HC_LINK_IDLE_RENEW_MS, moves nothing */
	watch_for(&w, 1.0);
	ck_assert_int_eq(kill(hc_session_pid(s, 1), SIGSTOP), 0);
	{
		headcal_move_request_t m = {.utime = hc_clock_utime(),
					    .robot = (char *)w.cfg->robot.name,
					    .session = w.session,
					    .nonce = w.ctrl_nonce,
					    .seq = lost_seq = w.last_seq + 200,
					    .num_joints = 1,
					    .joint_name = names,
					    .target = target};
		target[0] = w.q[1] > 0 ? w.q[1] - 40 * DEG : w.q[1] + 40 * DEG;
		ck_assert_int_eq(hc_link_sign_request(&key, &m, tag), 0);
		n = headcal_move_request_t_encode(lost, 0, sizeof(lost), &m);
		ck_assert_int_gt(n, 0);
	}
	watch_for(&w, HC_LINK_IDLE_RENEW_MS / 1000.0 + 1.5);
	stale0 = count_in(slog, "dropped (stale nonce");
	for (int k = 0; k < 3; k++)
		ck_assert_int_eq(lcm_publish(w.lcm, ch, lost, n), 0);
	watch_for(&w, 2.0);
	/* the joints come from the frozen daemon: the controller's own word says what moved */
	ck_assert_msg(w.moving_seq != lost_seq,
		      "with the daemon gone, the undelivered request (seq %lld) moved the robot "
		      "after the controller idled %d ms",
		      (long long)lost_seq, HC_LINK_IDLE_RENEW_MS);
	fprintf(stderr, "undelivered, daemon gone: the replay dropped %d times as stale\n",
		count_in(slog, "dropped (stale nonce") - stale0);
	ck_assert_int_ge(count_in(slog, "dropped (stale nonce") - stale0, 1);
	ck_assert_int_eq(kill(hc_session_pid(s, 1), SIGCONT), 0);
	watch_close(&w);
	hc_session_stop(s);
}
END_TEST

/* ---- key: the link key is the daemon's alone ---- */

/* The daemon's log from offset on (what its last start wrote). */
static char *log_since(const char *path, size_t offset)
{
	char *t = slurp(path), *r;

	r = strdup(strlen(t) > offset ? t + offset : "");
	free(t);
	return r;
}

/* Restart the daemon with the key as it is now: the start must fail, and its log name the key
 * and each of want. */
static void refused_with(struct hc_session *s, const char *why, const char *const *want, int n)
{
	const char *key = hc_session_path(s, "key"), *dlog = hc_session_path(s, "headcald.log");
	struct hc_error err;
	struct stat st;
	char *log;
	size_t off;
	int i;

	off = stat(dlog, &st) == 0 ? (size_t)st.st_size : 0;
	hc_error_clear(&err);
	ck_assert_msg(hc_session_restart_daemon(s, &err) < 0, "%s: the daemon started", why);
	log = log_since(dlog, off);
	ck_assert_msg(strstr(log, key), "%s: the log does not name %s: %s", why, key, log);
	for (i = 0; i < n; i++)
		ck_assert_msg(strstr(log, want[i]), "%s: no '%s' in the log: %s", why, want[i],
			      log);
	free(log);
}

START_TEST(key_private)
{
	struct hc_session *s = start("key", NULL, 0);
	const struct hc_config *cfg = hc_session_config(s);
	const char *key = hc_session_path(s, "key");
	char out[600], *text;
	char *cat_key[] = {"/bin/cat", (char *)key, NULL};
	const gid_t operators = (gid_t)atoi(cfg->daemon.operator_group);
	const gid_t daemon_only = 4243; /* a group no operator is in: the package's headcald */
	struct hc_error err;
	int rc;

	snprintf(out, sizeof(out), "%s/cat.out", hc_session_path(s, "dir"));
	ck_assert_int_eq(chmod(hc_session_path(s, "dir"), 0755), 0);

	/* the key as the docs said before: root, the operators' group, 0640. A member of the
	 * group reads it (and could sign moves of their own): the daemon refuses it */
	ck_assert_int_eq(chown(key, 0, operators), 0);
	ck_assert_int_eq(chmod(key, 0640), 0);
	rc = run_as_nobody(operators, 1, out, cat_key);
	ck_assert_msg(rc == 0, "a member of the operator group cannot read a 0640 key (exit %d)",
		      rc);
	{
		const char *want[] = {"readable by the operator group", "sudo chgrp headcald"};
		refused_with(s, "readable by the operators", want, 2);
	}
	/* writable by its group, whatever group that is */
	ck_assert_int_eq(chown(key, 0, daemon_only), 0);
	ck_assert_int_eq(chmod(key, 0660), 0);
	{
		const char *want[] = {"writable by its group", "sudo chmod g-w"};
		refused_with(s, "group-writable", want, 2);
	}
	/* another user's: they could rewrite it */
	ck_assert_int_eq(chown(key, NOBODY, daemon_only), 0);
	ck_assert_int_eq(chmod(key, 0640), 0);
	{
		const char *want[] = {"belongs to uid 65534", "sudo chown root"};
		refused_with(s, "another user's", want, 2);
	}
	/* root's, in a group no operator is in: the daemon starts; the operator cannot read it */
	ck_assert_int_eq(chown(key, 0, daemon_only), 0);
	hc_error_clear(&err);
	ck_assert_msg(hc_session_restart_daemon(s, &err) == 0, "%s", err.msg);
	rc = run_as_nobody(operators, 1, out, cat_key);
	text = slurp(out);
	ck_assert_msg(rc != 0 && strstr(text, "Permission denied"),
		      "the operator read the key root:%u 0640 (exit %d: %s)", (unsigned)daemon_only,
		      rc, text);
	free(text);
	hc_session_stop(s);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("security");
	struct hc_error err = {0};
	struct {
		const char *name;
		const TTest *test;
	} cases[] = {{"control", control},
		     {"control_hold", control_hold},
		     {"lcm", lcm},
		     {"lcm_abort", lcm_abort},
		     {"link", link_messages},
		     {"replay", replay},
		     {"stop_replay", stop_replay},
		     {"stop_urgent", stop_urgent},
		     {"undelivered", undelivered},
		     {"key", key_private}};
	size_t i;

	if (geteuid() != 0) {
		fprintf(stderr, "security: needs root (other users, network namespaces, veth)\n");
		return EXIT_FAILURE;
	}
	if (hc_sim_private_net(&err) < 0) {
		fprintf(stderr, "security: %s\n", err.msg);
		return EXIT_FAILURE;
	}
	for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		TCase *tc = tcase_create(cases[i].name);
		tcase_set_timeout(tc, 400);
		tcase_add_test(tc, cases[i].test);
		suite_add_tcase(s, tc);
	}
	return harness_run_suite(s);
}
