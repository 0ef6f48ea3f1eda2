/* The commands that move the robot, sent to headcald over its control socket (hc_control.h):
 * the client that start, abort and confirm share (the answer, and a followed start's progress
 * on the same connection), and headcal abort and headcal confirm themselves. The client knows
 * the daemon's process (the socket's peer): when the connection ends before its end line and
 * that process is gone, it says so, whether a new instance listens, and what became of the
 * calibration, and exits HC_EXIT_DAEMON_GONE. */
#include "hc_cli.h"
#include <headcal/hc_config.h>

#include "hc_control.h"

#include <lcmtypes/headcal_command_t.h>

#include <errno.h>
#include <getopt.h>
#include <json-c/json.h>
#include <math.h>
#include <poll.h>
#include <pwd.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

/* How long a client whose daemon went away waits for a new instance to listen on the socket
 * (systemd restarts headcald 2 s after a failure: RestartSec=), and how long it gives a daemon
 * that closed the connection to exit (a stop whose abort outlasted its deadline). */
#define RESTART_WAIT_MS 5000
#define EXIT_WAIT_MS	2000

/* The daemon on the other end of a connection, and how far its calibration got. */
struct daemon_end {
	const char *path;
	pid_t pid;	     /* the socket's peer; 0 when unknown */
	int pidfd;	     /* readable once that process has exited; -1 when none */
	const char *command; /* the subcommand: start, verify, abort, confirm */
	int check;	     /* a check (headcal verify), not a calibration */
	int64_t request_id;  /* the daemon's id of the command */
	char state[32];	     /* the last state it reported ("": none yet) */
	int step, steps;
};

static void daemon_end_open(struct daemon_end *e, const char *path, int fd)
{
	struct hc_control_peer peer;

	memset(e, 0, sizeof(*e));
	e->path = path;
	e->pidfd = -1;
	if (hc_control_peer(fd, 0, &peer) < 0 || peer.pid <= 0)
		return;
	e->pid = peer.pid;
	/* a pidfd sees the exit even of a process not yet reaped, where kill(pid, 0) would
	 * still find it; without one (an old kernel) kill is what is left */
	e->pidfd = (int)syscall(SYS_pidfd_open, e->pid, 0);
}

static void daemon_end_close(struct daemon_end *e)
{
	if (e->pidfd >= 0)
		close(e->pidfd);
	e->pidfd = -1;
}

/* Has the daemon's process exited, waiting up to timeout_ms for it? 1, 0, or -1 unknown. */
static int daemon_exited(const struct daemon_end *e, int timeout_ms)
{
	if (e->pidfd >= 0) {
		struct pollfd p = {.fd = e->pidfd, .events = POLLIN};
		int r;
		while ((r = poll(&p, 1, timeout_ms)) < 0 && errno == EINTR)
			;
		return r > 0 ? 1 : r == 0 ? 0 : -1;
	}
	if (e->pid <= 0)
		return -1;
	for (;;) {
		struct timespec ts = {0, 100 * 1000000L};
		if (kill(e->pid, 0) < 0 && errno == ESRCH)
			return 1;
		if (timeout_ms <= 0)
			return 0;
		nanosleep(&ts, NULL);
		timeout_ms -= 100;
	}
}

/* The pid of a daemon listening at path now, waiting up to timeout_ms for one: a new instance
 * when it is not old; 0 when none listens. The connection is closed unused (the daemon drops
 * a connection that never said anything). */
static pid_t daemon_listening(const char *path, pid_t old, int timeout_ms)
{
	for (;;) {
		struct timespec ts = {0, 200 * 1000000L};
		struct hc_control_peer peer;
		int fd = hc_control_connect(path);
		if (fd >= 0) {
			pid_t pid = hc_control_peer(fd, 0, &peer) == 0 ? peer.pid : 0;
			close(fd);
			if (pid != old || pid <= 0)
				return pid > 0 ? pid : -1;
		}
		if (timeout_ms <= 0)
			return 0;
		nanosleep(&ts, NULL);
		timeout_ms -= 200;
	}
}

/* The connection ended before the end line (how: rc, 0 for its end, a negative errno). When the
 * daemon's process is gone: say so, whether a new instance listens, and what became of the
 * calibration, and return HC_EXIT_DAEMON_GONE; else (it still runs, or nobody can tell: its
 * pid unknown) HC_EXIT_FAIL. */
