#!/usr/bin/env bash
# The probe of issue 27, replayed: every case of its list (R1-R16) as a user or a script would run
# it. Each case states the exit code it must give and a pattern its first line of stderr must
# match; a refused command that was pointed at a run directory must leave that directory's files
# byte-identical (the lock file aside). Prints the table "case | exit | first line of stderr";
# exits 1 when any case differs.
#
# usage: tests/probe/probe.sh CAVG SOURCE_DIR
set -u
B=$(readlink -f "$1")
SRC=$(readlink -f "$2")
W=$(mktemp -d "${TMPDIR:-/tmp}/cavg-probe-XXXXXX")
trap 'rm -rf "$W"' EXIT
cd "$W" || exit 1
export SUMO_HOME=${SUMO_HOME:-/usr/share/sumo}
SMOKE=$SRC/experiments/smoke.yaml
fails=0
rows=()

# Every file under $1 with its hash, every directory by name; the lock file left out.
snap() {
  (cd "$1" && find . -name .cavg.lock -prune -o -print | LC_ALL=C sort | while read -r f; do
    if [ -f "$f" ]; then sha256sum "$f"; else echo "dir $f"; fi
  done)
}

# check NAME WANT_RC PATTERN DIR COMMAND...: DIR ("" = none) must be unchanged by the command.
check() {
  local name=$1 want=$2 pat=$3 dir=$4
  shift 4
  local before="" after="" rc first why=""
  [ -n "$dir" ] && before=$(snap "$dir")
  local t0=$SECONDS
  timeout 120 "$@" >"$W/out.txt" 2>"$W/err.txt" </dev/null
  rc=$?
  first=$(head -n1 "$W/err.txt" | tr -d '\r')
  [ "$rc" = "$want" ] || why="exit $rc, want $want"
  [ -z "$why" ] && ! grep -qE -- "$pat" <<<"$first" && why="first stderr line does not match /$pat/"
  if [ -z "$why" ] && [ -n "$dir" ]; then
    after=$(snap "$dir")
    [ "$before" = "$after" ] || why="$dir changed: $(diff <(echo "$before") <(echo "$after") | head -3 | tr '\n' ' ')"
  fi
  LAST_S=$((SECONDS - t0))
  rows+=("| $name | $rc | ${first//|/\\|} |")
  if [ -n "$why" ]; then
    echo "FAIL $name: $why" >&2
    fails=$((fails + 1))
  fi
}

# A case whose check is not a command's exit code (NAME, ok-or-not, what).
verdict() {
  rows+=("| $1 | - | $3 |")
  if [ "$2" != ok ]; then
    echo "FAIL $1: $3" >&2
    fails=$((fails + 1))
  fi
}

# --- setup: two training runs and an IDM run ---------------------------------------------------
"$B" train --config "$SMOKE" --out r >setup.log 2>&1 || { echo "setup: train r failed" >&2; exit 1; }
"$B" train --config "$SMOKE" --out b --set seed=2 >>setup.log 2>&1 || exit 1
"$B" simulate --config "$SMOKE" --out s --episodes 1 >>setup.log 2>&1 || exit 1

# --- R1: results cannot land inside another run's entries -------------------------------------
check R1.simulate_into_run_eval 2 "is inside .*/r/eval/, an entry of the run" r \
  "$B" simulate --config "$SMOKE" --out r/eval
check R1.eval_into_own_eval 2 "is inside .*/r/eval/" r "$B" eval --run r --out r/eval
check R1.eval_other_run_into_eval 2 "is inside .*/r/eval/" r "$B" eval --run b --out r/eval
check R1.eval_into_run_itself 2 "is the evaluated run itself" r "$B" eval --run r --out r
check R1.simulate_into_checkpoints 2 "is inside .*/r/checkpoints/" r \
  "$B" simulate --config "$SMOKE" --out r/checkpoints
check R1.simulate_into_network 2 "is inside .*/r/network/" r \
  "$B" simulate --config "$SMOKE" --out r/network
check R1.simulate_into_run 2 "is a training run directory" r "$B" simulate --config "$SMOKE" --out r
check R1.dry_run_into_run_eval 2 "is inside .*/r/eval/" r \
  "$B" simulate --config "$SMOKE" --out r/eval --dry-run

