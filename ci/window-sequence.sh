#!/usr/bin/env bash
# The window under a window manager, driven from outside as a user would: three resizes,
# minimize and restore, then 20 rapid resizes, then Escape. Run inside an X server (the test
# starts it with xvfb-run). Writes the run's stats to $2 and prints how many size changes it
# asked for on stdout.
# Usage: bash ci/window-sequence.sh WHITEOUT_BINARY STATS_JSON
set -euo pipefail
bin="$1"
stats="$2"
openbox --sm-disable >/dev/null 2>&1 &
wm=$!
trap 'kill "$wm" 2>/dev/null || true' EXIT
sleep 1
"$bin" run --scene smoke --width 320 --height 200 --stats "$stats" >&2 &
app=$!
win=$(xdotool search --sync --onlyvisible --name "Whiteout" | head -n1)
sleep 2
changes=0
for size in "400 300" "480 260" "320 200"; do
  # shellcheck disable=SC2086
  xdotool windowsize "$win" $size
  changes=$((changes + 1))
  sleep 0.7
done
xdotool windowminimize "$win"
sleep 3
xdotool windowactivate "$win" 2>/dev/null || xdotool windowmap "$win"
sleep 1.5
for i in $(seq 1 20); do
  xdotool windowsize "$win" $((300 + 9 * i)) $((180 + 6 * i))
  changes=$((changes + 1))
  sleep 0.05
done
sleep 1.5
xdotool windowactivate --sync "$win" key Escape 2>/dev/null || xdotool key --window "$win" Escape
wait "$app"
echo "$changes"
