#!/usr/bin/env bash
# Instructions per controller cycle, counted by callgrind (repeatable where wall time is not):
# gazestab_bench --replay-cycles=N replays BM_Cycle_Controller's recorded stabilizing window
# (tests/bench/cycle_replay.hpp); only CycleReplay::cycle() is collected, so the recording in
# the simulated head is not counted. Prints the total per cycle and the top functions (self).
#   tools/perf/callgrind-cycle.sh [BUILD_DIR] [CYCLES]     (defaults: build, 2000)
set -euo pipefail
build="${1:-build}"
cycles="${2:-2000}"
bench="$build/tests/bench/gazestab_bench"
[ -x "$bench" ] || { echo "callgrind-cycle: no $bench (build the gazestab_bench target)" >&2; exit 1; }
command -v valgrind >/dev/null || { echo "callgrind-cycle: valgrind missing (tools/install-deps.sh)" >&2; exit 1; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
valgrind --tool=callgrind --callgrind-out-file="$out/callgrind.out" \
  --toggle-collect='gazestab::bench::CycleReplay::cycle()' \
  "$bench" --replay-cycles="$cycles" >"$out/stdout" 2>"$out/stderr" \
  || { cat "$out/stdout" "$out/stderr" >&2; exit 1; }
replayed="$(sed -n 's/^replayed cycles \([0-9]*\).*/\1/p' "$out/stdout")"
total="$(sed -n 's/^totals: *\([0-9]*\)/\1/p' "$out/callgrind.out")"
cat "$out/stdout"
echo "instructions per controller cycle: $((total / replayed)) ($total over $replayed cycles)"
echo "top functions, self instructions per cycle:"
callgrind_annotate --threshold=90 "$out/callgrind.out" 2>/dev/null |
  awk -v n="$replayed" '/^ *[0-9,]+ +\([ 0-9.]+%\) +[^ ]/ && !/PROGRAM TOTALS/ {
      ir = $1; gsub(",", "", ir); $1 = ""; $2 = ""; sub(/^ +/, "");
      gsub(/\(anonymous namespace\)/, "{anon}"); sub(/\(.*$/, ""); sub(/^[^:]*:/, "");
      printf "  %8.0f  %s\n", ir / n, $0 }' | head -25
