#!/usr/bin/env bash
# Regenerates the committed SUMO files of the nine paper variants from experiments/<variant>.yaml:
#   networks/<variant>/  <name>.nod.xml, .edg.xml, [.con.xml,] .net.xml   (netconvert output)
#   sumo_cfg/<variant>/  <name>.rou.xml, <name>.sumocfg                    (net-file is relative)
# It builds the scenario test binary and runs its file writer (the same library code path,
# cavg::scenario::write_variant, that the test Regeneration.CommittedFilesMatchLibraryOutput checks).
# Usage: tools/regen_networks.sh [build-dir]   (default: build)
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$src/build}"
cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" --target test_scenario -j2
CAVG_REGEN_ROOT="$src" "$build/test_scenario" --gtest_also_run_disabled_tests \
  --gtest_filter=Regeneration.DISABLED_WriteCommittedFiles
"$build/test_scenario" --gtest_filter='Regeneration.*'
echo "regenerated networks/ and sumo_cfg/ for the nine variants (netconvert $(netconvert --version | head -1 | awk '{print $NF}'))"
