/* Malformed LCM datagrams against the running headcald: the ones that crash or leak in
 * lcm-gen's generated decoder (a string length <= 0, a 2 GB string, an unterminated string,
 * a negative array count, every truncation of a real command, junk behind the right
 * fingerprint) on the command and move-status channels. The daemon must ignore each with a
 * log line, stay up, and still answer a valid command afterwards: a start on LCM, refused in
 * the words of docs/security.md and counted, and an abort on its control socket. Then text
 * from the network
 * with newlines in it (a robot name, a controller's move-failed message) must stay inside its
 * one log line and its one STATUS= of sd_notify: no forged journal line, no forged notify
 * assignment. SIGTERM then ends the daemon cleanly. Real peers: headcald and headcal sim on
 * examples/cell.conf, each telling its readiness on its own notify socket; processes stopped by
 * PID. */
#include <check.h>
#include "../harness_suite.h"
#include <errno.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <lcm/lcm.h>
#include <lcmtypes/headcal_command_t.h>
#include <lcmtypes/headcal_cycle_status_t.h>
#include <lcmtypes/headcal_move_request_t.h>
#include <lcmtypes/headcal_move_status_t.h>

#include <headcal/hc_daemon_cfg.h>
#include "hc_lcm_check.h"

#include "../harness.h"

static struct harness_proc sim, daemon_;
static char dir[64], control[300];
static struct hc_link_key key; /* the hostile controller holds the link key */
/* what the daemon's notify datagrams held: a STATUS= with the marker text, a forged line */
static atomic_int notify_marker, notify_forged;
#define MARKER "evil-0x0a"
#define FORGED "X_HEADCAL_FORGED=1"

/* The daemon's notify datagrams, on the harness's reader thread. */
static void on_daemon_notify(struct harness_proc *p, const char *buf, void *user)
{
	(void)p;
	(void)user;
	if (strstr(buf, MARKER))
		atomic_store(&notify_marker, 1);
	if (!strncmp(buf, FORGED, strlen(FORGED)) || strstr(buf, "\n" FORGED))
		atomic_store(&notify_forged, 1);
}

static char *replace(char *text, const char *from, const char *to)
{
	char *at = strstr(text, from), *out;

	ck_assert_msg(at != NULL, "'%s' not in examples/cell.conf", from);
	out = malloc(strlen(text) + strlen(to) + 1);
	memcpy(out, text, (size_t)(at - text));
	strcpy(out + (at - text), to);
	strcat(out, at + strlen(from));
	free(text);
	return out;
}

struct answers {
	int64_t want_id;
	int seen;
	char msg[256];
	int64_t refused; /* the status's counter lcm_commands_refused, -1 before one came */
	int fault_seen;	 /* a status with a fault whose message holds MARKER */
};

static void on_status(const lcm_recv_buf_t *rbuf, const char *ch, void *user)
{
	struct answers *a = user;
	headcal_cycle_status_t s;

	(void)ch;
	if (hc_lcm_check(HC_LCM_LAYOUT_CYCLE_STATUS, rbuf->data, rbuf->data_size) < 0 ||
	    headcal_cycle_status_t_decode(rbuf->data, 0, (int)rbuf->data_size, &s) < 0)
		return;
	if (s.request_id == a->want_id) {
		a->seen = 1;
		snprintf(a->msg, sizeof(a->msg), "%s", s.message);
	}
	if (s.fault && strstr(s.message, MARKER))
		a->fault_seen = 1;
	for (int i = 0; i < s.num_counters; i++)
		if (!strcmp(s.counter_name[i], "lcm_commands_refused"))
			a->refused = s.counter[i];
	headcal_cycle_status_t_decode_cleanup(&s);
}

/* The controller's part, hostile but holding the link key (a controller is trusted to tell the
 * truth, not to write clean text): every move request is answered FAILED, signed, with a
 * message that tries to start new journal lines and notify assignments. */
