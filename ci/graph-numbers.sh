#!/usr/bin/env bash
# The render graph in numbers, measured and written into docs/render-graph.md so the tables
# there are never typed by hand (through ci/splice-doc.py):
# - between the graph-numbers markers: compile time per pass of each compiler phase and of the
#   whole compile at 10, 100 and 1,000 passes (`cargo bench -p rendergraph`, criterion's
#   medians of rendergraph::synthetic::chain), and the synthetic deferred frame's memory;
# - between the graph-scenes markers: each built-in scene's plan from `whiteout graph --json`
#   (null device, 640×360): live and culled passes, barrier batches, transient bytes.
# Not a test: a measurement (about five minutes on two cores).
# Usage: bash ci/graph-numbers.sh [--tree DIR] [--marker NAME] [--no-scenes | --no-bench]
#   --tree DIR     bench the rendergraph crate of another checkout (a worktree of an older
#                  commit that has rendergraph::stages); the doc written is still this one's
#   --marker NAME  write the bench table between NAME's markers instead of graph-numbers
#   --no-scenes    skip the scene table
#   --no-bench     skip the bench table
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
tree=$root
marker=graph-numbers
scenes=1
bench=1
while [ $# -gt 0 ]; do
  case $1 in
    --tree) tree=$(cd "$2" && pwd); shift 2 ;;
    --marker) marker=$2; shift 2 ;;
    --no-scenes) scenes=0; shift ;;
    --no-bench) bench=0; shift ;;
    *) echo "graph-numbers: unknown argument $1" >&2; exit 2 ;;
  esac
done
. "$root/ci/env.sh"
doc=$root/docs/render-graph.md
out=$(mktemp -d)
rev=$(git -C "$tree" rev-parse --short HEAD)
dirty=$(git -C "$tree" status --porcelain -- rendergraph | head -c1)
day=$(date -u +%Y-%m-%d)

if [ "$bench" = 1 ]; then
(cd "$tree" && cargo bench -q -p rendergraph --bench compile) >"$out/bench.log" 2>&1 || { tail -20 "$out/bench.log" >&2; exit 1; }
python3 - "$CARGO_TARGET_DIR/criterion" "$out/bench.log" >"$out/bench.md" <<'EOF'
import json, sys
crit, log = sys.argv[1], sys.argv[2]
sizes = [10, 100, 1000]
rows = [("validate", "phase_validate"), ("cull", "phase_cull"), ("order", "phase_order"),
        ("lifetimes", "phase_lifetimes"), ("rendering", "phase_rendering"), ("alias", "phase_alias"),
        ("barriers", "phase_barriers"), ("**whole compile**", "compile")]
def per_pass(group, n):
    with open(f"{crit}/{group}/{n}/new/estimates.json") as f:
        return json.load(f)["median"]["point_estimate"] / n
print("| phase | 10 passes | 100 passes | 1,000 passes | 1,000 ÷ 10 |")
print("| --- | ---: | ---: | ---: | ---: |")
for name, group in rows:
    t = [per_pass(group, n) for n in sizes]
    cells = " | ".join(f"{x / 1000:.3f} µs" for x in t)
    print(f"| {name} | {cells} | {t[2] / t[0]:.2f}× |")
memory = [l.strip() for l in open(log, encoding="utf-8") if l.startswith("deferred 1080p")]
if memory:
    print()
    print(f"Synthetic deferred frame (`rendergraph::synthetic::deferred_frame`): {memory[0].split(': ', 1)[1]}.")
EOF
{
  echo "Written by \`bash ci/graph-numbers.sh\` on $day from rendergraph at $rev${dirty:+ (with uncommitted changes)}, on $(nproc) CPU cores, CPU only; per pass, criterion's median."
  echo
  cat "$out/bench.md"
} >"$out/bench-section.md"
python3 "$root/ci/splice-doc.py" "$doc" "$marker" "$out/bench-section.md"
fi

if [ "$scenes" = 1 ]; then
  (cd "$root" && cargo build -q -p whiteout)
  missing=$(mktemp -u)
  # The committed scenes: a scene file someone is still writing is not measured.
  for scene in $(git -C "$root" ls-files 'demo/scenes/*.toml' | xargs -n1 basename | sed 's/\.toml$//'); do
    VK_DRIVER_FILES=$missing VK_ICD_FILENAMES=$missing "$CARGO_TARGET_DIR/debug/whiteout" graph --scene "$scene" --json
  done >"$out/scenes.jsonl"
  python3 - "$out/scenes.jsonl" >"$out/scenes.md" <<'EOF'
import json, sys
mib = lambda b: f"{b / 2**20:.2f}"
print("| scene | live passes | culled | barrier batches | without aliasing (MiB) | with aliasing (MiB) | lower bound (MiB) | with ÷ without |")
print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
for line in open(sys.argv[1], encoding="utf-8"):
    s = json.loads(line)
    t = s["transient_bytes"]
    ratio = f"{t['aliased'] / t['unaliased']:.2f}" if t["unaliased"] else "–"
    print(f"| {s['scene']} | {len(s['passes'])} | {len(s['culled_passes'])} | {s['barriers']} | "
          f"{mib(t['unaliased'])} | {mib(t['aliased'])} | {mib(t['peak_live'])} | {ratio} |")
EOF
  {
    echo "Written by \`bash ci/graph-numbers.sh\` on $day: \`whiteout graph --scene S --json\` (null device, lavapipe's model, 640×360) for every built-in (committed) scene."
    echo
    cat "$out/scenes.md"
  } >"$out/scenes-section.md"
  python3 "$root/ci/splice-doc.py" "$doc" graph-scenes "$out/scenes-section.md"
fi
rm -rf "$out"
