#!/usr/bin/env bash
# Whole-process time of `whiteout run --scene whiteout` for N frames at 1280×720, with one and
# with two frames in flight, alternating, in one run of this script (README "Two frames in
# flight"). Not a test: a measurement. Validation is off; the window is an Xvfb one.
# Usage: bash ci/frames-in-flight.sh [FRAMES] [REPEATS]
set -euo pipefail
cd "$(dirname "$0")/.."
. ci/env.sh
export WHITEOUT_VALIDATION=0
frames="${1:-120}"
repeats="${2:-3}"
cargo build -q -p whiteout
bin="$CARGO_TARGET_DIR/debug/whiteout"
echo "frames_in_flight,run,seconds,frames"
for r in $(seq 1 "$repeats"); do
  for n in 1 2; do
    start=$(date +%s.%N)
    xvfb-run -a -s '-screen 0 1400x900x24' "$bin" run --scene whiteout --width 1280 --height 720 \
      --frames "$frames" --frames-in-flight "$n" 2>/dev/null
    end=$(date +%s.%N)
    awk -v n="$n" -v r="$r" -v a="$start" -v b="$end" -v f="$frames" 'BEGIN { printf "%s,%s,%.2f,%s\n", n, r, b - a, f }'
  done
done
