/* SIGKILL of the running headcald at random moments: the simulated cell and the
 * daemon in a private network namespace (hc_session); a calibration is started and the daemon
 * is killed at a random moment between the start and a little past the time one calibration
 * takes, many times over. After each kill every stored result in the state directory must be
 * a whole JSON object under its final name (a half-written one may only exist under the
 * store's hidden temporary name), the daemon must come up again on the same state and, at the
 * end, calibrate. The seed is printed; HEADCAL_FAULTS_SEED and HEADCAL_FAULTS_RUNS change it
 * and the number of kills (50; the soak of docs/reliability.md runs 1000). */
#define _GNU_SOURCE /* pidfd syscalls */
#include <check.h>
#include "../harness_suite.h"
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <json-c/json.h>

#include <headcal/hc_config.h>
#include "hc_sim_session.h"
#include "hc_store.h"

#include "../harness.h"
#include "hc_clock.h"

/* The cell's motion sped up with the [sim] motion keys (examples/cell.conf: 180 deg/s, the
 * slide 200 mm/s, ringing that decays in 80 ms) and the daemon's settle time shortened to
 * match, so that a calibration takes about 3 s (12 s with the example's motion): the kills land
 * in the cycle, not in its waits, and a soak of 1000 kills (docs/reliability.md) runs in
 * about an hour. */
static const struct hc_cfg_override fast[] = {
    {"sim", "speed_deg_s", "3600"},    {"sim", "accel_deg_s2", "100000"},
    {"sim", "speed_mm_s", "2000"},     {"sim", "accel_mm_s2", "100000"},
    {"sim", "settle_tau_s", "0.01"},   {"cycle", "settle_time_s", "0.05"},
    {"cycle", "repeats", "2"},	       {"can", "heartbeat_timeout_ms", "5000"},
    {"can", "sdo_timeout_ms", "3000"},
};
#define NFAST ((int)(sizeof(fast) / sizeof(fast[0])))

static int runs(void)
{
	const char *env = getenv("HEADCAL_FAULTS_RUNS");
	int n = env ? atoi(env) : 50;

	return n > 0 ? n : 50;
}

/* The cell and the daemon in a new directory under /tmp (its name in work). */
static struct hc_session *start(const char *tag, char *work, size_t len)
{
	char name[64];

	snprintf(name, sizeof(name), "headcal-faults-%s", tag);
	return harness_session(name, fast, NFAST, NULL, 0, 600000, work, len);
}

/* A whole file read and parsed strictly: one JSON object and nothing after it. */
static int whole_json_object(int dirfd, const char *name, char *why, size_t whylen)
{
	int fd = openat(dirfd, name, O_RDONLY | O_CLOEXEC);
	struct json_tokener *tok;
	json_object *o;
	struct stat st;
	char *buf;
	ssize_t got;
	int ok;

	if (fd < 0 || fstat(fd, &st) < 0) {
		snprintf(why, whylen, "%s: %s", name, strerror(errno));
		if (fd >= 0)
			close(fd);
		return 0;
	}
	buf = malloc((size_t)st.st_size + 1);
	got = read(fd, buf, (size_t)st.st_size);
	close(fd);
	if (got != st.st_size) {
		snprintf(why, whylen, "%s: short read", name);
		free(buf);
		return 0;
	}
	buf[got] = '\0';
	tok = json_tokener_new();
	json_tokener_set_flags(tok, JSON_TOKENER_STRICT);
	o = json_tokener_parse_ex(tok, buf, (int)got);
	ok = o && json_object_is_type(o, json_type_object) &&
	     json_tokener_get_error(tok) == json_tokener_success &&
	     (size_t)json_tokener_get_parse_end(tok) +
		     strspn(buf + json_tokener_get_parse_end(tok), " \t\r\n") ==
		 (size_t)got;
	if (!ok)
		snprintf(why, whylen, "%s (%zd bytes): not one whole JSON object: %s", name, got,
			 json_tokener_error_desc(json_tokener_get_error(tok)));
	json_object_put(o);
	json_tokener_free(tok);
	free(buf);
	return ok;
}

