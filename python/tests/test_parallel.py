"""cavg.ParallelEnv on ring-v2: every clause of PettingZoo's parallel contract (reset, step,
agents, possible_agents, spaces, state/state_space, render, close, unwrapped, metadata,
num_agents, max_num_agents, __str__), per-agent infos and reset's options."""

import pickle
import unittest
import warnings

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
        self.assertEqual(env.possible_agents, [f"cav_{i}" for i in range(17)])  # closed: 17
        self.assertEqual(list(obs), env.agents)
        self.assertEqual(list(infos), env.agents)
        self.assertEqual(len(env.agents), 17)
        self.assertEqual(env.num_agents, 17)
        self.assertEqual(env.max_num_agents, 17)
        arrays = env.env.obs
        for i, agent in enumerate(env.possible_agents):
            space = env.observation_space(agent)
            self.assertTrue(space.contains(obs[agent]), agent)
            np.testing.assert_array_equal(obs[agent], arrays[i])
            self.assertEqual(infos[agent]["neighbors"][0], agent)  # itself first
            self.assertEqual(infos[agent]["slot"], i)
            self.assertEqual(len(infos[agent]["weights"]), len(infos[agent]["neighbors"]))
        self.assertEqual(env.action_space("cav_3").shape, (1,))

    def test_infos_are_per_agent(self):
        _, infos = self.env.reset(seed=7)
        a, b = infos["cav_0"], infos["cav_1"]
        self.assertIsNot(a, b)
        self.assertIsNot(a["env"], b["env"])
        a["env"]["mine"] = 1
        self.assertNotIn("mine", b["env"])
        self.assertEqual(a["env"]["vehicles"], 22)
        pickle.loads(pickle.dumps(infos))  # plain data: wrappers may send infos to processes

    def test_spaces_are_the_same_object_per_agent(self):
        env = self.env
        self.assertIs(env.observation_space("cav_2"), env.observation_space("cav_2"))
        self.assertIs(env.action_space("cav_2"), env.action_space("cav_2"))
        self.assertIsNot(env.action_space("cav_2"), env.action_space("cav_3"))
        self.assertIs(env.observation_spaces["cav_4"], env.observation_space("cav_4"))
        self.assertIs(env.action_spaces["cav_4"], env.action_space("cav_4"))
        self.assertEqual(len(env.action_spaces), 17)
        with self.assertRaisesRegex(ValueError, "unknown agent 'cav_99'"):
            env.action_space("cav_99")

    def test_state_and_state_space(self):
        env = self.env
        env.reset(seed=7)
        s = env.state()
        self.assertEqual(s.shape, env.state_space.shape)
        self.assertEqual(s.shape, (17 * 6 + 17,))
        self.assertTrue(env.state_space.contains(s))
        np.testing.assert_array_equal(s[-17:], np.ones(17))

    def test_attributes(self):
        env = self.env
        self.assertIs(env.unwrapped, env)
        self.assertEqual(str(env), "cavg_sumo_v1")
        self.assertEqual(env.metadata["name"], "cavg_sumo_v1")
        self.assertEqual(env.metadata["render_modes"], ["rgb_array"])
        self.assertAlmostEqual(env.metadata["render_fps"], 10.0)  # 0.1 s steps
        self.assertIsNone(env.render_mode)
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            self.assertIsNone(env.render())
        self.assertIn("render_mode is None", str(w[0].message))
        with self.assertRaisesRegex(ValueError, "render_mode: expected None or 'rgb_array'"):
            cavg.ParallelEnv(RING_V2, SHORT, render_mode="human")

    def test_episode_to_the_horizon(self):
        env = self.env
        obs, _ = env.reset(seed=8)
        for a in env.agents:
            env.action_space(a).seed(100 + int(a[4:]))
        steps = 0
        while env.agents:
            actions = {a: env.action_space(a).sample() for a in env.agents}
            obs, rewards, terms, truncs, infos = env.step(actions)
            steps += 1
            for d in (rewards, terms, truncs, infos):
                self.assertEqual(list(d), list(obs))
            self.assertTrue(all(isinstance(r, float) for r in rewards.values()))
            self.assertEqual(len(set(rewards.values())), 1)  # one shared reward
            self.assertEqual(rewards["cav_0"], env.env.reward)
            for a in obs:
                self.assertTrue(env.observation_space(a).contains(obs[a]), a)
                self.assertIn("action_clipped", infos[a])
        self.assertEqual(steps, env.env.horizon)
        self.assertTrue(all(truncs.values()))
        self.assertFalse(any(terms.values()))
        self.assertEqual(len(obs), 17)  # the last step still reports every agent
        self.assertEqual(env.num_agents, 0)
        with self.assertRaisesRegex(RuntimeError, "episode is over"):
            env.step({})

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

    def test_reset_options(self):
        env = self.env
        # cav_control False: the CAVs drive with the human model, whatever the actions say.
        env.reset(seed=9, options={"cav_control": False})
        for _ in range(30):
            env.step({a: np.array([1.0], dtype=np.float32) for a in env.agents})
        idm_fast = env.env.info()["mean_speed_mps"]
        env.reset(seed=9, options={"cav_control": False})
        for _ in range(30):
            env.step({a: np.array([-1.0], dtype=np.float32) for a in env.agents})
        self.assertEqual(env.env.info()["mean_speed_mps"], idm_fast)
        env.reset(seed=9, options={"cav_control": True})
        for _ in range(30):
            env.step({a: np.array([-1.0], dtype=np.float32) for a in env.agents})
        self.assertNotEqual(env.env.info()["mean_speed_mps"], idm_fast)
        with self.assertWarnsRegex(UserWarning, "option 'colour' is not one of the env's"):
            env.reset(seed=9, options={"colour": 1})
        with self.assertRaisesRegex(ValueError, "options: expected a dict or None"):
            env.reset(seed=9, options=[1])
        with self.assertRaisesRegex(ValueError, r"options\['cav_control'\]: expected a bool"):
            env.reset(seed=9, options={"cav_control": "no"})

    def test_reset_without_seed_follows_the_last_seed(self):
        env = self.env
        env.reset(seed=5)
        first, _ = env.reset()
        env.reset(seed=5)
        again, _ = env.reset()
        np.testing.assert_array_equal(first["cav_0"], again["cav_0"])


class Close(unittest.TestCase):
    def test_close(self):
        env = cavg.ParallelEnv(RING_V2, SHORT)
        env.reset(seed=1)
        env.close()
        env.close()  # idempotent
        self.assertEqual(env.agents, [])
        with self.assertRaisesRegex(RuntimeError, "closed"):
            env.reset(seed=1)
        # The SUMO session is gone with it: a new env can be made in this process.
        again = cavg.ParallelEnv(RING_V2, SHORT)
        self.assertEqual(len(again.reset(seed=1)[0]), 17)


if __name__ == "__main__":
    unittest.main()
