#!/usr/bin/python3
"""Top-down and altitude plots of COADM trajectory files (.ctraj).

usage: plot_trajectory.py TRAJ.ctraj [--out PNG]

Reads the format documented in src/sim/trajectory.hpp: obstacles with their
threat radii, start/goal areas, every UAV's path (crash marked x, arrival o).
"""
import argparse
import glob
import json
import os
import re
import struct
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, Polygon  # noqa: E402


def read_ctraj(path):
    with open(path, "rb") as f:
        data = f.read()
    if len(data) < 20 or data[:8] != b"COADMTRJ":
        sys.exit(f"error: {path}: not a COADM trajectory file (bad magic)")
    version, hlen = struct.unpack("<IQ", data[8:20])
    if version != 1:
        sys.exit(f"error: {path}: format version {version}, this script reads 1")
    header = json.loads(data[20:20 + hlen])
    n, frames = header["n_uav"], header["n_frames"]
    per = 1 + n * 18
    body = np.frombuffer(data[20 + hlen:], dtype="<f8")
    if body.size != frames * per:
        sys.exit(f"error: {path}: truncated frame block")
    body = body.reshape(frames, per)
    return header, body[:, 0], body[:, 1:].reshape(frames, n, 18)


# The file names `coadm eval --save-trajectories` writes: METHOD_AIRFRAME_N_EPISODE.ctraj
EVAL_NAME = re.compile(r"^(?P<method>[a-z0-9_-]+)_(?P<airframe>multirotor|fixedwing)_(?P<n>\d+)_(?P<ep>\d+)\.ctraj$")


def eval_trajectories(traj_dir, methods=""):
    """(name fields, header, frames) of every trajectory of an evaluation's
    folder, in name order, of the comma-separated methods (all when empty);
    exits with a message naming the folder when there is none."""
    files = sorted(glob.glob(os.path.join(traj_dir, "*.ctraj")))
    if not files:
        sys.exit(f"error: {traj_dir}: no .ctraj files (run coadm eval with --save-trajectories)")
    wanted = set(methods.split(",")) if methods else None
    out = []
    for f in files:
        m = EVAL_NAME.match(os.path.basename(f))
        if not m or (wanted and m["method"] not in wanted):
            continue
        h, _, data = read_ctraj(f)
        out.append((m, h, data))
    if not out:
        sys.exit(f"error: {traj_dir}: no trajectory of the methods asked for")
    return out


def draw_obstacles(ax, header):
    for o in header["scenario"]["obstacles"]:
        margin = o.get("threat_margin_m", 0.0)
        if o["shape"] in ("cylinder", "sphere"):
            c = o["base"] if o["shape"] == "cylinder" else o["center"]
            r = o["radius_m"]
            ax.add_patch(Circle((c[0], c[1]), r + margin, color="tab:red", alpha=0.12, lw=0))
            ax.add_patch(Circle((c[0], c[1]), r, color="tab:brown", alpha=0.8, lw=0))
        elif o["shape"] == "box":
            cx, cy = o["center"][0], o["center"][1]
            hx, hy = o["half_extent"][0], o["half_extent"][1]
            yaw = o["yaw_rad"]
            cs, sn = np.cos(yaw), np.sin(yaw)
            pts = [(cx + cs * x - sn * y, cy + sn * x + cs * y)
                   for x, y in ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy))]
            ax.add_patch(Polygon(pts, closed=True, color="tab:gray", alpha=0.7, lw=0))
        elif o["shape"] == "mesh":
            v = np.array(o["vertices"])
            for t in o["triangles"]:
                ax.add_patch(Polygon(v[t, :2], closed=True, color="tab:olive", alpha=0.3, lw=0))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("traj")
    ap.add_argument("--out", default=None, help="PNG path (default: TRAJ with .png)")
    args = ap.parse_args()
    header, t, u = read_ctraj(args.traj)
    out = args.out or args.traj.rsplit(".", 1)[0] + ".png"
    sc, res = header["scenario"], header["result"]

    fig, (ax, az) = plt.subplots(2, 1, figsize=(11, 7.5), height_ratios=[3, 1])
    draw_obstacles(ax, header)
    clear = sc["clear_radius_m"]
    for name, p in (("start", sc["start"]), ("goal", sc["goal"])):
        ax.add_patch(Circle((p[0], p[1]), clear, fill=False, ls="--", color="tab:green"))
        ax.annotate(name, (p[0], p[1] + clear), ha="center", va="bottom", color="tab:green")
    colors = plt.cm.tab10(np.linspace(0, 1, 10))
    for i in range(header["n_uav"]):
        status = u[:, i, 16]
        alive = np.concatenate([[True], status[:-1] == 0])  # up to the frame it stopped
        x, y, z = u[alive, i, 0], u[alive, i, 1], u[alive, i, 2]
        col = colors[i % 10]
        ax.plot(x, y, color=col, lw=1.2, label=f"UAV {i}: {res['cause'][i] if res['status'][i] != 'done' else 'done'}")
        az.plot(t[alive], z, color=col, lw=1.0)
        if res["status"][i] == "crashed":
            ax.plot(x[-1], y[-1], "x", color=col, ms=9, mew=2)
        elif res["status"][i] == "done":
            ax.plot(x[-1], y[-1], "o", color=col, ms=5)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    trees = sum(1 for o in sc["obstacles"] if not o.get("geofence"))
    fence = f" within |y| = {sc['geofence_m']:.1f} m" if sc.get("geofence_m", 0) > 0 else ""
    ax.set_title(f"{header['airframe']['type']} swarm in {sc['type']} ({trees} obstacles{fence}, "
                 f"seed {sc['seed']}): {res['end']} at {res['time_s']:.1f} s, "
                 f"{res['uavs_done']}/{header['n_uav']} at goal")
    ax.legend(fontsize=7, loc="upper left", ncol=2)
    az.set_xlabel("time [s]")
    az.set_ylabel("altitude [m]")
    az.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == "__main__":
    main()
