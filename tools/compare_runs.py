#!/usr/bin/python3
"""Checks that two cavg executables behave bit-identically on short runs.

usage: tools/compare_runs.py CAVG_A CAVG_B [--work DIR] [--methods m1,m2] [--scenarios s1,s2]
                             [--keep] [--set key=value ...] [--set-b key=value ...]

For every method of the registry (`cavg methods --json` of CAVG_B, else of CAVG_A: idm, ppo, ddpg,
mappo, maddpg, marl_cavg) on ring, figure eight and merge, both executables run the same short job
in directories of the same relative name:
  - a learning method: `cavg train` (2 updates of one episode) and then `cavg eval` of the run;
  - a method that does not train (idm): `cavg simulate` and then `cavg eval` of the simulated
    directory.
Compared, byte for byte unless said otherwise:
  - metrics.csv without its timing columns (wall_s, env_steps_per_s and any other *_per_s);
  - checkpoints/latest.ckpt: every parameter, the Adam state and the caller blob, with the
    wall-clock value of the blob's `wall_s` line masked (the file's checksum covers it, so each
    file's checksum is verified instead of compared);
  - seeds.csv and config.yaml;
  - summary.json and spacetime.csv of the final evaluation (train) or the simulation (idm), and of
    the separate `cavg eval`.
The run identity is not behaviour and differs between any two runs: the `run_id` and
`policy_run_id` members of summary.json and the `run_id`/`config_hash` lines of a checkpoint's
blob are left out of the comparison (a build before run ids writes none of them).
With --resume-check, every learning method is also run as 3 updates by CAVG_A in one go and as 2
updates by CAVG_A resumed to 3 by CAVG_B (`cavg train --resume DIR --set train.episodes=3`):
CAVG_B must continue CAVG_A's checkpoint exactly (the same files as above, of the training run).
Prints one line per (method, scenario): IDENTICAL or DIFFERENT (with the files that differ),
and exits 1 when any pair differs or a run fails, 0 otherwise. Extra `--set` overrides go to
the runs of both executables, `--set-b` ones to CAVG_B's only: `--set-b seed=2` with the same
executable twice shows that a difference is caught. `--new-key KEY` (repeatable) names a config
key that one executable adds to the resolved config (e.g. nn.backend, new in CAVG_B): its line is
dropped from both config.yaml files and summary.json's config_hash (the hash of that text) is
masked, so that everything else is still compared byte for byte.
"""

import argparse
import csv
import io
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile

import run_layout

TRAINS = {}  # method name -> whether it trains, from the registry (`cavg methods --json`)
SCENARIOS = {
    "ring": ("experiments/ring-v0.yaml", ["env.horizon=100", "env.warmup_steps=50"]),
    "eight": ("experiments/eight-v0.yaml", ["env.horizon=100", "env.warmup_steps=0"]),
    "merge": ("experiments/merge-v2.yaml", ["env.horizon=60", "env.warmup_steps=200"]),
}
# Short training: 2 updates of one episode; small batches so that the off-policy methods take
# gradient steps within the first episode.
TRAIN_SETS = [
    "train.episodes=2", "train.episodes_per_update=1", "train.epochs=2", "train.minibatch=64",
    "train.checkpoint_every=1", "train.warm_start_steps=30", "train.batch_size=16",
    "train.update_every_steps=4", "eval.episodes=1", "eval.automation_on_s=0",
]
TIMING_COLUMNS = re.compile(r"^(wall_s|.*_per_s)$")
NEW_KEYS = []  # --new-key: config keys left out of the comparison
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(cmd, cwd, log):
    with open(log, "w") as out:
        p = subprocess.run(["nice", "-n", "10"] + cmd, cwd=cwd, stdout=out, stderr=subprocess.STDOUT)
    return p.returncode


def registered_methods(binaries):
    """{name: trains} of `cavg methods --json`, asked of CAVG_B first (a build before the command
    has none); exits when neither executable lists its methods."""
    for binary in reversed(binaries):
        try:
            p = subprocess.run([binary, "methods", "--json"], capture_output=True, check=True)
            return {m["name"]: m["trains"] for m in json.loads(p.stdout)["methods"]}
        except (OSError, subprocess.CalledProcessError, ValueError, KeyError):
            continue
    sys.exit("compare_runs.py: neither executable lists its methods (cavg methods --json)")


