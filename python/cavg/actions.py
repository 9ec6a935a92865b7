"""The dict form's action check: {agent: action} -> the env's (max_agents,) float32 array.

Rules (docs/python.md, "Actions"):

- every agent in ``agents`` needs an action; a missing one is a ValueError naming it;
- an action is a numpy array of shape (1,) with a floating dtype, a Python float or a numpy
  floating scalar; another shape or dtype (integer, bool, complex, object) is a ValueError;
- NaN and +-inf are a ValueError;
- a value outside the action bounds is clipped to them; the agent's info says
  ``action_clipped=True`` and ``info["env"]["actions_clipped"]`` counts the step's clipped actions;
- an agent that is not in ``possible_agents`` (unknown) or not in ``agents`` (not yet present,
  or already gone: dead) is a ValueError naming it.

Every error names the agent and is raised before the env steps.
"""

import numpy as np

from ._core import _encode_fast


class ActionEncoder:
    def __init__(self, n, low, high, known):
        self.low, self.high = float(low), float(high)
        self.known = known
        self.actions = np.zeros(n, dtype=np.float32)
        self.zeros = np.zeros(n, dtype=np.float32)
        self.clipped = 0

    def _value(self, agent, a):
        """The float of one action, or ValueError naming the agent."""
        if type(a) is np.ndarray:
            if a.shape != (1,):
                raise ValueError(f"actions[{agent!r}]: expected shape (1,), got {a.shape}")
            if a.dtype.kind != "f":
                raise ValueError(f"actions[{agent!r}]: expected a floating dtype, got {a.dtype}")
            return float(a[0])
        if type(a) is float or isinstance(a, np.floating):
            return float(a)
        if isinstance(a, (list, tuple)):
            return self._value(agent, np.asarray(a))
        if isinstance(a, np.ndarray):  # a subclass
            return self._value(agent, np.asarray(a))
        raise ValueError(f"actions[{agent!r}]: expected an array of shape (1,) or a float, got "
                         f"{type(a).__name__} {a!r}")

    def _unknown(self, agent, live):
        if agent in self.known:
            raise ValueError(f"actions: agent {agent!r} is not present (not yet arrived, or "
                             "already terminated or truncated); agents lists the present ones")
        raise ValueError(f"actions: unknown agent {agent!r} (not in possible_agents)")

    def encode(self, actions, live):
        """(array, set of slots whose action was clipped) for ``actions`` given the present
        agents ``live`` ({name: slot}). The common case (float arrays of shape (1,) or floats,
        all valid) runs in C++ (_core._encode_fast); anything else runs the checked loop below,
        which raises the errors."""
        clipped = _encode_fast(actions, live, self.actions, self.low, self.high)
        if clipped is not None:
            self.clipped = len(clipped)
            return self.actions, clipped
        return self._encode_checked(actions, live)

    def _encode_checked(self, actions, live):
        if not isinstance(actions, dict):
            raise ValueError(f"actions: expected a dict {{agent: action}}, got "
                             f"{type(actions).__name__}")
        acts = self.actions
        acts.fill(0.0)
        lo, hi = self.low, self.high
        clipped = set()
        ndarray = np.ndarray
        get = live.get
        for agent, a in actions.items():
            s = get(agent)
            if s is None:
                self._unknown(agent, live)
            if type(a) is ndarray and a.shape == (1,) and a.dtype.kind == "f":
                v = a.item()
            else:
                v = self._value(agent, a)
            if not lo <= v <= hi:
                if v != v or v - v != 0.0:  # NaN or +-inf
                    raise ValueError(f"actions[{agent!r}]: not finite ({v})")
                v = lo if v < lo else hi
                clipped.add(s)
            acts[s] = v
        if len(actions) != len(live):
            missing = [a for a in live if a not in actions]
            raise ValueError(f"actions: no action for agent(s) {', '.join(map(repr, missing))} "
                             "(every agent in agents needs one)")
        self.clipped = len(clipped)
        return acts, clipped
