#!/usr/bin/env bash
# Install, build and run every test (ctest runs each test in its own process: libsumo allows one
# simulation per process), then the same suite built with ASan+UBSan in build-asan (without the
# MPI tests: Open MPI's own allocations are not ASan-clean, nor the gui, python, plots and slurm
# tests, which run the same binaries as the plain pass). Usage: tools/test.sh [extra ctest
# options]; CAVG_NO_SANITIZE=1 skips the sanitizer pass.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
export SUMO_HOME="${SUMO_HOME:-/usr/share/sumo}"
# A one-node SLURM on localhost for the SLURM sweep test, which must run (not skip).
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
$SUDO tools/slurm_local.sh start
export CAVG_REQUIRE_SLURM=1
# The sumo-gui replay test (xvfb-run), the Python module's tests and the SLURM test must be part
# of the run.
for label in gui python slurm; do
  ctest --test-dir build -N -L "$label" | grep -q "Total Tests: [1-9]" ||
    { echo "tools/test.sh: no '$label' tests registered (see cmake's 'cavg:' lines)" >&2; exit 1; }
done
ctest --test-dir build --output-on-failure -j "$(nproc)" "$@"

if [ "${CAVG_NO_SANITIZE:-0}" != 1 ]; then
  start=$(date +%s)
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCAVG_SANITIZE=ON \
    -DCAVG_PYTHON_MODULE=OFF \
    ${CAVG_CMAKE_ARGS:-}
  cmake --build build-asan -j "$(nproc)"
  # Leaks are checked, except those of SUMO's XML reader (tools/lsan.supp).
  ASAN_OPTIONS="detect_leaks=1:halt_on_error=1" LSAN_OPTIONS="suppressions=$PWD/tools/lsan.supp" \
    UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
    ctest --test-dir build-asan --output-on-failure -j "$(nproc)" -LE "mpi|gui|python|plots|slurm" "$@"
  echo "sanitizer build and tests: $(( $(date +%s) - start )) s"
fi
