#!/usr/bin/env bash
# The learner's experiment: MARL-CAVG trained for the paper's 100 episodes on ring-v0 (4 CAVs of
# 22), 3 seeds, each evaluated deterministically over 3 fresh episodes, beside the IDM baseline on
# the same evaluation seeds. Prints one line per seed and per method.
# Usage: tools/experiment_ring_v0.sh [OUT_DIR]   (default runs/ring-v0-learning; needs build/cavg)
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-runs/ring-v0-learning}"
mkdir -p "$out"
for seed in 1 2 3; do
  build/cavg simulate --config experiments/ring-v0.yaml --out "$out/idm_s$seed" --set seed=$seed \
    --spacetime-every 0 > "$out/idm_s$seed.log" 2>&1
  start=$(date +%s)
  build/cavg train --config experiments/ring-v0.yaml --out "$out/cavg_s$seed" --set seed=$seed \
    --set train.episodes=100 --spacetime-every 0 > "$out/cavg_s$seed.log" 2>&1
  echo "seed $seed: training + evaluation $(( $(date +%s) - start )) s"
done
python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
for m, sub in (("idm", "idm_s{}/summary.json"), ("marl_cavg", "cavg_s{}/eval/summary.json")):
    v = []
    for s in (1, 2, 3):
        d = json.load(open(f"{out}/" + sub.format(s)))
        v.append(d["velocity_mean_mps"])
        print(f"{m:10s} seed {s}: velocity {d['velocity_mean_mps']:.3f} m/s  |accel| "
              f"{d['accel_abs_mean_mps2']:.3f} m/s^2  return {d['return_mean']:.1f}  "
              f"collisions {d['collisions']}")
    print(f"{m:10s} mean velocity over seeds {sum(v) / 3:.3f} m/s")
PY
