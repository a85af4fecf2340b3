#!/bin/sh
# plot_test.sh GAZESTAB SOURCE_DIR: a timing log of `gazestab run` on the simulated head, started
# twice into one file (the first rotated to .1, both with the anchor line), turned into a PNG by
# tools/timing/plot.py; a file that is not a timing log is refused with the reason.
. "$(dirname "$0")/prologue.sh"
printf 'include = "%s/config/sim.toml"\n[log]\nfile = "%s/timing.csv"\nsummary_period_s = 0\n' "$src" "$T" >"$T/s.toml"
for run in 1 2; do
  "$gazestab" run --config "$T/s.toml" --duration 1.5 >"$T/run.out" 2>&1 || fail "run $run: $(cat "$T/run.out")"
done
[ -f "$T/timing.csv.1" ] || fail "the first log was not kept as timing.csv.1"
for f in "$T/timing.csv" "$T/timing.csv.1"; do
  head -n 1 "$f" | grep -Eq "^# gazestab timing log: anchor realtime [0-9T:.-]+Z \([0-9.]+ s\), monotonic [0-9.]+ s; settings $T/s.toml fnv1a64 [0-9a-f]{16}; part 1$" ||
    fail "anchor line of $f: $(head -n 1 "$f")"
done
"$src/tools/timing/plot.py" "$T/timing.csv" "$T/t.png" >"$T/plot.out" 2>&1 || fail "plot.py: $(cat "$T/plot.out")"
[ "$(head -c 4 "$T/t.png" | tail -c 3)" = PNG ] || fail "no PNG"
"$src/tools/timing/plot.py" "$T/s.toml" "$T/bad.png" >"$T/bad.out" 2>&1 && fail "a settings file plotted"
grep -q "not a gazestab timing log" "$T/bad.out" || fail "unclear refusal: $(cat "$T/bad.out")"
[ $status -eq 0 ] && echo "timing log kept across starts, anchored, plotted; a non-log refused: ok"
exit $status
