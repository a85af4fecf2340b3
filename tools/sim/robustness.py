#!/usr/bin/env python3
"""How the stabilizer holds on a head that is not its model (docs/results.md, issue 11).

    tools/sim/robustness.py [--slip build/bin/gazestab-slip] [--config config/sim.toml]
                            [--seeds 1-5] [--spread-seeds 1-20] [--extra "key = value" ...]

Runs gazestab-slip for every row below (the plant changed through [sim.plant], or the
controller's model through [estimation] model_*), then the random spread (--plant-spread 0.3),
and prints two Markdown tables: the mismatch table (mean reduction over --seeds) and the spread
targets of issue 11 item 5 (every seed), each target marked met or not. --extra adds settings
lines to every run (e.g. '[estimation]' 'model_adaptation = false') to compare designs.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
from collections import defaultdict

# (label, section, key = value): one change per row against the nominal plant and model.
ROWS = [
    ("nothing", None, None),
    ("plant neck Tw -20 %", "sim.plant", "neck_natural_period_ms = 12.8"),
    ("plant neck Tw +20 %", "sim.plant", "neck_natural_period_ms = 19.2"),
    ("plant neck Tw -30 %", "sim.plant", "neck_natural_period_ms = 11.2"),
    ("plant neck Tw +30 %", "sim.plant", "neck_natural_period_ms = 20.8"),
    ("plant neck K -30 %", "sim.plant", "neck_gain = 0.685"),
    ("plant neck K +30 %", "sim.plant", "neck_gain = 1.271"),
    ("plant neck zeta -30 %", "sim.plant", "neck_damping = 0.2"),
    ("plant neck zeta +30 %", "sim.plant", "neck_damping = 0.372"),
    ("plant neck dead time -10 ms", "sim.plant", "neck_dead_time_ms = 17.0"),
    ("plant neck dead time +10 ms", "sim.plant", "neck_dead_time_ms = 37.0"),
    ("plant IMU latency +10 ms", "sim.plant", "imu_extra_latency_ms = 10.0"),
    ("plant IMU latency +20 ms", "sim.plant", "imu_extra_latency_ms = 20.0"),
    ("model neck Tw 20.8 ms (+30 %)", "estimation", "model_neck_natural_period_ms = 20.8"),
    ("model neck Tw 11.2 ms (-30 %)", "estimation", "model_neck_natural_period_ms = 11.2"),
    ("model neck dead time 17 ms", "estimation", "model_neck_dead_time_ms = 17.0"),
    ("model neck dead time 37 ms", "estimation", "model_neck_dead_time_ms = 37.0"),
]
COLUMNS = [("A", "kff_neck_eyes"), ("A", "ifb_neck_eyes"), ("A", "fused_neck_eyes"),
           ("B", "ifb_neck_eyes"), ("C", "ifb_neck_eyes"), ("C", "fused_neck_eyes")]


def write_config(directory, base, extra, section, line):
    """A settings file over `base`: the --extra lines, then the row's change."""
    sections = defaultdict(list)
    current = None
    for item in extra:
        if item.startswith("["):
            current = item.strip("[]")
        else:
            sections[current].append(item)
    if section:
        sections[section].append(line)
    path = os.path.join(directory, f"row{len(os.listdir(directory))}.toml")
    with open(path, "w") as f:
        f.write(f'include = "{os.path.abspath(base)}"\n')
        for name, lines in sections.items():
            f.write(f"[{name}]\n" + "".join(l + "\n" for l in lines))
    return path


def slip(args, exp, seeds, config, spread=0.0):
    """{condition: [reduction per seed]} and the minimum over every condition and seed."""
    with tempfile.NamedTemporaryFile(suffix=".json") as out:
        cmd = [args.slip, "--exp", exp, "--seeds", seeds, "--config", config, "--json", out.name]
        if spread > 0:
            cmd += ["--plant-spread", str(spread)]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        result = json.load(open(out.name))
    red = defaultdict(list)
    for seed in result["seeds"]:
        for c in seed["conditions"]:
            red[c["condition"]].append(c["reduction_pct"])
    return red


def mean(values):
    return sum(values) / len(values)


def mismatch_table(args, directory):
    print(f"| differs (seeds {args.seeds}, mean reduction %) | "
          + " | ".join(f"{e} {c.replace('_neck_eyes', '')} n+e" for e, c in COLUMNS) + " | worst of any |")
    print("|---|" + "---:|" * (len(COLUMNS) + 1))
    for label, section, line in ROWS:
        config = write_config(directory, args.config, args.extra, section, line)
        runs = {e: slip(args, e, args.seeds, config) for e in "ABC"}
        worst = min(min(v) for r in runs.values() for k, v in r.items() if k != "baseline")
        cells = [f"{mean(runs[e][c]):.1f}" for e, c in COLUMNS]
        print(f"| {label} | " + " | ".join(cells) + f" | {worst:.1f} |")
        sys.stdout.flush()


def spread_targets(args, directory):
    config = write_config(directory, args.config, args.extra, None, None)
    runs = {e: slip(args, e, args.spread_seeds, config, 0.3) for e in "ABC"}
    worst = min(min(v) for r in runs.values() for k, v in r.items() if k != "baseline")
    a, b = runs["A"]["ifb_neck_eyes"], runs["B"]["ifb_neck_eyes"]
    c_gain = mean([mean(runs["C"][f"fused_{l}"]) - mean(runs["C"][f"ifb_{l}"]) for l in ("neck_eyes", "eyes")])
    print(f"\n| target (--plant-spread 0.3, seeds {args.spread_seeds}) | measured | met |")
    print("|---|---:|---|")
    for name, value, ok in [
        ("no condition below 0 % (worst seed and condition)", f"{worst:.1f} %", worst >= 0),
        ("Exp A iFB neck+eyes >= 75 % on every seed (worst; mean)", f"{min(a):.1f}; {mean(a):.1f} %", min(a) >= 75),
        ("Exp B iFB neck+eyes >= 70 % on every seed (worst; mean)", f"{min(b):.1f}; {mean(b):.1f} %", min(b) >= 70),
        ("Exp C fused >= iFB on average (points, mean of both controls)", f"{c_gain:+.1f}", c_gain >= 0),
    ]:
        print(f"| {name} | {value} | {'yes' if ok else 'NO'} |")


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(os.path.dirname(here))
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--slip", default=os.path.join(root, "build", "bin", "gazestab-slip"))
    p.add_argument("--config", default=os.path.join(root, "config", "sim.toml"))
    p.add_argument("--seeds", default="1-5")
    p.add_argument("--spread-seeds", default="1-20")
    p.add_argument("--extra", nargs="*", default=[], help="settings lines added to every run")
    p.add_argument("--only", choices=["table", "spread"], help="print one of the two tables")
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as directory:
        if args.only != "spread":
            mismatch_table(args, directory)
        if args.only != "table":
            spread_targets(args, directory)


if __name__ == "__main__":
    main()
