/* A session: the simulated cell and headcald as two processes, and a calibration asked for
 * on the daemon's control socket and followed over LCM, as an operator would. */
#define _GNU_SOURCE
#include "hc_lcm_check.h"
#include "hc_clock.h"
#include <headcal/hc_config.h>
#include "hc_cycle.h"
#include <headcal/hc_daemon_cfg.h>
#include <headcal/hc_link.h>
#include "hc_control.h"
#include "hc_sim.h"
#include "hc_sim_session.h"
#include "hc_store.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>
#include <lcmtypes/headcal_command_t.h>
#include <lcmtypes/headcal_cycle_status_t.h>
#include <lcmtypes/headcal_move_request_t.h>
#include <lcmtypes/headcal_move_status_t.h>
#include <lcmtypes/headcal_result_t.h>

#define PATHLEN 640

struct hc_session {
	char workdir[PATHLEN - 64], config[PATHLEN], truth_path[PATHLEN], state[PATHLEN];
	char simlog[PATHLEN], dlog[PATHLEN], headcal[PATHLEN - 32], headcald[PATHLEN];
	char key[PATHLEN], control[PATHLEN], group[32];
	struct hc_config *cfg;
	struct hc_proc sim, daemon;
	struct hc_sim_truth truth;
	int stop_fd, ready_timeout_ms;
};

/* ---- config rewriting ---- */

static void trim(char *s)
{
	char *p = s, *e;

	while (*p == ' ' || *p == '\t')
		p++;
	memmove(s, p, strlen(p) + 1);
	e = s + strlen(s);
	while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\n' || e[-1] == '\r'))
		*--e = '\0';
}

/* The section a line opens ("" when it opens none), or the key it sets. */
static int parse_line(const char *line, char *section, char *key, size_t len)
{
	char buf[1024], *p;

	section[0] = key[0] = '\0';
	snprintf(buf, sizeof(buf), "%s", line);
	if ((p = strpbrk(buf, ";#")) && (p == buf || p[-1] == ' ' || p[-1] == '\t'))
		*p = '\0';
	trim(buf);
	if (buf[0] == '[' && (p = strchr(buf, ']'))) {
		*p = '\0';
		snprintf(section, len, "%s", buf + 1);
		trim(section);
		return 1;
	}
	if ((p = strchr(buf, '='))) {
		*p = '\0';
		trim(buf);
		snprintf(key, len, "%s", buf);
	}
	return 0;
}

static void flush_section(FILE *out, const char *section, const struct hc_cfg_override *ov, int n,
			  char *done)
{
	int i;

	for (i = 0; i < n; i++)
		if (!done[i] && !strcmp(ov[i].section, section)) {
			if (ov[i].value)
				fprintf(out, "%s = %s\n", ov[i].key, ov[i].value);
			done[i] = 1;
		}
}

int hc_cfg_rewrite(const char *src, const char *dst, const struct hc_cfg_override *ov, int n,
		   struct hc_error *err)
{
	FILE *in = fopen(src, "r"), *out;
	char line[1024], section[1024] = "", sec[1024], key[1024], tmp[PATHLEN + 8];
	char done[64] = {0};
	int i, rc = 0;

	if (n > 64)
		return hc_error_set(err, -E2BIG, "too many config overrides");
	if (!in)
		return hc_error_set(err, -errno, "%s: %s", src, strerror(errno));
	snprintf(tmp, sizeof(tmp), "%s.tmp", dst);
	out = fopen(tmp, "w");
	if (!out) {
		rc = -errno;
		fclose(in);
		return hc_error_set(err, rc, "%s: %s", tmp, strerror(-rc));
	}
	while (fgets(line, sizeof(line), in)) {
		int replaced = 0;

		if (parse_line(line, sec, key, sizeof(sec))) {
			flush_section(out, section, ov, n, done);
			snprintf(section, sizeof(section), "%s", sec);
		} else if (key[0]) {
			for (i = 0; i < n; i++)
				if (!strcmp(ov[i].section, section) && !strcmp(ov[i].key, key)) {
					if (!done[i] && ov[i].value)
						fprintf(out, "%s = %s\n", key, ov[i].value);
					done[i] = 1;
					replaced = 1;
				}
		}
		if (!replaced)
			fputs(line, out);
	}
	flush_section(out, section, ov, n, done);
	for (i = 0; i < n; i++)
		if (!done[i] && ov[i].value) {
			fprintf(out, "\n[%s]\n", ov[i].section);
			flush_section(out, ov[i].section, ov, n, done);
		}
	fclose(in);
	if (fclose(out) != 0 || rename(tmp, dst) < 0) {
		rc = -errno;
		unlink(tmp);
		return hc_error_set(err, rc, "%s: %s", dst, strerror(-rc));
	}
	return 0;
}

