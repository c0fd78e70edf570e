#!/usr/bin/env bash
# docs/benchmarks.md "What each scene pays for": every built-in scene captured at 640×360 for N
# frames (validation off), its live and culled passes, transient bytes (aliased, as planned)
# and the median whole-frame wall time, from stats.json. Not a test: a measurement. The table
# is printed and written into docs/benchmarks.md between the scene-cost markers.
# Usage: [WHITEOUT_BIN=PATH] bash ci/scene-cost.sh [FRAMES]
set -euo pipefail
cd "$(dirname "$0")/.."
. ci/env.sh
export WHITEOUT_VALIDATION=0
frames="${1:-16}"
# WHITEOUT_BIN=PATH measures that binary instead of building the release one.
bin="${WHITEOUT_BIN:-$CARGO_TARGET_DIR/release/whiteout}"
[ -n "${WHITEOUT_BIN:-}" ] || cargo build -q --release -p whiteout
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
table="$out/table.md"
{
  echo "| scene | live passes | culled passes | transient bytes (aliased) | frame wall ms (median, p90) |"
  echo "|---|---|---|---|---|"
} >"$table"
for toml in demo/scenes/*.toml; do
  scene=$(basename "$toml" .toml)
  "$bin" capture --scene "$scene" --out "$out/$scene" --frames "$frames" 2>/dev/null
  python3 - "$out/$scene/stats.json" >>"$table" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
culled = ", ".join(s["culled_passes"]) or "none"
f = s["frame_wall_ms"]
print(f"| {s['scene']} | {len(s['passes'])} | {len(s['culled_passes'])} ({culled}) | {s['transient_bytes']['aliased']:,} | {f['median']:.1f}, {f['p90']:.1f} |")
PY
done
device=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['device'])" "$out/whiteout/stats.json")
{
  echo "Written by \`bash ci/scene-cost.sh $frames\` on $(date -u +%Y-%m-%d): 640×360, $frames frames a scene, validation off, on $(nproc) CPU cores."
  echo
  cat "$table"
  echo
  echo "Device: $device"
} >"$out/section.md"
cat "$out/section.md"
python3 ci/splice-doc.py docs/benchmarks.md scene-cost "$out/section.md"
