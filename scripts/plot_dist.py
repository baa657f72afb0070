#!/usr/bin/env python3
"""Compares a one-process training run with a distributed one (scripts/dist_compare.sh):
OUT/compare.md (budget, world decisions, updates, rates, validation success, the edges'
rates, policy lag and staleness) and OUT/compare.png (validation success and learner
updates against wall time).

    python3 scripts/plot_dist.py ONE_PROCESS_DIR DISTRIBUTED_DIR OUT_DIR
"""
import csv
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def rows(path):
    if not path.exists():
        return []
    out = []
    with path.open() as f:
        for r in csv.DictReader(f):
            try:
                out.append({k: (float(v) if k != "edge" else v) for k, v in r.items()})
            except (TypeError, ValueError):
                pass  # a torn row
    return out


def summary(run):
    log, ev = rows(run / "train_log.csv"), rows(run / "eval.csv")
    last = log[-1] if log else {}
    wall = last.get("wall_s", 0.0)
    return {
        "wall_s": wall,
        "env_steps": int(last.get("env_steps", 0)),
        "updates": int(last.get("updates", 0)),
        "steps_per_s": last.get("env_steps", 0) / wall if wall else 0.0,
        "updates_per_s": last.get("updates", 0) / wall if wall else 0.0,
        "final_success": ev[-1]["success_rate"] if ev else float("nan"),
        "best_success": max((e["success_rate"] for e in ev), default=float("nan")),
        "evals": ev,
        "log": log,
    }


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    one, dist, out = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
    out.mkdir(parents=True, exist_ok=True)
    a, b = summary(one), summary(dist)
    lines = [
        "# One process against two edges, same configuration, seed and wall time",
        "",
        f"One process: `{one}`; distributed: `{dist}` (`coadm launch --edges 2 --worlds 4`).",
        "",
        "| | one process | two edges |",
        "|---|---|---|",
    ]
    for key, label, fmt in [
        ("wall_s", "wall time [s]", "{:.0f}"),
        ("env_steps", "world decisions learned from", "{:,}"),
        ("steps_per_s", "world decisions / s", "{:.0f}"),
        ("updates", "learner updates", "{:,}"),
        ("updates_per_s", "updates / s", "{:.1f}"),
        ("final_success", "validation success at the end", "{:.0%}"),
        ("best_success", "best validation success", "{:.0%}"),
    ]:
        lines.append(f"| {label} | {fmt.format(a[key])} | {fmt.format(b[key])} |")
    edges = rows(dist / "edges.csv")
    if edges:
        lines += ["", "Edges (the cloud's view, `edges.csv`; lag in learner updates, staleness in seconds):", "",
                  "| edge | world decisions | mean rate / s | mean policy lag | max staleness | dropped |",
                  "|---|---|---|---|---|---|"]
        for name in sorted({e["edge"] for e in edges}):
            es = [e for e in edges if e["edge"] == name]
            lines.append("| {} | {:,} | {:.0f} | {:.1f} | {:.2f} | {} |".format(
                name, int(es[-1]["edge_env_steps"]), sum(e["steps_per_s"] for e in es) / len(es),
                sum(e["policy_lag"] for e in es) / len(es), max(e["staleness_s"] for e in es),
                int(es[-1]["dropped_messages"])))
    broker = dist / "broker.json"
    if broker.exists():
        j = json.loads(broker.read_text())
        lines += ["", f"Broker: {j['accepted']:,} experience messages accepted, "
                      f"{sum(j['refused'].values())} refused, {j['reconnects']} reconnects."]
    (out / "compare.md").write_text("\n".join(lines) + "\n")

    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for s, label in [(a, "one process"), (b, "two edges (Redis)")]:
        ax[0].plot([e["wall_s"] / 60 for e in s["evals"]], [100 * e["success_rate"] for e in s["evals"]],
                   marker="o", label=label)
        ax[1].plot([r["wall_s"] / 60 for r in s["log"]], [r["updates"] for r in s["log"]], label=label)
    ax[0].set(xlabel="wall time [min]", ylabel="validation success [%]", title="success on validation seeds")
    ax[1].set(xlabel="wall time [min]", ylabel="learner updates", title="learner updates")
    for x in ax:
        x.grid(alpha=0.3)
        x.legend()
    fig.tight_layout()
    fig.savefig(out / "compare.png", dpi=110)
    print(f"wrote {out / 'compare.md'} and {out / 'compare.png'}")


if __name__ == "__main__":
    main()
