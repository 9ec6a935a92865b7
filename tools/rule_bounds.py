#!/usr/bin/env python3
"""Hand-written CAV rules run on the project's env, as references for what a policy could reach.

Not baselines of the paper: each rule answers one question the learned results raise, with the
same metrics as `cavg simulate` (the env's own mean speed, CAV |a|, reward and collisions) plus
the outflow and the vehicles waiting to enter on open networks.

  merge-meter    every CAV drives an IDM of its own (time headway T, a = b = the action bound); a
                 CAV within the first X metres of the highway also caps its speed at vc. With vc
                 low it holds the entrance: vehicles wait outside the network, where the velocity
                 metric does not count them.
  merge-flow     rules aimed at the merge's outflow: every CAV drives its own IDM, caps its speed
                 in a harmonisation zone of the highway (--harmonise vc, --zone-from/--zone-to)
                 and opens gaps for the ramp over the last metres before the merge point (--open
                 X, --open-headway T2). With neither it is the plain IDM of the CAVs.
  eight-platoon  a centralised rule on the figure eight: CAV slot 0 leads, driving at vf until the
                 vehicles behind it span less than S metres, then cruising at vc; every other CAV
                 drives an IDM (T, a = b = the action bound) towards 30 m/s. The platoon is the
                 structure a learner would have to find to pass the crossing faster.

Run with build/cavg-python (the interpreter the cavg module was built for):
  build/cavg-python tools/rule_bounds.py merge-meter experiments/merge-v2.yaml --cap 1 --before 50
  build/cavg-python tools/rule_bounds.py eight-platoon experiments/eight-v0.yaml --form 4 --cruise 8
"""
import argparse
import sys

import numpy as np

import cavg


def idm(v, v_lead, gap, headway_s, a_max, b, v0=30.0, s0=2.0, delta=4):
    """The IDM of scenarios.md section 1 with its own headway and accelerations."""
    s_star = s0 + max(0.0, v * headway_s + v * (v - v_lead) / (2.0 * np.sqrt(a_max * b)))
    return a_max * (1.0 - (v / v0) ** delta - (s_star / max(gap, 0.1)) ** 2)


class Decoded:
    """The CAVs' observations in metres and m/s (method.md section 1's 6-feature layout)."""

    def __init__(self, env):
        o = np.array(env.obs)
        length, vmax = env.network_length_m, env.speed_limit_mps
        self.alive = np.array(env.alive) > 0.5
        self.x = o[:, 0] * length
        self.v = o[:, 1] * vmax
        self.v_lead = self.v + o[:, 2] * vmax
        self.gap = o[:, 3] * length
        self.gap_follow = o[:, 5] * length
        self.length = length


def merge_meter(args):
    cap, before, headway = args.cap, args.before, args.headway

    def act(env, d, lo, hi, state):
        out = np.zeros(env.max_agents, dtype=np.float32)
        for i in np.flatnonzero(d.alive):
            a = idm(d.v[i], d.v_lead[i], d.gap[i], headway, hi, hi)
            if d.x[i] < before:
                a = min(a, 0.5 * (cap - d.v[i]))
            out[i] = np.clip(a, lo, hi)
        return out
    return act


def eight_platoon(args):
    form, cruise, span_m, headway = args.form, args.cruise, args.span, args.headway

    def act(env, d, lo, hi, state):
        if not d.alive[0]:
            raise SystemExit("eight-platoon: CAV slot 0 (the leader) is not in the network")
        behind = (d.x[0] - d.x) % d.length
        span = max(behind[i] + d.gap_follow[i] + 5.0 for i in np.flatnonzero(d.alive))
        if state.get("formed_step") is None and span < span_m:
            state["formed_step"] = env.step_count
        target = cruise if state.get("formed_step") is not None else form
        out = np.zeros(env.max_agents, dtype=np.float32)
        for i in np.flatnonzero(d.alive):
            a = idm(d.v[i], d.v_lead[i], d.gap[i], headway, hi, hi)
            if i == 0:
                a = min(a, target - d.v[i])
            out[i] = np.clip(a, lo, hi)
        return out
    return act


def merge_flow(args):
    """Rules that aim at the merge's outflow rather than at the paper's velocity.

    Every CAV drives an IDM of its own (headway T, a = b = the action bound). Within --zone-from
    .. --zone-to metres of the highway a CAV caps its speed at --harmonise m/s (0: no cap; a
    speed harmonisation zone that absorbs the waves coming back from the junction, like the
    ring's capped IDM), and within the last --open metres before the merge point (--merge-at) it
    keeps the headway --open-headway instead of T, opening gaps for the ramp's vehicles."""
    vc, z0, z1 = args.harmonise, args.zone_from, args.zone_to
    open_m, open_t, merge_at, headway = args.open, args.open_headway, args.merge_at, args.headway

    def act(env, d, lo, hi, state):
        out = np.zeros(env.max_agents, dtype=np.float32)
        for i in np.flatnonzero(d.alive):
            t = open_t if merge_at - open_m <= d.x[i] < merge_at else headway
            a = idm(d.v[i], d.v_lead[i], d.gap[i], t, hi, hi)
            if vc > 0 and z0 <= d.x[i] < z1:
                a = min(a, 0.5 * (vc - d.v[i]))
            out[i] = np.clip(a, lo, hi)
        return out
    return act


RULES = {"merge-meter": merge_meter, "merge-flow": merge_flow, "eight-platoon": eight_platoon}
SCENARIO = {"merge-meter": "merge", "merge-flow": "merge",
            "eight-platoon": "figure_eight"}  # the one each rule is for


