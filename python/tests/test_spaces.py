"""cavg.Box, the spaces' fallback when gymnasium is not importable: gymnasium's interface
(seed, np_random, seeded sample, contains checking shape, dtype and bounds)."""

import unittest

import numpy as np

import cavg
from cavg import spaces


class BoxTest(unittest.TestCase):
    def test_seed_and_sample(self):
        box = cavg.Box(-1.0, 2.0, (3,))
        self.assertEqual(box.seed(7), [7])
        a = [box.sample() for _ in range(50)]
        box.seed(7)
        b = [box.sample() for _ in range(50)]
        np.testing.assert_array_equal(a, b)
        self.assertIsInstance(box.np_random, np.random.Generator)
        self.assertTrue(all(x.dtype == np.float32 and x.shape == (3,) for x in a))
        self.assertTrue(all(box.contains(x) for x in a))
        lo, hi = np.min(a), np.max(a)
        self.assertLess(lo, -0.8)
        self.assertGreater(hi, 1.8)
        box.seed(8)
        self.assertFalse(np.array_equal(a[0], box.sample()))
        with self.assertRaises(ValueError):
            box.sample(mask=np.ones(3))

    def test_unseeded_generator_is_made_once(self):
        box = cavg.Box(0.0, 1.0, (2,))
        g = box.np_random
        self.assertIs(g, box.np_random)

    def test_contains(self):
        box = cavg.Box(np.array([-1.0, 0.0]), np.array([1.0, 5.0]))
        self.assertEqual(box.shape, (2,))
        self.assertTrue(box.contains(np.array([0.0, 5.0], np.float32)))
        self.assertFalse(box.contains(np.array([0.0, 5.1], np.float32)))  # bounds
        self.assertFalse(box.contains(np.array([0.0], np.float32)))  # shape
        self.assertFalse(box.contains(np.array([[0.0, 1.0]], np.float32)))
        self.assertFalse(box.contains(np.array([0.0, 1.0], np.float64)))  # dtype: not float32
        self.assertFalse(box.contains(np.array([0, 1], np.int64)))
        self.assertTrue(box.contains([0.0, 1.0]))  # a list is read as the space's dtype
        self.assertFalse(box.contains("ab"))
        self.assertTrue([0.5, 0.5] in box)
        self.assertEqual(box, cavg.Box(np.array([-1.0, 0.0]), np.array([1.0, 5.0])))
        self.assertTrue(box.is_bounded())
        self.assertFalse(cavg.Box(-np.inf, 0.0, (1,)).is_bounded())

    def test_make_box_kind(self):
        box = spaces.make_box(-1.0, 1.0, (1,))
        if cavg.HAVE_GYMNASIUM:
            import gymnasium
            self.assertIsInstance(box, gymnasium.spaces.Box)
        else:
            self.assertIsInstance(box, cavg.Box)
        self.assertEqual(box.dtype, np.float32)

    def test_check_seed(self):
        self.assertEqual(spaces.check_seed(np.uint64(2**63)), 2**63)
        self.assertEqual(spaces.check_seed(3.0), 3)
        self.assertIsNone(spaces.check_seed(None))
        for bad in (np.nan, 0.1, np.bool_(True), False, 1j, "1", [1], -3, 2**64):
            with self.assertRaises(ValueError, msg=repr(bad)):
                spaces.check_seed(bad)


if __name__ == "__main__":
    unittest.main()
