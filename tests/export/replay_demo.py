#!/usr/bin/env python3
"""headcal replay against real calibrations: `headcal demo` calibrates each simulated cell once
(the SCARA's examples/cell.conf in its config's mode, hold; the six-joint arm's
examples/arm6-cell.conf in reapproach mode, where the wrist roll the approach does not move keeps
its error: held_mask; the arm's flange faces down: the mirrored frame), headcald stores the
result, then
 - replayed with the config it was made with, every stored quantity comes back within 1e-12;
 - with gauge_x's scale changed by k, the x half-difference becomes k times the stored one, the
   x half-sum k hs - direction (k - 1) offset, the y axis is untouched, and the head offset is
   what an independent least-squares solve of the stored readings, scaled, gives (numpy; for
   the arm, ty mirrored back: its end-link axis points down);
 - --store saves the replay as a new result marked replay_of, the stored one byte for byte
   unchanged, and the stored replay replays to itself.

usage: replay_demo.py HEADCAL_BIN [SOURCE_DIR]"""
import glob
import hashlib
import json
import math
import os
import re
import subprocess
import sys
import tempfile

import numpy as np

HEADCAL = sys.argv[1]
SRC = sys.argv[2] if len(sys.argv) > 2 else os.path.join(os.path.dirname(__file__), "..", "..")
K = 1.001
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def replay(conf, state, src, *extra):
    out = subprocess.run([HEADCAL, "replay", "--config", conf, "--state-dir", state, "--json",
                          *extra, src], capture_output=True, text=True, timeout=60)
    check(out.returncode == 0, f"replay {src} with {conf}: exit {out.returncode}: {out.stderr}")
    return json.loads(out.stdout), out.stderr


def q(doc):
    return {e["name"]: e for e in doc["quantities"]}


def ls_offset(result, off_x, dir_x, k=K):
    """tx, ty from the stored readings by least squares (docs/method.md, hc_eval.h's model),
    gauge_x's readings scaled by k about its decoding."""
    rows, rhs = [], []
    for ax in result["axes"]:
        for p in ax["readings"]:
            u = [p["u1_m"], p["u2_m"]]
            if ax["axis"] == "x":
                u = [k * v - dir_x * (k - 1) * off_x for v in u]
            eps = math.remainder(p["theta2_rad"] - p["theta1_rad"] - math.pi, 2 * math.pi)
            d = ((u[0] - u[1]) - (p["axis1_m"] - p["axis2_m"])) / (2 * math.cos(eps / 2))
            th = p["theta1_rad"] + eps / 2
            rows.append([math.cos(th), -math.sin(th)] if ax["axis"] == "x"
                        else [math.sin(th), math.cos(th)])
            rhs.append(d)
    return np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)[0]


