#!/usr/bin/env bash
# Whole-process time of `whiteout run --scene whiteout` for N frames at 1280×720, with one and
# with two frames in flight, alternating, in one run of this script (docs/benchmarks.md
# "Frames in flight"). Not a test: a measurement. Validation is off; the window is an Xvfb one.
# The table is printed and written into docs/benchmarks.md between the frames-in-flight markers.
# Usage: [WHITEOUT_BIN=PATH] bash ci/frames-in-flight.sh [FRAMES] [REPEATS]
set -euo pipefail
cd "$(dirname "$0")/.."
. ci/env.sh
export WHITEOUT_VALIDATION=0
frames="${1:-120}"
repeats="${2:-3}"
# WHITEOUT_BIN=PATH measures that binary instead of building the release one.
bin="${WHITEOUT_BIN:-$CARGO_TARGET_DIR/release/whiteout}"
[ -n "${WHITEOUT_BIN:-}" ] || cargo build -q --release -p whiteout
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$bin" capture --scene smoke --out "$out/device" --width 64 --height 64 2>/dev/null
device=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['device'])" "$out/device/stats.json")
: >"$out/runs.csv"
for r in $(seq 1 "$repeats"); do
  for n in 1 2; do
    start=$(date +%s.%N)
    xvfb-run -a -s '-screen 0 1400x900x24' "$bin" run --scene whiteout --width 1280 --height 720 \
      --frames "$frames" --frames-in-flight "$n" 2>/dev/null
    end=$(date +%s.%N)
    awk -v n="$n" -v r="$r" -v a="$start" -v b="$end" 'BEGIN { printf "%s,%s,%.2f\n", n, r, b - a }' | tee -a "$out/runs.csv"
  done
done
python3 - "$out/runs.csv" "$frames" "$repeats" "$device" "$(nproc)" "$(date -u +%Y-%m-%d)" >"$out/section.md" <<'PY'
import statistics, sys
path, frames, repeats, device, cores, day = sys.argv[1:]
runs = {}
for line in open(path):
    n, _, s = line.strip().split(",")
    runs.setdefault(n, []).append(float(s))
print(f"Written by `bash ci/frames-in-flight.sh {frames} {repeats}` on {day}: release build, validation off, Xvfb window, on {cores} CPU cores; device: {device}.")
print()
print("| frames in flight | " + " | ".join(f"run {i + 1}" for i in range(int(repeats))) + " | median |")
print("|---|" + "---|" * int(repeats) + "---|")
for n in sorted(runs):
    m = statistics.median(runs[n])
    print(f"| {n} | " + " | ".join(f"{s:.2f} s" for s in runs[n]) + f" | {m:.2f} s ({m / int(frames):.3f} s/frame) |")
a, b = statistics.median(runs["1"]), statistics.median(runs["2"])
print()
print(f"Two in flight against one: {100 * (a - b) / a:+.1f} % of the whole-process time (positive: two are faster).")
PY
cat "$out/section.md"
python3 ci/splice-doc.py docs/benchmarks.md frames-in-flight "$out/section.md"
