/* The integration tests' process harness (tests/harness.h): child processes with a log and a
 * notify socket of their own, one reader thread for every notify socket, waits on what the
 * processes say. */
#define _GNU_SOURCE
#include "harness.h"

#include <check.h>
#include <errno.h>
#include <math.h>
#include <fcntl.h>
#include <ftw.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include "hc_clock.h"
#include <headcal/hc_link.h>

double harness_now_s(void)
{
	return hc_clock_mono_s();
}

const char *harness_bin(const char *name)
{
	const char *var = !strcmp(name, "headcald") ? "HEADCALD_BIN" : "HEADCAL_BIN";
	const char *path = getenv(var);

	ck_assert_msg(path != NULL, "%s is not set (ctest sets it to the %s program)", var, name);
	return path;
}

char *harness_slurp(const char *path, size_t *len)
{
	FILE *f = fopen(path, "rb");
	char *buf;
	long n;

	ck_assert_msg(f != NULL, "%s: %s", path, strerror(errno));
	fseek(f, 0, SEEK_END);
	n = ftell(f);
	rewind(f);
	buf = calloc(1, (size_t)n + 1);
	ck_assert_int_eq(fread(buf, 1, (size_t)n, f), (size_t)n);
	fclose(f);
	if (len)
		*len = (size_t)n;
	return buf;
}

int harness_capture(const char *dir, int (*cmd)(int, char **), char **out, char **err, int argc,
		    ...)
{
	char *argv[16], opath[128], epath[128];
	int so = dup(1), se = dup(2), fo, fe, rc, i;
	va_list ap;

	ck_assert_int_lt(argc, 16);
	va_start(ap, argc);
	for (i = 0; i < argc; i++)
		argv[i] = va_arg(ap, char *);
	va_end(ap);
	argv[argc] = NULL;
	snprintf(opath, sizeof(opath), "%s/out", dir);
	snprintf(epath, sizeof(epath), "%s/err", dir);
	fflush(stdout);
	fflush(stderr);
	fo = open(opath, O_WRONLY | O_CREAT | O_TRUNC, 0644);
	fe = open(epath, O_WRONLY | O_CREAT | O_TRUNC, 0644);
	dup2(fo, 1);
	dup2(fe, 2);
	optind = 0; /* getopt afresh for every run */
	rc = cmd(argc, argv);
	fflush(stdout);
	fflush(stderr);
	dup2(so, 1);
	dup2(se, 2);
	close(fo);
	close(fe);
	close(so);
	close(se);
	*out = harness_slurp(opath, NULL);
	*err = harness_slurp(epath, NULL);
	return rc;
}

static int remove_one(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
	(void)st;
	(void)flag;
	(void)ftw;
	return remove(path) < 0 ? -1 : 0;
}

void harness_remove_dir(const char *dir)
{
	if (getenv("HEADCAL_KEEP"))
		fprintf(stderr, "kept %s\n", dir);
	else if (nftw(dir, remove_one, 16, FTW_DEPTH | FTW_PHYS) < 0)
		fprintf(stderr, "could not remove %s: %s\n", dir, strerror(errno));
}

/* ---- the notify reader ---- */

/* The processes whose notify sockets the reader drains. A test's processes may live on its
 * stack: harness_close takes a process out (under the lock) before it closes its socket, so
 * the reader never touches a finished test's process. */
#define MAX_PROCS 8
static struct harness_proc *procs[MAX_PROCS];
static int n_procs;
static pthread_mutex_t procs_lock = PTHREAD_MUTEX_INITIALIZER;
static pthread_t reader_th;
static int reader_started;

static int registered(const struct harness_proc *p)
{
	int i;

	for (i = 0; i < n_procs; i++)
		if (procs[i] == p)
			return 1;
	return 0;
}

static void take(struct harness_proc *p, const char *msg)
{
	atomic_fetch_add(&p->messages, 1);
	if (strstr(msg, "READY=1"))
		atomic_fetch_add(&p->ready, 1);
	if (strstr(msg, "WATCHDOG=1"))
		atomic_fetch_add(&p->watchdog, 1);
	if (strstr(msg, "STOPPING=1"))
		atomic_store(&p->stopping, 1);
	if (p->on_notify)
		p->on_notify(p, msg, p->user);
}

