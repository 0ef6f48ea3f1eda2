/* The authenticated robot-controller link: keys, HMAC-SHA256 tags over the messages' LCM
 * encoding, and the freshness rules of each side (docs/security.md). */
#include <headcal/hc_link.h>

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <sys/xattr.h>
#include <unistd.h>

#include <sodium.h>

/* A request or status of the configured robot encodes into well under this; a larger one is
 * refused rather than signed or checked through an allocation. */
#define LINK_MSG_MAX 4096

int hc_link_random(int64_t *out)
{
	uint64_t v = 0;

	while (v == 0) {
		ssize_t n = getrandom(&v, sizeof(v), 0);
		if (n < 0 && errno != EINTR)
			return -errno;
	}
	v &= 0x7fffffffffffffffULL; /* positive: readable in logs and in every language */
	*out = v ? (int64_t)v : 1;
	return 0;
}

static void hex_of(const uint8_t *b, size_t n, char *out)
{
	static const char digits[] = "0123456789abcdef";
	size_t i;

	for (i = 0; i < n; i++) {
		out[2 * i] = digits[b[i] >> 4];
		out[2 * i + 1] = digits[b[i] & 15];
	}
	out[2 * n] = '\0';
}

int hc_link_key_create_for(const char *path, gid_t group, struct hc_error *err)
{
	uint8_t k[HC_LINK_KEY_LEN];
	char text[2 * HC_LINK_KEY_LEN + 2];
	mode_t mode = group == (gid_t)-1 ? 0600 : 0640;
	size_t len;
	int fd, rc = 0, chown_failed = 0;

	if (getrandom(k, sizeof(k), 0) != (ssize_t)sizeof(k))
		return hc_error_set(err, errno ? -errno : -EIO, "%s: getrandom: %s", path,
				    strerror(errno ? errno : EIO));
	hex_of(k, sizeof(k), text);
	len = strlen(text);
	text[len++] = '\n';
	fd = open(path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
	if (fd < 0) {
		rc = -errno;
		sodium_memzero(k, sizeof(k));
		sodium_memzero(text, sizeof(text));
		return hc_error_set(
		    err, rc, "%s: cannot create the key file: %s%s", path, strerror(-rc),
		    rc == -EEXIST ? " (a key is never overwritten: remove it first)" : "");
	}
	/* created for the owner alone (0600, or less under the umask); its group and mode are
	 * set before the key is in it, whatever the umask, and an ACL inherited from the
	 * directory's default ACL is dropped (the loader refuses a key that carries one) */
	if (group != (gid_t)-1 && fchown(fd, (uid_t)-1, group) < 0) {
		rc = -errno;
		chown_failed = 1;
	} else if ((fremovexattr(fd, "system.posix_acl_access") < 0 && errno != ENODATA &&
		    errno != ENOTSUP) ||
		   fchmod(fd, mode) < 0 || write(fd, text, len) != (ssize_t)len || fsync(fd) < 0) {
		rc = -(errno ? errno : EIO);
	}
	if (close(fd) < 0 && !rc)
		rc = -errno;
	sodium_memzero(k, sizeof(k));
	sodium_memzero(text, sizeof(text));
	if (rc) {
		unlink(path);
		if (chown_failed)
			return hc_error_set(err, rc, "%s: cannot give the key file to group %u: %s",
					    path, (unsigned)group, strerror(-rc));
		return hc_error_set(err, rc, "%s: cannot write the key file: %s", path,
				    strerror(-rc));
	}
	return 0;
}

int hc_link_key_create(const char *path, struct hc_error *err)
{
	return hc_link_key_create_for(path, (gid_t)-1, err);
}

static int hexval(int c)
{
	if (c >= '0' && c <= '9')
		return c - '0';
	if (c >= 'a' && c <= 'f')
		return c - 'a' + 10;
	if (c >= 'A' && c <= 'F')
		return c - 'A' + 10;
	return -1;
}

/* Who may read the key: refused unless only the daemon's user (or root, who owns it) and a
 * group no operator is in can. The checks are on the open file (fstat), so the file checked is
 * the file read. 0, or -EPERM with err saying what to run. */
static int key_file_private(const char *path, const struct stat *st, gid_t operator_gid,
			    struct hc_error *err)
{
	unsigned mode = (unsigned)(st->st_mode & 07777);
	uid_t me = geteuid();

	if (!S_ISREG(st->st_mode))
		return hc_error_set(err, -EPERM,
				    "%s: the key file is not a regular file: make one with sudo "
				    "headcal keygen FILE and name it in [motion] key_file",
				    path);
	if (st->st_uid != 0 && st->st_uid != me)
		return hc_error_set(err, -EPERM,
				    "%s: the key file belongs to uid %u, neither root nor the "
				    "daemon's user (uid %u), who could rewrite it: sudo chown root "
				    "%s",
				    path, (unsigned)st->st_uid, (unsigned)me, path);
	if (mode & 0007)
		return hc_error_set(err, -EPERM,
				    "%s: the key file is open to other users (mode %04o): sudo "
				    "chmod o-rwx %s, or make a new one with headcal keygen",
				    path, mode, path);
	if (mode & 0020)
		return hc_error_set(
		    err, -EPERM,
		    "%s: the key file is writable by its group %u (mode %04o): sudo "
		    "chmod g-w %s",
		    path, (unsigned)st->st_gid, mode, path);
	if (operator_gid != (gid_t)-1 && st->st_gid == operator_gid && (mode & 0040))
		return hc_error_set(err, -EPERM,
				    "%s: the key file is readable by the operator group %u (mode "
				    "%04o): every operator could sign moves of their own. Give it "
				    "to the daemon's own group: sudo chgrp " HC_LINK_KEY_GROUP
				    " %s (or sudo chmod g-r %s where the daemon's user owns it)",
				    path, (unsigned)operator_gid, mode, path, path);
	return 0;
}

/* A POSIX ACL (setfacl -m u:alice:r) gives readers the mode bits do not show: a key that
 * carries one is refused whatever it grants (the key needs none). Checked on the open fd like
 * the mode; ENODATA (no ACL) and ENOTSUP (a file system without ACLs) are the two ways of
 * having none. 0, or a negative errno with err saying what to run. */
static int key_file_no_acl(const char *path, int fd, struct hc_error *err)
{
	if (fgetxattr(fd, "system.posix_acl_access", NULL, 0) >= 0)
		return hc_error_set(err, -EPERM,
				    "%s: the key file carries a POSIX ACL, so its mode does not "
				    "tell who may read it: sudo setfacl -b %s",
				    path, path);
	if (errno == ENODATA || errno == ENOTSUP)
		return 0;
	return hc_error_set(err, -errno, "%s: cannot read the key file's ACL: %s", path,
			    strerror(errno));
}

int hc_link_key_load_for(const char *path, gid_t operator_gid, struct hc_link_key *key,
			 struct hc_error *err)
{
	char buf[256];
	struct stat st;
	ssize_t n;
	size_t i, digits = 0;
	int fd, hi = -1, rc;

	/* O_NONBLOCK: a FIFO put in its place must not hang the daemon's start */
	fd = open(path, O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
	if (fd < 0)
		return hc_error_set(err, -errno, "%s: cannot open the key file: %s", path,
				    strerror(errno));
	if (fstat(fd, &st) < 0) {
		rc = -errno;
		close(fd);
		return hc_error_set(err, rc, "%s: cannot stat the key file: %s", path,
				    strerror(-rc));
	}
	rc = key_file_private(path, &st, operator_gid, err);
	if (rc == 0)
		rc = key_file_no_acl(path, fd, err);
	if (rc < 0) {
		close(fd);
		return rc;
	}
	n = read(fd, buf, sizeof(buf));
	close(fd);
	if (n < 0)
		return hc_error_set(err, -errno, "%s: cannot read the key file: %s", path,
				    strerror(errno));
	for (i = 0; i < (size_t)n; i++) {
		int v = hexval((unsigned char)buf[i]);
		if (v < 0) {
			if (buf[i] == ' ' || buf[i] == '\t' || buf[i] == '\n' || buf[i] == '\r')
				continue;
			break;
		}
		if (digits >= 2 * HC_LINK_KEY_LEN) {
			digits++;
			break;
		}
		if (hi < 0) {
			hi = v;
		} else {
			key->k[digits / 2] = (uint8_t)(hi << 4 | v);
			hi = -1;
		}
		digits++;
	}
	sodium_memzero(buf, sizeof(buf));
	if (i < (size_t)n || digits != 2 * HC_LINK_KEY_LEN) {
		sodium_memzero(key, sizeof(*key));
		return hc_error_set(err, -EINVAL,
				    "%s: not a headcal key: want 64 hexadecimal digits (headcal "
				    "keygen writes one)",
				    path);
	}
	return 0;
}

int hc_link_key_load(const char *path, struct hc_link_key *key, struct hc_error *err)
{
	return hc_link_key_load_for(path, (gid_t)-1, key, err);
}

/* HMAC-SHA256(key, context || encoding of the message without its tag). */
#define LINK_TAG(T)                                                                                \
	static int tag_##T(const struct hc_link_key *key, const headcal_##T *m0, uint8_t *out)     \
	{                                                                                          \
		headcal_##T m = *m0;                                                               \
		uint8_t buf[LINK_MSG_MAX];                                                         \
		crypto_auth_hmacsha256_state st;                                                   \
		int n;                                                                             \
                                                                                                   \
		m.tag_len = 0;                                                                     \
		m.tag = NULL;                                                                      \
		if (headcal_##T##_encoded_size(&m) > LINK_MSG_MAX)                                 \
			return -EMSGSIZE;                                                          \
		n = headcal_##T##_encode(buf, 0, LINK_MSG_MAX, &m);                                \
		if (n < 0)                                                                         \
			return -EMSGSIZE;                                                          \
		crypto_auth_hmacsha256_init(&st, key->k, HC_LINK_KEY_LEN);                         \
		crypto_auth_hmacsha256_update(&st, (const uint8_t *)HC_LINK_CONTEXT,               \
					      strlen(HC_LINK_CONTEXT));                            \
		crypto_auth_hmacsha256_update(&st, buf, (unsigned long long)n);                    \
		crypto_auth_hmacsha256_final(&st, out);                                            \
		sodium_memzero(&st, sizeof(st));                                                   \
		return 0;                                                                          \
	}

LINK_TAG(move_request_t)
LINK_TAG(move_status_t)

int hc_link_sign_request(const struct hc_link_key *key, headcal_move_request_t *m, uint8_t *buf)
{
	int rc = tag_move_request_t(key, m, buf);

	if (rc < 0)
		return rc;
	m->tag_len = HC_LINK_TAG_LEN;
	m->tag = buf;
	return 0;
}

int hc_link_sign_status(const struct hc_link_key *key, headcal_move_status_t *m, uint8_t *buf)
{
	int rc = tag_move_status_t(key, m, buf);

	if (rc < 0)
		return rc;
	m->tag_len = HC_LINK_TAG_LEN;
	m->tag = buf;
	return 0;
}

int hc_link_verify_request(const struct hc_link_key *key, const headcal_move_request_t *m)
{
	uint8_t t[HC_LINK_TAG_LEN];

	if (m->tag_len != HC_LINK_TAG_LEN || !m->tag || tag_move_request_t(key, m, t) < 0)
		return -EBADMSG;
	return crypto_verify_32(t, m->tag) == 0 ? 0 : -EBADMSG;
}

int hc_link_verify_status(const struct hc_link_key *key, const headcal_move_status_t *m)
{
	uint8_t t[HC_LINK_TAG_LEN];

	if (m->tag_len != HC_LINK_TAG_LEN || !m->tag || tag_move_status_t(key, m, t) < 0)
		return -EBADMSG;
	return crypto_verify_32(t, m->tag) == 0 ? 0 : -EBADMSG;
}

const char *hc_link_verdict_name(enum hc_link_verdict v)
{
	static const char *const names[HC_LINK_VERDICTS] = {
	    [HC_LINK_OK] = "ok",
	    [HC_LINK_BAD_TAG] = "bad tag",
	    [HC_LINK_OTHER_SESSION] = "other session",
	    [HC_LINK_STALE_NONCE] = "stale nonce",
	    [HC_LINK_OLD_SEQ] = "old seq",
	    [HC_LINK_FUTURE_SEQ] = "future seq",
	    [HC_LINK_OTHER_ROBOT] = "other robot",
	};
	return (unsigned)v < HC_LINK_VERDICTS ? names[v] : "?";
}

static int set_robot(char *dst, const char *robot)
{
	size_t n = robot ? strlen(robot) : 0;

	if (n >= HC_LINK_ROBOT_MAX)
		return -ENAMETOOLONG;
	memcpy(dst, robot ? robot : "", n + 1);
	return 0;
}

static int same_robot(const char *ours, const char *theirs)
{
	return theirs && !strcmp(ours, theirs);
}

int hc_link_daemon_init(struct hc_link_daemon *d, const char *robot)
{
	memset(d, 0, sizeof(*d));
	if (set_robot(d->robot, robot) < 0)
		return -ENAMETOOLONG;
	return hc_link_random(&d->session);
}

enum hc_link_verdict hc_link_daemon_check(struct hc_link_daemon *d, const struct hc_link_key *key,
					  const headcal_move_status_t *m, int64_t outstanding)
{
	if (!same_robot(d->robot, m->robot))
		return HC_LINK_OTHER_ROBOT;
	if (hc_link_verify_status(key, m) < 0)
		return HC_LINK_BAD_TAG;
	if (m->status == HEADCAL_MOVE_STATUS_T_IDLE && m->seq == 0) {
		/* Once the controller follows us, an announcement of another session teaches
		 * nothing. Any announcement teaches only when it is newer, by the controller's own
		 * signed time, than every status taken: a replayed one is older than the genuine
		 * one heard before it, so it cannot put a stale nonce over a fresh one (the
		 * controller draws a new nonce while it idles, and names the session it follows).
		 */
		if (d->followed && m->session != d->session)
			return HC_LINK_OTHER_SESSION;
		if (m->utime <= d->newest_utime)
			return HC_LINK_OLD_SEQ;
		d->newest_utime = m->utime;
		if (m->nonce)
			d->peer_nonce = m->nonce;
		return HC_LINK_OK;
	}
	if (m->session != d->session)
		return HC_LINK_OTHER_SESSION;
	if (outstanding == 0 || m->seq < outstanding)
		return HC_LINK_OLD_SEQ; /* nothing is in flight but what was answered */
	if (m->seq > outstanding)
		return HC_LINK_FUTURE_SEQ;
	/* the answer to a request in flight; it teaches its nonce only when it is not older than
	 * the newest status taken (a replayed answer to a superseded move is) */
	if (m->nonce && m->utime >= d->newest_utime)
		d->peer_nonce =
		    m->nonce; /* 0 is never drawn: a status that says 0 teaches nothing */
	if (m->utime > d->newest_utime)
		d->newest_utime = m->utime;
	d->followed = 1;
	return HC_LINK_OK;
}

void hc_link_daemon_relearn(struct hc_link_daemon *d)
{
	/* a restarted controller's clock may be behind the old one's: the next announcement is
	 * taken whatever its time (a replay taken first is put right by the genuine one after it,
	 * which is newer) */
	d->followed = 0;
	d->newest_utime = 0;
}

void hc_link_daemon_stamp(const struct hc_link_daemon *d, headcal_move_request_t *m)
{
	m->session = d->session;
	m->nonce = d->peer_nonce;
}

int hc_link_ctrl_init(struct hc_link_ctrl *c, const char *robot)
{
	memset(c, 0, sizeof(*c));
	if (set_robot(c->robot, robot) < 0)
		return -ENAMETOOLONG;
	return hc_link_random(&c->nonce);
}

enum hc_link_verdict hc_link_ctrl_check(struct hc_link_ctrl *c, const struct hc_link_key *key,
					const headcal_move_request_t *m)
{
	int64_t fresh;

	if (!same_robot(c->robot, m->robot))
		return HC_LINK_OTHER_ROBOT;
	if (hc_link_verify_request(key, m) < 0)
		return HC_LINK_BAD_TAG;
	if (m->session == c->session && c->session != 0) {
		/* a stop of the session we follow is taken whatever nonce it carries */
		if (!hc_link_is_stop(m) && (m->nonce != c->nonce || c->nonce == 0))
			return HC_LINK_STALE_NONCE;
		if (m->seq <= c->last_seq)
			return HC_LINK_OLD_SEQ;
		c->last_seq = m->seq;
		return HC_LINK_OK;
	}
	if (m->nonce != c->nonce || c->nonce == 0)
		return HC_LINK_STALE_NONCE;
	if (m->seq <= 0)
		return HC_LINK_OLD_SEQ;
	/* a new daemon session: follow it, and leave nothing of the old one replayable */
	if (hc_link_random(&fresh) < 0)
		return HC_LINK_STALE_NONCE; /* no randomness: refuse rather than reuse */
	c->session = m->session;
	c->last_seq = m->seq;
	c->nonce = fresh;
	return HC_LINK_OK;
}

int hc_link_ctrl_idle(struct hc_link_ctrl *c)
{
	int rc = hc_link_random(&c->nonce);

	if (rc < 0)
		c->nonce = 0; /* never the old one */
	return rc;
}

void hc_link_ctrl_stamp(const struct hc_link_ctrl *c, headcal_move_status_t *m)
{
	m->session = c->session;
	m->nonce = c->nonce;
}