/* Counts the state directory's results; every one must be a whole JSON object (each that is
 * not is named on stderr and counted in *bad), and the store's temporary files are counted in
 * *tmp. Returns the number of whole results. */
static int check_state_dir(const char *dir, int *tmp, int *bad)
{
	DIR *d = opendir(dir);
	struct dirent *e;
	char why[512];
	int n = 0;

	ck_assert_msg(d != NULL, "%s: %s", dir, strerror(errno));
	while ((e = readdir(d))) {
		size_t len = strlen(e->d_name);

		if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
			continue;
		if (e->d_name[0] == '.') { /* the store's temporary name: never read as a result */
			(*tmp)++;
			continue;
		}
		if (len < 6 || strcmp(e->d_name + len - 5, ".json"))
			continue; /* not a result (the store lists only NAME.json) */
		if (!whole_json_object(dirfd(d), e->d_name, why, sizeof(why))) {
			fprintf(stderr, "sigkill: corrupt or partial: %s/%s\n", dir, why);
			(*bad)++;
			continue;
		}
		n++;
	}
	closedir(d);
	return n;
}

struct killer {
	int pidfd;
	double delay_s;
	int fired;
};

static void *kill_later(void *arg)
{
	struct killer *k = arg;
	struct timespec ts = {.tv_sec = (time_t)k->delay_s,
			      .tv_nsec = (long)((k->delay_s - (time_t)k->delay_s) * 1e9)};

	/* the random moment itself, not a wait for a peer */
	while (nanosleep(&ts, &ts) < 0 && errno == EINTR)
		;
	k->fired = syscall(SYS_pidfd_send_signal, k->pidfd, SIGKILL, NULL, 0) == 0;
	return NULL;
}