/* ---- processes ---- */

static int open_log(const char *path)
{
	return open(path, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
}

static int start_daemon(struct hc_session *s, struct hc_error *err)
{
	char *argv[] = {s->headcald, (char *)"--config", s->config, NULL};
	int fd = open_log(s->dlog), rc;

	rc = hc_proc_start(&s->daemon, "headcald", argv, fd, HC_PROC_READY_NOTIFY, s->workdir, err);
	if (fd >= 0)
		close(fd);
	if (rc == 0)
		rc = hc_proc_wait_ready(&s->daemon, s->ready_timeout_ms, s->stop_fd, err);
	if (rc < 0 && rc != -EINTR) {
		size_t l = strlen(err->msg);
		snprintf(err->msg + l, sizeof(err->msg) - l, " (see %s)", s->dlog);
	}
	return rc;
}

struct hc_session *hc_session_start(const struct hc_session_opts *o, struct hc_error *err)
{
	struct hc_session *s = calloc(1, sizeof(*s));
	struct hc_cfg_override ov[64];
	char bus[PATHLEN + 8];
	int n = 0, i, fd, rc;

	if (!s || o->n_overrides > 56) {
		free(s);
		hc_error_set(err, -ENOMEM, "out of memory");
		return NULL;
	}
	s->stop_fd = o->stop_fd;
	s->ready_timeout_ms = o->ready_timeout_ms > 0 ? o->ready_timeout_ms : 60000;
	s->sim.ready_fd = s->daemon.ready_fd = -1;
	s->cfg = calloc(1, sizeof(*s->cfg));
	if (!s->cfg) {
		hc_error_set(err, -ENOMEM, "out of memory");
		goto fail;
	}
	if (strlen(o->workdir) >= sizeof(s->workdir)) {
		hc_error_set(err, -ENAMETOOLONG, "%s: name too long", o->workdir);
		goto fail;
	}
	snprintf(s->workdir, sizeof(s->workdir), "%s", o->workdir);
	if (mkdir(s->workdir, 0755) < 0 && errno != EEXIST) {
		hc_error_set(err, -errno, "%s: %s", s->workdir, strerror(errno));
		goto fail;
	}
	snprintf(s->config, sizeof(s->config), "%s/cell.conf", s->workdir);
	snprintf(s->truth_path, sizeof(s->truth_path), "%s/truth.json", s->workdir);
	snprintf(s->simlog, sizeof(s->simlog), "%s/sim.log", s->workdir);
	snprintf(s->dlog, sizeof(s->dlog), "%s/headcald.log", s->workdir);
	if (o->state_dir)
		snprintf(s->state, sizeof(s->state), "%s", o->state_dir);
	else
		snprintf(s->state, sizeof(s->state), "%s/state", s->workdir);
	snprintf(bus, sizeof(bus), "%s/can", s->workdir);
	/* the source's backend decides whether the bus directory applies */
	if (hc_config_load(o->config, s->cfg, err) < 0)
		goto fail;
	{
		int local = s->cfg->can.backend == HC_CAN_LOCAL;
		for (i = 0; i < o->n_overrides; i++)
			if (!strcmp(o->overrides[i].section, "can") &&
			    !strcmp(o->overrides[i].key, "backend"))
				local = !strcmp(o->overrides[i].value, "local");
		if (local)
			ov[n++] = (struct hc_cfg_override){"can", "bus", bus};
	}
	ov[n++] = (struct hc_cfg_override){"daemon", "state_dir", s->state};
	ov[n++] = (struct hc_cfg_override){"sim", "truth_file", s->truth_path};
	/* its own link key and control socket, for the user who runs it */
	snprintf(s->key, sizeof(s->key), "%s/link.key", s->workdir);
	snprintf(s->control, sizeof(s->control), "%s/control", s->workdir);
	snprintf(s->group, sizeof(s->group), "%u", (unsigned)getgid());
	if (access(s->key, F_OK) < 0 && hc_link_key_create(s->key, err) < 0)
		goto fail;
	{
		const struct hc_cfg_override mine[] = {
		    {"motion", "key_file", s->key},
		    {"daemon", "control_socket", s->control},
		    {"daemon", "operator_group", s->group},
		};
		for (size_t k = 0; k < sizeof(mine) / sizeof(mine[0]); k++) {
			int given = 0;
			for (i = 0; i < o->n_overrides; i++)
				given |= !strcmp(o->overrides[i].section, mine[k].section) &&
					 !strcmp(o->overrides[i].key, mine[k].key);
			if (!given) /* the caller's own wins */
				ov[n++] = mine[k];
		}
	}
	for (i = 0; i < o->n_overrides; i++)
		ov[n++] = o->overrides[i];
	if (hc_cfg_rewrite(o->config, s->config, ov, n, err) < 0 ||
	    hc_config_load(s->config, s->cfg, err) < 0)
		goto fail;
	if (o->headcal)
		snprintf(s->headcal, sizeof(s->headcal), "%s", o->headcal);
	else if (hc_proc_find("headcal", "/usr/bin", s->headcal, sizeof(s->headcal)) < 0) {
		hc_error_set(err, -ENOENT,
			     "cannot find headcal next to this program or in /usr/bin");
		goto fail;
	}
	if (o->headcald) {
		snprintf(s->headcald, sizeof(s->headcald), "%s", o->headcald);
	} else {
		char dir[PATHLEN - 32], *slash;
		snprintf(dir, sizeof(dir), "%s", s->headcal);
		slash = strrchr(dir, '/');
		if (slash)
			*slash = '\0';
		/* the build tree keeps both programs together; an install puts the daemon in
		 * sbin beside bin (PREFIX/sbin), or in /usr/sbin */
		snprintf(s->headcald, sizeof(s->headcald), "%s/headcald", dir);
		if (access(s->headcald, X_OK) < 0)
			snprintf(s->headcald, sizeof(s->headcald), "%s/../sbin/headcald", dir);
		if (access(s->headcald, X_OK) < 0)
			snprintf(s->headcald, sizeof(s->headcald), "/usr/sbin/headcald");
		if (access(s->headcald, X_OK) < 0) {
			hc_error_set(err, -ENOENT,
				     "cannot find headcald next to %s, in ../sbin or in /usr/sbin",
				     s->headcal);
			goto fail;
		}
	}
	{
		char *argv[] = {s->headcal, (char *)"sim", (char *)"--config", s->config, NULL};
		fd = open_log(s->simlog);
		rc = hc_proc_start(&s->sim, "headcal-sim", argv, fd, HC_PROC_READY_FD, s->workdir,
				   err);
		if (fd >= 0)
			close(fd);
		if (rc == 0)
			rc = hc_proc_wait_ready(&s->sim, s->ready_timeout_ms, s->stop_fd, err);
		if (rc < 0) {
			size_t l = strlen(err->msg);
			snprintf(err->msg + l, sizeof(err->msg) - l, " (see %s)", s->simlog);
			goto fail;
		}
	}
	if (hc_sim_truth_read(s->truth_path, &s->truth, err) < 0 || start_daemon(s, err) < 0)
		goto fail;
	return s;
fail:
	hc_session_stop(s);
	return NULL;
}

int hc_session_restart_daemon(struct hc_session *s, struct hc_error *err)
{
	hc_proc_stop(&s->daemon, 10000);
	return start_daemon(s, err);
}

void hc_session_stop(struct hc_session *s)
{
	if (!s)
		return;
	hc_proc_stop(&s->daemon, 10000);
	hc_proc_stop(&s->sim, 10000);
	free(s->cfg);
	free(s);
}

const struct hc_config *hc_session_config(const struct hc_session *s)
{
	return s->cfg;
}

const char *hc_session_path(const struct hc_session *s, const char *what)
{
	if (!strcmp(what, "config"))
		return s->config;
	if (!strcmp(what, "truth"))
		return s->truth_path;
	if (!strcmp(what, "state"))
		return s->state;
	if (!strcmp(what, "sim.log"))
		return s->simlog;
	if (!strcmp(what, "headcald.log"))
		return s->dlog;
	if (!strcmp(what, "control"))
		return s->cfg->daemon.control_socket;
	if (!strcmp(what, "key"))
		return s->cfg->cycle.key_file;
	return s->workdir;
}

const struct hc_sim_truth *hc_session_truth(const struct hc_session *s)
{
	return &s->truth;
}

pid_t hc_session_pid(const struct hc_session *s, int daemon)
{
	return daemon ? s->daemon.pid : s->sim.pid;
}

/* ---- a calibration over LCM ---- */

struct follow {
	struct hc_session *s;
	const struct hc_session_run *run;
	lcm_t *lcm;
	char ch_cmd[128], ch_req[128];
	int64_t request_id;
	int accepted, busy, finished, fault;
	char msg[256];
	char result_id[HC_STORE_ID_MAX];
	/* the operator */
	int jogging, confirming;
	int64_t jog_seq;
	char jogged[160];	    /* the instruction last acted on */
	struct hc_link_daemon link; /* the operator's jogs go to the controller signed */
	struct hc_link_key key;
	int have_key;
};

/* Ask the daemon on its control socket, as an operator would: 1 accepted, 0 rejected (why in
 * f->msg), negative errno when there is no answer. A start's request id is the daemon's. */
static int command(struct follow *f, enum hc_control_command cmd)
{
	const struct hc_session_run *r = f->run;
	struct hc_control_request q = {.command = cmd};
	char msg[256];
	int64_t id = 0;
	int fd, rc;

	if (cmd == HC_CONTROL_START) {
		q.repeats = r->repeats;
		q.mode = r->mode < 0 ? 0 : r->mode == HC_EVAL_HOLD ? 1 : 2;
		if (r->axes & HC_AXIS_MASK(HC_AXIS_X))
			q.axes[q.n_axes++] = 0;
		if (r->axes & HC_AXIS_MASK(HC_AXIS_Y))
			q.axes[q.n_axes++] = 1;
	}
	fd = hc_control_connect(f->s->cfg->daemon.control_socket);
	if (fd < 0)
		return fd;
	rc = hc_control_ask(fd, &q, 10000, msg, sizeof(msg), &id);
	close(fd);
	if (rc == 0)
		snprintf(f->msg, sizeof(f->msg), "%s", msg);
	if (rc == 1 && cmd == HC_CONTROL_START)
		f->request_id = id;
	return rc;
}

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const headcal_cycle_status_t *m,
		      void *user)
{
	struct follow *f = user;
	const char *msg = m->message ? m->message : "";

	(void)rb;
	(void)ch;
	if (strcmp(m->robot, f->s->cfg->robot.name) != 0)
		return;
	if (!f->accepted)
		return;
	if (!strncmp(msg, "accepted:", 9) || !strncmp(msg, "rejected:", 9))
		return;
	if (m->request_id != f->request_id)
		return;
	if (m->state != HEADCAL_CYCLE_STATUS_T_STATE_IDLE) {
		f->busy = 1;
	} else if (f->busy && !f->finished) {
		f->fault = m->fault;
		if (m->fault != HEADCAL_CYCLE_STATUS_T_FAULT_NONE) {
			snprintf(f->msg, sizeof(f->msg), "the calibration stopped: %s", msg);
			f->finished = -1;
		}
	}
	if (f->run->progress) {
		struct hc_session_progress p = {0};
		p.state = m->state;
		snprintf(p.state_name, sizeof(p.state_name), "%s", m->state_name);
		p.progress = m->progress;
		snprintf(p.message, sizeof(p.message), "%s", msg);
		p.waiting_confirm = m->state == HEADCAL_CYCLE_STATUS_T_STATE_WAIT_CONFIRM;
		f->run->progress(f->run->user, &p);
	}
	/* the operator: jog to the published target through the controller, then confirm */
	if (m->state != HEADCAL_CYCLE_STATUS_T_STATE_WAIT_CONFIRM) {
		f->jogging = f->confirming = 0;
		f->jogged[0] = '\0';
		return;
	}
	/* a new instruction (the cycle may go from one confirm straight to the next) */
	if (strcmp(msg, f->jogged) != 0)
		f->jogging = f->confirming = 0;
	if (f->run->operator_jogs && !f->jogging && !f->confirming && m->num_joints > 0) {
		headcal_move_request_t r = {.utime = hc_clock_utime(),
					    .robot = f->s->cfg->robot.name,
					    .seq = f->jog_seq + 1,
					    .num_joints = m->num_joints,
					    .joint_name = m->joint_name,
					    .target = m->target};
		uint8_t tag[HC_LINK_TAG_LEN];

		hc_link_daemon_stamp(&f->link, &r);
		if (f->have_key &&
		    (f->link.peer_nonce == 0 || hc_link_sign_request(&f->key, &r, tag)))
			return; /* the controller has not announced itself yet: jog later */
		snprintf(f->jogged, sizeof(f->jogged), "%s", msg);
		f->jog_seq++;
		headcal_move_request_t_publish(f->lcm, f->ch_req, &r);
		f->jogging = 1;
	}
}

