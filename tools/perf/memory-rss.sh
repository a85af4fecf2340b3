#!/usr/bin/env bash
# The resident set of `gazestab run` on the simulated head (config/sim.toml), with [loop]
# lock_memory true and false: the exit summary's memory lines, and where the resident pages are
# (/proc/PID/smaps two seconds before the end: Rss per file, [heap], [stack] and anonymous
# mapping, largest first).
#   tools/perf/memory-rss.sh [BUILD_DIR] [SECONDS]     (defaults: build, 30)
set -euo pipefail
build="${1:-build}"
seconds="${2:-30}"
gazestab="$build/bin/gazestab"
root="$(cd "$(dirname "$0")/../.." && pwd)"
[ -x "$gazestab" ] || { echo "memory-rss: no $gazestab (build the gazestab target)" >&2; exit 1; }
[ "$seconds" -ge 3 ] || { echo "memory-rss: SECONDS must be at least 3" >&2; exit 1; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# Rss per mapping: the file's name, or [heap] / [stack] / "anon <size> KiB".
where_resident() {
  awk 'function hex(s,   i, n) {
         for (i = 1; i <= length(s); i++) n = n * 16 + index("0123456789abcdef", substr(s, i, 1)) - 1;
         return n }
       /^[0-9a-f]+-[0-9a-f]+ / {
         split($1, range, "-");
         size = (hex(range[2]) - hex(range[1])) / 1024;
         name = $6 != "" ? $6 : sprintf("anon %d KiB", size);
         next }
       /^Rss:/ { rss[name] += $2 }
       END { for (n in rss) if (rss[n] > 0) printf "  %7d KiB  %s\n", rss[n], n }' "$1" | sort -rn
}

for lock in true false; do
  config="$work/sim-lock-$lock.toml"
  printf 'include = "%s/config/sim.toml"\n\n[loop]\nlock_memory = %s\n' "$root" "$lock" >"$config"
  "$gazestab" run --config "$config" --duration "$seconds" >"$work/out" 2>&1 &
  pid=$!
  sleep $((seconds - 2))
  cp "/proc/$pid/smaps" "$work/smaps" 2>/dev/null || : >"$work/smaps"
  wait "$pid" || { cat "$work/out" >&2; exit 1; }
  echo "lock_memory = $lock:"
  grep -E '^(memory: |page faults after|control thread stack: )' "$work/out" | sed 's/^/  /'
  where_resident "$work/smaps"
done
