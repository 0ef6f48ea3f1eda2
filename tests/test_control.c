/* The operator's control socket (hc_control.h): the request codec refuses every malformed
 * request with its reason, the socket gets its mode and group, the peer is named by the
 * kernel, and a user outside the group cannot connect. */
#define _GNU_SOURCE /* accept4 */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <pwd.h>
#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <json-c/json.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <headcal/hc_config.h>

#include "hc_cli.h"
#include "hc_control.h"
#include "hc_cycle.h"

static int parse(const char *line, struct hc_control_request *r, char *why)
{
	return hc_control_parse_request(line, strlen(line), r, why, 128);
}

START_TEST(requests_parse)
{
	struct hc_control_request r;
	char why[128], buf[256];

	ck_assert_int_eq(parse("{\"command\":\"start\",\"axes\":[\"y\",\"x\"],\"repeats\":3,"
			       "\"mode\":\"reapproach\",\"follow\":true}",
			       &r, why),
			 0);
	ck_assert_int_eq(r.command, HC_CONTROL_START);
	ck_assert_int_eq(r.n_axes, 2);
	ck_assert_int_eq(r.axes[0], 1);
	ck_assert_int_eq(r.axes[1], 0);
	ck_assert_int_eq(r.repeats, 3);
	ck_assert_int_eq(r.mode, 2);
	ck_assert_int_eq(r.follow, 1);
	/* and back: format, then parse again */
	ck_assert_int_gt(hc_control_format_request(&r, buf, sizeof(buf)), 0);
	ck_assert_ptr_nonnull(strchr(buf, '\n'));
	*strchr(buf, '\n') = '\0';
	{
		struct hc_control_request r2;
		ck_assert_int_eq(parse(buf, &r2, why), 0);
		ck_assert_mem_eq(&r, &r2, sizeof(r));
	}
	ck_assert_int_eq(parse("{\"command\":\"abort\"}", &r, why), 0);
	ck_assert_int_eq(r.command, HC_CONTROL_ABORT);
	ck_assert_int_eq(parse(" {\"command\" : \"confirm\"} ", &r, why), 0);
	ck_assert_int_eq(r.command, HC_CONTROL_CONFIRM);
	ck_assert_int_eq(parse("{\"command\":\"start\"}", &r, why), 0);
	ck_assert(r.n_axes == 0 && r.repeats == 0 && r.mode == 0 && !r.follow);
	ck_assert_int_eq(hc_control_format_request(&r, buf, 8), -ENOSPC);
	/* a check: a start's axes, pairs and follow, and its own tolerance */
	ck_assert_int_eq(parse("{\"command\":\"verify\",\"axes\":[\"x\"],\"repeats\":2,"
			       "\"tolerance_um\":7.5,\"follow\":true}",
			       &r, why),
			 0);
	ck_assert_int_eq(r.command, HC_CONTROL_VERIFY);
	ck_assert(r.n_axes == 1 && r.axes[0] == 0 && r.repeats == 2 && r.follow);
	ck_assert_double_eq(r.tolerance_um, 7.5);
	ck_assert_int_gt(hc_control_format_request(&r, buf, sizeof(buf)), 0);
	*strchr(buf, '\n') = '\0';
	{
		struct hc_control_request r2;
		ck_assert_int_eq(parse(buf, &r2, why), 0);
		ck_assert_mem_eq(&r, &r2, sizeof(r));
	}
}
END_TEST

