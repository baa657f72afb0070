#!/usr/bin/env python3
"""Where the UAVs that ran out of time were: for every UAV of a folder of
trajectories (`coadm eval --save-trajectories`) that was still flying at the
episode's time limit, its closest approach to its goal (3-D and horizontal),
how far along the route it got (largest progress along the start-goal line,
against the goal's), its distance from the goal at the end and the length it
flew. A UAV that reached the goal's neighbourhood and circled there shows a
closest approach a little above the goal radius and a long path; one that got
lost shows a small progress.

Usage: scripts/arrival_table.py TRAJ_DIR [--methods a,b] [--out CSV]
"""
import argparse
import csv
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_trajectory import eval_trajectories  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("traj_dir")
    ap.add_argument("--methods", default="", help="comma-separated methods (default: every one in the folder)")
    ap.add_argument("--out", default="", help="CSV of one row per timed-out UAV")
    a = ap.parse_args()
    rows = []
    uavs = {}
    for m, h, data in eval_trajectories(a.traj_dir, a.methods):
        key = (m["method"], int(m["n"]))
        uavs[key] = uavs.get(key, 0) + h["n_uav"]
        goals = np.asarray(h["goals"], dtype=float)
        start = np.asarray(h["scenario"]["start"], dtype=float)
        line = np.asarray(h["scenario"]["goal"], dtype=float) - start
        line[2] = 0.0
        line /= max(np.linalg.norm(line), 1e-9)
        res = h["result"]
        for u, cause in enumerate(res["cause"]):
            if cause != "timeout":
                continue
            p = data[:, u, 0:3]
            d3 = np.linalg.norm(p - goals[u], axis=1)
            dh = np.linalg.norm(p[:, :2] - goals[u, :2], axis=1)
            along = (p - start) @ line
            rows.append({
                "method": m["method"], "obstacles": int(m["n"]), "episode": int(m["ep"]), "uav": u,
                "closest_m": round(float(d3.min()), 2), "closest_horizontal_m": round(float(dh.min()), 2),
                "progress_m": round(float(along.max()), 1), "goal_progress_m": round(float((goals[u] - start) @ line), 1),
                "final_distance_m": round(float(d3[-1]), 2), "path_m": round(float(res["path_length_m"][u]), 1)})
    if a.out:
        tmp = a.out + ".tmp"
        with open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()) if rows else ["method"])
            w.writeheader()
            w.writerows(rows)
        os.replace(tmp, a.out)
    print("| method | obstacles | UAVs late (of all) | reached the goal's x | closest approach to the goal [m], median (range) | "
          "closest horizontal [m], median | path flown [m], median |")
    print("|---|---|---|---|---|---|---|")
    for key in sorted(uavs):
        late = [r for r in rows if (r["method"], r["obstacles"]) == key]
        if not late:
            print(f"| {key[0]} | {key[1]} | 0 of {uavs[key]} | | | | |")
            continue
        near = sum(r["progress_m"] >= r["goal_progress_m"] for r in late)
        c = np.array([r["closest_m"] for r in late])
        print(f"| {key[0]} | {key[1]} | {len(late)} of {uavs[key]} | {near} of {len(late)} | "
              f"{np.median(c):.1f} ({c.min():.1f}-{c.max():.1f}) | "
              f"{np.median([r['closest_horizontal_m'] for r in late]):.1f} | "
              f"{np.median([r['path_m'] for r in late]):.0f} |")


if __name__ == "__main__":
    main()
