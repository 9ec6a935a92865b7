"""Array form of cavg.Env: shapes, views, determinism by seed."""

import threading
import time
import unittest

import numpy as np

import cavg
from support import RING_V2, SHORT, actions_for


class EnvArrays(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.env = cavg.Env(RING_V2, SHORT)

    def rollout(self, seed, actions):
        out = self.env.reset(seed)
        frames = [tuple(np.array(x) for x in out[:4]) + out[4:]]
        for a in actions:
            out = self.env.step(a)
            frames.append(tuple(np.array(x) for x in out[:4]) + out[4:])
            if out[5]:
                break
        return frames

    def test_shapes_and_types(self):
        env = self.env
        self.assertEqual(env.max_agents, 17)  # ring-v2: 17 CAVs of 22
        obs, idx, w, alive, reward, done = env.reset(3)
        k = env.neighbor_slots
        self.assertEqual(obs.shape, (17, env.obs_dim))
        self.assertEqual(obs.dtype, np.float32)
        self.assertEqual(idx.shape, (17, k))
        self.assertEqual(idx.dtype, np.int32)
        self.assertEqual(w.shape, (17, k))
        self.assertEqual(alive.shape, (17,))
        self.assertIsInstance(reward, float)
        self.assertIsInstance(done, bool)
        self.assertFalse(done)
        self.assertEqual(int(alive.sum()), 17)
        # Column 0 of the neighbourhood is the agent itself.
        np.testing.assert_array_equal(idx[:, 0], np.arange(17))
        self.assertEqual(env.central_obs.shape, (1, 17 * env.obs_dim + 17))
        info = env.info()
        self.assertEqual(info["vehicles"], 22)
        self.assertEqual(info["cavs"], 17)
        self.assertEqual(info["step"], 0)

    def test_views_are_read_only_and_live(self):
        obs0 = self.env.reset(4)[0]
        before = np.array(obs0)
        with self.assertRaises(ValueError):
            obs0[0, 0] = 1.0
        obs1 = self.env.step(np.full(17, 0.5, dtype=np.float32))[0]
        self.assertTrue(np.shares_memory(obs0, obs1))  # zero-copy: one buffer, updated in place
        self.assertFalse(np.array_equal(before, obs1))
        self.assertEqual(self.env.step_count, 1)

    def test_step_until_horizon(self):
        self.env.reset(5)
        steps = 0
        done = False
        while not done:
            done = self.env.step(np.zeros(17, dtype=np.float32))[5]
            steps += 1
        self.assertEqual(steps, self.env.horizon)
        self.assertFalse(self.env.collided)

    def test_bad_action_shape(self):
        self.env.reset(6)
        with self.assertRaisesRegex(ValueError, r"actions: expected shape \(17,\), got \(3,\)"):
            self.env.step(np.zeros(3, dtype=np.float32))

    def test_determinism_by_seed(self):
        acts = actions_for(60, 17, 11)
        a = self.rollout(21, acts)
        b = self.rollout(21, acts)
        c = self.rollout(22, acts)
        self.assertEqual(len(a), len(b))
        for fa, fb in zip(a, b):
            for xa, xb in zip(fa, fb):
                np.testing.assert_array_equal(xa, xb)
        self.assertFalse(all(np.array_equal(fa[0], fc[0]) for fa, fc in zip(a, c)))

    def test_actions_matter(self):
        a = self.rollout(30, np.zeros((40, 17), dtype=np.float32))
        b = self.rollout(30, np.full((40, 17), 1.0, dtype=np.float32))
        self.assertFalse(np.array_equal(a[-1][0], b[-1][0]))

    def test_gil_released_during_step(self):
        # Python code in this thread observes env.busy == True only if it runs while another
        # thread is inside the C++ step, i.e. only if the step released the GIL. The other
        # thread steps (resetting at the horizon) until this one has seen it busy, for at most
        # 20 s: on a loaded machine a single short episode can pass unobserved.
        # Only busy seen while the other thread is in step() counts (reset() marks busy too).
        zeros = np.zeros(17, dtype=np.float32)
        stop = threading.Event()
        counts = {"steps": 0}
        in_step = [False]

        def worker():
            self.env.reset(31)
            while not stop.is_set():
                in_step[0] = True
                done = self.env.step(zeros)[5]
                in_step[0] = False
                counts["steps"] += 1
                if done:
                    self.env.reset(31)

        t = threading.Thread(target=worker)
        seen = 0
        t.start()
        deadline = time.monotonic() + 20.0
        while seen < 3 and time.monotonic() < deadline and t.is_alive():
            seen += in_step[0] and self.env.busy
        stop.set()
        t.join()
        self.assertGreater(counts["steps"], 0)
        self.assertGreaterEqual(seen, 3, f"never saw the env busy in {counts['steps']} steps")
        self.assertFalse(self.env.busy)

if __name__ == "__main__":
    unittest.main()
