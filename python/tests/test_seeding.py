"""Seeding: two resets with the same seed give identical trajectories, in one process and in two
(each its own SUMO); a seeded sample() is reproducible; the eight-v0 episode keeps the contract.
Spaces: the observation bounds are finite and hold every observation."""

import hashlib
import os
import subprocess
import sys
import unittest

import numpy as np

import cavg
from support import SOURCE_DIR, check_contract

EIGHT = os.path.join(SOURCE_DIR, "experiments", "eight-v0.yaml")
SHORT = ["env.horizon=150"]


def trajectory_digest(env, seed, steps=150):
    """A hash of every dict of an episode: actions sampled from spaces seeded 42 + i."""
    h = hashlib.sha256()
    obs, infos = env.reset(seed=seed)
    for i, a in enumerate(env.agents):
        env.action_space(a).seed(42 + i)
    h.update(repr(sorted((a, o.tobytes()) for a, o in obs.items())).encode())
    for _ in range(steps):
        if not env.agents:
            break
        acts = {a: env.action_space(a).sample() for a in env.agents}
        out = env.step(acts)
        h.update(repr(sorted((a, v.tobytes()) for a, v in acts.items())).encode())
        obs, rew, term, trunc, infos = out
        h.update(repr(sorted((a, o.tobytes(), rew[a], term[a], trunc[a], infos[a]["neighbors"],
                              infos[a]["weights"].tobytes()) for a, o in obs.items())).encode())
    return h.hexdigest()


class Seeding(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.env = cavg.ParallelEnv(EIGHT, SHORT)

    def test_same_seed_same_trajectory_in_one_process(self):
        a = trajectory_digest(self.env, 42)
        b = trajectory_digest(self.env, 42)
        c = trajectory_digest(self.env, 43)
        self.assertEqual(a, b)
        self.assertNotEqual(a, c)

    def test_same_seed_same_trajectory_in_two_processes(self):
        code = ("import sys; sys.path.insert(0, %r); import cavg, test_seeding; "
                "print(test_seeding.trajectory_digest(cavg.ParallelEnv(%r, %r), 42))"
                % (os.path.dirname(os.path.abspath(__file__)), EIGHT, SHORT))
        digests = []
        for _ in range(2):
            r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                               timeout=600)
            self.assertEqual(r.returncode, 0, r.stderr)
            digests.append(r.stdout.strip().splitlines()[-1])
        self.assertEqual(digests[0], digests[1])
        self.assertEqual(digests[0], trajectory_digest(self.env, 42))  # and this process's

    def test_seeded_sample_is_reproducible(self):
        space = self.env.action_space("cav_0")
        space.seed(5)
        a = [space.sample() for _ in range(20)]
        space.seed(5)
        b = [space.sample() for _ in range(20)]
        np.testing.assert_array_equal(a, b)
        self.assertEqual(a[0].dtype, np.float32)
        self.assertTrue(all(space.contains(x) for x in a))
        self.assertGreater(len({float(x[0]) for x in a}), 15)
        obs_space = self.env.observation_space("cav_1")
        obs_space.seed(6)
        x = obs_space.sample()
        obs_space.seed(6)
        np.testing.assert_array_equal(x, obs_space.sample())

    def test_eight_contract(self):
        steps, left, per_slot = check_contract(self, self.env, seed=3)
        self.assertEqual(steps, 150)
        self.assertEqual(left, [])  # a closed network: no CAV leaves
        self.assertEqual(sorted(per_slot), list(range(7)))

    def test_observation_bounds(self):
        lo, hi = self.env.env.obs_bounds
        self.assertTrue(np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)))
        space = self.env.observation_space("cav_0")
        self.assertTrue(space.is_bounded("both"))
        # x / L in [0, 1]; v / v_max in [0, max speed / v_max]; gaps at most L on a closed loop.
        self.assertAlmostEqual(float(lo[0]), 0.0, delta=2e-3)
        self.assertAlmostEqual(float(hi[0]), 1.0, delta=2e-3)
        self.assertAlmostEqual(float(lo[1]), 0.0, delta=2e-3)
        self.assertAlmostEqual(float(hi[3]), 1.0, delta=2e-3)
        self.assertLess(float(lo[3]), 0.0)
        self.assertGreater(float(lo[3]), -0.1)
        self.assertAlmostEqual(float(hi[2]), -float(lo[2]))
        # Full acceleration for a whole episode: the fastest speeds stay inside.
        env = self.env
        env.reset(seed=9)
        top = 0.0
        while env.agents:
            obs = env.step({a: np.array([10.0], np.float32) for a in env.agents})[0]
            for a, o in obs.items():
                self.assertTrue(space.contains(o), (a, o, lo, hi))
                top = max(top, float(o[1]))
        self.assertGreater(top, 0.3)


if __name__ == "__main__":
    unittest.main()
