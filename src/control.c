/* The operator's control socket: the request codec, the listening socket with its mode and
 * group, the peer's credentials, and the client side the CLI and the harnesses use. */
#define _GNU_SOURCE /* struct ucred */
#include "hc_control.h"

#include <errno.h>
#include <fcntl.h>
#include <grp.h>
#include <json-c/json.h>
#include <limits.h>
#include <poll.h>
#include <pwd.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

static int bad(char *why, size_t len, const char *fmt, const char *what)
{
	snprintf(why, len, fmt, what);
	return -EINVAL;
}

int hc_control_parse_request(const char *line, size_t len, struct hc_control_request *out,
			     char *why, size_t whylen)
{
	struct json_tokener *tok;
	struct json_object *o;
	int rc = 0;

	memset(out, 0, sizeof(*out));
	if (len > HC_CONTROL_LINE_MAX)
		return bad(why, whylen, "%s", "the request is longer than 4096 bytes");
	if (memchr(line, '\0', len))
		return bad(why, whylen, "%s", "the request holds a NUL byte");
	tok = json_tokener_new_ex(8);
	if (!tok)
		return -ENOMEM;
	o = json_tokener_parse_ex(tok, line, (int)len);
	if (!o || json_tokener_get_error(tok) != json_tokener_success ||
	    tok->char_offset != (int)len) {
		json_tokener_free(tok);
		json_object_put(o);
		return bad(why, whylen, "%s", "the request is not one JSON object");
	}
	json_tokener_free(tok);
	if (!json_object_is_type(o, json_type_object)) {
		json_object_put(o);
		return bad(why, whylen, "%s", "the request is not one JSON object");
	}
	json_object_object_foreach(o, key, val)
	{
		if (!strcmp(key, "command")) {
			const char *c = json_object_is_type(val, json_type_string)
					    ? json_object_get_string(val)
					    : "";
			out->command = !strcmp(c, "start")     ? HC_CONTROL_START
				       : !strcmp(c, "abort")   ? HC_CONTROL_ABORT
				       : !strcmp(c, "confirm") ? HC_CONTROL_CONFIRM
				       : !strcmp(c, "verify")  ? HC_CONTROL_VERIFY
							       : 0;
			if (!out->command)
				rc = bad(why, whylen, "%s",
					 "command must be \"start\", \"abort\", \"confirm\" or "
					 "\"verify\"");
		} else if (!strcmp(key, "repeats")) {
			int64_t v = json_object_get_int64(val);
			if (!json_object_is_type(val, json_type_int) || v < 0 || v > 100)
				rc = bad(why, whylen, "%s",
					 "repeats must be a whole number, 0 (the default) to 100");
			else
				out->repeats = (int)v;
		} else if (!strcmp(key, "mode")) {
			const char *m = json_object_is_type(val, json_type_string)
					    ? json_object_get_string(val)
					    : "?";
			out->mode = !strcmp(m, "default")      ? 0
				    : !strcmp(m, "hold")       ? 1
				    : !strcmp(m, "reapproach") ? 2
							       : -1;
			if (out->mode < 0)
				rc = bad(why, whylen, "%s",
					 "mode must be \"default\", \"hold\" or \"reapproach\"");
		} else if (!strcmp(key, "axes")) {
			size_t n, i;
			if (!json_object_is_type(val, json_type_array) ||
			    (n = json_object_array_length(val)) > 2) {
				rc =
				    bad(why, whylen, "%s", "axes must be a list of at most 2 axes");
				break;
			}
			for (i = 0; i < n; i++) {
				struct json_object *a = json_object_array_get_idx(val, i);
				const char *s = json_object_is_type(a, json_type_string)
						    ? json_object_get_string(a)
						    : "";
				int ax = !strcmp(s, "x") ? 0 : !strcmp(s, "y") ? 1 : -1;
				if (ax < 0) {
					rc = bad(why, whylen, "%s", "an axis is \"x\" or \"y\"");
					break;
				}
				out->axes[out->n_axes++] = ax;
			}
		} else if (!strcmp(key, "tolerance_um")) {
			double v = json_object_get_double(val);
			if (!(json_object_is_type(val, json_type_int) ||
			      json_object_is_type(val, json_type_double)) ||
			    !(v >= 0 && v <= 100000))
				rc =
				    bad(why, whylen, "%s",
					"tolerance_um must be a number, 0 (the default) to 100000");
			else
				out->tolerance_um = v;
		} else if (!strcmp(key, "follow")) {
			if (!json_object_is_type(val, json_type_boolean))
				rc = bad(why, whylen, "%s", "follow must be true or false");
			else
				out->follow = json_object_get_boolean(val);
		} else {
			char k[48];
			snprintf(k, sizeof(k), "%.40s", key);
			rc = bad(why, whylen, "unknown key \"%s\"", k);
		}
		if (rc)
			break;
	}
	json_object_put(o);
	if (rc == 0 && !out->command)
		rc = bad(why, whylen, "%s", "the request has no command");
	if (rc == 0 && out->command != HC_CONTROL_START && out->command != HC_CONTROL_VERIFY &&
	    (out->repeats || out->mode || out->n_axes || out->follow))
		rc = bad(why, whylen, "%s", "only start takes axes, repeats, mode and follow");
	if (rc == 0 && out->command == HC_CONTROL_VERIFY && out->mode)
		rc = bad(why, whylen, "%s",
			 "verify takes no mode: a check measures as the calibration did");
	if (rc == 0 && out->command != HC_CONTROL_VERIFY && out->tolerance_um)
		rc = bad(why, whylen, "%s", "only verify takes tolerance_um");
	if (rc)
		memset(out, 0, sizeof(*out));
	return rc;
}