static int connection_ended(struct daemon_end *e, int rc, int answered)
{
	const char *what = e->check ? "check" : "calibration";
	int gone = daemon_exited(e, EXIT_WAIT_MS);
	pid_t now;

	if (gone <= 0) {
		fprintf(stderr,
			"headcal: headcald closed the connection before the end%s%s (%ssee "
			"journalctl -u headcald)\n",
			rc < 0 ? ": " : "", rc < 0 ? strerror(-rc) : "",
			gone == 0 ? "it still runs: " : "");
		return HC_EXIT_FAIL;
	}
	fprintf(stderr, "headcal: headcald (pid %d) went away (killed, crashed or stopped) ",
		(int)e->pid);
	if (!answered)
		fprintf(stderr, "before it answered the %s\n", e->command);
	else if (e->state[0])
		fprintf(stderr, "during the %s (request %lld), %s at step %d of %d\n", what,
			(long long)e->request_id, e->state, e->step, e->steps);
	else
		fprintf(stderr, "during the %s (request %lld)\n", what, (long long)e->request_id);
	now = daemon_listening(e->path, e->pid, RESTART_WAIT_MS);
	if (now > 0)
		fprintf(
		    stderr,
		    "headcal: headcald restarted (pid %d now): the new instance knows nothing of "
		    "this %s\n",
		    (int)now, what);
	else if (now < 0)
		fprintf(stderr, "headcal: a new headcald listens on %s\n", e->path);
	else
		fprintf(stderr,
			"headcal: no headcald listens on %s now (systemctl status headcald)\n",
			e->path);
	if (answered && !strcmp(e->state, "storing"))
		/* the result is written to a temporary file and renamed: the kill may have come
		 * just after the rename, before the end line */
		fprintf(stderr,
			"headcal: the %s was storing its result: it may have been stored (a "
			"result is written whole or not at all): check headcal results, and if "
			"it is not listed run it again: headcal %s; the next start retracts "
			"every probe before anything moves\n",
			what, e->command);
	else if (answered)
		fprintf(
		    stderr,
		    "headcal: the %s did not finish: nothing of it is stored half-way (a result "
		    "is written whole, at its end, or not at all: headcal results lists what "
		    "is stored); the robot is where its last move took it and a probe may still "
		    "be out: the next start retracts every probe before anything moves. Run it "
		    "again: headcal %s\n",
		    what, e->command);
	else
		fprintf(stderr,
			"headcal: no calibration runs now (a new instance starts idle, and its "
			"first start retracts every probe before anything moves); run it again "
			"if still needed: headcal %s\n",
			e->command);
	return HC_EXIT_DAEMON_GONE;
}

static const char *socket_of(const struct hc_config *cfg, const char *given)
{
	return given && *given ? given : cfg->daemon.control_socket;
}

/* Why a connection failed, in the operator's words; the exit status to return. */
static int connect_failed(const struct hc_config *cfg, const char *path, int rc)
{
	if (rc == -EACCES || rc == -EPERM) {
		struct passwd *pw = getpwuid(getuid());
		fprintf(stderr,
			"headcal: not allowed to use headcald's control socket %s: only members "
			"of group '%s' may start, abort or confirm a calibration. Join it with\n"
			"    sudo adduser %s %s\n"
			"and log in again.\n",
			path, cfg->daemon.operator_group, pw ? pw->pw_name : "USER",
			cfg->daemon.operator_group);
		return HC_EXIT_NOPERM;
	}
	if (rc == -ENOENT || rc == -ECONNREFUSED)
		fprintf(stderr,
			"headcal: no headcald at %s (is it running? systemctl status "
			"headcald)\n",
			path);
	else
		fprintf(stderr, "headcal: cannot connect to %s: %s\n", path, strerror(-rc));
	return HC_EXIT_FAIL;
}

static void draw(const char *state, double progress, const char *message, int tty, char *last,
		 size_t lastlen, int final)
{
	const int width = 30;
	int k, fill = (int)lround(progress * width);
	char bar[64], line[256];

	for (k = 0; k < width; k++)
		bar[k] = k < fill ? '#' : '.';
	bar[width] = '\0';
	snprintf(line, sizeof(line), "[%s] %3.0f%% %-12s %.60s", bar, progress * 100, state,
		 message);
	if (!strcmp(line, last) && !final)
		return;
	snprintf(last, lastlen, "%s", line);
	fprintf(stdout, "%s%s%s", tty ? "\r" : "", line, tty ? "\033[K" : "\n");
	if (final && tty)
		fputc('\n', stdout);
	fflush(stdout);
}

