#!/usr/bin/env bash
# Runs the demo: a window when there is a display, otherwise a headless capture into ./out.
set -euo pipefail
cd "$(dirname "$0")/.."
bash ci/setup.sh
. ci/env.sh
cargo build --release --quiet -p whiteout
bin="$CARGO_TARGET_DIR/release/whiteout"
if [ -n "${DISPLAY:-}" ]; then
  exec "$bin" run --scene "${SCENE:-whiteout}" "$@"
else
  echo "no DISPLAY: capturing headless into ./out" >&2
  [ "$#" -gt 0 ] || set -- --frames 30
  exec "$bin" capture --scene "${SCENE:-whiteout}" --out out "$@"
fi
