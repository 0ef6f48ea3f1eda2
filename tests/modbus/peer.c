/* The Modbus tests' harness (peer.h): peers (pymodbus, socat) on a pipe, awaited by their ready
 * line and stopped by PID; mbpoll runs to completion; one hc_modbus request and its answer. */
#define _GNU_SOURCE /* pipe2 */
#include "peer.h"
#include "hc_clock.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

int peer_start(struct peer *p, char *const argv[])
{
	int fds[2];

	memset(p, 0, sizeof(*p));
	p->fd = -1;
	if (pipe2(fds, O_CLOEXEC) < 0)
		return -errno;
	p->pid = fork();
	if (p->pid < 0) {
		close(fds[0]);
		close(fds[1]);
		return -errno;
	}
	if (p->pid == 0) {
		/* a test that fails (Check ends its process) must not leave peers behind */
		prctl(PR_SET_PDEATHSIG, SIGKILL);
		dup2(fds[1], 1);
		dup2(fds[1], 2);
		execvp(argv[0], argv);
		fprintf(stderr, "cannot run %s: %s (is its Debian package installed?)\n", argv[0],
			strerror(errno));
		_exit(127);
	}
	close(fds[1]);
	p->fd = fds[0];
	return 0;
}

int peer_wait_line(struct peer *p, const char *needle, char *line, size_t n, int timeout_ms)
{
	long end = (long)(hc_clock_mono_ns() / 1000000) + timeout_ms;
	size_t scanned = 0;

	for (;;) {
		char *nl;
		struct pollfd pf = {.fd = p->fd, .events = POLLIN};
		long left;
		ssize_t r;

		while ((nl = memchr(p->buf + scanned, '\n', p->len - scanned))) {
			*nl = '\0';
			if (strstr(p->buf + scanned, needle)) {
				if (line)
					snprintf(line, n, "%s", p->buf + scanned);
				*nl = '\n';
				/* drop what was consumed */
				p->len -= (size_t)(nl + 1 - p->buf);
				memmove(p->buf, nl + 1, p->len);
				return 0;
			}
			*nl = '\n';
			scanned = (size_t)(nl + 1 - p->buf);
		}
		left = end - (long)(hc_clock_mono_ns() / 1000000);
		if (left <= 0)
			return -ETIMEDOUT;
		if (poll(&pf, 1, (int)left) <= 0)
			continue;
		if (p->len == sizeof(p->buf) - 1) {
			/* keep the tail only */
			memmove(p->buf, p->buf + scanned, p->len - scanned);
			p->len -= scanned;
			scanned = 0;
		}
		r = read(p->fd, p->buf + p->len, sizeof(p->buf) - 1 - p->len);
		if (r <= 0)
			return -EPIPE;
		p->len += (size_t)r;
		p->buf[p->len] = '\0';
	}
}

void peer_stop(struct peer *p, int hard)
{
	if (p->pid > 0) {
		kill(p->pid, hard ? SIGKILL : SIGTERM);
		waitpid(p->pid, NULL, 0);
		p->pid = 0;
	}
	if (p->fd >= 0) {
		close(p->fd);
		p->fd = -1;
	}
}

int run_capture(char *const argv[], char *out, size_t n, int timeout_ms)
{
	struct peer p;
	long end = (long)(hc_clock_mono_ns() / 1000000) + timeout_ms;
	size_t len = 0;
	int st, rc = peer_start(&p, argv);

	if (rc < 0)
		return rc;
	for (;;) {
		struct pollfd pf = {.fd = p.fd, .events = POLLIN};
		long left = end - (long)(hc_clock_mono_ns() / 1000000);
		ssize_t r;

		if (left <= 0 || poll(&pf, 1, (int)left) <= 0) {
			peer_stop(&p, 1);
			return -ETIMEDOUT;
		}
		r = read(p.fd, out + len, n - 1 - len);
		if (r <= 0)
			break;
		len += (size_t)r;
		if (len == n - 1)
			break;
	}
	out[len] = '\0';
	close(p.fd);
	if (waitpid(p.pid, &st, 0) < 0)
		return -errno;
	return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

int ptypair_start(struct ptypair *pp)
{
	char *argv[] = {"socat", "-d", "-d", "pty,raw,echo=0", "pty,raw,echo=0", NULL};
	char line[256];
	char *names[2] = {pp->a, pp->b};
	int i, rc;

	memset(pp, 0, sizeof(*pp));
	rc = peer_start(&pp->socat, argv);
	if (rc < 0)
		return rc;
	for (i = 0; i < 2; i++) {
		char *at;
		rc = peer_wait_line(&pp->socat, "PTY is ", line, sizeof(line), 10000);
		if (rc < 0)
			goto fail;
		at = strstr(line, "PTY is ") + 7;
		snprintf(names[i], sizeof(pp->a), "%s", at);
	}
	rc = peer_wait_line(&pp->socat, "starting data transfer loop", NULL, 0, 10000);
	if (rc == 0)
		return 0;
fail:
	ptypair_stop(pp);
	return rc;
}

void ptypair_stop(struct ptypair *pp)
{
	peer_stop(&pp->socat, 0);
}

const char *peer_script_dir(void)
{
	static char dir[4096];
	const char *top = getenv("HEADCAL_SOURCE_DIR");

	snprintf(dir, sizeof(dir), "%s/tests/modbus", top ? top : HEADCAL_SOURCE_DIR);
	return dir;
}

int cfg_from_text(const char *text, struct hc_sensors_cfg *cfg, struct hc_error *err)
{
	struct hc_ini *ini;
	int rc;

	hc_error_clear(err);
	ini = hc_ini_parse("test.conf", text, strlen(text), err);
	if (!ini)
		return err->code ? err->code : -EINVAL;
	rc = hc_sensor_cfg_parse(ini, cfg, err);
	if (rc == 0)
		rc = hc_ini_check_all_used(ini, err);
	hc_ini_destroy(ini);
	return rc;
}

int mb_run(struct hc_modbus *m, int sensor, enum hc_modbus_op op, int samples,
	   struct hc_modbus_result *res)
{
	struct hc_modbus_request req = {.sensor = sensor, .op = op, .samples = samples};
	int rc = hc_modbus_submit(m, &req);

	if (rc < 0)
		return rc;
	rc = hc_modbus_wait(m, res, 10000);
	return rc == 1 ? 0 : rc == 0 ? -ETIMEDOUT : rc;
}

int mbpoll_value(const char *const args[], int ref, double *value, char *out, size_t n)
{
	char *argv[32];
	char tag[32], *at, *end;
	int i, rc;

	argv[0] = "mbpoll";
	for (i = 0; args[i] && i < 30; i++)
		argv[i + 1] = (char *)args[i];
	argv[i + 1] = NULL;
	rc = run_capture(argv, out, n, 10000);
	if (rc != 0)
		return -1;
	snprintf(tag, sizeof(tag), "[%d]:", ref);
	at = strstr(out, tag);
	if (!at)
		return -1;
	*value = strtod(at + strlen(tag), &end);
	return end == at + strlen(tag) ? -1 : 0;
}
