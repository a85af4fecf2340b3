#!/usr/bin/env bash
# tools/sim/robustness.py --only spread on one seed: the four targets of issue 11 item 5 are
# printed with a verdict each; with a slip binary that fails, the script fails too.
set -euo pipefail
src=$1 slip=$2
out=$(python3 "$src/tools/sim/robustness.py" --slip "$slip" --only spread --spread-seeds 1)
echo "$out"
for target in "no condition below 0" "Exp A iFB neck+eyes" "Exp B iFB neck+eyes" "Exp C fused"; do
  grep -F "| $target" <<<"$out" | grep -E -q "\| (yes|NO) \|$" || { echo "FAIL: no verdict for '$target'"; exit 1; }
done
if python3 "$src/tools/sim/robustness.py" --slip /bin/false --only spread --spread-seeds 1 >/dev/null 2>&1; then
  echo "FAIL: a failing gazestab-slip was not reported"; exit 1
fi
echo ok
