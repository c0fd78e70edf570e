#!/usr/bin/env bash
# Runs `whiteout bench` (every knob) and `whiteout bench --frame` with validation off and writes
# their bench.md and frame.md into docs/benchmarks.md, between the bench and bench-frame
# markers, so the bench tables there are the command's output, never typed by hand. Not a test:
# a measurement (minutes on llvmpipe). The full CSV, JSON and plot stay in OUT.
# Usage: [WHITEOUT_BIN=PATH] bash ci/bench-docs.sh [RUNS] [OUT]   (RUNS: frames per configuration, default 3)
set -euo pipefail
cd "$(dirname "$0")/.."
. ci/env.sh
export WHITEOUT_VALIDATION=0
runs="${1:-3}"
out="${2:-$(mktemp -d)}"
# WHITEOUT_BIN=PATH measures that binary instead of building the release one.
bin="${WHITEOUT_BIN:-$CARGO_TARGET_DIR/release/whiteout}"
[ -n "${WHITEOUT_BIN:-}" ] || cargo build -q --release -p whiteout
mkdir -p "$out/knobs" "$out/frame"
"$bin" bench --runs "$runs" --out "$out/knobs" 2>"$out/knobs.log"
"$bin" bench --frame --runs "$runs" --out "$out/frame" 2>"$out/frame.log"
day=$(date -u +%Y-%m-%d)
# bench.md and frame.md open with a "# title" line; in the doc it becomes the section's first
# line, in bold, after the command that wrote it.
doc_section() { # COMMAND FILE
  echo "Written by \`$1\` on $day (through \`bash ci/bench-docs.sh $runs\`), validation off, on $(nproc) CPU cores."
  echo
  sed '1s/^# \(.*\)$/**\1**/' "$2"
}
doc_section "whiteout bench --runs $runs" "$out/knobs/bench.md" >"$out/bench-section.md"
doc_section "whiteout bench --frame --runs $runs" "$out/frame/frame.md" >"$out/frame-section.md"
python3 ci/splice-doc.py docs/benchmarks.md bench "$out/bench-section.md"
python3 ci/splice-doc.py docs/benchmarks.md bench-frame "$out/frame-section.md"
echo "bench outputs: $out" >&2
