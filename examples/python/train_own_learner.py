"""A user's own learner on COADM's NumPy interface: a linear policy shared by the seven UAVs,
improved by a simple evolution strategy over batches of vectorized worlds (coadm.VecEnv, whose
observation/reward buffers are zero-copy NumPy views). Not a good learner, a short loop that shows
the interface: reset, step with a (worlds x UAVs x 4) action array, read obs/reward/done/ended.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/train_own_learner.py [--iterations 5]
"""
import argparse

import numpy as np

import coadm

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--iterations", type=int, default=5)
parser.add_argument("--population", type=int, default=4, help="perturbations per iteration (x2, mirrored)")
parser.add_argument("--horizon", type=int, default=150, help="decisions per evaluation")
parser.add_argument("--worlds", type=int, default=8)
parser.add_argument("--threads", type=int, default=2)
parser.add_argument("--seed", type=int, default=0)
args = parser.parse_args()

env = coadm.VecEnv(uav="multirotor", scenario="forest", obstacles=10, num_envs=args.worlds, seed=1,
                   threads=args.threads)
rng = np.random.default_rng(args.seed)
weights = np.zeros((env.obs_dim, coadm.ACTION_DIM), dtype=np.float32)


def mean_return(w):
    """Mean per-UAV reward over `horizon` decisions of every world (ended worlds auto-reset)."""
    env.reset()
    total = 0.0
    for _ in range(args.horizon):
        actions = np.tanh(env.obs @ w)  # (worlds, 7, obs_dim) @ (obs_dim, 4): every UAV its own obs
        env.step(actions.astype(np.float32))
        total += float(env.reward.mean())
    return total


for it in range(args.iterations):
    noise = rng.standard_normal((args.population,) + weights.shape).astype(np.float32) * 0.02
    scores = np.array([[mean_return(weights + e), mean_return(weights - e)] for e in noise])
    step = ((scores[:, 0] - scores[:, 1])[:, None, None] * noise).sum(0)
    weights += 0.5 * step / (args.population * max(1e-6, scores.std()))
    print(f"iteration {it + 1}/{args.iterations}: return {mean_return(weights):8.2f} "
          f"(perturbations {scores.min():.2f} .. {scores.max():.2f}), {env.total_steps} world decisions")
