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

/* The number at o.a (o.a.b when b is not NULL), NAN when missing. */
double harness_json_num(json_object *o, const char *a, const char *b);

/* The string at o.key, "" when missing. */
const char *harness_json_str(json_object *o, const char *key);

#endif
