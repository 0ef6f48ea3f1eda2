/* Test helpers: start a peer process with its output on a pipe, wait for its ready line (never
 * a fixed sleep), stop it by PID; run a command to completion and capture what it prints;
 * a socat pty pair for RTU. */
#ifndef TESTS_MODBUS_PEER_H
#define TESTS_MODBUS_PEER_H

#include <stddef.h>
#include <sys/types.h>

struct peer {
	pid_t pid;
	int fd; /* read end of the child's stdout+stderr */
	char buf[8192];
	size_t len;
};

/* Fork and exec argv with stdout and stderr on a pipe. 0 or -errno. */
int peer_start(struct peer *p, char *const argv[]);

/* Read the peer's output until a line contains needle; copy that line to line. 0, -ETIMEDOUT,
 * or -EPIPE when the peer exited first (its output is then in p->buf). */
int peer_wait_line(struct peer *p, const char *needle, char *line, size_t n, int timeout_ms);

/* SIGKILL (hard = 1, a device that vanishes) or SIGTERM, then reap. Accepts pid 0. */
void peer_stop(struct peer *p, int hard);

/* Run argv to completion (killed after timeout_ms), stdout+stderr into out. Exit status, or
 * -errno. */
int run_capture(char *const argv[], char *out, size_t n, int timeout_ms);

/* A pty pair from socat -d -d: its two device names once it is in its transfer loop. */
struct ptypair {
	struct peer socat;
	char a[64], b[64];
};

int ptypair_start(struct ptypair *pp);
void ptypair_stop(struct ptypair *pp);

/* The folder holding the test's scripts (HEADCAL_SOURCE_DIR/tests/modbus). */
const char *peer_script_dir(void);

#include "hc_modbus.h"

/* Parse a [modbus]/[sensor] config given as text. 0 or the parse error. */
int cfg_from_text(const char *text, struct hc_sensors_cfg *cfg, struct hc_error *err);

/* Submit one request and wait for its result (10 s at most). 0, or -errno / -ETIMEDOUT. */
int mb_run(struct hc_modbus *m, int sensor, enum hc_modbus_op op, int samples,
	   struct hc_modbus_result *res);

/* Run mbpoll with args (NULL-terminated, after "mbpoll") and read the value it prints for
 * reference ref ("[ref]: value"). 0 or -1 (out has mbpoll's output). */
int mbpoll_value(const char *const args[], int ref, double *value, char *out, size_t n);
#endif
