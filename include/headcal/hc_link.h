/* The authenticated link between headcald and the robot controller: move requests and move
 * status carry an HMAC-SHA256 tag under a key both sides hold, the daemon's session and the
 * controller's nonce, so that neither side acts on a message that another sender forged or that
 * was recorded earlier (docs/security.md specifies the signed bytes and gives a test vector).
 *
 * The kit for people who write a bridge to a real controller: load the key, sign what you send,
 * and check what you receive with the freshness rules of your side (struct hc_link_ctrl for a
 * controller, struct hc_link_daemon for the daemon). The same functions are in Python
 * (headcal.link, package python3-headcal-lcmtypes).
 *
 * Context: the key functions are init only; signing and checking are any thread, allocation
 * free (libsodium's HMAC-SHA256 on a stack state). */
#ifndef HC_LINK_H
#define HC_LINK_H

#include <stdint.h>
#include <sys/types.h>

#include <headcal/hc_error.h>

#include <lcmtypes/headcal_move_request_t.h>
#include <lcmtypes/headcal_move_status_t.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_LINK_KEY_LEN 32
#define HC_LINK_TAG_LEN 32
/* What the tag covers starts with this (no NUL), then the message's LCM encoding with
 * tag_len = 0. */
#define HC_LINK_CONTEXT "headcal-link-1"

struct hc_link_key {
	uint8_t k[HC_LINK_KEY_LEN];
};

/* The group the package gives the daemon, and that no person is put in (systemd/headcal.sysusers):
 * the key's group, apart from the operators' group that may use the control socket. */
#define HC_LINK_KEY_GROUP "headcald"

/* Write a new random key to path: 64 hex digits and a newline, never over an existing file.
 * With group (gid_t)-1 the file is the owner's alone (mode 0600); otherwise it is given to group
 * (mode 0640), and it is not written when it cannot be (the caller's choice what to do then).
 * An ACL the new file inherits from its directory's default ACL is removed.
 * 0, or a negative errno with err naming the path. Init only. */
int hc_link_key_create_for(const char *path, gid_t group, struct hc_error *err);
/* The same, mode 0600. */
int hc_link_key_create(const char *path, struct hc_error *err);

/* Read a key written by hc_link_key_create (or by hand: 64 hex digits, white space around
 * them allowed). Checked on the open file, refused (-EPERM, err saying what to run) when it is
 * not a regular file, belongs to anyone but root or the calling process's effective user, is
 * writable by its group, may be read or written by others (mode & 0007), carries a POSIX ACL
 * (the mode bits then do not tell who may read it), or, operator_gid not (gid_t)-1, is
 * readable by that group (the daemon's [daemon] operator_group: every operator could sign
 * moves of their own); -EINVAL when it is not exactly 32 bytes of hex. 0, or a
 * negative errno with err naming the path. Init only. */
int hc_link_key_load_for(const char *path, gid_t operator_gid, struct hc_link_key *key,
			 struct hc_error *err);
/* The same without an operator group (a controller's bridge, which has none). */
int hc_link_key_load(const char *path, struct hc_link_key *key, struct hc_error *err);

/* A random non-zero 64-bit value (getrandom): sessions and nonces. 0 or a negative errno. */
int hc_link_random(int64_t *out);

/* Sign m in place: tag_len = 32 and tag = buf (the caller's 32 bytes, kept while m is used).
 * 0, or -EMSGSIZE when m does not encode (an array count out of range). Any thread. */
int hc_link_sign_request(const struct hc_link_key *key, headcal_move_request_t *m, uint8_t *buf);
int hc_link_sign_status(const struct hc_link_key *key, headcal_move_status_t *m, uint8_t *buf);

/* 0 when m carries a valid tag under key; -EBADMSG otherwise (no tag, a wrong one).
 * Constant-time in the tag. Any thread. */
int hc_link_verify_request(const struct hc_link_key *key, const headcal_move_request_t *m);
int hc_link_verify_status(const struct hc_link_key *key, const headcal_move_status_t *m);

/* A controller idle this long draws a new nonce (hc_link_ctrl_idle) before it announces again,
 * so that a request recorded but never delivered is refused after it even when no daemon is
 * left to stop the session (docs/security.md). */
#define HC_LINK_IDLE_RENEW_MS 10000

/* A stop: a request with no joints (num_joints == 0). It cannot move the robot; the
 * controller takes one of the session it follows whatever nonce it carries. The same test in
 * the kit, the simulated controller and headcal.link. Any thread. */
static inline int hc_link_is_stop(const headcal_move_request_t *m)
{
	return m->num_joints == 0;
}

