#!/bin/sh
# gazestab-imu as a user runs it (ARGS: GAZESTAB_IMU GAZESTAB_MTX SOURCE_DIR): decode of a capture
# prints samples on stdout and the counters on stderr; decode of bytes holding no sample exits 2;
# dump against the virtual MTx stamps every sample with both clocks, its default stop bits are the
# settings' (1).
set -u
imu=$1
mtx=$2
src=$3
status=0
fail() { echo "FAIL: $*"; status=1; }
T=$(mktemp -d "${TMPDIR:-/tmp}/gazestab-imu-cli.XXXXXX")
mtx_pid=
trap '[ -n "$mtx_pid" ] && kill "$mtx_pid" 2>/dev/null; rm -rf "$T"' EXIT

"$imu" decode "$src/tests/fuzz/mt_stream/mtdata.bin" > "$T/out" 2> "$T/err"
rc=$?
[ "$rc" = 0 ] || fail "decode of an MTData capture exited $rc"
[ -s "$T/out" ] || fail "no sample printed"
grep -qv '^{"counter":' "$T/out" && fail "stdout holds more than samples: $(cat "$T/out")"
grep -q '"samples":' "$T/err" || fail "the counters are not on stderr: $(cat "$T/err")"

printf 'this is no MT byte stream\n' > "$T/garbage.bin"
"$imu" decode "$T/garbage.bin" > "$T/out" 2> "$T/err"
rc=$?
[ "$rc" = 2 ] || fail "decode of garbage exited $rc, not 2"
[ -s "$T/out" ] && fail "stdout not empty for garbage"
grep -q 'no MTData sample decoded' "$T/err" || fail "no reason given: $(cat "$T/err")"

"$imu" decode "$T/missing.bin" 2> "$T/err" > /dev/null
rc=$?
[ "$rc" = 1 ] || fail "decode of a missing file exited $rc, not 1"
grep -q 'missing.bin: No such file or directory' "$T/err" || fail "no errno text: $(cat "$T/err")"

"$imu" dump --help | grep -qE -- '--stop-bits.*(=1|\[1\])' || fail "dump's --stop-bits default is not 1"

"$mtx" --gyro 0 0 0 --link "$T/mtx" > "$T/mtx.out" 2>&1 &
mtx_pid=$!
for _ in $(seq 50); do [ -e "$T/mtx" ] && break; sleep 0.1; done
before=$(date +%s)
timeout 20 "$imu" dump --port "$T/mtx" --count 5 > "$T/out" 2> "$T/err"
rc=$?
after=$(date +%s)
[ "$rc" = 0 ] || fail "dump exited $rc: $(cat "$T/err")"
[ "$(wc -l < "$T/out")" = 5 ] || fail "5 samples expected: $(cat "$T/out")"
awk -v lo="$before" -v hi="$after" -F'[:,]' '
  $1 != "{\"t_monotonic_s\"" || $3 != "\"t_realtime_s\"" { print "unstamped: " $0; bad = 1; next }
  $4 + 0 < lo - 1 || $4 + 0 > hi + 1 { print "realtime " $4 " outside " lo ".." hi; bad = 1 }
  NR > 1 && $2 + 0 < last { print "monotonic went back: " $2; bad = 1 }
  { last = $2 + 0 }
  END { exit bad }' "$T/out" || fail "dump's timestamps"
grep -q '"samples":5' "$T/err" || fail "dump's counters not on stderr: $(cat "$T/err")"

[ "$status" = 0 ] && echo "PASS"
exit "$status"
