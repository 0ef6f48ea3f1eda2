#!/usr/bin/env bash
# Several cells on one host (bench/calibration.md, "Several cells on one host"): N simulated
# cells and their headcald, each pair in its own network namespace (bench_calibration makes
# one per run), calibrating at the same time; against a lone calibration just before and just
# after. Prints each wall time, its ratio to the lone ones' mean, and each daemon's idle CPU.
#
#   bench/scale.sh [N [IDLE_S]]        (default 8 10); CONFIG=examples/cell.conf by default
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
build=${HEADCAL_BUILD:-$top/build}
config=${CONFIG:-$top/examples/cell.conf}
n=${1:-8}
idle=${2:-10}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

one() { "$build/bench_calibration" --config "$config" --runs 1 --idle "$idle" >"$1" 2>&1; }
wall() { awk '$1 == "1" && NF >= 8 { print $2 }' "$1"; }
idlecpu() { sed -n 's/^headcald idle: \([0-9.]*\)% .*/\1/p' "$1"; }

one "$tmp/lone1"
pids=()
for i in $(seq "$n"); do
	one "$tmp/at-once-$i" &
	pids+=($!)
done
for p in "${pids[@]}"; do wait "$p" || echo "a run failed: $p" >&2; done
one "$tmp/lone2"

l1=$(wall "$tmp/lone1")
l2=$(wall "$tmp/lone2")
lone=$(echo "$l1 $l2" | awk '{ print ($1 + $2) / 2 }')
printf "lone: %s s before, %s s after (mean %s s); idle CPU %s %%, %s %% of one CPU\n" \
	"$l1" "$l2" "$lone" "$(idlecpu "$tmp/lone1")" "$(idlecpu "$tmp/lone2")"
printf "%4s %9s %9s %12s\n" "cell" "wall_s" "ratio" "idle_cpu_%"
for i in $(seq "$n"); do
	w=$(wall "$tmp/at-once-$i")
	if [ -z "$w" ]; then
		echo "cell $i: no result:"
		sed 's/^/    /' "$tmp/at-once-$i"
		continue
	fi
	printf "%4d %9s %9.3f %12s\n" "$i" "$w" "$(echo "$w $lone" | awk '{ print $1 / $2 }')" \
		"$(idlecpu "$tmp/at-once-$i")"
done
