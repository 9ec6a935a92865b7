#!/usr/bin/env bash
# gui.replay_screenshot: `cavg replay` in a real sumo-gui under xvfb-run, for the IDM baseline and
# for a freshly trained ring policy with automation switched on part way; every screenshot must be
# written, and the last one of each run must be non-blank and show the CAV red and the human blue.
# Usage: replay_screenshot.sh CAVG_BINARY SOURCE_DIR XVFB_RUN PYTHON3
set -euo pipefail
cavg="$1" src="$2" xvfb="$3" py="$4"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
export SUMO_HOME="${SUMO_HOME:-/usr/share/sumo}"
xrun() { "$xvfb" -a -s "-screen 0 1280x1024x24" "$@"; }
short=(--set env.warmup_steps=100 --set env.horizon=40)

"$py" "$src/tests/gui/png_colors.py" --selftest

# 1. The IDM baseline of ring-v2 (17 CAVs, 5 humans): screenshots at steps 0, 20, 40.
xrun "$cavg" replay --config "$src/experiments/ring-v2.yaml" "${short[@]}" --window 800x600 \
  --screenshot-every 20 --screenshot-dir "$tmp/idm" --out "$tmp/work-idm" | tee "$tmp/idm.log"
grep -q "^replay (idm): 1 episode(s)" "$tmp/idm.log"
n=$(ls "$tmp/idm"/*.png | wc -l)
[ "$n" -eq 3 ] || { echo "expected 3 screenshots, got $n"; exit 1; }
"$py" "$src/tests/gui/png_colors.py" "$tmp/idm/ep0_step00040.png"

# 2. A trained ring-v0 policy (1 short training episode), automation on 2 s after the warm-up.
"$cavg" train --config "$src/experiments/ring-v0.yaml" --out "$tmp/run" "${short[@]}" \
  --set train.episodes=1 --set eval.episodes=1 > "$tmp/train.log" 2>&1 || { cat "$tmp/train.log"; exit 1; }
xrun "$cavg" replay --run "$tmp/run" --set eval.automation_on_s=2 --window 800x600 \
  --screenshot-every 40 --screenshot-dir "$tmp/policy" --out "$tmp/work-policy" | tee "$tmp/policy.log"
grep -q "^replay (marl_cavg): 1 episode(s)" "$tmp/policy.log"
grep -q "screenshots: 2 of 2 written" "$tmp/policy.log"
"$py" "$src/tests/gui/png_colors.py" "$tmp/policy/ep0_step00040.png"
# The replay over TraCI is the evaluation: same seed, same switch time, same metrics as cavg eval.
metrics() { grep -o "velocity [0-9.-]* m/s, |accel| [0-9.-]* m/s^2, return [0-9.-]*" "$1"; }
"$cavg" eval --run "$tmp/run" --out "$tmp/eval" --set eval.automation_on_s=2 --episodes 1 > "$tmp/eval.log"
"$cavg" eval --run "$tmp/run" --out "$tmp/eval0" --episodes 1 > "$tmp/eval0.log"
[ -n "$(metrics "$tmp/eval.log")" ] && [ "$(metrics "$tmp/policy.log")" = "$(metrics "$tmp/eval.log")" ] ||
  { echo "replay differs from cavg eval: $(metrics "$tmp/policy.log") vs $(metrics "$tmp/eval.log")"; exit 1; }
[ "$(metrics "$tmp/eval0.log")" != "$(metrics "$tmp/eval.log")" ] ||
  { echo "eval.automation_on_s=2 made no difference"; exit 1; }

# 3. Bad input: one line naming what is wrong, exit code 2.
set +e
err="$("$cavg" replay --config "$src/experiments/ring-v2.yaml" --screenshot-every 5 2>&1)"; rc=$?
set -e
[ "$rc" -eq 2 ] || { echo "expected exit 2, got $rc: $err"; exit 1; }
[ "$err" = "cavg replay: error: --screenshot-every needs --screenshot-dir D" ] || { echo "unexpected: $err"; exit 1; }
set +e
err="$(env -u DISPLAY "$cavg" replay --config "$src/experiments/ring-v2.yaml" 2>&1)"; rc=$?
set -e
[ "$rc" -eq 2 ] && [[ "$err" == *"no X display (DISPLAY is unset)"* ]] ||
  { echo "no display: expected exit 2 naming DISPLAY, got $rc: $err"; exit 1; }
echo "gui.replay_screenshot: ok"