static void *reader(void *arg)
{
	(void)arg;
	for (;;) {
		struct pollfd pfd[MAX_PROCS];
		struct harness_proc *who[MAX_PROCS];
		int i, n;

		pthread_mutex_lock(&procs_lock);
		n = n_procs;
		for (i = 0; i < n; i++) {
			who[i] = procs[i];
			pfd[i] = (struct pollfd){.fd = procs[i]->notify_fd, .events = POLLIN};
		}
		pthread_mutex_unlock(&procs_lock);
		if (poll(pfd, (nfds_t)n, 50) <= 0)
			continue;
		pthread_mutex_lock(&procs_lock);
		for (i = 0; i < n; i++) {
			char buf[1024];
			ssize_t r;

			if (!(pfd[i].revents & POLLIN) || !registered(who[i]))
				continue;
			r = recv(who[i]->notify_fd, buf, sizeof(buf) - 1, MSG_DONTWAIT);
			if (r <= 0)
				continue;
			buf[r] = '\0';
			take(who[i], buf);
		}
		pthread_mutex_unlock(&procs_lock);
	}
	return NULL;
}

void harness_open(struct harness_proc *p, const char *dir, const char *name, int notify)
{
	struct sockaddr_un sa = {.sun_family = AF_UNIX};
	int start;

	memset(p, 0, sizeof(*p));
	p->proc.ready_fd = -1;
	p->notify_fd = -1;
	snprintf(p->name, sizeof(p->name), "%s", name);
	snprintf(p->log, sizeof(p->log), "%s/%s.log", dir, name);
	if (!notify)
		return;
	snprintf(p->notify_path, sizeof(p->notify_path), "%s/%s.notify", dir, name);
	snprintf(sa.sun_path, sizeof(sa.sun_path), "%s", p->notify_path);
	p->notify_fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
	ck_assert_int_ge(p->notify_fd, 0);
	ck_assert_msg(bind(p->notify_fd, (struct sockaddr *)&sa, sizeof(sa)) == 0, "%s: %s",
		      p->notify_path, strerror(errno));
	pthread_mutex_lock(&procs_lock);
	ck_assert_int_lt(n_procs, MAX_PROCS);
	procs[n_procs++] = p;
	start = !reader_started;
	reader_started = 1;
	pthread_mutex_unlock(&procs_lock);
	if (start)
		ck_assert_int_eq(pthread_create(&reader_th, NULL, reader, NULL), 0);
}

void harness_close(struct harness_proc *p)
{
	int i;

	pthread_mutex_lock(&procs_lock);
	for (i = 0; i < n_procs; i++)
		if (procs[i] == p) {
			procs[i] = procs[--n_procs];
			break;
		}
	pthread_mutex_unlock(&procs_lock);
	if (p->notify_path[0] && p->notify_fd >= 0)
		close(p->notify_fd);
	p->notify_fd = -1;
	p->notify_path[0] = '\0';
}

/* ---- processes ---- */

