#!/usr/bin/env bash
# Installs the build and run dependencies from Debian 12's archive and builds build/cavg.
# Usage: tools/setup.sh [--no-build]   (needs root or sudo for apt-get)
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config
  sumo sumo-tools                 # SUMO 1.15: sumo, netconvert, libsumo (libsumocpp.so + headers)
  libeigen3-dev libyaml-cpp-dev libspdlog-dev libgtest-dev
  libcli11-dev                    # the command line's flag parser (header-only)
  nlohmann-json3-dev libpugixml-dev  # JSON reader, the .net.xml reader of the network layout
  python3 python3-matplotlib      # plots of `cavg report` (tools/plot_report.py)
  python3-pyflakes                # the ctest code.pyflakes over the Python sources
  python3-venv python3-setuptools python3-wheel python3-pip  # `pip install .` of the module (offline)
  libopenmpi-dev openmpi-bin      # optional MPI data-parallel training (`mpirun -np K cavg train`)
  pybind11-dev python3-dev python3-numpy  # the Python module `cavg` (build/python)
  xvfb xauth                      # `cavg replay` in sumo-gui headless (xvfb-run), the gui tests
  slurm-wlm munge procps          # `cavg sweep --slurm` (job arrays); tools/slurm_local.sh, the slurm test
  universal-ctags                 # tools/code_size.py (the size limits of the sources; ctest code.size)
  libxsmm-dev                     # optional GEMM backend nn.backend: xsmm (JIT kernels, docs/performance.md)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

if [ "${1:-}" != "--no-build" ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release ${CAVG_CMAKE_ARGS:-}
  cmake --build build -j "$(nproc)"
fi
