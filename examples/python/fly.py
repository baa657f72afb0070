"""Fly APFCP and the shipped planner-free COADM actor on one forest from Python, print their
metrics, and write the trajectories for the viewer.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/fly.py [--seed 1001] [--obstacles 20]
    build/src/cli/coadm view out/python     # then open http://127.0.0.1:8765/
"""
import argparse
from pathlib import Path

import coadm

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--seed", type=int, default=1001, help="scenario seed")
parser.add_argument("--obstacles", type=int, default=20)
parser.add_argument("--actor", default="models/coadm-multirotor-forest20/actor.pt")
parser.add_argument("--out", default="out/python")
args = parser.parse_args()
out = Path(args.out)
out.mkdir(parents=True, exist_ok=True)

policies = [coadm.Policy("apfcp")]
if Path(args.actor).exists():
    policies.append(coadm.Policy("coadm", policy_file=args.actor, airframe="multirotor"))
for policy in policies:
    env = coadm.parallel_env(uav="multirotor", scenario="forest", obstacles=args.obstacles)
    observations, infos = env.reset(seed=args.seed)
    returns = {agent: 0.0 for agent in env.agents}
    while env.agents:  # one decision of every UAV still flying, from its own observation
        observations, rewards, terminations, truncations, infos = env.step(policy.act(env))
        for agent, r in rewards.items():
            returns[agent] += r
    # The viewer groups files by scenario and names the method from METHOD_AIRFRAME_OBSTACLES_N.
    path = out / f"{policy.name}_multirotor_{args.obstacles}_000.ctraj"
    env.write_trajectory(path)
    m = coadm.metrics(path)
    result = env.result()
    ct = m["completion_time_s"]  # None (JSON null) unless every UAV arrived
    print(f"{policy.name:6s} {result['end']:8s} {result['uavs_done']}/7 at goal  "
          f"CT {'-' if ct is None else f'{ct:.1f} s'}  "
          f"VSSIM {m['vssim']:.4f}  extra distance {m['extra_distance_m']:.1f} m  "
          f"mean return {sum(returns.values()) / len(returns):.1f}  -> {path}")
print(f"watch them: coadm view {out}")
