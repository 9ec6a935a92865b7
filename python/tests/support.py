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
