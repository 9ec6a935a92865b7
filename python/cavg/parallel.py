"""cavg.ParallelEnv: PettingZoo's parallel API (per-agent dicts) over the array-form Env.

The contract (docs/python.md gives it in full):

- An agent is one CAV under control, named ``cav_<k>``, k = 0, 1, 2, ... in the order the CAVs
  of the episode came under control; a name never revives within an episode. A CAV that leaves
  (arrival, teleport) is reported once more, in the step in which it leaves, with its last
  observation, that step's reward and ``terminated=True``; it is then gone from ``agents``.
  An agent's first entry (the step it appears in) has reward 0.
- The horizon truncates every agent present; a collision terminates them.
- Slots: a leaving CAV is seen as its slot's alive mask going 1 -> 0, a new one as 0 -> 1 (the
  env's own ids, ``Env.agent_uid``, are used when the env has them).
- When no CAV is under control while the episode goes on, step() advances the env until one
  comes or the episode ends (``info["steps_without_agents"]`` counts those steps), so that
  ``agents == []`` means that the episode is over.
"""

import os
import shutil
import tempfile
import time
import warnings
import weakref

import numpy as np

from . import _png
from ._core import Env, _agent_entries
from .actions import ActionEncoder
from .spaces import check_seed, make_box


class _SpaceMap:
    """A read-only mapping agent -> space that builds each agent's space on first use (it refers
    to its env weakly, so that an env dropped without close() is freed at once)."""

    def __init__(self, env, method):
        self._env, self._method = weakref.ref(env), method

    def _fn(self, agent):
        return getattr(self._env(), self._method)(agent)

    def __getitem__(self, agent):
        if agent not in self._env()._known:
            raise KeyError(agent)
        return self._fn(agent)

    def __contains__(self, agent):
        return agent in self._env()._known

    def __iter__(self):
        return iter(self._env().possible_agents)

    def __len__(self):
        return len(self._env().possible_agents)

    def keys(self):
        return list(self._env().possible_agents)

    def items(self):
        return [(a, self._fn(a)) for a in self._env().possible_agents]


def gui_available(binary="sumo-gui"):
    """(True, "") when sumo-gui can show the env, else (False, why)."""
    if not os.environ.get("DISPLAY"):
        return False, ("no X display (DISPLAY is unset); run under xvfb-run -a, or from a "
                       "desktop session")
    if shutil.which(binary) is None:
        return False, f"'{binary}' not found (install Debian's 'sumo' package)"
    return True, ""


