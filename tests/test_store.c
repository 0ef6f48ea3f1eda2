/* Results store: save, list, load, corrupt files skipped, a full or read-only filesystem
 * (a small tmpfs in a private mount namespace), SIGKILL at random moments of a save, and the
 * modes of what it writes whatever the umask. */
#define _GNU_SOURCE
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <dirent.h>
#include <time.h>
#include <unistd.h>

#include "hc_store.h"

static const int64_t T0 = 1765587600000000LL; /* 2025-12-13T01:00:00Z */

static char *tmpdir(void)
{
	char *d = strdup("/tmp/test_store.XXXXXX");
	ck_assert_ptr_nonnull(mkdtemp(d));
	return d;
}

static void rm_rf(const char *d)
{
	char cmd[512];
	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", d);
	ck_assert_int_eq(system(cmd), 0);
}

static struct json_object *result(double tx, int64_t utime)
{
	struct json_object *o = json_object_new_object();
	struct json_object *raw = json_object_new_array();
	int i;

	json_object_object_add(o, "utime", json_object_new_int64(utime));
	json_object_object_add(o, "robot", json_object_new_string("scara1"));
	json_object_object_add(o, "tx_m", json_object_new_double(tx));
	for (i = 0; i < 40; i++)
		json_object_array_add(raw, json_object_new_double(i * 1e-4 + tx));
	json_object_object_add(o, "raw", raw);
	return o;
}

static void write_file(const char *dir, const char *name, const char *text)
{
	char path[512];
	FILE *f;

	snprintf(path, sizeof(path), "%s/%s", dir, name);
	f = fopen(path, "w");
	ck_assert_ptr_nonnull(f);
	fputs(text, f);
	fclose(f);
}

struct skips {
	int n;
	char last[512];
};

static void on_skip(void *ctx, const char *file, const char *why)
{
	struct skips *s = ctx;
	s->n++;
	snprintf(s->last, sizeof(s->last), "%s: %s", file, why);
}

START_TEST(save_list_load)
{
	char *d = tmpdir(), sub[256], id[HC_STORE_ID_MAX], id2[HC_STORE_ID_MAX];
	struct hc_store_entry e[8];
	struct hc_error err;
	struct hc_store *s;
	struct json_object *o, *v;
	int n;

	snprintf(sub, sizeof(sub), "%s/state/headcal", d);
	hc_error_clear(&err);
	s = hc_store_open(sub, &err); /* created when missing */
	ck_assert_msg(s != NULL, "%s", err.msg);
	ck_assert_int_eq(hc_store_list(s, e, 8, NULL, NULL, &err), 0);
	o = hc_store_load(s, "latest", &err);
	ck_assert_ptr_null(o);
	ck_assert_int_eq(err.code, -ENOENT);

	o = result(0.03, T0);
	hc_error_clear(&err);
	ck_assert_int_eq(hc_store_save(s, o, T0, id, sizeof(id), &err), 0);
	json_object_put(o);
	ck_assert_str_eq(id, "20251213T010000Z-000");
	o = result(0.031, T0 + 500000); /* the same second: the counter */
	ck_assert_int_eq(hc_store_save(s, o, T0 + 500000, id2, sizeof(id2), &err), 0);
	json_object_put(o);
	ck_assert_str_eq(id2, "20251213T010000Z-001");
	o = result(0.029, T0 - 3600000000LL); /* an older clock: sorts first */
	ck_assert_int_eq(hc_store_save(s, o, T0 - 3600000000LL, NULL, 0, &err), 0);
	json_object_put(o);

	n = hc_store_list(s, e, 8, NULL, NULL, &err);
	ck_assert_int_eq(n, 3);
	ck_assert_str_eq(e[0].id, "20251213T000000Z-000");
	ck_assert_str_eq(e[2].id, id2);
	ck_assert_int_eq(e[2].utime, T0 + 500000);
	ck_assert_int_eq(hc_store_list(s, e, 1, NULL, NULL, &err), 3); /* truncated */

	o = hc_store_load(s, "latest", &err);
	ck_assert_ptr_nonnull(o);
	ck_assert(json_object_object_get_ex(o, "tx_m", &v));
	ck_assert_double_eq(json_object_get_double(v), 0.031);
	json_object_put(o);
	o = hc_store_load(s, id, &err);
	ck_assert_ptr_nonnull(o);
	ck_assert(json_object_object_get_ex(o, "id", &v));
	ck_assert_str_eq(json_object_get_string(v), id);
	json_object_put(o);

	hc_error_clear(&err);
	ck_assert_ptr_null(hc_store_load(s, "20251213T010000Z-099", &err));
	ck_assert_int_eq(err.code, -ENOENT);
	hc_error_clear(&err);
	ck_assert_ptr_null(hc_store_load(s, "../../etc/passwd", &err));
	ck_assert_int_eq(err.code, -EINVAL);
	ck_assert(!hc_store_valid_id("20251213T010000Z-00a"));
	ck_assert(hc_store_valid_id(id));
	hc_store_close(s);
	hc_store_close(NULL);
	rm_rf(d);
	free(d);
}
END_TEST

