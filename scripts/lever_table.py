#!/usr/bin/env python3
"""A lever measured against its absence: for each arm (a name and its run
directories, one per seed), the validation success of every run compared at
the same world decisions, from eval.csv.

    scripts/lever_table.py [--from 600000] [--upto 900000] [--plot curves.png] \\
        base=runs/a-s1,runs/a-s2 pool=runs/b-s1,runs/b-s2 > table.md

Per run: its seed, the evaluations in the window (env_steps in [from, upto]),
the mean and best success there (live actor; the weight-averaged actor beside
it where the run has one), the success at the last evaluation in the window
and the mean share of UAVs at their goals. Per arm: the mean over its runs,
and how its swarms flew: VSSIM, CT and extra distance per UAV, each the mean
over the window's evaluations of that evaluation's successful episodes (not
paired across arms: the arms succeed on different subsets of the same
validation scenarios). --plot draws every run's curve up to the window's end.
Runs of two arms are only comparable within the window both reached.
"""
import argparse
import csv
import json
import math
import sys
from pathlib import Path


def rows_of(d):
    f = Path(d) / "eval.csv"
    if not f.exists():
        sys.exit(f"lever_table: {f} does not exist")
    # A run's final evaluation repeats its last periodic one when the budget
    # ends on an evaluation: one row per world-decision count.
    rows = {}
    for r in csv.DictReader(f.open()):
        rows[r.get("env_steps")] = r
    return list(rows.values())


def num(r, k):
    try:
        x = float(r.get(k, "nan"))
    except ValueError:
        return math.nan
    return x


def mean(xs):
    xs = [x for x in xs if not math.isnan(x)]
    return sum(xs) / len(xs) if xs else math.nan


def pct(x):
    return "-" if math.isnan(x) else f"{100 * x:.1f}%"


def seed_of(d):
    try:
        return json.loads((Path(d) / "run.json").read_text()).get("seed", "?")
    except (OSError, ValueError):
        return "?"


def summarize(d, lo, hi):
    rows = [r for r in rows_of(d) if lo <= num(r, "env_steps") <= hi]
    live = [num(r, "success_rate") for r in rows]
    ema = [num(r, "ema_success_rate") for r in rows]
    return {
        "dir": str(d), "seed": seed_of(d), "n": len(rows),
        "last_steps": int(num(rows[-1], "env_steps")) if rows else 0,
        "mean": mean(live), "best": max(live) if live else math.nan,
        "final": live[-1] if live else math.nan,
        "ema_mean": mean(ema), "ema_best": max([x for x in ema if not math.isnan(x)], default=math.nan),
        "uav_done": mean([num(r, "uav_done_rate") for r in rows]),
        "vssim": mean([num(r, "vssim") for r in rows]),
        "ct": mean([num(r, "completion_time_s") for r in rows]),
        "extra": mean([num(r, "extra_distance_per_uav_m") for r in rows]),
    }


def plot(arms, path, hi):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    # Left: swarm success; right: the share of UAVs at their goals, which
    # still moves where no swarm succeeds yet.
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    panels = (("success_rate", "ema_success_rate", "validation swarm success [%]"),
              ("uav_done_rate", "ema_uav_done_rate", "UAVs at their goals [%]"))
    for ax, (live, averaged, label) in zip(axes, panels):
        for i, (name, dirs) in enumerate(arms):
            for j, d in enumerate(dirs):
                rows = [r for r in rows_of(d) if num(r, "env_steps") <= hi]
                x = [num(r, "env_steps") / 1e6 for r in rows]
                ax.plot(x, [100 * num(r, live) for r in rows], color=colors[i % len(colors)], alpha=0.8,
                        marker=".", label=name if j == 0 else None)
                # The weight-averaged actor, where the run evaluated one (dashed).
                ema = [100 * num(r, averaged) for r in rows]
                if any(not math.isnan(v) for v in ema):
                    ax.plot(x, ema, color=colors[i % len(colors)], alpha=0.8, linestyle="--",
                            label=f"{name} (averaged actor)" if j == 0 else None)
        ax.set_xlabel("world decisions [millions]")
        ax.set_ylabel(label + " (solid: live actor)")
        ax.set_ylim(-2, 102)
        ax.grid(alpha=0.3)
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("arms", nargs="+", help="NAME=DIR[,DIR...]")
    ap.add_argument("--from", dest="lo", type=float, default=0)
    ap.add_argument("--upto", dest="hi", type=float, default=math.inf,
                    help="last world decision of the window (default: the shortest run's last evaluation)")
    ap.add_argument("--plot")
    a = ap.parse_args()
    arms = []
    for spec in a.arms:
        name, sep, dirs = spec.partition("=")
        if not sep or not name or not dirs:
            sys.exit(f"lever_table: '{spec}' is not NAME=DIR[,DIR...]")
        arms.append((name, [d for d in dirs.split(",") if d]))
    if not math.isfinite(a.hi):
        # Without --upto: the window every run reached, so the arms compare at equal decisions.
        a.hi = min(max(num(r, "env_steps") for r in rows_of(d)) for _, dirs in arms for d in dirs)
    print(f"Validation success from {int(a.lo):,} to {int(a.hi):,} world decisions (eval.csv of each run; "
          "without --upto the window ends where the shortest run ends).\n")
    print("| arm | seed | evaluations | mean success (live) | best | last | mean, averaged actor | best, averaged | UAVs at goal | run |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    per_arm = []
    for name, dirs in arms:
        ss = [summarize(d, a.lo, a.hi) for d in dirs]
        per_arm.append((name, ss))
        for s in ss:
            print(f"| {name} | {s['seed']} | {s['n']} (to {s['last_steps']:,}) | {pct(s['mean'])} | {pct(s['best'])} | "
                  f"{pct(s['final'])} | {pct(s['ema_mean'])} | {pct(s['ema_best'])} | {pct(s['uav_done'])} | `{s['dir']}` |")
    print("\n| arm | runs | mean success (live) | mean best | mean last | mean, averaged actor | UAVs at goal |")
    print("|---|---|---|---|---|---|---|")
    for name, ss in per_arm:
        print(f"| {name} | {len(ss)} | {pct(mean([s['mean'] for s in ss]))} | {pct(mean([s['best'] for s in ss]))} | "
              f"{pct(mean([s['final'] for s in ss]))} | {pct(mean([s['ema_mean'] for s in ss]))} | "
              f"{pct(mean([s['uav_done'] for s in ss]))} |")
    print("\nHow the arms flew (means over the window's evaluations of each one's successful episodes; unpaired):\n")
    print("| arm | runs | VSSIM | CT [s] | extra distance per UAV [m] | VSSIM by seed |")
    print("|---|---|---|---|---|---|")
    fx = lambda x, d: "-" if math.isnan(x) else f"{x:.{d}f}"
    for name, ss in per_arm:
        print(f"| {name} | {len(ss)} | {fx(mean([s['vssim'] for s in ss]), 3)} | {fx(mean([s['ct'] for s in ss]), 1)} | "
              f"{fx(mean([s['extra'] for s in ss]), 1)} | {', '.join(fx(s['vssim'], 3) for s in ss)} |")
    if a.plot:
        plot(arms, a.plot, a.hi)


if __name__ == "__main__":
    main()