class ParallelEnv:
    """PettingZoo-style parallel env of a cavg config (see the module's docstring).

    ``ParallelEnv(config, sets=(), work_dir="", render_mode=None)``; ``render_mode="rgb_array"``
    runs SUMO in sumo-gui (over TraCI) so that ``render()`` returns the view as an (H, W, 3)
    uint8 array; without a display it warns once and ``render()`` returns None.
    """

    metadata = {"name": "cavg_sumo_v1", "render_modes": ["rgb_array"], "is_parallelizable": True}

    def __init__(self, config, sets=(), work_dir="", render_mode=None, env=None):
        """``env``: an Env made already (or an object with its interface, e.g. a test's)."""
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self._render_note = ""
        gui = False
        if render_mode == "rgb_array":
            gui, self._render_note = gui_available()
            if not gui:
                warnings.warn(f"cavg.ParallelEnv: render() will return None: {self._render_note}")
        self.env = env if env is not None else Env(config, list(sets), work_dir, gui=gui)
        gui = bool(self.env.gui)
        self._setup(self.env, gui)

    def _setup(self, env, gui):
        self.metadata = dict(self.metadata, render_fps=1.0 / env.step_s)
        n = env.max_agents
        # Each slot holds one CAV at a time and stays free for one output between two (the
        # slot contract), so a slot has at most ceil((horizon + 1) / 2) occupants an episode.
        occupants = n if env.closed else n * ((env.horizon + 2) // 2)
        self.possible_agents = [f"cav_{k}" for k in range(occupants)]
        self._known = set(self.possible_agents)
        self.agents = []
        lo, hi = env.obs_bounds
        self._obs_low, self._obs_high = lo, hi
        self._act_bounds = env.action_bounds
        self._obs_spaces, self._act_spaces = {}, {}
        self.observation_spaces = _SpaceMap(self, "observation_space")
        self.action_spaces = _SpaceMap(self, "action_space")
        self.state_space = make_box(np.concatenate([np.tile(lo, n), np.zeros(n, np.float32)]),
                                    np.concatenate([np.tile(hi, n), np.ones(n, np.float32)]),
                                    (n * env.obs_dim + n,))
        self._encoder = ActionEncoder(n, *self._act_bounds, self._known)
        self._np_random = None
        self._slot_name = [None] * n
        self._slot_uid = [-1] * n
        self._next_uid = 0
        self._prev_obs = None
        self._live = {}
        self._names_gen = 0
        self._prev_alive, self._live_gen = None, -1
        self._shots = tempfile.mkdtemp(prefix="cavg-render-") if gui else ""
        self._frame_file, self._frame, self._frames = "", None, 0

    # --- PettingZoo's attributes --------------------------------------------------------------

    @property
    def num_agents(self):
        return len(self.agents)

    @property
    def max_num_agents(self):
        return len(self.possible_agents)

    @property
    def unwrapped(self):
        return self

    @property
    def np_random(self):
        """The generator that draws the episode seed of a reset() without a seed."""
        if self._np_random is None:
            self._np_random = np.random.default_rng()
        return self._np_random

    def __str__(self):
        return self.metadata.get("name", type(self).__name__)

    def observation_space(self, agent):
        space = self._obs_spaces.get(agent)
        if space is None:
            if agent not in self._known:
                raise ValueError(f"observation_space: unknown agent {agent!r}")
            space = self._obs_spaces[agent] = make_box(self._obs_low, self._obs_high,
                                                       self._obs_low.shape)
        return space

    def action_space(self, agent):
        space = self._act_spaces.get(agent)
        if space is None:
            if agent not in self._known:
                raise ValueError(f"action_space: unknown agent {agent!r}")
            lo, hi = self._act_bounds
            space = self._act_spaces[agent] = make_box(lo, hi, (1,))
        return space

    def state(self):
        """The centralised observation (every slot's observation, then the alive mask)."""
        return self._live_env().central_obs[0].copy()

    # --- reset / step -------------------------------------------------------------------------

    def reset(self, seed=None, options=None):
        """Starts an episode. ``seed``: the episode's seed (a non-negative integer; later resets
        without a seed draw theirs from a generator seeded by it). ``options``: None or a dict;
        ``{"cav_control": False}`` lets the CAVs drive with the human model (the IDM baseline,
        actions ignored), True gives them back to the actions; other keys warn."""
        env = self._live_env()
        seed = check_seed(seed, "reset: seed")
        if options is not None:
            self._apply_options(options)
        if seed is not None:
            self._np_random = np.random.default_rng(seed)
        else:
            seed = int(self.np_random.integers(0, 2**63))
        out = env.reset(seed)
        self._slot_name = [None] * env.max_agents
        self._slot_uid = [-1] * env.max_agents
        self._next_uid = 0
        self._prev_alive, self._live = None, {}
        self._names_gen += 1
        self._frame_file, self._frame = "", None
        obs, _, _, _, infos = self._transition(out)
        return obs, infos

    def _apply_options(self, options):
        if not isinstance(options, dict):
            raise ValueError("reset: options: expected a dict or None, got "
                             f"{type(options).__name__}")
        for key, value in options.items():
            if key == "cav_control":
                if not isinstance(value, (bool, np.bool_)):
                    raise ValueError("reset: options['cav_control']: expected a bool, got "
                                     f"{value!r}")
                self.env.set_cav_control(bool(value))
            else:
                warnings.warn(f"cavg.ParallelEnv.reset: option {key!r} is not one of the env's "
                              "(cav_control); ignored")

    def step(self, actions):
        """Applies ``actions`` ({agent: array of shape (1,)} in m/s^2) for every agent in
        ``agents`` and advances one decision step; returns (obs, rewards, terminations,
        truncations, infos). Errors: see cavg.actions.ActionEncoder."""
        env = self._live_env()
        if not self.agents:
            raise RuntimeError("step: the episode is over (agents is empty); call reset()")
        acts, clipped = self._encoder.encode(actions, self._live)
        if self._shots:
            self._frames += 1
            self._frame_file = os.path.join(self._shots, f"frame{self._frames % 2}.png")
            if os.path.exists(self._frame_file):
                os.remove(self._frame_file)
            env.request_screenshot(self._frame_file)
            self._frame = None
        return self._transition(env.step(acts), clipped)

    def _transition(self, out, clipped=None):
        """The dicts of one output: the agents present, the ones that left in it and the new ones
        (and, while no agent is present and the episode goes on, of the steps until one comes)."""
        obs_d, rew_d, term_d, trunc_d, info_d = {}, {}, {}, {}, {}
        env = self.env
        skipped = 0
        while True:
            alive = out[3].tolist()
            reward, done = float(out[4]), bool(out[5])
            collided = env.collided if done else False
            self._leavers(alive, reward, obs_d, rew_d, term_d, trunc_d, info_d)
            self._present(out, alive, reward, done, collided,
                          (obs_d, rew_d, term_d, trunc_d, info_d), clipped)
            if done or self.agents:
                break
            out = env.step(self._encoder.zeros)
            skipped += 1
        if skipped:
            for info in info_d.values():
                info["env"]["steps_without_agents"] = skipped
        if done:
            self.agents = []
        return obs_d, rew_d, term_d, trunc_d, info_d

    def _leavers(self, alive, reward, obs_d, rew_d, term_d, trunc_d, info_d):
        uid = self.env.agent_uid
        if uid is None and alive == self._prev_alive:
            return  # the same slots alive as in the previous output: no one left
        uid = uid.tolist() if uid is not None else None
        for s, name in enumerate(self._slot_name):
            if name is None:
                continue
            if alive[s] > 0.5 and (uid is None or uid[s] == self._slot_uid[s]):
                continue
            obs_d[name] = self._prev_obs[s]
            rew_d[name] = reward
            term_d[name], trunc_d[name] = True, False
            info_d[name] = {"slot": s, "left": True, "env": self.env.info()}
            self._slot_name[s] = None
            self._names_gen += 1

    def _present(self, out, alive, reward, done, collided, dicts, clipped):
        """The entries of the agents present in `out` (new ones named here)."""
        obs_d, rew_d, term_d, trunc_d, info_d = dicts
        obs_c = np.array(out[0])
        self._prev_obs = obs_c
        names = self._slot_name
        if alive == self._prev_alive and self._live_gen == self._names_gen:
            live, new = self._live, ()  # the same CAVs as in the previous output
        else:
            live, new = {}, []
            for s, a in enumerate(alive):
                if a > 0.5:
                    if names[s] is None:
                        new.append(s)
                    else:
                        live[names[s]] = s
            if new:
                self._name_new(new, live)
                self._names_gen += 1
            self._live, self._prev_alive, self._live_gen = live, alive, self._names_gen
        if done and new:  # a CAV that arrives in the episode's last output never acts: unreported
            live = {a: s for a, s in live.items() if s not in new}
            new = ()
        self.agents = list(live)
        info = self.env.info()
        if clipped is not None:
            info["actions_clipped"] = len(clipped)
        term, trunc = done and collided, done and not collided
        _agent_entries(live, obs_c, np.array(out[2]), out[1], names, info, clipped, reward,
                       term, trunc, new, dicts)

    def _name_new(self, new, live):
        """Names the CAVs new in slots `new`: the env's agent_uid when it has one, else the next
        number of the episode's count."""
        uid = self.env.agent_uid
        uid = uid.tolist() if uid is not None else None
        names = self._slot_name
        for s in new:
            k = uid[s] if uid is not None else self._next_uid
            self._next_uid = max(self._next_uid, k) + 1
            names[s] = f"cav_{k}"
            self._slot_uid[s] = k
        # `agents` keeps the slot order
        order = sorted(list(live.values()) + new)
        live.clear()
        live.update((names[s], s) for s in order)

    # --- render / close -----------------------------------------------------------------------

    def render(self):
        """rgb_array: the sumo-gui view after the latest step, (H, W, 3) uint8; None before the
        first step of an episode, with render_mode None, or without a display (warned)."""
        if self.render_mode is None:
            warnings.warn("cavg.ParallelEnv.render: render_mode is None; make the env with "
                          "render_mode='rgb_array'")
            return None
        if not self._shots:
            warnings.warn(f"cavg.ParallelEnv.render: no frame: {self._render_note}")
            return None
        if self._frame is None and self._frame_file:
            deadline = time.monotonic() + 10.0
            while time.monotonic() < deadline:
                try:
                    self._frame = _png.read_rgb(self._frame_file)
                    break
                except (OSError, ValueError):  # not written yet, or being written
                    time.sleep(0.02)
        return self._frame

    def close(self):
        """Releases the env (its SUMO session ends when nothing else refers to it)."""
        self.env = None
        self.agents = []
        if self._shots:
            shutil.rmtree(self._shots, ignore_errors=True)
            self._shots = ""

    def _live_env(self):
        if self.env is None:
            raise RuntimeError("cavg.ParallelEnv: the env is closed")
        return self.env