START_TEST(bad_requests_refused_with_reason)
{
	static const struct {
		const char *line, *why;
	} cases[] = {
	    {"", "not one JSON object"},
	    {"start", "not one JSON object"},
	    {"[1,2]", "not one JSON object"},
	    {"{\"command\":\"start\"} {}", "not one JSON object"},
	    {"{\"command\":\"start\"", "not one JSON object"},
	    {"{}", "has no command"},
	    {"{\"command\":\"jump\"}", "command must be"},
	    {"{\"command\":7}", "command must be"},
	    {"{\"command\":\"start\",\"repeats\":101}", "repeats must be"},
	    {"{\"command\":\"start\",\"repeats\":-1}", "repeats must be"},
	    {"{\"command\":\"start\",\"repeats\":2.5}", "repeats must be"},
	    {"{\"command\":\"start\",\"repeats\":\"2\"}", "repeats must be"},
	    {"{\"command\":\"start\",\"mode\":\"fast\"}", "mode must be"},
	    {"{\"command\":\"start\",\"axes\":[\"z\"]}", "an axis is"},
	    {"{\"command\":\"start\",\"axes\":[\"x\",\"y\",\"x\"]}", "at most 2 axes"},
	    {"{\"command\":\"start\",\"axes\":\"x\"}", "at most 2 axes"},
	    {"{\"command\":\"start\",\"follow\":1}", "follow must be"},
	    {"{\"command\":\"start\",\"user\":\"root\"}", "unknown key \"user\""},
	    {"{\"command\":\"abort\",\"repeats\":2}", "only start takes"},
	    {"{\"command\":\"confirm\",\"follow\":true}", "only start takes"},
	    {"{\"command\":\"verify\",\"mode\":\"hold\"}", "verify takes no mode"},
	    {"{\"command\":\"verify\",\"tolerance_um\":-1}", "tolerance_um must be"},
	    {"{\"command\":\"verify\",\"tolerance_um\":\"5\"}", "tolerance_um must be"},
	    {"{\"command\":\"start\",\"tolerance_um\":5}", "only verify takes"},
	};
	struct hc_control_request r;
	char why[128], big[HC_CONTROL_LINE_MAX + 16];
	size_t i;

	for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		why[0] = '\0';
		ck_assert_msg(parse(cases[i].line, &r, why) == -EINVAL, "accepted: %s",
			      cases[i].line);
		ck_assert_msg(strstr(why, cases[i].why), "'%s': why '%s', want '%s'", cases[i].line,
			      why, cases[i].why);
		ck_assert_int_eq(r.command, 0);
	}
	memset(big, ' ', sizeof(big));
	ck_assert_int_eq(hc_control_parse_request(big, sizeof(big), &r, why, sizeof(why)), -EINVAL);
	ck_assert_ptr_nonnull(strstr(why, "longer than"));
	ck_assert_int_eq(
	    hc_control_parse_request("{\"command\":\"abort\"}\0", 20, &r, why, sizeof(why)),
	    -EINVAL);
}
END_TEST

struct server {
	int lfd;
	char reply[HC_CONTROL_LINE_MAX];
	char got[256];
};

/* Accept one connection, read its request line, answer with reply. */
static void *serve_one(void *arg)
{
	struct server *s = arg;
	int fd;

	for (;;) {
		fd = accept4(s->lfd, NULL, NULL, SOCK_CLOEXEC);
		if (fd >= 0 || (errno != EAGAIN && errno != EINTR))
			break;
		usleep(1000);
	}
	if (fd < 0)
		return NULL;
	if (hc_control_read_line(fd, s->got, sizeof(s->got), 5000) > 0)
		(void)!write(fd, s->reply, strlen(s->reply));
	close(fd);
	return NULL;
}

