#!/usr/bin/env python3
"""headcal export against an independent implementation of the rotation conventions (SciPy's
Rotation): a stored result with a head offset, a [tool] orientation and an [export] flange
mapping that are all non-trivial, every format written by the real `headcal export`, parsed
back and compared with the tool frame SciPy computes. The orientation is chosen so that the
conventions differ (ZYX vs XYZ, intrinsic vs extrinsic, w first vs w last): the test also
checks that the wrong reading of each format gives another rotation, so it can fail.

usage: export_scipy.py HEADCAL_BIN"""
import json
import os
import re
import subprocess
import sys
import tempfile

import numpy as np
from scipy.spatial.transform import Rotation

HEADCAL = sys.argv[1]
ID = "20261217T101010Z-000"
TX, TY, TZ = 0.00401974, -0.00246995, 0.0875
SX, SY, CXY = 3.3e-7, 5.2e-7, 4.0e-14
TOOL_RPY = (12.0, -27.0, 41.0)  # deg, fixed x, y, z
FLANGE_RPY = (180.0, 0.0, 35.0)  # the flange's z flipped and turned about the end-link axis
FLANGE_XYZ = (0.001, -0.002, 0.015)

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def rot_close(a, b, tol=1e-8):
    return (a.inv() * b).magnitude() < tol


def run(state, conf, fmt, *extra):
    out = subprocess.run([HEADCAL, "export", "--config", conf, "--state-dir", state, "--format",
                          fmt, *extra, "latest"], capture_output=True, text=True, timeout=30)
    if out.returncode != 0:
        print(out.stderr)
    check(out.returncode == 0, f"{fmt}: exit status {out.returncode}")
    return out.stdout


def first_comment(text, prefix, fmt):
    line = text.splitlines()[0]
    check(line.startswith(prefix), f"{fmt}: opens with a '{prefix}' comment: {line!r}")
    head = "\n".join(l for l in text.splitlines() if l.startswith(prefix))
    for word in (ID, "robot cell1", "2026-12-17T10:10:10Z", "1 sigma", "units"):
        check(word in head, f"{fmt}: the comment names {word!r}")
    return head


def floats(s):
    return [float(v) for v in re.findall(r"[-+]?\d+\.\d+(?:[eE][-+]?\d+)?", s)]