# --- R3: another run's checkpoint --------------------------------------------------------------
cp -a r a && cp b/checkpoints/latest.ckpt a/checkpoints/latest.ckpt
check R3.resume_foreign_checkpoint 2 "a/checkpoints/latest.ckpt: belongs to run .*not to this run" a \
  "$B" train --resume a
check R3.eval_foreign_checkpoint 2 "a/checkpoints/latest.ckpt: belongs to run" a "$B" eval --run a --out ea
check R3.dry_run_foreign_checkpoint 2 "belongs to run" a "$B" train --resume a --dry-run

# --- R4: an edited config.yaml -----------------------------------------------------------------
for edit in "s/^seed: 1$/seed: 2/" "s/^  lr: .*/  lr: 0.5/" "s/^    length_m: .*/    length_m: 240.0/"; do
  rm -rf c && cp -a r c && sed -i "$edit" c/config.yaml
  cmp -s r/config.yaml c/config.yaml && { verdict "R4.edit '$edit'" bad "the edit changed nothing"; continue; }
  check "R4.resume_edited ($edit)" 2 "c/config.yaml: edited since the run wrote it .*c/run.json records" c \
    "$B" train --resume c --set train.episodes=4
done
check R4.eval_edited 2 "c/config.yaml: edited since the run wrote it" c "$B" eval --run c --out ec
check R4.resume_set_lr 2 "key 'train.lr': cannot change on --resume" r "$B" train --resume r --set train.lr=0.5

# --- R5: suites that cannot mislabel -----------------------------------------------------------
suite() { printf 'scenarios: {ring: %s}\nmethods: [idm, marl_cavg]\nseeds: 1\n%b' "$SMOKE" "$1" >"$2"; }
suite 'sweep: {key: method.name, values: [ppo, mappo]}\n' s1.yaml
check R5.sweep_key_method 2 "key 'sweep.key': 'method.name' is set by the sweep itself" "" \
  "$B" sweep --config s1.yaml --out sw1
suite 'sweep: {key: seed, values: [1, 2]}\n' s2.yaml
check R5.sweep_key_seed 2 "key 'sweep.key': 'seed' is set by the sweep itself" "" "$B" sweep --config s2.yaml --out sw2
suite 'sweep: {key: env.target_speed_mps, values: [8.0, 8.00, 8]}\n' s3.yaml
check R5.duplicate_values 2 "key 'sweep.values': '8.0' and '8.00' are the same value" "" \
  "$B" sweep --config s3.yaml --out sw3
suite 'eval: {key: train.lr, values: [0.1, 0.2]}\n' s4.yaml
check R5.inert_eval_key 2 "key 'eval.key': 'train.lr' has no effect on an evaluation" "" \
  "$B" sweep --config s4.yaml --out sw4
suite 'set: {seed: 3}\n' s5.yaml
check R5.set_seed 2 "key 'set.seed': 'seed' is set by the sweep itself" "" "$B" sweep --config s5.yaml --out sw5
printf 'scenarios: {ring: %s}\nmethods: [idm]\nseeds: 1.5\n' "$SMOKE" >s6.yaml
check R16.seeds_fraction 2 "key 'seeds': expected a count" "" "$B" sweep --config s6.yaml --out sw6
suite 'sweep: {key: env.horizon, values: [100, 0]}\n' s7.yaml
check R5.bad_value_named 2 "s7.yaml: key 'sweep.values': value '0'" "" "$B" sweep --config s7.yaml --out sw7

# --- R6, R7, R11, R12 and repeated --set: one spelling per key --------------------------------
printf 'scenario: {name: ring}\nenv.horizon: 120\nenv: {horizon: 100}\n' >dup.yaml
check R6.dotted_and_nested 2 "dup.yaml:3: key 'env.horizon': duplicate key" "" \
  "$B" simulate --config dup.yaml --out x6
: >empty.yaml
check R7.empty 2 "empty.yaml: empty config" "" "$B" simulate --config empty.yaml --out x7
printf '# comments\n# only\n' >comments.yaml
check R7.comments_only_dry_run 2 "comments.yaml: empty config" "" \
  "$B" simulate --config comments.yaml --out x7 --dry-run
