#!/usr/bin/env python3
"""Runs PettingZoo's own checks of the parallel API against cavg.ParallelEnv, when PettingZoo
(and gymnasium) are importable; the project needs neither (its tests state the contract
themselves: python/tests/test_parallel.py, test_merge.py, test_slots.py).

  parallel_api_test   on the given config (one env in this process)
  parallel_seed_test  two envs with the same seed step identically: libsumo runs one simulation
                      per process, so each env runs in a worker process behind a proxy that
                      forwards reset/step and keeps spaces equal to the env's in this process

usage: tools/pettingzoo_check.py CONFIG [--set k=v ...] [--cycles N]
exit: 0 both passed, 1 a check failed, 2 bad usage or PettingZoo not importable
"""

import argparse
import multiprocessing as mp
import sys
import traceback


def _serve(config, sets, conn):
    import cavg
    env = cavg.ParallelEnv(config, sets)
    while True:
        op, arg = conn.recv()
        if op == "reset":
            out = env.reset(**arg)
        elif op == "step":
            out = env.step(arg)
        elif op == "spaces":
            out = (env.possible_agents, env.observation_space(env.possible_agents[0]),
                   env.action_space(env.possible_agents[0]))
        else:
            conn.send(None)
            return
        conn.send((out, list(env.agents)))


class ProxyParallelEnv:
    """A cavg.ParallelEnv in a worker process; its spaces live here (seeded and sampled here)."""

    metadata = {"name": "cavg_sumo_v1_proxy"}

    def __init__(self, config, sets):
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(config, sets, child), daemon=True)
        self._proc.start()
        (self.possible_agents, obs, act), self.agents = self._call("spaces", None)
        self._obs, self._act = {}, {}
        self._proto = (obs, act)

    def _call(self, op, arg):
        self._conn.send((op, arg))
        return self._conn.recv()

    def observation_space(self, agent):
        import copy
        return self._obs.setdefault(agent, copy.deepcopy(self._proto[0]))

    def action_space(self, agent):
        import copy
        return self._act.setdefault(agent, copy.deepcopy(self._proto[1]))

    def reset(self, seed=None, options=None):
        out, self.agents = self._call("reset", {"seed": seed, "options": options})
        return out

    def step(self, actions):
        out, self.agents = self._call("step", actions)
        return out

    def close(self):
        if self._proc.is_alive():
            self._conn.send(("close", None))
            self._conn.recv()
            self._proc.join(5)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("config")
    ap.add_argument("--set", action="append", default=[], dest="sets")
    ap.add_argument("--cycles", type=int, default=300)
    a = ap.parse_args()
    try:
        from pettingzoo.test import parallel_api_test
        from pettingzoo.test.seed_test import parallel_seed_test
    except ImportError as e:
        print(f"pettingzoo_check: PettingZoo is not importable ({e}); put a PettingZoo and a "
              "gymnasium on PYTHONPATH", file=sys.stderr)
        return 2
    import cavg
    failed = 0
    try:
        env = cavg.ParallelEnv(a.config, a.sets)
        parallel_api_test(env, num_cycles=a.cycles)
        env.close()
        print("parallel_api_test: passed")
    except Exception:
        traceback.print_exc()
        print("parallel_api_test: FAILED")
        failed = 1
    try:
        parallel_seed_test(lambda: ProxyParallelEnv(a.config, a.sets), num_cycles=a.cycles)
        print("parallel_seed_test: passed")
    except Exception:
        traceback.print_exc()
        print("parallel_seed_test: FAILED")
        failed = 1
    return failed


if __name__ == "__main__":
    sys.exit(main())
