"""`pip install .` in a fresh virtual environment, offline (the README's two commands):

    python3 -m venv --system-site-packages v && v/bin/pip install --no-build-isolation .

then `import cavg` from another directory gives the installed package, whose env runs.
--no-index makes any download attempt an error. The CMake build directory is CAVG_PIP_BUILD_DIR
(ctest: a directory of the build tree, kept between runs)."""

import os
import subprocess
import sys
import tempfile
import unittest

from support import SOURCE_DIR


class PipInstall(unittest.TestCase):
    def test_install_in_a_fresh_venv(self):
        tmp = tempfile.mkdtemp(prefix="cavg-venv-")
        venv = os.path.join(tmp, "v")
        env = dict(os.environ)
        env.pop("PYTHONPATH", None)  # the installed package, not the build tree's
        env.setdefault("CAVG_PIP_BUILD_DIR", os.path.join(tmp, "build"))
        r = subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", venv],
                           capture_output=True, text=True, env=env)
        self.assertEqual(r.returncode, 0, "python3 -m venv failed (Debian: python3-venv): "
                         + r.stderr)
        pip = os.path.join(venv, "bin", "pip")
        r = subprocess.run([pip, "install", "--no-build-isolation", "--no-index", SOURCE_DIR],
                           capture_output=True, text=True, env=env, cwd=tmp, timeout=3000)
        self.assertEqual(r.returncode, 0, r.stdout[-3000:] + r.stderr[-3000:])
        self.assertIn("Successfully installed cavg", r.stdout)
        elsewhere = os.path.join(tmp, "elsewhere")
        os.makedirs(elsewhere)
        code = ("import cavg, os; print(os.path.dirname(cavg.__file__)); "
                "e = cavg.ParallelEnv(%r, ['env.warmup_steps=10', 'env.horizon=3']); "
                "o, i = e.reset(seed=1); print(len(o), len(cavg.eval_seeds(1, 2)))"
                % os.path.join(SOURCE_DIR, "experiments", "ring-v2.yaml"))
        r = subprocess.run([os.path.join(venv, "bin", "python"), "-c", code], capture_output=True,
                           text=True, env=env, cwd=elsewhere, timeout=600)
        self.assertEqual(r.returncode, 0, r.stderr)
        where, counts = r.stdout.strip().splitlines()[-2:]
        self.assertTrue(where.startswith(os.path.join(venv, "lib")), where)
        self.assertEqual(counts, "17 2")


if __name__ == "__main__":
    unittest.main()
