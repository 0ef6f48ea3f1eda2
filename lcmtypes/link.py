"""The authenticated link between headcald and a robot controller, for bridges written in Python.

The same rules as the C kit (include/headcal/hc_link.h); docs/security.md specifies the signed
bytes and gives a test vector. A controller bridge holds a Controller and checks every
move_request_t with it, stamps and signs every move_status_t it publishes, and announces its
nonce while idle:

    import headcal, headcal.link as link
    key = link.load_key("/etc/headcal/link.key")
    ctrl = link.Controller("scara1")          # the robot's name in headcald's config
    verdict = ctrl.check(key, request)        # "ok", or why it is refused
    status = headcal.move_status_t(); ...; ctrl.stamp(status); link.sign(key, status)
    ctrl.idle()                               # on going idle (a move done, a stop taken)

Only the standard library (hmac, hashlib, secrets) is used besides the message types.
"""
import errno
import grp
import hashlib
import hmac
import os
import secrets
import stat

from headcal.move_request_t import move_request_t
from headcal.move_status_t import move_status_t

KEY_LEN = 32
TAG_LEN = 32
CONTEXT = b"headcal-link-1"
# A controller idle this long draws a new nonce before it announces again (hc_link.h:
# HC_LINK_IDLE_RENEW_MS): a request recorded but never delivered dies with it.
IDLE_RENEW_S = 10.0

OK, BAD_TAG, OTHER_SESSION, STALE_NONCE, OLD_SEQ, FUTURE_SEQ, OTHER_ROBOT = (
    "ok", "bad tag", "other session", "stale nonce", "old seq", "future seq", "other robot")


def random64():
    """A random positive 64-bit value: sessions and nonces."""
    v = 0
    while v == 0:
        v = secrets.randbits(63)
    return v


def _operator_gid(operator_group):
    """The gid of the operators' group (a name, a number, or a number written out as in a config
    file: a number first, as hc_control_group in C), or None where it does not exist."""
    if operator_group is None:
        return None
    if isinstance(operator_group, int):
        return operator_group
    if operator_group.isascii() and operator_group.isdigit() and int(operator_group) < 2**31 - 1:
        return int(operator_group)
    try:
        return grp.getgrnam(operator_group).gr_gid
    except KeyError:
        return None


def load_key(path, operator_group="headcal"):
    """The 32-byte key of a key file (64 hex digits, as `headcal keygen` writes it), with the
    C kit's rules, checked on the open file (fstat, so the file checked is the file read):
    refused (PermissionError, saying what to run) when it is not a regular file, belongs to
    anyone but root or this process's effective user, is writable by its group, may be used by
    others, carries a POSIX ACL (the mode then does not tell who may read it), or is readable
    by operator_group (headcald's [daemon] operator_group, a name or a gid, also as a string
    of digits; not checked where that group does not exist, or with None)."""
    fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC | os.O_NONBLOCK | os.O_NOCTTY)
    try:
        st = os.fstat(fd)
        mode = stat.S_IMODE(st.st_mode)
        if not stat.S_ISREG(st.st_mode):
            raise PermissionError(f"{path}: the key file is not a regular file: make one with "
                                  "sudo headcal keygen FILE")
        if st.st_uid not in (0, os.geteuid()):
            raise PermissionError(f"{path}: the key file belongs to uid {st.st_uid}, neither "
                                  f"root nor this process's user (uid {os.geteuid()}), who "
                                  f"could rewrite it: sudo chown root {path}")
        if mode & 0o007:
            raise PermissionError(f"{path}: the key file is open to other users "
                                  f"(mode {mode:04o}): sudo chmod o-rwx {path}")
        if mode & 0o020:
            raise PermissionError(f"{path}: the key file is writable by its group {st.st_gid} "
                                  f"(mode {mode:04o}): sudo chmod g-w {path}")
        gid = _operator_gid(operator_group)
        if gid is not None and st.st_gid == gid and mode & 0o040:
            raise PermissionError(f"{path}: the key file is readable by the operator group "
                                  f"{gid} (mode {mode:04o}): every operator could sign moves "
                                  f"of their own. Give it to the daemon's own group: sudo "
                                  f"chgrp headcald {path}")
        try:  # an ACL gives readers the mode bits do not show: refused whatever it grants
            os.getxattr(fd, "system.posix_acl_access")
            acl = True
        except OSError as e:
            if e.errno not in (errno.ENODATA, errno.ENOTSUP):
                raise PermissionError(f"{path}: cannot read the key file's ACL: "
                                      f"{e.strerror}") from None
            acl = False
        if acl:
            raise PermissionError(f"{path}: the key file carries a POSIX ACL, so its mode does "
                                  f"not tell who may read it: sudo setfacl -b {path}")
        data = os.read(fd, 256)
    finally:
        os.close(fd)
    text = "".join(data.decode("ascii", "replace").split())
    if len(text) != 2 * KEY_LEN:
        raise ValueError(f"{path}: not a headcal key: want 64 hexadecimal digits")
    try:
        return bytes.fromhex(text)
    except ValueError:
        raise ValueError(f"{path}: not a headcal key: want 64 hexadecimal digits") from None


