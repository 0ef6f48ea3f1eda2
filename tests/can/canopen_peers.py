#!/usr/bin/env python3
"""headcal's CANopen against an independent CANopen stack (python-canopen), on vcan0.

  canopen_peers.py master CO_MASTER
      headcal's master (tests/can/co_master.c) against python-canopen slaves that power on as
      encoders ship (heartbeat off or slow, TPDO on an event timer, another mapping): the
      master must configure them, then decode their TPDOs on SYNC; refusals and a wrong
      linear scale must be named.
  canopen_peers.py reboot HEADCALD
      headcald against the same factory-default slaves: configured at start, then both lose
      power and come back with their makers' defaults (boot-up, 1017h and the TPDO reset): the
      daemon must configure them again (the values read back, heartbeats at the configured
      period, TPDOs on SYNC, every encoder valid again).
  canopen_peers.py nodes CAN_NODE EDS_DIR
      headcal's simulated encoder nodes (tests/can/can_node.c, --factory) against a
      python-canopen master that loads the EDS files the build wrote: every object read and
      compared with the EDS, the writable ones written, NMT states, heartbeat and TPDO
      behaviour after each write, the abort codes.

Run by tests/vcan/run-in-vm (ctest -L vcan). Exit status 0 when every check passed; each
failed check is printed. The checks are listed by name as they pass ("ok ...").
"""
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time

import can
import canopen
from canopen import objectdictionary as odm
from canopen.sdo import SdoAbortedError, SdoCommunicationError

CHANNEL = "vcan0"
failures = []


def check(ok, what):
    if ok:
        print("ok", what, flush=True)
    else:
        print("FAIL", what, flush=True)
        failures.append(what)
    return ok


class Recorder(can.Listener):
    """Every frame on the bus with its kernel timestamp."""

    def __init__(self):
        self.frames = []
        self.lock = threading.Lock()

    def on_message_received(self, msg):
        with self.lock:
            self.frames.append((msg.timestamp, msg.arbitration_id, bytes(msg.data)))

    def since(self, t0, can_id=None):
        with self.lock:
            return [f for f in self.frames if f[0] >= t0 and (can_id is None or f[1] == can_id)]


def network():
    net = canopen.Network()
    rec = Recorder()
    net.listeners.append(rec)
    net.connect(interface="socketcan", channel=CHANNEL)
    return net, rec


def intervals_ms(frames):
    ts = [f[0] for f in frames]
    return [1000 * (b - a) for a, b in zip(ts, ts[1:])]


# ---- master: headcal's master against python-canopen slaves ----


def var(index, sub, name, dtype, access, default):
    v = odm.ODVariable(name, index, sub)
    v.data_type = dtype
    v.access_type = access
    v.default = default
    return v


def record(index, name, members):
    r = odm.ODRecord(name, index)
    for m in members:
        r.add_member(m)
    return r


