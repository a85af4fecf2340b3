#!/usr/bin/env bash
# tools/fuzz.sh MINUTES [NAME...]: runs each libFuzzer target fuzz_NAME (default: all of
# tests/fuzz/) for MINUTES (a decimal: 0.4 = 24 s), nproc of them at a time (each is one
# process on one core), niced, in the ASan+UBSan
# tree (tools/clang-trees.sh; configured and built when needed). Each starts from its seeds
# (tests/fuzz/NAME/, plus config/ for settings and config/robots/ for robot_description) and the
# corpus earlier runs grew (build-san/fuzz/corpus/NAME/). Prints the executions per target and
# every crash, leak or timeout file (build-san/fuzz/crashes/NAME/) with its first KiB in hex;
# exits 1 when there is one.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
source tools/clang-trees.sh
if [ $# -lt 1 ]; then
  echo "usage: tools/fuzz.sh MINUTES [NAME...]   (NAME: $(ls tests/fuzz/*.cpp | sed 's|.*/fuzz_||; s|\.cpp||' | tr '\n' ' '))" >&2
  exit 2
fi
seconds="$(awk -v m="$1" 'BEGIN { s = int(m * 60); if (s < 1) s = 1; print s }')"
shift
names=("$@")
[ ${#names[@]} -gt 0 ] || mapfile -t names < <(ls tests/fuzz/*.cpp | sed 's|.*/fuzz_||; s|\.cpp||')

[ -f "$asan_tree/CMakeCache.txt" ] || configure_asan_tree
cmake --build "$asan_tree" -j"$clang_jobs" --target "${names[@]/#/fuzz_}" >/dev/null

fuzz_one() {  # NAME: one target for $seconds from its seeds and corpus; its log says the rest
  local name="$1" corpus="$asan_tree/fuzz/corpus/$1" crashes="$asan_tree/fuzz/crashes/$1"
  local seeds=("tests/fuzz/$1")
  case "$name" in
    settings) seeds+=(config) ;;
    robot_description) seeds+=(config/robots) ;;
  esac
  mkdir -p "$corpus" "$crashes"
  touch "$asan_tree/fuzz/.start-$name"
  UBSAN_OPTIONS=print_stacktrace=1 nice -n 10 "$asan_tree/tests/fuzz/fuzz_$name" \
    -max_total_time="$seconds" -timeout=25 -print_final_stats=1 -artifact_prefix="$crashes/" \
    "$corpus" "${seeds[@]}" >"$asan_tree/fuzz/fuzz_$name.log" 2>&1 || true
}

report() {  # NAME: its executions and findings; 1 when it found something or did not run
  local name="$1" crashes="$asan_tree/fuzz/crashes/$1" log="$asan_tree/fuzz/fuzz_$1.log"
  local runs found
  runs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")"
  echo "fuzz_$name: ${runs:-0} executions, corpus $(ls "$asan_tree/fuzz/corpus/$name" | wc -l) inputs (log: $log)"
  found="$(find "$crashes" -type f -newer "$asan_tree/fuzz/.start-$name")"
  if [ "${runs:-0}" -eq 0 ]; then
    echo "  fuzz_$name did not run (see its log)" >&2
    return 1
  fi
  if [ -n "$found" ] || grep -q '^SUMMARY: ' "$log"; then
    grep -m1 '^SUMMARY: ' "$log" | sed 's/^/  /' || true
    while read -r file; do  # the input itself, so that a CI log is enough to reproduce it
      echo "  finding: $file"
      od -A x -t x1z -v -N 1024 "$file" | sed 's/^/    /'
    done <<<"$found"
    return 1
  fi
}

mkdir -p "$asan_tree/fuzz"
start=$SECONDS
for ((i = 0; i < ${#names[@]}; i += clang_jobs)); do
  for name in "${names[@]:i:clang_jobs}"; do fuzz_one "$name" & done
  wait
done
echo "fuzz: ${#names[@]} targets, $clang_jobs at a time, in $((SECONDS - start)) s"
status=0
for name in "${names[@]}"; do report "$name" || status=1; done
exit "$status"
