#!/usr/bin/env bash
# Runs every gazestab test on a fresh Debian 12 machine: installs missing packages, builds into
# build/ (warnings as errors), checks the layering (tools/check-layers.py), runs the unit and pty
# tests with ctest, the clang sanitizer builds (tools/sanitize.sh) and each fuzzer briefly
# (tools/fuzz.sh), then the vcan and the fault-injection (faults) tests with ctest inside one
# tools/vcan.sh guest (the host's vcan, user-mode Linux or QEMU: real SocketCAN, vcan0), then
# tools/vcan.sh's own tests of each path from the host.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
build="${GAZESTAB_BUILD_DIR:-$root/build}"
jobs="$(nproc)"

tools/install-deps.sh
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DGAZESTAB_WERROR=ON \
  --graphviz="$build/graph/gazestab.dot" >/dev/null
cmake --build "$build" -j"$jobs"

status=0
started="$(mktemp /tmp/gazestab-test-XXXXXX)"  # ctest failure lists newer than this are this run's
failed_steps=()
failed() {  # STEP: records a failed step; the summary at the end names it (CI shows the tail)
  failed_steps+=("$1")
  status=1
}
echo "== layering (include lines and link graph)"
tools/check-layers.py --graph "$build/graph/gazestab.dot" || failed layering

echo "== unit and pty tests"
ctest --test-dir "$build" --no-tests=error -LE 'vcan|faults' -j"$jobs" --output-on-failure || failed "unit and pty tests"

echo "== sanitizers: clang ASan+UBSan unit tests, TSan daemon (tools/sanitize.sh)"
tools/sanitize.sh || failed "sanitizers (tools/sanitize.sh)"
echo "== each libFuzzer target for 25 s (tools/fuzz.sh; longer: tools/fuzz.sh MINUTES)"
tools/fuzz.sh 0.42 || failed "fuzzers (tools/fuzz.sh)"

echo "== vcan and fault-injection tests (real SocketCAN, inside tools/vcan.sh, one guest)"
vcan_count=$(ctest --test-dir "$build" -N -L '^vcan$' | sed -n 's/^Total Tests: //p')
faults_count=$(ctest --test-dir "$build" -N -L '^faults$' | sed -n 's/^Total Tests: //p')
if [ "${vcan_count:-0}" -eq 0 ] || [ "${faults_count:-0}" -eq 0 ]; then
  echo "test.sh: no vcan (${vcan_count:-0}) or no faults (${faults_count:-0}) tests were found; refusing to pass without them" >&2
  failed "vcan and faults tests (none found)"
else
  vcan_status=0
  tools/vcan.sh ctest --test-dir "$build" --no-tests=error -L '^(vcan|faults)$' --output-on-failure || vcan_status=$?
  if [ "$vcan_status" -eq 125 ]; then
    echo "test.sh: the vcan and faults tests did not run: no way to get vcan0 on this host (reasons above)" >&2
  fi
  [ "$vcan_status" -eq 0 ] || failed "vcan and faults tests"
fi

echo "== tools/vcan.sh forced onto each path (from the host)"
ctest --test-dir "$build" --no-tests=error -L vcan_paths --output-on-failure || failed "vcan paths"
grep -h '^SKIP:' "$build/Testing/Temporary/LastTest.log" 2>/dev/null | sort -u | sed 's/^/test.sh: /'
echo "test.sh: $((SECONDS / 60)) min $((SECONDS % 60)) s in all"
if [ "$status" -ne 0 ]; then
  printf 'test.sh: FAILED: %s\n' "${failed_steps[@]}" >&2
  for tree in "$build" "$root/build-san" "$root/build-tsan"; do
    for log in "$tree"/Testing/Temporary/LastTestsFailed*.log; do
      [ "$log" -nt "$started" ] && sed "s|^|test.sh: failed in $tree: |" "$log" >&2
    done
  done
fi
rm -f "$started"
exit "$status"