/* r's axes as the JSON array's inside: "x", "y" or "x","y". */
static void axes_text(const struct hc_control_request *r, char *axes, size_t len)
{
	int i;

	axes[0] = '\0';
	for (i = 0; i < r->n_axes && i < 2; i++)
		snprintf(axes + strlen(axes), len - strlen(axes), "%s\"%c\"", i ? "," : "",
			 r->axes[i] ? 'y' : 'x');
}

int hc_control_format_request(const struct hc_control_request *r, char *buf, size_t len)
{
	static const char *const commands[] = {"", "start", "abort", "confirm", "verify"};
	static const char *const modes[] = {"default", "hold", "reapproach"};
	int n;

	if (r->command < HC_CONTROL_START || r->command > HC_CONTROL_VERIFY)
		return -EINVAL;
	if (r->command == HC_CONTROL_VERIFY) {
		char axes[32];
		axes_text(r, axes, sizeof(axes));
		n = snprintf(buf, len,
			     "{\"command\":\"verify\",\"axes\":[%s],\"repeats\":%d,"
			     "\"tolerance_um\":%.17g,\"follow\":%s}\n",
			     axes, r->repeats, r->tolerance_um, r->follow ? "true" : "false");
	} else if (r->command != HC_CONTROL_START) {
		n = snprintf(buf, len, "{\"command\":\"%s\"}\n", commands[r->command]);
	} else {
		char axes[32];
		axes_text(r, axes, sizeof(axes));
		n = snprintf(buf, len,
			     "{\"command\":\"start\",\"axes\":[%s],\"repeats\":%d,\"mode\":\"%s\","
			     "\"follow\":%s}\n",
			     axes, r->repeats, modes[r->mode >= 0 && r->mode <= 2 ? r->mode : 0],
			     r->follow ? "true" : "false");
	}
	return n < 0 || (size_t)n >= len ? -ENOSPC : n;
}

int hc_control_group(const char *name, gid_t *gid, struct hc_error *err)
{
	struct group gr, *res = NULL;
	char buf[4096], *end;
	long v;

	v = strtol(name, &end, 10);
	if (*name && !*end && v >= 0 && v < INT_MAX) {
		*gid = (gid_t)v;
		return 0;
	}
	if (getgrnam_r(name, &gr, buf, sizeof(buf), &res) != 0 || !res)
		return hc_error_set(err, -ENOENT,
				    "operator group '%s' does not exist (addgroup --system %s, or "
				    "set [daemon] operator_group)",
				    name, name);
	*gid = res->gr_gid;
	return 0;
}

