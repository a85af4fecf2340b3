#!/usr/bin/env bash
# tools/sanitize.sh: the sanitizer builds with clang (called by tools/test.sh; trees in
# tools/clang-trees.sh, never ccache):
#   1. ASan+UBSan (build-san/): everything built with warnings as errors, toml++ compiled in, then
#      the unit tests (ctest label unit) with any finding fatal.
#   2. TSan (build-tsan/): only what runs threads: the daemon on the simulated head (the loop
#      thread and the log thread: `gazestab run --duration 3`, `gazestab bench-loop`) and the
#      unit tests that start threads (tsan_tests below: the SPSC ring, the IMU port supervisor
#      against gazestab-mtx on a pty).
# Prints each step's wall time; exits 1 when a build, a test or a sanitizer fails.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
source tools/clang-trees.sh
status=0
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1"

step() {  # NAME COMMAND...: runs it, prints its wall time, records a failure
  local name="$1" start=$SECONDS
  shift
  echo "== sanitize: $name"
  "$@" || { echo "sanitize: FAILED: $name" >&2; status=1; }
  echo "   ($name: $((SECONDS - start)) s)"
}

# Not run under ASan: heaptrack preloads its own allocator hooks, which ASan's runtime refuses;
# ASan's shadow memory and quarantine touch new pages for as long as the program allocates, so
# memory_no_page_faults_after_1s would count ASan's pages, not the loop's;
# the allocation-counting tests replace malloc/new (and the Eigen guard aborts), which ASan's
# own allocator takes over: they abort or count nothing there (seen in the first full run).
# The gcc build runs them all.
# Nor the whole simulated experiments and identification runs (every Experiments.* but the
# specs, Identify*, the torso's passing identifications, Robustness,
# JointIdentification.Distrusts*): minutes of the same controller, simulator and fit code the
# shorter tests run under ASan too; they took 575 of the 773 test-seconds of the ASan run (fresh
# clone, 2026-12-15), and the later NoHeadJointReachesItsLimitOnASpreadPlant alone more than
# 7 minutes of CPU (2026-12-25, loaded machine); test.sh has a time budget. The gcc build runs
# them.
# Nor Deploy.* (cmake --install and systemd-analyze: packaging, no code of ours to sanitize; in the
# ASan tree it failed on a bin/gazestab missing at install time, not yet understood).
asan_excluded='^(heaptrack_|memory_no_page_faults|AllocationDeathTest\.|AllocationCounter\.|(Modes/)?Allocation\.|Experiments\.(Short|AtTheWalls|EqSeventeen|Deterministic|NoHeadJoint)|Identify\.|IdentifyCli\.|IdentifyTorso(Cli)?\.(Recovers|Writes)|Robustness\.|JointIdentification\.Distrusts|Deploy\.)'

build_asan() { configure_asan_tree && cmake --build "$asan_tree" -j"$clang_jobs" >/dev/null; }
# The unit tests that start threads (their targets, and the ctest names they give).
tsan_targets=(loop_spsc_ring_test app_imu_port_test)
tsan_tests='^(SpscRing|ImuPort)\.'
build_tsan() {
  configure_tsan_tree &&
    cmake --build "$tsan_tree" -j"$clang_jobs" --target gazestab "${tsan_targets[@]}" >/dev/null
}

step "ASan+UBSan build" build_asan
step "ASan+UBSan unit tests" ctest --test-dir "$asan_tree" --no-tests=error -L '^unit$' -E "$asan_excluded" \
  -j"$clang_jobs" --output-on-failure

step "TSan build" build_tsan
step "TSan unit tests that start threads" ctest --test-dir "$tsan_tree" --no-tests=error -R "$tsan_tests" \
  --output-on-failure
tsan_json="$(mktemp /tmp/gazestab-tsan-bench-XXXXXX.json)"
step "TSan: gazestab run --duration 3 (simulated head)" "$tsan_tree/bin/gazestab" run --duration 3
step "TSan: gazestab bench-loop 1 kHz 3 s" "$tsan_tree/bin/gazestab" bench-loop \
  --config config/sim.toml --rate 1000 --duration 3 --json "$tsan_json"
rm -f "$tsan_json"
exit "$status"
