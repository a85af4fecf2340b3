#!/bin/sh
# vcan_demo_test.sh SOURCE_DIR GAZESTAB: tools/vcan-demo.sh on vcan0 (label vcan: run inside
# tools/vcan.sh's guest). While the demo runs, `gazestab ctl` on config/vcan.toml's control socket
# switches the source and disables and enables the head, and each next `status` shows it; the
# demo prints the bus in candump -L format and the daemon stabilizing, then stops cleanly.
set -u
src=$1
gazestab=$2
status=0
fail() { echo "FAIL: $*"; status=1; }
sock=/dev/shm/gazestab-vcan-demo/ctl.sock
out=$(mktemp /tmp/gazestab-vcan-demo-test.XXXXXX)
trap 'rm -f "$out"' EXIT

GAZESTAB_BIN="$(dirname "$gazestab")" "$src/tools/vcan-demo.sh" 25 >"$out" 2>&1 &
demo=$!
status_has() {  # WANT SECONDS: polls status until it contains WANT
  i=0
  while [ "$i" -lt "$(($2 * 10))" ]; do
    "$gazestab" ctl "$sock" status 2>/dev/null | grep -q "$1" && return 0
    sleep 0.1
    i=$((i + 1))
  done
  return 1
}
status_has '"stabilizing": true' 20 || fail "the demo never stabilized: $(tail -n 20 "$out")"
for step in "source fused:\"source\": \"fused\"" "source kff:\"source\": \"kff\"" \
            "disable:\"enabled\": false" "enable:\"enabled\": true"; do
  command=${step%%:*}
  want=${step#*:}
  # shellcheck disable=SC2086  # the command's words
  "$gazestab" ctl "$sock" $command >/dev/null || fail "ctl $command refused"
  "$gazestab" ctl "$sock" status | grep -q "$want" || fail "after $command the next status lacks $want"
done
wait "$demo" || fail "the demo (the daemon) exited $?"
grep -Eq '^\([0-9]+\.[0-9]+\) vcan0 [0-9A-F]{3}#[0-9A-F]*$' "$out" || fail "no candump -L line: $(head -n 5 "$out")"
grep -q "^gazestab: stabilizing (kff)" "$out" || fail "the daemon never said it stabilized"
grep -q "^gazestab: stopped; velocity references zero, head boards in position mode" "$out" || fail "no clean stop"
[ $status -eq 0 ] && echo "vcan demo: bus and daemon shown; ctl source, disable, enable seen in the next status: ok"
exit $status
