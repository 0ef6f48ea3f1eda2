"""The worked bridge of docs/bridge.md (examples/bridge.py) against the daemon's side of the
link (headcal.link.Daemon, the rules headcald applies): it takes the daemon's signed requests,
answers them signed and fresh, and drops forged and replayed ones unanswered.
Usage: bridge_check.py EXAMPLES_DIR"""
import importlib.util
import sys

import headcal
import headcal.link as link

spec = importlib.util.spec_from_file_location("bridge", sys.argv[1] + "/bridge.py")
bridge_mod = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bridge_mod)

key = bytes(range(32))
sent = []  # (channel, decoded status) the bridge published


def publish(channel, data):
    sent.append((channel, headcal.move_status_t.decode(data)))


class FakeRobot(bridge_mod.Robot):
    def __init__(self):
        super().__init__(["q1", "q2", "q3", "q4"])
        self.arrived = False

    def move(self, targets):
        super().move(targets)
        self.arrived = False

    def done(self):
        return self.target is not None and self.arrived


robot = FakeRobot()
b = bridge_mod.Bridge("scara1", key, robot, publish)
daemon = link.Daemon("scara1")
passed = failed = 0


def check(name, ok):
    global passed, failed
    print(("ok   " if ok else "FAIL ") + name)
    passed += bool(ok)
    failed += not ok


def request(seq, targets, k=key, d=daemon):
    r = headcal.move_request_t()
    r.utime, r.robot, r.seq = 1, "scara1", seq
    r.joint_name = list(targets)
    r.target = [targets[n] for n in targets]
    r.num_joints = len(targets)
    d.stamp(r)
    return link.sign(k, r).encode()


def answers(outstanding, idle=False):
    """The statuses since the last call, each checked as headcald checks it (the idle
    announcements left out unless idle)."""
    out = [(s, daemon.check(key, s, outstanding)) for _, s in sent]
    sent.clear()
    return [(s, v) for s, v in out if idle or s.status != headcal.move_status_t.IDLE]


b.tick(0.0)
a = answers(0, idle=True)
check("idle: it announces its nonce, signed",
      len(a) == 1 and a[0][0].status == headcal.move_status_t.IDLE and a[0][1] == link.OK
      and daemon.peer_nonce == b.ctrl.nonce)
check("on its channel", sent == [] and b.channel == "HEADCAL_SCARA1_MOVE_STATUS")

first = request(1, {"q2": 0.1, "q3": 0.2})
b.on_request(first)
a = answers(1)
check("a request is accepted and moving, both fresh for the daemon",
      [s.status for s, _ in a] == [headcal.move_status_t.ACCEPTED, headcal.move_status_t.MOVING]
      and all(v == link.OK for _, v in a))
check("the robot got the targets", robot.target == {"q2": 0.1, "q3": 0.2})
robot.arrived = True
n_moving = b.ctrl.nonce
b.tick(1.0)
a = answers(1)
check("done once there", [s.status for s, _ in a] == [headcal.move_status_t.DONE] and
      a[0][1] == link.OK)
check("idle: a new nonce, carried by the DONE", b.ctrl.nonce != n_moving and
      a[0][0].nonce == b.ctrl.nonce and daemon.peer_nonce == b.ctrl.nonce)

b.on_request(first)  # a replay of the daemon's own request
b.on_request(request(2, {"q2": 1.7}, k=bytes(32)))  # under another key
unsigned = headcal.move_request_t.decode(request(2, {"q2": 1.7}))
unsigned.tag_len, unsigned.tag = 0, b""
b.on_request(unsigned.encode())
check("forged and replayed requests get no answer, the robot no target",
      answers(0) == [] and robot.target == {"q2": 0.1, "q3": 0.2})
check("they are counted by reason",
      b.dropped.get(link.STALE_NONCE, 0) == 1 and b.dropped.get(link.BAD_TAG, 0) == 2)

robot.target = None
b.on_request(request(3, {"q9": 0.0}))
a = answers(3)
check("an unknown joint fails, answered",
      len(a) == 1 and a[0][0].status == headcal.move_status_t.FAILED and "q9" in a[0][0].message)
b.on_request(request(4, {"q2": 0.3}))
answers(4)
b.on_request(request(5, {}))  # a stop
a = answers(5)
check("a stop is answered done, the move it ends failed",
      [(s.seq, s.status) for s, _ in a] == [(4, headcal.move_status_t.FAILED),
                                             (5, headcal.move_status_t.DONE)]
      and a[1][1] == link.OK and robot.target is None)

# a replayed announcement (the first one, recorded) during a move: the stop still stops it
b.on_request(request(6, {"q2": 0.5}))
answers(6)

daemon.peer_nonce = n_moving  # what a replayed old announcement would have taught
b.on_request(request(7, {}))
a = answers(7)
check("a stop with a stale nonce stops the move, answered",
      [(s.seq, s.status) for s, _ in a] == [(6, headcal.move_status_t.FAILED),
                                             (7, headcal.move_status_t.DONE)]
      and a[1][1] == link.OK and robot.target is None)

# a request recorded but never delivered, replayed after the stop and an idle period
lost = request(8, {"q2": 1.7})
b.on_request(request(9, {}))  # the daemon's stop (taken: seq 8 is old from now on)
answers(9)
b.on_request(lost)
check("an undelivered request replayed after the stop moves nothing",
      answers(0) == [] and robot.target is None)

# idle for link.IDLE_RENEW_S: a new nonce before the next announcement, so that a request
# recorded but never delivered (its daemon gone, no stop to come) dies with it
lost = request(10, {"q2": 1.7})
n_idle = b.ctrl.nonce
b.nonce_drawn -= link.IDLE_RENEW_S
b.tick(b.next_announce + 0.01)
a = answers(0, idle=True)
check("idle for long: a new nonce, announced", b.ctrl.nonce != n_idle and len(a) == 1 and
      a[0][0].nonce == b.ctrl.nonce and a[0][1] == link.OK)
b.on_request(lost)
check("the undelivered request replayed after it moves nothing",
      answers(0) == [] and robot.target is None)

# another robot's request, and datagrams that do not decode: ignored, the bridge goes on
other = headcal.move_request_t.decode(request(10, {"q2": 0.1}))
other.robot = "scara2"
link.sign(key, other)
b.on_request(other.encode())
for junk in (b"", b"\x00" * 7, b"garbage that is not a move request", request(11, {})[:20]):
    b.on_request(junk)
check("malformed datagrams are counted and ignored", b.malformed == 4 and answers(0) == [])
b.on_request(request(12, {}))
check("and the next stop is still answered",
      [(s.seq, s.status, v) for s, v in answers(12)] ==
      [(12, headcal.move_status_t.DONE, link.OK)])
print(f"{passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