START_TEST(corrupt_files_skipped)
{
	char *d = tmpdir();
	struct hc_store_entry e[8];
	struct hc_error err;
	struct skips sk = {0};
	struct hc_store *s;
	struct json_object *o, *v;
	char id[HC_STORE_ID_MAX];

	hc_error_clear(&err);
	s = hc_store_open(d, &err);
	o = result(0.03, T0);
	ck_assert_int_eq(hc_store_save(s, o, T0, id, sizeof(id), &err), 0);
	json_object_put(o);
	/* newer, but broken in every way a crash or a person can break a file */
	write_file(d, "20251213T020000Z-000.json", "{\"id\": \"20251213T020000Z-000\", \"tx");
	write_file(d, "20251213T030000Z-000.json", "");
	write_file(d, "20251213T040000Z-000.json", "[1, 2, 3]\n");
	write_file(d, "20251213T050000Z-000.json", "{\"id\": \"20251213T010000Z-000\"}\n");
	write_file(d, "20251213T060000Z-000.json", "{\"id\": \"20251213T060000Z-000\"} junk\n");
	write_file(d, "20251213T070000Z-000.json",
		   "\x7f"
		   "ELF\x01\x02\xff\xfe");
	write_file(d, "notes.json", "{}");
	write_file(d, "README", "not a result");
	ck_assert_int_eq(hc_store_list(s, e, 8, on_skip, &sk, &err), 1);
	ck_assert_int_eq(sk.n, 7);
	ck_assert_str_eq(e[0].id, id);
	/* latest falls back past the broken ones */
	o = hc_store_load(s, "latest", &err);
	ck_assert_ptr_nonnull(o);
	ck_assert(json_object_object_get_ex(o, "id", &v));
	ck_assert_str_eq(json_object_get_string(v), id);
	json_object_put(o);
	hc_error_clear(&err);
	ck_assert_ptr_null(hc_store_load(s, "20251213T020000Z-000", &err));
	ck_assert_int_eq(err.code, -EBADMSG);
	ck_assert_msg(strstr(err.msg, "truncated") != NULL, "%s", err.msg);
	hc_error_clear(&err);
	ck_assert_ptr_null(hc_store_load(s, "20251213T050000Z-000", &err));
	ck_assert_ptr_nonnull(strstr(err.msg, "does not match"));
	/* a leftover temporary file is removed at open and never listed */
	write_file(d, ".tmp-123-456", "{\"id\":");
	hc_store_close(s);
	s = hc_store_open(d, &err);
	{
		char p[512];
		snprintf(p, sizeof(p), "%s/.tmp-123-456", d);
		ck_assert_int_eq(access(p, F_OK), -1);
	}
	hc_store_close(s);
	rm_rf(d);
	free(d);
}
END_TEST

