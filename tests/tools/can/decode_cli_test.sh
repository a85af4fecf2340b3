#!/bin/sh
# gazestab-can decode as a user runs it on a candump -L log (ARGS: GAZESTAB_CAN ROBOT): every
# kind of frame a log holds decoded in candump's notation, each skipped line named with its
# number and reason on stderr, the counts on stderr, and a non-zero exit when nothing decoded.
set -u
can=$1
robot=$2
status=0
fail() { echo "FAIL: $*"; status=1; }
T=$(mktemp -d "${TMPDIR:-/tmp}/gazestab-can-decode.XXXXXX")
trap 'rm -rf "$T"' EXIT

cat > "$T/bus.log" <<'LOG'
(1436509052.249713) vcan0 003#1CB0050100
(1436509052.250713) vcan0 1F334455#1122
(1436509052.251713) vcan0 123#R3
(1436509052.252713) vcan0 20000044#0010000000000A0B
this is no frame
(1436509052.253713) vcan0 123##1AA

(1.5) vcan0 003#00
003#0902
LOG
"$can" decode --robot "$robot" "$T/bus.log" > "$T/out" 2> "$T/err"
rc=$?
[ "$rc" = 0 ] || fail "decode of a mixed log exited $rc"
expect_out() { grep -qF -- "$1" "$T/out" || fail "stdout lacks '$1'"; }
expect_err() { grep -qF -- "$1" "$T/err" || fail "stderr lacks '$1'"; }
expect_out "0.000000 VELOCITY_MOVE eyes_version 9.998 deg/s acc 1"
expect_out "0.001000 EXTENDED 1F334455#1122"
expect_out "0.002000 REMOTE_REQUEST 123#R3"
expect_out "0.003000 ERRORFRAME 20000044#0010000000000A0B controller-problem{rx-error-passive},bus-off,error-counter-tx-rx{{10}{11}}"
expect_out "SET_CONTROL_MODE eyes_version velocity"
[ "$(wc -l < "$T/out")" = 5 ] || fail "5 frames expected on stdout: $(cat "$T/out")"
expect_err "bus.log:5: skipped: no '#'"
expect_err "bus.log:6: skipped: CAN FD frame"
expect_err "bus.log:8: skipped: malformed candump -L prefix"
expect_err "9 lines, 5 frames decoded (1 extended, 1 remote requests, 1 error frames), 3 skipped"
grep -q 'skipped' "$T/out" && fail "a report went to stdout"

printf 'garbage\n(1.000000) vcan0 800#00\n' > "$T/garbage.log"
"$can" decode --robot "$robot" "$T/garbage.log" > "$T/out" 2> "$T/err"
rc=$?
[ "$rc" = 2 ] || fail "decode of a log with no frame exited $rc, not 2"
expect_err "garbage.log:2: skipped: bad CAN ID"
expect_err "no frame decoded"
[ -s "$T/out" ] && fail "stdout not empty for a log with no frame"

"$can" decode --robot "$robot" "$T/missing.log" > "$T/out" 2> "$T/err"
rc=$?
[ "$rc" = 1 ] || fail "decode of a missing file exited $rc, not 1"
expect_err "missing.log: No such file or directory"

[ "$status" = 0 ] && echo "PASS"
exit "$status"
