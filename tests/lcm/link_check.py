"""The controller-link kit in Python (headcal.link) against the test vector that the C suite
(tests/test_link.c) checks too, and the same freshness rules. Usage: link_check.py VECTOR.json"""
import errno
import json
import os
import stat
import struct
import sys
import tempfile

import headcal
import headcal.link as link

v = json.load(open(sys.argv[1]))
key = bytes.fromhex(v["key"])
failed = passed = 0


def check(name, ok):
    global failed, passed
    print(("ok   " if ok else "FAIL ") + name)
    failed += not ok
    passed += bool(ok)


r = headcal.move_request_t()
for k in ("utime", "robot", "session", "nonce", "seq", "joint_name", "target"):
    setattr(r, k, v["request"][k])
r.num_joints = len(r.joint_name)
r.tag_len, r.tag = 0, b""
check("request encoding", r.encode().hex() == v["request"]["encoding"])
link.sign(key, r)
check("request tag", r.tag.hex() == v["request"]["tag"])
check("request verifies after decoding",
      link.verify(key, headcal.move_request_t.decode(r.encode())))
s = headcal.move_status_t()
for k in ("utime", "robot", "session", "nonce", "seq", "status", "message"):
    setattr(s, k, v["status"][k])
s.tag_len, s.tag = 0, b""
check("status encoding", s.encode().hex() == v["status"]["encoding"])
link.sign(key, s)
check("status tag", s.tag.hex() == v["status"]["tag"])

# any change breaks the tag
for field, value in (("seq", 8), ("session", 1), ("nonce", 1), ("robot", "scara2"),
                     ("target", [-0.0349, 0.0872])):
    m = headcal.move_request_t.decode(r.encode())
    setattr(m, field, value)
    check(f"a changed {field} breaks the tag", not link.verify(key, m))
check("another key", not link.verify(bytes(32), headcal.move_request_t.decode(r.encode())))

# freshness, as in C
ctrl, dmn = link.Controller("scara1"), link.Daemon("scara1")


clock = [1765587723000000]  # the controller's clock: it moves on


def now_us():
    clock[0] += 1
    return clock[0]


def announcement(c, nonce=None):
    a = c.stamp(headcal.move_status_t())
    a.utime = now_us()
    a.status, a.seq, a.message, a.robot = headcal.move_status_t.IDLE, 0, "", "scara1"
    if nonce is not None:
        a.nonce = nonce
    return link.sign(key, a)


def request_of(d, seq, joints=1, nonce=None):
    q = d.stamp(headcal.move_request_t())
    q.robot, q.seq = "scara1", seq
    q.joint_name, q.target = (["q2"], [1.7]) if joints else ([], [])
    q.num_joints = len(q.joint_name)
    if nonce is not None:
        q.nonce = nonce
    return link.sign(key, q)


def answer(c, seq, status=headcal.move_status_t.DONE):
    st = c.stamp(headcal.move_status_t())
    st.utime = now_us()
    st.robot, st.seq, st.status, st.message = "scara1", seq, status, ""
    return link.sign(key, st)


old_ann = announcement(ctrl)
check("the daemon learns the nonce", dmn.check(key, old_ann, 0) == link.OK and
      dmn.peer_nonce == ctrl.nonce and not dmn.followed)
req = request_of(dmn, 1)
n0 = ctrl.nonce
check("a new session is followed", ctrl.check(key, req) == link.OK and ctrl.nonce != n0)
check("its replay is refused", ctrl.check(key, req) == link.STALE_NONCE)
st = answer(ctrl, 1)
check("the answer to the outstanding seq", dmn.check(key, st, 1) == link.OK and
      dmn.peer_nonce == ctrl.nonce and dmn.followed)
check("an old seq", dmn.check(key, st, 2) == link.OLD_SEQ)
check("a future seq", dmn.check(key, st, 0) == link.OLD_SEQ)
other = link.Daemon("scara1")
check("another session", other.check(key, st, 1) == link.OTHER_SESSION)

# once followed, a replayed announcement teaches nothing; a stop goes through any nonce
check("a replayed old announcement is dropped once followed",
      dmn.check(key, old_ann, 0) == link.OTHER_SESSION and dmn.peer_nonce == ctrl.nonce)
