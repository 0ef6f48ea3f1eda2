"""The controller-link kit in Python (headcal.link) against the test vector that the C suite
(tests/test_link.c) checks too, and the same freshness rules. Usage: link_check.py VECTOR.json"""
import json
import sys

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
ctrl, dmn = link.Controller(), link.Daemon()
ann = ctrl.stamp(headcal.move_status_t())
ann.status, ann.seq, ann.message, ann.robot = headcal.move_status_t.IDLE, 0, "", "scara1"
link.sign(key, ann)
check("the daemon learns the nonce", dmn.check(key, ann, 0) == link.OK and
      dmn.peer_nonce == ctrl.nonce)
req = dmn.stamp(headcal.move_request_t())
req.robot, req.seq, req.num_joints, req.joint_name, req.target = "scara1", 1, 0, [], []
link.sign(key, req)
n0 = ctrl.nonce
check("a new session is followed", ctrl.check(key, req) == link.OK and ctrl.nonce != n0)
check("its replay is refused", ctrl.check(key, req) == link.STALE_NONCE)
st = ctrl.stamp(headcal.move_status_t())
st.robot, st.seq, st.status, st.message = "scara1", 1, headcal.move_status_t.DONE, ""
link.sign(key, st)
check("the answer to the outstanding seq", dmn.check(key, st, 1) == link.OK)
check("an old seq", dmn.check(key, st, 2) == link.OLD_SEQ)
check("a future seq", dmn.check(key, st, 0) == link.OLD_SEQ)
other = link.Daemon()
check("another session", other.check(key, st, 1) == link.OTHER_SESSION)

print(f"{passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
