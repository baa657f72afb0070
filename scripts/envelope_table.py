#!/usr/bin/env python3
"""Where the swarm flew relative to the obstacles: one row per method and
obstacle count of a folder of trajectories (`coadm eval --save-trajectories`).

For each successful episode: the largest lateral offset of any UAV from the
start-goal line, against the forest's own lateral extent (the largest offset of
any obstacle's edge), the median altitude of the flying UAVs, and how many
cylinders (trunks) a UAV passed over: above the cylinder's top while within its
radius plus the UAV's body radius of its axis. A method whose UAVs pass beside
the obstacles rather than between them shows offsets beyond the extent; one
that climbs over them shows trunks flown over.

Usage: scripts/envelope_table.py TRAJ_DIR [--methods a,b] [--out CSV]
"""
import argparse
import csv
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_trajectory import eval_trajectories  # noqa: E402



def lateral(points, start, goal):
    """Unsigned horizontal distance of points (..., 3) from the start-goal line."""
    d = np.asarray(goal[:2]) - np.asarray(start[:2])
    d = d / max(np.linalg.norm(d), 1e-9)
    rel = points[..., :2] - np.asarray(start[:2])
    return np.abs(rel[..., 0] * d[1] - rel[..., 1] * d[0])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("traj_dir")
    ap.add_argument("--methods", default="", help="comma-separated methods (default: every one in the folder)")
    ap.add_argument("--out", default="", help="CSV of one row per episode")
    a = ap.parse_args()
    rows = []
    for m, h, data in eval_trajectories(a.traj_dir, a.methods):
        sc = h["scenario"]
        edges = [lateral(np.array(o["base"] if o["shape"] == "cylinder" else o.get("center", [0, 0, 0])),
                         sc["start"], sc["goal"]) + o.get("radius_m", 0.0)
                 for o in sc["obstacles"] if ("base" in o or "center" in o) and not o.get("geofence")]
        # Every recorded point: a UAV that stopped keeps its last position.
        off = lateral(data[:, :, 0:3], sc["start"], sc["goal"])
        body = h["airframe"].get("body_radius_m", 0.0)
        over = 0
        for o in sc["obstacles"]:
            if o["shape"] != "cylinder" or o.get("geofence"):
                continue
            near = np.hypot(data[:, :, 0] - o["base"][0], data[:, :, 1] - o["base"][1]) < o["radius_m"] + body
            over += bool(np.any(near & (data[:, :, 2] > o["base"][2] + o["height_m"])))
        rows.append({"method": m["method"], "airframe": m["airframe"], "obstacles": int(m["n"]),
                     "episode": int(m["ep"]), "success": bool(h["result"]["success"]),
                     "max_offset_m": float(off.max()),
                     "extent_m": float(max(edges)) if edges else float("nan"),
                     "median_altitude_m": float(np.median(data[:, :, 2])),
                     "cylinders_flown_over": over})
    if a.out:
        with open(a.out, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)
    print("| method | obstacles | successes | largest lateral offset, median [m] | obstacle extent, median [m] "
          "| successes that left the extent | median altitude [m] | successes that flew over a trunk "
          "| trunks flown over per success, median |")
    print("|---|---|---|---|---|---|---|---|---|")
    for method in dict.fromkeys(r["method"] for r in rows):
        for n in sorted({r["obstacles"] for r in rows if r["method"] == method}):
            ok = [r for r in rows if r["method"] == method and r["obstacles"] == n and r["success"]]
            if not ok:
                print(f"| {method} | {n} | 0 | - | - | - | - | - | - |")
                continue
            left = sum(r["max_offset_m"] > r["extent_m"] for r in ok)
            print(f"| {method} | {n} | {len(ok)} | {np.median([r['max_offset_m'] for r in ok]):.1f} "
                  f"| {np.median([r['extent_m'] for r in ok]):.1f} | {left}/{len(ok)} "
                  f"| {np.median([r['median_altitude_m'] for r in ok]):.1f} "
                  f"| {sum(r['cylinders_flown_over'] > 0 for r in ok)}/{len(ok)} "
                  f"| {np.median([r['cylinders_flown_over'] for r in ok]):.0f} |")


if __name__ == "__main__":
    main()
