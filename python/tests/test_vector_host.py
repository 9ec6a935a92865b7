"""cavg.VectorEnv(host=True): env 0 runs in this process, the others in workers; the outputs are
those of the all-worker VectorEnv for the same seeds and actions, auto-reset included. In its own
test process: the host env is this process's one libsumo session."""

import os
import unittest

import numpy as np

import cavg
from support import RING_V2, actions_for

SHORT = ["env.warmup_steps=50", "env.horizon=30"]


class Host(unittest.TestCase):
    def run_both(self, n, steps, seed):
        acts = actions_for(steps, 17, seed)
        runs = []
        for host in (False, True):
            with cavg.VectorEnv(RING_V2, n, sets=SHORT, host=host) as v:
                self.assertEqual(v.host, host)
                out = [tuple(np.array(x) for x in v.reset(seed=40))]
                finals = []
                for t in range(steps):
                    a = np.stack([acts[t] * (1 + i) * 0.5 for i in range(n)])
                    out.append(tuple(np.array(x) for x in v.step(a)))
                    if out[-1][5].any():
                        finals.append((np.array(v.final_obs), np.array(v.final_alive),
                                       np.array(v.collided)))
                infos = v.infos()
                pids = v.pids
            runs.append((out, finals, infos, pids))
        return runs

    def test_same_outputs_as_workers(self):
        (w_out, w_fin, w_inf, w_pids), (h_out, h_fin, h_inf, h_pids) = self.run_both(2, 35, 6)
        self.assertEqual(len(w_out), len(h_out))
        for t, (a, b) in enumerate(zip(w_out, h_out)):
            for k, (x, y) in enumerate(zip(a, b)):
                np.testing.assert_array_equal(x, y, f"output {t}, field {k}")
        self.assertEqual(len(h_fin), 1)  # the horizon of 30 ended both episodes once
        for x, y in zip(w_fin[0], h_fin[0]):
            np.testing.assert_array_equal(x, y)
        self.assertEqual(w_inf, h_inf)
        self.assertEqual(h_pids[0], os.getpid())
        self.assertNotEqual(h_pids[1], os.getpid())
        self.assertNotIn(os.getpid(), w_pids)

    def test_one_env_needs_no_worker(self):
        with cavg.VectorEnv(RING_V2, 1, sets=SHORT, host=True) as v:
            v.reset(seed=3)
            out = v.step(np.zeros((1, 17), np.float32))
            self.assertEqual(out[0].shape, (1, 17, 6))
            self.assertEqual(v.pids, [os.getpid()])
            self.assertEqual(v.infos()[0]["step"], 1)

    def test_host_mode_leaves_its_worker_unpinned(self):
        # The caller is not pinned, so a pinned worker could not move off the CPU the scheduler
        # puts the caller on: by default the host-mode worker may run on any allowed CPU.
        cpus = set(os.sched_getaffinity(0))
        with cavg.VectorEnv(RING_V2, 2, sets=SHORT, host=True) as v:
            self.assertFalse(v.pinned)
            self.assertEqual(os.sched_getaffinity(v.pids[1]), cpus)
        if len(cpus) >= 2:
            with cavg.VectorEnv(RING_V2, 2, sets=SHORT, host=True, pin=True) as v:
                self.assertEqual(os.sched_getaffinity(v.pids[1]), {sorted(cpus)[1]})

    def test_host_errors(self):
        with self.assertRaises(cavg.ConfigError):
            cavg.VectorEnv(RING_V2, 2, sets=["env.horizn=3"], host=True)
        with cavg.VectorEnv(RING_V2, 2, sets=SHORT, host=True) as v:
            v.reset(seed=1)
            with self.assertRaisesRegex(ValueError, r"actions\[0, 2\] \(env 0, slot 2\)"):
                bad = np.zeros((2, 17), np.float32)
                bad[0, 2] = np.inf
                v.step(bad)
            v.step(np.zeros((2, 17), np.float32))  # still usable after a refused action

    def test_host_env_failure_names_env_0(self):
        # env 0's episode ended behind the VectorEnv's back: its next step fails in this process
        # (run in C++ between the post and the wait) and is a WorkerError naming env 0.
        v = cavg.VectorEnv(RING_V2, 2, sets=SHORT, host=True)
        v.reset(seed=1)
        zero = np.zeros(17, np.float32)
        while not v._host_env.step(zero)[5]:
            pass
        with self.assertRaises(cavg.WorkerError) as cm:
            v.step(np.zeros((2, 17), np.float32))
        self.assertEqual(cm.exception.index, 0)
        self.assertIn("after the episode ended", str(cm.exception))
        with self.assertRaisesRegex(RuntimeError, "closed"):
            v.step(np.zeros((2, 17), np.float32))


if __name__ == "__main__":
    unittest.main()
