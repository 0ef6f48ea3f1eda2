"""Decode the C encoder's samples (lcm_encode_samples DIR) with the generated Python types:
each must decode (same fingerprint), carry the values C put in, and encode back to the same
bytes. Usage: decode_samples.py DIR LCMDIR (every struct in LCMDIR/*.lcm that is not only an
element of another type must have a sample)."""
import glob
import os
import re
import sys

import headcal

UTIME = 1765587723000042

d, lcmdir = sys.argv[1], sys.argv[2]
types = []
for f in sorted(glob.glob(os.path.join(lcmdir, "*.lcm"))):
    types += re.findall(r"^\s*struct\s+(\w+)", open(f).read(), re.M)
elements = {"plan_axis_t", "result_axis_t"}  # reached through plan_t and result_t
failed = 0
for t in types:
    path = os.path.join(d, t + ".bin")
    if t in elements:
        continue
    if not os.path.exists(path):
        print(f"FAIL {t}: no sample from C")
        failed += 1
        continue
    data = open(path, "rb").read()
    msg = getattr(headcal, t).decode(data)
    ok = msg.utime == UTIME and msg.robot == "scara1" and msg.encode() == data
    if t == "plan_t":
        ok = ok and msg.axes[0].curve_error == (1e-6, 2e-6, 3e-6)
    if t == "result_t":
        ok = ok and msg.axes[0].sensor_id == "y0" and msg.axes[0].raw2 == (30000, -29900)
        ok = ok and msg.kind == "verify" and msg.reference_id == "20261212T080000Z-000"
        ok = ok and msg.passed is False and list(msg.checked_name) == ["registration_y", "ty"]
        ok = ok and list(msg.difference) == [-7.5e-6, 0.25e-6] and list(msg.tolerance) == [4e-6, 3e-6]
    if t == "cycle_status_t":
        ok = ok and msg.drift == "registration_x"
    if t == "joint_state_t":
        ok = ok and list(msg.name) == ["q1", "q2", "q3", "q4"] and msg.valid[2] is False
    print(("ok  " if ok else "FAIL") + f" {t}: {len(data)} bytes")
    failed += not ok
n = len([t for t in types if t not in elements])
print(f"{n - failed} passed, {failed} failed")
sys.exit(1 if failed else 0)