/* A check's verdict, as its end line carries it: the table, and the exit status. */
static int verdict(struct json_object *vf)
{
	struct json_object *x, *qs, *fa;
	int passed = json_object_object_get_ex(vf, "passed", &x) && json_object_get_boolean(x);
	size_t i;

	printf("check of calibration %s:\n",
	       json_object_object_get_ex(vf, "reference", &x) ? json_object_get_string(x) : "?");
	printf("  %-16s %12s %12s\n", "quantity", "diff um", "tol um");
	if (json_object_object_get_ex(vf, "quantities", &qs))
		for (i = 0; i < json_object_array_length(qs); i++) {
			struct json_object *q = json_object_array_get_idx(qs, i), *n, *df, *t, *w;
			if (!json_object_object_get_ex(q, "name", &n) ||
			    !json_object_object_get_ex(q, "difference_m", &df) ||
			    !json_object_object_get_ex(q, "tolerance_m", &t) ||
			    !json_object_object_get_ex(q, "within", &w))
				continue;
			printf("  %-16s %12.3f %12.3f%s\n", json_object_get_string(n),
			       json_object_get_double(df) * 1e6, json_object_get_double(t) * 1e6,
			       json_object_get_boolean(w) ? "" : "  OUT OF TOLERANCE");
		}
	/* the default tolerance: what it is, and what it means */
	if (json_object_object_get_ex(vf, "sigma_k", &x) &&
	    json_object_object_get_ex(vf, "false_alarm_rate", &fa))
		printf("  (tolerance %.2f combined sigma each: a false alarm rate of %.2g %% for "
		       "the whole check)\n",
		       json_object_get_double(x), json_object_get_double(fa) * 100);
	printf("%s\n", passed ? "passed: the calibration holds"
			      : "FAILED: out of tolerance (calibrate again: headcal start)");
	return passed ? HC_EXIT_OK : HC_EXIT_TOLERANCE;
}

/* The next line from the daemon, waiting up to timeout_ms: as hc_control_read_line, or
 * -ESRCH when the daemon's process exited while its end of the connection stays open (held
 * by another process): nothing more will come. */
static int next_line(int fd, const struct daemon_end *e, char *line, size_t len, int timeout_ms)
{
	struct pollfd p[2] = {{.fd = fd, .events = POLLIN}, {.fd = e->pidfd, .events = POLLIN}};
	int r;

	while ((r = poll(p, e->pidfd >= 0 ? 2 : 1, timeout_ms)) < 0 && errno == EINTR)
		;
	if (r == 0)
		return -ETIMEDOUT;
	if (r > 0 && !(p[0].revents & (POLLIN | POLLHUP | POLLERR)))
		return -ESRCH;
	/* what is there first (a last line the daemon sent before it exited), then its end */
	return hc_control_read_line(fd, line, len, 1000);
}

/* Follow a started calibration on its connection to the end: 0 stored, 1 otherwise (a check:
 * 0 within tolerance, 4 out of it; 75 when the daemon went away before the end). */
static int follow(int fd, struct daemon_end *e, int quiet)
{
	char line[HC_CONTROL_LINE_MAX], last[256] = "";
	int tty = isatty(STDOUT_FILENO);

	for (;;) {
		struct json_object *o, *v, *x;
		int n = next_line(fd, e, line, sizeof(line), 30000);

		if (n == -ETIMEDOUT) {
			fprintf(stderr, "headcal: headcald said nothing for 30 s\n");
			return HC_EXIT_FAIL;
		}
		if (n <= 0)
			return connection_ended(e, n, 1);
		o = json_tokener_parse(line);
		if (!o)
			continue;
		if (json_object_object_get_ex(o, "status", &v)) {
			const char *state = "", *msg = "";
			double p = 0;
			if (json_object_object_get_ex(v, "state", &x))
				state = json_object_get_string(x);
			if (json_object_object_get_ex(v, "progress", &x))
				p = json_object_get_double(x);
			if (json_object_object_get_ex(v, "message", &x))
				msg = json_object_get_string(x);
			snprintf(e->state, sizeof(e->state), "%s", state);
			if (json_object_object_get_ex(v, "step", &x))
				e->step = json_object_get_int(x);
			if (json_object_object_get_ex(v, "num_steps", &x))
				e->steps = json_object_get_int(x);
			if (!quiet)
				draw(state, p, msg, tty, last, sizeof(last), 0);
		} else if (json_object_object_get_ex(o, "end", &v)) {
			int ok = !strcmp(json_object_get_string(v), "done");
			const char *msg = json_object_object_get_ex(o, "message", &x)
					      ? json_object_get_string(x)
					      : "";
			if (!quiet)
				draw(ok ? "done" : "fault", ok ? 1.0 : 0, msg, tty, last,
				     sizeof(last), 1);
			if (ok && json_object_object_get_ex(o, "result", &x))
				printf("result %s\n", json_object_get_string(x));
			else if (!ok)
				fprintf(stderr, "headcal: %s\n", msg);
			if (ok && json_object_object_get_ex(o, "verify", &x)) {
				int rc = verdict(x);
				json_object_put(o);
				return rc;
			}
			json_object_put(o);
			return ok ? HC_EXIT_OK : HC_EXIT_FAIL;
		}
		json_object_put(o);
	}
}