rec = announcement(ctrl)  # one of our session, recorded
check("one of our session, newer, is taken",
      dmn.check(key, rec, 0) == link.OK and dmn.peer_nonce == ctrl.nonce)
check("replayed after a newer answer, it is old", dmn.check(key, answer(ctrl, 1), 1) == link.OK
      and dmn.check(key, rec, 0) == link.OLD_SEQ and dmn.peer_nonce == ctrl.nonce)
nonce_now = ctrl.nonce
old_rec = announcement(ctrl, nonce=5)  # signed earlier than what follows
check("the controller, idle for long, draws a new nonce and announces it: learnt",
      ctrl.idle() is None and dmn.check(key, announcement(ctrl), 0) == link.OK and
      dmn.peer_nonce == ctrl.nonce != nonce_now)
check("an older one of our session teaches nothing",
      dmn.check(key, old_rec, 0) == link.OLD_SEQ and dmn.peer_nonce == ctrl.nonce)
check("is_stop: no joints", link.is_stop(request_of(dmn, 2, joints=0)) and
      not link.is_stop(request_of(dmn, 2)))
check("a stop with a stale nonce is taken in the followed session",
      ctrl.check(key, request_of(dmn, 2, joints=0, nonce=n0)) == link.OK)
check("not twice", ctrl.check(key, request_of(dmn, 2, joints=0, nonce=n0)) == link.OLD_SEQ)
check("a move with a stale nonce is not",
      ctrl.check(key, request_of(dmn, 3, nonce=n0)) == link.STALE_NONCE)
check("nor another session's stop",
      ctrl.check(key, request_of(other, 1, joints=0, nonce=n0)) == link.STALE_NONCE)

# an idle period: a new nonce; a request recorded but never delivered is refused after it
lost = request_of(dmn, 4)
n1 = ctrl.nonce
ctrl.idle()
check("idle draws a new nonce", ctrl.nonce != n1)
check("the undelivered request is refused after it", ctrl.check(key, lost) == link.STALE_NONCE)

# the controller restarted: relearn
restarted = link.Controller("scara1")
ann = announcement(restarted)
check("a restarted controller's announcement is dropped while followed",
      dmn.check(key, ann, 0) == link.OTHER_SESSION)
dmn.relearn()
check("and learnt once the daemon relearns", dmn.check(key, ann, 0) == link.OK and
      dmn.peer_nonce == restarted.nonce)
check("an announcement of the old controller replayed after it teaches nothing",
      dmn.check(key, old_ann, 0) == link.OLD_SEQ and dmn.peer_nonce == restarted.nonce)

# the robot name
r2 = request_of(dmn, 9)
r2.robot = "scara2"
link.sign(key, r2)
check("another robot's request", ctrl.check(key, r2) == link.OTHER_ROBOT)
a2 = announcement(restarted)
a2.robot = "scara2"
link.sign(key, a2)
check("another robot's status", dmn.check(key, a2, 0) == link.OTHER_ROBOT)