static pid_t spawn(const char *log, const char *notify, char *const argv[], const char *const env[])
{
	pid_t pid = fork();

	ck_assert_int_ge(pid, 0);
	if (pid == 0) {
		int i, watchdog = 0;

		prctl(PR_SET_PDEATHSIG, SIGKILL); /* a failed test leaves nothing running */
		if (log && log[0]) {
			int fd = open(log, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
			if (fd >= 0) {
				dup2(fd, STDERR_FILENO);
				dup2(fd, STDOUT_FILENO);
			}
		}
		if (notify && notify[0])
			setenv("NOTIFY_SOCKET", notify, 1);
		else
			unsetenv("NOTIFY_SOCKET");
		for (i = 0; env && env[i]; i++) {
			const char *eq = strchr(env[i], '=');
			char name[64];

			if (!eq) {
				unsetenv(env[i]);
				continue;
			}
			snprintf(name, sizeof(name), "%.*s", (int)(eq - env[i]), env[i]);
			setenv(name, eq + 1, 1);
			watchdog |= !strcmp(name, "WATCHDOG_USEC");
		}
		if (watchdog) {
			char pid_s[24];

			snprintf(pid_s, sizeof(pid_s), "%ld", (long)getpid());
			setenv("WATCHDOG_PID", pid_s, 1);
		}
		execv(argv[0], argv);
		_exit(127);
	}
	return pid;
}

void harness_start(struct harness_proc *p, char *const argv[], const char *const env[])
{
	ck_assert_msg(p->proc.pid <= 0, "%s is running already", p->name);
	snprintf(p->proc.name, sizeof(p->proc.name), "%s", p->name);
	p->proc.ready_fd = -1;
	p->ready_at_start = atomic_load(&p->ready);
	atomic_store(&p->stopping, 0);
	p->proc.pid = spawn(p->log, p->notify_path, argv, env);
}

int harness_reap(struct harness_proc *p)
{
	return hc_proc_reap(&p->proc);
}

int harness_wait_ready(struct harness_proc *p, double timeout_s)
{
	double t0 = harness_now_s();

	while (harness_now_s() - t0 < timeout_s) {
		if (atomic_load(&p->ready) > p->ready_at_start)
			return 1;
		if (harness_reap(p))
			return 0;
		poll(NULL, 0, 20);
	}
	return 0;
}

int harness_wait_stopping(struct harness_proc *p, double timeout_s)
{
	double t0 = harness_now_s();

	while (harness_now_s() - t0 < timeout_s) {
		if (atomic_load(&p->stopping))
			return 1;
		if (harness_reap(p))
			return atomic_load(&p->stopping) != 0;
		poll(NULL, 0, 20);
	}
	return 0;
}

int harness_wait_exit(struct harness_proc *p, double timeout_s)
{
	double t0 = harness_now_s();

	while (harness_now_s() - t0 < timeout_s) {
		if (harness_reap(p))
			return 1;
		poll(NULL, 0, 20);
	}
	return harness_reap(p);
}

int harness_stop(struct harness_proc *p, double timeout_s)
{
	p->proc.ready_fd = -1; /* the harness reads the notify socket itself */
	return hc_proc_stop(&p->proc, (int)(timeout_s * 1000));
}

int harness_run(char *const argv[], const char *log, double timeout_s)
{
	struct hc_proc p = {.ready_fd = -1, .name = "run"};
	double t0 = harness_now_s();

	p.pid = spawn(log, NULL, argv, NULL);
	while (harness_now_s() - t0 < timeout_s) {
		if (hc_proc_reap(&p))
			return WIFEXITED(p.status) ? WEXITSTATUS(p.status) : -1;
		poll(NULL, 0, 20);
	}
	kill(p.pid, SIGKILL);
	waitpid(p.pid, NULL, 0);
	return -1;
}

/* ---- sessions ---- */

struct hc_session *harness_session(const char *name, const struct hc_cfg_override *a, int na,
				   const struct hc_cfg_override *b, int nb, int ready_timeout_ms,
				   char *work, size_t len)
{
	return harness_session_of("cell.conf", name, a, na, b, nb, ready_timeout_ms, work, len);
}

struct hc_session *harness_session_of(const char *example, const char *name,
				      const struct hc_cfg_override *a, int na,
				      const struct hc_cfg_override *b, int nb, int ready_timeout_ms,
				      char *work, size_t len)
{
	struct hc_cfg_override ov[64];
	struct hc_session_opts o = {0};
	struct hc_error err = {0};
	struct hc_session *s;
	char path[512], dir[256];
	const char *src = getenv("HEADCAL_SOURCE_DIR");
	int i, k = 0;

	ck_assert(na >= 0 && nb >= 0 && na + nb <= (int)(sizeof(ov) / sizeof(ov[0])));
	snprintf(dir, sizeof(dir), "/tmp/%s-XXXXXX", name);
	ck_assert_ptr_nonnull(mkdtemp(dir));
	if (work)
		snprintf(work, len, "%s", dir);
	snprintf(path, sizeof(path), "%s/examples/%s", src ? src : HEADCAL_SOURCE_DIR, example);
	for (i = 0; i < na; i++)
		ov[k++] = a[i];
	for (i = 0; i < nb; i++)
		ov[k++] = b[i];
	o.config = path;
	o.workdir = dir;
	o.overrides = ov;
	o.n_overrides = k;
	o.headcal = getenv("HEADCAL_BIN");
	o.headcald = getenv("HEADCALD_BIN");
	o.ready_timeout_ms = ready_timeout_ms;
	o.stop_fd = -1;
	s = hc_session_start(&o, &err);
	ck_assert_msg(s != NULL, "%s", err.msg);
	return s;
}

/* ---- the daemon's trusted control ---- */

void harness_trust(const char *conf, const char *dir, char *control, size_t len)
{
	char key[300], sock[300], group[24];
	struct hc_error err = {0};
	const struct hc_cfg_override ov[] = {
	    {"motion", "key_file", key},
	    {"daemon", "control_socket", sock},
	    {"daemon", "operator_group", group},
	};

	snprintf(key, sizeof(key), "%s/link.key", dir);
	snprintf(sock, sizeof(sock), "%s/control", dir);
	snprintf(group, sizeof(group), "%u", (unsigned)getgid());
	ck_assert_msg(hc_link_key_create(key, &err) == 0, "%s", err.msg);
	ck_assert_msg(hc_cfg_rewrite(conf, conf, ov, 3, &err) == 0, "%s", err.msg);
	if (control)
		snprintf(control, len, "%s", sock);
}

int harness_control_line(const char *path, const char *line, char *msg, size_t len, int64_t *id)
{
	char buf[HC_CONTROL_LINE_MAX];
	json_object *o;
	int fd = hc_control_connect(path), n, ok;

	ck_assert_msg(fd >= 0, "cannot connect to the control socket %s: %s", path, strerror(-fd));
	snprintf(buf, sizeof(buf), "%s\n", line);
	ck_assert_int_eq(write(fd, buf, strlen(buf)), (ssize_t)strlen(buf));
	n = hc_control_read_line(fd, buf, sizeof(buf), 10000);
	close(fd);
	ck_assert_msg(n > 0, "no answer on %s to %s: %s", path, line,
		      n ? strerror(-n) : "connection closed");
	o = json_tokener_parse(buf);
	ck_assert_msg(o != NULL, "the answer is not JSON: %s", buf);
	ok = !strcmp(harness_json_str(o, "answer"), "accepted");
	ck_assert_msg(ok || !strcmp(harness_json_str(o, "answer"), "rejected"), "answer: %s", buf);
	if (msg)
		snprintf(msg, len, "%s", harness_json_str(o, "message"));
	if (id) {
		json_object *v;
		*id = json_object_object_get_ex(o, "request_id", &v) ? json_object_get_int64(v) : 0;
	}
	json_object_put(o);
	return ok;
}

int harness_control(const char *path, const struct hc_control_request *q, char *msg, size_t len,
		    int64_t *id)
{
	char line[HC_CONTROL_LINE_MAX];
	int n = hc_control_format_request(q, line, sizeof(line));

	ck_assert_int_gt(n, 0);
	line[n - 1] = '\0'; /* the newline: harness_control_line sends its own */
	return harness_control_line(path, line, msg, len, id);
}

void harness_link_open(struct harness_link *l, const char *key_file, const char *robot)
{
	struct hc_error err = {0};

	memset(l, 0, sizeof(*l));
	ck_assert_msg(hc_link_key_load(key_file, &l->key, &err) == 0, "%s", err.msg);
	ck_assert_int_eq(hc_link_daemon_init(&l->d, robot), 0);
}

enum hc_link_verdict harness_link_heard(struct harness_link *l, const headcal_move_status_t *m,
					int64_t outstanding)
{
	return hc_link_daemon_check(&l->d, &l->key, m, outstanding);
}

int64_t harness_link_sign(struct harness_link *l, headcal_move_request_t *m)
{
	if (!l->d.peer_nonce)
		return 0;
	m->seq = l->seq + 1;
	hc_link_daemon_stamp(&l->d, m);
	ck_assert_int_eq(hc_link_sign_request(&l->key, m, l->tag), 0);
	return l->seq = m->seq;
}

double harness_json_num(json_object *o, const char *a, const char *b)
{
	json_object *v;

	if (!json_object_object_get_ex(o, a, &v))
		return NAN;
	if (b && !json_object_object_get_ex(v, b, &v))
		return NAN;
	return json_object_get_double(v);
}

const char *harness_json_str(json_object *o, const char *key)
{
	json_object *v;

	return json_object_object_get_ex(o, key, &v) ? json_object_get_string(v) : "";
}
