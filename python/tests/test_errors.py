"""C++ errors reach Python as cavg exceptions carrying the C++ message."""

import os
import tempfile
import unittest

import cavg
from support import RING_V2, run_probe


class Errors(unittest.TestCase):
    def bad_config(self, text):
        d = tempfile.mkdtemp(prefix="cavg-bad-")
        path = os.path.join(d, "bad.yaml")
        with open(path, "w") as f:
            f.write(text)
        return path

    def cpp_message(self, config, sets=()):
        args = ["bench", "--config", config, "--steps", "1"]
        for s in sets:
            args += ["--set", s]
        r = run_probe(args)
        self.assertEqual(r.returncode, 2, r.stderr)
        prefix = "cavg_env_probe: error: "
        self.assertTrue(r.stderr.startswith(prefix), r.stderr)
        return r.stderr[len(prefix):].strip()

    def test_out_of_range_value_in_file(self):
        path = self.bad_config("scenario:\n  name: ring\ntraffic:\n  penetration: 1.7\n")
        with self.assertRaises(cavg.ConfigError) as cm:
            cavg.Env(path)
        msg = str(cm.exception)
        self.assertIn("traffic.penetration", msg)
        self.assertIn(path, msg)
        self.assertEqual(msg, self.cpp_message(path))  # the C++ message, unchanged
        self.assertIsInstance(cm.exception, cavg.Error)
        self.assertIsInstance(cm.exception, RuntimeError)

    def test_unknown_key_override(self):
        with self.assertRaises(cavg.ConfigError) as cm:
            cavg.Env(RING_V2, ["env.horizn=10"])
        self.assertIn("env.horizn", str(cm.exception))
        self.assertEqual(str(cm.exception), self.cpp_message(RING_V2, ["env.horizn=10"]))

    def test_missing_file(self):
        with self.assertRaises(cavg.InputError) as cm:
            cavg.Env("/nonexistent/cavg.yaml")
        self.assertIn("/nonexistent/cavg.yaml", str(cm.exception))

    def test_second_env_in_one_process(self):
        env = cavg.Env(RING_V2, ["env.warmup_steps=10", "env.horizon=5"])
        with self.assertRaisesRegex(cavg.Error, "libsumo session is already alive"):
            cavg.Env(RING_V2)
        env.reset(1)  # the first env is unharmed
        self.assertEqual(env.max_agents, 17)


if __name__ == "__main__":
    unittest.main()