HC_LCM_CHECKED_HANDLER(on_status_raw, headcal_cycle_status_t, hc_lcm_decode_cycle_status, on_status,
		       NULL)

static void on_move(const lcm_recv_buf_t *rb, const char *ch, const headcal_move_status_t *m,
		    void *user)
{
	struct follow *f = user;

	(void)rb;
	(void)ch;
	if (strcmp(m->robot, f->s->cfg->robot.name))
		return;
	/* the controller's nonce (announcements), and the answers to the operator's jogs */
	if (f->have_key &&
	    hc_link_daemon_check(&f->link, &f->key, m, f->jogging ? f->jog_seq : 0) != HC_LINK_OK)
		return;
	if (!f->jogging || m->seq != f->jog_seq)
		return;
	if (m->status == HEADCAL_MOVE_STATUS_T_DONE) {
		f->jogging = 0;
		f->confirming = 1;
		if (command(f, HC_CONTROL_CONFIRM) != 1) {
			f->confirming = 0; /* not there yet: jog and confirm again */
			f->jogged[0] = '\0';
		}
	} else if (m->status == HEADCAL_MOVE_STATUS_T_FAILED) {
		snprintf(f->msg, sizeof(f->msg), "the operator's jog failed: %s", m->message);
		f->finished = -1;
	}
}

