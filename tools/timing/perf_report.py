#!/usr/bin/python3
# Debian's python3 (tools/debian-packages.txt: python3-matplotlib), not whatever python3 is first on PATH.
"""Turns bench-loop and cyclictest outputs into docs/performance.md's tables and its latency plot.

  perf_report.py rates DOC JSON...            the scaling table (one bench-loop --json per rate)
  perf_report.py cyclictest DOC PNG RUN...    RUN = cyclictest:FILE or gazestab:FILE, histograms in
                                              cyclictest's -h format (column 1: wake-up latency)

Each table replaces the block between "<!-- NAME: begin -->" and "<!-- NAME: end -->" in DOC
(NAME: rates, cyclictest). Percentiles come from the 1-us bins by one rule for both programs (the
upper edge of the bin holding the rank; past the last bin, the maximum), as gazestab's own
histogram reports them (src/loop/histogram.hpp).
"""
import json
import re
import sys


def read_histogram(path, column=1):
    """The bins of one column of a cyclictest -h file and its trailers (min, avg, max, overflows)."""
    bins, trailers = [], {}
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                m = re.match(r"# (Min|Avg|Max) Latencies: (.*)", line)
                if m:
                    trailers[m.group(1).lower()] = int(m.group(2).split()[column - 1])
                m = re.match(r"# Histogram Overflows: (.*)", line)
                if m:
                    trailers["overflows"] = int(m.group(1).split()[column - 1])
                continue
            fields = line.split()
            if len(fields) > column and fields[0].isdigit():
                bins.append(int(fields[column]))
    missing = {"min", "avg", "max", "overflows"} - trailers.keys()
    if not bins or missing:
        sys.exit(f"perf_report: {path}: not a cyclictest -h histogram (no bins or no {sorted(missing)})")
    return bins, trailers


def percentile(bins, overflows, maximum, p):
    count = sum(bins) + overflows
    rank = int(p * (count - 1)) + 1
    seen = 0
    for i, n in enumerate(bins):
        seen += n
        if seen >= rank:
            return min(i + 1, maximum)
    return maximum


def latency_row(path):
    bins, t = read_histogram(path)
    return [t["min"]] + [percentile(bins, t["overflows"], t["max"], p) for p in (0.5, 0.99, 0.999)] + [t["max"]]


def replace_block(doc, name, text):
    with open(doc) as f:
        content = f.read()
    begin, end = f"<!-- {name}: begin -->", f"<!-- {name}: end -->"
    if begin not in content or end not in content:
        sys.exit(f"perf_report: {doc} has no '{begin}' ... '{end}' block")
    head, rest = content.split(begin, 1)
    _, tail = rest.split(end, 1)
    with open(doc, "w") as f:
        f.write(f"{head}{begin}\n{text}{end}{tail}")


def rates(doc, paths):
    rows = ["| rate (Hz) | control thread CPU (ms/s) | CPU per cycle (us) | missed periods | cycles | wake-up p99 (us) | compute p99 (us) |",
            "|---:|---:|---:|---:|---:|---:|---:|"]
    for path in paths:
        with open(path) as f:
            r = json.load(f)
        cpu_ms = 1e3 * r["cpu_share"]
        rows.append(f"| {r['rate_hz']:g} | {cpu_ms:.1f} | {1e3 * cpu_ms / r['rate_hz']:.1f} | {r['overruns']} | "
                    f"{r['cycles']} | {r['wakeup_latency_us']['p99']:.0f} | {r['compute_us']['p99']:.0f} |")
    replace_block(doc, "rates", "\n".join(rows) + "\n")


def cyclictest(doc, png, runs):
    rows = ["| run | program | min | p50 | p99 | p99.9 | max |", "|---:|---|---:|---:|---:|---:|---:|"]
    seen = {}
    for run in runs:
        program, path = run.split(":", 1)
        seen[program] = seen.get(program, 0) + 1
        cells = " | ".join(str(v) for v in latency_row(path))
        rows.append(f"| {seen[program]} | {program} | {cells} |")
    p99 = {prog: sorted(latency_row(r.split(":", 1)[1])[2] for r in runs if r.startswith(prog + ":"))
           for prog in seen}
    medians = {prog: v[len(v) // 2] for prog, v in p99.items()}
    ratio = medians["gazestab"] / medians["cyclictest"] if medians.get("cyclictest") else float("nan")
    note = (f"\nMedian of the runs' p99 wake-up latency (us): gazestab {medians.get('gazestab')}, cyclictest "
            f"{medians.get('cyclictest')}: ratio {ratio:.2f} (target <= 1.1).\n")
    replace_block(doc, "cyclictest", "\n".join(rows) + "\n" + note)
    plot(png, runs)


def plot(png, runs):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 4.5))
    colors = {"cyclictest": "tab:blue", "gazestab": "tab:orange"}
    labelled = set()
    for run in runs:
        program, path = run.split(":", 1)
        bins, _ = read_histogram(path)
        last = max((i for i, n in enumerate(bins) if n), default=0)
        ax.step(range(last + 2), bins[: last + 2], where="post", color=colors.get(program), alpha=0.6,
                label=None if program in labelled else program)
        labelled.add(program)
    ax.set_yscale("log")
    ax.set_xlabel("wake-up latency (us, 1-us bins)")
    ax.set_ylabel("count")
    ax.set_title("wake-up latency: cyclictest and gazestab bench-loop, alternated runs")
    ax.legend()
    fig.tight_layout()
    fig.savefig(png, dpi=100)


def main(argv):
    if len(argv) >= 3 and argv[1] == "rates":
        rates(argv[2], argv[3:])
    elif len(argv) >= 5 and argv[1] == "cyclictest":
        cyclictest(argv[2], argv[3], argv[4:])
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv)
