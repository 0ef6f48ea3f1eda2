/* The integration tests' process harness: the real programs (headcald, headcal sim, the CLI)
 * started as child processes with their output in a log file and, where asked, a notify
 * socket of their own that one reader thread drains as systemd does (a full datagram queue
 * would block the sender's sd_notify), counting READY=1, STOPPING=1 and WATCHDOG=1. Waits end
 * on what the process says or on its exit, never after a fixed sleep; processes are stopped
 * by PID (hc_proc_stop, src/sim/sim_proc.c). Failures to set up are Check assertions, so the
 * functions are for the test's own thread, except where a comment says otherwise. */
#ifndef HEADCAL_TESTS_HARNESS_H
#define HEADCAL_TESTS_HARNESS_H

#include <stdatomic.h>
#include <stddef.h>
#include <sys/types.h>

#include <json-c/json.h>

#include <headcal/hc_link.h>

#include "hc_control.h"
#include "hc_sim_session.h"

struct harness_proc;

/* Called on the reader thread with each datagram (NUL-terminated) the process sent to its
 * notify socket, after the counts are updated. */
typedef void (*harness_notify_fn)(struct harness_proc *p, const char *msg, void *user);

struct harness_proc {
	struct hc_proc proc; /* proc.pid: 0 when not running; proc.status once reaped */
	char name[32];
	char log[256]; /* stdout and stderr are appended here ("": inherited) */
	char notify_path[108];
	int notify_fd; /* its notify socket when notify_path is set */
	/* what came over the notify socket, over every start of the process */
	atomic_int ready, stopping, watchdog, messages;
	int ready_at_start; /* ready when harness_start last ran */
	harness_notify_fn on_notify;
	void *user;
};

/* CLOCK_MONOTONIC in seconds (src/hc_clock.h). Any thread. */
double harness_now_s(void);

/* The program "headcal" or "headcald" as ctest names it (HEADCAL_BIN, HEADCALD_BIN: the
 * targets' files, wherever the build puts them). */
const char *harness_bin(const char *name);

/* The whole file, NUL-terminated (free it); its length in len when not NULL. */
char *harness_slurp(const char *path, size_t *len);

/* Run cmd (a CLI subcommand, src/cli/hc_cli.h) on the argc arguments that follow, getopt
 * started afresh, with stdout and stderr captured in dir/out and dir/err: what it returned,
 * and what it wrote in *out and *err (free them). */
int harness_capture(const char *dir, int (*cmd)(int, char **), char **out, char **err, int argc,
		    ...);

/* Prepare p (zeroed first) for a process called name: its log is dir/name.log and, with
 * notify, its notify socket dir/name.notify, bound now and drained from now on by the reader
 * thread (started on first use). on_notify and user are set afterwards, before the start. */
void harness_open(struct harness_proc *p, const char *dir, const char *name, int notify);

/* Take p from the reader and close its socket (stop the process first). Accepts a p that
 * harness_open never saw, when zeroed. */
void harness_close(struct harness_proc *p);

/* Start argv[0] (a path) with argv: output to p->log, NOTIFY_SOCKET to p's notify socket (or
 * unset), then env: "NAME=value" sets, "NAME" unsets (NULL-terminated; NULL: none); where it
 * sets WATCHDOG_USEC, WATCHDOG_PID becomes the child's PID, as systemd gives both. The child
 * dies with the test (SIGKILL), so a failed test leaves nothing running. */
void harness_start(struct harness_proc *p, char *const argv[], const char *const env[]);

/* Wait until the process started last said READY=1: 1; 0 on timeout or when it exited. */
int harness_wait_ready(struct harness_proc *p, double timeout_s);

/* Wait until the process said STOPPING=1: 1, also when it exited after that; 0 on timeout or
 * when it exited without. */
int harness_wait_stopping(struct harness_proc *p, double timeout_s);

/* Wait until it exits: 1 (status in p->proc.status), 0 on timeout. */
int harness_wait_exit(struct harness_proc *p, double timeout_s);

/* Has it exited? 1 (status in p->proc.status), 0 while running. Non-blocking. */
int harness_reap(struct harness_proc *p);

