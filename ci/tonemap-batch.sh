#!/usr/bin/env bash
# Wall time of `whiteout tonemap` over Blender's 8 skies in one process, against
# `pfsinexr | pfstmo_reinhard02 | pfsout` over the same 8, alternating, in one run of this script
# (docs/benchmarks.md "Batch tone mapping"). Not a test: a measurement. Validation is off. The
# table is printed and written into docs/benchmarks.md between the tonemap-batch markers.
# Usage: [WHITEOUT_BIN=PATH] bash ci/tonemap-batch.sh [REPEATS]
set -euo pipefail
cd "$(dirname "$0")/.."
. ci/env.sh
export WHITEOUT_VALIDATION=0
repeats="${1:-3}"
for p in pfstools pfstmo; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "$p" >&2
done
# WHITEOUT_BIN=PATH measures that binary instead of building the release one.
bin="${WHITEOUT_BIN:-$CARGO_TARGET_DIR/release/whiteout}"
[ -n "${WHITEOUT_BIN:-}" ] || cargo build -q --release -p whiteout
skies=(/usr/share/blender/datafiles/studiolights/world/*.exr)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
now() { date +%s.%N; }
# The device the tone map ran on, as a capture's stats.json names it.
"$bin" capture --scene smoke --out "$out/device" --width 64 --height 64 2>/dev/null
device=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['device'])" "$out/device/stats.json")
{
  echo "Written by \`bash ci/tonemap-batch.sh $repeats\` on $(date -u +%Y-%m-%d): the ${#skies[@]} skies, wall time, validation off, on $(nproc) CPU cores; device: $device."
  echo
  echo "| run | whiteout (1 process) | pfstmo_reinhard02 (${#skies[@]} pipelines) | ratio |"
  echo "|---|---|---|---|"
} >"$out/section.md"
for r in $(seq 1 "$repeats"); do
  a=$(now)
  "$bin" tonemap --out-dir "$out" --input "${skies[@]}" 2>/dev/null
  b=$(now)
  for f in "${skies[@]}"; do
    pfsinexr "$f" 2>/dev/null | pfstmo_reinhard02 | pfsout "$out/pfs-$(basename "$f" .exr).png"
  done
  c=$(now)
  awk -v r="$r" -v a="$a" -v b="$b" -v c="$c" 'BEGIN { printf "| %s | %.2f s | %.2f s | %.2f |\n", r, b - a, c - b, (b - a) / (c - b) }' | tee -a "$out/section.md"
done
python3 ci/splice-doc.py docs/benchmarks.md tonemap-batch "$out/section.md"
