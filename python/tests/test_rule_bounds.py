"""tools/rule_bounds.py: the hand-written reference rules, on the real env (one env per process)."""

import contextlib
import io
import os
import subprocess
import sys
import unittest

from support import SOURCE_DIR

sys.path.insert(0, os.path.join(SOURCE_DIR, "tools"))
import cavg  # noqa: E402
import rule_bounds  # noqa: E402

MERGE = os.path.join(SOURCE_DIR, "experiments", "merge-v2.yaml")
# Flow's merge protocol (scenarios.md section 4), 300 s of it, after 200 s of humans only.
FLOW_SHORT = ["env.warmup_steps=400", "env.sim_step_s=0.5", "env.sims_per_step=2", "env.horizon=300"]


class Args:
    def __init__(self, **kw):
        self.__dict__.update(kw)


class RuleBoundsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.env = cavg.Env(MERGE, ["env.action_mode=accel"] + FLOW_SHORT)

    def test_env_exposes_the_observation_scales(self):
        self.env.reset(5)
        # L of the merge: the highway route's 100 + 500 + 100 m of edges plus the junction's
        # internal lanes, as read back from the generated network.
        self.assertGreater(self.env.network_length_m, 700.0)
        self.assertLess(self.env.network_length_m, 750.0)
        self.assertEqual(self.env.speed_limit_mps, 30.0)
        self.assertEqual(self.env.scenario, "merge")
        # Counted from reset: the 200 s of warm-up already let vehicles leave.
        self.assertGreater(self.env.arrived_total, 0)

    def test_metering_raises_the_velocity_metric_and_lowers_the_outflow(self):
        # Capping the CAVs near the entrance holds vehicles outside the network: the mean speed of
        # the vehicles inside rises while fewer leave, the reason the metric alone is not a gain.
        free = rule_bounds.run_episode(
            self.env, rule_bounds.merge_meter(Args(cap=1.0, before=0.0, headway=1.0)), 901)
        held = rule_bounds.run_episode(
            self.env, rule_bounds.merge_meter(Args(cap=1.0, before=50.0, headway=1.0)), 901)
        self.assertEqual(free["collisions"], 0)
        self.assertEqual(held["collisions"], 0)
        self.assertGreater(held["velocity_mean_mps"], 1.2 * free["velocity_mean_mps"])
        # 1128 against 1608 veh/h (0.70x) with every CAV under the rule (slots reused; before,
        # the CAVs beyond the 24th drove as humans).
        self.assertLess(held["outflow_vph"], 0.75 * free["outflow_vph"])
        self.assertGreater(held["waiting_to_enter_mean"], free["waiting_to_enter_mean"] + 10.0)
        # Counted at 0 m/s, the vehicles held outside undo the gain (summary.json's
        # velocity_with_waiting_mps).
        self.assertLess(held["velocity_with_waiting_mps"], free["velocity_with_waiting_mps"])
        self.assertLess(free["velocity_with_waiting_mps"], free["velocity_mean_mps"])

    def test_outflow_counts_the_controlled_seconds_only(self):
        # Vehicles that left during the 200 s of warm-up are not the rule's: an outflow that
        # counted them over the 300 s of control would exceed the 2100 veh/h that enter (2000 on
        # the highway, 100 on the ramp).
        r = rule_bounds.run_episode(
            self.env, rule_bounds.merge_meter(Args(cap=1.0, before=0.0, headway=1.0)), 902)
        self.assertGreater(r["outflow_vph"], 1000.0)
        self.assertLess(r["outflow_vph"], 2100.0)

    def test_travel_time_is_of_the_vehicles_that_left_during_control(self):
        # summary.json's travel_time_mean_s: arrival - departure of the vehicles that left while
        # the rule drove. No vehicle crosses the 700 m highway faster than its 30 m/s limit allows
        # (23 s), and none that left had been in the network longer than warm-up plus control.
        r = rule_bounds.run_episode(
            self.env, rule_bounds.merge_meter(Args(cap=1.0, before=0.0, headway=1.0)), 904)
        self.assertGreater(r["travel_time_mean_s"], 700.0 / 30.0)
        self.assertLess(r["travel_time_mean_s"], 200.0 + 300.0)
        self.env.reset(904)
        self.env.step([0.0] * self.env.max_agents)
        info = self.env.info()
        self.assertIn("arrived_travel_s", info)
        self.assertIn("teleports", info)
        self.assertGreaterEqual(info["arrived_travel_s"], 0.0)

    def test_merge_flow_without_options_is_the_cavs_plain_idm(self):
        # merge-flow with no zone and no gap opening drives exactly merge-meter's uncapped IDM.
        plain = rule_bounds.run_episode(self.env, rule_bounds.merge_flow(Args(
            harmonise=0.0, zone_from=0.0, zone_to=0.0, open=0.0, open_headway=2.0,
            merge_at=600.0, headway=1.0)), 903)
        free = rule_bounds.run_episode(
            self.env, rule_bounds.merge_meter(Args(cap=1.0, before=0.0, headway=1.0)), 903)
        self.assertEqual(plain, free)

    def test_gap_opening_costs_outflow_on_the_congested_merge(self):
        # Opening 3 s gaps over the last 200 m before the junction lowers the discharge of the
        # queue that stands there (the results README's measurement, on a seed no table uses).
        args = dict(harmonise=0.0, zone_from=0.0, zone_to=0.0, merge_at=600.0, headway=1.0)
        plain = rule_bounds.run_episode(
            self.env, rule_bounds.merge_flow(Args(open=0.0, open_headway=3.0, **args)), 904)
        opened = rule_bounds.run_episode(
            self.env, rule_bounds.merge_flow(Args(open=200.0, open_headway=3.0, **args)), 904)
        self.assertEqual(opened["collisions"], 0)
        self.assertLess(opened["outflow_vph"], plain["outflow_vph"])
        self.assertLess(opened["velocity_with_waiting_mps"], plain["velocity_with_waiting_mps"])

    def test_a_rule_on_another_scenario_is_refused(self):
        # In a process of its own: this one already holds its env (one per process, libsumo).
        tool = os.path.join(SOURCE_DIR, "tools", "rule_bounds.py")
        r = subprocess.run([sys.executable, tool, "eight-platoon", MERGE], capture_output=True,
                           text=True, timeout=300)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("eight-platoon is a rule for the figure_eight scenario", r.stderr)
        self.assertIn("merge-v2.yaml is a merge config", r.stderr)
        self.assertEqual(r.stdout, "")

    def test_bad_arguments_name_the_option(self):
        err = io.StringIO()
        with contextlib.redirect_stderr(err), self.assertRaises(SystemExit) as cm:
            rule_bounds.main(["merge-meter", MERGE, "--cap", "-1"])
        self.assertEqual(cm.exception.code, 2)
        self.assertIn("--cap must be >= 0", err.getvalue())
        err = io.StringIO()
        with contextlib.redirect_stderr(err), self.assertRaises(SystemExit) as cm:
            rule_bounds.main(["merge-meter", MERGE, "--seeds", "1,x"])
        self.assertIn("--seeds", err.getvalue())
        err = io.StringIO()
        with contextlib.redirect_stderr(err), self.assertRaises(SystemExit) as cm:
            rule_bounds.main(["merge-flow", MERGE, "--zone-from", "-5"])
        self.assertIn("--zone-from must be >= 0", err.getvalue())
        err = io.StringIO()
        with contextlib.redirect_stderr(err), self.assertRaises(SystemExit) as cm:
            rule_bounds.main(["merge-flow", MERGE, "--open-headway", "0"])
        self.assertIn("--open-headway must be > 0", err.getvalue())


if __name__ == "__main__":
    unittest.main()