/* Why a message was dropped; the daemon and the simulated controller count each. */
enum hc_link_verdict {
	HC_LINK_OK = 0,
	HC_LINK_BAD_TAG,       /* no tag, or not under our key */
	HC_LINK_OTHER_SESSION, /* a status for another daemon session */
	HC_LINK_STALE_NONCE,   /* a request carrying another controller nonce than ours */
	HC_LINK_OLD_SEQ,       /* a seq already answered or done */
	HC_LINK_FUTURE_SEQ,    /* a status for a seq not yet sent */
	HC_LINK_OTHER_ROBOT,   /* a message naming another robot (a shared channel): ignore it */
	HC_LINK_VERDICTS
};
const char *hc_link_verdict_name(enum hc_link_verdict v);

#define HC_LINK_ROBOT_MAX 64 /* with its NUL; HC_NAME_MAX of hc_robot.h */

/* The daemon's side: its robot, its session (random per start) and the controller's nonce. */
struct hc_link_daemon {
	char robot[HC_LINK_ROBOT_MAX];
	int64_t session;
	int64_t peer_nonce;   /* 0: no authenticated status heard yet (do not send) */
	int followed;	      /* a status of our session was taken: the controller follows us */
	int64_t newest_utime; /* the controller's time in the newest status taken (0: none) */
};

/* Start a session for robot: a fresh random session, no peer nonce, not followed. 0, or a
 * negative errno (-ENAMETOOLONG: robot does not fit). Init only. */
int hc_link_daemon_init(struct hc_link_daemon *d, const char *robot);

/* Check a move status against the outstanding request seq (0: none outstanding). A status of
 * another robot is HC_LINK_OTHER_ROBOT (before the tag is checked: ignore it). Accepted: a
 * valid tag, d's session, and seq == outstanding; it teaches the nonce it carries, and that
 * the controller follows d's session. An announcement (status IDLE, seq 0) with a valid tag
 * teaches the nonce when its utime (the controller's signed time) is newer than that of every
 * status taken, else it is HC_LINK_OLD_SEQ: a replayed one is older than the genuine one heard
 * before it. Once the controller follows d's session (its answer to one of d's requests was
 * taken), an announcement of another session is HC_LINK_OTHER_SESSION; one of d's session
 * teaches the nonce the controller drew while idle. An answer teaches its nonce unless it is
 * older than the newest status taken. Any thread (one at a time per d). */
enum hc_link_verdict hc_link_daemon_check(struct hc_link_daemon *d, const struct hc_link_key *key,
					  const headcal_move_status_t *m, int64_t outstanding);

/* The controller seems to have lost d's session (it restarted: a request of d's went
 * unanswered for a while): the next announcement teaches its nonce again, whatever session
 * it names and whatever its time. Any thread (one at a time per d). */
void hc_link_daemon_relearn(struct hc_link_daemon *d);

/* Fill a request's session and nonce from d before signing it. */
void hc_link_daemon_stamp(const struct hc_link_daemon *d, headcal_move_request_t *m);

/* The controller's side: its robot, its nonce, the daemon session it follows and the last seq
 * taken. */
struct hc_link_ctrl {
	char robot[HC_LINK_ROBOT_MAX];
	int64_t nonce;
	int64_t session;  /* 0: none yet */
	int64_t last_seq; /* of that session */
};

/* A fresh random nonce for robot, no session. 0, or a negative errno (-ENAMETOOLONG). Init
 * only. */
int hc_link_ctrl_init(struct hc_link_ctrl *c, const char *robot);

/* Check a move request. A request of another robot is HC_LINK_OTHER_ROBOT (before the tag is
 * checked: ignore it). Accepted: a valid tag, and
 * - in the session the controller follows, a seq above the last one taken, and the current
 *   nonce; a stop (no joints) whatever nonce it carries: a stop cannot move the robot, and a
 *   nonce the daemon was taught by a replayed announcement must not keep it from stopping;
 * - of another session (the daemon started again), the current nonce and a seq above 0; the
 *   controller then follows that session and draws a new nonce, so no request of the session
 *   it left can be replayed.
 * On HC_LINK_OK, c is updated. Any thread (one at a time per c). */
enum hc_link_verdict hc_link_ctrl_check(struct hc_link_ctrl *c, const struct hc_link_key *key,
					const headcal_move_request_t *m);

/* The controller goes idle (a move done, a stop taken): draw a new nonce, which the status
 * saying so carries, so that a request recorded but never delivered is refused from now on.
 * 0, or a negative errno (the nonce is then 0 and takes nothing but stops, which a controller
 * without randomness should do). Any thread (one at a time per c). */
int hc_link_ctrl_idle(struct hc_link_ctrl *c);

/* Fill a status's session and nonce from c before signing it. */
void hc_link_ctrl_stamp(const struct hc_link_ctrl *c, headcal_move_status_t *m);

#ifdef __cplusplus
}
#endif
#endif
