"""The Python binding's overhead per world step: coadm.VecEnv.step called from a Python loop
against the same steps in one C++ loop (VecEnv.step_repeat, no Python in between), 8 worlds x 7
multi-rotors in the forest, the same thread count. Target: under 10%.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_binding.py [--steps 2000] [--threads 1]
Prints one line per measurement and the overhead; --json FILE writes them (bench/README.md).
"""
import argparse
import json
import time

import numpy as np

import coadm

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--steps", type=int, default=2000)
parser.add_argument("--worlds", type=int, default=8)
parser.add_argument("--threads", type=int, default=1)
parser.add_argument("--repeats", type=int, default=3, help="best of this many")
parser.add_argument("--json", default="")
args = parser.parse_args()

env = coadm.VecEnv(uav="multirotor", scenario="forest", obstacles=20, num_envs=args.worlds, seed=1,
                   threads=args.threads)
actions = np.zeros((args.worlds, env.n_uav, coadm.ACTION_DIM), dtype=np.float32)
actions[..., 0] = 0.5  # fly forward


def python_loop():
    env.reset()
    t = time.perf_counter()
    for _ in range(args.steps):
        env.step(actions)
        _ = env.obs, env.reward, env.done  # the views a learner reads each step
    return time.perf_counter() - t


def cpp_loop():
    env.reset()
    t = time.perf_counter()
    env.step_repeat(actions, args.steps)
    return time.perf_counter() - t


cpp = min(cpp_loop() for _ in range(args.repeats))
py = min(python_loop() for _ in range(args.repeats))
uav_steps = args.steps * args.worlds * env.n_uav
overhead = (py - cpp) / cpp
result = {"worlds": args.worlds, "threads": args.threads, "steps": args.steps,
          "cpp_us_per_step": 1e6 * cpp / args.steps, "python_us_per_step": 1e6 * py / args.steps,
          "cpp_uav_decisions_per_s": uav_steps / cpp, "python_uav_decisions_per_s": uav_steps / py,
          "overhead": overhead}
print(f"C++ loop:    {result['cpp_us_per_step']:9.1f} us per step of {args.worlds} worlds "
      f"({result['cpp_uav_decisions_per_s'] / 1e3:.0f} k UAV-decisions/s)")
print(f"Python loop: {result['python_us_per_step']:9.1f} us per step "
      f"({result['python_uav_decisions_per_s'] / 1e3:.0f} k UAV-decisions/s)")
print(f"overhead of the binding: {100 * overhead:.1f}% (target < 10%)")
if args.json:
    with open(args.json, "w") as f:
        json.dump(result, f, indent=1)
