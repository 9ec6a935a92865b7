#!/usr/bin/env bash
# The main job: install, build, then train and evaluate MARL-CAVG on the ring with a short default,
# run the IDM baseline on the same evaluation seed, draw the pictures (tools/plot_main.py) and
# print where everything went. Usage: tools/run_main.sh [OUT_DIR] [extra cavg train options]
# (default OUT_DIR: runs/ring-main-<date>-<time>, so every invocation makes a new run).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
out="${1:-runs/ring-main-$(date +%Y%m%d-%H%M%S)}"
shift || true
build/cavg train --config experiments/main.yaml --out "$out" "$@"
# The IDM baseline on the same evaluation seed (first eval episode), for the velocity picture.
build/cavg simulate --config "$out/config.yaml" --out "$out/idm" --episodes 1
echo "results: $out (metrics.csv, checkpoints/, eval/summary.json, eval/spacetime.csv, idm/)"
echo "pictures:"
tools/plot_main.py --run "$out" --idm "$out/idm" --out "$out/plots"
