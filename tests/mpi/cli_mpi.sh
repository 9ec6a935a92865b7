#!/usr/bin/env bash
# `cavg train` under mpirun end to end (ctest mpi.cli_np2): a 2-rank run writes one run directory
# (rank 0's files, rank 1's network in network/rank1), its metrics are finite and count both ranks,
# two 2-rank runs give the same metrics, and `mpirun -np 1` gives the metrics of the plain run
# (timing columns wall_s and env_steps_per_s aside). An off-policy method (maddpg) trains under 2
# ranks too, with gradient steps on both.
# Usage: cli_mpi.sh CAVG_BINARY SOURCE_DIR MPIEXEC_AND_NP_FLAG [EXTRA_MPIEXEC_FLAGS]
set -euo pipefail
cavg=$1
src=$2
read -r -a mpiexec <<<"$3"
read -r -a flags <<<"${4:-}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cfg="$src/experiments/smoke.yaml"
fail() { echo "FAIL: $*" >&2; exit 1; }
# metrics.csv without the timing columns (4 = wall_s, last = env_steps_per_s)
strip() { awk -F, -v OFS=, '{ $4 = ""; $NF = ""; print }' "$1/metrics.csv"; }

"${mpiexec[@]}" 2 "${flags[@]}" "$cavg" train --config "$cfg" --out "$work/a" >"$work/a.log" 2>&1 ||
  { cat "$work/a.log"; fail "2-rank train exited $?"; }
"${mpiexec[@]}" 2 "${flags[@]}" "$cavg" train --config "$cfg" --out "$work/b" >"$work/b.log" 2>&1 ||
  fail "second 2-rank train"
"${mpiexec[@]}" 1 "${flags[@]}" "$cavg" train --config "$cfg" --out "$work/one" >/dev/null 2>&1 ||
  fail "1-rank train"
"$cavg" train --config "$cfg" --out "$work/plain" >/dev/null 2>&1 || fail "plain train"

for f in config.yaml metrics.csv seeds.csv sumo.txt checkpoints/latest.ckpt eval/summary.json \
  network/ring_L230 network/rank1/ring_L230; do
  [ -e "$work/a/$f" ] || fail "missing $f"
done
[ "$(grep -c 'trained 3 updates (6 episodes, 600 env steps)' "$work/a.log")" = 1 ] ||
  fail "rank 0 should report 6 episodes once: $(cat "$work/a.log")"
# 3 updates; episodes and env_steps count both ranks; every value finite.
awk -F, 'NR > 1 { if ($2 != 2 * (NR - 1) || $3 != 200 * (NR - 1)) exit 1;
                  for (i = 1; i <= NF; i++) if ($i !~ /^-?[0-9.e+-]+$/) exit 1; n++ }
         END { exit n != 3 }' "$work/a/metrics.csv" || fail "metrics.csv: $(cat "$work/a/metrics.csv")"
[ "$(tail -n +2 "$work/a/seeds.csv" | cut -d, -f4 | sort -u | wc -l)" = 6 ] || fail "seeds not distinct"
[ "$(strip "$work/a")" = "$(strip "$work/b")" ] || fail "2-rank runs differ"
[ "$(strip "$work/one")" = "$(strip "$work/plain")" ] || fail "-np 1 differs from the plain run"
[ "$(strip "$work/a")" != "$(strip "$work/plain")" ] || fail "2-rank run equals the 1-rank run"
cmp -s "$work/one/seeds.csv" "$work/plain/seeds.csv" || fail "-np 1 seeds differ"
# maddpg under 2 ranks on SUMO: lockstep episodes, gradient steps once the warm start is over.
"${mpiexec[@]}" 2 "${flags[@]}" "$cavg" train --config "$cfg" --out "$work/m" \
  --set method.name=maddpg --set train.warm_start_steps=50 --set train.batch_size=64 \
  --set train.update_every_steps=4 >"$work/m.log" 2>&1 || { cat "$work/m.log"; fail "2-rank maddpg"; }
[ "$(grep -c 'trained 3 updates (6 episodes, 600 env steps)' "$work/m.log")" = 1 ] ||
  fail "maddpg should report 6 episodes once: $(cat "$work/m.log")"
[ -e "$work/m/eval/summary.json" ] || fail "maddpg: missing eval/summary.json"
awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "grad_steps") g = i; next }
         { for (i = 1; i <= NF; i++) if ($i !~ /^-?[0-9.e+-]+$/) exit 1; steps += $g; n++ }
         END { exit !(n == 3 && g > 0 && steps > 0) }' "$work/m/metrics.csv" ||
  fail "maddpg metrics.csv: $(cat "$work/m/metrics.csv")"
echo "cli_mpi: ok"
