#!/usr/bin/env python3
"""Markdown table of training runs for an ablation: for each run directory,
the final evaluation (success, VSSIM, CT on the validation seeds, n beside
every mean) and the wall time to the first evaluation with >= 80% success.

    scripts/ablation_table.py runs/abl-full runs/abl-no-credit ... > docs/results/ablation.md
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


def main(argv):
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
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