def main():
    tmp = tempfile.mkdtemp(prefix="headcal-export-")
    state = os.path.join(tmp, "state")
    os.mkdir(state, 0o750)
    result = {"id": ID, "utime": 1797502210000000, "robot": "cell1", "mode": "hold", "ok": True,
              "offset": {"solved": True, "tx_m": TX, "ty_m": TY, "tx_sigma_m": SX,
                         "ty_sigma_m": SY, "t_cov_m2": [SX * SX, CXY, SY * SY]},
              "axes": []}
    with open(os.path.join(state, ID + ".json"), "w") as f:
        json.dump(result, f)
    conf = os.path.join(tmp, "e.conf")
    with open(conf, "w") as f:
        f.write("[robot]\nname = cell1\nkinematics = scara\nl2_m = 0.3\nl3_m = 0.2\n"
                f"[tool]\nz_m = {TZ}\nroll_deg = {TOOL_RPY[0]}\npitch_deg = {TOOL_RPY[1]}\n"
                f"yaw_deg = {TOOL_RPY[2]}\n"
                f"[export]\nflange_roll_deg = {FLANGE_RPY[0]}\nflange_pitch_deg = "
                f"{FLANGE_RPY[1]}\nflange_yaw_deg = {FLANGE_RPY[2]}\nflange_x_m = "
                f"{FLANGE_XYZ[0]}\nflange_y_m = {FLANGE_XYZ[1]}\nflange_z_m = {FLANGE_XYZ[2]}\n"
                f"tool_number = 3\n[daemon]\nstate_dir = {state}\n")

    # what the tool frame is in the flange frame, by SciPy: T_FT = T_EF^-1 T_ET
    r_et = Rotation.from_euler("xyz", TOOL_RPY, degrees=True)  # lower case: extrinsic
    r_ef = Rotation.from_euler("xyz", FLANGE_RPY, degrees=True)
    r_ft = r_ef.inv() * r_et
    p_ft = r_ef.inv().apply(np.array([TX, TY, TZ]) - np.array(FLANGE_XYZ))
    cov = np.array([[SX * SX, CXY, 0], [CXY, SY * SY, 0], [0, 0, 0]])
    m = r_ef.inv().as_matrix()
    sig = np.sqrt(np.diag(m @ cov @ m.T))

    # the chosen orientation tells the conventions apart
    zyx = r_ft.as_euler("ZYX", degrees=True)
    check(not rot_close(Rotation.from_euler("XYZ", zyx[::-1], degrees=True), r_ft, 1e-3),
          "the test orientation separates intrinsic from extrinsic")
    q = r_ft.as_quat()  # x y z w
    check(not rot_close(Rotation.from_quat([q[3], q[0], q[1], q[2]]), r_ft, 1e-3),
          "the test orientation separates w-first from w-last")

    # kuka: A about z, B about y, C about x: intrinsic Z-Y'-X''
    out = run(state, conf, "kuka")
    head = first_comment(out, ";", "kuka")
    check(f"x {sig[0] * 1e3:.4g} mm" in head, f"kuka: sigma x {sig[0] * 1e3:.4g} mm in {head!r}")
    mt = re.search(r"\$TOOL_DATA\[(\d+)\]=\{X ([^,]+),Y ([^,]+),Z ([^,]+),A ([^,]+),B ([^,]+),"
                   r"C ([^}]+)\}", out)
    check(mt is not None, "kuka: $TOOL_DATA line")
    if mt:
        v = [float(x) for x in mt.groups()[1:]]
        check(mt.group(1) == "3", "kuka: tool number from [export]")
        check(np.allclose(v[:3], p_ft * 1e3, atol=2e-6), f"kuka: XYZ {v[:3]} vs {p_ft * 1e3}")
        check(rot_close(Rotation.from_euler("ZYX", v[3:], degrees=True), r_ft),
              "kuka: ABC as intrinsic ZYX")
        check(not rot_close(Rotation.from_euler("XYZ", v[3:], degrees=True), r_ft, 1e-3),
              "kuka: ABC is not intrinsic XYZ")
    out = run(state, conf, "kuka", "--tool", "7")
    check("$TOOL_DATA[7]=" in out, "kuka: --tool")

    # fanuc: W about x, P about y, R about z, fixed axes
    out = run(state, conf, "fanuc")
    first_comment(out, "!", "fanuc")
    mt = re.search(r"UTOOL\[3\] X (\S+) Y (\S+) Z (\S+) W (\S+) P (\S+) R (\S+)", out)
    check(mt is not None, "fanuc: UTOOL line")
    if mt:
        v = [float(x) for x in mt.groups()]
        check(np.allclose(v[:3], p_ft * 1e3, atol=2e-6), "fanuc: XYZ")
        check(rot_close(Rotation.from_euler("xyz", v[3:], degrees=True), r_ft),
              "fanuc: WPR as extrinsic xyz")

    # abb: quaternion q1 = w
    out = run(state, conf, "abb", "--name", "tProbe")
    first_comment(out, "!", "abb")
    mt = re.search(r"PERS tooldata tProbe:=\[TRUE,\[\[([^\]]+)\],\[([^\]]+)\]\],\[", out)
    check(mt is not None, "abb: tooldata line with --name")
    if mt:
        p = [float(x) for x in mt.group(1).split(",")]
        w, x, y, z = [float(x) for x in mt.group(2).split(",")]
        check(np.allclose(p, p_ft * 1e3, atol=2e-6), "abb: position")
        check(rot_close(Rotation.from_quat([x, y, z, w]), r_ft), "abb: q1 = w")

    # ur: rotation vector
    out = run(state, conf, "ur")
    first_comment(out, "#", "ur")
    mt = re.search(r"^p\[(.*)\]$", out, re.M)
    check(mt is not None, "ur: p[...] line")
    if mt:
        v = [float(x) for x in mt.group(1).split(",")]
        check(np.allclose(v[:3], p_ft, atol=2e-9), "ur: position in m")
        check(rot_close(Rotation.from_rotvec(v[3:]), r_ft), "ur: rotation vector")

    # urdf: rpy about fixed x, y, z
    out = run(state, conf, "urdf")
    first_comment(out, "<!--", "urdf")
    mt = re.search(r'<origin xyz="([^"]+)" rpy="([^"]+)"/>', out)
    check(mt is not None and '<parent link="flange"/>' in out, "urdf: origin, parent")
    if mt:
        check(np.allclose(floats(mt.group(1)), p_ft, atol=2e-9), "urdf: xyz")
        check(rot_close(Rotation.from_euler("xyz", floats(mt.group(2))), r_ft), "urdf: rpy")

    # ros: quaternion x y z w
    out = run(state, conf, "ros")
    first_comment(out, "#", "ros")
    mt = re.search(r"translation: \{x: (\S+), y: (\S+), z: (\S+)\}\s+rotation: \{x: (\S+), "
                   r"y: (\S+), z: (\S+), w: (\S+)\}", out)
    check(mt is not None and "frame_id: flange" in out, "ros: transform")
    if mt:
        v = [float(x) for x in mt.groups()]
        check(np.allclose(v[:3], p_ft, atol=2e-9), "ros: translation")
        check(rot_close(Rotation.from_quat(v[3:]), r_ft), "ros: quaternion x y z w")

    # json
    out = run(state, conf, "json")
    doc = json.loads(out)
    check(ID in doc["comment"] and doc["id"] == ID, "json: comment and id")
    check(np.allclose(doc["translation_m"], p_ft, atol=1e-15), "json: translation")
    check(np.allclose(doc["translation_sigma_m"], sig, atol=1e-18), "json: sigma")
    check(rot_close(Rotation.from_matrix(doc["rotation_matrix"]), r_ft, 1e-12), "json: matrix")
    qw = doc["quaternion_wxyz"]
    check(rot_close(Rotation.from_quat(qw[1:] + qw[:1]), r_ft, 1e-12), "json: quaternion")

    # an unknown format and an unknown [export] key are refused
    bad = subprocess.run([HEADCAL, "export", "--config", conf, "--format", "staubli", "latest"],
                         capture_output=True, text=True)
    check(bad.returncode == 2, "unknown format: exit 2")
    with open(conf, "a") as f:
        f.write("flange_spin_deg = 3\n")
    bad = subprocess.run([HEADCAL, "export", "--config", conf, "--format", "kuka", "latest"],
                         capture_output=True, text=True)
    check(bad.returncode == 2 and "e.conf:" in bad.stderr, f"unknown key: {bad.stderr!r}")

    print("export_scipy:", "FAILED " + str(len(failures)) if failures else "ok")
    return 1 if failures else 0


sys.exit(main())
