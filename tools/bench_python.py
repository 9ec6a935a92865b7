#!/usr/bin/env python3
"""Env steps/s on ring-v2 (22 vehicles, 17 CAVs, zero actions), measured in one run:

  cpp     the C++ env step (SumoMultiAgentEnv on libsumo, cavg_env_probe)
  python  the same env from Python (cavg.Env.step, array form; and cavg.ParallelEnv, dict form)
  dict ratio  the dict form over the array form on one env in one process, in alternating
          blocks of 100 steps (the ratio least disturbed by the machine's drift)
  traci   a Flow-like Python loop over TraCI: SUMO in its own process, per step every vehicle's
          speed, lane position, edge, position and leader read through traci, Flow's IDM (with
          noise) for the humans and the CAVs' accelerations applied with setSpeed, the CAVs'
          observations assembled in numpy, the continuous loop router

Each part runs in its own process (libsumo allows one simulation per process); cpp and python
alternate for --rounds rounds and the best round of each is reported (a busy machine slows
rounds unevenly), so the ratio compares like with like.

  loop    the array form's loop as a user runs it, its resets counted (a ring-v2 episode is
          3000 steps; its reset runs 750 warm-up steps): the like-for-like single env of
  two envs  the single env's loop (a child process), VectorEnv(2, host=True) and VectorEnv(2)
          in alternating blocks, each env's episodes in step with the blocks: the ratio over
          all blocks (resets counted as in a long run), and each pair's
  vector  cavg.VectorEnv with 1, 2, 4 worker processes (--vector), env steps/s summed over
          the envs, their auto-resets counted; "speed-up" is the ratio to the loop's figure
  side by side  two of the loops in two processes at once (with --vector including 2): the
          machine's own ceiling for 2 workers

usage: build/cavg-python tools/bench_python.py [--steps N] [--rounds R] [--traci-steps N]
                                              [--vector 1,2,4] [--json]
(build/cavg-python runs the interpreter the module was built for, with the module importable.)
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RING_V2 = os.path.join(ROOT, "experiments", "ring-v2.yaml")


def part_python(steps, form):
    import numpy as np
    import cavg
    if form == "arrays":
        env = cavg.Env(RING_V2, [], tempfile.mkdtemp(prefix="cavg-bench-"))
        zeros = np.zeros(env.max_agents, dtype=np.float32)
        env.reset(1)
        for _ in range(200):  # warm caches as the C++ probe's first steps do
            env.step(zeros)
        env.reset(1)
        busy, t, seed = 0.0, 0, 1
        clock = time.perf_counter
        start = clock()
        while t < steps:
            t0 = clock()
            done = env.step(zeros)[5]
            busy += clock() - t0
            t += 1
            if done:
                seed += 1
                env.reset(seed)
        wall = clock() - start
        return {"env_step_us": busy / steps * 1e6, "env_steps_per_s": steps / busy,
                "loop_steps_per_s": steps / wall}
    else:
        env = cavg.ParallelEnv(RING_V2, [], tempfile.mkdtemp(prefix="cavg-bench-"))
        env.reset(seed=1)
        busy, t, seed = 0.0, 0, 1
        zero = np.zeros(1, dtype=np.float32)
        clock = time.perf_counter
        while t < steps:
            actions = {a: zero for a in env.agents}
            t0 = clock()
            env.step(actions)
            busy += clock() - t0
            t += 1
            if not env.agents:
                seed += 1
                env.reset(seed=seed)
    return {"env_step_us": busy / steps * 1e6, "env_steps_per_s": steps / busy}


def part_dict_ratio(steps, block=100):
    """The dict form over the array form on one env in this process, in alternating blocks of
    `block` steps (ParallelEnv.step with a constant action dict, then the same env's Env.step):
    each block pair's ratio is measured under the same machine speed."""
    import numpy as np
    import cavg
    penv = cavg.ParallelEnv(RING_V2, [], tempfile.mkdtemp(prefix="cavg-bench-"))
    penv.reset(seed=1)
    env = penv.env
    zero, zeros = np.zeros(1, np.float32), np.zeros(env.max_agents, np.float32)
    ratios, t_dict, t_arr, seed = [], 0.0, 0.0, 1
    for _ in range(max(1, steps // block)):
        if env.step_count + 2 * block >= env.horizon or not penv.agents:
            seed += 1
            penv.reset(seed=seed)
        actions = {a: zero for a in penv.agents}
        td, ta = block_times(block, lambda: penv.step(actions), lambda: env.step(zeros))
        ratios.append(ta / td)
        t_dict += td
        t_arr += ta
    k = len(ratios)
    return dict(spread(ratios), dict_step_us=t_dict / (k * block) * 1e6,
                array_step_us=t_arr / (k * block) * 1e6)


def block_times(block, *steps):
    """Runs each function of `steps` `block` times, one after the other; the seconds of each."""
    clock = time.perf_counter
    out = []
    for f in steps:
        t0 = clock()
        for _ in range(block):
            f()
        out.append(clock() - t0)
    return out


def spread(r):
    """Median, min, max and count of the ratios r."""
    r = sorted(r)
    k = len(r)
    return {"median": r[k // 2] if k % 2 else 0.5 * (r[k // 2 - 1] + r[k // 2]),
            "min": r[0], "max": r[-1], "pairs": k}


def part_loop_server():
    """The single env's loop (the array form, resets counted) in its own process, a block at a
    time: reads a step count per line from stdin and answers each with that block's seconds."""
    import numpy as np
    import cavg
    env = cavg.Env(RING_V2, [], tempfile.mkdtemp(prefix="cavg-bench-"))
    zeros = np.zeros(env.max_agents, dtype=np.float32)
    seed = 1
    env.reset(seed)
    clock = time.perf_counter
    for line in sys.stdin:
        t0 = clock()
        for _ in range(int(line)):
            if env.step(zeros)[5]:
                seed += 1
                env.reset(seed)
        print(clock() - t0, flush=True)


def part_interleaved(steps, block=300):
    """2 envs against one in alternating blocks of `block` steps, so that each ratio compares
    like with like under the same machine speed: the single env's loop (in a child process,
    one block at a time, the others idle meanwhile), VectorEnv(2, host=True) (env 0 here, env 1
    in a worker) and VectorEnv(2) (2 workers). Every env starts its episode with the first
    block and steps `block` times a block, so each side meets its resets (750 warm-up steps)
    in the same blocks: the ratio over all blocks is the long run's, resets counted."""
    import numpy as np
    import cavg
    host = cavg.VectorEnv(RING_V2, 2, work_dir=tempfile.mkdtemp(prefix="cavg-bench-"), host=True)
    workers = cavg.VectorEnv(RING_V2, 2, work_dir=tempfile.mkdtemp(prefix="cavg-bench-"))
    server = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--part", "loop_server"],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    z2 = np.zeros((2, host.max_agents), np.float32)
    host.reset(seed=1)
    workers.reset(seed=1)

    def loop_block():
        server.stdin.write(f"{block}\n")
        server.stdin.flush()
        return float(server.stdout.readline())
    r_host, r_workers, sums = [], [], [0.0, 0.0, 0.0]
    for _ in range(max(1, steps // block)):
        t_loop = loop_block()
        t_host, t_workers = block_times(block, lambda: host.step(z2), lambda: workers.step(z2))
        r_host.append(2 * t_loop / t_host)
        r_workers.append(2 * t_loop / t_workers)
        sums = [a + b for a, b in zip(sums, (t_loop, t_host, t_workers))]
    server.stdin.close()
    server.wait()
    host.close()
    workers.close()
    return {"host": dict(spread(r_host), pooled=2 * sums[0] / sums[1]),
            "workers": dict(spread(r_workers), pooled=2 * sums[0] / sums[2])}


def part_vector(steps, n):
    """cavg.VectorEnv with n workers: env steps/s summed over the n envs (auto-reset included,
    as in the single env's loop)."""
    import numpy as np
    import cavg
    venv = cavg.VectorEnv(RING_V2, n, work_dir=tempfile.mkdtemp(prefix="cavg-bench-"))
    zeros = np.zeros((n, venv.max_agents), dtype=np.float32)
    venv.reset(seed=1)
    for _ in range(200):
        venv.step(zeros)
    venv.reset(seed=1)
    clock = time.perf_counter
    t0 = clock()
    for _ in range(steps):
        venv.step(zeros)
    busy = clock() - t0
    venv.close()
    return {"env_step_us": busy / (steps * n) * 1e6, "env_steps_per_s": steps * n / busy}


def part_traci(steps):
    """A Flow-like environment loop over TraCI on the ring-v2 network."""
    import numpy as np
    sys.path.append(os.path.join(os.environ.get("SUMO_HOME", "/usr/share/sumo"), "tools"))
    import traci
    cfg = os.path.join(ROOT, "sumo_cfg", "ring-v2", "ring.sumocfg")
    traci.start(["sumo", "-c", cfg, "--step-length", "0.1", "--no-step-log", "true",
                 "--no-warnings", "true", "--collision.action", "warn"])
    edges = ["bottom", "right", "top", "left"]
    length, n, n_cav, dt = 230.0, 22, 17, 0.1
    edge_len = length / 4
    cav_ids = set()
    for i in range(n):
        x = i * length / n
        e = min(int(x // edge_len), 3)
        kind = "cav" if (i * n_cav) // n != ((i + 1) * n_cav) // n else "human"
        vid = f"{kind}_{i}"
        if kind == "cav":
            cav_ids.add(vid)
        traci.vehicle.add(vid, f"loop_{edges[e]}", typeID=kind, departPos=str(x - e * edge_len),
                          departSpeed="0")
    traci.simulationStep()
    ids = traci.vehicle.getIDList()
    for v in ids:
        traci.vehicle.setSpeedMode(v, 1)
    rng = np.random.default_rng(0)
    v0, T, a_max, b, delta, s0 = 30.0, 1.0, 1.0, 1.5, 4, 2.0

    def step():
        ids = traci.vehicle.getIDList()
        speed, pos, lead, gap, edge, xy = {}, {}, {}, {}, {}, {}
        for v in ids:  # Flow reads every vehicle's state every step
            speed[v] = traci.vehicle.getSpeed(v)
            pos[v] = traci.vehicle.getLanePosition(v)
            edge[v] = traci.vehicle.getRoadID(v)
            xy[v] = traci.vehicle.getPosition(v)
            lv = traci.vehicle.getLeader(v, 100.0)
            lead[v], gap[v] = (lv if lv else ("", 100.0))
        obs = np.zeros((n_cav, 6), dtype=np.float32)
        k = 0
        for v in ids:
            vl = speed.get(lead[v], speed[v])
            if v in cav_ids:
                obs[k % n_cav] = (speed[v] / 30.0, vl / 30.0, gap[v] / length, pos[v] / length,
                                  xy[v][0] / length, xy[v][1] / length)
                k += 1
                a = 0.0
            else:  # Flow's IDM with Gaussian noise
                s_star = s0 + max(0.0, speed[v] * T + speed[v] * (speed[v] - vl) /
                                  (2 * math.sqrt(a_max * b)))
                a = a_max * (1 - (speed[v] / v0) ** delta - (s_star / max(gap[v], 0.1)) ** 2)
                a += 0.2 * math.sqrt(dt) * rng.standard_normal()
            traci.vehicle.setSpeed(v, max(0.0, speed[v] + a * dt))
            if traci.vehicle.getRouteIndex(v) >= 7:  # continuous router: last edge of the route
                traci.vehicle.setRouteID(v, "loop_" + edge[v])
        traci.simulationStep()
        return float(np.mean(obs))

    for _ in range(20):
        step()
    t0 = time.perf_counter()
    for _ in range(steps):
        step()
    busy = time.perf_counter() - t0
    traci.close()
    return {"env_step_us": busy / steps * 1e6, "env_steps_per_s": steps / busy}


def run_part(args):
    r = subprocess.run([sys.executable, os.path.abspath(__file__), "--part"] + args,
                       capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"bench_python: part {args[0]} failed: {r.stderr.strip()}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def run_side_by_side(steps, n):
    """n single-env loops (the array form, resets counted) in n processes at once: the sum of
    their steps/s, the machine's own ceiling for a VectorEnv of n workers."""
    cmd = [sys.executable, os.path.abspath(__file__), "--part", "arrays", str(steps)]
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(n)]
    total = 0.0
    for p in procs:
        out, err = p.communicate()
        if p.returncode != 0:
            sys.exit(f"bench_python: part side_by_side failed: {err.strip()}")
        total += json.loads(out.strip().splitlines()[-1])["loop_steps_per_s"]
    return {"env_steps_per_s": total, "env_step_us": 1e6 / total}


def run_cpp(steps):
    probe = os.environ.get("CAVG_ENV_PROBE") or os.path.join(ROOT, "build", "cavg_env_probe")
    if not os.path.exists(probe):
        sys.exit(f"bench_python: {probe} not found (build the project; CAVG_ENV_PROBE names it)")
    r = subprocess.run([probe, "bench", "--config", RING_V2, "--seed", "1", "--steps", str(steps),
                        "--work", tempfile.mkdtemp(prefix="cavg-bench-")],
                       capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"bench_python: cavg_env_probe failed: {r.stderr.strip()}")
    f = r.stdout.split()
    return {"env_step_us": float(f[1]), "env_steps_per_s": float(f[3])}


def round_ratios(r):
    """The ratios of one round's parts: dicts / arrays, and each VectorEnv over the single env's
    loop with its resets."""
    out = {"dicts / arrays": r["python_dicts"]["env_steps_per_s"]
           / r["python_arrays"]["env_steps_per_s"]}
    for k in r:
        if k.startswith("vector_"):
            out[f"VectorEnv {k[7:]} worker(s) / one env's loop"] = (
                r[k]["env_steps_per_s"] / r["python_arrays"]["loop_steps_per_s"])
    if "side_by_side_2" in r:
        out["2 loops side by side / one env's loop"] = (
            r["side_by_side_2"]["env_steps_per_s"] / r["python_arrays"]["loop_steps_per_s"])
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--traci-steps", type=int, default=300)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--vector", default="1,2,4",
                    help="worker counts of the VectorEnv rows (empty: none)")
    ap.add_argument("--part", nargs="+", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.part:
        kind = a.part[0]
        if kind == "traci":
            res = part_traci(int(a.part[1]))
        elif kind == "vector":
            res = part_vector(int(a.part[1]), int(a.part[2]))
        elif kind == "loop_server":
            part_loop_server()
            return
        elif kind == "interleaved":
            res = part_interleaved(int(a.part[1]))
        elif kind == "dict_ratio":
            res = part_dict_ratio(int(a.part[1]))
        else:
            res = part_python(int(a.part[1]), kind)
        print(json.dumps(res))
        return
    best, best_loop, per_round = {}, 0.0, []
    for _ in range(a.rounds):
        this = {}
        parts = [("cpp", lambda: run_cpp(a.steps)),
                 ("python_arrays", lambda: run_part(["arrays", str(a.steps)])),
                 ("python_dicts", lambda: run_part(["dicts", str(a.steps)]))]
        for n in [int(x) for x in a.vector.split(",") if x]:
            parts.append((f"vector_{n}", lambda n=n: run_part(["vector", str(a.steps), str(n)])))
        if 2 in [int(x) for x in a.vector.split(",") if x]:
            parts.append(("side_by_side_2", lambda: run_side_by_side(a.steps, 2)))
        for name, fn in parts:
            r = fn()
            this[name] = r
            if name == "python_arrays":
                best_loop = max(best_loop, r["loop_steps_per_s"])
            if name not in best or r["env_steps_per_s"] > best[name]["env_steps_per_s"]:
                best[name] = r
        per_round.append(round_ratios(this))
    best["traci_flow_like"] = run_part(["traci", str(a.traci_steps)])
    result_dict_ratio = run_part(["dict_ratio", str(a.steps)])
    result_two = run_part(["interleaved", str(2 * a.steps)])
    best["python_loop"] = {"env_steps_per_s": best_loop, "env_step_us": 1e6 / best_loop}
    loop = best["python_loop"]["env_steps_per_s"]
    cpp = best["cpp"]["env_steps_per_s"]
    arrays = best["python_arrays"]["env_steps_per_s"]
    result = {k: dict(v, ratio_to_cpp=v["env_steps_per_s"] / cpp,
                      ratio_to_python_arrays=v["env_steps_per_s"] / arrays)
              for k, v in best.items()}
    for k, v in result.items():
        if k.startswith("vector_") or k in ("python_loop", "side_by_side_2"):
            v["speedup_over_one_env"] = v["env_steps_per_s"] / loop
    spread = {k: sorted(r[k] for r in per_round) for k in per_round[0]}
    summary = {k: {"median": v[len(v) // 2] if len(v) % 2 else 0.5 * (v[len(v) // 2 - 1] + v[len(v) // 2]),
                   "min": v[0], "max": v[-1]} for k, v in spread.items()}
    if a.json:
        print(json.dumps({"best": result, "per_round_ratios": summary,
                          "dict_ratio_interleaved": result_dict_ratio,
                          "two_envs_interleaved": result_two}, indent=1))
        return
    names = {"cpp": "C++ env step (libsumo)", "python_arrays": "Python cavg.Env.step (arrays)",
             "python_dicts": "Python cavg.ParallelEnv.step (dicts)",
             "traci_flow_like": "Flow-like Python loop over TraCI",
             "python_loop": "Python cavg.Env loop, resets counted",
             "side_by_side_2": "2 such loops in 2 processes at once (sum)"}
    names.update({k: f"cavg.VectorEnv, {k[7:]} worker(s) (sum)" for k in result
                  if k.startswith("vector_")})
    print(f"ring-v2 env steps/s (best of {a.rounds} rounds, {a.steps} steps each; "
          f"TraCI {a.traci_steps} steps)")
    for k, label in names.items():
        if k not in result:
            continue
        r = result[k]
        print(f"  {label:40s} {r['env_steps_per_s']:10.0f} /s  {r['env_step_us']:9.1f} us  "
              f"x{r['ratio_to_cpp']:.3f} of C++  x{r['ratio_to_python_arrays']:.3f} of arrays"
              + (f"  speed-up x{r['speedup_over_one_env']:.2f}" if "speedup_over_one_env" in r
                 else ""))
    dr = result_dict_ratio
    print(f"dict form / array form on one env, alternating blocks of 100 steps in one process: "
          f"x{dr['median']:.3f} ({dr['min']:.3f}-{dr['max']:.3f} over {dr['pairs']} pairs; "
          f"{dr['dict_step_us']:.1f} us against {dr['array_step_us']:.1f} us a step)")
    for k, label in (("host", "VectorEnv(2, host=True): env 0 here, env 1 in a worker"),
                     ("workers", "VectorEnv(2): 2 workers")):
        r = result_two[k]
        print(f"{label}, over one env's loop (a child process), alternating blocks of 300 "
              f"steps: x{r['pooled']:.2f} over all blocks (pairs: median x{r['median']:.2f}, "
              f"{r['min']:.2f}-{r['max']:.2f} over {r['pairs']})")
    print(f"ratios within each round (median, min-max of {a.rounds}; the machine's speed drifts "
          "between rounds, a ratio of parts run seconds apart does not):")
    for k, v in summary.items():
        print(f"  {k:40s} x{v['median']:.3f} ({v['min']:.3f}-{v['max']:.3f})")


if __name__ == "__main__":
    main()
