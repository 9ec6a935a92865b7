"""cavg.VectorEnv: env i seeded base + i gives the single env's trajectory; auto-reset; a worker's
error or death raises WorkerError naming the env, within 5 s of a SIGKILL."""

import os
import signal
import threading
import time
import unittest

import numpy as np

import cavg
from support import RING_V2, actions_for

SHORT = ["env.warmup_steps=50", "env.horizon=30"]


class Vector(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.venv = cavg.VectorEnv(RING_V2, 2, sets=SHORT)
        cls.env = cavg.Env(RING_V2, SHORT)  # this process's own env, for the reference

    @classmethod
    def tearDownClass(cls):
        cls.venv.close()

    def test_shapes(self):
        v = self.venv
        obs, idx, w, alive = v.reset(seed=0)
        self.assertEqual(obs.shape, (2, 17, 6))
        self.assertEqual(idx.shape, (2, 17, v.neighbor_slots))
        self.assertEqual(idx.dtype, np.int32)
        self.assertEqual(alive.shape, (2, 17))
        self.assertEqual(v.num_envs, 2)
        self.assertEqual(len(set(v.pids)), 2)
        self.assertNotIn(os.getpid(), v.pids)

    def test_polling_gives_the_same_outputs(self):
        acts = actions_for(10, 17, 4)
        outs = []
        for spin_us in (0.0, 500.0):
            with cavg.VectorEnv(RING_V2, 1, sets=SHORT, spin_us=spin_us) as v:
                v.reset(seed=7)
                for a in acts:
                    out = v.step(a[None, :])
                outs.append(np.array(out[0]))
        np.testing.assert_array_equal(outs[0], outs[1])

    def test_polls_only_where_the_cores_are_free(self):
        # The parent's verdict (the block's word the workers read) follows the machine's count
        # of runnable tasks: 1000 others on any machine here is oversubscribed, none is not.
        import cavg.vector as cv
        saved = cv._running_tasks
        try:
            for running, verdict in ((1000, 0), (1, 1)):
                cv._running_tasks = lambda r=running: r
                with cavg.VectorEnv(RING_V2, 1, sets=SHORT) as v:
                    v.reset(seed=2)
                    v.step(np.zeros((1, 17), np.float32))
                    self.assertEqual(int(v._ctrl[1, 1]), verdict, f"{running} running")
                    self.assertEqual(v._may_spin(), bool(verdict))
        finally:
            cv._running_tasks = saved

    def test_one_busy_read_does_not_stop_the_polling(self):
        # The verdict takes the fewest other tasks of the last 3 reads of the load: a task seen
        # at one read (a kernel thread's tick) leaves the polling on; 3 reads in a row stop it,
        # and one quiet read turns it back on.
        import cavg.vector as cv
        saved = cv._running_tasks
        try:
            with cavg.VectorEnv(RING_V2, 1, sets=SHORT) as v:
                verdicts = []
                for running in (1, 1000, 1000, 1000, 1):
                    cv._running_tasks = lambda r=running: r
                    v._load_t = -1.0  # the next call reads the load
                    verdicts.append(v._may_spin())
                self.assertEqual(verdicts, [True, True, True, False, True])
        finally:
            cv._running_tasks = saved

    def test_arrays_outlive_close(self):
        # The returned arrays are views of the shared block; after close() they keep it mapped
        # (reading them must not fault) and hold the last output.
        with cavg.VectorEnv(RING_V2, 1, sets=SHORT) as v:
            v.reset(seed=3)
            out = v.step(np.zeros((1, 17), np.float32))
            kept = np.array(out[0])
        self.assertTrue(v._closed)
        np.testing.assert_array_equal(out[0], kept)
        self.assertEqual(out[4].shape, (1,))

    def test_info_between_steps(self):
        # infos() is answered on the pipe while the steps go through shared memory; both orders.
        v = self.venv
        v.reset(seed=5)
        for t in range(3):
            self.assertEqual([i["step"] for i in v.infos()], [t, t])
            v.step(np.zeros((2, 17), np.float32))

    def test_env_i_is_seeded_base_plus_i_and_auto_resets(self):
        v, env = self.venv, self.env
        acts = actions_for(35, 17, 3)
        frames = [np.array(v.reset(seed=100)[0])]
        dones, final = [], None
        for t in range(35):
            out = v.step(np.stack([acts[t], -acts[t]]))
            frames.append(np.array(out[0]))
            dones.append(np.array(out[5]))
            if t == 29:
                final = np.array(v.final_obs)
                self.assertFalse(v.collided.any())
        for i in range(2):
            ref = [np.array(env.reset(100 + i)[0])]
            for t in range(30):
                ref.append(np.array(env.step(acts[t] * (1 - 2 * i))[0]))
            for t in range(30):
                np.testing.assert_array_equal(frames[t][i], ref[t], f"env {i}, output {t}")
            np.testing.assert_array_equal(final[i], ref[30])  # the episode's last output
            # Auto-reset: the step that ends the episode returns the next one's first output,
            # seeded base + i + num_envs.
            np.testing.assert_array_equal(frames[30][i], env.reset(100 + i + 2)[0])
        self.assertEqual([d.tolist() for d in dones[:29]], [[False, False]] * 29)
        self.assertEqual(dones[29].tolist(), [True, True])
        infos = v.infos()
        self.assertEqual(len(infos), 2)
        self.assertEqual(infos[0]["step"], 5)

    def test_bad_actions(self):
        v = self.venv
        v.reset(seed=1)
        with self.assertRaisesRegex(ValueError, r"expected shape \(2, 17\), got \(17,\)"):
            v.step(np.zeros(17))
        bad = np.zeros((2, 17), np.float32)
        bad[1, 4] = np.nan
        with self.assertRaisesRegex(ValueError, r"actions\[1, 4\] \(env 1, slot 4\) is not finite"):
            v.step(bad)
        with self.assertRaisesRegex(ValueError, "expected a float array, got bool"):
            v.step(np.zeros((2, 17), bool))
        with self.assertRaisesRegex(ValueError, "seed"):
            v.reset(seed=0.5)
        v.step(np.zeros((2, 17), np.int64))  # integers are converted, as a float array would be

    def test_pinning(self):
        # pin=None pins worker i to the i-th allowed CPU where the workers fit them one each.
        cpus = sorted(os.sched_getaffinity(0))
        self.assertEqual(self.venv.pinned, len(cpus) >= 2)
        if self.venv.pinned:
            self.assertEqual([os.sched_getaffinity(p) for p in self.venv.pids],
                             [{cpus[0]}, {cpus[1]}])
        with cavg.VectorEnv(RING_V2, 1, sets=SHORT, pin=False) as v:
            self.assertFalse(v.pinned)
            self.assertEqual(os.sched_getaffinity(v.pids[0]), set(cpus))
        with cavg.VectorEnv(RING_V2, len(cpus) + 1, sets=SHORT) as v:
            self.assertFalse(v.pinned)  # more workers than CPUs: the scheduler places them


def _running(pid):
    """Whether process `pid` exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


class Failures(unittest.TestCase):
    def test_sigkill_raises_naming_the_env(self):
        for spin_us in (0.0, 1000.0):  # blocking, and polling before it blocks
            v = cavg.VectorEnv(RING_V2, 2, sets=SHORT, spin_us=spin_us)
            v.reset(seed=1)
            v.step(np.zeros((2, 17), np.float32))
            os.kill(v.pids[1], signal.SIGKILL)
            t0 = time.monotonic()
            with self.assertRaises(cavg.WorkerError) as cm:
                for _ in range(100):
                    v.step(np.zeros((2, 17), np.float32))
            self.assertLess(time.monotonic() - t0, 5.0)
            self.assertEqual(cm.exception.index, 1)
            self.assertIn("env 1: worker process", str(cm.exception))
            self.assertIn("killed by signal 9", str(cm.exception))
            with self.assertRaisesRegex(RuntimeError, "closed"):
                v.step(np.zeros((2, 17), np.float32))

    def test_killed_while_stepping(self):
        # The parent is waiting in step() when the worker dies.
        v = cavg.VectorEnv(RING_V2, 2, sets=["env.warmup_steps=50", "env.horizon=100000"])
        v.reset(seed=1)
        threading.Timer(0.5, os.kill, (v.pids[0], signal.SIGKILL)).start()
        t0 = time.monotonic()
        with self.assertRaises(cavg.WorkerError) as cm:
            while True:
                v.step(np.zeros((2, 17), np.float32))
        self.assertLess(time.monotonic() - t0, 5.5)
        self.assertEqual(cm.exception.index, 0)

    def test_workers_exit_when_the_parent_dies(self):
        # A parent killed while its workers sleep on their command words: they notice within
        # their 0.1 s re-check of the parent and exit.
        import subprocess
        import sys
        code = ("import os, signal, sys\n"
                "sys.path[:0] = " + repr(sys.path) + "\n"
                "import cavg\n"
                "if __name__ == '__main__':\n"
                "    v = cavg.VectorEnv(" + repr(RING_V2) + ", 2, sets=" + repr(SHORT) + ")\n"
                "    v.reset(seed=1)\n"
                "    print(*v.pids, flush=True)\n"
                "    os.kill(os.getpid(), signal.SIGKILL)\n")
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, -signal.SIGKILL, r.stderr)
        pids = [int(p) for p in r.stdout.split()]
        self.assertEqual(len(pids), 2)
        deadline = time.monotonic() + 5.0
        alive = pids
        while alive and time.monotonic() < deadline:
            time.sleep(0.05)
            alive = [p for p in pids if _running(p)]
        self.assertEqual(alive, [], "workers still running 5 s after their parent died")

    def test_worker_error_names_the_env(self):
        with self.assertRaises(cavg.WorkerError) as cm:
            cavg.VectorEnv(RING_V2, 2, sets=["env.horizn=3"])
        self.assertIn("ConfigError", str(cm.exception))
        self.assertIn("env.horizn", str(cm.exception))
        with self.assertRaisesRegex(ValueError, "num_envs"):
            cavg.VectorEnv(RING_V2, 0)


if __name__ == "__main__":
    unittest.main()
