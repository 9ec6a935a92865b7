#!/usr/bin/env bash
# plots.main_job: tools/run_main.sh end to end on a short run (setup skipped): it must print the
# three pictures, each an existing, non-blank PNG, with what it shows.
# Usage: main_job_pictures.sh CAVG_BINARY SOURCE_DIR
set -euo pipefail
cavg="$1" src="$2"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
CAVG_SKIP_SETUP=1 CAVG_BIN="$cavg" "$src/tools/run_main.sh" "$tmp/run" --set train.episodes=2 \
  --set env.warmup_steps=100 --set env.horizon=200 --set eval.episodes=1 > "$tmp/out.log" 2>&1 ||
  { cat "$tmp/out.log"; exit 1; }
cat "$tmp/out.log" | tail -5
for name in spacetime velocity_vs_idm learning_curve; do
  line="$(grep "^$tmp/run/plots/$name.png: " "$tmp/out.log")" || { echo "$name.png not listed"; exit 1; }
  [ -s "$tmp/run/plots/$name.png" ] || { echo "$name.png not written"; exit 1; }
  [ "${#line}" -gt $(( ${#tmp} + 40 )) ] || { echo "$name.png: no description: $line"; exit 1; }
done
grep -q "beside the IDM baseline on the same seed" "$tmp/out.log"
# The baseline ran on the evaluation's first seed.
grep -q '"seed": ' "$tmp/run/idm/summary.json"
/usr/bin/env python3 - "$tmp/run" <<'PY'
import json, sys
run = sys.argv[1]
a = json.load(open(f"{run}/eval/summary.json"))
b = json.load(open(f"{run}/idm/summary.json"))
assert a["seed"] == b["seed"], (a["seed"], b["seed"])
assert b["method"] == "idm", b["method"]
PY
echo "plots.main_job: ok"
