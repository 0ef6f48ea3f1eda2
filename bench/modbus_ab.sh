#!/usr/bin/env bash
# The Modbus bench against an older bus layer, in alternation (bench/modbus.md): builds
# build/bench_modbus_ref from this tree's bench/bench_modbus.c with REF's src/modbus.c (and its
# headers) in place of this tree's, then runs the two programs one after the other RUNS times,
# so that both see the machine's load of the same minutes.
#
#   bench/modbus_ab.sh [REF [RUNS [bench_modbus args...]]]     (default: main 3, "2000 10")
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
build=${HEADCAL_BUILD:-$top/build}
ref=${1:-main}
runs=${2:-3}
shift $(($# > 2 ? 2 : $#))
args=("$@")
[ ${#args[@]} -gt 0 ] || args=(2000 10)

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for f in src/modbus.c src/modbus_private.h src/hc_modbus.h; do
	git -C "$top" show "$ref:$f" >"$tmp/$(basename "$f")"
done
cmake --build "$build" --target bench_modbus >/dev/null
libs=$(sed -n '/^build bench_modbus:/,/LINK_LIBRARIES/p' "$build/build.ninja" |
	sed -n 's/^ *LINK_LIBRARIES = //p')
# REF's modbus.c comes before the archives, so the linker takes no modbus.o from them
(cd "$build" && cc -O2 -g -DNDEBUG -pthread -std=gnu11 -I"$tmp" -I"$top/include" \
	-I"$build/include" -I"$top/src" -I"$top/src/sim" -I"$build/lcmtypes/include" \
	-isystem /usr/include/modbus -isystem /usr/include/json-c "$tmp/modbus.c" \
	"$top/bench/bench_modbus.c" -o "$build/bench_modbus_ref" $libs)
for i in $(seq "$runs"); do
	echo "== run $i: $ref"
	"$build/bench_modbus_ref" "${args[@]}"
	echo "== run $i: this tree"
	"$build/bench_modbus" "${args[@]}"
done
