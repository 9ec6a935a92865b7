"""The Python env's trajectory equals the C++ env's (cavg_env_probe) for the same seed and actions,
byte for byte: observations, alive mask, neighbour indices and weights, reward, done."""

import os
import tempfile
import unittest

import numpy as np

import cavg
from support import RING_V2, SHORT, actions_for, record, run_probe


class CppEquality(unittest.TestCase):
    def test_same_trajectory_as_cpp(self):
        seed, steps = 42, 120
        env = cavg.Env(RING_V2, SHORT)
        acts = actions_for(steps, env.max_agents, 5)
        tmp = tempfile.mkdtemp(prefix="cavg-eq-")
        act_file = os.path.join(tmp, "actions.f32")
        out_file = os.path.join(tmp, "cpp.bin")
        acts.tofile(act_file)
        r = run_probe(["trajectory", "--config", RING_V2] + sum((["--set", s] for s in SHORT), [])
                      + ["--seed", str(seed), "--actions", act_file, "--out", out_file])
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(out_file, "rb") as f:
            cpp = f.read()

        py = [record(env.reset(seed))]
        for a in acts:
            out = env.step(a)
            py.append(record(out))
            if out[5]:
                break
        rec = len(py[0])
        self.assertEqual(len(cpp) % rec, 0)
        self.assertEqual(len(cpp) // rec, len(py))  # reset + every step up to the horizon
        self.assertEqual(len(py), steps + 1)
        for t, frame in enumerate(py):
            self.assertEqual(cpp[t * rec:(t + 1) * rec], frame, f"output {t} differs")
        # The actions reach the env: the last frame differs from a zero-action run's.
        zero = [record(env.reset(seed))]
        for _ in range(steps):
            zero.append(record(env.step(np.zeros(env.max_agents, dtype=np.float32))))
        self.assertNotEqual(zero[-1], py[-1])


if __name__ == "__main__":
    unittest.main()
