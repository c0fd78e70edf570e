#!/usr/bin/env bash
# ACO's figures for every pipeline of every built-in scene on navi21 and gfx1100
# (`whiteout shaders`, RADV's compile-only device): the summary table is written into
# docs/radeon.md between the shaders-summary markers, with the command's wall time. Not a
# test: tests/shaders.rs holds the budgets. Usage: bash ci/shaders-doc.sh
set -euo pipefail
cd "$(dirname "$0")/.."
. ci/env.sh
cargo build -q -p whiteout
bin="$CARGO_TARGET_DIR/debug/whiteout"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
start=$(date +%s.%N)
"$bin" shaders --family navi21,gfx1100 --all --out "$out/report" 2>"$out/stderr" || { cat "$out/stderr" >&2; exit 1; }
took=$(python3 -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.0f}')" "$start" "$(date +%s.%N)")
mesa=$(dpkg-query -W -f='${Version}' mesa-vulkan-drivers)
{
  echo "Written by \`bash ci/shaders-doc.sh\` on $(date -u +%Y-%m-%d) (Mesa $mesa's RADV and ACO, debug build, $(nproc) CPU cores; \`whiteout shaders --family navi21,gfx1100 --all\` took ${took} s wall)."
  echo
  # The report's summary section: from its table to the line before the first family.
  python3 - "$out/report/shaders.md" <<'PY'
import sys
text = open(sys.argv[1], encoding="utf-8").read()
summary = text.split("## Summary", 1)[1].split("\n## ", 1)[0]
print(summary.strip())
PY
} >"$out/section.md"
python3 ci/splice-doc.py docs/radeon.md shaders-summary "$out/section.md"
cat "$out/section.md"