def signed_bytes(msg):
    """What the tag covers: the context, then the message's LCM encoding without its tag."""
    saved = (msg.tag_len, msg.tag)
    msg.tag_len, msg.tag = 0, b""
    try:
        return CONTEXT + msg.encode()
    finally:
        msg.tag_len, msg.tag = saved


def tag_of(key, msg):
    return hmac.new(key, signed_bytes(msg), hashlib.sha256).digest()


def sign(key, msg):
    """Sign a move_request_t or move_status_t in place."""
    t = tag_of(key, msg)
    msg.tag_len, msg.tag = TAG_LEN, t
    return msg


def verify(key, msg):
    """True when msg carries a valid tag under key (compared in constant time)."""
    if msg.tag_len != TAG_LEN or len(msg.tag) != TAG_LEN:
        return False
    return hmac.compare_digest(tag_of(key, msg), bytes(msg.tag))


def is_stop(req):
    """A stop: a request with no joints. It cannot move the robot; the controller takes one of
    the session it follows whatever nonce it carries."""
    return req.num_joints == 0


class Controller:
    """The controller's side: its robot, its nonce, the daemon session it follows, the last seq
    taken."""

    def __init__(self, robot):
        self.robot = robot
        self.nonce = random64()
        self.session = 0
        self.last_seq = 0

    def check(self, key, req):
        """OK, or why the request is refused. Another robot's is OTHER_ROBOT (ignore it). In
        the session followed: a seq above the last, and our nonce, except for a stop (no
        joints), taken whatever nonce it carries (a stop cannot move the robot). Another
        session: our nonce and a seq above 0; it is followed, and a new nonce is drawn so that
        nothing of the session left behind can be replayed."""
        if req.robot != self.robot:
            return OTHER_ROBOT
        if not verify(key, req):
            return BAD_TAG
        if self.session and req.session == self.session:
            if not is_stop(req) and (req.nonce != self.nonce or not self.nonce):
                return STALE_NONCE
            if req.seq <= self.last_seq:
                return OLD_SEQ
            self.last_seq = req.seq
            return OK
        if req.nonce != self.nonce or not self.nonce:
            return STALE_NONCE
        if req.seq <= 0:
            return OLD_SEQ
        self.session, self.last_seq, self.nonce = req.session, req.seq, random64()
        return OK

    def idle(self):
        """Going idle (a move done, a stop taken): a new nonce, which the status saying so
        carries, so that a request recorded but never delivered is refused from now on."""
        self.nonce = random64()

    def stamp(self, status):
        status.session, status.nonce = self.session, self.nonce
        return status


class Daemon:
    """The daemon's side: its robot, its session and the controller's nonce learnt from it."""

    def __init__(self, robot):
        self.robot = robot
        self.session = random64()
        self.peer_nonce = 0
        self.followed = False
        self.newest_utime = 0

    def check(self, key, status, outstanding):
        """OK, or why a move status is dropped (outstanding: the seq in flight, 0 for none).
        An announcement teaches the nonce when it is newer, by its signed utime, than every
        status taken (a replayed one is older: OLD_SEQ); once the controller follows our
        session (an answer of ours was taken), one of another session is OTHER_SESSION. An
        answer teaches its nonce unless it is older than the newest status taken."""
        if status.robot != self.robot:
            return OTHER_ROBOT
        if not verify(key, status):
            return BAD_TAG
        if status.status == move_status_t.IDLE and status.seq == 0:
            if self.followed and status.session != self.session:
                return OTHER_SESSION
            if status.utime <= self.newest_utime:
                return OLD_SEQ
            self.newest_utime = status.utime
            if status.nonce:  # never 0
                self.peer_nonce = status.nonce
            return OK
        if status.session != self.session:
            return OTHER_SESSION
        if outstanding == 0 or status.seq < outstanding:
            return OLD_SEQ
        if status.seq > outstanding:
            return FUTURE_SEQ
        if status.nonce and status.utime >= self.newest_utime:
            self.peer_nonce = status.nonce
        self.newest_utime = max(self.newest_utime, status.utime)
        self.followed = True
        return OK

    def relearn(self):
        """The controller seems to have lost our session (a request went unanswered): the next
        announcement teaches its nonce again, whatever session it names and whatever its
        time."""
        self.followed = False
        self.newest_utime = 0

    def stamp(self, req):
        req.session, req.nonce = self.session, self.peer_nonce
        return req


__all__ = ["load_key", "sign", "verify", "signed_bytes", "tag_of", "random64", "is_stop", "Controller",
           "Daemon", "move_request_t", "move_status_t"]
