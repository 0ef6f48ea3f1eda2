/* The operator's control socket: a Unix stream socket (mode 0660, the operator group) on which
 * headcald takes start, abort and confirm, one command per connection, and answers on the same
 * connection: the answer, then (for a followed start) the cycle's progress and its end. The
 * kernel names the peer (SO_PEERCRED, SO_PEERGROUPS), so the daemon knows who asked, and no
 * datagram from the network or a recorded log can reach it.
 *
 * The protocol is JSON, one object per line (at most HC_CONTROL_LINE_MAX bytes):
 *   client:  {"command":"start","axes":["x","y"],"repeats":2,"mode":"hold","follow":true}
 *            {"command":"abort"}   {"command":"confirm"}
 *            {"command":"verify","axes":["x"],"repeats":1,"tolerance_um":5,"follow":true}
 *   daemon:  {"answer":"accepted","message":"accepted: ...","request_id":N}
 *            {"answer":"rejected","message":"rejected: ..."}
 *            {"status":{"state":"moving","step":3,"num_steps":20,"progress":0.15,
 *                       "message":"..."}}            (followed starts, on every change)
 *            {"end":"done","result":"ID"}  or  {"end":"fault","fault":"MOTION","message":"..."}
 *            a check's end also carries "verify":{"reference":"ID","passed":true,
 *            "sigma_k":3.37,"false_alarm_rate":0.003 (the default tolerance only),
 *            "quantities":[{"name":"tx","difference_m":..,"tolerance_m":..,"within":true}]}
 * headcald gives a connection 2 s to send its request line and keeps its last free slot for an
 * abort; it answers "too many connections" otherwise (docs/security.md). docs/daemon.md
 * describes the rest. The codecs are pure and allocate only through json-c; the socket
 * functions are init only (listen) or non-blocking (accept, peer). */
#ifndef HC_CONTROL_H
#define HC_CONTROL_H

#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

#include <headcal/hc_error.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_CONTROL_LINE_MAX 4096
#define HC_CONTROL_NAME_MAX 64

enum hc_control_command {
	HC_CONTROL_START = 1,
	HC_CONTROL_ABORT = 2,
	HC_CONTROL_CONFIRM = 3,
	HC_CONTROL_VERIFY = 4, /* a short check of the last full calibration (a start's keys
				* but mode, and tolerance_um) */
};

/* The modes and axes as the command carries them: the values of lcmtypes/command_t.lcm. */
struct hc_control_request {
	enum hc_control_command command;
	int repeats;	     /* 0: the configured default */
	int mode;	     /* 0 default, 1 hold, 2 reapproach (command_t's MODE_*) */
	int n_axes;	     /* 0: the configured axes */
	int axes[2];	     /* 0 x, 1 y (command_t's AXIS_*) */
	int follow;	     /* a start: stream its progress and end on this connection */
	double tolerance_um; /* verify: what a difference may be; 0: the configured */
};

/* Parse one request line (without its newline). 0, or -EINVAL with why saying what is wrong
 * (not JSON, an unknown key, a value of the wrong type or out of range). Strict: every key is
 * known and checked here, so the daemon sees only well-formed requests. Any thread. */
int hc_control_parse_request(const char *line, size_t len, struct hc_control_request *out,
			     char *why, size_t whylen);

/* The request as one line with its newline, NUL-terminated. Bytes written (without the NUL),
 * or -ENOSPC. Any thread. */
int hc_control_format_request(const struct hc_control_request *r, char *buf, size_t len);

/* Who is on the other end of a connected socket. */
struct hc_control_peer {
	pid_t pid;
	uid_t uid;
	gid_t gid;
	char user[HC_CONTROL_NAME_MAX]; /* the uid as a number (hc_control_user_name names it) */
	int in_group; /* uid 0, or the operator group is its gid or one of its groups */
};

/* The peer of fd, and whether it belongs to group gid, from the kernel alone (SO_PEERCRED,
 * SO_PEERGROUPS): no name service is asked, so it never blocks. 0 or a negative errno. */
int hc_control_peer(int fd, gid_t gid, struct hc_control_peer *out);

/* Whether a connection's peer may use the socket: rc is what hc_control_peer returned for it
 * and peer what it filled in (peer->user named by the caller). 1 admitted; 0 refused, with the
 * answer to send in why ("rejected: ..."): a peer the kernel could not name (rc < 0) is
 * refused as such, not as the uid 0 its zeroed peer holds. Any thread. */
int hc_control_admit(int rc, const struct hc_control_peer *peer, const char *group, char *why,
		     size_t len);

/* The name of uid (getpwuid_r), or its number when it has none. May block for as long as the
 * name service takes (LDAP, sssd): not on an event loop. Any thread. */
void hc_control_user_name(uid_t uid, char *name, size_t len);

/* The gid of a group name (numeric allowed). 0, or -ENOENT with err naming the group. */
int hc_control_group(const char *name, gid_t *gid, struct hc_error *err);

/* Create the listening socket at path: a stale socket there is replaced (anything else is
 * refused), mode 0660, group gid (the caller must be root or a member), non-blocking,
 * close-on-exec. The fd, or a negative errno with err naming the path and the call. Init only. */
int hc_control_listen(const char *path, gid_t gid, struct hc_error *err);

/* Connect to the socket at path (blocking, close-on-exec). The fd, or a negative errno
 * (-EACCES / -EPERM: not allowed; -ENOENT / -ECONNREFUSED: no daemon there). */
int hc_control_connect(const char *path);

/* Send a request and read the first answer line into answer (without the newline). 1 accepted,
 * 0 rejected, or a negative errno (-ETIMEDOUT after timeout_ms, -EPROTO on a garbled answer);
 * message gets the answer's text, *request_id its id (when not NULL). The connection stays open
 * for the progress of a followed start. */
int hc_control_ask(int fd, const struct hc_control_request *r, int timeout_ms, char *message,
		   size_t mlen, int64_t *request_id);

/* Read the next line (progress or end) of a followed start, waiting up to timeout_ms. Bytes
 * read (the line without its newline, NUL-terminated), 0 at the end of the connection, or a
 * negative errno (-ETIMEDOUT, -EMSGSIZE for a line longer than len). */
int hc_control_read_line(int fd, char *line, size_t len, int timeout_ms);

#ifdef __cplusplus
}
#endif
#endif
