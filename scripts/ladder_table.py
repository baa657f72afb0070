#!/usr/bin/env python3
"""Table of a learning ladder (scripts/ladder.sh): per rung, the validation
success at the end and at its best, the UAVs at their goal, the crash share by
cause and the world decisions, from each rung's eval.csv. Usage:
ladder_table.py OUT"""
import csv
import os
import sys

NAMES = {1: "one UAV, open", 2: "swarm, open", 3: "swarm, 5 trees", 4: "swarm, 20 trees"}


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def fnum(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return float("nan")


def main():
    out = sys.argv[1]
    print("| rung | task | world decisions | updates | final success | best success (min) | "
          "UAVs at goal | crashed UAVs (obstacle / UAV / ground) |")
    print("|---|---|---|---|---|---|---|---|")
    for r in range(1, 5):
        p = os.path.join(out, f"rung{r}", "eval.csv")
        if not os.path.exists(p):
            continue
        ev = rows(p)
        if not ev:
            continue
        last = ev[-1]
        best = max(ev, key=lambda e: fnum(e["success_rate"]))
        causes = " / ".join(
            f"{fnum(last.get('crash_' + c, 'nan')):.0%}" for c in ("obstacle", "uav", "ground"))
        print(f"| {r} | {NAMES[r]} | {last['env_steps']} | {last['updates']} | "
              f"{fnum(last['success_rate']):.0%} | {fnum(best['success_rate']):.0%} "
              f"({fnum(best['wall_s']) / 60:.1f}) | {fnum(last['uav_done_rate']):.0%} | "
              f"{fnum(last['crash_rate']):.0%} ({causes}) |")


if __name__ == "__main__":
    main()