/* In a child with a private mount namespace: a 64 KiB tmpfs filled up, then made read-only. */
static int small_fs_child(const char *mnt)
{
	struct hc_store_entry e[256];
	struct hc_error err;
	struct hc_store *s;
	int i, saved = 0, n, rc = 0;
	char id[HC_STORE_ID_MAX];

	if (unshare(CLONE_NEWNS) < 0) {
		/* not root: a user namespace gives the mount rights */
		uid_t uid = getuid();
		gid_t gid = getgid();
		char map[64];
		int fd;
		if (unshare(CLONE_NEWUSER | CLONE_NEWNS) < 0)
			return 10;
		fd = open("/proc/self/setgroups", O_WRONLY);
		if (fd >= 0) {
			if (write(fd, "deny", 4) < 0)
				return 11;
			close(fd);
		}
		snprintf(map, sizeof(map), "0 %d 1", (int)uid);
		fd = open("/proc/self/uid_map", O_WRONLY);
		if (fd < 0 || write(fd, map, strlen(map)) < 0)
			return 12;
		close(fd);
		snprintf(map, sizeof(map), "0 %d 1", (int)gid);
		fd = open("/proc/self/gid_map", O_WRONLY);
		if (fd < 0 || write(fd, map, strlen(map)) < 0)
			return 13;
		close(fd);
	}
	if (mount(NULL, "/", NULL, MS_REC | MS_PRIVATE, NULL) < 0)
		return 14;
	if (mount("none", mnt, "tmpfs", 0, "size=64k") < 0)
		return 15;
	hc_error_clear(&err);
	s = hc_store_open(mnt, &err);
	if (!s)
		return 16;
	for (i = 0; i < 1000; i++) {
		struct json_object *o = result(i * 1e-3, T0 + i * 1000000LL);
		hc_error_clear(&err);
		rc = hc_store_save(s, o, T0 + i * 1000000LL, id, sizeof(id), &err);
		json_object_put(o);
		if (rc < 0)
			break;
		saved++;
	}
	if (rc != -ENOSPC || !strstr(err.msg, "No space left on device") ||
	    !strstr(err.msg, "nothing stored before is lost")) {
		fprintf(stderr, "full disk: rc %d, '%s'\n", rc, err.msg);
		return 17;
	}
	/* everything saved before is intact, nothing partial is listed */
	n = hc_store_list(s, e, 256, NULL, NULL, &err);
	if (n != saved || saved < 5) {
		fprintf(stderr, "full disk: %d saved, %d listed\n", saved, n);
		return 18;
	}
	hc_store_close(s);
	if (mount(NULL, mnt, NULL, MS_REMOUNT | MS_RDONLY, NULL) < 0)
		return 19;
	s = hc_store_open(mnt, &err);
	if (!s)
		return 20;
	{
		struct json_object *o = result(1, T0 + 5000 * 1000000LL);
		hc_error_clear(&err);
		rc = hc_store_save(s, o, T0 + 5000 * 1000000LL, id, sizeof(id), &err);
		json_object_put(o);
	}
	if (rc != -EROFS || !strstr(err.msg, "Read-only file system")) {
		fprintf(stderr, "read-only: rc %d, '%s'\n", rc, err.msg);
		return 21;
	}
	n = hc_store_list(s, e, 256, NULL, NULL, &err);
	if (n != saved)
		return 22;
	{
		struct json_object *o = hc_store_load(s, "latest", &err);
		if (!o)
			return 23;
		json_object_put(o);
	}
	hc_store_close(s);
	return 0;
}

START_TEST(full_and_read_only)
{
	char *d = tmpdir();
	pid_t pid = fork();
	int st;

	ck_assert_int_ge(pid, 0);
	if (pid == 0)
		_exit(small_fs_child(d));
	ck_assert_int_eq(waitpid(pid, &st, 0), pid);
	ck_assert(WIFEXITED(st));
	ck_assert_msg(WEXITSTATUS(st) == 0, "child failed at step %d", WEXITSTATUS(st));
	rm_rf(d);
	free(d);
}
END_TEST

/* A writer saves results as fast as it can and tells us each id through a pipe; we SIGKILL it
 * at a random moment. Every file under a final name must then be a valid result. */