int hc_cli_control(const struct hc_config *cfg, const char *socket_path,
		   const struct hc_control_request *r, int quiet)
{
	const char *path = socket_of(cfg, socket_path);
	struct daemon_end e;
	char msg[HC_CONTROL_LINE_MAX]; /* the answer's message fits its line, whatever the reason */
	int64_t id = 0;
	int fd, rc, tries = 0;

	for (;;) {
		fd = hc_control_connect(path);
		if (fd < 0)
			return connect_failed(cfg, path, fd);
		daemon_end_open(&e, path, fd);
		rc = hc_control_ask(fd, r, 10000, msg, sizeof(msg), &id);
		/* every slot held (by clients that have not sent their request, which headcald
		 * closes after 2 s): try again for 3 s; nothing was done */
		if (rc != 0 || !strstr(msg, "too many connections") || ++tries > 30)
			break;
		daemon_end_close(&e);
		close(fd);
		nanosleep(&(struct timespec){.tv_nsec = 100000000L}, NULL);
	}
	e.check = r->command == HC_CONTROL_VERIFY;
	e.command = r->command == HC_CONTROL_START    ? "start"
		    : r->command == HC_CONTROL_VERIFY ? "verify"
		    : r->command == HC_CONTROL_ABORT  ? "abort"
						      : "confirm";
	/* the connection's end instead of an answer (-EPROTO: nothing, or half a line) */
	if ((rc == -EPROTO || rc == -ECONNRESET || rc == -EPIPE) &&
	    daemon_exited(&e, EXIT_WAIT_MS) == 1) {
		rc = connection_ended(&e, rc, 0);
		goto out;
	}
	if (rc < 0) {
		fprintf(stderr, "headcal: no answer from headcald on %s: %s\n", path,
			rc == -ETIMEDOUT ? "timed out after 10 s" : strerror(-rc));
		rc = HC_EXIT_FAIL;
		goto out;
	}
	printf("%s\n", msg);
	fflush(stdout);
	if (rc == 0) {
		rc = HC_EXIT_FAIL;
		goto out;
	}
	e.request_id = id;
	rc = r->follow ? follow(fd, &e, quiet) : HC_EXIT_OK;
out:
	daemon_end_close(&e);
	close(fd);
	return rc;
}

int hc_cli_parse_axes(const char *s, int *axes)
{
	int n = 0;
	char buf[32], *tok, *save = NULL;

	snprintf(buf, sizeof(buf), "%s", s);
	for (tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
		int a = !strcmp(tok, "x")   ? HEADCAL_COMMAND_T_AXIS_X
			: !strcmp(tok, "y") ? HEADCAL_COMMAND_T_AXIS_Y
					    : -1;
		if (a < 0 || n == 2 || (n == 1 && axes[0] == a))
			return -1;
		axes[n++] = a;
	}
	return n;
}

int hc_cli_request(const char *config_path, const char *socket_path,
		   const struct hc_control_request *r, int quiet)
{
	static struct hc_config cfg;
	int rc = hc_cli_load_config(config_path, &cfg);

	return rc ? rc : hc_cli_control(&cfg, socket_path, r, quiet);
}

static int plain_command(int argc, char **argv, const char *name, enum hc_control_command command)
{
	static const struct option opts[] = {{"config", required_argument, NULL, 'c'},
					     {"socket", required_argument, NULL, 's'},
					     {"help", no_argument, NULL, 'h'},
					     {NULL, 0, NULL, 0}};
	const char *path = NULL, *sock = NULL;
	struct hc_control_request r = {.command = command};
	int c;

	while ((c = getopt_long(argc, argv, "c:s:h", opts, NULL)) != -1) {
		if (c == 'c') {
			path = optarg;
		} else if (c == 's') {
			sock = optarg;
		} else if (c == 'h') {
			printf("usage: headcal %s [--config FILE] [--socket PATH]\n", name);
			return HC_EXIT_OK;
		} else {
			return HC_EXIT_USAGE;
		}
	}
	if (optind < argc)
		return HC_EXIT_USAGE;
	return hc_cli_request(path, sock, &r, 1);
}

int hc_cli_abort(int argc, char **argv)
{
	return plain_command(argc, argv, "abort", HC_CONTROL_ABORT);
}

int hc_cli_confirm(int argc, char **argv)
{
	return plain_command(argc, argv, "confirm", HC_CONTROL_CONFIRM);
}
