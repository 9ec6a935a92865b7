"""The dict form's actions and seeds: every bad action is a ValueError naming the agent, raised
before the env steps; out-of-range values are clipped and counted; bad seeds are refused."""

import unittest

import numpy as np

import cavg
from support import RING_V2, SHORT

GOOD = np.array([0.5], dtype=np.float32)


class Actions(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.env = cavg.ParallelEnv(RING_V2, SHORT)

    def setUp(self):
        self.env.reset(seed=11)

    def actions(self, **bad):
        acts = {a: GOOD for a in self.env.agents}
        acts.update(bad)
        return acts

    def refused(self, pattern, acts):
        step = self.env.env.step_count
        with self.assertRaisesRegex(ValueError, pattern):
            self.env.step(acts)
        self.assertEqual(self.env.env.step_count, step)  # the env did not step
        self.assertEqual(len(self.env.agents), 17)

    def test_wrong_shape(self):
        self.refused(r"actions\['cav_3'\]: expected shape \(1,\), got \(2,\)",
                     self.actions(cav_3=np.zeros(2, np.float32)))
        self.refused(r"actions\['cav_3'\]: expected shape \(1,\), got \(1, 1\)",
                     self.actions(cav_3=np.zeros((1, 1), np.float32)))
        self.refused(r"actions\['cav_4'\]: expected shape \(1,\), got \(\)",
                     self.actions(cav_4=np.array(0.5, np.float32)))
        self.refused(r"actions\['cav_4'\]: expected shape \(1,\), got \(0,\)",
                     self.actions(cav_4=[]))

    def test_wrong_dtype(self):
        self.refused(r"actions\['cav_5'\]: expected a floating dtype, got int64",
                     self.actions(cav_5=np.array([1], np.int64)))
        self.refused(r"actions\['cav_5'\]: expected a floating dtype, got bool",
                     self.actions(cav_5=np.array([True])))
        self.refused(r"actions\['cav_5'\]: expected a floating dtype, got complex128",
                     self.actions(cav_5=np.array([1j])))
        self.refused(r"actions\['cav_6'\]: expected an array of shape \(1,\) or a float, got str",
                     self.actions(cav_6="0.5"))
        self.refused(r"actions\['cav_6'\]: expected an array .* got int", self.actions(cav_6=1))
        self.refused(r"actions\['cav_6'\]: expected an array .* got NoneType",
                     self.actions(cav_6=None))

    def test_not_finite(self):
        self.refused(r"actions\['cav_7'\]: not finite \(nan\)",
                     self.actions(cav_7=np.array([np.nan], np.float32)))
        self.refused(r"actions\['cav_7'\]: not finite \(inf\)", self.actions(cav_7=float("inf")))
        self.refused(r"actions\['cav_7'\]: not finite \(-inf\)",
                     self.actions(cav_7=np.array([-np.inf])))

    # A dead agent (one that has left) is refused too: test_slots and test_merge.

    def test_unknown_and_missing_agents(self):
        self.refused(r"actions: unknown agent 'bus_1' \(not in possible_agents\)",
                     self.actions(bus_1=GOOD))
        self.refused(r"actions: unknown agent 3", self.actions(**{}) | {3: GOOD})
        acts = self.actions()
        del acts["cav_2"], acts["cav_9"]
        self.refused(r"actions: no action for agent\(s\) 'cav_2', 'cav_9'", acts)
        self.refused(r"actions: expected a dict", [GOOD] * 17)

    def test_accepted_forms_and_clipping(self):
        env = self.env
        acts = self.actions(cav_0=np.array([0.25]),  # float64
                            cav_1=0.25, cav_2=np.float32(0.25), cav_3=[0.25],
                            cav_4=np.array([3.0], np.float32), cav_5=np.array([-7.5], np.float16))
        _, _, _, _, infos = env.step(acts)
        self.assertTrue(infos["cav_4"]["action_clipped"])
        self.assertTrue(infos["cav_5"]["action_clipped"])
        self.assertFalse(infos["cav_0"]["action_clipped"])
        self.assertEqual(infos["cav_0"]["env"]["actions_clipped"], 2)
        # The clipped value is the bound: the same step as with the bound itself.
        env.reset(seed=13)
        a = env.step(self.actions(cav_4=np.array([3.0], np.float32)))[0]
        env.reset(seed=13)
        b = env.step(self.actions(cav_4=np.array([1.0], np.float32)))[0]
        for k in a:
            np.testing.assert_array_equal(a[k], b[k])


class Seeds(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.env = Actions.env if hasattr(Actions, "env") else cavg.ParallelEnv(RING_V2, SHORT)

    def test_bad_seeds(self):
        for seed, pattern in [(float("nan"), "nan"), (1.5, "1.5"), (True, "True"), (1 + 2j, "2j"),
                              (-1, "-1"), ("3", "'3'"), (2**64, "2\\^64"), (float("inf"), "inf")]:
            with self.assertRaisesRegex(ValueError, f"reset: seed: expected .*{pattern}"):
                self.env.reset(seed=seed)
        # An integral float or a numpy integer is an integer.
        a, _ = self.env.reset(seed=4.0)
        b, _ = self.env.reset(seed=np.int64(4))
        np.testing.assert_array_equal(a["cav_0"], b["cav_0"])

    def test_bad_space_seeds(self):
        for seed in (float("nan"), 0.5, True, 1j):
            with self.assertRaises(ValueError):
                cavg.Box(-1.0, 1.0, (1,)).seed(seed)


if __name__ == "__main__":
    unittest.main()
