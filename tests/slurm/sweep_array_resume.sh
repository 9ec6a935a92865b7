#!/usr/bin/env bash
# A suite goes through a real SLURM as a job array; the array is cancelled after its first run
# completes, and the same `cavg sweep --slurm` command, run again, finishes what is missing:
# every run complete exactly once, the runs finished before the cancel left untouched.
# Usage: sweep_array_resume.sh CAVG SOURCE_DIR
set -euo pipefail
cavg=$1
src=$2
export SUMO_HOME="${SUMO_HOME:-/usr/share/sumo}"

if ! timeout 10 sinfo -h > /dev/null 2>&1; then
  if [ "${CAVG_REQUIRE_SLURM:-0}" = 1 ]; then
    echo "FAIL: no SLURM reachable (sinfo); tools/slurm_local.sh start sets one up" >&2
    exit 1
  fi
  echo "SKIP: no SLURM reachable (sinfo); tools/slurm_local.sh start sets one up"
  exit 77
fi

work=$(mktemp -d)
job=""
cleanup() {
  [ -n "$job" ] && scancel "$job" 2> /dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*" >&2
  exit 1
}

cat > "$work/suite.yaml" << EOF2
name: slurm-resume
scenarios:
  ring:
    config: $src/experiments/ring-v0.yaml
    set: {env.horizon: 300, env.warmup_steps: 10}
methods: [idm, marl_cavg]
seeds: 3
set:
  train.episodes: 2
  eval.episodes: 1
EOF2
out="$work/sweep"
runs=(ring__idm__s1 ring__idm__s2 ring__idm__s3 ring__marl_cavg__s1 ring__marl_cavg__s2
      ring__marl_cavg__s3)
summary_of() { case "$1" in *__idm__*) echo "$out/$1/summary.json" ;; *) echo "$out/$1/eval/summary.json" ;; esac; }

# 1. Submit, one task at a time; cancel the array once a run has completed.
first=$("$cavg" sweep --config "$work/suite.yaml" --out "$out" --slurm --jobs 1)
echo "$first"
job=$(sed -n 's/.*SLURM job array \([0-9]*\).*/\1/p' <<< "$first")
[ -n "$job" ] || fail "no job id in: $first"
grep -q "submitted 6 runs" <<< "$first" || fail "expected 6 runs submitted: $first"
for _ in $(seq 1 600); do
  [ -f "$(summary_of "${runs[0]}")" ] && break
  sleep 0.2
done
[ -f "$(summary_of "${runs[0]}")" ] || fail "the first run did not complete within 120 s"
scancel "$job"
for _ in $(seq 1 300); do
  [ -z "$(squeue -h -j "$job" 2> /dev/null)" ] && break
  sleep 0.2
done
[ -z "$(squeue -h -j "$job" 2> /dev/null)" ] || fail "job $job still queued 60 s after scancel"
job=""

done_before=()
for r in "${runs[@]}"; do [ -f "$(summary_of "$r")" ] && done_before+=("$r"); done
n_before=${#done_before[@]}
echo "complete after the cancel: $n_before of 6"
[ "$n_before" -ge 1 ] && [ "$n_before" -lt 6 ] ||
  fail "expected some but not all runs complete after the cancel, got $n_before"
grep -q ",pending," "$out/index.csv" || fail "index.csv shows no pending run after the cancel"
sums_before=$(cd "$out" && for r in "${done_before[@]}"; do
  md5sum "$r/log.txt" "${r}/$( [ -f "$r/summary.json" ] && echo summary.json || echo eval/summary.json)"
done)

# 2. The same command again, waiting: only the missing runs are submitted.
second=$("$cavg" sweep --config "$work/suite.yaml" --out "$out" --slurm --jobs 2 --wait)
echo "$second"
grep -q "submitted $((6 - n_before)) runs" <<< "$second" ||
  fail "expected $((6 - n_before)) runs submitted on the rerun: $second"
grep -q "6 runs, 6 complete" <<< "$second" || fail "rerun did not complete the suite: $second"

# 3. Every run complete exactly once; the earlier ones untouched.
[ "$(grep -c ',complete,' "$out/index.csv")" = 6 ] || { cat "$out/index.csv"; fail "index.csv: not 6 complete rows"; }
[ "$(tail -n +2 "$out/index.csv" | wc -l)" = 6 ] || fail "index.csv: not 6 rows"
for r in "${runs[@]}"; do
  [ -f "$(summary_of "$r")" ] || fail "$r: no summary"
  starts=$(grep -c '^\$ ' "$out/$r/log.txt")
  [ "$starts" = 1 ] || fail "$r: started $starts times (log.txt), expected once"
done
sums_after=$(cd "$out" && md5sum -c <<< "$sums_before" 2>&1) || fail "a run completed before the cancel was changed: $sums_after"

# 4. A third time: nothing left to submit.
third=$("$cavg" sweep --config "$work/suite.yaml" --out "$out" --slurm)
grep -q "nothing to submit" <<< "$third" || fail "expected nothing to submit: $third"
echo "PASS: $n_before runs before the cancel, $((6 - n_before)) on the rerun, each run once"