void hc_control_user_name(uid_t uid, char *name, size_t len)
{
	struct passwd pw, *res = NULL;
	char buf[4096];

	if (getpwuid_r(uid, &pw, buf, sizeof(buf), &res) == 0 && res)
		snprintf(name, len, "%s", res->pw_name);
	else
		snprintf(name, len, "%u", (unsigned)uid);
}

int hc_control_peer(int fd, gid_t gid, struct hc_control_peer *out)
{
	struct ucred cr;
	socklen_t len = sizeof(cr);
	gid_t groups[256];
	socklen_t glen = sizeof(groups);

	memset(out, 0, sizeof(*out));
	if (getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cr, &len) < 0)
		return -errno;
	out->pid = cr.pid;
	out->uid = cr.uid;
	out->gid = cr.gid;
	/* the number: a name may need NSS (LDAP), which the caller looks up where it may block */
	snprintf(out->user, sizeof(out->user), "%u", (unsigned)cr.uid);
	out->in_group = cr.uid == 0 || cr.gid == gid;
	/* the groups the peer held when it connected, from the kernel (Linux 4.13) */
	if (!out->in_group && getsockopt(fd, SOL_SOCKET, SO_PEERGROUPS, groups, &glen) == 0) {
		size_t i;
		for (i = 0; i < glen / sizeof(gid_t); i++)
			if (groups[i] == gid)
				out->in_group = 1;
	}
	return 0;
}

int hc_control_admit(int rc, const struct hc_control_peer *peer, const char *group, char *why,
		     size_t len)
{
	if (rc < 0) { /* peer is zeroed: uid 0 here is nobody, least of all root */
		snprintf(why, len,
			 "rejected: the daemon cannot tell who connected (SO_PEERCRED: %s)",
			 strerror(-rc));
		return 0;
	}
	if (peer->in_group)
		return 1;
	snprintf(why, len, "rejected: user %s (uid %u) is not in the operator group %s", peer->user,
		 (unsigned)peer->uid, group);
	return 0;
}

int hc_control_listen(const char *path, gid_t gid, struct hc_error *err)
{
	struct sockaddr_un sa = {.sun_family = AF_UNIX};
	struct stat st;
	int fd, rc;

	if (strlen(path) >= sizeof(sa.sun_path))
		return hc_error_set(err, -ENAMETOOLONG,
				    "control socket %s: the path is longer than %zu bytes", path,
				    sizeof(sa.sun_path) - 1);
	memcpy(sa.sun_path, path, strlen(path) + 1);
	if (lstat(path, &st) == 0) {
		if (!S_ISSOCK(st.st_mode))
			return hc_error_set(err, -EEXIST,
					    "control socket %s: something else is there (not "
					    "replaced)",
					    path);
		unlink(path); /* a previous run's */
	}
	fd = socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
	if (fd < 0)
		return hc_error_set(err, -errno, "control socket %s: socket: %s", path,
				    strerror(errno));
	/* bind under a umask that leaves nobody a moment of access, then open it to the group */
	{
		mode_t old = umask(0177);
		rc = bind(fd, (struct sockaddr *)&sa, sizeof(sa));
		umask(old);
	}
	if (rc < 0) {
		rc = -errno;
		close(fd);
		return hc_error_set(err, rc, "control socket %s: bind: %s", path, strerror(-rc));
	}
	/* the socket has the daemon's group already when that is the operator group (the unit's
	 * Group=headcal): no chown then, which its SystemCallFilter=~@privileged forbids */
	if ((stat(path, &st) < 0 || (st.st_gid != gid && chown(path, (uid_t)-1, gid) < 0)) ||
	    chmod(path, 0660) < 0) {
		rc = -errno;
		close(fd);
		unlink(path);
		return hc_error_set(err, rc,
				    "control socket %s: cannot give it to group %u: %s (the daemon "
				    "must run as a member of the operator group)",
				    path, (unsigned)gid, strerror(-rc));
	}
	if (listen(fd, 8) < 0) {
		rc = -errno;
		close(fd);
		unlink(path);
		return hc_error_set(err, rc, "control socket %s: listen: %s", path, strerror(-rc));
	}
	return fd;
}

