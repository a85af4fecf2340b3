#!/bin/sh
# bench_loop_outputs_test.sh GAZESTAB SOURCE_DIR: `gazestab bench-loop` on the simulated head
# writes its JSON and its cyclictest-format histogram; tools/timing/perf_report.py reads that file
# and a real cyclictest's with one parser and writes the tables and the plot; a write that fails
# (a missing directory, a full disk) is an error naming the reason, exit 1, never "wrote".
. "$(dirname "$0")/prologue.sh"

"$gazestab" bench-loop --config "$src/config/sim.toml" --rate 1000 --duration 0.5 --json "$T/b.json" \
  --histogram "$T/g.txt" >"$T/out" 2>&1 || fail "bench-loop: $(cat "$T/out")"
grep -q "control thread CPU .* ms per second" "$T/out" || fail "no CPU line: $(cat "$T/out")"
python3 - "$T/b.json" "$T/g.txt" <<'PY' || status=1
import json, sys
r = json.load(open(sys.argv[1]))
for key in ("wakeup_latency_us", "compute_us", "overruns", "cycles", "rate_hz", "cpu_share", "sched_fifo",
            "mlockall", "pinned", "kernel_release", "preemption", "command_line"):
    assert key in r, f"FAIL: {key} not in the JSON: {r}"
assert r["rate_hz"] == 1000 and 0 < r["cpu_share"] < 1, f"FAIL: rate or CPU share: {r}"
assert "--histogram" in r["command_line"], f"FAIL: command line: {r['command_line']}"
lines = open(sys.argv[2]).read().splitlines()
bins = [l.split() for l in lines if not l.startswith("#")]
assert len(bins) == 10000 and all(len(b) == 3 for b in bins), "FAIL: not 10000 bins of two columns"
total = [l for l in lines if l.startswith("# Total:")][0].split()[2:]
overflows = [l for l in lines if l.startswith("# Histogram Overflows:")][0].split()[3:]
counted = sum(int(b[1]) for b in bins) + int(overflows[0])
assert counted == r["cycles"] == int(total[0]) + int(overflows[0]), f"FAIL: {counted} samples, {r['cycles']} cycles"
PY

cyclictest -l 300 -i 1000 -h 10000 -q >"$T/c.txt" 2>"$T/c.err" || fail "cyclictest: $(cat "$T/c.err")"
printf '# t\n<!-- rates: begin -->\nold\n<!-- rates: end -->\n<!-- cyclictest: begin -->\nold\n<!-- cyclictest: end -->\nkept\n' >"$T/doc.md"
"$src/tools/timing/perf_report.py" cyclictest "$T/doc.md" "$T/p.png" "cyclictest:$T/c.txt" "gazestab:$T/g.txt" ||
  fail "perf_report cyclictest"
"$src/tools/timing/perf_report.py" rates "$T/doc.md" "$T/b.json" || fail "perf_report rates"
grep -Eq '^\| 1 \| cyclictest \| [0-9]+ \| [0-9]+ \| [0-9]+ \| [0-9]+ \| [0-9]+ \|$' "$T/doc.md" || fail "no cyclictest row: $(cat "$T/doc.md")"
grep -Eq '^\| 1 \| gazestab \| [0-9]+ \|' "$T/doc.md" || fail "no gazestab row"
# One run each: the medians are the rows' p99 (the 6th |-field: run, program, min, p50, p99).
p99=$(awk -F' [|] ' '$2 == "gazestab" {print $5}' "$T/doc.md")
grep -q "p99 wake-up latency (us): gazestab $p99, " "$T/doc.md" || fail "the median is not the row's p99 ($p99)"
grep -Eq '^\| 1000 \| [0-9.]+ \| [0-9.]+ \| [0-9]+ \| [0-9]+ \|' "$T/doc.md" || fail "no rates row: $(cat "$T/doc.md")"
! grep -q old "$T/doc.md" && grep -q kept "$T/doc.md" || fail "blocks not replaced, or the rest lost"
[ "$(head -c 4 "$T/p.png" | tail -c 3)" = PNG ] || fail "no PNG written"
"$src/tools/timing/perf_report.py" cyclictest "$T/doc.md" "$T/p.png" "cyclictest:$T/b.json" >"$T/bad" 2>&1 &&
  fail "a JSON taken for a histogram"
grep -q "not a cyclictest -h histogram" "$T/bad" || fail "unclear refusal: $(cat "$T/bad")"

for target in "$T/missing/b.json" /dev/full; do
  out=$("$gazestab" bench-loop --config "$src/config/sim.toml" --rate 1000 --duration 0.1 --json "$target" 2>&1)
  rc=$?
  [ "$rc" -eq 1 ] || fail "writing $target: exit $rc"
  echo "$out" | grep -Eq "cannot write $target: (No such file or directory|No space left on device)" ||
    fail "writing $target: $out"
  echo "$out" | grep -q "^wrote" && fail "writing $target: said wrote"
done
[ $status -eq 0 ] && echo "bench-loop JSON and histogram, perf_report tables and plot, failed writes: ok"
exit $status
