#!/usr/bin/env python3
"""headcal replay against a real calibration: `headcal demo` calibrates the simulated cell
(headcald stores the result), then
 - replayed with the config it was made with, every stored quantity comes back within 1e-12;
 - with gauge_x's scale changed by k, the x half-difference becomes k times the stored one, the
   x half-sum k hs - direction (k - 1) offset, the y axis is untouched, and the head offset is
   what an independent least-squares solve of the stored readings, scaled, gives (numpy);
 - --store saves the replay as a new result marked replay_of, the stored one byte for byte
   unchanged, and the stored replay replays to itself.

usage: replay_demo.py HEADCAL_BIN"""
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


def ls_offset(result, scale_x, off_x, dir_x):
    """tx, ty from the stored readings by least squares (docs/method.md, hc_eval.h's model),
    gauge_x's readings scaled by K about its decoding."""
    rows, rhs = [], []
    for ax in result["axes"]:
        for p in ax["readings"]:
            u = [p["u1_m"], p["u2_m"]]
            if ax["axis"] == "x":
                u = [K * v - dir_x * (K - 1) * off_x for v in u]
            eps = math.remainder(p["theta2_rad"] - p["theta1_rad"] - math.pi, 2 * math.pi)
            d = ((u[0] - u[1]) - (p["axis1_m"] - p["axis2_m"])) / (2 * math.cos(eps / 2))
            th = p["theta1_rad"] + eps / 2
            rows.append([math.cos(th), -math.sin(th)] if ax["axis"] == "x"
                        else [math.sin(th), math.cos(th)])
            rhs.append(d)
    return np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)[0]


def main():
    work = tempfile.mkdtemp(prefix="headcal-replay-")
    state = os.path.join(work, "state")
    demo = subprocess.run([HEADCAL, "demo", "--workdir", work, "--state-dir", state, "--repeats",
                           "2"], capture_output=True, text=True, timeout=240)
    check(demo.returncode == 0, f"demo: exit {demo.returncode}: {demo.stderr[-2000:]}")
    files = sorted(glob.glob(os.path.join(state, "*.json")))
    check(len(files) == 1, f"one stored result: {files}")
    if failures:
        return 1
    with open(files[0], "rb") as f:
        raw = f.read()
    stored = json.loads(raw)
    rid = stored["id"]
    conf = os.path.join(work, "cell.conf")

    # 1. the config it was made with: every quantity within 1e-12
    doc, _ = replay(conf, state, rid)
    check(len(doc["quantities"]) >= 30, f"{len(doc['quantities'])} quantities compared")
    worst = doc["max_abs_difference"]
    check(worst is not None and worst <= 1e-12, f"same config: largest difference {worst}")
    print(f"same config: {len(doc['quantities'])} quantities, largest difference {worst:.3e}")
    doc2, _ = replay(conf, state, files[0])  # RESULT.json
    check(doc2["max_abs_difference"] <= 1e-12, "RESULT.json: the same")

    # 2. gauge_x's scale times K
    ax = {a["axis"]: a for a in stored["axes"]}
    sx, ox, dx = ax["x"]["sensor_scale"], ax["x"]["sensor_offset_m"], ax["x"]["sensor_direction"]
    text = open(conf).read()
    sec = text.index("[sensor gauge_x]")
    m = re.compile(r"^scale = (\S+)", re.M).search(text, sec)
    check(m is not None and float(m.group(1)) == sx, "gauge_x's scale in cell.conf")
    scaled = os.path.join(work, "scaled.conf")
    with open(scaled, "w") as f:
        f.write(text[:m.start()] + f"scale = {sx * K!r}" + text[m.end():])
    doc, _ = replay(scaled, state, rid)
    v = q(doc)
    hd, hs = ax["x"]["half_difference_m"], ax["x"]["half_sum_m"]
    got = v["axes.x.half_difference_m"]["replayed"]
    check(abs(got - K * hd) <= 1e-12, f"x half-difference {got} vs K * {hd}")
    got = v["axes.x.half_sum_m"]["replayed"]
    check(abs(got - (K * hs - dx * (K - 1) * ox)) <= 1e-12, f"x half-sum {got}")
    for name in ("axes.y.half_difference_m", "axes.y.half_sum_m", "axes.y.end_angle_rad",
                 "offset.tx_sigma_m", "axes.x.end_angle_rad"):
        check(abs(v[name]["difference"]) <= 1e-15, f"{name} unchanged: {v[name]}")
    t = ls_offset(stored, sx, ox, dx)
    for i, name in enumerate(("offset.tx_m", "offset.ty_m")):
        got = v[name]["replayed"]
        check(abs(got - t[i]) <= 1e-12, f"{name}: {got} vs least squares {t[i]}")
    check(abs(v["offset.tx_m"]["difference"]) > 1e-6, "the scale moved tx (the test can fail)")
    print(f"scale x {K}: tx {v['offset.tx_m']['stored']:.9f} -> {v['offset.tx_m']['replayed']:.9f}"
          f" (least squares {t[0]:.9f})")

    # 3. --store: a new result, the old one untouched
    doc, err = replay(scaled, state, rid, "--store")
    files2 = sorted(glob.glob(os.path.join(state, "*.json")))
    check(len(files2) == 2, f"--store adds one result: {files2}")
    with open(files[0], "rb") as f:
        check(f.read() == raw, "the stored result is unchanged")
    new = [p for p in files2 if p != files[0]]
    if new:
        nd = json.load(open(new[0]))
        check(nd["replay_of"] == rid and nd["id"] != rid, "marked replay_of")
        check(nd["offset"]["tx_m"] == v["offset.tx_m"]["replayed"], "stores the replayed tx")
        d3, _ = replay(scaled, state, nd["id"])
        check(d3["max_abs_difference"] <= 1e-12,
              f"the stored replay replays to itself: {d3['max_abs_difference']}")
    print("replay_demo:", "FAILED " + str(len(failures)) if failures else "ok")
    return 1 if failures else 0


sys.exit(main())
