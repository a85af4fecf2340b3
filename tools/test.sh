#!/usr/bin/env bash
# Runs every gazestab test on a fresh Debian 12 machine: installs missing packages, builds into
# build/ (warnings as errors), checks the layering (tools/check-layers.py), runs the unit and pty
# tests with ctest, the aarch64 cross build and its unit tests under qemu-user (CMakePresets.json),
# the clang sanitizer builds (tools/sanitize.sh) and each fuzzer briefly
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
echo "== layering (include lines and link graph)"
tools/check-layers.py --graph "$build/graph/gazestab.dot" || status=1

echo "== unit and pty tests"
ctest --test-dir "$build" --no-tests=error -LE 'vcan|faults' -j"$jobs" --output-on-failure || status=1

echo "== aarch64: cross build (tools/cross-setup.sh arm64, preset aarch64), unit tests under qemu-user"
tools/cross-setup.sh arm64
cross_start=$SECONDS
if cmake --preset aarch64 >/dev/null && cmake --build --preset aarch64 -j"$jobs" >/dev/null; then
  echo "   (aarch64 configure + build: $((SECONDS - cross_start)) s)"
  qemu_start=$SECONDS
  ctest --preset aarch64 -j"$jobs" || status=1
  echo "   (aarch64 unit tests under qemu: $((SECONDS - qemu_start)) s)"
else
  echo "test.sh: the aarch64 cross build failed" >&2
  status=1
fi

echo "== sanitizers: clang ASan+UBSan unit tests, TSan daemon (tools/sanitize.sh)"
tools/sanitize.sh || status=1
echo "== each libFuzzer target for 25 s (tools/fuzz.sh; longer: tools/fuzz.sh MINUTES)"
tools/fuzz.sh 0.42 || status=1

echo "== vcan and fault-injection tests (real SocketCAN, inside tools/vcan.sh, one guest)"
vcan_count=$(ctest --test-dir "$build" -N -L '^vcan$' | sed -n 's/^Total Tests: //p')
faults_count=$(ctest --test-dir "$build" -N -L '^faults$' | sed -n 's/^Total Tests: //p')
if [ "${vcan_count:-0}" -eq 0 ] || [ "${faults_count:-0}" -eq 0 ]; then
  echo "test.sh: no vcan (${vcan_count:-0}) or no faults (${faults_count:-0}) tests were found; refusing to pass without them" >&2
  status=1
else
  vcan_status=0
  tools/vcan.sh ctest --test-dir "$build" --no-tests=error -L '^(vcan|faults)$' --output-on-failure || vcan_status=$?
  if [ "$vcan_status" -eq 125 ]; then
    echo "test.sh: the vcan and faults tests did not run: no way to get vcan0 on this host (reasons above)" >&2
  fi
  [ "$vcan_status" -eq 0 ] || status=1
fi

echo "== tools/vcan.sh forced onto each path (from the host)"
ctest --test-dir "$build" --no-tests=error -L vcan_paths --output-on-failure || status=1
grep -h '^SKIP:' "$build/Testing/Temporary/LastTest.log" 2>/dev/null | sort -u | sed 's/^/test.sh: /'
exit "$status"