START_TEST(socket_mode_group_peer_and_ask)
{
	char dir[] = "/tmp/hc-test-control-XXXXXX", path[256], msg[256];
	struct hc_error err;
	struct hc_control_peer peer;
	struct hc_control_request r = {.command = HC_CONTROL_START, .follow = 1};
	struct server s;
	struct stat st;
	pthread_t th;
	int64_t id = 0;
	int fd, cfd, rc;
	gid_t gid;

	ck_assert_ptr_nonnull(mkdtemp(dir));
	snprintf(path, sizeof(path), "%s/control", dir);
	hc_error_clear(&err);
	ck_assert_int_eq(hc_control_group("0", &gid, &err), 0);
	ck_assert_int_eq(gid, 0);
	ck_assert_int_eq(hc_control_group("root", &gid, &err), 0);
	ck_assert_int_eq(gid, 0);
	ck_assert_int_eq(hc_control_group("no-such-group-hc", &gid, &err), -ENOENT);
	ck_assert_ptr_nonnull(strstr(err.msg, "no-such-group-hc"));
	gid = getgid();

	fd = hc_control_listen(path, gid, &err);
	ck_assert_int_ge(fd, 0);
	ck_assert_int_eq(lstat(path, &st), 0);
	ck_assert(S_ISSOCK(st.st_mode));
	ck_assert_int_eq(st.st_mode & 0777, 0660);
	ck_assert_int_eq(st.st_gid, gid);
	/* a second daemon (or a restart) replaces the stale socket */
	close(fd);
	fd = hc_control_listen(path, gid, &err);
	ck_assert_int_ge(fd, 0);

	memset(&s, 0, sizeof(s));
	s.lfd = fd;
	snprintf(s.reply, sizeof(s.reply),
		 "{\"answer\":\"accepted\",\"message\":\"accepted: calibrating\",\"request_id\":"
		 "42}\n");
	ck_assert_int_eq(pthread_create(&th, NULL, serve_one, &s), 0);
	cfd = hc_control_connect(path);
	ck_assert_int_ge(cfd, 0);
	rc = hc_control_ask(cfd, &r, 5000, msg, sizeof(msg), &id);
	ck_assert_int_eq(rc, 1);
	ck_assert_str_eq(msg, "accepted: calibrating");
	ck_assert_int_eq(id, 42);
	pthread_join(th, NULL);
	ck_assert_ptr_nonnull(strstr(s.got, "\"follow\":true"));
	close(cfd);

	/* the peer as the kernel names it */
	{
		int sv[2];
		ck_assert_int_eq(socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
		ck_assert_int_eq(hc_control_peer(sv[0], gid, &peer), 0);
		ck_assert_int_eq(peer.pid, getpid());
		ck_assert_int_eq(peer.uid, getuid());
		ck_assert_int_eq(peer.in_group, 1);
		/* the kernel's word only: the name (NSS, perhaps LDAP) is the caller's to look up
		 * where it may wait */
		snprintf(msg, sizeof(msg), "%u", (unsigned)getuid());
		ck_assert_str_eq(peer.user, msg);
		{
			struct passwd *pw = getpwuid(getuid());
			char name[HC_CONTROL_NAME_MAX];
			hc_control_user_name(getuid(), name, sizeof(name));
			ck_assert_str_eq(name, pw ? pw->pw_name : msg);
			hc_control_user_name(4242424, name, sizeof(name)); /* no such user */
			ck_assert_str_eq(name, "4242424");
		}
		close(sv[0]);
		close(sv[1]);
	}
	/* a garbled answer, and none at all */
	snprintf(s.reply, sizeof(s.reply), "{\"answr\":1}\n");
	ck_assert_int_eq(pthread_create(&th, NULL, serve_one, &s), 0);
	cfd = hc_control_connect(path);
	ck_assert_int_eq(hc_control_ask(cfd, &r, 5000, msg, sizeof(msg), &id), -EPROTO);
	pthread_join(th, NULL);
	close(cfd);
	snprintf(s.reply, sizeof(s.reply), "%s", "");
	ck_assert_int_eq(pthread_create(&th, NULL, serve_one, &s), 0);
	cfd = hc_control_connect(path);
	ck_assert_int_eq(hc_control_ask(cfd, &r, 5000, msg, sizeof(msg), &id), -EPROTO);
	pthread_join(th, NULL);
	close(cfd);

	/* something else at the path is never replaced */
	close(fd);
	unlink(path);
	close(creat(path, 0600));
	hc_error_clear(&err);
	ck_assert_int_eq(hc_control_listen(path, gid, &err), -EEXIST);
	ck_assert_ptr_nonnull(strstr(err.msg, path));
	unlink(path);
	ck_assert_int_eq(hc_control_connect(path), -ENOENT);
	rmdir(dir);
}
END_TEST

/* A user outside the group cannot connect; one inside can (the daemon still checks). Needs
 * root to become those users. */
START_TEST(outsider_refused_member_admitted)
{
	char dir[] = "/tmp/hc-test-control-XXXXXX", path[256];
	struct hc_error err;
	const gid_t op = 4242;
	int fd, status;
	pid_t pid;

	if (geteuid() != 0) {
		fprintf(stderr, "outsider_refused_member_admitted: not root, cannot change user\n");
		ck_assert_msg(getenv("HEADCAL_TEST_NO_ROOT") != NULL,
			      "run as root, or set HEADCAL_TEST_NO_ROOT to skip");
		return;
	}
	ck_assert_ptr_nonnull(mkdtemp(dir));
	chmod(dir, 0755);
	snprintf(path, sizeof(path), "%s/control", dir);
	fd = hc_control_listen(path, op, &err);
	ck_assert_int_ge(fd, 0);
	for (int member = 0; member <= 1; member++) {
		pid = fork();
		ck_assert_int_ge(pid, 0);
		if (pid == 0) {
			gid_t groups[1] = {op};
			struct hc_control_peer p;
			int c;
			if (setgroups(member ? 1 : 0, groups) < 0 || setgid(65534) < 0 ||
			    setuid(65534) < 0)
				_exit(10);
			c = hc_control_connect(path);
			if (!member)
				_exit(c == -EACCES ? 0 : 11);
			if (c < 0)
				_exit(12);
			(void)p;
			_exit(0);
		}
		ck_assert_int_eq(waitpid(pid, &status, 0), pid);
		ck_assert_msg(WIFEXITED(status) && WEXITSTATUS(status) == 0,
			      "member %d: child exit %d", member, WEXITSTATUS(status));
		if (member) {
			struct hc_control_peer p;
			int a = accept4(fd, NULL, NULL, SOCK_CLOEXEC);
			ck_assert_int_ge(a, 0);
			ck_assert_int_eq(hc_control_peer(a, op, &p), 0);
			ck_assert_int_eq(p.uid, 65534);
			ck_assert_int_eq(p.in_group, 1);
			ck_assert_int_eq(hc_control_peer(a, op + 1, &p), 0);
			ck_assert_int_eq(p.in_group, 0);
			close(a);
		}
	}
	close(fd);
	unlink(path);
	rmdir(dir);
}
END_TEST

/* Who is refused, in which words: a peer outside the group by its name and uid; one the kernel
 * could not name (hc_control_peer failed, the peer zeroed) as that, never as "user root
 * (uid 0)", which it is not known to be. */
START_TEST(admission_and_its_answer)
{
	struct hc_control_peer peer;
	char why[256];
	int p[2], sv[2], rc;

	/* a member (root, or the caller's own group) */
	ck_assert_int_eq(socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
	rc = hc_control_peer(sv[0], getgid(), &peer);
	ck_assert_int_eq(hc_control_admit(rc, &peer, "headcal", why, sizeof(why)), 1);
	close(sv[0]);
	close(sv[1]);
	/* an outsider */
	memset(&peer, 0, sizeof(peer));
	peer.uid = 4242;
	snprintf(peer.user, sizeof(peer.user), "alice");
	ck_assert_int_eq(hc_control_admit(0, &peer, "headcal", why, sizeof(why)), 0);
	ck_assert_str_eq(why,
			 "rejected: user alice (uid 4242) is not in the operator group headcal");
	/* the kernel cannot say who it is: not a socket (SO_PEERCRED fails) */
	ck_assert_int_eq(pipe(p), 0);
	rc = hc_control_peer(p[0], getgid(), &peer);
	ck_assert_int_eq(rc, -ENOTSOCK);
	ck_assert_int_eq(hc_control_admit(rc, &peer, "headcal", why, sizeof(why)), 0);
	ck_assert_msg(strncmp(why, "rejected: ", 10) == 0 && strstr(why, "cannot tell who") &&
			  strstr(why, strerror(ENOTSOCK)),
		      "%s", why);
	ck_assert_msg(!strstr(why, "uid 0") && !strstr(why, "root") && !strstr(why, "not in the"),
		      "%s", why);
	close(p[0]);
	close(p[1]);
}
END_TEST

/* headcal's client prints the daemon's longest answer whole: "rejected: " and a reason of
 * HC_CYCLE_MSG_MAX - 1 bytes (headcald's answer buffer, src/headcald/daemon_msg.h), with
 * characters JSON escapes ('/', '"') and multi-byte ones, its end marked. */
START_TEST(longest_answer_printed_whole)
{
	char dir[] = "/tmp/hc-test-control-XXXXXX", path[256], out[256];
	static const char *const piece[] = {"a/b\"c ", "\u00b5m ", "x "};
	static char want[HC_CYCLE_MSG_MAX + 16], got[2 * HC_CONTROL_LINE_MAX];
	static struct server s;
	static struct hc_config cfg;
	struct hc_control_request r = {.command = HC_CONTROL_ABORT};
	struct json_object *o;
	struct hc_error err;
	pthread_t th;
	size_t n = 0, i;
	int fd, saved, rc;
	FILE *f;

	n = (size_t)snprintf(want, sizeof(want), "rejected: ");
	for (i = 0; n < 10 + HC_CYCLE_MSG_MAX - 1 - 8; i++)
		n += (size_t)snprintf(want + n, sizeof(want) - n, "%s", piece[i % 3]);
	n += (size_t)snprintf(want + n, sizeof(want) - n, " THE END");
	ck_assert_uint_ge(n, 10 + HC_CYCLE_MSG_MAX - 8);
	ck_assert_uint_lt(n, sizeof(want));

	ck_assert_ptr_nonnull(mkdtemp(dir));
	snprintf(path, sizeof(path), "%s/control", dir);
	snprintf(out, sizeof(out), "%s/out", dir);
	hc_error_clear(&err);
	fd = hc_control_listen(path, getgid(), &err);
	ck_assert_int_ge(fd, 0);
	memset(&s, 0, sizeof(s));
	s.lfd = fd;
	o = json_object_new_object();
	json_object_object_add(o, "answer", json_object_new_string("rejected"));
	json_object_object_add(o, "message", json_object_new_string(want));
	snprintf(s.reply, sizeof(s.reply), "%s\n",
		 json_object_to_json_string_ext(o, JSON_C_TO_STRING_PLAIN));
	json_object_put(o);
	ck_assert_ptr_nonnull(strstr(s.reply, "THE END"));
	ck_assert_int_eq(pthread_create(&th, NULL, serve_one, &s), 0);

	fflush(stdout);
	saved = dup(STDOUT_FILENO);
	f = fopen(out, "w");
	ck_assert_ptr_nonnull(f);
	dup2(fileno(f), STDOUT_FILENO);
	rc = hc_cli_control(&cfg, path, &r, 1);
	fflush(stdout);
	dup2(saved, STDOUT_FILENO);
	close(saved);
	fclose(f);
	pthread_join(th, NULL);
	close(fd);

	ck_assert_int_eq(rc, 1); /* rejected */
	f = fopen(out, "r");
	ck_assert_ptr_nonnull(f);
	n = fread(got, 1, sizeof(got) - 1, f);
	fclose(f);
	got[n] = '\0';
	ck_assert_msg(
	    n == strlen(want) + 1 && !strncmp(got, want, strlen(want)) && got[n - 1] == '\n',
	    "printed %zu bytes of %zu: ...%s", n, strlen(want) + 1, n > 40 ? got + n - 40 : got);
	unlink(out);
	unlink(path);
	rmdir(dir);
}
END_TEST

/* A daemon that goes away while it stores a result: its answer and a "storing" status, then
 * its process exits (a child here, the socket's peer) and a new one listens on the same path
 * (this process). The client must say that the result may have been stored, not that the
 * calibration did not finish, and that headcald restarted; exit 75. */
struct relisten {
	pid_t child;
	const char *path;
	int fd;
};

static void *relisten_after_exit(void *arg)
{
	struct relisten *rl = arg;
	struct hc_error err;
	int st;

	waitpid(rl->child, &st, 0);
	hc_error_clear(&err);
	rl->fd = hc_control_listen(rl->path, getgid(), &err);
	return NULL;
}

START_TEST(gone_while_storing_may_have_stored)
{
	char dir[] = "/tmp/hc-test-control-XXXXXX", path[256], out[256], want[128], c;
	static char got[8192];
	static struct hc_config cfg;
	struct hc_control_request r = {.command = HC_CONTROL_START, .follow = 1};
	struct relisten rl = {.fd = -1};
	pthread_t th;
	int ready[2], fd, saved, rc;
	size_t n;
	FILE *f;

	ck_assert_ptr_nonnull(mkdtemp(dir));
	snprintf(path, sizeof(path), "%s/control", dir);
	snprintf(out, sizeof(out), "%s/err", dir);
	ck_assert_int_eq(pipe(ready), 0);
	rl.child = fork();
	ck_assert_int_ge(rl.child, 0);
	if (rl.child == 0) {
		static const char lines[] =
		    "{\"answer\":\"accepted\",\"message\":\"accepted: calibrating\","
		    "\"request_id\":7}\n"
		    "{\"status\":{\"state\":\"storing\",\"step\":4,\"num_steps\":4,"
		    "\"progress\":0.95,\"message\":\"storing the result\"}}\n";
		struct hc_error err;
		char line[HC_CONTROL_LINE_MAX];
		int lfd, cfd = -1;
		hc_error_clear(&err);
		lfd = hc_control_listen(path, getgid(), &err);
		(void)!write(ready[1], "r", 1);
		if (lfd >= 0) { /* the listening socket is non-blocking */
			struct pollfd p = {.fd = lfd, .events = POLLIN};
			if (poll(&p, 1, 5000) == 1)
				cfd = accept(lfd, NULL, NULL);
		}
		if (cfd >= 0 && hc_control_read_line(cfd, line, sizeof(line), 5000) > 0)
			(void)!write(cfd, lines, sizeof(lines) - 1);
		_exit(0); /* killed while storing */
	}
	ck_assert_int_eq(read(ready[0], &c, 1), 1);
	rl.path = path;
	ck_assert_int_eq(pthread_create(&th, NULL, relisten_after_exit, &rl), 0);

	fflush(stderr);
	saved = dup(STDERR_FILENO);
	f = fopen(out, "w");
	ck_assert_ptr_nonnull(f);
	dup2(fileno(f), STDERR_FILENO);
	rc = hc_cli_control(&cfg, path, &r, 1);
	fflush(stderr);
	dup2(saved, STDERR_FILENO);
	close(saved);
	fclose(f);
	pthread_join(th, NULL);

	f = fopen(out, "r");
	ck_assert_ptr_nonnull(f);
	n = fread(got, 1, sizeof(got) - 1, f);
	fclose(f);
	got[n] = '\0';
	ck_assert_msg(rc == 75, "exit %d:\n%s", rc, got);
	ck_assert_msg(strstr(got, "storing at step 4 of 4"), "%s", got);
	snprintf(want, sizeof(want), "headcald restarted (pid %d now)", (int)getpid());
	ck_assert_msg(strstr(got, want), "no '%s' in\n%s", want, got);
	ck_assert_msg(strstr(got, "the calibration was storing its result: it may have been "
				  "stored") &&
			  strstr(got, "check headcal results"),
		      "%s", got);
	ck_assert_msg(!strstr(got, "did not finish"), "%s", got);
	fd = rl.fd;
	ck_assert_int_ge(fd, 0);
	close(fd);
	close(ready[0]);
	close(ready[1]);
	unlink(out);
	unlink(path);
	rmdir(dir);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("control");
	TCase *tc = tcase_create("core");

	tcase_add_test(tc, requests_parse);
	tcase_add_test(tc, bad_requests_refused_with_reason);
	tcase_add_test(tc, socket_mode_group_peer_and_ask);
	tcase_add_test(tc, admission_and_its_answer);
	tcase_add_test(tc, longest_answer_printed_whole);
	tcase_add_test(tc, gone_while_storing_may_have_stored);
	tcase_add_test(tc, outsider_refused_member_admitted);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
