#!/usr/bin/python3
"""The 20-seed table and issue 16's efficacy targets from gazestab-slip's JSON (docs/results.md).

  for e in A B C; do build/bin/gazestab-slip --exp $e --seeds 1-20 --json out/slip$e.json; done
  tools/sim/efficacy_targets.py out/slipA.json out/slipB.json out/slipC.json

First every condition over the seeds (min / median / max of the reduction, the rotation-only
floor, the residual as a multiple of it, the share of the achievable reduction), then each target
at both objectives: the paper's fixation point and the wall's depth (*_wall), with the mean over
seeds and the worst seed; "met" needs the worst seed to meet it.
"""
import json
import statistics
import sys


def load(paths):
    by_exp = {}
    for path in paths:
        with open(path) as f:
            data = json.load(f)
        by_exp[data["experiment"]] = [
            {c["condition"]: c for c in seed["conditions"]} for seed in data["seeds"]]
    return by_exp


def name(condition, wall):
    return condition + ("_wall" if wall else "")


def a_kff(seed, wall):
    c = seed[name("kff_neck_eyes", wall)]
    return c["reduction_pct"], c["floor_multiple"]


def a_mean(seed, wall):
    conditions = [name(f"{s}_{l}", wall) for s in ("kff", "ifb") for l in ("eyes", "neck_eyes")]
    return statistics.mean(seed[c]["reduction_pct"] for c in conditions)


def b_ifb(seed, wall):
    c = seed[name("ifb_neck_eyes", wall)]
    return c["reduction_pct"], c["floor_multiple"]


def c_fused_cut(seed, wall, control):
    fused = seed[name(f"fused_{control}", wall)]["wall_flow_px"]
    best = min(seed[name(f"{s}_{control}", wall)]["wall_flow_px"] for s in ("kff", "ifb"))
    return 100.0 * (1.0 - fused / best)


def row(label, values, threshold, fmt="{:.1f}"):
    mean = statistics.mean(values)
    worst = min(values)
    met = "yes" if worst >= threshold else "no"
    return f"| {label} | {fmt.format(mean)} | {fmt.format(worst)} | {met} |"


def either_row(label, pairs, threshold_pct, threshold_multiple):
    """pairs: (reduction %, multiple of the floor) per seed; met when each seed meets one."""
    reductions = [p[0] for p in pairs]
    multiples = [p[1] for p in pairs]
    met = all(r >= threshold_pct or m <= threshold_multiple for r, m in pairs)
    return (f"| {label} | {statistics.mean(reductions):.1f} % ({statistics.mean(multiples):.2f}x floor) | "
            f"{min(reductions):.1f} % ({max(multiples):.2f}x) | {'yes' if met else 'no'} |")


def spread(values, fmt):
    return " / ".join(fmt.format(v) for v in (min(values), statistics.median(values), max(values)))


def condition_table(exp):
    print("| exp | condition | reduction [%] | floor [px/frame] | x floor | share of achievable [%] |")
    print("|---|---|---:|---:|---:|---:|")
    for e, seeds in exp.items():
        for condition in seeds[0]:
            rows = [s[condition] for s in seeds]
            baseline = condition == "baseline"
            print(f"| {e} | {condition} | {'0' if baseline else spread([r['reduction_pct'] for r in rows], '{:.1f}')} | "
                  f"{spread([r['floor_px'] for r in rows], '{:.4f}')} | {spread([r['floor_multiple'] for r in rows], '{:.2f}')} | "
                  f"{'0' if baseline else spread([r['achievable_pct'] for r in rows], '{:.1f}')} |")


def main(paths):
    exp = load(paths)
    condition_table(exp)
    print()
    print("| target (gazestab-slip, seeds as given) | mean | worst seed | met |")
    print("|---|---:|---:|---|")
    for wall in (False, True):
        objective = "wall's depth" if wall else "fixation point"
        if "A" in exp:
            print(either_row(f"A kFF neck+eyes >= 93 % or <= 1.2x floor ({objective})",
                             [a_kff(s, wall) for s in exp["A"]], 93.0, 1.2))
            print(row(f"A mean over kFF/iFB x eyes/neck+eyes >= 85 % ({objective})",
                      [a_mean(s, wall) for s in exp["A"]], 85.0))
        if "B" in exp:
            print(either_row(f"B iFB neck+eyes >= 87 % or <= 1.2x floor ({objective})",
                             [b_ifb(s, wall) for s in exp["B"]], 87.0, 1.2))
        if "C" in exp:
            for control in ("neck_eyes", "eyes"):
                print(row(f"C fused cuts the better single source's residual by >= 20 %, {control} ({objective})",
                          [c_fused_cut(s, wall, control) for s in exp["C"]], 20.0))


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