START_TEST(sigkill_during_save)
{
	char *d = tmpdir();
	struct hc_error err;
	struct timespec ts;
	int round, total_reported = 0;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	srand((unsigned)ts.tv_nsec);
	for (round = 0; round < 30; round++) {
		int p[2], st, n, reported = 0;
		char buf[4096];
		pid_t pid;

		ck_assert_int_eq(pipe(p), 0);
		pid = fork();
		ck_assert_int_ge(pid, 0);
		if (pid == 0) {
			struct hc_store *s;
			int64_t t = T0 + (int64_t)round * 100000000000LL;
			close(p[0]);
			hc_error_clear(&err);
			s = hc_store_open(d, &err);
			if (!s)
				_exit(1);
			for (;;) {
				struct json_object *o = result(0.03, t);
				if (hc_store_save(s, o, t, NULL, 0, &err) < 0)
					_exit(2);
				json_object_put(o);
				t += 1000;
				if (write(p[1], "s", 1) != 1)
					_exit(3);
			}
		}
		close(p[1]);
		/* wait for the first save (the writer is up), then kill it at a random time */
		ck_assert_int_eq(read(p[0], buf, 1), 1);
		reported = 1;
		usleep((useconds_t)(rand() % 20000));
		ck_assert_int_eq(kill(pid, SIGKILL), 0);
		ck_assert_int_eq(waitpid(pid, &st, 0), pid);
		ck_assert(WIFSIGNALED(st));
		while ((n = (int)read(p[0], buf, sizeof(buf))) > 0)
			reported += n;
		close(p[0]);
		total_reported += reported;
	}
	{
		struct hc_store *s;
		struct hc_store_entry e[1];
		struct skips sk = {0};
		int n;
		DIR *dir;
		struct dirent *de;

		/* before open (which cleans temporaries): every final name is valid JSON */
		dir = opendir(d);
		ck_assert_ptr_nonnull(dir);
		while ((de = readdir(dir))) {
			struct json_object *o;
			int fd = dirfd(dir);
			if (de->d_name[0] == '.')
				continue;
			hc_error_clear(&err);
			o = hc_store_read_file(fd, de->d_name, &err);
			ck_assert_msg(o != NULL, "%s", err.msg);
			json_object_put(o);
		}
		closedir(dir);
		hc_error_clear(&err);
		s = hc_store_open(d, &err);
		ck_assert_ptr_nonnull(s);
		n = hc_store_list(s, e, 1, on_skip, &sk, &err);
		ck_assert_msg(sk.n == 0, "skipped: %s", sk.last);
		/* every save the writer reported is there (a kill after the link but before the
		 * report may add one per round) */
		ck_assert_int_ge(n, total_reported);
		ck_assert_int_le(n, total_reported + 30);
		hc_store_close(s);
	}
	rm_rf(d);
	free(d);
}
END_TEST

/* Results are 0640 and a directory the store makes is 0750 whatever the umask: readable by
 * the group (an operator in group headcal runs `headcal results`), never by others. */
START_TEST(modes_whatever_the_umask)
{
	static const mode_t masks[] = {0, 022, 027, 077, 0777};
	char *d = tmpdir(), sub[256], name[HC_STORE_ID_MAX + 8], path[512];
	struct hc_error err;
	struct hc_store *s;
	struct json_object *o;
	struct stat st;
	size_t k;

	for (k = 0; k < sizeof(masks) / sizeof(masks[0]); k++) {
		mode_t old = umask(masks[k]);
		char id[HC_STORE_ID_MAX];

		snprintf(sub, sizeof(sub), "%s/state%zu", d, k);
		hc_error_clear(&err);
		s = hc_store_open(sub, &err);
		ck_assert_msg(s != NULL, "umask %03o: %s", (unsigned)masks[k], err.msg);
		o = result(0.03, T0);
		ck_assert_int_eq(hc_store_save(s, o, T0, id, sizeof(id), &err), 0);
		json_object_put(o);
		hc_store_close(s);
		umask(old);
		ck_assert_int_eq(stat(sub, &st), 0);
		ck_assert_msg((st.st_mode & 07777) == 0750, "umask %03o: %s is %04o, not 0750",
			      (unsigned)masks[k], sub, (unsigned)(st.st_mode & 07777));
		snprintf(name, sizeof(name), "%s.json", id);
		snprintf(path, sizeof(path), "%s/%s", sub, name);
		ck_assert_int_eq(stat(path, &st), 0);
		ck_assert_msg((st.st_mode & 07777) == 0640, "umask %03o: %s is %04o, not 0640",
			      (unsigned)masks[k], path, (unsigned)(st.st_mode & 07777));
	}
	rm_rf(d);
	free(d);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("store");
	TCase *tc = tcase_create("core");

	tcase_set_timeout(tc, 120);
	tcase_add_test(tc, save_list_load);
	tcase_add_test(tc, corrupt_files_skipped);
	tcase_add_test(tc, full_and_read_only);
	tcase_add_test(tc, sigkill_during_save);
	tcase_add_test(tc, modes_whatever_the_umask);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
