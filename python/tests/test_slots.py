"""ParallelEnv's agents over slots (the slot contract of the env), on a scripted env: a CAV that
leaves is reported once more with its last observation, the step's reward and terminated=True;
a reused slot gives a new name that never revives; no step returns with agents empty while the
episode goes on. With and without the env's agent_uid field."""

import unittest

import numpy as np

import cavg
from support import ScriptedEnv

A = np.array([0.5], dtype=np.float32)

# Slot 1 leaves at output 2 and takes a new CAV at output 4; slot 2 holds a CAV from output 1 on.
ALIVE = [[1, 1, 0], [1, 1, 1], [1, 0, 1], [1, 0, 1], [1, 1, 1], [1, 1, 1]]


def run(env, check=None):
    """Steps with action 0.5 for every present agent; returns the list of step results."""
    env.reset(seed=3)
    results = []
    while env.agents:
        out = env.step({a: A for a in env.agents})
        results.append(out)
        if check:
            check(env, out)
    return results


class Slots(unittest.TestCase):
    def make(self, rows=ALIVE, **kw):
        return cavg.ParallelEnv(None, env=ScriptedEnv(rows, **kw))

    def test_possible_agents_bound(self):
        env = self.make()
        # 3 slots, horizon 5: at most ceil(6 / 2) = 3 occupants each.
        self.assertEqual(env.possible_agents, [f"cav_{k}" for k in range(9)])
        self.assertEqual(env.max_num_agents, 9)
        closed = self.make(closed=True)
        self.assertEqual(closed.possible_agents, ["cav_0", "cav_1", "cav_2"])

    def check_script(self, env):
        obs, infos = env.reset(seed=3)
        self.assertEqual(env.agents, ["cav_0", "cav_1"])
        self.assertEqual(set(infos), {"cav_0", "cav_1"})
        r1 = env.step({"cav_0": A, "cav_1": A})  # output 1: slot 2 gets cav_2
        self.assertEqual(env.agents, ["cav_0", "cav_1", "cav_2"])
        self.assertEqual(r1[1]["cav_2"], 0.0)  # a new agent's first reward is 0
        self.assertEqual(r1[1]["cav_0"], -1.0)
        self.assertEqual(infos["cav_1"]["slot"], 1)
        r2 = env.step({a: A for a in env.agents})  # output 2: slot 1's CAV leaves
        obs2, rew2, term2, trunc2, info2 = r2
        self.assertEqual(env.agents, ["cav_0", "cav_2"])
        self.assertEqual(set(obs2), {"cav_0", "cav_1", "cav_2"})
        for d in r2:
            self.assertEqual(set(d), {"cav_0", "cav_1", "cav_2"})
        self.assertTrue(term2["cav_1"])
        self.assertFalse(trunc2["cav_1"])
        self.assertEqual(rew2["cav_1"], -2.0)  # the step's reward is its last
        np.testing.assert_array_equal(obs2["cav_1"][:2], [1, 1])  # its last observation (output 1)
        self.assertTrue(info2["cav_1"]["left"])
        self.assertFalse(term2["cav_0"] or trunc2["cav_0"])
        with self.assertRaisesRegex(ValueError, "'cav_1' is not present"):
            env.step({"cav_0": A, "cav_2": A, "cav_1": A})  # a dead agent
        env.step({a: A for a in env.agents})  # output 3: slot 1 free
        self.assertEqual(env.agents, ["cav_0", "cav_2"])
        r4 = env.step({a: A for a in env.agents})  # output 4: slot 1 holds a new CAV
        self.assertEqual(env.agents, ["cav_0", "cav_3", "cav_2"])
        self.assertEqual(r4[4]["cav_3"]["slot"], 1)
        self.assertEqual(r4[1]["cav_3"], 0.0)
        r5 = env.step({a: A for a in env.agents})  # output 5: the horizon truncates everyone
        self.assertEqual(env.agents, [])
        self.assertTrue(all(r5[3].values()))
        self.assertFalse(any(r5[2].values()))
        self.assertEqual(set(r5[0]), {"cav_0", "cav_2", "cav_3"})
        with self.assertRaisesRegex(RuntimeError, "episode is over"):
            env.step({})

    def test_slot_reuse_from_the_alive_mask(self):
        self.check_script(self.make())

    def test_slot_reuse_from_agent_uid(self):
        uid = [[0, 1, -1], [0, 1, 2], [0, -1, 2], [0, -1, 2], [0, 3, 2], [0, 3, 2]]
        self.check_script(self.make(uid=uid))

    def test_names_never_revive_and_dicts_match_agents(self):
        seen_done = set()

        def check(env, out):
            obs, rew, term, trunc, info = out
            for d in out:
                self.assertEqual(set(d), set(obs))
            for a in env.agents:
                self.assertNotIn(a, seen_done)
            seen_done.update(a for a in obs if term[a] or trunc[a])
            self.assertEqual(set(env.agents), {a for a in obs if not (term[a] or trunc[a])})

        rows = [[1, 1], [0, 1], [1, 1], [1, 0], [1, 1], [0, 0], [1, 1], [1, 1]]
        results = run(self.make(rows), check)
        self.assertEqual(len(results), 6)  # output 5 has no CAV: step 5 goes on to output 6

    def test_no_agents_while_running_advances_to_the_next(self):
        # Output 2 has no CAV; output 3 neither; output 4 a new one in slot 0.
        rows = [[1, 0], [1, 0], [0, 0], [0, 0], [1, 0], [1, 0]]
        fake = ScriptedEnv(rows)
        env = cavg.ParallelEnv(None, env=fake)
        env.reset(seed=1)
        env.step({"cav_0": A})
        obs, rew, term, trunc, info = env.step({"cav_0": A})  # cav_0 leaves; 2 steps skipped
        self.assertEqual(fake.t, 4)
        self.assertTrue(term["cav_0"])
        self.assertEqual(rew["cav_0"], -2.0)
        self.assertEqual(env.agents, ["cav_1"])
        self.assertEqual(info["cav_1"]["env"]["steps_without_agents"], 2)
        np.testing.assert_array_equal(fake.actions[-1], [0.0, 0.0])  # no one to act in between

    def test_collision_terminates_everyone(self):
        results = run(self.make(collide=True))
        obs, rew, term, trunc, info = results[-1]
        self.assertTrue(all(term.values()))
        self.assertFalse(any(trunc.values()))

    def test_a_cav_arriving_in_the_last_output_is_not_reported(self):
        env = self.make([[1, 0], [1, 0], [1, 1]])
        env.reset(seed=0)
        env.step({"cav_0": A})
        obs, rew, term, trunc, info = env.step({"cav_0": A})
        self.assertEqual(set(obs), {"cav_0"})
        self.assertTrue(trunc["cav_0"])

    def test_names_restart_with_each_episode(self):
        env = self.make()
        for seed in (1, 2):
            run(env)
            obs, infos = env.reset(seed=seed)
            self.assertEqual(env.agents, ["cav_0", "cav_1"])
            self.assertEqual(infos["cav_1"]["neighbors"], ("cav_1",))
            self.assertEqual(env.env.seed, seed)

    def test_actions_reach_their_slots(self):
        fake = ScriptedEnv(ALIVE)
        env = cavg.ParallelEnv(None, env=fake)
        env.reset(seed=0)
        env.step({"cav_0": np.array([0.25], np.float32), "cav_1": np.array([-3.0], np.float32)})
        np.testing.assert_array_equal(fake.actions[0], [0.25, -1.0, 0.0])  # -3 clipped to -1


if __name__ == "__main__":
    unittest.main()
