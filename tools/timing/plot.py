#!/usr/bin/python3
# Debian's python3 (tools/debian-packages.txt: python3-matplotlib), not whatever python3 is first on PATH.
"""tools/timing/plot.py LOG.csv [OUT.png]: one gazestab timing log (docs/timing-log.md) as a PNG.

Four panels: wake-up latency and compute time over time (log axis, missed periods marked), their
histograms (1-us bins, log counts), the fixation point's speed, and the velocity references sent.
The title carries the log's anchor line (wall-clock start, settings and their digest). A log
that is not a timing log is refused with the reason.
"""
import csv
import math
import sys
import textwrap


def read_log(path):
    anchor, rows = "", []
    with open(path) as f:
        first = f.readline()
        if first.startswith("# gazestab timing log:"):
            anchor = first[2:].strip()
        else:
            f.seek(0)
        reader = csv.DictReader(f)
        needed = {"t_s", "wake_latency_us", "compute_us", "overruns", "v_fp_x", "cmd_neck_pitch"}
        if not reader.fieldnames or not needed <= set(reader.fieldnames):
            sys.exit(f"plot.py: {path}: not a gazestab timing log (columns {sorted(needed)} missing)")
        rows = list(reader)
    if not rows:
        sys.exit(f"plot.py: {path}: no rows")
    return anchor, reader.fieldnames, rows


def column(rows, name):
    return [float(r[name]) for r in rows]


def main(argv):
    if len(argv) not in (2, 3):
        sys.exit(__doc__)
    path = argv[1]
    out = argv[2] if len(argv) == 3 else path.rsplit(".", 1)[0] + ".png"
    anchor, fields, rows = read_log(path)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = column(rows, "t_s")
    wake, compute = column(rows, "wake_latency_us"), column(rows, "compute_us")
    overruns = column(rows, "overruns")
    missed = [t[i] for i in range(1, len(t)) if overruns[i] > overruns[i - 1]]
    speed = [math.sqrt(sum(float(r[f"v_fp_{a}"]) ** 2 for a in "xyz")) * 1e3 for r in rows]
    commands = [f for f in fields if f.startswith("cmd_")]

    fig, ax = plt.subplots(4, 1, figsize=(10, 11))
    ax[0].semilogy(t, [max(w, 0.1) for w in wake], ".", ms=2, label="wake-up latency")
    ax[0].semilogy(t, [max(c, 0.1) for c in compute], ".", ms=2, label="compute time")
    for i, m in enumerate(missed):
        ax[0].axvline(m, color="red", lw=0.6, alpha=0.5, label="missed period" if i == 0 else None)
    ax[0].set(xlabel="t (s since the anchor)", ylabel="us", title="per cycle")
    ax[0].legend(loc="upper right", fontsize=8)
    top = int(max(max(wake), max(compute))) + 2
    ax[1].hist([wake, compute], bins=range(0, top), histtype="step", log=True, label=["wake-up latency", "compute time"])
    ax[1].set(xlabel="us (1-us bins)", ylabel="cycles", title="histograms")
    ax[1].legend(fontsize=8)
    ax[2].plot(t, speed, lw=0.8)
    ax[2].set(xlabel="t (s)", ylabel="mm/s", title="fixation-point speed |v_fp| (estimated)")
    for name in commands:
        ax[3].plot(t, column(rows, name), lw=0.8, label=name[4:])
    ax[3].set(xlabel="t (s)", ylabel="deg/s", title="velocity references sent")
    ax[3].legend(ncol=3, fontsize=8)
    title = f"{path}: {len(rows)} cycles, {len(missed)} with missed periods\n" + "\n".join(textwrap.wrap(anchor, 130))
    fig.suptitle(title, fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    print(f"plot.py: wrote {out}")


if __name__ == "__main__":
    main(sys.argv)