printf 'scenario: {name: ring}\nenv: {horizon: "100"}\n' >q1.yaml
check R11.quoted_number 2 "q1.yaml:2: key 'env.horizon': a quoted int" "" "$B" simulate --config q1.yaml --out x11 --dry-run
printf 'scenario: {name: ring}\nenv: {horizon: !!str 100}\n' >q2.yaml
check R11.str_tag 2 "key 'env.horizon': a !!str-tagged int" "" "$B" simulate --config q2.yaml --out x11 --dry-run
printf 'scenario: {name: ring}\nenv: {horizon: !python/object 100}\n' >q3.yaml
check R11.foreign_tag 2 "explicit YAML tag '!python/object'" "" "$B" simulate --config q3.yaml --out x11 --dry-run
printf 'scenario: {name: ring}\nsumo: {netconvert: "netconvert\\0"}\n' >nul.yaml
check R12.nul_in_string 2 "key 'sumo.netconvert': a control character \(0x00\)" "" \
  "$B" simulate --config nul.yaml --out x12 --dry-run
check R11.repeated_set 2 "--set: key 'seed': given twice" "" \
  "$B" simulate --config "$SMOKE" --out x11 --dry-run --set seed=2 --set seed=3

# --- R9: dry runs that tell the truth -----------------------------------------------------------
check R9.dry_run_proc 2 "--out /proc/cavg-x: cannot create a directory in /proc" "" \
  "$B" simulate --config "$SMOKE" --out /proc/cavg-x --dry-run
check R9.real_run_proc 2 "--out /proc/cavg-x: cannot create the directory" "" \
  "$B" simulate --config "$SMOKE" --out /proc/cavg-x
check R9.train_dry_run_proc 2 "--out /proc/cavg-x: cannot create a directory in /proc" "" \
  "$B" train --config "$SMOKE" --out /proc/cavg-x --dry-run
mkdir ro && chmod 555 ro
if [ "$(id -u)" != 0 ]; then
  check R9.dry_run_read_only 2 "cannot create a directory in .*ro: Permission denied" "" \
    "$B" simulate --config "$SMOKE" --out ro/x --dry-run
fi

# --- R13: --episodes 0 --------------------------------------------------------------------------
check R13.eval_episodes_0 2 "--episodes: must be at least 1" r "$B" eval --run r --out e13 --episodes 0
check R13.simulate_episodes_0 2 "--episodes: must be at least 1" "" \
  "$B" simulate --config "$SMOKE" --out x13 --episodes 0

# --- R15, R16: paths and errno text ------------------------------------------------------------
cp -a r d && rm d/checkpoints/latest.ckpt && mkdir d/checkpoints/latest.ckpt
check R16.checkpoint_is_directory 2 "d/checkpoints/latest.ckpt'?: is a directory" d "$B" eval --run d --out ed
mkdir -p nodir && chmod 000 nodir
if [ "$(id -u)" != 0 ]; then
  check R15.unreadable_config 2 "nodir/c.yaml: cannot read the config file: Permission denied" "" \
    "$B" simulate --config nodir/c.yaml --out x15
fi
chmod 755 nodir

# --- R14: the netconvert timeout kills its process group --------------------------------------
cat >slow_netconvert <<'EOS'
#!/bin/sh
sleep 300 &
echo $! > "$PROBE_GRANDCHILD"
sleep 300
EOS
chmod +x slow_netconvert
export PROBE_GRANDCHILD=$W/grandchild.pid
check R14.netconvert_timeout 1 "did not finish within 1 s .*and was stopped" "" "$B" simulate --config "$SMOKE" --out x14 \
  --set sumo.netconvert="$W/slow_netconvert" --set sumo.netconvert_timeout_s=1
# Alive: a state other than Z (a killed child of a reparented process may linger as a zombie).
alive() { local st; st=$(ps -o stat= -p "$1" 2>/dev/null); [ -n "$st" ] && [ "${st#Z}" = "$st" ]; }
for _ in 1 2 3 4 5 6 7 8 9 10; do
  [ -s "$PROBE_GRANDCHILD" ] && alive "$(cat "$PROBE_GRANDCHILD")" || break
  sleep 0.2
done
if [ -s "$PROBE_GRANDCHILD" ] && alive "$(cat "$PROBE_GRANDCHILD")"; then
  kill "$(cat "$PROBE_GRANDCHILD")"
  verdict R14.grandchild_killed bad "netconvert's child outlived the timeout"
else
  verdict R14.grandchild_killed ok "netconvert's child was killed with it"
fi

