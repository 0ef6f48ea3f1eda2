#!/usr/bin/env bash
# Calibration time against the accuracy asked for (bench/calibration.md, "Stopping at an
# accuracy"): the simulated cell of CONFIG calibrated with fixed repeats and with
# [cycle] target_sigma_um = each TARGET (max_repeats MAX), RUNS runs of each, the cases in
# turn within every round so that they see the same load.
#
#   bench/calibration_accuracy.sh [RUNS [MAX [TARGET...]]]   (default: 2 10 1 0.5)
#   CONFIG=examples/cell.conf by default; MODE=hold|reapproach sets [cycle] mode for every case
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
build=${HEADCAL_BUILD:-$top/build}
config=${CONFIG:-$top/examples/cell.conf}
runs=${1:-2}
max=${2:-10}
shift $(($# > 2 ? 2 : $#))
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(1 0.5)

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# MODE replaces the [cycle] section's mode line (or adds one)
awk -v mode="${MODE:-}" '
	/^\[/ { incycle = /^\[cycle\]/ }
	incycle && mode != "" && /^mode *=/ { next }
	{ print }
	/^\[cycle\]/ && mode != "" { print "mode = " mode }' "$config" >"$tmp/fixed.conf"
cases=(fixed)
for t in "${targets[@]}"; do
	# the keys go at the top of the config's [cycle] section
	awk -v t="$t" -v m="$max" '{ print } /^\[cycle\]/ { print "target_sigma_um = " t; print "max_repeats = " m }' \
		"$tmp/fixed.conf" >"$tmp/target-$t.conf"
	grep -q "^target_sigma_um = $t" "$tmp/target-$t.conf" || { echo "no [cycle] in $config" >&2; exit 2; }
	cases+=("target-$t")
done
for r in $(seq "$runs"); do
	for c in "${cases[@]}"; do
		echo "== round $r: $c"
		"$build/bench_calibration" --config "$tmp/$c.conf" --runs 1 --idle 1 | grep -v "^config "
	done
done
