"""COADM from Python: the UAV-swarm worlds, the planners and trained actors,
the metrics, and trajectory files the viewer (`coadm view`) opens.

    import coadm
    env = coadm.parallel_env(uav="multirotor", scenario="forest", obstacles=20)
    obs, infos = env.reset(seed=1001)
    while env.agents:
        actions = {a: env.action_space(a).sample() for a in env.agents}
        obs, rewards, terminations, truncations, infos = env.step(actions)
    env.write_trajectory("episode.ctraj")      # then: coadm view episode.ctraj

`parallel_env` follows PettingZoo's parallel API (dicts keyed by agent name,
agents leave `env.agents` when they reach their goal or crash); spaces are
Gymnasium's `Box` where gymnasium is installed, `coadm.Box` otherwise.
`VecEnv` steps many worlds at once in C++ with zero-copy NumPy views of its
batch buffers. `Policy("pico")` or `Policy("coadm", policy_file=...)` flies
the planners and trained actors; `metrics(path)` measures a trajectory file.
"""

from __future__ import annotations

import numpy as np

from . import _coadm
from ._coadm import ACTION_DIM, CRASH_CAUSES, REWARD_TERMS, VecEnv, World

__all__ = ["Box", "ParallelEnv", "Policy", "VecEnv", "World", "metrics", "methods", "parallel_env",
           "ACTION_DIM", "CRASH_CAUSES", "REWARD_TERMS"]

_STATUS = {0: "flying", 1: "done", 2: "crashed"}


class Box:
    """A box of float32 values (what gymnasium.spaces.Box would be): shape, low, high, sample()."""

    def __init__(self, low, high, shape, dtype=np.float32, seed=None):
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()
        self._rng = np.random.default_rng(seed)

    def seed(self, seed=None):
        self._rng = np.random.default_rng(seed)

    def sample(self):
        low = np.where(np.isfinite(self.low), self.low, -1.0)
        high = np.where(np.isfinite(self.high), self.high, 1.0)
        return self._rng.uniform(low, high).astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        return x.shape == self.shape and bool(np.all(x >= self.low) and np.all(x <= self.high))

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


def _box(low, high, shape):
    try:
        from gymnasium import spaces  # optional
        return spaces.Box(low=low, high=high, shape=shape, dtype=np.float32)
    except ImportError:
        return Box(low, high, shape)


def methods():
    """The names `Policy` accepts (planners, learned methods, the reference controller)."""
    return _coadm.methods()


def metrics(path):
    """The metrics of one trajectory file, as `coadm metrics` computes them (a dict)."""
    return _coadm.metrics(str(path))


class Policy:
    """A method of `coadm eval` flying every UAV of a world from its own observation.

    Policy("apfcp"), Policy("pico"), ..., or Policy("coadm", policy_file="models/.../actor.pt",
    airframe="multirotor"). `act(env)` gives the actions of the env's current observations as a
    dict (a ParallelEnv) or an array (a World); `fly(env)` flies the rest of the episode in C++.
    """

    def __init__(self, method, policy_file="", params_file="", airframe="multirotor"):
        self._p = _coadm.Policy(method, str(policy_file), str(params_file), airframe)
        self.name = method

    def reset(self, env):
        self._p.reset(_world_of(env))

    def act(self, env):
        a = self._p.act(_world_of(env))
        if isinstance(env, ParallelEnv):
            return {agent: a[env.agent_index(agent)] for agent in env.agents}
        return a

    def fly(self, env):
        r = self._p.fly(_world_of(env))
        if isinstance(env, ParallelEnv):
            env.agents = []
        return r


def _world_of(env):
    if isinstance(env, ParallelEnv):
        return env.world
    if isinstance(env, World):
        return env
    raise ValueError(f"env: a coadm.ParallelEnv or coadm.World, got {type(env).__name__}")


