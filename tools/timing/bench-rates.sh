#!/usr/bin/env bash
# tools/timing/bench-rates.sh [SECONDS] [RATE...]: `gazestab bench-loop` on the simulated head at
# each rate (default 100 250 500 1000 2000 4000 Hz, 10 s each), then the scaling table (control
# thread CPU time per second, per cycle, missed periods, wake-up and compute p99) written into
# docs/performance.md between its "rates" markers. Run it on an otherwise idle machine.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
gazestab="${GAZESTAB:-$root/build/bin/gazestab}"
seconds="${1:-10}"
shift || true
rates=("$@")
[ ${#rates[@]} -gt 0 ] || rates=(100 250 500 1000 2000 4000)
out="$(mktemp -d /tmp/gazestab-rates-XXXXXX)"
trap 'rm -rf "$out"' EXIT
jsons=()
for rate in "${rates[@]}"; do
  echo "bench-rates: $rate Hz for $seconds s" >&2
  "$gazestab" bench-loop --config "$root/config/sim.toml" --rate "$rate" --duration "$seconds" \
    --json "$out/$rate.json" >/dev/null
  jsons+=("$out/$rate.json")
done
"$root/tools/timing/perf_report.py" rates "$root/docs/performance.md" "${jsons[@]}"
echo "bench-rates: table written into docs/performance.md" >&2
