#!/usr/bin/env python3
"""Plots of an ablation experiment (coadm experiment ablation, src/eval/experiment.hpp).

    scripts/plot_ablation.py OUT

OUT/curves.png: validation success, UAVs at goal and return per arm against
wall time (against world decisions when the plan sets a decision budget), the
mean over the training seeds with its 95% band (Student t), each seed's curve
held at its last evaluation, drawn from the time every seed has evaluated; OUT/fig6.png: the paper's Fig. 6 claims for the
dual pool (time saved, reward gained) beside the measured values of OUT/fig6.csv.
"""
import csv
import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# Two-sided 95% Student t quantiles by degrees of freedom (beyond 30: 1.96).
T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262,
       10: 2.228, 15: 2.131, 20: 2.086, 30: 2.042}


def t95(df):
    if df <= 0:
        return 0.0
    keys = sorted(k for k in T95 if k <= df)
    return T95[keys[-1]] if df <= 30 else 1.96


def read_eval(path, by_decisions):
    rows = list(csv.DictReader(path.open()))
    x = (lambda r: float(r["env_steps"]) / 1000) if by_decisions else (lambda r: float(r["wall_s"]) / 60)
    return [(x(r), float(r["success_rate"]), float(r["uav_done_rate"]), float(r["return_mean"])) for r in rows]


def held(curve, t, k):
    """Value k of the last evaluation at or before t (None before the first)."""
    v = None
    for row in curve:
        if row[0] <= t:
            v = row[k]
    return v


def save(fig, path):
    fig.tight_layout()
    tmp = Path(str(path) + ".tmp.png")
    fig.savefig(tmp, dpi=110)
    tmp.replace(path)
    plt.close(fig)


def curves(out):
    arms = sorted((d for d in out.iterdir() if d.is_dir()), key=lambda d: (d.name != "full", d.name))
    plan = out / "experiment.json"
    by_decisions = plan.exists() and json.loads(plan.read_text()).get("steps", 0) > 0
    fig, axes = plt.subplots(1, 3, figsize=(17, 4.5))
    for arm in arms:
        runs = [read_eval(s / "eval.csv", by_decisions) for s in sorted(arm.glob("seed-*")) if (s / "done").exists()]
        runs = [r for r in runs if r]
        if not runs:
            continue
        end = max(r[-1][0] for r in runs)
        grid = [end * i / 100 for i in range(101)]
        for ax, k, scale in ((axes[0], 1, 100.0), (axes[1], 2, 100.0), (axes[2], 3, 1.0)):
            mean, lo, hi, ts = [], [], [], []
            for t in grid:
                vals = [held(r, t, k) for r in runs]
                if any(v is None or math.isnan(v) for v in vals):
                    continue  # a mean of fewer seeds than the legend's n would mislead
                vals = [scale * v for v in vals]
                m = sum(vals) / len(vals)
                sd = math.sqrt(sum((v - m) ** 2 for v in vals) / (len(vals) - 1)) if len(vals) > 1 else 0.0
                h = t95(len(vals) - 1) * sd / math.sqrt(len(vals))
                ts.append(t)
                mean.append(m)
                lo.append(m - h)
                hi.append(m + h)
            line, = ax.plot(ts, mean, label=f"{arm.name} (n={len(runs)})")
            ax.fill_between(ts, lo, hi, color=line.get_color(), alpha=0.2)
    axes[0].set_ylabel("validation swarm success [%]")
    axes[0].set_ylim(-3, 103)
    axes[1].set_ylabel("validation UAVs at their goals [%]")
    axes[1].set_ylim(-3, 103)
    axes[2].set_ylabel("validation return (mean per UAV)")
    for ax in axes:
        ax.set_xlabel("world decisions [thousands]" if by_decisions else "wall time [min]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    save(fig, out / "curves.png")


def fig6(out):
    path = out / "fig6.csv"
    rows = list(csv.DictReader(path.open())) if path.exists() else []
    if not rows:
        return
    fig, ax = plt.subplots(figsize=(7, 4))
    xs = range(len(rows))
    paper = [float(r["paper_pct"]) for r in rows]
    measured = [float(r["measured_pct"]) if r["measured_pct"] else float("nan") for r in rows]
    ax.bar([x - 0.2 for x in xs], paper, width=0.4, label="paper (Fig. 6)")
    ax.bar([x + 0.2 for x in xs], [0 if math.isnan(m) else m for m in measured], width=0.4,
           label="measured")
    for x, m in zip(xs, measured):
        ax.annotate("n/a" if math.isnan(m) else f"{m:.1f}%", (x + 0.2, 0 if math.isnan(m) else m),
                    ha="center", va="bottom", fontsize=8)
    ax.axhline(0, color="black", linewidth=0.8)
    ax.set_xticks(list(xs))
    ax.set_xticklabels([r["claim"] for r in rows], fontsize=8)
    ax.set_ylabel("effect of the dual pool [%]")
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    save(fig, out / "fig6.png")


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    out = Path(argv[1])
    curves(out)
    fig6(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
