"""A worked example of a bridge between headcald and a real robot controller (docs/bridge.md).

headcald sends signed move_request_t on HEADCAL_<ROBOT>_MOVE_REQUEST and takes only signed,
fresh move_status_t on HEADCAL_<ROBOT>_MOVE_STATUS (docs/security.md). This bridge checks
every request with headcal.link.Controller, hands the targets to the robot, and signs every
status it sends back; while idle it announces its nonce twice a second, and it draws a new one
each time it goes idle (a move done, a stop taken). A stop is taken whatever nonce it carries.

The Robot class is the part a site writes for its controller (a vendor SDK, a PLC, ROS):
start a joint move, stop, and say whether the last move is done. Run it with LCM's Python
module (pip install lcm) beside python3-headcal-lcmtypes:

    python3 /usr/share/headcal/examples/bridge.py --robot scara1 --key /etc/headcal/link.key
"""
import argparse
import time

import headcal
import headcal.link as link


class Robot:
    """The controller side: replace with calls into the real controller."""

    def __init__(self, joints):
        self.joints = joints
        self.target = None
        self.done_at = 0.0

    def move(self, targets):
        """Start a move to {joint name: rad or m}; raise ValueError to refuse it."""
        for name in targets:
            if name not in self.joints:
                raise ValueError(f"unknown joint '{name}'")
        self.target = dict(targets)
        self.done_at = time.monotonic() + 0.5

    def stop(self):
        self.target = None

    def done(self):
        return self.target is not None and time.monotonic() >= self.done_at


class Bridge:
    """headcald's peer: publish(channel, message) sends on LCM; robot moves the arm."""

    def __init__(self, robot_name, key, robot, publish):
        self.name = robot_name
        self.key = key
        self.robot = robot
        # a bridge that (re)starts follows no daemon session: the daemon's stops reach it only
        # once the daemon has learnt its new nonce, so whatever the robot was doing ends now
        robot.stop()
        self.publish = publish
        self.ctrl = link.Controller(robot_name)  # checks the robot name too
        self.channel = "HEADCAL_" + robot_name.upper().replace("-", "_") + "_MOVE_STATUS"
        self.pending = 0  # the seq of the move in progress
        self.dropped = {}
        self.malformed = 0  # datagrams that do not decode
        self.next_announce = 0.0
        self.last_utime = 0
        self.nonce_drawn = time.monotonic()  # idle too long: a new nonce (link.IDLE_RENEW_S)

    def status(self, seq, status, message=""):
        m = headcal.move_status_t()
        # strictly increasing: the daemon learns a nonce only from a status newer than every
        # one it took (docs/security.md), so two in the same microsecond would lose one
        self.last_utime = max(int(time.time() * 1e6), self.last_utime + 1)
        m.utime = self.last_utime
        m.robot, m.seq, m.status, m.message = self.name, seq, status, message
        self.ctrl.stamp(m)  # the session it follows, its current nonce
        self.publish(self.channel, link.sign(self.key, m).encode())

    def on_request(self, data):
        try:
            req = headcal.move_request_t.decode(data)
        except Exception:  # anyone can send on LCM: a bad datagram must not end the stop path
            self.malformed += 1
            return
        verdict = self.ctrl.check(self.key, req)  # robot, tag, nonce, seq: or why not
        if verdict == link.OTHER_ROBOT:
            return  # another robot's request on a shared channel name
        if verdict != link.OK:
            self.dropped[verdict] = self.dropped.get(verdict, 0) + 1
            return  # never answered: a forged or replayed request gets nothing
        if link.is_stop(req):  # a stop: answer it, so the daemon stops repeating it
            self.robot.stop()
            self.idle()  # idle: a new nonce, which the answers below carry
            if self.pending:
                self.status(self.pending, headcal.move_status_t.FAILED, "stopped")
            self.pending = 0
            self.status(req.seq, headcal.move_status_t.DONE, "stopped")
            return
        try:
            self.robot.move(dict(zip(req.joint_name, req.target)))
        except ValueError as e:
            self.status(req.seq, headcal.move_status_t.FAILED, str(e))
            return
        if self.pending:
            self.status(self.pending, headcal.move_status_t.FAILED, "superseded")
        self.pending = req.seq
        self.status(req.seq, headcal.move_status_t.ACCEPTED)
        self.status(req.seq, headcal.move_status_t.MOVING)

    def tick(self, now):
        """Call often (every 10-50 ms): done moves, and the idle announcement."""
        if self.pending and self.robot.done():
            self.idle()  # idle: a new nonce, which the DONE carries
            self.status(self.pending, headcal.move_status_t.DONE)
            self.pending = 0
        if not self.pending and now >= self.next_announce:
            self.next_announce = now + 0.5
            if time.monotonic() - self.nonce_drawn >= link.IDLE_RENEW_S:
                self.idle()  # idle for long: a request recorded but not delivered dies
            self.status(0, headcal.move_status_t.IDLE)

    def idle(self):
        """Going idle, or idle for link.IDLE_RENEW_S: a new nonce. Call it before the first
        status that says so, which then carries it."""
        self.nonce_drawn = time.monotonic()
        self.ctrl.idle()


def main():
    import lcm  # LCM's Python module (PyPI: lcm)

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", required=True, help="[robot] name of headcald's config")
    ap.add_argument("--key", required=True, help="the [motion] key_file")
    ap.add_argument("--joints", default="q1,q2,q3,q4")
    ap.add_argument("--lcm-url", default=None)
    a = ap.parse_args()
    lc = lcm.LCM(a.lcm_url) if a.lcm_url else lcm.LCM()
    bridge = Bridge(a.robot, link.load_key(a.key), Robot(a.joints.split(",")), lc.publish)
    lc.subscribe("HEADCAL_" + a.robot.upper().replace("-", "_") + "_MOVE_REQUEST",
                 lambda channel, data: bridge.on_request(data))
    while True:
        lc.handle_timeout(20)
        bridge.tick(time.monotonic())


if __name__ == "__main__":
    main()