def job(binary, method, scenario, cwd, extra_sets):
    """Runs one (method, scenario) job of `binary` in `cwd`; returns the list of failures."""
    cfg, scen_sets = SCENARIOS[scenario]
    sets = []
    for s in scen_sets + TRAIN_SETS + ["method.name=" + method] + extra_sets:
        sets += ["--set", s]
    cfg = os.path.join(REPO, cfg)
    if not TRAINS[method]:
        first = [binary, "simulate", "--config", cfg, "--out", "run", "--episodes", "1"] + sets
    else:
        first = [binary, "train", "--config", cfg, "--out", "run"] + sets
    if run(first, cwd, os.path.join(cwd, "first.log")) != 0:
        return ["%s failed (see %s)" % (first[1], os.path.join(cwd, "first.log"))]
    second = [binary, "eval", "--run", "run", "--out", "eval", "--episodes", "1"]
    if run(second, cwd, os.path.join(cwd, "eval.log")) != 0:
        return ["eval failed (see %s)" % os.path.join(cwd, "eval.log")]
    return []


def read(path):
    with open(path, "rb") as f:
        return f.read()


def metrics_without_timing(path):
    rows = list(csv.reader(io.StringIO(read(path).decode())))
    keep = [i for i, name in enumerate(rows[0]) if not TIMING_COLUMNS.match(name)]
    return [[r[i] for i in keep] for r in rows]


def fnv1a64(data):
    # The offset basis of src/nn/checkpoint.cpp (1469598103934665603, one digit short of the
    # published FNV-1a 64 basis); the checksum of a checkpoint is computed with it.
    h = 1469598103934665603
    for b in data:
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def checkpoint_content(path):
    """The checkpoint's bytes with the blob's wall_s value masked; raises on a bad checksum."""
    data = read(path)
    body, (checksum,) = data[:-8], struct.unpack("<Q", data[-8:])
    if fnv1a64(body) != checksum:
        raise ValueError(path + ": checksum mismatch")
    pos = 8 + 4 + 8
    (count,) = struct.unpack_from("<I", body, pos)
    pos += 4
    sizes = []
    for _ in range(count):
        (name_len,) = struct.unpack_from("<I", body, pos)
        pos += 4 + name_len
        rows, cols = struct.unpack_from("<ii", body, pos)
        pos += 8 + rows * cols * 4
        sizes.append(rows * cols * 4)
    has_adam = body[pos]
    pos += 1
    if has_adam:
        pos += 8 + 2 * sum(sizes)
    (blob_len,) = struct.unpack_from("<Q", body, pos)
    blob = body[pos + 8:pos + 8 + blob_len]
    if pos + 8 + blob_len != len(body):
        raise ValueError(path + ": unexpected layout")
    masked = re.sub(rb"\nwall_s [^\n]*\n", b"\nwall_s -\n", blob, count=1)
    masked = re.sub(rb"\nrun_id [0-9a-f]*\nconfig_hash [0-9a-f]*\n", b"\n", masked, count=1)
    return body[:pos] + masked


def summary_without_identity(path):
    """summary.json's bytes without its run identity members (the last ones)."""
    return re.sub(rb',\n  "(run_id|policy_run_id)": "[0-9a-f]*"', b"", read(path))


def resume_check(binaries, method, scenario, work, extra_sets):
    """Returns the files in which CAVG_B's resume of CAVG_A's run differs from CAVG_A's whole run."""
    cfg, scen_sets = SCENARIOS[scenario]
    cfg = os.path.join(REPO, cfg)
    # The whole run's 3 updates replace TRAIN_SETS' train.episodes=2 (a key is given once).
    base, whole = [], []
    for s in scen_sets + TRAIN_SETS + ["method.name=" + method] + extra_sets:
        base += ["--set", s]
        whole += ["--set", "train.episodes=3" if s == "train.episodes=2" else s]
    dirs = {}
    for name in ("whole", "resumed"):
        d = os.path.join(work, "resume", scenario + "_" + method, name)
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
        dirs[name] = d
    steps = [(binaries[0], dirs["whole"], ["train", "--config", cfg, "--out", "run"] + whole),
             (binaries[0], dirs["resumed"], ["train", "--config", cfg, "--out", "run"] + base),
             (binaries[1], dirs["resumed"], ["train", "--resume", "run", "--set", "train.episodes=3"])]
    for i, (binary, d, args) in enumerate(steps):
        log = os.path.join(d, "step%d.log" % i)
        if run([binary] + args, d, log) != 0:
            return "%s failed (see %s)" % (args[0] + (" --resume" if "--resume" in args else ""), log)
    return differing_files(dirs["whole"], dirs["resumed"], training_files())


def without_keys(text, keys):
    """A resolved config.yaml's text without the lines of `keys` (and sections left empty)."""
    out, path = [], []
    for line in text.decode().split("\n"):
        if not line.strip():
            out.append((None, line))
            continue
        depth = (len(line) - len(line.lstrip(" "))) // 2
        name = line.strip().split(":", 1)[0]
        path = path[:depth] + [name]
        out.append((".".join(path), line))
    dropped = {k for k, _ in out if k in keys}
    kept = [(k, l) for k, l in out if k not in dropped]
    # a section header whose every key was dropped goes too
    kept = [(k, l) for i, (k, l) in enumerate(kept)
            if not (k and l.rstrip().endswith(":") and
                    not (i + 1 < len(kept) and kept[i + 1][0] and
                         kept[i + 1][0].startswith(k + ".")))]
    return "\n".join(l for _, l in kept).encode()