# --- R2: replay without a display --------------------------------------------------------------
check R2.replay_no_display 1 "cavg replay: error: cannot open the X display DISPLAY=:77" "" \
  env DISPLAY=:77 "$B" replay --run r --episodes 1
if [ "$LAST_S" -le 10 ]; then verdict R2.replay_within_10s ok "${LAST_S} s"
else verdict R2.replay_within_10s bad "${LAST_S} s"; fi

# --- sweeps re-validate; reports read honestly --------------------------------------------------
suite 'eval: {key: env.target_speed_mps, values: [5, 6]}\n' ok.yaml
"$B" sweep --config ok.yaml --out sw --jobs 2 >>setup.log 2>&1 || { echo "setup: sweep failed" >&2; exit 1; }
cp -a sw swt && cp swt/ring__idm__s1/summary.json swt/ring__marl_cavg__s1/eval/summary.json
check R1.sweep_replaced_summary 1 "CORRUPT ring__marl_cavg__s1 .*holds results of method 'idm'" \
  swt/ring__marl_cavg__s1 "$B" sweep --config ok.yaml --out swt
grep -q 'ring__marl_cavg__s1,.*,failed,.*corrupt' swt/index.csv &&
  verdict R1.sweep_index_corrupt ok "index.csv: failed, corrupt" ||
  verdict R1.sweep_index_corrupt bad "index.csv does not report the run as corrupt"
cp -a sw swe && sed -i 's/"return_mean": [-0-9.e]*/"return_mean": 5/' swe/ring__marl_cavg__s1/eval_5/summary.json
check R1.sweep_edited_eval 1 "CORRUPT ring__marl_cavg__s1 .*eval_5/summary.json: edited or replaced" \
  swe/ring__marl_cavg__s1 "$B" sweep --config ok.yaml --out swe
mkdir -p sw/.outcomes && : >sw/.outcomes/ring__idm__s1.999999999.partial
check R15.stale_partial 0 "sweep ok: 2 runs, 2 already complete" sw/ring__idm__s1 "$B" sweep --config ok.yaml --out sw
[ -e sw/.outcomes/ring__idm__s1.999999999.partial ] &&
  verdict R15.stale_partial_removed bad "the stale .partial outcome file is still there" ||
  verdict R15.stale_partial_removed ok "the stale .partial outcome file is removed"

cp -a sw swd && sed -n 3p swd/index.csv >>swd/index.csv
check R10.duplicated_index_row 2 "swd/index.csv:4: run ring__marl_cavg__s1 appears twice" swd \
  "$B" report --sweep swd --out repd
cp -a sw swm && sed -i 's/"return_mean": \([-0-9.e]*\)/"return_mean": "\1"/' swm/ring__idm__s1/summary.json
check R10.mistyped_field 2 "run ring__idm__s1: .*field 'return_mean' missing or not a number" swm \
  "$B" report --sweep swm --out repm
cp -a sw swn && sed -i '/"collisions"/d' swn/ring__idm__s1/summary.json
check R10.missing_field 2 "field 'collisions' missing or not a number" swn "$B" report --sweep swn --out repn
cp -a sw swr && sed -i '$d' swr/ring__marl_cavg__s1/metrics.csv
check R10.truncated_metrics 2 "metrics.csv: 2 rows, but run ring__marl_cavg__s1 recorded 3 updates" swr \
  "$B" report --sweep swr --out repr
cp -a sw sws && head -c -100 sw/ring__idm__s1/spacetime.csv >sws/ring__idm__s1/spacetime.csv
check R10.truncated_spacetime 2 "spacetime.csv: its last line is cut" sws "$B" report --sweep sws --out reps
for d in repd repm repn repr reps; do
  [ -e "$d/tables.md" ] && verdict "R10.no_tables_$d" bad "a failed report left $d/tables.md"
done
verdict R10.failed_reports_leave_no_tables ok "no tables.md in repd repm repn repr reps"
check R10.report_ok 0 "" "" "$B" report --sweep sw --out rep
grep -q '| marl_cavg | 1 |' rep/tables.md && verdict R10.n_counts_seeds_read ok "n = 1 per method" ||
  verdict R10.n_counts_seeds_read bad "tables.md does not show n = 1"

echo "| case | exit | first line of stderr |"
echo "|---|---|---|"
printf '%s\n' "${rows[@]}"
echo "probe: ${#rows[@]} cases, $fails failed"
[ "$fails" = 0 ]
