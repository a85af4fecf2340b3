#!/usr/bin/env bash
# tools/timing/compare-cyclictest.sh [RATE_HZ] [SECONDS] [RUNS]: wake-up latency of the gazestab
# loop beside the kernel's own, on the same machine: alternately, RUNS times each (default 3),
#   cyclictest -m -p80 -i<period> -l<N> -h<max> -q                  (rt-tests)
#   gazestab bench-loop --rate RATE --duration SECONDS --histogram   (the simulated head, SCHED_FIFO 80)
# at RATE Hz (default 1000) for SECONDS each (default 30), then writes docs/performance.md's
# "cyclictest" table (min / p50 / p99 / p99.9 / max per run) and docs/performance-latency.png
# (both programs' histograms on a log-count axis). Needs root or RLIMIT_RTPRIO for SCHED_FIFO.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
gazestab="${GAZESTAB:-$root/build/bin/gazestab}"
rate="${1:-1000}"
seconds="${2:-30}"
runs="${3:-3}"
max_us=10000  # as gazestab's histogram: 1-us bins to 10 ms (src/loop/histogram.hpp)
period_us=$((1000000 / rate))
loops=$((rate * seconds))
command -v cyclictest >/dev/null || { echo "compare-cyclictest: no cyclictest (apt-get install rt-tests)" >&2; exit 1; }
out="$(mktemp -d /tmp/gazestab-compare-XXXXXX)"
trap 'rm -rf "$out"' EXIT
results=()
for run in $(seq 1 "$runs"); do
  echo "compare-cyclictest: run $run: cyclictest, then gazestab ($rate Hz, $seconds s each)" >&2
  cyclictest -m -p80 -i"$period_us" -l"$loops" -h"$max_us" -q >"$out/cyclictest-$run.txt"
  "$gazestab" bench-loop --config "$root/config/sim.toml" --rate "$rate" --duration "$seconds" \
    --json "$out/gazestab-$run.json" --histogram "$out/gazestab-$run.txt" >/dev/null
  results+=("cyclictest:$out/cyclictest-$run.txt" "gazestab:$out/gazestab-$run.txt")
done
"$root/tools/timing/perf_report.py" cyclictest "$root/docs/performance.md" \
  "$root/docs/performance-latency.png" "${results[@]}"
echo "compare-cyclictest: table written into docs/performance.md, plot docs/performance-latency.png" >&2