static void on_move_request(const lcm_recv_buf_t *rbuf, const char *ch, void *user)
{
	lcm_t *lcm = user;
	headcal_move_request_t m;
	headcal_move_status_t ms = {.utime = 3,
				    .robot = "cell1",
				    .status = HEADCAL_MOVE_STATUS_T_FAILED,
				    .message = MARKER "\n" FORGED "\n<0>" MARKER " forged\r\n"};
	char ch_move[96];
	uint8_t tag[HC_LINK_TAG_LEN];

	(void)ch;
	if (hc_lcm_check(HC_LCM_LAYOUT_MOVE_REQUEST, rbuf->data, rbuf->data_size) < 0 ||
	    headcal_move_request_t_decode(rbuf->data, 0, (int)rbuf->data_size, &m) < 0)
		return;
	ms.seq = m.seq;
	ms.session = m.session;
	ms.nonce = m.nonce;
	ck_assert_int_eq(hc_link_sign_status(&key, &ms, tag), 0);
	hc_channel(ch_move, sizeof(ch_move), "cell1", "MOVE_STATUS");
	headcal_move_status_t_publish(lcm, ch_move, &ms);
	headcal_move_request_t_decode_cleanup(&m);
}

static int file_has(const char *path, const char *what)
{
	char *text = harness_slurp(path, NULL);
	int yes = strstr(text, what) != NULL;

	free(text);
	return yes;
}

/* No line of the log starts with "<0>" or holds the marker outside a line of the daemon's. */
static void assert_no_forged_line(const char *log, const char *path)
{
	const char *p = log;

	while (*p) {
		const char *nl = strchr(p, '\n');
		size_t len = nl ? (size_t)(nl - p) : strlen(p);
		ck_assert_msg(!(len >= 3 && !strncmp(p, "<0>", 3)) &&
				  !(len >= strlen(FORGED) && !strncmp(p, FORGED, strlen(FORGED))),
			      "%s: a forged line: '%.*s'", path, (int)len, p);
		if (!nl)
			break;
		p = nl + 1;
	}
}

static void put_be32(uint8_t *p, int32_t v)
{
	p[0] = (uint8_t)((uint32_t)v >> 24);
	p[1] = (uint8_t)((uint32_t)v >> 16);
	p[2] = (uint8_t)((uint32_t)v >> 8);
	p[3] = (uint8_t)v;
}

