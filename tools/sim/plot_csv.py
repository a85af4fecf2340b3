#!/usr/bin/env python3
"""Columns of a CSV against its first column, each divided by a reference, as an SVG plot.

    tools/sim/plot_csv.py adapt.csv --ref gain=0.978 natural_period_ms=16 dead_time_ms=27 \
        --title "..." --out docs/results/adaptation.svg

For gazestab-adapt's convergence (docs/results.md): each parameter over the plant's value, so
1.0 is the plant. No dependencies beyond Python.
"""
import argparse
import csv

WIDTH, HEIGHT, MARGIN = 720, 360, 50
COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e"]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("csv")
    p.add_argument("--ref", nargs="+", required=True, help="column=reference value")
    p.add_argument("--title", default="")
    p.add_argument("--ymin", type=float, default=0.5)
    p.add_argument("--ymax", type=float, default=1.5)
    p.add_argument("--out", required=True)
    args = p.parse_args()
    rows = list(csv.DictReader(open(args.csv)))
    x_name = next(iter(rows[0]))
    xs = [float(r[x_name]) for r in rows]
    x_max = max(xs)
    sx = lambda x: MARGIN + (WIDTH - 2 * MARGIN) * x / x_max
    sy = lambda y: HEIGHT - MARGIN - (HEIGHT - 2 * MARGIN) * (min(max(y, args.ymin), args.ymax) - args.ymin) / (args.ymax - args.ymin)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" font-family="sans-serif" font-size="12">',
           f'<rect width="{WIDTH}" height="{HEIGHT}" fill="white"/>',
           f'<text x="{WIDTH / 2}" y="20" text-anchor="middle" font-size="14">{args.title}</text>']
    for k in range(5):
        y = args.ymin + k * (args.ymax - args.ymin) / 4
        out.append(f'<line x1="{MARGIN}" x2="{WIDTH - MARGIN}" y1="{sy(y):.1f}" y2="{sy(y):.1f}" stroke="#ddd"/>')
        out.append(f'<text x="{MARGIN - 5}" y="{sy(y) + 4:.1f}" text-anchor="end">{y:.2f}</text>')
    for k in range(6):
        x = k * x_max / 5
        out.append(f'<text x="{sx(x):.1f}" y="{HEIGHT - MARGIN + 16}" text-anchor="middle">{x:.0f}</text>')
    out.append(f'<text x="{WIDTH / 2}" y="{HEIGHT - 10}" text-anchor="middle">{x_name}</text>')
    out.append(f'<line x1="{MARGIN}" x2="{WIDTH - MARGIN}" y1="{sy(1.0):.1f}" y2="{sy(1.0):.1f}" stroke="black" stroke-dasharray="4 3"/>')
    for i, item in enumerate(args.ref):
        name, ref = item.split("=")
        points = " ".join(f"{sx(x):.1f},{sy(float(r[name]) / float(ref)):.1f}" for x, r in zip(xs, rows))
        colour = COLOURS[i % len(COLOURS)]
        out.append(f'<polyline fill="none" stroke="{colour}" stroke-width="1.5" points="{points}"/>')
        out.append(f'<text x="{WIDTH - MARGIN - 5}" y="{MARGIN + 16 * i}" text-anchor="end" fill="{colour}">{name} / plant</text>')
    out.append("</svg>")
    open(args.out, "w").write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
