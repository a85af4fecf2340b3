#!/usr/bin/env bash
# Runs every gazestab test on a fresh Debian 12 machine: installs missing packages, builds into
# build/ (warnings as errors), checks the layering (tools/check-layers.py), runs the unit and pty
# tests with ctest, the aarch64 cross build and its unit tests under qemu-user (CMakePresets.json),
# the amd64 and arm64 Debian packages (tools/deploy/check-package.sh),
# the clang sanitizer builds (tools/sanitize.sh) and each fuzzer briefly
# (tools/fuzz.sh), then the vcan and the fault-injection (faults) tests with ctest inside one
# tools/vcan.sh guest (the host's vcan, user-mode Linux or QEMU: real SocketCAN, vcan0), then
# tools/vcan.sh's own tests of each path from the host.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
build="${GAZESTAB_BUILD_DIR:-$root/build}"
jobs="$(nproc)"

status=0
started="$(mktemp /tmp/gazestab-test-XXXXXX)"  # ctest failure lists newer than this are this run's
failed_steps=()
times=()
step() {  # NAME COMMAND...: runs it, records its wall time and, if it fails, its name (CI shows the tail)
  local name="$1" start=$SECONDS
  shift
  echo "== $name"
  "$@" || { failed_steps+=("$name"); status=1; }
  times+=("$name: $((SECONDS - start)) s")
}

build_gcc() {
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DGAZESTAB_WERROR=ON \
    --graphviz="$build/graph/gazestab.dot" >/dev/null && cmake --build "$build" -j"$jobs"
}

build_aarch64() {  # the daemon and the unit tests' executables only (build preset aarch64)
  tools/cross-setup.sh arm64 && cmake --preset aarch64 >/dev/null && cmake --build --preset aarch64 -j"$jobs" >/dev/null
}

vcan_and_faults() {  # inside one tools/vcan.sh guest; refuses to pass when either label is empty
  local vcan_count faults_count rc=0
  vcan_count=$(ctest --test-dir "$build" -N -L '^vcan$' | sed -n 's/^Total Tests: //p')
  faults_count=$(ctest --test-dir "$build" -N -L '^faults$' | sed -n 's/^Total Tests: //p')
  if [ "${vcan_count:-0}" -eq 0 ] || [ "${faults_count:-0}" -eq 0 ]; then
    echo "test.sh: no vcan (${vcan_count:-0}) or no faults (${faults_count:-0}) tests were found; refusing to pass without them" >&2
    return 1
  fi
  tools/vcan.sh ctest --test-dir "$build" --no-tests=error -L '^(vcan|faults)$' --output-on-failure || rc=$?
  if [ "$rc" -eq 125 ]; then
    echo "test.sh: the vcan and faults tests did not run: no way to get vcan0 on this host (reasons above)" >&2
  fi
  return "$rc"
}

packages() {  # both, even when the first fails
  local rc=0
  tools/deploy/check-package.sh "$build" || rc=1
  tools/deploy/check-package.sh "$root/build-aarch64" || rc=1
  return "$rc"
}

sanitizers() {  # tools/sanitize.sh, its output kept so that the summary names the sub-step that failed
  tools/sanitize.sh 2>&1 | tee "$build/sanitize.log"
  return "${PIPESTATUS[0]}"
}

fuzzers() {  # tools/fuzz.sh for 25 s each, its output kept so that the summary names what it found
  tools/fuzz.sh 0.42 2>&1 | tee "$build/fuzz.log"
  return "${PIPESTATUS[0]}"
}

summary() {  # the last lines CI shows: skips, step times, what failed
  { grep -h '^SKIP:' "$build/Testing/Temporary/LastTest.log" 2>/dev/null || true; } | sort -u | sed 's/^/test.sh: /'
  printf 'test.sh: %s\n' "${times[@]}"
  echo "test.sh: $((SECONDS / 60)) min $((SECONDS % 60)) s in all"
  if [ "$status" -ne 0 ]; then
    printf 'test.sh: FAILED: %s\n' "${failed_steps[@]}" >&2
    [ "$build/sanitize.log" -nt "$started" ] && { grep -h '^sanitize: FAILED' "$build/sanitize.log" || true; } | sed 's/^/test.sh: /' >&2
    [ "$build/fuzz.log" -nt "$started" ] && { grep -h -B1 '^  ' "$build/fuzz.log" || true; } | sed 's/^/test.sh: /' >&2
    for tree in "$build" "$root/build-aarch64" "$root/build-san" "$root/build-tsan"; do
      for log in "$tree"/Testing/Temporary/LastTestsFailed*.log; do
        [ "$log" -nt "$started" ] && sed "s|^|test.sh: failed in $tree: |" "$log" >&2
      done
    done
  fi
  rm -f "$started"
}

tools/install-deps.sh
step "gcc build (warnings as errors)" build_gcc
[ "$status" -eq 0 ] || { summary; exit 1; }  # nothing to test without the build
step "layering (include lines and link graph)" tools/check-layers.py --graph "$build/graph/gazestab.dot"
step "unit and pty tests" ctest --test-dir "$build" --no-tests=error -LE 'vcan|faults' -j"$jobs" --output-on-failure
step "aarch64 cross build (tools/cross-setup.sh arm64, preset aarch64)" build_aarch64
step "aarch64 unit tests under qemu-user (ctest --preset aarch64)" ctest --preset aarch64 -j"$jobs"
step "Debian packages: amd64 and arm64 (tools/deploy/check-package.sh)" packages
step "sanitizers: clang ASan+UBSan unit tests, TSan daemon (tools/sanitize.sh)" sanitizers
step "each libFuzzer target for 25 s (tools/fuzz.sh; longer: tools/fuzz.sh MINUTES)" fuzzers
step "vcan and fault-injection tests (real SocketCAN, inside tools/vcan.sh, one guest)" vcan_and_faults
step "tools/vcan.sh forced onto each path (from the host)" \
  ctest --test-dir "$build" --no-tests=error -L vcan_paths --output-on-failure
summary
exit "$status"