START_TEST(malformed_datagrams_survived)
{
	char conf[128], truth[128], state[128], bus[128], line[300], exe[512], exe2[512];
	char ch_cmd[96], ch_move[96], ch_status[96], *text, *log;
	uint8_t good[256], bad[256];
	struct answers ans = {.want_id = 777, .refused = -1};
	int8_t axes[1] = {HEADCAL_COMMAND_T_AXIS_X};
	headcal_command_t cmd = {.utime = 1,
				 .robot = "cell1",
				 .request_id = 5,
				 .command = HEADCAL_COMMAND_T_START,
				 .repeats = 1,
				 .num_axes = 1,
				 .axes = axes};
	headcal_move_status_t ms = {
	    .utime = 1, .robot = "cell1", .seq = 1, .status = 3, .message = "done"};
	static const int32_t lengths[] = {-1, -1000000, 0, INT32_MAX, 0x7fff0000, 3};
	lcm_t *lcm;
	int n, k, sent = 0;
	double t0;

	snprintf(dir, sizeof(dir), "/tmp/hc-faults-XXXXXX");
	ck_assert_ptr_nonnull(mkdtemp(dir));
	snprintf(conf, sizeof(conf), "%s/cell.conf", dir);
	snprintf(truth, sizeof(truth), "%s/truth.json", dir);
	snprintf(state, sizeof(state), "%s/state", dir);
	snprintf(bus, sizeof(bus), "%s/bus", dir);
	ck_assert_int_eq(mkdir(bus, 0700), 0);
	snprintf(line, sizeof(line), "%s/examples/cell.conf", getenv("HEADCAL_SOURCE_DIR"));
	text = harness_slurp(line, NULL);
	snprintf(line, sizeof(line), "bus = %s", bus);
	text = replace(text, "bus = /tmp/headcal-cell/can", line);
	snprintf(line, sizeof(line), "state_dir = %s", state);
	text = replace(text, "state_dir = /tmp/headcal-cell/state", line);
	snprintf(line, sizeof(line), "truth_file = %s", truth);
	text = replace(text, "truth_file = /tmp/headcal-cell/truth.json", line);
	{
		FILE *f = fopen(conf, "w");
		fputs(text, f);
		fclose(f);
	}
	free(text);
	harness_trust(conf, dir, control, sizeof(control));
	snprintf(line, sizeof(line), "%s/link.key", dir);
	{
		struct hc_error err = {0};
		ck_assert_msg(hc_link_key_load(line, &key, &err) == 0, "%s", err.msg);
	}

	harness_open(&sim, dir, "sim", 1);
	harness_open(&daemon_, dir, "headcald", 1);
	daemon_.on_notify = on_daemon_notify;
	snprintf(exe, sizeof(exe), "%s", harness_bin("headcal"));
	{
		char *argv[] = {exe, "sim", "--config", conf, "--truth", truth, NULL};
		harness_start(&sim, argv, NULL);
	}
	ck_assert_msg(harness_wait_ready(&sim, 60), "the sim did not get ready; see %s", sim.log);
	snprintf(exe2, sizeof(exe2), "%s", harness_bin("headcald"));
	{
		char *argv[] = {exe2, "--config", conf, NULL};
		harness_start(&daemon_, argv, NULL);
	}
	ck_assert_msg(harness_wait_ready(&daemon_, 60), "headcald did not get ready; see %s",
		      daemon_.log);

	hc_channel(ch_cmd, sizeof(ch_cmd), "cell1", "COMMAND");
	hc_channel(ch_move, sizeof(ch_move), "cell1", "MOVE_STATUS");
	hc_channel(ch_status, sizeof(ch_status), "cell1", "STATUS");
	lcm = lcm_create(NULL);
	ck_assert_ptr_nonnull(lcm);
	lcm_subscribe(lcm, ch_status, on_status, &ans);

	/* the robot string's length sits after the fingerprint and utime (bytes 16..19) */
	n = headcal_command_t_encode(good, 0, sizeof(good), &cmd);
	ck_assert_int_gt(n, 0);
	for (k = 0; k < (int)(sizeof(lengths) / sizeof(lengths[0])); k++) {
		memcpy(bad, good, (size_t)n);
		put_be32(bad + 16, lengths[k]);
		ck_assert_int_eq(lcm_publish(lcm, ch_cmd, bad, (unsigned)n), 0);
		sent++;
	}
	memcpy(bad, good, (size_t)n);
	bad[20 + 5] = 'x'; /* "cell1" without its NUL */
	lcm_publish(lcm, ch_cmd, bad, (unsigned)n);
	memcpy(bad, good, (size_t)n);
	bad[n - 2] = (uint8_t)-1; /* num_axes = -1 */
	lcm_publish(lcm, ch_cmd, bad, (unsigned)n);
	sent += 2;
	for (k = 8; k < n; k++, sent++) /* every truncation behind the fingerprint */
		lcm_publish(lcm, ch_cmd, good, (unsigned)k);
	n = headcal_move_status_t_encode(good, 0, sizeof(good), &ms);
	memcpy(bad, good, (size_t)n);
	put_be32(bad + 16, -7);
	lcm_publish(lcm, ch_move, bad, (unsigned)n);
	for (k = 8; k < n; k++, sent++)
		lcm_publish(lcm, ch_move, good, (unsigned)k);
	srand(7);
	for (k = 0; k < 200; k++, sent++) { /* junk behind the right fingerprint */
		int len = 8 + rand() % 120, j;
		memcpy(bad, good, 8);
		for (j = 8; j < len; j++)
			bad[j] = (uint8_t)rand();
		lcm_publish(lcm, k & 1 ? ch_move : ch_cmd, bad, (unsigned)len);
	}

	/* still up, and it still answers: a start on LCM is refused with a status, in so many
	 * words, and counted */
	{
		headcal_command_t start_cmd = cmd;
		int st;
		start_cmd.request_id = 777;
		t0 = harness_now_s();
		while (!ans.seen && harness_now_s() - t0 < 20) {
			headcal_command_t_publish(lcm, ch_cmd, &start_cmd);
			lcm_handle_timeout(lcm, 500);
			if (harness_reap(&daemon_)) {
				st = daemon_.proc.status;
				ck_abort_msg("headcald died (%s %d) after the malformed datagrams; "
					     "see %s",
					     WIFSIGNALED(st) ? "signal" : "exit status",
					     WIFSIGNALED(st) ? WTERMSIG(st) : WEXITSTATUS(st),
					     daemon_.log);
			}
		}
	}
	ck_assert_msg(ans.seen, "no answer to a valid command after %d malformed datagrams; see %s",
		      sent, daemon_.log);
	ck_assert_str_eq(ans.msg, "rejected: start and confirm are taken only on the control "
				  "socket (headcal start, headcal confirm)");
	t0 = harness_now_s();
	while (ans.refused < 1 && harness_now_s() - t0 < 5) /* the next status counts it */
		lcm_handle_timeout(lcm, 200);
	ck_assert_msg(ans.refused >= 1, "lcm_commands_refused is %lld", (long long)ans.refused);
	/* nothing started, and the control socket answers too */
	{
		const struct hc_control_request q = {.command = HC_CONTROL_ABORT};
		char msg[256];
		ck_assert_int_eq(harness_control(control, &q, msg, sizeof(msg), NULL), 0);
		ck_assert_str_eq(msg, "rejected: no calibration is running");
	}

	/* newlines from the network: a robot name (logged as ignored), then a move-failed
	 * message (logged, published and told to systemd as the fault) */
	{
		headcal_command_t evil = {.utime = 4,
					  .robot = MARKER "\n<0>" MARKER " forged\n" FORGED,
					  .request_id = 778,
					  .command = HEADCAL_COMMAND_T_ABORT};
		char ch_req[96];

		/* the malformed datagrams used up the command log's rate limit (10 per 10 s) */
		t0 = harness_now_s();
		while (!file_has(daemon_.log, "command for robot '" MARKER) &&
		       harness_now_s() - t0 < 30) {
			headcal_command_t_publish(lcm, ch_cmd, &evil);
			lcm_handle_timeout(lcm, 500);
		}
		hc_channel(ch_req, sizeof(ch_req), "cell1", "MOVE_REQUEST");
		lcm_subscribe(lcm, ch_req, on_move_request, lcm);
		{
			const struct hc_control_request q = {
			    .command = HC_CONTROL_START, .repeats = 1, .n_axes = 1, .axes = {0}};
			char msg[256];
			ck_assert_msg(harness_control(control, &q, msg, sizeof(msg), NULL) == 1,
				      "start: %s", msg);
		}
		t0 = harness_now_s();
		while ((!ans.fault_seen || !atomic_load(&notify_marker)) &&
		       harness_now_s() - t0 < 60)
			lcm_handle_timeout(lcm, 200);
		ck_assert_msg(ans.fault_seen, "no fault with the controller's message; see %s",
			      daemon_.log);
		ck_assert_msg(atomic_load(&notify_marker),
			      "the fault's message never reached sd_notify's STATUS=; see %s",
			      daemon_.log);
		ck_assert_msg(!atomic_load(&notify_forged),
			      "a move-failed message from the network forged a notify assignment");
	}
	ck_assert_int_eq(harness_reap(&daemon_), 0);
	ck_assert_int_eq(harness_stop(&daemon_, 30), 0);
	log = harness_slurp(daemon_.log, NULL);
	ck_assert_msg(strstr(log, "malformed command on HEADCAL_CELL1_COMMAND"), "%s: no log line",
		      daemon_.log);
	ck_assert_msg(strstr(log, "command for robot '" MARKER), "%s: the robot name not logged",
		      daemon_.log);
	ck_assert_msg(strstr(log, "failed: " MARKER), "%s: the move failure not logged",
		      daemon_.log);
	assert_no_forged_line(log, daemon_.log);
	free(log);
	fprintf(stderr, "%d malformed datagrams ignored; answer to the next command: '%s'\n", sent,
		ans.msg);
	harness_stop(&sim, 30);
	harness_close(&daemon_);
	harness_close(&sim);
	lcm_destroy(lcm);
	harness_remove_dir(dir);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("lcm_faults");
	TCase *t = tcase_create("daemon");

	tcase_add_test(t, malformed_datagrams_survived);
	tcase_set_timeout(t, 240);
	suite_add_tcase(s, t);
	return harness_run_suite(s);
}
