"""cavg.ParallelEnv on merge-v2, where CAVs leave the network: a 3000-step episode under the
parallel contract (support.check_contract): every leaving agent is reported once more with its
last observation, the step's reward and terminated=True; no name revives; `agents` is empty only
when the episode is over; an agent that left cannot act. With the env's slot reuse (an env that
publishes agent_uid) the slots take new CAVs once all have been used."""

import os
import unittest

import numpy as np

import cavg
from support import SOURCE_DIR, check_contract

MERGE = os.path.join(SOURCE_DIR, "experiments", "merge-v2.yaml")
LONG = ["env.horizon=3000", "env.warmup_steps=1500"]


class Merge(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.env = cavg.ParallelEnv(MERGE, LONG)

    def test_possible_agents(self):
        env = self.env
        self.assertEqual(env.env.max_agents, 24)
        self.assertFalse(env.env.closed)
        # 24 slots, each with at most ceil(3001 / 2) occupants.
        self.assertEqual(env.max_num_agents, 24 * 1501)
        self.assertEqual(env.possible_agents[:3], ["cav_0", "cav_1", "cav_2"])

    def test_long_episode_contract(self):
        env = self.env
        steps, left, per_slot = check_contract(self, env, seed=21)
        self.assertEqual(env.env.step_count, 3000)  # the episode ran to its horizon
        self.assertLessEqual(steps, 3000)  # (a step with no CAV left runs on to the next CAV)
        self.assertFalse(env.env.collided)
        self.assertGreater(len(left), 20)  # most slots' CAVs left during the episode
        names = [a for slot in per_slot.values() for a in slot]
        self.assertEqual(len(names), len(set(names)))  # one name per CAV
        self.assertEqual(sorted(names, key=lambda a: int(a[4:])),
                         [f"cav_{k}" for k in range(len(names))])  # numbered in order of arrival
        if env.env.agent_uid is not None:  # the env reuses slots (issue "Any SUMO scenario")
            self.assertEqual(len(per_slot), 24)
            # A vacated slot takes the next CAV once every slot has been used (the lowest free one
            # first): each CAV beyond the 24th is a second or later occupant of some slot.
            self.assertGreater(len(names), 24)
            self.assertEqual(sum(len(v) - 1 for v in per_slot.values()), len(names) - 24, per_slot)
            self.assertGreater(len(left), 24)  # more CAVs left than there are slots

    def test_left_agent_cannot_act(self):
        env = self.env
        env.reset(seed=22)
        gone = None
        while gone is None:
            acts = {a: np.zeros(1, np.float32) for a in env.agents}
            obs, rew, term, trunc, info = env.step(acts)
            gone = next((a for a in obs if term[a]), None)
            self.assertFalse(env.env.done)
        acts = {a: np.zeros(1, np.float32) for a in env.agents}
        acts[gone] = np.zeros(1, np.float32)
        with self.assertRaisesRegex(ValueError, f"agent '{gone}' is not present"):
            env.step(acts)
        never = env.possible_agents[-1]
        acts.pop(gone)
        acts[never] = np.zeros(1, np.float32)
        with self.assertRaisesRegex(ValueError, f"agent '{never}' is not present"):
            env.step(acts)


if __name__ == "__main__":
    unittest.main()
