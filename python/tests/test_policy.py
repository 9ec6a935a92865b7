"""cavg.Policy: a trained run's deterministic policy from Python gives the episode return that
`cavg eval` reports for the same run and seed, to the last bit."""

import json
import os
import subprocess
import tempfile
import unittest

import numpy as np

import cavg
from support import SOURCE_DIR

BINARY = os.environ.get("CAVG_BINARY", "")
RING_V0 = os.path.join(SOURCE_DIR, "experiments", "ring-v0.yaml")
SETS = ["seed=7", "env.warmup_steps=100", "env.horizon=80", "train.episodes=1", "eval.episodes=1"]


class PolicyFromRun(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not BINARY:
            raise RuntimeError("CAVG_BINARY is not set (run the tests through ctest)")
        cls.run_dir = os.path.join(tempfile.mkdtemp(prefix="cavg-run-"), "run")
        args = [BINARY, "train", "--config", RING_V0, "--out", cls.run_dir]
        for s in SETS:
            args += ["--set", s]
        r = subprocess.run(args, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError("cavg train failed: " + r.stderr)
        cls.env = cavg.Env(os.path.join(cls.run_dir, "config.yaml"))
        cls.policy = cavg.Policy(cls.run_dir, cls.env)

    def test_return_matches_cavg_eval(self):
        with open(os.path.join(self.run_dir, "eval", "summary.json")) as f:
            summary = json.load(f)
        seed = cavg.eval_seeds(7, 1)[0]
        out = self.env.reset(seed)
        total = 0.0
        while not out[5]:
            out = self.env.step(self.policy.act(self.env))
            total += out[4]
        # The same actions as cavg eval's, bit for bit: the policy acts with the run's own GEMM
        # backend (the config's default, xsmm where built), and the rewards add up in order.
        self.assertEqual(total, summary["return_mean"])

    def test_act_deterministic_and_bounded(self):
        obs, idx, w, alive, _, _ = self.env.reset(3)
        a1 = self.policy.act(self.env)
        a2 = self.policy.act_arrays(np.array(obs), np.array(alive), np.array(idx), np.array(w))
        np.testing.assert_array_equal(a1, a2)
        self.assertEqual(a1.shape, (self.env.max_agents,))
        lo, hi = self.env.action_bounds
        self.assertTrue(np.all(a1 >= lo) and np.all(a1 <= hi))
        self.assertEqual(self.policy.method, "marl_cavg")

    def test_bad_inputs(self):
        with self.assertRaisesRegex(cavg.InputError, "not a run directory"):
            cavg.Policy(os.path.join(self.run_dir, "nope"), self.env)
        with self.assertRaisesRegex(ValueError, r"obs: expected shape"):
            self.policy.act_arrays(np.zeros((2, 2)), np.zeros(4), np.zeros((4, 7)), np.zeros((4, 7)))


if __name__ == "__main__":
    unittest.main()