class ParallelEnv:
    """PettingZoo-style parallel environment over one COADM world (seven UAVs in formation).

    Agents are "uav_0".."uav_6". Observations are float32 vectors (`coadm describe-obs` lists
    their layout); actions are 4 floats in [-1, 1] (multi-rotor: forward, left, up velocity and
    yaw rate in the heading frame; fixed wing: airspeed, bank, flight-path angle, unused).
    An agent terminates when it reaches its goal or crashes; all truncate at the time limit.
    infos[agent] holds its status, crash cause and the weighted reward terms of the decision;
    `env.state()` is the global state of the mixing critic.
    """

    metadata = {"name": "coadm_swarm_v0", "render_modes": []}

    def __init__(self, uav="multirotor", scenario="forest", obstacles=-1, seed=1):
        if not isinstance(uav, str) or not isinstance(scenario, str):
            raise ValueError("uav and scenario: names (multirotor, forest, ...) or YAML file paths")
        if not isinstance(obstacles, (int, np.integer)) or isinstance(obstacles, bool):
            raise ValueError(f"obstacles: an integer, got {obstacles!r}")
        self.world = World(uav, scenario, int(obstacles), _seed(seed))
        n = self.world.n_uav
        self.possible_agents = [f"uav_{i}" for i in range(n)]
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.agents = []
        self._obs_space = _box(-np.inf, np.inf, (self.world.obs_dim,))
        self._act_space = _box(-1.0, 1.0, (ACTION_DIM,))
        self.state_space = _box(-np.inf, np.inf, (self.world.state_dim,))

    def agent_index(self, agent):
        try:
            return self._index[agent]
        except KeyError:
            raise ValueError(f"agent {agent!r}: not one of {self.possible_agents}") from None

    def observation_space(self, agent):
        self.agent_index(agent)
        return self._obs_space

    def action_space(self, agent):
        self.agent_index(agent)
        return self._act_space

    @property
    def num_agents(self):
        return len(self.agents)

    @property
    def max_num_agents(self):
        return len(self.possible_agents)

    def reset(self, seed=None, options=None):
        """A new episode on scenario seed `seed` (the same seed, the same forest)."""
        if seed is not None:
            self.world.reset(_seed(seed))
        else:
            self.world.reset(self.world.scenario_seed + 1)
        self.agents = list(self.possible_agents)
        obs = self.world.observations()
        now = self._now()
        return ({a: obs[i] for i, a in enumerate(self.agents)},
                {a: self._info(i, now) for i, a in enumerate(self.agents)})

    def step(self, actions):
        """actions: a dict agent -> 4 floats; agents missing from it hover (zero action)."""
        if not self.agents:
            raise ValueError("step(): the episode is over (no agents left); reset() first")
        if not isinstance(actions, dict):
            raise ValueError(f"actions: a dict keyed by agent name, got {type(actions).__name__}")
        a = np.zeros((self.world.n_uav, ACTION_DIM), dtype=np.float32)
        for agent, act in actions.items():
            i = self.agent_index(agent)
            v = np.asarray(act, dtype=np.float32)
            if v.shape != (ACTION_DIM,):
                raise ValueError(f"actions[{agent!r}]: shape ({ACTION_DIM},) expected, got {v.shape}")
            a[i] = v
        live = list(self.agents)
        self.world.step(a)
        obs = self.world.observations()
        rew = self.world.rewards()
        status = self.world.status()
        over = self.world.episode_over
        timeout = over and self.world.episode_end == "timeout"
        observations, rewards, terminations, truncations, infos = {}, {}, {}, {}, {}
        now = self._now()
        for agent in live:
            i = self._index[agent]
            observations[agent] = obs[i]
            rewards[agent] = float(rew[i])
            terminations[agent] = bool(status[i] != 0)
            truncations[agent] = bool(status[i] == 0 and over)
            infos[agent] = self._info(i, now)
        self.agents = [] if over else [a for a in live if not (terminations[a] or truncations[a])]
        if timeout:
            for agent in live:
                infos[agent]["timeout"] = True
        return observations, rewards, terminations, truncations, infos

    def _now(self):
        """What every agent's info reads this step, fetched from the world once."""
        return (self.world.status(), self.world.causes(), self.world.reward_terms(),
                float(self.world.team_reward), self.world.time_s)

    def _info(self, i, now):
        status, causes, terms, team, time_s = now
        return {"status": _STATUS[int(status[i])],
                "cause": causes[i],
                "reward_terms": {name: float(terms[i, k]) for k, name in enumerate(REWARD_TERMS)},
                "team_reward": team,
                "time_s": time_s}

    def state(self):
        return self.world.global_state()

    def result(self):
        """The episode's result (as in a trajectory's header): end, success, per-UAV outcome."""
        return self.world.result()

    def write_trajectory(self, path):
        """The episode so far as a .ctraj file (`coadm view`, `coadm metrics`, `metrics()`)."""
        self.world.write_trajectory(str(path))

    def close(self):
        pass


def parallel_env(uav="multirotor", scenario="forest", obstacles=-1, seed=1):
    """A PettingZoo-style parallel environment: `ParallelEnv(uav, scenario, obstacles, seed)`."""
    return ParallelEnv(uav=uav, scenario=scenario, obstacles=obstacles, seed=seed)


def _seed(seed):
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0 or seed >= 2**64:
        raise ValueError(f"seed: an integer from 0 to 2^64-1, got {seed!r}")
    return int(seed)