def cell(name, config, mode, hand):
    """One demo of the cell, its result replayed; hand: -1 when the end-link axis points down
    (the evaluation solves for (tx, -ty))."""
    work = tempfile.mkdtemp(prefix="headcal-replay-")
    state = os.path.join(work, "state")
    args = [HEADCAL, "demo", "--workdir", work, "--state-dir", state, "--repeats", "2"]
    if config:
        args += ["--config", os.path.join(SRC, config)]
    if mode:
        args += ["--mode", mode]
    demo = subprocess.run(args, capture_output=True, text=True, timeout=240)
    check(demo.returncode == 0, f"{name} demo: exit {demo.returncode}: {demo.stderr[-2000:]}")
    files = sorted(glob.glob(os.path.join(state, "*.json")))
    check(len(files) == 1, f"{name}: one stored result: {files}")
    if failures:
        return
    with open(files[0], "rb") as f:
        raw = f.read()
    stored = json.loads(raw)
    rid = stored["id"]
    conf = os.path.join(work, "cell.conf")
    check(stored["mode"] == (mode or "hold"), f"{name}: mode {stored['mode']}")

    # 1. the config it was made with: every quantity within 1e-12
    doc, _ = replay(conf, state, rid)
    check(len(doc["quantities"]) >= 30, f"{name}: {len(doc['quantities'])} quantities compared")
    worst = doc["max_abs_difference"]
    check(worst is not None and worst <= 1e-12, f"{name}: same config: largest difference {worst}")
    print(f"{name} ({stored['mode']}): same config: {len(doc['quantities'])} quantities, "
          f"largest difference {worst:.3e}")
    doc2, _ = replay(conf, state, files[0])  # RESULT.json
    check(doc2["max_abs_difference"] <= 1e-12, f"{name}: RESULT.json: the same")

    # 2. gauge_x's scale times K
    ax = {a["axis"]: a for a in stored["axes"]}
    sx, ox, dx = ax["x"]["sensor_scale"], ax["x"]["sensor_offset_m"], ax["x"]["sensor_direction"]
    t1 = ls_offset(stored, ox, dx, 1.0)
    for i, key in enumerate(("tx_m", "ty_m")):
        want = (1, hand)[i] * t1[i]
        check(abs(stored["offset"][key] - want) <= 1e-12,
              f"{name}: stored {key} {stored['offset'][key]} vs least squares {want}")
    text = open(conf).read()
    sec = text.index("[sensor gauge_x]")
    m = re.compile(r"^scale = (\S+)", re.M).search(text, sec)
    check(m is not None and float(m.group(1)) == sx, f"{name}: gauge_x's scale in cell.conf")
    scaled = os.path.join(work, "scaled.conf")
    with open(scaled, "w") as f:
        f.write(text[:m.start()] + f"scale = {sx * K!r}" + text[m.end():])
    doc, _ = replay(scaled, state, rid)
    v = q(doc)
    hd, hs = ax["x"]["half_difference_m"], ax["x"]["half_sum_m"]
    got = v["axes.x.half_difference_m"]["replayed"]
    check(abs(got - K * hd) <= 1e-12, f"{name}: x half-difference {got} vs K * {hd}")
    got = v["axes.x.half_sum_m"]["replayed"]
    check(abs(got - (K * hs - dx * (K - 1) * ox)) <= 1e-12, f"{name}: x half-sum {got}")
    for qn in ("axes.y.half_difference_m", "axes.y.half_sum_m", "axes.y.end_angle_rad",
               "offset.tx_sigma_m", "axes.x.end_angle_rad"):
        check(abs(v[qn]["difference"]) <= 1e-15, f"{name}: {qn} unchanged: {v[qn]}")
    t = ls_offset(stored, ox, dx)
    for i, qn in enumerate(("offset.tx_m", "offset.ty_m")):
        got = v[qn]["replayed"]
        want = (1, hand)[i] * t[i]
        check(abs(got - want) <= 1e-12, f"{name}: {qn}: {got} vs least squares {want}")
    check(abs(v["offset.tx_m"]["difference"]) > 1e-6,
          f"{name}: the scale moved tx (the test can fail)")
    print(f"{name}: scale x {K}: tx {v['offset.tx_m']['stored']:.9f} -> "
          f"{v['offset.tx_m']['replayed']:.9f} (least squares {t[0]:.9f})")

    # 3. --store: a new result, the old one untouched
    doc, err = replay(scaled, state, rid, "--store")
    files2 = sorted(glob.glob(os.path.join(state, "*.json")))
    check(len(files2) == 2, f"{name}: --store adds one result: {files2}")
    with open(files[0], "rb") as f:
        check(f.read() == raw, f"{name}: the stored result is unchanged")
    new = [p for p in files2 if p != files[0]]
    if new:
        nd = json.load(open(new[0]))
        check(nd["replay_of"] == rid and nd["id"] != rid, f"{name}: marked replay_of")
        check(nd["offset"]["tx_m"] == v["offset.tx_m"]["replayed"],
              f"{name}: stores the replayed tx")
        d3, _ = replay(scaled, state, nd["id"])
        check(d3["max_abs_difference"] <= 1e-12,
              f"{name}: the stored replay replays to itself: {d3['max_abs_difference']}")


def main():
    cell("scara", None, None, 1)
    cell("arm6", "examples/arm6-cell.conf", "reapproach", -1)
    print("replay_demo:", "FAILED " + str(len(failures)) if failures else "ok")
    return 1 if failures else 0


sys.exit(main())
