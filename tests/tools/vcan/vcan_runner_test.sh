#!/usr/bin/env bash
# vcan_runner_test.sh PATH CASE: tools/vcan.sh forced onto PATH (native, uml, uml+shim, kvm, tcg)
# does CASE right:
#   status    CMD's exit status comes back: 1, 42, and 128+9 for a CMD killed by SIGKILL
#   output    several MB on stdout and on stderr arrive apart and byte-identical
#   cwd_env   CMD runs in the caller's working directory, with its environment, told the path
#   timeout   VCAN_TIMEOUT stops a CMD that runs on, exit 124
#   frame     cansend on vcan0 is seen by candump (and vcan1 exists)
#   shim      (uml) the XSAVE padding shim is loaded exactly when the host's area, as the
#             program $XSTATE_SIZE_EXE measures it, is larger than UML's 2696 bytes
# Exit 0 = pass, 1 = fail, 77 = skipped: the path is not available on this host (kvm, native),
# or a guest path asked for inside a guest (run the vcan_paths label on the host).
set -u -o pipefail
[[ $# -eq 2 ]] || { echo "usage: $0 PATH CASE" >&2; exit 2; }
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
path=$1
case=$2
vcan=("$root/tools/vcan.sh")
export VCAN_PATH=${path%+shim}
[[ $path == *+shim ]] && export VCAN_UML_SHIM=on
tmp=$(mktemp -d /tmp/vcan-runner-test.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

fail() { echo "FAIL ($path $case): $*"; exit 1; }

if [[ $VCAN_PATH != native && -n ${GAZESTAB_VCAN_PATH:-} ]]; then
  echo "SKIP: already inside a $GAZESTAB_VCAN_PATH guest; run the $path path from the host"
  exit 77
fi

# run CMD...: tools/vcan.sh CMD... with stdout and stderr in $tmp/out, $tmp/err, status in $rc;
# an unavailable optional path ends the test as skipped, naming the reason.
run() {
  "${vcan[@]}" "$@" >"$tmp/out" 2>"$tmp/err"
  rc=$?
  if [[ $rc == 125 ]] && grep -q "^vcan: no path gives vcan here" "$tmp/err"; then
    case $VCAN_PATH in
      native | kvm) echo "SKIP: $(grep '^vcan: no path' "$tmp/err")"; exit 77 ;;
      *) fail "the $path path must work on every host: $(cat "$tmp/err")" ;;
    esac
  fi
  # One line on stderr names the path (after a note on fetching the kernel, the first time);
  # the rest is CMD's.
  local at
  at=$(grep -n -m 1 -E '^vcan: (native|uml|kvm|tcg)' "$tmp/err" | cut -d: -f1)
  first=$(sed -n "${at:-1}p" "$tmp/err")
  tail -n +$((${at:-1} + 1)) "$tmp/err" >"$tmp/cmd-err"
  [[ $first == "vcan: $path"* ]] || fail "first stderr line is not 'vcan: $path...': $first"
  echo "$first"
}

expect_status() {
  run "${@:2}"
  [[ $rc == "$1" ]] || fail "'${*:2}' exited $rc, not $1; stderr: $(cat "$tmp/err")"
}

case $case in
  status)
    expect_status 1 false
    expect_status 42 sh -c 'exit 42'
    expect_status 137 sh -c 'kill -KILL $$'
    ;;
  output)
    head -c 6000000 /dev/urandom >"$tmp/a"
    head -c 5000000 /dev/urandom >"$tmp/b"
    expect_status 0 sh -c 'cat "$0" & cat "$1" >&2; wait' "$tmp/a" "$tmp/b"
    cmp "$tmp/out" "$tmp/a" || fail "stdout differs from the 6 MB written ($(stat -c %s "$tmp/out") bytes came)"
    cmp "$tmp/cmd-err" "$tmp/b" || fail "stderr differs from the 5 MB written ($(stat -c %s "$tmp/cmd-err") bytes came)"
    ;;
  cwd_env)
    mkdir "$tmp/a dir"
    cd "$tmp/a dir" || exit 1
    export VCAN_RUNNER_TEST=$'two words\nand a line'
    expect_status 0 sh -c 'pwd; printf "%s\n" "$VCAN_RUNNER_TEST" "$GAZESTAB_VCAN_PATH"'
    want_path=${path%+shim}
    [[ $want_path == native ]] && want_path=${GAZESTAB_VCAN_PATH:-native}
    printf '%s\n' "$tmp/a dir" "$VCAN_RUNNER_TEST" "$want_path" | cmp - "$tmp/out" ||
      fail "cwd/environment not carried over: $(cat "$tmp/out")"
    ;;
  timeout)
    limit=20 # seconds, boot included
    [[ $VCAN_PATH == native ]] && limit=3
    start=$SECONDS
    VCAN_TIMEOUT=$limit expect_status 124 sleep 600
    # Far below the 600 s of sleep; a loaded guest starts tools/vcan.sh itself in seconds.
    ((SECONDS - start < limit + 60)) || fail "VCAN_TIMEOUT=$limit took $((SECONDS - start)) s"
    ;;
  frame)
    expect_status 0 sh -c 'ip link show vcan1 >/dev/null || exit 3
      candump -n 1 -T 10000 vcan0 & dump=$!
      while kill -0 $dump 2>/dev/null; do cansend vcan0 123#DEADBEEF; sleep 0.2; done
      wait $dump'
    grep -q "vcan0  123   \[4\]  DE AD BE EF" "$tmp/out" || fail "candump saw no frame: $(cat "$tmp/out")"
    ;;
  shim)
    size=$("$XSTATE_SIZE_EXE") || fail "$XSTATE_SIZE_EXE failed"
    expect_status 0 true
    if ((size > 2696)); then
      [[ $first == "vcan: uml+shim"* ]] || fail "host XSAVE area $size bytes, but no shim: $first"
    else
      [[ $first != *shim* ]] || fail "host XSAVE area $size bytes, yet the shim: $first"
    fi
    ;;
  *) echo "unknown case $case" >&2; exit 2 ;;
esac
echo "PASS ($path $case)"
