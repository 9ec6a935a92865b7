#!/usr/bin/env bash
# Install, build and run every test (ctest runs each test in its own process: libsumo allows one
# simulation per process). Usage: tools/test.sh [extra ctest options]
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
export SUMO_HOME="${SUMO_HOME:-/usr/share/sumo}"
# The sumo-gui replay test (xvfb-run) and the Python module's tests must be part of the run.
for label in gui python; do
  ctest --test-dir build -N -L "$label" | grep -q "Total Tests: [1-9]" ||
    { echo "tools/test.sh: no '$label' tests registered (see cmake's 'cavg:' lines)" >&2; exit 1; }
done
ctest --test-dir build --output-on-failure -j "$(nproc)" "$@"
