#!/usr/bin/env bash
# The device run (README "GPU figures"): on a lent machine with a GPU, from the repository root
# with device-bundle/ carried (made here by `bash ci/device-bundle.sh`). Checks the Vulkan
# driver first, puts the bundled assets at their paths, then runs `bench --frame` and the
# default `bench`, writing the figures labelled with the device under $OUT (or ./device-out).
# Validation is off (the layers are not on that machine; the figures are timings). Bounded to
# stay under 8 minutes.
set -uo pipefail
cd "$(dirname "$0")/.."
out="${OUT:-device-out}"
mkdir -p "$out"
bin=device-bundle/whiteout
[ -x "$bin" ] || { echo "no device-bundle/whiteout: run ci/device-bundle.sh here first" >&2; exit 1; }
{
  echo "# driver check $(date -u +%FT%TZ)"
  nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv 2>&1 | head -5 || true
  ls /usr/share/vulkan/icd.d /etc/vulkan/icd.d 2>&1 || true
  command -v vulkaninfo >/dev/null && vulkaninfo --summary 2>&1 | head -40
  ldconfig -p | grep -i libvulkan || echo "no libvulkan.so.1 in the loader cache"
} > "$out/driver.txt" 2>&1
cat "$out/driver.txt"
# The assets at the absolute paths the scenes name.
cp -rn device-bundle/root/. / 2>/dev/null || cp -r device-bundle/root/. /
export WHITEOUT_VALIDATION=0
export WHITEOUT_CACHE=/root/.cache/whiteout
# The frame at 1280×720 (4× MSAA), 30 frames; then every knob at the defaults.
timeout 180 "$bin" bench --frame --out "$out/frame" --runs 30 > "$out/frame.log" 2>&1
echo "bench --frame: exit $?"
timeout 240 "$bin" bench --out "$out/bench" > "$out/bench.log" 2>&1
echo "bench: exit $?"
tail -n 40 "$out/frame/frame.md" 2>/dev/null
head -n 60 "$out/bench/bench.md" 2>/dev/null
