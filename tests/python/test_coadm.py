"""The coadm Python module against the C++ tools: the same seed and actions give the same
flight as the C++ world, bit for bit; a random episode ends by its own rules; planners and the
shipped actor fly through Python as through `coadm eval`; the vectorized worlds' buffers are
zero-copy views; bad arguments raise ValueError naming what is wrong.

Run by CTest (python_module_test) with PYTHONPATH=build/python, COADM_BINARY and
COADM_SOURCE_DIR set."""

import json
import os
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest

import coadm

BINARY = os.environ.get("COADM_BINARY", "build/src/cli/coadm")
SOURCE = Path(os.environ.get("COADM_SOURCE_DIR", "."))
ACTOR = SOURCE / "models" / "coadm-multirotor-forest20" / "actor.pt"


def read_frames(path):
    """A .ctraj file's header and frames (float64, n_frames x (1 + n_uav x 18))."""
    b = Path(path).read_bytes()
    assert b[:8] == b"COADMTRJ"
    (h,) = struct.unpack("<Q", b[12:20])
    header = json.loads(b[20:20 + h])
    frames = np.frombuffer(b[20 + h:], dtype="<f8").reshape(header["n_frames"], -1)
    return header, frames


def run(*args):
    r = subprocess.run([BINARY, *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    return r


def fly_in_python(env, policy, seed):
    obs, infos = env.reset(seed=seed)
    assert set(obs) == set(env.possible_agents)
    steps = 0
    while env.agents:
        obs, rewards, terminations, truncations, infos = env.step(policy.act(env))
        steps += 1
    return steps


def test_the_reference_controller_through_python_flies_as_coadm_sim_bit_for_bit(tmp_path):
    run("sim", "--obstacles", 12, "--seed", 31, "--plots", 0, "--out", tmp_path / "sim")
    env = coadm.parallel_env(uav="multirotor", scenario="forest", obstacles=12)
    fly_in_python(env, coadm.Policy("reference"), seed=31)
    env.write_trajectory(tmp_path / "py.ctraj")
    h_cpp, f_cpp = read_frames(tmp_path / "sim" / "episode_0000.ctraj")
    h_py, f_py = read_frames(tmp_path / "py.ctraj")
    assert f_py.shape == f_cpp.shape
    assert np.array_equal(f_py, f_cpp)  # positions, velocities, attitudes, actions, statuses, rewards
    assert h_py["result"] == h_cpp["result"]
    assert h_py["scenario"]["obstacles"] == h_cpp["scenario"]["obstacles"]


@pytest.mark.parametrize("method", ["apfcp", "pico"])
def test_a_planner_through_python_flies_as_through_coadm_eval(tmp_path, method):
    run("eval", "--method", method, "--uav", "multirotor", "--obstacles", 10, "--episodes", 1, "--seed", 4242,
        "--threads", 1, "--save-trajectories", "--out", tmp_path / "eval")
    eval_file = tmp_path / "eval" / "trajectories" / f"{method}_multirotor_10_000.ctraj"
    env = coadm.parallel_env(uav="multirotor", scenario="forest", obstacles=10)
    fly_in_python(env, coadm.Policy(method), seed=4242)
    env.write_trajectory(tmp_path / "py.ctraj")
    _, f_eval = read_frames(eval_file)
    _, f_py = read_frames(tmp_path / "py.ctraj")
    assert np.array_equal(f_py, f_eval)
    m_py, m_eval = coadm.metrics(tmp_path / "py.ctraj"), coadm.metrics(eval_file)
    assert m_py == m_eval
    # coadm metrics reads the same numbers.
    run("metrics", eval_file, "--json", tmp_path / "m.json")
    cli = json.loads((tmp_path / "m.json").read_text())["episodes"][0]
    for key in ("completion_time_s", "vssim", "extra_distance_m", "success"):
        assert cli[key] == m_py[key], key


def test_the_shipped_actor_in_python_steps_equals_its_cpp_rollout():
    if not ACTOR.exists():
        pytest.skip(f"{ACTOR} not in this checkout")
    env = coadm.parallel_env(obstacles=20)
    actor = coadm.Policy("coadm", policy_file=ACTOR, airframe="multirotor")
    fly_in_python(env, actor, seed=77)
    stepped = env.result()
    world = coadm.World("multirotor", "forest", 20, 77)
    flown = coadm.Policy("coadm", policy_file=ACTOR).fly(world)
    assert stepped == flown
    with pytest.raises(ValueError, match="coadm-bc"):
        coadm.Policy("coadm-bc", policy_file=ACTOR)  # a planner-free actor is not COADM-BC


def test_a_random_episode_ends_by_its_own_rules():
    env = coadm.parallel_env(uav="fixedwing", obstacles=15)
    obs, infos = env.reset(seed=5)
    assert all(o.dtype == np.float32 and o.shape == env.observation_space(a).shape for a, o in obs.items())
    rng = np.random.default_rng(0)
    ended = {}
    limit = env.world.time_limit_s
    while env.agents:
        acts = {a: rng.uniform(-1, 1, 4).astype(np.float32) for a in env.agents}
        obs, rew, term, trunc, infos = env.step(acts)
        assert set(obs) == set(acts)  # every live agent answers
        for a in acts:
            assert np.isfinite(rew[a])
            assert set(infos[a]["reward_terms"]) == set(coadm.REWARD_TERMS)
            if term[a]:
                assert infos[a]["status"] in ("done", "crashed")
                if infos[a]["status"] == "crashed":
                    assert infos[a]["cause"] in coadm.CRASH_CAUSES
            if term[a] or trunc[a]:
                assert a not in env.agents
                ended[a] = (term[a], trunc[a], infos[a]["status"])
    assert set(ended) == set(env.possible_agents)
    r = env.result()
    assert r["end"] in ("success", "crash", "timeout", "stopped")  # stopped: none flies, not all arrived
    if any(t for _, t, _ in ended.values()):
        assert r["end"] == "timeout" and env.world.time_s >= limit - 1e-6
    assert env.world.time_s <= limit + env.world.decision_dt_s
    with pytest.raises(ValueError, match="episode is over"):
        env.step({})


def test_vecenv_buffers_are_zero_copy_read_only_views():
    v = coadm.VecEnv(uav="multirotor", scenario="forest", obstacles=10, num_envs=8, seed=3, threads=2)
    v.reset()
    obs = v.obs
    assert obs.shape == (8, 7, v.obs_dim) and obs.dtype == np.float32
    assert not obs.flags.writeable and not obs.flags.owndata
    before = obs.copy()
    v.step(np.zeros((8, 7, 4), dtype=np.float32))
    assert not np.array_equal(before, obs)  # the same array shows the new step: no copy
    assert np.shares_memory(obs, v.obs)
    assert v.reward.shape == (8, 7) and v.done.dtype == np.uint8 and v.ended.shape == (8,)
    with pytest.raises(ValueError):
        obs[0, 0, 0] = 1.0
    del v  # the view keeps its worlds alive
    assert np.isfinite(obs).all()


def test_bad_arguments_raise_value_error_naming_what_is_wrong(tmp_path):
    with pytest.raises(ValueError, match="helicopter"):
        coadm.parallel_env(uav="helicopter")
    with pytest.raises(ValueError, match="obstacles"):
        coadm.parallel_env(obstacles=-5)
    with pytest.raises(ValueError, match="obstacles"):
        coadm.parallel_env(obstacles=2.5)
    env = coadm.parallel_env(obstacles=5)
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)
    env.reset(seed=1)
    with pytest.raises(ValueError, match=r"actions\['uav_0'\]: shape \(4,\)"):
        env.step({"uav_0": [0.0, 1.0]})
    with pytest.raises(ValueError, match="agent 'uav_9'"):
        env.step({"uav_9": np.zeros(4)})
    with pytest.raises(ValueError, match="a dict"):
        env.step(np.zeros((7, 4)))
    with pytest.raises(ValueError, match="agent 'pilot'"):
        env.action_space("pilot")
    with pytest.raises(ValueError, match="unknown method 'nope'"):
        coadm.Policy("nope")
    with pytest.raises(ValueError, match="--policy|policy"):
        coadm.Policy("coadm")
    with pytest.raises(ValueError, match="missing.ctraj"):
        coadm.metrics(tmp_path / "missing.ctraj")
    with pytest.raises(ValueError, match="num_envs"):
        coadm.VecEnv(num_envs=0)
    v = coadm.VecEnv(num_envs=2, obstacles=3)
    v.reset()
    with pytest.raises(ValueError, match=r"shape \(2, 7, 4\) expected"):
        v.step(np.zeros((7, 4), dtype=np.float32))
    with pytest.raises(ValueError, match="ParallelEnv or coadm.World"):
        coadm.Policy("apfcp").act("not an env")


def test_spaces_and_methods():
    env = coadm.parallel_env()
    space = env.action_space("uav_3")
    a = space.sample()
    assert a.shape == (4,) and np.all(a >= -1) and np.all(a <= 1)
    assert env.state().shape == env.state_space.shape
    assert {"apfcp", "appatt", "pico", "orca", "coadm"} <= set(coadm.methods())
