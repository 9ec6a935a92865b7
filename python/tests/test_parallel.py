"""cavg.ParallelEnv: PettingZoo's parallel API (per-agent dicts) over the same env."""

import unittest

import numpy as np

import cavg
from support import RING_V2, SHORT


class Parallel(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.env = cavg.ParallelEnv(RING_V2, SHORT)

    def test_reset_dicts(self):
        env = self.env
        obs, infos = env.reset(seed=7)
        self.assertEqual(env.possible_agents, [f"cav_{i}" for i in range(17)])
        self.assertEqual(sorted(obs), sorted(env.agents))
        self.assertEqual(len(env.agents), 17)
        space = env.observation_space("cav_0")
        arrays = env.env.obs
        for i, agent in enumerate(env.possible_agents):
            self.assertEqual(obs[agent].shape, space.shape)
            np.testing.assert_array_equal(obs[agent], arrays[i])
            self.assertEqual(infos[agent]["neighbors"][0], agent)  # itself first
            self.assertEqual(len(infos[agent]["weights"]), len(infos[agent]["neighbors"]))
        self.assertEqual(env.state().shape, (17 * space.shape[0] + 17,))
        self.assertEqual(env.action_space("cav_3").shape, (1,))

    def test_episode(self):
        env = self.env
        obs, _ = env.reset(seed=8)
        rng = np.random.default_rng(0)
        steps = 0
        while env.agents:
            actions = {a: env.action_space(a).sample(rng) for a in env.agents}
            obs, rewards, terms, truncs, infos = env.step(actions)
            steps += 1
            self.assertEqual(set(rewards), set(obs))
            self.assertTrue(all(isinstance(r, float) for r in rewards.values()))
            self.assertEqual(len(set(rewards.values())), 1)  # one shared reward
            self.assertTrue(all(isinstance(v, float) for v in infos["cav_0"]["env"].values()
                                if not isinstance(v, (int, bool))))
        self.assertEqual(steps, env.env.horizon)
        self.assertTrue(all(truncs.values()))
        self.assertFalse(any(terms.values()))

    def test_dict_actions_reach_the_env(self):
        env = self.env
        env.reset(seed=9)
        for _ in range(30):
            env.step({a: np.array([1.0], dtype=np.float32) for a in env.agents})
        fast = env.env.info()["mean_speed_mps"]
        env.reset(seed=9)
        for _ in range(30):
            env.step({a: np.array([-1.0], dtype=np.float32) for a in env.agents})
        slow = env.env.info()["mean_speed_mps"]
        self.assertGreater(fast, slow + 0.1)


if __name__ == "__main__":
    unittest.main()
