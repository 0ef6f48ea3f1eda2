#!/bin/sh
# Whole-calibration wall time against the waits it cannot avoid (motion, settling, probe,
# sensor sampling), and headcald's idle CPU and memory, on the simulated cell.
# Run it in a private network namespace (real LCM multicast on lo):
#   unshare -rn sh -c 'ip link set lo up; ip route add 224.0.0.0/4 dev lo; bench/daemon_cycle.sh BUILD'
set -eu
B=${1:-build}
SRC=$(cd "$(dirname "$0")/.." && pwd)
D=$(mktemp -d /tmp/hc-bench-XXXXXX)
mkdir -p "$D/bus"
sed -e "s|bus = /tmp/headcal-cell/can|bus = $D/bus|" \
    -e "s|state_dir = /tmp/headcal-cell/state|state_dir = $D/state|" \
    -e "s|truth_file = /tmp/headcal-cell/truth.json|truth_file = $D/truth.json|" \
    "$SRC/examples/cell.conf" > "$D/cell.conf"
mkfifo "$D/ready"
"$B/headcal" sim --config "$D/cell.conf" --quiet --ready-fd 3 3>"$D/ready" 2>"$D/sim.log" &
SIM=$!
read -r _ < "$D/ready" # the sim serves
"$B/headcald" --config "$D/cell.conf" 2>"$D/d.log" &
DMN=$!
# headcald publishes its status only once it is ready (READY=1)
until "$B/headcal" status --config "$D/cell.conf" >/dev/null 2>&1; do :; done
TCK=$(getconf CLK_TCK)
cpu() { awk '{print $14 + $15}' /proc/$DMN/stat; }
c0=$(cpu); t0=$(date +%s.%N)
"$B/headcal" status --config "$D/cell.conf" >/dev/null # idle: 10 s of nothing to do
sleep 10
c1=$(cpu); t1=$(date +%s.%N)
rss=$(awk '/VmRSS/ {print $2}' /proc/$DMN/status)
hwm=$(awk '/VmHWM/ {print $2}' /proc/$DMN/status)
"$B/headcal" start --config "$D/cell.conf" --wait >/dev/null
"$B/headcal" show --config "$D/cell.conf" --json latest > "$D/result.json"
kill $DMN; wait $DMN || true
kill $SIM; wait $SIM || true
/usr/bin/python3 - "$D/result.json" "$c0" "$c1" "$t0" "$t1" "$TCK" "$rss" "$hwm" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
c0, c1, t0, t1, tck = (float(x) for x in sys.argv[2:7])
t = r["time_s"]
print("calibration: %d readings, wall %.2f s; waiting on robot and sensors %.2f s; "
      "daemon's own %.3f s (%.1f %%)" % (
      sum(len(a["readings"]) * 2 for a in r["axes"]), t["total_s"], t["waiting_s"],
      t["total_s"] - t["waiting_s"], 100 * (t["total_s"] - t["waiting_s"]) / t["total_s"]))
for k in sorted(t):
    if k not in ("total_s", "waiting_s") and t[k] > 0:
        print("  %-13s %7.3f s" % (k, t[k]))
print("idle: %.2f %% of one CPU over %.1f s; RSS %s kB (peak %s kB)" % (
      100 * (c1 - c0) / tck / (t1 - t0), t1 - t0, sys.argv[7], sys.argv[8]))
PY
rm -rf "$D"
