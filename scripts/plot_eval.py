#!/usr/bin/python3
"""Plots of a COADM evaluation (the layout of the paper's Fig. 7-10).

usage: plot_eval.py OUT_DIR

Reads OUT_DIR/aggregate.csv (written by `coadm eval`) and writes, per metric,
OUT_DIR/<metric>.png: one panel per airframe, the metric against the number of
obstacles, one line per method with 95% confidence bars (drawn where n >= 3).
"""
import csv
import math
import sys
import warnings

import matplotlib

matplotlib.use("Agg")
warnings.filterwarnings("ignore", category=RuntimeWarning)  # all-NaN series (no success)
import matplotlib.pyplot as plt  # noqa: E402

PLOTS = [
    ("completion_time", "completion_time_s", "task completion time CT [s]", "Completion time (Eq. 14)"),
    ("extra_distance", "extra_distance_m", "extra flight distance, swarm [m]", "Extra distance (Eq. 15)"),
    ("curvature", "curvature_mean_inv_m", "mean curvature [1/m]", "Trajectory curvature (Eq. 16)"),
    ("vssim", "vssim", "VSSIM = 1 - SSIM (0 is best)", "Formation similarity (Eq. 18)"),
    ("success", "success_rate", "success rate", "Success rate"),
]


def number(s):
    try:
        v = float(s)
    except ValueError:
        return math.nan
    return v


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    try:
        with open(f"{out}/aggregate.csv", newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"error: {e}")
    airframes = sorted({r["airframe"] for r in rows}, key=lambda a: a != "multirotor")
    methods = list(dict.fromkeys(r["method"] for r in rows))
    for name, stem, ylabel, title in PLOTS:
        fig, axes = plt.subplots(1, len(airframes), figsize=(5.5 * len(airframes), 4), squeeze=False)
        for ax, airframe in zip(axes[0], airframes):
            for method in methods:
                pts = [r for r in rows if r["airframe"] == airframe and r["method"] == method]
                pts.sort(key=lambda r: int(r["obstacles"]))
                x = [int(r["obstacles"]) for r in pts]
                if stem == "success_rate":
                    y, e = [number(r[stem]) for r in pts], [0.0] * len(pts)
                else:
                    y = [number(r[f"{stem}_mean"]) for r in pts]
                    # 95% bars only from 3 samples on: with n = 2 the t factor
                    # (12.7) draws bars that say nothing and swamp the axis.
                    e = [number(r[f"{stem}_ci95"]) if number(r[f"{stem}_n"]) >= 3 else 0.0
                         for r in pts]
                e = [0.0 if math.isnan(v) else v for v in e]
                if all(math.isnan(v) for v in y):
                    ax.plot([], [], marker="o", label=f"{method} (no successful episode)")
                    continue
                ax.errorbar(x, y, yerr=e, marker="o", capsize=3, label=method)
            ax.set_title(f"{airframe}")
            ax.set_xlabel("number of obstacles")
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        fig.suptitle(title)
        fig.tight_layout()
        fig.savefig(f"{out}/{name}.png", dpi=100)
        plt.close(fig)
    print(out)


if __name__ == "__main__":
    main()
