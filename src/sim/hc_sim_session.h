/* Running the simulated cell and headcald together, for `headcal demo` and the end-to-end
 * tests: a private network namespace, child processes that say when they are ready
 * (src/sim/sim_proc.c), config rewriting, and a session that starts the cell and the daemon,
 * drives calibrations and compares them with the truth (src/sim/sim_session.c). Init only:
 * none of it is on a real-time path. */
#ifndef HC_SIM_SESSION_H
#define HC_SIM_SESSION_H

#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

#include <headcal/hc_config.h>
#include <headcal/hc_error.h>

#include "hc_sim.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- processes and the network, for the demo and the end-to-end tests ---- */

/* Move the calling process (single-threaded, before starting any thread) into a private user
 * and network namespace with lo up and a multicast route (224.0.0.0/4 dev lo), so LCM's udpm
 * works without touching the host's network: what `unshare -rn` plus two `ip` commands do.
 * 0 or a negative errno with err. Init only. */
int hc_sim_private_net(struct hc_error *err);

/* A child process started by hc_proc_start. */
struct hc_proc {
	pid_t pid;     /* 0 when not running */
	char name[32]; /* for messages */
	int ready_fd;  /* read end of its ready pipe or notify socket, -1 when none */
	int status;    /* wait status once reaped */
	char notify_path[108];
};

enum hc_proc_ready {
	HC_PROC_READY_NONE = 0,
	HC_PROC_READY_FD = 1,	  /* a pipe; "--ready-fd N" is appended to argv */
	HC_PROC_READY_NOTIFY = 2, /* an sd_notify socket in dir; NOTIFY_SOCKET is set for it */
};

/* Start argv[0] (a path) with argv, its stdout/stderr going to log_fd (-1: inherited), and a
 * ready channel of the given kind (dir: where the notify socket goes). 0 or a negative errno
 * with err. */
int hc_proc_start(struct hc_proc *p, const char *name, char *const argv[], int log_fd,
		  enum hc_proc_ready ready, const char *dir, struct hc_error *err);

/* Wait until the process says READY=1 (0), exits (-ECHILD, its status kept), or timeout_ms
 * passes (-ETIMEDOUT). Also returns when stop_fd (-1: none) becomes readable (-EINTR). */
int hc_proc_wait_ready(struct hc_proc *p, int timeout_ms, int stop_fd, struct hc_error *err);

/* Has it exited? 1 (status kept, pid cleared), 0 while running. Non-blocking. */
int hc_proc_reap(struct hc_proc *p);

/* SIGTERM by PID, wait up to timeout_ms, then SIGKILL. Returns its exit status (0..255), 128 +
 * signal when killed by one, or -1 when it was not running. Accepts a process never started. */
int hc_proc_stop(struct hc_proc *p, int timeout_ms);

/* The program `name` next to the running executable (the build tree), else in the given
 * installed directory: the path in out, or -ENOENT. */
int hc_proc_find(const char *name, const char *installed_dir, char *out, size_t len);

/* ---- a session: the simulated cell and the daemon, run together (demo, e2e tests) ---- */

/* One key to set in the derived config: "section", "key", "value" (NULL: remove the key). */
struct hc_cfg_override {
	const char *section, *key, *value;
};

/* Copy the config at src to dst, setting the given keys (a key present in its section is
 * replaced in place, a missing one added at the end of the section, a missing section
 * appended); everything else, comments included, is kept. 0 or a negative errno with err. */
int hc_cfg_rewrite(const char *src, const char *dst, const struct hc_cfg_override *ov, int n,
		   struct hc_error *err);

struct hc_session_opts {
	const char *config;    /* the cell's config */
	const char *workdir;   /* created when missing: derived config, CAN bus, truth, logs */
	const char *state_dir; /* NULL: workdir/state */
	const struct hc_cfg_override *overrides;
	int n_overrides;
	const char *headcal;  /* the headcal binary (NULL: found next to this one, or /usr/bin) */
	const char *headcald; /* NULL: next to headcal, or /usr/sbin */
	int ready_timeout_ms; /* 0: 60 s */
	int stop_fd;	      /* waits end early when readable (-1: none) */
};

struct hc_session;

/* Write the derived config, start the simulated cell and wait for its READY=1, start the
 * daemon and wait for its READY=1 (the encoders answer), join LCM. NULL with err (every
 * process it started is stopped again). Call from a single thread before starting others. */
struct hc_session *hc_session_start(const struct hc_session_opts *opts, struct hc_error *err);

/* Stop the daemon (SIGTERM, wait) and start it again on the same state, waiting for READY=1.
 * 0 or a negative errno with err. */
int hc_session_restart_daemon(struct hc_session *s, struct hc_error *err);

/* Stop every process it started, by PID, and close LCM. Accepts NULL. */
void hc_session_stop(struct hc_session *s);

const struct hc_config *hc_session_config(const struct hc_session *s);
const char *hc_session_path(const struct hc_session *s,
			    const char *what); /* "config", "truth", "state", "sim.log",
						* "headcald.log", "control" (the socket), "key" */
/* The truth the cell wrote. */
const struct hc_sim_truth *hc_session_truth(const struct hc_session *s);
/* The PID of the daemon (daemon 1) or of the simulated cell (0); 0 when not running. */
pid_t hc_session_pid(const struct hc_session *s, int daemon);

struct hc_session_progress {
	int state; /* cycle_status_t STATE_* */
	char state_name[32];
	double progress; /* 0..1 */
	char message[160];
	int waiting_confirm;
};
typedef void (*hc_session_progress_fn)(void *user, const struct hc_session_progress *p);

struct hc_session_run {
	unsigned axes;	   /* HC_AXIS_MASK bits; 0: both */
	int repeats;	   /* 0: the configured */
	int mode;	   /* enum hc_eval_mode, -1: the configured */
	int operator_jogs; /* manual motion: jog the robot to each target through its controller
			    * and confirm, as an operator would */
	double timeout_s;  /* 0: 600 */
	hc_session_progress_fn progress;
	void *user;
};

/* Start a calibration over LCM, follow it to its end and return the stored result (the JSON
 * object the daemon wrote; the caller puts it). NULL with err when it was rejected, faulted,
 * timed out or the daemon died. May run on its own thread (its own LCM instance). */
struct json_object *hc_session_calibrate(struct hc_session *s, const struct hc_session_run *run,
					 struct hc_error *err);

#ifdef __cplusplus
}
#endif
#endif
