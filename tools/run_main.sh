#!/usr/bin/env bash
# The main job: install, build, then train and evaluate MARL-CAVG on the ring with a short default,
# run the IDM baseline on the same evaluation seed, draw the pictures (tools/plot_main.py) and
# print where everything went. Usage: tools/run_main.sh [OUT_DIR] [extra cavg train options]
# (default OUT_DIR: runs/ring-main-<date>-<time>, so every invocation makes a new run).
# CAVG_SKIP_SETUP=1 skips tools/setup.sh and CAVG_BIN names the binary (the tests use both).
set -euo pipefail
cd "$(dirname "$0")/.."
[ "${CAVG_SKIP_SETUP:-0}" = 1 ] || tools/setup.sh
cavg="${CAVG_BIN:-build/cavg}"
out="${1:-runs/ring-main-$(date +%Y%m%d-%H%M%S)}"
shift || true
"$cavg" train --config experiments/main.yaml --out "$out" "$@"
# The IDM baseline on the same evaluation seed (first eval episode), for the velocity picture.
"$cavg" simulate --config "$out/config.yaml" --out "$out/idm" --episodes 1
echo "results: $out (metrics.csv, checkpoints/, eval/summary.json, eval/spacetime.csv, idm/)"
echo "pictures:"
tools/plot_main.py --run "$out" --idm "$out/idm" --out "$out/plots"