def run_episode(env, rule, seed):
    """One episode of the rule; the figures of `cavg simulate`'s summary for it."""
    env.reset(seed)
    lo, hi = env.action_bounds
    t0, arrived0 = env.info()["time_s"], env.arrived_total  # the warm-up's excluded
    speeds, accels, ret, waiting, counted, state = [], [], 0.0, [], [], {}
    arrived, travel_s = 0, 0.0  # the vehicles that left during control, and their travel times
    while not env.done:
        env.step(rule(env, Decoded(env), lo, hi, state))
        info = env.info()
        speeds.append(info["mean_speed_mps"])
        accels.append(info["cav_accel_abs_mps2"])
        waiting.append(info["waiting"])
        counted.append(info["speed_with_waiting_mps"])  # summary.json's velocity_with_waiting_mps
        arrived += info["arrived"]
        travel_s += info["arrived_travel_s"]
        ret += env.reward
    seconds = info["time_s"] - t0
    last_30s = max(1, int(round(len(speeds) * 30.0 / seconds))) if seconds > 0 else 1
    return {
        "seed": seed,
        "velocity_mean_mps": float(np.mean(speeds)),
        "velocity_last30s_mps": float(np.mean(speeds[-last_30s:])),
        "accel_abs_mean_mps2": float(np.mean(accels)),
        "return": ret,
        "collisions": info["collisions"],
        "outflow_vph": (env.arrived_total - arrived0) * 3600.0 / seconds if seconds > 0 else 0.0,
        "waiting_to_enter_mean": float(np.mean(waiting)),
        "velocity_with_waiting_mps": float(np.mean(counted)),
        "travel_time_mean_s": travel_s / arrived if arrived > 0 else 0.0,  # as summary.json's
        "formed_step": state.get("formed_step"),
    }


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("rule", choices=sorted(RULES))
    p.add_argument("config", help="a cavg YAML config")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="config override, as cavg's --set (repeatable)")
    p.add_argument("--seeds", default="301,302", help="episode seeds, comma-separated")
    p.add_argument("--headway", type=float, default=None,
                   help="the CAVs' IDM time headway T (s); merge-meter 1, eight-platoon 0.5")
    p.add_argument("--cap", type=float, default=1.0, help="merge-meter: speed cap vc (m/s)")
    p.add_argument("--before", type=float, default=50.0,
                   help="merge-meter: the cap holds for x below this (m)")
    p.add_argument("--harmonise", type=float, default=0.0,
                   help="merge-flow: speed cap in the zone (m/s; 0 = none)")
    p.add_argument("--zone-from", type=float, default=200.0, help="merge-flow: zone start (m)")
    p.add_argument("--zone-to", type=float, default=500.0, help="merge-flow: zone end (m)")
    p.add_argument("--open", type=float, default=0.0,
                   help="merge-flow: gap opening over the last X m before the merge point")
    p.add_argument("--open-headway", type=float, default=2.0,
                   help="merge-flow: the CAVs' headway while opening a gap (s)")
    p.add_argument("--merge-at", type=float, default=600.0,
                   help="merge-flow: the merge point along the highway (m; merge-v2: 100 + 500)")
    p.add_argument("--form", type=float, default=4.0, help="eight-platoon: leader speed while forming")
    p.add_argument("--cruise", type=float, default=8.0, help="eight-platoon: leader speed once formed")
    p.add_argument("--span", type=float, default=200.0,
                   help="eight-platoon: formed once the platoon spans less than this (m)")
    args = p.parse_args(argv)
    if args.headway is None:
        args.headway = 0.5 if args.rule == "eight-platoon" else 1.0
    for name in ("cap", "before", "form", "cruise", "span", "harmonise", "zone_from", "zone_to",
                 "open", "merge_at"):
        if getattr(args, name) < 0:
            p.error(f"--{name.replace('_', '-')} must be >= 0, got {getattr(args, name)}")
    if args.headway <= 0 or args.open_headway <= 0:
        p.error(f"--headway and --open-headway must be > 0, got {args.headway}, "
                f"{args.open_headway}")
    try:
        seeds = [int(s) for s in args.seeds.split(",") if s]
    except ValueError:
        p.error(f"--seeds: comma-separated integers expected, got '{args.seeds}'")
    try:
        env = cavg.Env(args.config, ["env.action_mode=accel"] + args.set)
    except cavg.Error as e:
        print(f"rule_bounds: {e}", file=sys.stderr)
        return 2
    if env.scenario != SCENARIO[args.rule]:
        print(f"rule_bounds: {args.rule} is a rule for the {SCENARIO[args.rule]} scenario, but "
              f"{args.config} is a {env.scenario} config", file=sys.stderr)
        return 2
    rule = RULES[args.rule](args)
    results = [run_episode(env, rule, s) for s in seeds]
    for r in results:
        print(f"{args.rule} seed {r['seed']}: velocity {r['velocity_mean_mps']:.3f} m/s "
              f"(last 30 s {r['velocity_last30s_mps']:.3f}), |a| {r['accel_abs_mean_mps2']:.3f}, "
              f"return {r['return']:.0f}, collisions {r['collisions']}, "
              + (f"formed at step {r['formed_step']}" if args.rule == "eight-platoon" else
                 f"outflow {r['outflow_vph']:.0f} veh/h, waiting {r['waiting_to_enter_mean']:.1f}, "
                 f"velocity with the waiting at 0 {r['velocity_with_waiting_mps']:.3f} m/s, "
                 f"travel time {r['travel_time_mean_s']:.1f} s"))
    v = [r["velocity_mean_mps"] for r in results]
    print(f"{args.rule}: velocity {np.mean(v):.3f} +- {np.std(v, ddof=1) if len(v) > 1 else 0.0:.3f} "
          f"m/s over {len(v)} seeds")
    return 0


if __name__ == "__main__":
    sys.exit(main())
