#!/usr/bin/env python3
"""Learning curves of a coadm train run: RUN_DIR/learning_curves.png from
train_log.csv and eval.csv (success rate against world decisions and wall
time, return, losses, temperature and, when the run trains it, the prediction
network's MSE beside the constant-velocity predictor's)."""
import csv
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    if not path.exists():
        return []
    with path.open() as f:
        rows = []
        for r in csv.DictReader(f):
            try:
                rows.append({k: float(v) for k, v in r.items()})
            except (TypeError, ValueError):
                pass  # a torn last row
        return rows


def col(rows, key):
    return [r[key] for r in rows]


def main():
    run = Path(sys.argv[1])
    log, ev = read(run / "train_log.csv"), read(run / "eval.csv")
    if not log and not ev:
        print(f"{run}: no rows to plot", file=sys.stderr)
        return 1
    pred = [r for r in log if math.isfinite(r.get("predictor_loss", math.nan))
            and math.isfinite(r.get("predictor_cv_loss", math.nan))]
    fig, ax = plt.subplots(2, 4 if pred else 3, figsize=(20 if pred else 15, 8))
    a = ax[0][0]
    if log:
        a.plot(col(log, "env_steps"), col(log, "success_rate"), color="C0", label="training episodes (last 100)")
    if ev:
        a.plot(col(ev, "env_steps"), col(ev, "success_rate"), "o-", color="C1", label="evaluation (swarm)")
        a.plot(col(ev, "env_steps"), col(ev, "uav_done_rate"), "s--", color="C2", label="evaluation (UAVs at goal)")
    ema = [r for r in ev if math.isfinite(r.get("ema_success_rate", math.nan))]
    if ema:
        a.plot(col(ema, "env_steps"), col(ema, "ema_success_rate"), "^-", color="C3",
               label="evaluation, weight-averaged actor (swarm)")
    a.set_xlabel("world decisions")
    a.set_ylabel("success rate")
    a.set_ylim(-0.02, 1.02)
    a.legend(fontsize=8)
    a.set_title("success")
    a = ax[0][1]
    if ev:
        a.plot([w / 60 for w in col(ev, "wall_s")], col(ev, "success_rate"), "o-", color="C1", label="evaluation (swarm)")
        a.plot([w / 60 for w in col(ev, "wall_s")], col(ev, "uav_done_rate"), "s--", color="C2",
               label="evaluation (UAVs at goal)")
    if ema:
        a.plot([w / 60 for w in col(ema, "wall_s")], col(ema, "ema_success_rate"), "^-", color="C3",
               label="evaluation, weight-averaged actor (swarm)")
    if log:
        a.plot([w / 60 for w in col(log, "wall_s")], col(log, "success_rate"), color="C0", label="training")
    a.set_xlabel("wall time [min]")
    a.set_ylabel("success rate")
    a.set_ylim(-0.02, 1.02)
    a.legend(fontsize=8)
    a.set_title("success against wall time")
    a = ax[0][2]
    if log:
        a.plot(col(log, "env_steps"), col(log, "return_mean"), color="C0", label="training")
    if ev:
        a.plot(col(ev, "env_steps"), col(ev, "return_mean"), "o-", color="C1", label="evaluation")
    a.set_xlabel("world decisions")
    a.set_ylabel("return per UAV")
    a.legend(fontsize=8)
    a.set_title("return")
    for a, key, title in ((ax[1][0], "critic_loss", "critic loss (Eq. 12)"),
                          (ax[1][1], "actor_loss", "actor loss (Eq. 11)")):
        xs = [r["env_steps"] for r in log if math.isfinite(r[key])]
        ys = [r[key] for r in log if math.isfinite(r[key])]
        a.plot(xs, ys, label=key.replace("_", " "))
        # Extra terms when the run has them: the local credit TD loss beside the
        # critic loss, the behaviour-cloning loss beside the actor loss.
        extra = "local_loss" if key == "critic_loss" else "bc_loss"
        ex = [(r["env_steps"], r[extra]) for r in log
              if extra in r and math.isfinite(r[extra]) and r[extra] > 0]
        if ex:
            a.plot([x for x, _ in ex], [y for _, y in ex], label=extra.replace("_", " "))
            a.legend(fontsize=8)
        a.set_xlabel("world decisions")
        a.set_title(title)
        if key == "critic_loss" and ys and min(ys) > 0:
            a.set_yscale("log")
    a = ax[1][2]
    xs = [r["env_steps"] for r in log if math.isfinite(r["alpha"])]
    a.plot(xs, [r["alpha"] for r in log if math.isfinite(r["alpha"])], label="alpha (mean)")
    a.plot(xs, [r["entropy"] for r in log if math.isfinite(r["alpha"])], label="entropy estimate")
    a.set_xlabel("world decisions")
    a.legend(fontsize=8)
    a.set_title("temperature (Eq. 13)")
    if pred:
        a = ax[0][3]
        xs = col(pred, "env_steps")
        a.plot(xs, col(pred, "predictor_loss"), label="prediction network")
        a.plot(xs, col(pred, "predictor_cv_loss"), "--", label="constant velocity (same batches)")
        a.set_yscale("log")
        a.set_xlabel("world decisions")
        a.set_ylabel("masked MSE (normalized)")
        a.legend(fontsize=8)
        a.set_title("prediction network")
        a = ax[1][3]
        a.plot(xs, [r["predictor_loss"] / r["predictor_cv_loss"] for r in pred if r["predictor_cv_loss"] > 0])
        a.axhline(1.0, color="gray", lw=0.8)
        a.set_xlabel("world decisions")
        a.set_ylabel("MSE / constant-velocity MSE")
        a.set_title("prediction against constant velocity")
    fig.suptitle(str(run))
    fig.tight_layout()
    out = run / "learning_curves.png"
    tmp = run / "learning_curves.tmp.png"
    fig.savefig(tmp, dpi=90)
    tmp.replace(out)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
