#!/usr/bin/env bash
# `gazestab run` on the simulated head prints its resident set and the controller's size at exit,
# and takes no page fault after its first second (calibrating, then stabilizing from ~3 s), in the
# control thread or in any other.
set -euo pipefail
gazestab="$1"
config="$2"
out="$(mktemp)"
trap 'rm -f "$out"' EXIT
"$gazestab" run --config "$config" --duration 6 >"$out" 2>&1 || { cat "$out"; exit 1; }
fail() { echo "memory_summary: $1"; cat "$out"; exit 1; }
grep -Eq '^memory: VmRSS [0-9.]+ MiB, VmHWM [0-9.]+ MiB; controller state [0-9]+ bytes$' "$out" ||
  fail "no memory line"
line="$(grep '^page faults after the first second: ' "$out")" || fail "no page-fault line"
grep -q "gazestab: stabilizing" "$out" || fail "the run never stabilized"
echo "$line"
[ "$line" = "page faults after the first second: minor 0 (control thread 0), major 0 (control thread 0)" ] ||
  fail "page faults after the first second"
