#!/usr/bin/env bash
# Runs of 2 s and 8 s of `gazestab run` on the simulated head must make the same number of
# allocation calls: everything that allocates happens before the loop starts (heaptrack).
set -euo pipefail
gazestab="$1"
config="$2"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
calls() {
  heaptrack -o "$work/run$1" "$gazestab" run --config "$config" --duration "$1" > "$work/out$1" 2>&1
  heaptrack_print -f "$work/run$1".zst | sed -n 's/^calls to allocation functions: \([0-9]*\).*/\1/p'
}
short=$(calls 2)
long=$(calls 8)
grep -q "gazestab: stabilizing" "$work/out8" || { echo "the 8 s run never stabilized"; cat "$work/out8"; exit 1; }
echo "allocation calls: 2 s run $short, 8 s run $long"
[ -n "$short" ] && [ "$short" = "$long" ]
