#!/usr/bin/python3
"""Plots of a COADM evaluation (the layout of the paper's Fig. 7-10).

usage: plot_eval.py OUT_DIR

Reads OUT_DIR/aggregate.csv (written by `coadm eval`) and writes, per metric,
OUT_DIR/<metric>.png: one panel per airframe, the metric against the number of
obstacles, one line per method with 95% confidence bars (drawn where n >= 3).
A point is drawn only where its mean averages at least one episode (the
`<metric>_n` column; CT, extra distance, curvature and VSSIM average the
successful episodes only): n = 0 is left out, never drawn as 0 or NaN, and a
method with no such point is listed as "(no successful episode)".
"""
import csv
import math
import sys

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
    except (TypeError, ValueError):
        return math.nan
    return v


def series(rows, airframe, method, stem):
    """(x, y, err) of one line: obstacle counts with a mean over n >= 1 episodes.

    Success rate averages all episodes (n = the `episodes` column); every other
    metric has its own `<stem>_n`. Points with n = 0 or a non-finite mean are
    skipped; bars are 0 below n = 3 (with n = 2 the t factor, 12.7, draws bars
    that say nothing and swamp the axis).
    """
    pts = [r for r in rows if r["airframe"] == airframe and r["method"] == method]
    pts.sort(key=lambda r: int(r["obstacles"]))
    x, y, e = [], [], []
    for r in pts:
        if stem == "success_rate":
            n, mean, ci = number(r.get("episodes")), number(r.get(stem)), 0.0
        else:
            n, mean, ci = number(r.get(f"{stem}_n")), number(r.get(f"{stem}_mean")), number(r.get(f"{stem}_ci95"))
        if not n >= 1 or not math.isfinite(mean):
            continue
        x.append(int(r["obstacles"]))
        y.append(mean)
        e.append(ci if n >= 3 and math.isfinite(ci) else 0.0)
    return x, y, e


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    try:
        with open(f"{out}/aggregate.csv", newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"error: {e}")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    airframes = sorted({r["airframe"] for r in rows}, key=lambda a: a != "multirotor")
    methods = list(dict.fromkeys(r["method"] for r in rows))
    for name, stem, ylabel, title in PLOTS:
        fig, axes = plt.subplots(1, len(airframes), figsize=(5.5 * len(airframes), 4), squeeze=False)
        for ax, airframe in zip(axes[0], airframes):
            for method in methods:
                x, y, e = series(rows, airframe, method, stem)
                if not x:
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
