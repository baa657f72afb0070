#!/usr/bin/env python3
"""Markdown table of training runs for an ablation: for each run directory,
the final evaluation (success, VSSIM, CT on the validation seeds, n beside
every mean) and the wall time to the first evaluation with >= 80% success. With --plot PNG it
also draws every run's validation success against wall time.

    scripts/ablation_table.py [--plot curves.png] runs/abl-full runs/abl-no-credit ... > ablation.md
"""
import csv
import json
import sys
from pathlib import Path


def fmt(v, spec="{:.3f}"):
    try:
        x = float(v)
    except (TypeError, ValueError):
        return "-"
    return "-" if x != x else spec.format(x)


def plot(dirs, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for d in dirs:
        rows = list(csv.DictReader((d / "eval.csv").open()))
        if rows:
            ax.plot([float(r["wall_s"]) / 60 for r in rows], [100 * float(r["success_rate"]) for r in rows],
                    marker="o", markersize=3, label=d.name)
    ax.axhline(80, color="grey", linewidth=0.8, linestyle="--")
    ax.set_xlabel("wall time [min]")
    ax.set_ylabel("validation swarm success [%]")
    ax.set_ylim(-3, 103)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    tmp = Path(str(path) + ".tmp.png")
    fig.savefig(tmp, dpi=110)
    tmp.replace(path)


def main(argv):
    argv = list(argv)
    plot_path = None
    if len(argv) > 2 and argv[1] == "--plot":
        plot_path = Path(argv[2])
        del argv[1:3]
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    print("| run | config | world decisions | updates | success (final) | best success (at) | UAVs at goal | VSSIM | CT [s] | wall to 80% success |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for d in map(Path, argv[1:]):
        ev_path, run_path = d / "eval.csv", d / "run.json"
        if not ev_path.exists() or not run_path.exists():
            print(f"error: {d} has no eval.csv/run.json", file=sys.stderr)
            return 2
        rows = list(csv.DictReader(ev_path.open()))
        run = json.loads(run_path.read_text())
        if not rows:
            print(f"| {d.name} | {run.get('config', '?')} | - | - | - | - | - | - | - | - |")
            continue
        last = rows[-1]
        n = int(float(last["eval_episodes"]))
        succ = round(float(last["success_rate"]) * n)
        best = max(rows, key=lambda r: float(r["success_rate"]))
        to80 = next((float(r["wall_s"]) for r in rows if float(r["success_rate"]) >= 0.8), None)
        print(f"| {d.name} | {run.get('config', '?')} | {int(float(last['env_steps']))} | "
              f"{int(float(last['updates']))} | {100 * succ / n:.0f}% ({succ}/{n}) | "
              f"{100 * float(best['success_rate']):.0f}% ({float(best['wall_s']) / 60:.1f} min) | "
              f"{100 * float(last['uav_done_rate']):.0f}% | {fmt(last['vssim'])} (n={succ}) | "
              f"{fmt(last['completion_time_s'], '{:.1f}')} (n={succ}) | "
              f"{'-' if to80 is None else f'{to80 / 60:.1f} min'} |")
    if plot_path is not None:
        plot(list(map(Path, argv[1:])), plot_path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
