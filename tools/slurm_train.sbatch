#!/usr/bin/env bash
# Example SLURM job: data-parallel MARL-CAVG training with one MPI rank (one SUMO) per task.
#   sbatch tools/slurm_train.sbatch experiments/ring-v2.yaml runs/ring-v2-mpi [--set key=value ...]
# Resubmitting with the same OUT continues the run from its checkpoint (same task count needed).
# Adapt the partition/account lines to your cluster; cavg must be built with MPI found
# (cmake prints "cavg: MPI data-parallel training ON").
#SBATCH --job-name=cavg-train
#SBATCH --ntasks=8                 # ranks: each collects train.episodes_per_update episodes/update
#SBATCH --cpus-per-task=1          # one core per rank (SUMO and the network are single-threaded)
#SBATCH --mem-per-cpu=1G
#SBATCH --time=04:00:00
#SBATCH --signal=B:TERM@120        # TERM two minutes before the limit: checkpoint and stop
#SBATCH --output=cavg-train-%j.log
##SBATCH --partition=...
##SBATCH --account=...
set -euo pipefail

config=${1:?usage: sbatch tools/slurm_train.sbatch CONFIG OUT [cavg train options]}
out=${2:?usage: sbatch tools/slurm_train.sbatch CONFIG OUT [cavg train options]}
shift 2
cavg=${CAVG:-build/cavg}
export SUMO_HOME=${SUMO_HOME:-/usr/share/sumo}
export OMP_NUM_THREADS=1

if [ -f "$out/checkpoints/latest.ckpt" ]; then
  args=(train --resume "$out" "$@")
else
  args=(train --config "$config" --out "$out" "$@")
fi
# srun starts the ranks (PMIx/PMI2 as configured on the cluster: add --mpi=pmix if needed); the
# job step runs in the background so that this batch shell can pass SLURM's TERM on to it.
srun --kill-on-bad-exit=1 "$cavg" "${args[@]}" &
step=$!
stopping=""
trap 'stopping=1; kill -TERM "$step" 2>/dev/null' TERM
set +e
wait "$step"
rc=$?
[ -n "$stopping" ] && { wait "$step"; rc=$?; }  # the first wait returned on the signal
exit "$rc"  # 143 (TERM) or 130 (INT): stopped after a checkpoint; resubmit to continue
