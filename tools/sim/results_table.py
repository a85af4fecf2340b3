#!/usr/bin/env python3
"""Markdown table of gazestab-sim JSON summaries (docs/results.md).

    tools/sim/results_table.py out/A1.json out/A2.json out/B1.json ...

Beside eq 17 and the authors' metric: the rotation-only floor as a multiple ("x floor") and the
share of the achievable reduction reached, in the camera-free measure of the same frames, and in
eq 17 when the run rendered the floor frames (--floor-frames; n/a otherwise).
"""
import json
import sys


def fmt(x, spec):
    return "n/a" if x is None else format(x, spec)


def main(paths):
    print("| exp | seed | ideal | source | control | optFl eq 17 [px/frame] | optFl authors [px/frame] "
          "| reduction eq 17 [%] | reduction authors [%] | wall-point floor [px/frame] | x floor | share of achievable [%] "
          "| eq 17 floor [px/frame] | x floor, eq 17 | share of achievable, eq 17 [%] |")
    print("|---|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    summaries = []
    for path in paths:
        with open(path) as f:
            r = json.load(f)
        for c in r["conditions"]:
            print(f"| {r['experiment']} | {r['seed']} | {'yes' if r.get('ideal') else 'no'} | {c['source']} "
                  f"| {c['control']} | {fmt(c['optfl_mean'], '.3f')} | {fmt(c['optfl_authors_mean'], '.3f')} "
                  f"| {fmt(c['reduction_pct'], '.1f')} | {fmt(c.get('reduction_authors_pct'), '.1f')} "
                  f"| {fmt(c.get('wall_floor_px'), '.4f')} | {fmt(c.get('wall_floor_multiple'), '.2f')} "
                  f"| {fmt(c.get('wall_achievable_pct'), '.1f')} | {fmt(c.get('optfl_floor_mean'), '.4f')} "
                  f"| {fmt(c.get('floor_multiple'), '.2f')} | {fmt(c.get('achievable_share_pct'), '.1f')} |")
        summaries.append(r)
    print()
    print("| exp | seed | ideal | mean reduction over kFF/iFB x eyes/neck+eyes [%] | kFF over iFB [points] "
          "| neck+eyes over eyes [points] | wall time [s] |")
    print("|---|---|---|---:|---:|---:|---:|")
    for r in summaries:
        p = r.get("comparisons_pct_points", {})
        print(f"| {r['experiment']} | {r['seed']} | {'yes' if r.get('ideal') else 'no'} "
              f"| {fmt(p.get('mean_reduction'), '.1f')} | {fmt(p.get('kff_over_ifb'), '.1f')} "
              f"| {fmt(p.get('neck_eyes_over_eyes'), '.1f')} | {fmt(r.get('wall_time_s'), '.0f')} |")


if __name__ == "__main__":
    main(sys.argv[1:])
