#!/usr/bin/python3
"""Where and how fast the UAVs crash: one row per crash event of a set of
trajectory files (coadm eval --save-trajectories, format in src/sim/trajectory.hpp).

    scripts/crash_table.py TRAJ_DIR [--out CSV]

For each crash: the file, the UAV, the time, the cause, how far along the
start-goal line it was (0 at the start, 1 at the goal), its speed, the
clearance from its centre to the nearest cylinder's surface and the distance
to its nearest other UAV, at the last recorded frame before the crash. Prints
the rows and a summary (counts by cause and by UAV, medians, and the median
speed over every frame a UAV flies, beside the airframe's top speed) and
writes CSV.
"""
import argparse
import csv
import glob
import statistics
import sys
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from plot_trajectory import read_ctraj  # noqa: E402

FIELDS = ["file", "uav", "t_s", "cause", "progress", "speed_mps", "obstacle_clearance_m", "nearest_uav_m"]


def crash_rows(path):
    header, t, u = read_ctraj(path)
    sc = header["scenario"]
    start, goal = np.array(sc["start"][:2]), np.array(sc["goal"][:2])
    axis = goal - start
    length = float(np.linalg.norm(axis))
    trunks = [(np.array(o["base"][:2]), o["radius_m"]) for o in sc["obstacles"] if o["shape"] == "cylinder"]
    rows = []
    flying = u[:, :, 16] == 0
    speeds = np.linalg.norm(u[:, :, 3:6], axis=2)[flying]
    for e in header.get("events", []):
        if e.get("status") not in ("crashed", 2):
            continue
        i = e["uav"]
        k = min(max(int(np.searchsorted(t, e["t"])) - 1, 0), len(t) - 1)
        p, v = u[k, i, 0:3], u[k, i, 3:6]
        clearance = min((float(np.linalg.norm(p[:2] - c)) - r for c, r in trunks), default=float("nan"))
        others = [float(np.linalg.norm(u[k, j, 0:3] - p)) for j in range(header["n_uav"]) if j != i]
        rows.append({"file": Path(path).name, "uav": i, "t_s": round(e["t"], 2), "cause": e.get("cause", "?"),
                     "progress": round(float(np.dot(p[:2] - start, axis)) / (length * length), 3),
                     "speed_mps": round(float(np.linalg.norm(v)), 3),
                     "obstacle_clearance_m": round(clearance, 3),
                     "nearest_uav_m": round(min(others, default=float("nan")), 3)})
    return header, rows, speeds


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("traj_dir")
    ap.add_argument("--out", default=None, help="CSV path (default: TRAJ_DIR/crashes.csv)")
    args = ap.parse_args()
    files = sorted(glob.glob(str(Path(args.traj_dir) / "*.ctraj")))
    if not files:
        sys.exit(f"error: {args.traj_dir}: no .ctraj files (coadm eval --save-trajectories writes them)")
    rows, speeds, max_speed = [], [], None
    for f in files:
        header, r, v = crash_rows(f)
        rows += r
        speeds.append(v)
        max_speed = header["airframe"].get("max_speed_mps", max_speed)
    out = Path(args.out or Path(args.traj_dir) / "crashes.csv")
    tmp = out.with_suffix(".tmp")
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)
    tmp.replace(out)
    for r in rows:
        print(",".join(str(r[k]) for k in FIELDS))
    print(f"{len(files)} episodes, {len(rows)} crashed UAVs; by cause {dict(Counter(r['cause'] for r in rows))}; "
          f"by UAV {dict(sorted(Counter(r['uav'] for r in rows).items()))}")
    v = np.concatenate(speeds)
    print(f"flying speed: median {np.median(v):.2f} m/s, 90th percentile {np.percentile(v, 90):.2f} "
          f"over {v.size} UAV frames")
    if rows:
        print(f"median progress {statistics.median(r['progress'] for r in rows):.2f} "
              f"(range {min(r['progress'] for r in rows):.2f}-{max(r['progress'] for r in rows):.2f}), "
              f"median speed {statistics.median(r['speed_mps'] for r in rows):.2f} m/s "
              f"(airframe max {max_speed} m/s); written {out}")


if __name__ == "__main__":
    main()
