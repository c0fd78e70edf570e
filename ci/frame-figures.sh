#!/usr/bin/env bash
# The seed's frame figures beside this project's: triangles a frame (pipeline-statistics
# queries on lavapipe, stats.json's `triangles`) for every built-in scene, captured at 640×360
# over 30 frames of its first shot, written into docs/radeon.md between the frame-figures
# markers. Counts, not times: the device only counts what the frame asks of it (vertex
# invocations aside, which a vertex cache may save; they are not in the table).
# Usage: bash ci/frame-figures.sh
set -euo pipefail
cd "$(dirname "$0")/.."
. ci/env.sh
cargo build -q -p whiteout
bin="${WHITEOUT_BIN:-$CARGO_TARGET_DIR/debug/whiteout}"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for toml in demo/scenes/*.toml; do
  scene=$(basename "$toml" .toml)
  "$bin" capture --scene "$scene" --frames 30 --out "$out/$scene" >/dev/null 2>"$out/$scene.err" || { cat "$out/$scene.err" >&2; exit 1; }
done
python3 - "$out" "$(dpkg-query -W -f='${Version}' mesa-vulkan-drivers)" >"$out/section.md" <<'PY'
import json, os, sys, datetime
out, mesa = sys.argv[1], sys.argv[2]
print(f"Written by `bash ci/frame-figures.sh` on {datetime.date.today()} (lavapipe, Mesa {mesa}; "
      "every built-in scene at 640×360, 30 frames of its first shot).\n")
print("| scene | triangles a frame, average | peak | points and lines a frame | the passes with the most triangles |")
print("|---|---|---|---|---|")
print("| **the seed** (Ruby: Whiteout) | 1,069,503 | 2,150,521 | — | — |")
for scene in sorted(d for d in os.listdir(out) if os.path.isdir(os.path.join(out, d))):
    s = json.load(open(os.path.join(out, scene, "stats.json")))
    t = s.get("triangles")
    if t is None:
        raise SystemExit(f"{scene}: stats.json has no triangles (the device does not count)")
    top = sorted(t["per_pass"].items(), key=lambda kv: -kv[1]["average"])[:3]
    passes = ", ".join(f"`{k}` {v['average']:,.0f}" for k, v in top if v["average"] > 0)
    print(f"| `{scene}` | {t['average']:,.0f} | {t['peak']:,} | {t['points_and_lines']['average']:,.0f} | {passes} |")
PY
python3 ci/splice-doc.py docs/radeon.md frame-figures "$out/section.md"
cat "$out/section.md"