START_TEST(sigkill_at_random_moments)
{
	char work[256];
	struct hc_session *s = start("sigkill", work, sizeof(work));
	struct hc_session_run run = {.mode = -1};
	struct hc_error err = {0};
	const char *env = getenv("HEADCAL_FAULTS_SEED");
	unsigned seed = env ? (unsigned)strtoul(env, NULL, 0) : 20261213u;
	int nruns = runs();
	int i, stored, tmp_seen = 0, tmp_left = 0, bad = 0, mid_cycle = 0, before_kill = 0;
	int kills = 0, calibrations = 0, completed = 0;
	double t0, took;
	json_object *res;
	struct hc_store *store;
	struct hc_store_entry ent[64];

	fprintf(stderr, "sigkill: seed %u, %d runs (HEADCAL_FAULTS_SEED, HEADCAL_FAULTS_RUNS)\n",
		seed, nruns);
	srand(seed);
	/* how long one calibration takes here, to spread the kills over it */
	t0 = hc_clock_mono_s();
	res = hc_session_calibrate(s, &run, &err);
	took = hc_clock_mono_s() - t0;
	ck_assert_msg(res != NULL, "first calibration: %s", err.msg);
	json_object_put(res);
	calibrations++;
	completed++;
	fprintf(stderr, "sigkill: one calibration takes %.1f s\n", took);
	before_kill = check_state_dir(hc_session_path(s, "state"), &tmp_seen, &bad);
	ck_assert_int_eq(before_kill, 1);

	for (i = 0; i < nruns; i++) {
		struct killer k = {.pidfd = -1};
		pthread_t th;
		pid_t pid = hc_session_pid(s, 1);
		int n;

		ck_assert_int_gt(pid, 0);
		k.pidfd = (int)syscall(SYS_pidfd_open, pid, 0);
		ck_assert_msg(k.pidfd >= 0, "pidfd_open: %s", strerror(errno));
		/* anywhere in the cycle; every third kill in its last tenth, where the result is
		 * evaluated and saved */
		if (i % 3 == 2)
			k.delay_s = took * (0.9 + 0.15 * rand() / ((double)RAND_MAX + 1));
		else
			k.delay_s = took * 1.15 * rand() / ((double)RAND_MAX + 1);
		ck_assert_int_eq(pthread_create(&th, NULL, kill_later, &k), 0);
		/* every restart is followed by a calibration: this one, killed at its moment */
		res = hc_session_calibrate(s, &run, &err);
		calibrations++;
		pthread_join(th, NULL);
		close(k.pidfd);
		ck_assert_msg(k.fired, "run %d: the daemon was gone before the kill", i);
		kills++;
		if (res) {
			json_object_put(res);
			completed++;
		} else {
			/* the kill ended it, not a fault, a rejection or a timeout */
			ck_assert_msg(err.code == -ECHILD,
				      "run %d: the calibration failed for "
				      "another reason than the kill: %s",
				      i, err.msg);
			mid_cycle++;
		}
		/* a temporary file may be there until the restarted daemon opens the store */
		n = check_state_dir(hc_session_path(s, "state"), &tmp_seen, &bad);
		ck_assert_msg(bad == 0, "run %d: corrupt or partial results (listed above)", i);
		/* nothing stored before is lost; at most the one being saved is added */
		ck_assert_msg(n >= before_kill && n <= before_kill + 1,
			      "run %d: %d results, %d before", i, n, before_kill);
		fprintf(stderr, "sigkill: run %2d killed at %5.2f s (%s), %d results stored\n", i,
			k.delay_s, res ? "after its result" : "mid-cycle", n);
		before_kill = n;
		ck_assert_msg(hc_session_restart_daemon(s, &err) == 0, "run %d: restart: %s", i,
			      err.msg);
	}
	/* the daemon restarted on that state calibrates, and lists every result it finds */
	res = hc_session_calibrate(s, &run, &err);
	ck_assert_msg(res != NULL, "after %d kills: %s", kills, err.msg);
	json_object_put(res);
	calibrations++;
	completed++;
	stored = check_state_dir(hc_session_path(s, "state"), &tmp_left, &bad);
	ck_assert_int_eq(stored, before_kill + 1);
	store = hc_store_open(hc_session_path(s, "state"), &err);
	ck_assert_msg(store != NULL, "%s", err.msg);
	ck_assert_int_eq(hc_store_list(store, ent, 64, NULL, NULL, &err), stored);
	hc_store_close(store);
	fprintf(
	    stderr,
	    "sigkill: %d kills (%d mid-cycle), %d calibrations (%d completed), %d results "
	    "stored, %d corrupt or partial, %d temporary files left (%d seen between a kill and "
	    "the restart)\n",
	    kills, mid_cycle, calibrations, completed, stored, bad, tmp_left, tmp_seen);
	ck_assert_int_eq(bad, 0);
	/* the store removes a save's leftover when it opens: none may stay */
	ck_assert_int_eq(tmp_left, 0);
	/* every completed calibration stored its result; one killed between its save and its
	 * answer may have stored one too */
	ck_assert_int_ge(stored, completed);
	ck_assert_int_le(stored, calibrations);
	/* the spread must have reached into the cycle at least once */
	ck_assert_int_gt(mid_cycle, 0);
	hc_session_stop(s);
	harness_remove_dir(work);
}
END_TEST

int main(void)
{
	struct hc_error err = {0};
	Suite *su = suite_create("sigkill");
	TCase *tc = tcase_create("sigkill");

	if (hc_sim_private_net(&err) < 0) {
		fprintf(stderr, "sigkill: %s\n", err.msg);
		return EXIT_FAILURE;
	}
	/* a calibration, a kill and a restart take about 4 s here: a generous limit that
	 * grows with HEADCAL_FAULTS_RUNS */
	tcase_set_timeout(tc, 120 + 15 * runs());
	tcase_add_test(tc, sigkill_at_random_moments);
	suite_add_tcase(su, tc);
	return harness_run_suite(su);
}