class PyEncoder:
    """A CiA 406 encoder on python-canopen's LocalNode (its SDO server, NMT slave and
    heartbeat producer); the TPDO is produced here from the node's own 1800h/1A00h."""

    def __init__(self, net, node_id, linear, heartbeat_ms, tpdo_type, event_ms, mapping,
                 fixed_type=False, identity=(0x12345678, 0x406, 0x00020003, 0xCAFE0000)):
        U8, U16, U32, I16 = odm.UNSIGNED8, odm.UNSIGNED16, odm.UNSIGNED32, odm.INTEGER16
        self.net, self.node_id, self.fixed_type = net, node_id, fixed_type
        od = odm.ObjectDictionary()
        od.add_object(var(0x1000, 0, "Device type", U32, "ro",
                          (0x00080196 if linear else 0x00020196)))
        od.add_object(var(0x1001, 0, "Error register", U8, "ro", 0))
        od.add_object(var(0x1017, 0, "Producer heartbeat time", U16, "rw", heartbeat_ms))
        vendor, product, rev, serial = identity
        od.add_object(record(0x1018, "Identity", [
            var(0x1018, 0, "n", U8, "ro", 4), var(0x1018, 1, "vendor", U32, "ro", vendor),
            var(0x1018, 2, "product", U32, "ro", product),
            var(0x1018, 3, "revision", U32, "ro", rev),
            var(0x1018, 4, "serial", U32, "ro", serial + node_id)]))
        # a maker's default: RTR not allowed (bit 30), on the event timer
        od.add_object(record(0x1800, "TPDO1 communication", [
            var(0x1800, 0, "n", U8, "ro", 5),
            var(0x1800, 1, "COB-ID", U32, "rw", 0x40000180 + node_id),
            var(0x1800, 2, "type", U8, "rw", tpdo_type),
            var(0x1800, 3, "inhibit", U16, "rw", 0),
            var(0x1800, 5, "event timer", U16, "rw", event_ms)]))
        od.add_object(record(0x1A00, "TPDO1 mapping", [var(0x1A00, 0, "n", U8, "rw", len(mapping))] +
                             [var(0x1A00, k, "entry", U32, "rw",
                                  mapping[k - 1] if k <= len(mapping) else 0)
                              for k in range(1, 9)]))
        if linear:
            od.add_object(record(0x6005, "Linear encoder measuring step", [
                var(0x6005, 0, "n", U8, "ro", 1), var(0x6005, 1, "position step", U32, "ro", 1000)]))
        else:
            od.add_object(var(0x6001, 0, "Measuring units per revolution", U32, "ro", 8192))
            od.add_object(var(0x6002, 0, "Total measuring range", U32, "ro", 8192 * 4096))
        od.add_object(var(0x6004, 0, "Position value", U32, "ro", 0))
        od.add_object(record(0x6030, "Speed", [var(0x6030, 0, "n", U8, "ro", 1),
                                               var(0x6030, 1, "speed", I16, "ro", 0)]))
        self.node = canopen.LocalNode(node_id, od)
        net.add_node(self.node)
        self.node.add_write_callback(self.on_write)
        self.node.add_read_callback(self.on_read)
        self.syncs, self.div = 0, 0
        self.sent = []  # (time, why, position)
        self.writes = []  # (time, index, sub, value)
        self.next_event = None
        net.subscribe(0x80, self.on_sync)

    def get(self, index, sub):
        return self.node.sdo[index].raw if sub is None else self.node.sdo[index][sub].raw

    def position(self):
        return (1000 + 37 * self.syncs) & 0xFFFFFFFF

    def on_read(self, index, subindex, od):
        if index == 0x6004:
            return self.position()
        return None

    def on_write(self, index, subindex, od, data):
        v = int.from_bytes(data, "little")
        if index in (0x1800, 0x1A00) and self.node.nmt.state == "OPERATIONAL":
            raise SdoAbortedError(0x08000022)
        cob = self.get(0x1800, 1)
        valid = not cob & 0x80000000
        if index == 0x1800 and subindex == 1 and valid and not v & 0x80000000 \
                and (v & 0x7FF) != (cob & 0x7FF):
            raise SdoAbortedError(0x06090030)
        if index == 0x1800 and subindex == 2 and self.fixed_type:
            raise SdoAbortedError(0x06010002)
        if index == 0x1A00 and (valid or (subindex > 0 and self.get(0x1A00, 0) != 0)):
            raise SdoAbortedError(0x06010000)
        self.writes.append((time.time(), index, subindex, v))
        if index == 0x1800:
            self.next_event = None

    def tpdo_live(self):
        return self.node.nmt.state == "OPERATIONAL" and not self.get(0x1800, 1) & 0x80000000

    def send(self, why):
        payload = b""
        for k in range(1, self.get(0x1A00, 0) + 1):
            e = self.get(0x1A00, k)
            idx, sub, bits = e >> 16, (e >> 8) & 0xFF, e & 0xFF
            v = self.position() if idx == 0x6004 else 0
            payload += v.to_bytes(bits // 8, "little")
        self.net.send_message(self.get(0x1800, 1) & 0x7FF, payload)
        self.sent.append((time.time(), why, self.position()))

    def on_sync(self, can_id, data, timestamp):
        self.syncs += 1
        tt = self.get(0x1800, 2)
        if not self.tpdo_live() or not 1 <= tt <= 240:
            return
        self.div += 1
        if self.div >= tt:
            self.div = 0
            self.send("sync")

    def event_tick(self, now):
        tt, et = self.get(0x1800, 2), self.get(0x1800, 5)
        if not self.tpdo_live() or tt < 254 or et == 0:
            self.next_event = None
            return
        if self.next_event is None:
            self.next_event = now + et / 1000
        elif now >= self.next_event:
            self.next_event += et / 1000
            self.send("event")

    def power_cycle(self):
        """Power lost and back: every object at its maker's default, then the boot-up."""
        self.node.nmt.stop_heartbeat()
        self.node.data_store.clear()
        self.next_event, self.div = None, 0
        held = (self.get(0x1017, None), self.get(0x1800, 1), self.get(0x1800, 2))
        self.boot()
        return held

    def boot(self, autostart=False):
        self.node.nmt.send_command(0x81)  # initialising: the boot-up message
        self.node.nmt.send_command(0x80)  # pre-operational: the heartbeat starts from 1017h
        if autostart:  # some encoders go operational by themselves
            self.node.nmt.send_command(0x01)


class EventTimers(threading.Thread):
    def __init__(self, nodes):
        super().__init__(daemon=True)
        self.nodes, self.stop = nodes, threading.Event()

    def run(self):
        while not self.stop.wait(0.002):
            for n in self.nodes:
                n.event_tick(time.time())


MASTER_CONF = """[robot]
name = vcan1
kinematics = scara
l2_m = 0.30
l3_m = 0.20
[can]
interface = vcan0
sync_period_ms = 50
heartbeat_timeout_ms = 500
sdo_timeout_ms = 3000
rt_priority = 0
[encoder q2]
node_id = 2
counts_per_rev = 8192
multiturn = 4096
heartbeat_ms = 40
[encoder q1]
node_id = 3
counts_per_m = {cpm}
map_tpdo = yes
heartbeat_ms = 60
[motion]
# q3 has no encoder here: this master only reads, it never checks a move
mode = manual
"""


def run_master(co_master, tmp, syncs, cpm="1000000"):
    path = os.path.join(tmp, "master.conf")
    with open(path, "w") as f:
        f.write(MASTER_CONF.format(cpm=cpm))
    t0 = time.time()
    p = subprocess.run([co_master, path, str(syncs)], capture_output=True, text=True,
                       timeout=240)
    print("co_master exited %d after %.1f s" % (p.returncode, time.time() - t0), flush=True)
    sys.stdout.write("".join("  | " + l + "\n" for l in p.stdout.splitlines()[:12]))
    if p.stderr:
        sys.stdout.write(p.stderr)
    return p, MASTER_CONF.format(cpm=cpm).splitlines().index("counts_per_m = " + cpm) + 1


def scenario(fixed_type=False):
    net, rec = network()
    # node 2: rotary multi-turn, heartbeat off, TPDO on a 20 ms event timer (type 254)
    rot = PyEncoder(net, 2, False, 0, 254, 20, [0x60040020], fixed_type=fixed_type)
    # node 3: linear, a slow heartbeat, type 255 on 30 ms, speed before the position
    lin = PyEncoder(net, 3, True, 1000, 255, 30, [0x60300110, 0x60040020])
    timers = EventTimers([rot, lin])
    timers.start()
    rot.boot(autostart=True)  # the master must take it to pre-operational to change its PDO
    lin.boot()
    return net, rec, rot, lin, timers


def close(net, timers, nodes):
    timers.stop.set()
    timers.join()
    for n in nodes:
        n.node.nmt.stop_heartbeat()
    net.disconnect()


def test_master(co_master):
    tmp = tempfile.mkdtemp(prefix="hc-canopen-")
    syncs = 30
    net, rec, rot, lin, timers = scenario()
    time.sleep(0.3)
    check(len([s for s in rot.sent if s[1] == "event"]) > 0, "node 2 sends on its event timer before the master configures it")
    t_start = time.time()
    p, _ = run_master(co_master, tmp, syncs)
    check(p.returncode == 0, "the master configured and started two factory-default nodes")
    out = p.stdout.splitlines()
    ids = [l.split() for l in out if l.startswith("IDENTITY")]
    check(["IDENTITY", "q2", "2", "0x00020196", "0x12345678", "0x00000406", "0x00020003",
           "0xCAFE0002"] in ids, "the master read node 2's 1000h and 1018h:01-04")
    check(["IDENTITY", "q1", "3", "0x00080196", "0x12345678", "0x00000406", "0x00020003",
           "0xCAFE0003"] in ids, "the master read node 3's 1000h and 1018h:01-04")
    # what the nodes now hold
    check(rot.get(0x1017, None) == 40 and lin.get(0x1017, None) == 60,
          "1017h = heartbeat_ms (40, 60 ms)")
    check(rot.get(0x1800, 1) == 0x40000182, "node 2's COB-ID 0x182, its no-RTR bit kept")
    check(rot.get(0x1800, 2) == 1 and lin.get(0x1800, 2) == 1, "transmission type 1 (every SYNC)")
    check(lin.get(0x1A00, 0) == 1 and lin.get(0x1A00, 1) == 0x60040020,
          "node 3 remapped to 6004h alone (map_tpdo = yes)")
    check(rot.get(0x1A00, 0) == 1 and not [w for w in rot.writes if w[1] == 0x1A00],
          "node 2's mapping left as it was (map_tpdo = no)")
    # the order CiA 301 prescribes: disable, change, enable
    for n in (rot, lin):
        w = [(i, s, v) for _, i, s, v in n.writes if i in (0x1800, 0x1A00)]
        ok = len(w) >= 3 and w[0][:2] == (0x1800, 1) and w[0][2] & 0x80000000 and \
            w[-1][:2] == (0x1800, 1) and not w[-1][2] & 0x80000000
        if n is lin:
            ok = ok and [x[:3] for x in w[2:5]] == [(0x1A00, 0, 0), (0x1A00, 1, 0x60040020),
                                                    (0x1A00, 0, 1)]
        check(ok, "node %d's PDO writes in CiA 301's order: %s" % (
            n.node_id, ", ".join("%04Xh:%02X=0x%X" % x for x in w)))
    # after the enabling write: TPDOs answer SYNCs only
    for n in (rot, lin):
        t_en = [t for t, i, s, v in n.writes if (i, s) == (0x1800, 1)][-1]
        after = [s for s in n.sent if s[0] > t_en]
        check(after and all(s[1] == "sync" for s in after),
              "node %d: %d TPDOs after the master's writes, all on SYNC" % (n.node_id, len(after)))
    samples = {}
    for l in out:
        if l.startswith("SAMPLE"):
            _, j, _, raw = l.split()
            samples.setdefault(j, []).append(int(raw))
    for j, n in (("q2", rot), ("q1", lin)):
        got = samples.get(j, [])
        sent = {s[2] for s in n.sent if s[1] == "sync"}
        check(len(got) >= syncs * 0.6 and all(r in sent for r in got),
              "%s: %d of %d SYNCs decoded, each a position the node sent" % (j, len(got), syncs))
    stats = {l.split()[1]: l.split()[2:] for l in out if l.startswith("STATS")}
    check(all(stats.get(j, ["0"] * 5)[3:] == ["1", "5"] for j in ("q2", "q1")),
          "both nodes: heartbeat seen, NMT operational: %s" % stats)
    for can_id, want, name in ((0x702, 40, "node 2"), (0x703, 60, "node 3")):
        iv = intervals_ms(rec.since(t_start + 1.0, can_id))
        med = statistics.median(iv) if iv else 0
        check(0.7 * want <= med <= 1.5 * want,
              "%s's heartbeat follows 1017h: median %.1f ms over %d intervals (want %d)" % (
                  name, med, len(iv), want))
    close(net, timers, [rot, lin])

    # a node whose transmission type is fixed: the refusal is named by object and code
    net, rec, rot, lin, timers = scenario(fixed_type=True)
    p, _ = run_master(co_master, tmp, 1)
    check(p.returncode == 1 and "ERROR encoder q2 (node 2): SDO download of 1800h:02 (TPDO1 "
          "transmission type) = 1 aborted, code 0x06010002: attempt to write a read only "
          "object" in p.stdout, "a refused write names the object and the abort code")
    close(net, timers, [rot, lin])

    # a linear encoder whose step (6005h:01 = 1000 nm) the config has wrong
    net, rec, rot, lin, timers = scenario()
    p, line = run_master(co_master, tmp, 1, cpm="2000000")
    check(p.returncode == 1 and "measuring step 6005h:01 = 1000 nm" in p.stdout and
          "(line %d) says counts_per_m = 2000000" % line in p.stdout,
          "a wrong counts_per_m is named against 6005h with the key's line %d" % line)
    close(net, timers, [rot, lin])


# ---- reboot: headcald configures nodes again after they power-cycle ----

DAEMON_CONF = MASTER_CONF.format(cpm="1000000") + """[daemon]
state_dir = {tmp}/state
control_socket = {tmp}/control.sock
operator_group = root
encoder_grace_ms = 0
[lcm]
url = memq://
"""


class Log:
    """headcald's stderr, read on a thread, searched by the checks."""

    def __init__(self, stream):
        self.lines, self.lock = [], threading.Lock()
        self.thread = threading.Thread(target=self.run, args=(stream,), daemon=True)
        self.thread.start()

    def run(self, stream):
        for line in stream:
            with self.lock:
                self.lines.append((time.time(), line.rstrip("\n")))

    def find(self, text, since=0.0):
        with self.lock:
            return [l for t, l in self.lines if t >= since and text in l]

    def wait(self, text, since=0.0, timeout=60.0):
        end = time.time() + timeout
        while time.time() < end:
            if self.find(text, since):
                return True
            time.sleep(0.05)
        return False


def configured(n, hb, cob):
    return (n.get(0x1017, None) == hb and n.get(0x1800, 1) == cob and
            n.get(0x1800, 2) == 1 and n.get(0x1A00, 0) == 1 and n.get(0x1A00, 1) == 0x60040020)


def wait_until(cond, timeout):
    end = time.time() + timeout
    while time.time() < end:
        if cond():
            return True
        time.sleep(0.05)
    return cond()


def test_reboot(headcald):
    tmp = tempfile.mkdtemp(prefix="hc-reboot-")
    os.makedirs(os.path.join(tmp, "state"))
    conf = os.path.join(tmp, "headcald.conf")
    with open(conf, "w") as f:
        f.write(DAEMON_CONF.format(tmp=tmp))
    net, rec, rot, lin, timers = scenario()
    want = ((rot, 40, 0x40000182), (lin, 60, 0x40000183))
    t0 = time.time()
    proc = subprocess.Popen([headcald, "--config", conf], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    log = Log(proc.stderr)
    try:
        check(log.wait("encoders answer; ready", timeout=120),
              "headcald configured both factory-default nodes and is ready (%.1f s)" % (
                  time.time() - t0))
        for n, hb, cob in want:
            check(configured(n, hb, cob), "node %d configured at start: 1017h = %d, 1800h:01 = "
                  "0x%X, type 1, 6004h mapped" % (n.node_id, hb, cob))
        time.sleep(1.0)
        # both lose power; they come back as they ship
        t_boot = time.time()
        held = (rot.power_cycle(), lin.power_cycle())
        check(held == ((0, 0x40000182, 254), (1000, 0x40000183, 255)),
              "the rebooted nodes hold their makers' defaults (1017h, 1800h:01, 1800h:02): %s"
              % str(held))
        for n, hb, cob in want:
            ok = wait_until(lambda: configured(n, hb, cob), 60)
            check(ok, "node %d configured again after its reboot (%.1f s): 1017h = %d, "
                  "1800h:01 = 0x%X, 1800h:02 = %d, 1A00h = %d x 0x%X" % (
                      n.node_id, time.time() - t_boot, n.get(0x1017, None),
                      n.get(0x1800, 1), n.get(0x1800, 2), n.get(0x1A00, 0), n.get(0x1A00, 1)))
            w = [(i, sub, v) for t, i, sub, v in n.writes if t >= t_boot]
            check(w and w[0][:2] == (0x1017, 0) and w[-1][:2] == (0x1800, 1) and
                  not w[-1][2] & 0x80000000 and any(x[:2] == (0x1800, 1) and x[2] & 0x80000000
                                                    for x in w),
                  "node %d: written again in start-up's order: %s" % (
                      n.node_id, ", ".join("%04Xh:%02X=0x%X" % x for x in w)))
        check(log.wait("every encoder answers again", since=t_boot, timeout=60),
              "headcald: every encoder answers again")
        t_ok = time.time()
        time.sleep(2.0)
        for can_id, want_ms, n in ((0x702, 40, rot), (0x703, 60, lin)):
            hb = rec.since(t_ok, can_id)
            iv = intervals_ms(hb)
            med = statistics.median(iv) if iv else 0
            check(0.7 * want_ms <= med <= 1.5 * want_ms and hb and
                  all(f[2] == b"\x05" for f in hb),
                  "node %d: heartbeat operational again every %.1f ms (median of %d, want %d)"
                  % (n.node_id, med, len(iv), want_ms))
            sent = [x for x in n.sent if x[0] >= t_ok]
            check(len(sent) >= 20 and all(x[1] == "sync" for x in sent),
                  "node %d: %d TPDOs in 2 s after, all on headcald's SYNC" % (
                      n.node_id, len(sent)))
        for j, node in (("q2", 2), ("q1", 3)):
            check(log.find("encoder of joint %s (node %d) rebooted (boot-up); configuring it "
                           "again" % (j, node), since=t_boot),
                  "headcald logged %s's reboot with its node" % j)
            check(log.find("encoder %s (node %d) configured again after its reboot" % (j, node),
                           since=t_boot), "headcald logged %s configured again" % j)
        late = log.find("heartbeat lost", since=t_ok) + log.find("no valid position", since=t_ok)
        check(not late, "no encoder fault after that: %s" % late)
        check(proc.poll() is None, "headcald still runs")
    finally:
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        log.thread.join(timeout=5)
        close(net, timers, [rot, lin])
    print("headcald's log:")
    sys.stdout.write("".join("  | %s\n" % l for _, l in log.lines[-40:]))


# ---- nodes: headcal's simulated nodes against a python-canopen master ----


def expect_abort(code, fn, what):
    try:
        fn()
    except SdoAbortedError as e:
        return check(e.code == code, "%s: abort 0x%08X (got 0x%08X)" % (what, code, e.code))
    return check(False, "%s: abort 0x%08X expected, the transfer succeeded" % (what, code))


def wait_for(rec, t0, can_id, data=None, timeout=5.0):
    end = time.time() + timeout
    while time.time() < end:
        for f in rec.since(t0, can_id):
            if data is None or f[2] == data:
                return f
        time.sleep(0.01)
    return None


def test_nodes(can_node, eds_dir):
    net, rec = network()
    t0 = time.time() - 1
    proc = subprocess.Popen([can_node, "--if", CHANNEL, "--factory",
                             "--node", "5:8192:33554432:1000:7",
                             "--linear-node", "6:1000:5000:3"],
                            stdout=subprocess.PIPE, text=True)
    try:
        check(proc.stdout.readline().startswith("READY"), "can_node is ready")
        check(wait_for(rec, t0, 0x705, b"\x00") and wait_for(rec, t0, 0x706, b"\x00"),
              "both nodes sent their boot-up")
        rot = net.add_node(5, os.path.join(eds_dir, "headcal-encoder-rotary.eds"))
        lin = net.add_node(6, os.path.join(eds_dir, "headcal-encoder-linear.eds"))
        for n in (rot, lin):
            n.sdo.RESPONSE_TIMEOUT = 3.0
        nodes_checks(net, rec, rot, lin)
    finally:
        proc.terminate()
        proc.wait(timeout=20)
        net.disconnect()


def every_variable(node):
    for obj in node.object_dictionary.values():
        if isinstance(obj, odm.ODVariable):
            yield obj
        else:
            yield from obj.values()


def nodes_checks(net, rec, rot, lin):
    # every object of the EDS, read from the node, against the EDS's default
    for node, name in ((rot, "rotary"), (lin, "linear")):
        n = bad = 0
        for v in every_variable(node):
            raw = node.sdo.upload(v.index, v.subindex)
            got = v.decode_raw(raw)
            want = 1000 if node is rot and v.index == 0x6004 else \
                5000 if v.index == 0x6004 else v.default
            n += 1
            if got != want:
                bad += 1
                print("  %04Xh:%02X %s: node %r, EDS %r" % (v.index, v.subindex, v.name, got, want))
        check(n >= 25 and bad == 0, "%s node: %d objects read, all as its EDS says "
              "(6004h the joint's position before any SYNC)" % (name, n))
    check(rot.sdo[0x1008].raw == "headcal simulated CiA 406 encoder",
          "1008h by segmented upload")
    # the abort codes
    expect_abort(0x06020000, lambda: rot.sdo.upload(0x2000, 0), "2000h does not exist")
    expect_abort(0x06090011, lambda: rot.sdo.upload(0x1018, 7), "1018h:07 does not exist")
    expect_abort(0x06020000, lambda: lin.sdo.upload(0x6001, 0), "no 6001h on a linear node")
    expect_abort(0x06010002, lambda: rot.sdo.download(0x6001, 0, b"\0\x10\0\0"),
                 "6001h is read-only")
    expect_abort(0x06010002, lambda: rot.sdo.download(0x1008, 0, b"renamed!"),
                 "1008h is const (segmented download)")
    expect_abort(0x06070012, lambda: rot.sdo.download(0x1017, 0, b"\x10\0\0\0"),
                 "1017h with 4 bytes: too long")
    # 1017h by segmented download: the heartbeat follows
    rot.sdo.download(0x1017, 0, (50).to_bytes(2, "little"), force_segment=True)
    check(rot.sdo[0x1017].raw == 50, "1017h = 50 by segmented download, read back")
    t = time.time()
    time.sleep(0.8)
    hb = rec.since(t + 0.1, 0x705)
    iv = intervals_ms(hb)
    check(iv and 35 <= statistics.median(iv) <= 75 and all(f[2] == b"\x7f" for f in hb),
          "heartbeat every 50 ms, pre-operational: median %.1f ms" % (
              statistics.median(iv) if iv else 0))
    # pre-operational: no TPDO; operational: the event timer (set to 20 ms) without SYNC
    rot.sdo[0x1800][5].raw = 20
    check(rot.sdo[0x1800][5].raw == 20, "1800h:05 event timer = 20 ms")
    check(not rec.since(t, 0x185), "no TPDO while pre-operational")
    rot.nmt.state = "OPERATIONAL"
    t = time.time()
    time.sleep(0.6)
    ev = rec.since(t + 0.1, 0x185)
    check(len(ev) >= 12 and all(len(f[2]) == 4 for f in ev),
          "operational, type 254: %d TPDOs in 0.5 s on the 20 ms event timer" % len(ev))
    check(wait_for(rec, t, 0x705, b"\x05"), "the heartbeat says operational")
    expect_abort(0x08000022, lambda: rot.sdo.download(0x1800, 2, b"\x01"),
                 "1800h:02 refused while operational")
    # pre-operational again: move the TPDO to 0x285 on every SYNC, in CiA 301's order
    rot.nmt.state = "PRE-OPERATIONAL"
    expect_abort(0x06090030, lambda: rot.sdo.download(0x1800, 1, (0x285).to_bytes(4, "little")),
                 "the COB-ID of an enabled PDO cannot change")
    expect_abort(0x06010000, lambda: rot.sdo.download(0x1A00, 0, b"\x00"),
                 "the mapping of an enabled PDO cannot change")
    rot.sdo[0x1800][1].raw = 0x80000185
    rot.sdo[0x1A00][0].raw = 0
    expect_abort(0x06040041, lambda: rot.sdo.download(0x1A00, 1, (0x60030020).to_bytes(4, "little")),
                 "6003h cannot be mapped")
    rot.sdo[0x1A00][1].raw = 0x60040020
    rot.sdo[0x1A00][0].raw = 1
    rot.sdo[0x1800][1].raw = 0x80000285
    rot.sdo[0x1800][2].raw = 1
    rot.sdo[0x1800][1].raw = 0x285
    check(rot.sdo[0x1800][1].raw == 0x285 and rot.sdo[0x1800][2].raw == 1,
          "TPDO moved to 0x285, type 1, read back")
    rot.nmt.state = "OPERATIONAL"
    time.sleep(0.2)
    t = time.time()
    start_pos = rot.sdo[0x6004].raw
    for _ in range(20):
        net.sync.transmit()
        time.sleep(0.04)
    time.sleep(0.2)
    tp = rec.since(t, 0x285)
    # one per SYNC; of two SYNCs queued at once (this VM is slow) a node answers the last only
    check(18 <= len(tp) <= 20 and not rec.since(t, 0x185),
          "type 1: %d TPDOs on 0x285 for 20 SYNCs, none on 0x185 or between SYNCs" % len(tp))
    pos = [int.from_bytes(f[2], "little") for f in tp]
    check(pos and all((p - 1000) % 7 == 0 for p in pos) and
          all(a < b for a, b in zip(pos, pos[1:])) and pos[0] > start_pos,
          "each TPDO carries base + step * SYNC count (%s...)" % pos[:3])
    check(rot.sdo[0x6004].raw == pos[-1] if pos else False,
          "6004h read after the SYNCs is the joint's position")
    # stopped: no SDO, no TPDO; the heartbeat goes on
    rot.nmt.state = "STOPPED"
    t = time.time()
    check(wait_for(rec, t, 0x705, b"\x04"), "the heartbeat says stopped")
    rot.sdo.RESPONSE_TIMEOUT = 0.5
    try:
        rot.sdo.upload(0x1000, 0)
        check(False, "no SDO while stopped")
    except SdoCommunicationError:
        check(True, "no SDO while stopped")
    rot.sdo.RESPONSE_TIMEOUT = 3.0
    net.sync.transmit()
    time.sleep(0.2)
    check(not rec.since(t, 0x285), "no TPDO on SYNC while stopped")
    # reset: boot-up, and the power-on values again
    t = time.time()
    rot.nmt.state = "RESET"
    check(wait_for(rec, t, 0x705, b"\x00"), "reset node: boot-up")
    check(rot.sdo[0x1017].raw == 0 and rot.sdo[0x1800][1].raw == 0x185 and
          rot.sdo[0x1800][2].raw == 254, "reset node: 1017h, 1800h back to their EDS defaults")
    # the linear node's objects: writable heartbeat, its step
    lin.sdo[0x1017].raw = 30
    check(lin.sdo[0x1017].raw == 30 and lin.sdo[0x6005][1].raw == 1000 and
          lin.sdo[0x1000].raw == 0x00080196, "linear node: 1017h written, 6005h:01 = 1000 nm, "
          "1000h absolute linear")


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "master":
        test_master(sys.argv[2])
    elif len(sys.argv) == 3 and sys.argv[1] == "reboot":
        test_reboot(sys.argv[2])
    elif len(sys.argv) == 4 and sys.argv[1] == "nodes":
        test_nodes(sys.argv[2], sys.argv[3])
    else:
        print(__doc__, file=sys.stderr)
        return 2
    print("%d failed" % len(failures) if failures else "all passed", flush=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