HC_LCM_CHECKED_HANDLER(on_move_raw, headcal_move_status_t, hc_lcm_decode_move_status, on_move, NULL)

static void on_result(const lcm_recv_buf_t *rb, const char *ch, const headcal_result_t *m,
		      void *user)
{
	struct follow *f = user;

	(void)rb;
	(void)ch;
	if (m->request_id != f->request_id || strcmp(m->robot, f->s->cfg->robot.name))
		return;
	snprintf(f->result_id, sizeof(f->result_id), "%s", m->id);
	if (!m->ok) {
		snprintf(f->msg, sizeof(f->msg), "the result is not ok: %s", m->message);
		f->finished = -1;
	} else {
		f->finished = 1;
	}
}

struct json_object *hc_session_calibrate(struct hc_session *s, const struct hc_session_run *run,
					 struct hc_error *err)
{
	struct follow f = {.s = s, .run = run};
	lcm_subscription_t *sub_status;
	headcal_result_t_subscription_t *sub_result;
	lcm_subscription_t *sub_move;
	char url[320], ch[128];
	double start = hc_clock_mono_s(), timeout = run->timeout_s > 0 ? run->timeout_s : 600;
	double sent = 0;
	struct json_object *o = NULL;
	struct hc_store *store;

	hc_daemon_lcm_url(&s->cfg->daemon, url, sizeof(url));
	f.lcm = lcm_create(url);
	if (!f.lcm) {
		hc_error_set(err, -ENETUNREACH, "cannot join LCM at %s", url);
		return NULL;
	}
	hc_channel(f.ch_cmd, sizeof(f.ch_cmd), s->cfg->robot.name, "COMMAND");
	hc_channel(f.ch_req, sizeof(f.ch_req), s->cfg->robot.name, "MOVE_REQUEST");
	hc_channel(ch, sizeof(ch), s->cfg->robot.name, "STATUS");
	sub_status = lcm_subscribe(f.lcm, ch, on_status_raw, &f);
	hc_channel(ch, sizeof(ch), s->cfg->robot.name, "RESULT");
	sub_result = headcal_result_t_subscribe(f.lcm, ch, on_result, &f);
	hc_channel(ch, sizeof(ch), s->cfg->robot.name, "MOVE_STATUS");
	sub_move = lcm_subscribe(f.lcm, ch, on_move_raw, &f);
	if (hc_link_daemon_init(&f.link, s->cfg->robot.name) < 0) {
		hc_error_set(err, -EIO, "getrandom: no session for the operator's jogs");
		lcm_destroy(f.lcm);
		return NULL;
	}
	if (s->cfg->cycle.key_file[0] && s->cfg->cycle.authenticate) {
		if (hc_sim_key_load(s->cfg, &f.key, err) < 0) {
			lcm_destroy(f.lcm);
			return NULL;
		}
		f.have_key = 1;
	}
	while (!f.finished) {
		struct pollfd pfd[2] = {{.fd = lcm_get_fileno(f.lcm), .events = POLLIN},
					{.fd = s->stop_fd, .events = POLLIN}};
		double t = hc_clock_mono_s();

		if (!f.accepted && t - sent > 2) { /* until the daemon listens */
			int rc = command(&f, HC_CONTROL_START);
			if (rc == 0) {
				f.finished = -1; /* rejected: f.msg says why */
				break;
			}
			f.accepted = rc == 1;
			sent = t;
		}
		if (t - start > timeout) {
			hc_error_set(err, -ETIMEDOUT, "no result within %.0f s", timeout);
			break;
		}
		if (hc_proc_reap(&s->daemon)) {
			hc_error_set(err, -ECHILD, "headcald exited (see %s)", s->dlog);
			break;
		}
		if (poll(pfd, 2, 200) < 0 && errno != EINTR)
			break;
		if (pfd[1].revents & POLLIN) {
			command(&f, HC_CONTROL_ABORT);
			hc_error_set(err, -EINTR, "interrupted: the calibration was aborted");
			break;
		}
		if (pfd[0].revents & POLLIN)
			lcm_handle(f.lcm);
	}
	/* the generated stub's subscription (result) is freed only by its unsubscribe */
	if (sub_status)
		lcm_unsubscribe(f.lcm, sub_status);
	if (sub_result)
		headcal_result_t_unsubscribe(f.lcm, sub_result);
	if (sub_move)
		lcm_unsubscribe(f.lcm, sub_move);
	lcm_destroy(f.lcm);
	if (f.finished < 0)
		hc_error_set(err, -EPROTO, "%s", f.msg);
	if (f.finished != 1)
		return NULL;
	store = hc_store_open(s->state, err);
	if (store) {
		o = hc_store_load(store, f.result_id, err);
		hc_store_close(store);
	}
	return o;
}