/* SIGTERM by PID, wait up to timeout_s, then SIGKILL: its exit status (0..255), 128 + signal
 * when a signal ended it, -1 when it was never started (hc_proc_stop). */
int harness_stop(struct harness_proc *p, double timeout_s);

/* Run argv to its end with its output appended to log (NULL: inherited) and NOTIFY_SOCKET
 * unset: its exit status, -1 when a signal ended it or it was killed after timeout_s. */
int harness_run(char *const argv[], const char *log, double timeout_s);

/* Remove dir and everything below it (nftw, no shell), unless HEADCAL_KEEP is set:
 * then say on stderr that it was kept. */
void harness_remove_dir(const char *dir);

/* ---- sessions: the simulated cell and the daemon together (hc_session) ---- */

/* hc_session_start on the source tree's examples/cell.conf in a new directory
 * /tmp/<name>-XXXXXX (its path in work when work is not NULL), the overrides a then b (na + nb
 * at most 64), the programs HEADCAL_BIN and HEADCALD_BIN, ready_timeout_ms as in
 * hc_session_opts. Asserts that it started. */
struct hc_session *harness_session(const char *name, const struct hc_cfg_override *a, int na,
				   const struct hc_cfg_override *b, int nb, int ready_timeout_ms,
				   char *work, size_t len);
/* The same on another of the source tree's examples (example: "arm6-cell.conf"). */
struct hc_session *harness_session_of(const char *example, const char *name,
				      const struct hc_cfg_override *a, int na,
				      const struct hc_cfg_override *b, int nb, int ready_timeout_ms,
				      char *work, size_t len);

/* ---- the daemon's trusted control (docs/security.md) ---- */

/* Rewrite the config at conf in place (hc_cfg_rewrite) with what a test's daemon and sim need
 * since only the control socket takes commands and the controller link is signed: a new link
 * key dir/link.key (mode 0600: the test's own) as [motion] key_file, [daemon]
 * control_socket = dir/control and [daemon] operator_group = the test's own gid, so that the
 * test may connect. The socket's path goes to control (len bytes) when not NULL. */
void harness_trust(const char *conf, const char *dir, char *control, size_t len);

/* One request line (without its newline) on the daemon's control socket at path, the
 * connection then closed: 1 accepted, 0 rejected, the answer's message in msg and its
 * request id (the daemon's; 0 when it gave none) in *id when not NULL. Asserts that the
 * daemon answered within 10 s. */
int harness_control_line(const char *path, const char *line, char *msg, size_t len, int64_t *id);

/* The same for a request as headcal start, abort and confirm send it (hc_control.h). */
int harness_control(const char *path, const struct hc_control_request *q, char *msg, size_t len,
		    int64_t *id);

/* The daemon's side of the controller link (hc_link.h), for a test that sends move requests
 * to a controller itself (an operator's jogs, a relay): the key, a session of its own, the
 * controller's nonce as last heard and its own seq. */
struct harness_link {
	struct hc_link_key key;
	struct hc_link_daemon d;
	int64_t seq; /* of the last request sent */
	uint8_t tag[HC_LINK_TAG_LEN];
};

/* Load the key at key_file and draw a session for robot. Asserts. */
void harness_link_open(struct harness_link *l, const char *key_file, const char *robot);

/* A status from the controller, checked against the request seq outstanding (0: none): its
 * verdict; an authenticated one (announcements too) teaches the controller's nonce. */
enum hc_link_verdict harness_link_heard(struct harness_link *l, const headcal_move_status_t *m,
					int64_t outstanding);

/* Give m the next seq, the session and the nonce, and sign it (with l->tag, kept until the
 * next call): its seq, or 0 when no controller has announced its nonce yet (nothing done). */
int64_t harness_link_sign(struct harness_link *l, headcal_move_request_t *m);

/* The number at o.a (o.a.b when b is not NULL), NAN when missing. */
double harness_json_num(json_object *o, const char *a, const char *b);

/* The string at o.key, "" when missing. */
const char *harness_json_str(json_object *o, const char *key);

#endif