def masked_summary(data):
    return re.sub(rb'"config_hash": *"[0-9a-f]*"', b'"config_hash": "-"', data)


def differing_files(a, b, files):
    """The files (relative to job directories a and b) that differ, joined, or None."""
    differ = []
    for f in files:
        pa, pb = os.path.join(a, f), os.path.join(b, f)
        if not os.path.exists(pa) or not os.path.exists(pb):
            differ.append(f + " (missing)")
            continue
        if f.endswith(run_layout.name("metrics")):
            same = metrics_without_timing(pa) == metrics_without_timing(pb)
        elif f.endswith(".ckpt"):
            same = checkpoint_content(pa) == checkpoint_content(pb)
        elif NEW_KEYS and f.endswith(run_layout.name("config")):
            same = without_keys(read(pa), NEW_KEYS) == without_keys(read(pb), NEW_KEYS)
        elif f.endswith(run_layout.name("summary")):
            sa, sb = summary_without_identity(pa), summary_without_identity(pb)
            same = (masked_summary(sa) == masked_summary(sb)) if NEW_KEYS else sa == sb
        else:
            same = read(pa) == read(pb)
        if not same:
            differ.append(f)
    return ", ".join(differ) if differ else None


def training_files():
    """The files of a training run "run" that are compared (run_layout names them)."""
    p = run_layout.path
    return [p("run", "metrics"), p("run", "latest_checkpoint"), p("run", "seeds"),
            p("run", "eval", "summary"), p("run", "eval", "spacetime")]


def compare(a, b, method):
    """Returns the files that differ between the job directories a and b, or None."""
    p = run_layout.path
    files = [p("run", "config")]
    if not TRAINS[method]:
        files += [p("run", "summary"), p("run", "spacetime")]
    else:
        files += training_files()
    files += [p("eval", "summary"), p("eval", "spacetime")]
    return differing_files(a, b, files)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("cavg_a")
    ap.add_argument("cavg_b")
    ap.add_argument("--work", help="working directory (default: a fresh temporary one)")
    ap.add_argument("--methods", help="comma-separated (default: every registered method)")
    ap.add_argument("--scenarios", default=",".join(SCENARIOS))
    ap.add_argument("--keep", action="store_true", help="keep the run directories")
    ap.add_argument("--set", action="append", default=[], dest="sets")
    ap.add_argument("--set-b", action="append", default=[], dest="sets_b")
    ap.add_argument("--resume-check", action="store_true",
                    help="also check that CAVG_B resumes CAVG_A's checkpoints exactly")
    ap.add_argument("--new-key", action="append", default=[], dest="new_keys",
                    help="a config key one executable adds: left out of config.yaml, and "
                         "summary.json's config_hash masked")
    args = ap.parse_args()
    NEW_KEYS.extend(args.new_keys)
    os.environ.setdefault("SUMO_HOME", "/usr/share/sumo")
    binaries = [os.path.abspath(args.cavg_a), os.path.abspath(args.cavg_b)]
    TRAINS.update(registered_methods(binaries))
    methods = args.methods.split(",") if args.methods else list(TRAINS)
    unknown = [m for m in methods if m not in TRAINS]
    if unknown:
        sys.exit("compare_runs.py: --methods: unknown method(s) " + ", ".join(unknown))
    work = args.work or tempfile.mkdtemp(prefix="cavg_compare_")
    failed = False
    for scenario in args.scenarios.split(","):
        for method in methods:
            dirs = [os.path.join(work, side, scenario + "_" + method) for side in ("a", "b")]
            problems = []
            for side, (binary, d) in enumerate(zip(binaries, dirs)):
                shutil.rmtree(d, ignore_errors=True)
                os.makedirs(d)
                sets = args.sets + (args.sets_b if side == 1 else [])
                problems += ["%s: %s" % ("ab"[side], p)
                             for p in job(binary, method, scenario, d, sets)]
            diff = "; ".join(problems) if problems else compare(dirs[0], dirs[1], method)
            print("%-10s %-6s %s" % (method, scenario,
                                     "IDENTICAL" if diff is None else "DIFFERENT: " + diff))
            sys.stdout.flush()
            failed = failed or diff is not None
            if args.resume_check and TRAINS[method]:
                diff = resume_check(binaries, method, scenario, work, args.sets)
                print("%-10s %-6s %s" % (method, scenario, "resume " + (
                    "IDENTICAL" if diff is None else "DIFFERENT: " + diff)))
                sys.stdout.flush()
                failed = failed or diff is not None
    if not args.keep:
        shutil.rmtree(work, ignore_errors=True)
    else:
        print("run directories kept in " + work)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