# key files: the C kit's refusals (tests/test_link.c), on the open file
with tempfile.TemporaryDirectory() as d:
    path = os.path.join(d, "link.key")
    with open(path, "w") as f:
        f.write(v["key"] + "\n")
    mine = os.stat(path).st_gid

    def loads(mode, operators="headcal"):
        os.chmod(path, mode)
        try:
            return link.load_key(path, operators) == key
        except PermissionError as e:
            return str(e)

    def refused(mode, operators, *words):
        r = loads(mode, operators)
        return isinstance(r, str) and path in r and all(w in r for w in words)

    check("0600 in the operators' group: taken", loads(0o600, mine) is True)
    check("0400: taken", loads(0o400, mine) is True)
    check("0640 in a group no operator is in: taken", loads(0o640, mine + 4242) is True)
    check("0640 without an operator group (a bridge): taken", loads(0o640, None) is True)
    check("0640 with an operator group that does not exist here: taken",
          loads(0o640, "headcal-no-such-group") is True)
    check("readable by the operator group: refused, saying what to run",
          refused(0o640, mine, "readable by the operator group", "sudo chgrp headcald"))
    check("the operator group as a number in a string (as from a config file)",
          refused(0o640, str(mine), "readable by the operator group"))
    check("... and another number in a string: taken", loads(0o640, str(mine + 4242)) is True)
    check("the operator group by name", os.getegid() != mine or
          refused(0o440, __import__("grp").getgrgid(mine).gr_name, "operator group"))
    check("writable by its group: refused", refused(0o620, mine + 4242, "writable by its group",
                                                    "sudo chmod g-w"))
    for m in (0o604, 0o602, 0o601):
        check(f"mode {m:04o}: refused", refused(m, None, "open to other users", "chmod o-rwx"))
    os.chmod(path, 0o600)
    real_stat = os.stat
    try:  # checked on the open file: no stat of the path (which a swap could outrun)
        os.stat = lambda *a, **k: (_ for _ in ()).throw(AssertionError("stat by path"))
        check("checked with fstat on the opened file", link.load_key(path) == key)
    finally:
        os.stat = real_stat
    os.mkdir(os.path.join(d, "dir.key"), 0o700)
    fifo = os.path.join(d, "fifo.key")
    os.mkfifo(fifo, 0o600)
    for p, what in ((os.path.join(d, "dir.key"), "a directory"), (fifo, "a FIFO")):
        try:
            link.load_key(p)
            check(f"{what}: refused", False)
        except PermissionError as e:
            check(f"{what}: refused", "not a regular file" in str(e))
    if os.geteuid() == 0:
        os.chown(path, 65534, -1)
        check("another user's: refused", refused(0o600, None, "belongs to uid 65534",
                                                  "sudo chown root"))
        os.chown(path, 0, -1)
    else:
        print("(not root: the owner case is not run)")
    with open(os.path.join(d, "bad.key"), "w") as f:
        f.write("zz" * 32)
    os.chmod(os.path.join(d, "bad.key"), 0o600)
    try:
        link.load_key(os.path.join(d, "bad.key"))
        check("not hex: refused", False)
    except ValueError as e:
        check("not hex: refused", "64 hexadecimal digits" in str(e))

# a key that carries a POSIX ACL (setfacl -m u:65534:r): the mode bits read 0640 and tell
# nothing; refused, saying what to run. The file system must take ACLs: /tmp first, else the
# working directory (the build tree).
ACL = "system.posix_acl_access"
# u::rw-, u:65534:r--, g::---, m::r--, o::--- in the kernel's format (version 2, tag perm id)
acl_blob = struct.pack("<I" + "HHI" * 5, 2, 0x01, 6, 0xFFFFFFFF, 0x02, 4, 65534,
                       0x04, 0, 0xFFFFFFFF, 0x10, 4, 0xFFFFFFFF, 0x20, 0, 0xFFFFFFFF)
acl_dir = None
for where in (None, os.getcwd()):
    d = tempfile.TemporaryDirectory(dir=where)
    path = os.path.join(d.name, "link.key")
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    os.write(fd, (v["key"] + "\n").encode())
    try:
        os.setxattr(fd, ACL, acl_blob)
        acl_dir = d
        break
    except OSError as e:
        if e.errno != errno.ENOTSUP:
            raise
        print(f"({d.name} takes no ACLs)")
        d.cleanup()
    finally:
        os.close(fd)
if acl_dir is None:
    print("NOTE: neither /tmp nor the working directory takes ACLs: the ACL case is not run")
else:
    with acl_dir:
        check("the ACL shows as mode 0640", stat.S_IMODE(os.stat(path).st_mode) == 0o640)
        for ops, what in ((os.getegid() + 4242, "with an operator group"), (None, "a bridge's")):
            try:
                link.load_key(path, ops)
                check(f"a key with an ACL, {what}: refused", False)
            except PermissionError as e:
                check(f"a key with an ACL, {what}: refused, saying what to run",
                      path in str(e) and "ACL" in str(e) and f"sudo setfacl -b {path}" in str(e))
        os.removexattr(path, ACL)
        check("without the ACL: taken", link.load_key(path, os.getegid() + 4242) == key)

print(f"{passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
