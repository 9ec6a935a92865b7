#!/usr/bin/env bash
# Install, build and run every test (ctest runs each test in its own process: libsumo allows one
# simulation per process). Usage: tools/test.sh [extra ctest options]
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
export SUMO_HOME="${SUMO_HOME:-/usr/share/sumo}"
ctest --test-dir build --output-on-failure -j "$(nproc)" "$@"
