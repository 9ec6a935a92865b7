"""cavg from Python: the multi-agent SUMO env (libsumo in-process) and trained policies.

Two forms of the same env:

- ``Env`` (array form, fast): ``reset(seed)`` and ``step(actions)`` return
  ``(obs, nbr_idx, nbr_w, alive, reward, done)``; the arrays are read-only zero-copy views of
  the env's buffers, overwritten by the next step (copy them to keep a frame). ``info()`` gives
  the per-step information.
- ``ParallelEnv`` (PettingZoo's parallel API): per-agent dicts keyed by ``"cav_<slot>"``.

``Policy(run_dir, env)`` loads a trained run's policy for deterministic actions.
C++ errors arrive as ``cavg.Error`` subclasses carrying the C++ message.
One env per process (libsumo runs one simulation per process).
"""

import numpy as np

from ._core import (  # noqa: F401
    ConfigError,
    Env,
    Error,
    InputError,
    Policy,
    SumoError,
    UsageError,
    eval_seeds,
)

__all__ = ["Env", "ParallelEnv", "Policy", "Box", "Error", "ConfigError", "InputError",
           "UsageError", "SumoError", "eval_seeds"]


class Box:
    """A bounded box of float32 values (the fields of gymnasium's Box that callers read)."""

    def __init__(self, low, high, shape, dtype=np.float32):
        self.low = np.full(shape, low, dtype=dtype)
        self.high = np.full(shape, high, dtype=dtype)
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)

    def sample(self, rng=None):
        rng = rng or np.random.default_rng()
        return rng.uniform(self.low, self.high).astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        return x.shape == self.shape and bool(np.all(x >= self.low) and np.all(x <= self.high))

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


class ParallelEnv:
    """PettingZoo-style parallel env over ``Env``.

    Agents are the CAV slots ``cav_0 .. cav_<max_agents-1>``; ``agents`` lists the slots holding a
    CAV this step. Observations are the local observation vectors (obs_dim,); each agent's info
    holds its graph: ``neighbors`` (agent names of N_i, itself first) and ``weights`` (the
    adjacency weights M(i, j)), plus the env's per-step information. Rewards are the shared
    reward; a collision terminates every agent, the horizon truncates them.
    """

    metadata = {"name": "cavg_sumo_v0", "render_modes": []}

    def __init__(self, config, sets=(), work_dir=""):
        self.env = Env(config, list(sets), work_dir)
        n = self.env.max_agents
        self.possible_agents = [f"cav_{i}" for i in range(n)]
        self.agents = []
        lo, hi = self.env.action_bounds
        self._obs_space = Box(-np.inf, np.inf, (self.env.obs_dim,))
        self._act_space = Box(lo, hi, (1,))
        self._actions = np.zeros(n, dtype=np.float32)
        self._index = {a: i for i, a in enumerate(self.possible_agents)}

    def observation_space(self, agent):
        return self._obs_space

    def action_space(self, agent):
        return self._act_space

    def state(self):
        """The centralised observation (every slot's observation, then the alive mask)."""
        return self.env.central_obs[0].copy()

    def reset(self, seed=None, options=None):
        if seed is None:
            seed = int(np.random.default_rng().integers(0, 2**63))
        out = self.env.reset(int(seed))
        obs, infos = self._dicts(out)
        return obs, infos

    def step(self, actions):
        acts, index = self._actions, self._index
        acts[:] = 0.0
        for agent, a in actions.items():
            acts[index[agent]] = a[0] if hasattr(a, "__len__") else a
        out = self.env.step(acts)
        obs, infos = self._dicts(out)
        reward = float(out[4])
        done = bool(out[5])
        collided = self.env.collided
        rewards = dict.fromkeys(obs, reward)
        terminations = dict.fromkeys(obs, done and collided)
        truncations = dict.fromkeys(obs, done and not collided)
        if done:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def close(self):
        pass

    def _dicts(self, out):
        obs_a, idx, w, alive, _, _ = out
        info = self.env.info()
        names = self.possible_agents
        obs_copy = np.array(obs_a)  # one copy; each agent's observation is a row of it
        idx_l, w_l = idx.tolist(), w.tolist()
        live = [i for i, m in enumerate(alive.tolist()) if m > 0.5]
        self.agents = [names[i] for i in live]
        obs, infos = {}, {}
        for i in live:
            name = names[i]
            obs[name] = obs_copy[i]
            row, wr = idx_l[i], w_l[i]
            nb = [k for k, j in enumerate(row) if j >= 0]
            infos[name] = {"neighbors": [names[row[k]] for k in nb],
                           "weights": np.array([wr[k] for k in nb], dtype=np.float32), "env": info}
        return obs, infos
