"""Shared pieces of the Python module's tests (run by ctest with PYTHONPATH set to the build)."""

import os
import subprocess
import tempfile

import numpy as np

SOURCE_DIR = os.environ.get(
    "CAVG_SOURCE_DIR", os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
PROBE = os.environ.get("CAVG_ENV_PROBE", "")
RING_V2 = os.path.join(SOURCE_DIR, "experiments", "ring-v2.yaml")
# Short episodes keep the tests quick; the env code is the full ring-v2 env.
SHORT = ["env.warmup_steps=100", "env.horizon=120"]


def actions_for(steps, n, seed):
    """A fixed pseudo-random action sequence (steps x n, float32, m/s^2)."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.0, 1.0, size=(steps, n)).astype(np.float32)


def record(out):
    """The bytes of one output in cavg_env_probe's record layout."""
    obs, idx, w, alive, reward, done = out
    return b"".join([
        np.ascontiguousarray(obs, dtype=np.float32).tobytes(),
        np.ascontiguousarray(alive, dtype=np.float32).tobytes(),
        np.ascontiguousarray(idx, dtype=np.int32).tobytes(),
        np.ascontiguousarray(w, dtype=np.float32).tobytes(),
        np.array([reward, 1.0 if done else 0.0], dtype=np.float32).tobytes(),
    ])


def run_probe(args, **kw):
    if not PROBE:
        raise RuntimeError("CAVG_ENV_PROBE is not set (run the tests through ctest)")
    work = tempfile.mkdtemp(prefix="cavg-probe-")
    return subprocess.run([PROBE] + args + ["--work", work], capture_output=True, text=True, **kw)


class ScriptedEnv:
    """An object with cavg.Env's interface whose alive masks follow a script (one row per output,
    the reset's first), for the ParallelEnv's slot logic independently of SUMO. Observation row s
    at output t is [t, s, 0...]; the reward of output t is -t; the last row ends the episode
    (``collide`` makes it a collision). ``uid``: per-output agent_uid rows, or None (an env
    without the field)."""

    def __init__(self, alive_rows, obs_dim=6, k=3, collide=False, uid=None, closed=False):
        self.rows = [np.asarray(r, dtype=np.float32) for r in alive_rows]
        self.max_agents = len(self.rows[0])
        self.obs_dim, self.neighbor_slots = obs_dim, k
        self.horizon = len(self.rows) - 1
        self.closed = closed
        self.obs_bounds = (np.full(obs_dim, -1e6, np.float32), np.full(obs_dim, 1e6, np.float32))
        self.action_bounds = (-1.0, 1.0)
        self.step_s = 0.1
        self.gui = False
        self.collide = collide
        self.uids = uid
        self.t = 0
        self.actions = []

    def _out(self):
        n, t = self.max_agents, self.t
        alive = self.rows[t]
        obs = np.zeros((n, self.obs_dim), np.float32)
        obs[:, 0], obs[:, 1] = t, np.arange(n)
        obs[alive < 0.5] = 0.0
        idx = np.full((n, self.neighbor_slots), -1, np.int32)
        idx[:, 0] = np.where(alive > 0.5, np.arange(n), -1)
        w = np.where(idx >= 0, 1.0, 0.0).astype(np.float32)
        self.done = t == self.horizon
        self.collided = self.done and self.collide
        self.central_obs = np.concatenate([obs.ravel(), alive])[None, :]
        return obs, idx, w, alive, float(-t), self.done

    @property
    def agent_uid(self):
        return None if self.uids is None else np.asarray(self.uids[self.t], dtype=np.int32)

    def reset(self, seed):
        self.t = 0
        self.seed = seed
        return self._out()

    def step(self, actions):
        self.actions.append(np.array(actions))
        self.t += 1
        return self._out()

    def info(self):
        return {"step": self.t, "time_s": 0.1 * self.t}

    def set_cav_control(self, on):
        self.cav_control = on


def check_contract(tc, env, seed, max_steps=None, act=None):
    """Runs one episode of a ParallelEnv and asserts the parallel contract at every step (the
    project's own statement of PettingZoo's clauses). Returns (steps, left, names_per_slot): the
    steps taken, the agents that left before the end, the names each slot held."""
    obs, infos = env.reset(seed=seed)
    tc.assertEqual(set(obs), set(env.agents))
    tc.assertEqual(set(infos), set(env.agents))
    rng = np.random.default_rng(seed)
    finished, left = set(), []
    per_slot = {}
    live = set(env.agents)
    prev_obs = dict(obs)
    steps = 0
    for a in env.agents:
        per_slot.setdefault(infos[a]["slot"], []).append(a)
    while env.agents:
        tc.assertTrue(set(env.agents) <= set(env.possible_agents))
        acts = {a: (act(a) if act else rng.uniform(-0.3, 0.3, 1).astype(np.float32))
                for a in env.agents}
        obs, rew, term, trunc, infos = env.step(acts)
        steps += 1
        for d in (rew, term, trunc, infos):
            tc.assertEqual(set(d), set(obs))
        new = set(obs) - live
        for a in sorted(new):
            per_slot.setdefault(infos[a]["slot"], []).append(a)
        for a in env.agents:
            tc.assertNotIn(a, finished, "an agent revived")
        for a in obs:
            tc.assertTrue(env.observation_space(a).contains(obs[a]), (a, obs[a]))
            tc.assertIsInstance(rew[a], float)
        for a in new:
            tc.assertEqual(rew[a], 0.0)
            tc.assertFalse(term[a] or trunc[a])
        # Every agent present before the step is in the step's dicts (with its last entry if it
        # left): no agent vanishes.
        tc.assertTrue(live <= set(obs), live - set(obs))
        for a in obs:
            if a in live and term[a] and not env.env.done:
                left.append(a)
                tc.assertTrue(infos[a]["left"])
                np.testing.assert_array_equal(obs[a], prev_obs[a])  # its last observation
                tc.assertEqual(rew[a], env.env.reward)
        done_now = {a for a in obs if term[a] or trunc[a]}
        finished |= done_now
        live = (live | new) - done_now
        tc.assertEqual(set(env.agents), live)
        if env.agents:
            tc.assertFalse(env.env.done)
        else:
            tc.assertTrue(env.env.done, "agents is empty while the episode goes on")
        prev_obs = dict(obs)
        if max_steps and steps >= max_steps:
            break
    return steps, left, per_slot
