#!/usr/bin/env python3
"""Plots of the paper experiment (coadm experiment paper, src/eval/paper.hpp).

    scripts/plot_paper.py OUT

OUT/table5.png: VSSIM per method and airframe, measured (mean over the
successful episodes with its 95% CI, labelled with the success rate and n;
hatched where fewer than 5 episodes succeeded, "no success" where none did)
beside Table 5 of the paper. OUT/gains.png: COADM's similarity and stability
gains over each baseline, (baseline - COADM) / COADM, measured beside the
paper's text.
"""
import csv
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def num(s):
    try:
        v = float(s)
        return v if math.isfinite(v) else math.nan
    except ValueError:
        return math.nan


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def table5(out):
    data = rows(out / "table5.csv")
    airframes = [a for a in ("multirotor", "fixedwing") if any(r["airframe"] == a for r in data)]
    fig, axes = plt.subplots(1, len(airframes), figsize=(6.5 * len(airframes), 4.2), squeeze=False)
    for ax, a in zip(axes[0], airframes):
        rs = [r for r in data if r["airframe"] == a]
        x = range(len(rs))
        meas = [num(r["vssim"]) for r in rs]
        ci = [num(r["vssim_ci95"]) if num(r["vssim_ci95"]) == num(r["vssim_ci95"]) else 0 for r in rs]
        paper = [num(r["paper_vssim"]) for r in rs]
        ax.bar([i - 0.2 for i in x], [0 if math.isnan(m) else m for m in meas], 0.4,
               yerr=[0 if math.isnan(c) else c for c in ci], capsize=3, label="measured", color="tab:blue")
        ax.bar([i + 0.2 for i in x], [0 if math.isnan(p) else p for p in paper], 0.4, label="Table 5",
               color="tab:gray")
        for i, (m, r) in enumerate(zip(meas, rs)):
            if math.isnan(m):
                ax.text(i - 0.2, 0.005, "no success", rotation=90, ha="center", va="bottom", fontsize=7)
            else:
                if int(r["vssim_n"]) < 5:  # too few successes to compare (as paper.md)
                    ax.patches[i].set_hatch("//")
                    ax.patches[i].set_alpha(0.4)
                # The similarity averages the successful episodes: show how many there were.
                ax.text(i - 0.2, m + (0 if math.isnan(ci[i]) else ci[i]),
                        f"{100 * num(r['success_rate']):.0f}%\nn={r['vssim_n']}",
                        ha="center", va="bottom", fontsize=6)
        ax.set_xticks(list(x))
        ax.set_xticklabels([r["method"] for r in rs], rotation=30)
        ax.set_ylabel("VSSIM (1 - SSIM, lower is better)")
        ax.set_title(f"{a}: formation dissimilarity")
        ax.legend()
    fig.tight_layout()
    fig.savefig(out / "table5.png", dpi=120)


def gains(out):
    data = rows(out / "gains.csv")
    airframes = [a for a in ("multirotor", "fixedwing") if any(r["airframe"] == a for r in data)]
    fig, axes = plt.subplots(2, len(airframes), figsize=(6.5 * len(airframes), 7), squeeze=False)
    for col, a in enumerate(airframes):
        rs = [r for r in data if r["airframe"] == a]
        x = range(len(rs))
        for row, (key, title) in enumerate((("similarity_gain_pct", "similarity (VSSIM)"),
                                            ("stability_gain_pct", "stability (cur_nor)"))):
            ax = axes[row][col]
            meas = [num(r[key]) for r in rs]
            paper = [num(r["paper_" + key]) for r in rs]
            ax.bar([i - 0.2 for i in x], [0 if math.isnan(m) else m for m in meas], 0.4, label="measured",
                   color="tab:blue")
            ax.bar([i + 0.2 for i in x], [0 if math.isnan(p) else p for p in paper], 0.4, label="paper",
                   color="tab:gray")
            ax.axhline(0, color="black", linewidth=0.8)
            ax.set_xticks(list(x))
            ax.set_xticklabels([r["method"] for r in rs], rotation=30)
            ax.set_ylabel("gain of COADM [%]")
            ax.set_title(f"{a}: {title}, (baseline - COADM) / COADM")
            ax.legend()
    fig.tight_layout()
    fig.savefig(out / "gains.png", dpi=120)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = Path(sys.argv[1])
    table5(out)
    gains(out)


if __name__ == "__main__":
    main()
