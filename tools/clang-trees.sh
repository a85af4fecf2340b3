# Sourced by tools/sanitize.sh and tools/fuzz.sh: the clang build trees (cmake/Sanitizers.cmake).
# Both are Debug (asserts on, toml++'s TOML_ASSERT_ASSUME checked) at -O1, and never use ccache, so
# their cost is what CI pays.
#   asan_tree: ASan+UBSan with libFuzzer's coverage: the unit tests and the fuzz_* targets.
#   tsan_tree: TSan: only what runs threads is built (tools/sanitize.sh names it).
asan_tree="${GAZESTAB_ASAN_DIR:-$root/build-san}"
tsan_tree="${GAZESTAB_TSAN_DIR:-$root/build-tsan}"
clang_jobs="$(nproc)"

configure_clang_tree() {  # DIR CMAKE_ARGS...
  local dir="$1"
  shift
  CC=clang CXX=clang++ cmake -S "$root" -B "$dir" -DCMAKE_BUILD_TYPE=Debug \
    -DCMAKE_CXX_FLAGS_DEBUG="-O1 -gline-tables-only" -DGAZESTAB_WERROR=ON "$@" >/dev/null
}

configure_asan_tree() { configure_clang_tree "$asan_tree" -DGAZESTAB_FUZZ=ON; }
configure_tsan_tree() {
  configure_clang_tree "$tsan_tree" -DGAZESTAB_SANITIZE=thread
}
