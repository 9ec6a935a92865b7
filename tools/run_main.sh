#!/usr/bin/env bash
# The main job: install, build, then train and evaluate MARL-CAVG on the ring with a short default,
# and print where the results went. Usage: tools/run_main.sh [OUT_DIR] [extra cavg train options]
# (default OUT_DIR: runs/ring-main-<date>-<time>, so every invocation makes a new run).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
out="${1:-runs/ring-main-$(date +%Y%m%d-%H%M%S)}"
shift || true
build/cavg train --config experiments/main.yaml --out "$out" "$@"
echo "results: $out (metrics.csv, checkpoints/, eval/summary.json, eval/spacetime.csv)"
