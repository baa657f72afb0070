#!/usr/bin/env python3
"""Paired comparison of two methods of one evaluation (coadm eval's episodes.csv).

    scripts/paired_table.py EPISODES_CSV METHOD_A METHOD_B [--metrics vssim,completion_time_s]

Per obstacle count: each method's successes, the scenario seeds both complete, and
for each metric the two means over those seeds with the paired difference A - B
and its 95% half-width (Student t over the pairs). Pooled figures are not shown:
a mean over different subsets of episodes is not a comparison.
"""
import argparse
import csv
import math
import sys
from collections import defaultdict

# Two-sided 95% Student t quantiles by degrees of freedom (1.96 beyond 30).
T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262,
       10: 2.228, 12: 2.179, 15: 2.131, 20: 2.086, 25: 2.060, 30: 2.042}


def t95(df):
    if df <= 0:
        return float("nan")
    if df > 30:
        return 1.96
    return T95[max(k for k in T95 if k <= df)]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("episodes")
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--metrics", default="vssim,completion_time_s,extra_distance_m")
    args = ap.parse_args()
    metrics = args.metrics.split(",")
    try:
        rows = list(csv.DictReader(open(args.episodes)))
    except OSError as e:
        sys.exit(f"paired_table.py: cannot read {args.episodes}: {e.strerror}")
    missing = [c for c in ["method", "obstacles", "scenario_seed", "success"] + metrics if rows and c not in rows[0]]
    if not rows or missing:
        sys.exit(f"paired_table.py: {args.episodes} is not an episodes.csv of coadm eval (missing {missing})")
    by = defaultdict(dict)  # (method, obstacles) -> seed -> row
    for r in rows:
        by[(r["method"], int(r["obstacles"]))][r["scenario_seed"]] = r
    counts = sorted({k[1] for k in by})
    for m in (args.a, args.b):
        if not any(k[0] == m for k in by):
            sys.exit(f"paired_table.py: no episodes of method '{m}' in {args.episodes}")
    print(f"| obstacles | {args.a} successes | {args.b} successes | pairs | "
          + " | ".join(f"{x} {args.a} / {args.b} | difference" for x in metrics) + " |")
    print("|---|---|---|---|" + "---|---|" * len(metrics))
    for n in counts:
        ea, eb = by.get((args.a, n), {}), by.get((args.b, n), {})
        sa = {s for s, r in ea.items() if r["success"] == "1"}
        sb = {s for s, r in eb.items() if r["success"] == "1"}
        both = sorted(sa & sb, key=int)
        cells = []
        for x in metrics:
            d = [(float(ea[s][x]), float(eb[s][x])) for s in both]
            d = [p for p in d if math.isfinite(p[0]) and math.isfinite(p[1])]
            if not d:
                cells += ["-", "-"]
                continue
            ma = sum(p[0] for p in d) / len(d)
            mb = sum(p[1] for p in d) / len(d)
            diffs = [p[0] - p[1] for p in d]
            md = sum(diffs) / len(diffs)
            if len(diffs) > 1:
                sd = math.sqrt(sum((v - md) ** 2 for v in diffs) / (len(diffs) - 1))
                half = f" ± {t95(len(diffs) - 1) * sd / math.sqrt(len(diffs)):.3f}"
            else:
                half = " (one pair)"
            cells += [f"{ma:.3f} / {mb:.3f}", f"{md:+.3f}{half}"]
        print(f"| {n} | {len(sa)}/{len(ea)} | {len(sb)}/{len(eb)} | {len(both)} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
