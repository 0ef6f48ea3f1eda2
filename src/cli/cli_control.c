/* The commands that move the robot, sent to headcald over its control socket (hc_control.h):
 * the client that start, abort and confirm share (the answer, and a followed start's progress
 * on the same connection), and headcal abort and headcal confirm themselves. */
#include "hc_cli.h"
#include <headcal/hc_config.h>

#include "hc_control.h"

#include <lcmtypes/headcal_command_t.h>

#include <errno.h>
#include <getopt.h>
#include <json-c/json.h>
#include <math.h>
#include <pwd.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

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

/* Follow a started calibration on its connection to the end: 0 stored, 1 otherwise (a check:
 * 0 within tolerance, 4 out of it). */
static int follow(int fd, int quiet)
{
	char line[HC_CONTROL_LINE_MAX], last[256] = "";
	int tty = isatty(STDOUT_FILENO);

	for (;;) {
		struct json_object *o, *v, *x;
		int n = hc_control_read_line(fd, line, sizeof(line), 30000);

		if (n == -ETIMEDOUT) {
			fprintf(stderr, "headcal: headcald said nothing for 30 s\n");
			return HC_EXIT_FAIL;
		}
		if (n <= 0) {
			fprintf(stderr, "headcal: headcald closed the connection before the end "
					"(see journalctl -u headcald)\n");
			return HC_EXIT_FAIL;
		}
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
	char msg[512];
	int64_t id = 0;
	int fd, rc;

	fd = hc_control_connect(path);
	if (fd < 0)
		return connect_failed(cfg, path, fd);
	rc = hc_control_ask(fd, r, 10000, msg, sizeof(msg), &id);
	if (rc < 0) {
		fprintf(stderr, "headcal: no answer from headcald on %s: %s\n", path,
			rc == -ETIMEDOUT ? "timed out after 10 s" : strerror(-rc));
		close(fd);
		return HC_EXIT_FAIL;
	}
	printf("%s\n", msg);
	fflush(stdout);
	if (rc == 0) {
		close(fd);
		return HC_EXIT_FAIL;
	}
	rc = r->follow ? follow(fd, quiet) : HC_EXIT_OK;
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
