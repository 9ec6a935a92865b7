#!/usr/bin/env bash
# Regenerates the committed SUMO files of the nine paper variants from experiments/<variant>.yaml:
#   networks/<variant>/  <name>.nod.xml, .edg.xml, [.con.xml,] .net.xml   (netconvert output)
#   sumo_cfg/<variant>/  <name>.rou.xml, <name>.sumocfg                    (net-file is relative)
# with `cavg netgen --variant`; the test Regeneration.CommittedFilesMatchLibraryOutput checks that
# the committed files are byte for byte what the library writes.
# Usage: tools/regen_networks.sh [build-dir]   (default: build)
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$src/build}"
[ -x "$build/cavg" ] || { echo "build $build/cavg first (tools/setup.sh)" >&2; exit 2; }
for v in ring-v0 ring-v1 ring-v2 eight-v0 eight-v1 eight-v2 merge-v0 merge-v1 merge-v2; do
  rm -rf "$src/networks/$v" "$src/sumo_cfg/$v"
  "$build/cavg" netgen --config "$src/experiments/$v.yaml" --variant "$v" --out "$src" >/dev/null
done
echo "regenerated networks/ and sumo_cfg/ for the nine variants (netconvert $(netconvert --version | head -1 | awk '{print $NF}'))"
