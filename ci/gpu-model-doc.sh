#!/usr/bin/env bash
# `whiteout gpu-model` for every built-in scene at 1080p and 4K on the modelled RX 6800 XT,
# and `whiteout` on every modelled GPU, written into docs/gpu-model.md between the gpu-model
# markers. A lower bound from a model, not a measurement: invocations counted on lavapipe,
# ACO's inverse throughput from RADV's compile-only device, the plan's declared bytes.
# Usage: bash ci/gpu-model-doc.sh
set -euo pipefail
cd "$(dirname "$0")/.."
. ci/env.sh
cargo build -q -p whiteout
bin="${WHITEOUT_BIN:-$CARGO_TARGET_DIR/debug/whiteout}"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
model() { # scene gpu width height
  WHITEOUT_VALIDATION=1 "$bin" gpu-model --scene "$1" --gpu "$2" --width "$3" --height "$4" --json >"$out/$1-$2-$3.json" 2>"$out/err" || { cat "$out/err" >&2; exit 1; }
}
for toml in demo/scenes/*.toml; do
  scene=$(basename "$toml" .toml)
  model "$scene" rx6800xt 1920 1080
  model "$scene" rx6800xt 3840 2160
done
for gpu in rx7900xtx rx580; do
  model whiteout "$gpu" 1920 1080
  model whiteout "$gpu" 3840 2160
done
python3 - "$out" "$(dpkg-query -W -f='${Version}' mesa-vulkan-drivers)" >"$out/section.md" <<'PY'
import glob, json, os, sys, datetime
out, mesa = sys.argv[1], sys.argv[2]
runs = {}
for f in glob.glob(os.path.join(out, "*.json")):
    m = json.load(open(f))
    runs[(m["scene"], m["gpu"]["name"], m["width"])] = m
print(f"Written by `bash ci/gpu-model-doc.sh` on {datetime.date.today()}: **a lower bound from a model, "
      f"not a measurement** (invocations counted on lavapipe, Mesa {mesa}, one frame at time 0 of the first shot).\n")
def dominant(m):
    top = sorted(m["passes"], key=lambda p: -p["bound_us"])[:3]
    return ", ".join(f"`{p['pass']}` {p['bound_us'] / 1e3:.3f} ({p['limit']})" for p in top)
def row(m4, m1):
    lim = m1["by_limit_ms"]
    r = m1.get("alu_tex_weighted_by_fragments")
    ratio = "—" if r is None else f"{r:.0f}:1"
    return (f"| {m1['frame_bound_ms']:.3f} | {m4['frame_bound_ms']:.3f} | "
            f"{lim['alu']:.3f} / {lim['memory']:.3f} / {lim['rop']:.3f} | {dominant(m1)} | {ratio} |")
print("### Every built-in scene on a modelled RX 6800 XT (ms)\n")
print("| scene | 1080p | 4K | 1080p by limit: ALU / memory / ROP | 1080p's largest passes (ms, limit) | ALU:Tex weighted by 1080p fragments |")
print("|---|---:|---:|---|---|---:|")
for scene in sorted({k[0] for k in runs}):
    print(f"| `{scene}` " + row(runs[(scene, 'rx6800xt', 3840)], runs[(scene, 'rx6800xt', 1920)]))
print("\n### `whiteout` on each modelled GPU (ms)\n")
print("| GPU | 1080p | 4K | 1080p by limit: ALU / memory / ROP | 1080p's largest passes (ms, limit) | ALU:Tex weighted by 1080p fragments |")
print("|---|---:|---:|---|---|---:|")
for gpu in ["rx6800xt", "rx7900xtx", "rx580"]:
    m1, m4 = runs[("whiteout", gpu, 1920)], runs[("whiteout", gpu, 3840)]
    print(f"| {m1['gpu']['marketing']} " + row(m4, m1))
print("\nThe goal of issue 27, `whiteout` at 1080p on an RX 6800 XT within 4 ms: "
      f"{runs[('whiteout', 'rx6800xt', 1920)]['frame_bound_ms']:.3f} ms by this bound. ALU:Tex counts static "
      "instructions (a loop once), each pass's fragment pipelines sharing its invocations equally; the seed's is 13:1.")
PY
python3 ci/splice-doc.py docs/gpu-model.md gpu-model "$out/section.md"
cat "$out/section.md"