int hc_control_connect(const char *path)
{
	struct sockaddr_un sa = {.sun_family = AF_UNIX};
	int fd;

	if (strlen(path) >= sizeof(sa.sun_path))
		return -ENAMETOOLONG;
	memcpy(sa.sun_path, path, strlen(path) + 1);
	fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
	if (fd < 0)
		return -errno;
	if (connect(fd, (struct sockaddr *)&sa, sizeof(sa)) < 0) {
		int rc = -errno;
		close(fd);
		return rc;
	}
	return fd;
}

static int64_t mono_ms(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

int hc_control_read_line(int fd, char *line, size_t len, int timeout_ms)
{
	int64_t deadline = mono_ms() + timeout_ms;
	size_t n = 0;

	if (len == 0)
		return -EMSGSIZE;
	for (;;) {
		struct pollfd p = {.fd = fd, .events = POLLIN};
		int64_t left = deadline - mono_ms();
		ssize_t r;
		char *nl;

		if (timeout_ms >= 0 && left <= 0)
			return -ETIMEDOUT;
		r = poll(&p, 1, timeout_ms < 0 ? -1 : (int)left);
		if (r < 0 && errno == EINTR)
			continue;
		if (r < 0)
			return -errno;
		if (r == 0)
			continue;
		/* look at what is there, then take up to the end of the line only: what follows
		 * (the next line of a followed start) stays in the socket for the next call */
		r = recv(fd, line + n, len - 1 - n, MSG_PEEK);
		if (r < 0 && (errno == EINTR || errno == EAGAIN))
			continue;
		if (r < 0)
			return -errno;
		if (r == 0) {
			line[n] = '\0';
			return n ? -EPROTO : 0; /* a line cut off by the end */
		}
		nl = memchr(line + n, '\n', (size_t)r);
		if (nl)
			r = nl - (line + n) + 1;
		r = recv(fd, line + n, (size_t)r, 0);
		if (r <= 0)
			return r < 0 ? -errno : -EPROTO;
		n += (size_t)r;
		if (nl) {
			line[--n] = '\0';
			if (n == 0)
				continue; /* an empty line: wait for the next */
			return (int)n;
		}
		if (n + 1 >= len)
			return -EMSGSIZE;
	}
}

int hc_control_ask(int fd, const struct hc_control_request *r, int timeout_ms, char *message,
		   size_t mlen, int64_t *request_id)
{
	char buf[HC_CONTROL_LINE_MAX];
	struct json_object *o, *v;
	const char *answer;
	int n, rc;

	n = hc_control_format_request(r, buf, sizeof(buf));
	if (n < 0)
		return n;
	/* a daemon that refuses the peer answers and closes before reading: the answer is
	 * there to read even when the request could not be written whole */
	if (send(fd, buf, (size_t)n, MSG_NOSIGNAL) != n && errno != EPIPE && errno != ECONNRESET)
		return -errno;
	n = hc_control_read_line(fd, buf, sizeof(buf), timeout_ms);
	if (n <= 0)
		return n == 0 ? -EPROTO : n;
	o = json_tokener_parse(buf);
	if (!o || !json_object_object_get_ex(o, "answer", &v) ||
	    !json_object_is_type(v, json_type_string)) {
		json_object_put(o);
		return -EPROTO;
	}
	answer = json_object_get_string(v);
	rc = !strcmp(answer, "accepted") ? 1 : !strcmp(answer, "rejected") ? 0 : -EPROTO;
	if (message && mlen)
		snprintf(message, mlen, "%s",
			 json_object_object_get_ex(o, "message", &v) ? json_object_get_string(v)
								     : answer);
	if (request_id)
		*request_id =
		    json_object_object_get_ex(o, "request_id", &v) ? json_object_get_int64(v) : 0;
	json_object_put(o);
	return rc;
}
