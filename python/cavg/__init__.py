"""cavg from Python: the multi-agent SUMO env (libsumo in-process) and trained policies.

Three forms of the same env (docs/python.md):

- ``Env`` (array form, fast): ``reset(seed)`` and ``step(actions)`` return
  ``(obs, nbr_idx, nbr_w, alive, reward, done)``; the arrays are read-only zero-copy views of
  the env's buffers, overwritten by the next step (copy them to keep a frame). ``info()`` gives
  the per-step information.
- ``ParallelEnv`` (PettingZoo's parallel API): per-agent dicts keyed by ``"cav_<k>"``.
- ``VectorEnv`` (array form, many envs): one worker process per env, shared-memory buffers.

``Policy(run_dir, env)`` loads a trained run's policy for deterministic actions.
C++ errors arrive as ``cavg.Error`` subclasses carrying the C++ message.
One env per process (libsumo runs one simulation per process).
"""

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
from .parallel import ParallelEnv  # noqa: F401
from .spaces import HAVE_GYMNASIUM, Box  # noqa: F401
from .vector import VectorEnv, WorkerError  # noqa: F401

__all__ = ["Env", "ParallelEnv", "VectorEnv", "WorkerError", "Policy", "Box", "HAVE_GYMNASIUM",
           "Error", "ConfigError", "InputError", "UsageError", "SumoError", "eval_seeds"]
