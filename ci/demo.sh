#!/usr/bin/env bash
# Runs the demo: a window when there is a display, otherwise a headless capture into ./out.
set -euo pipefail
cd "$(dirname "$0")/.."
bash ci/setup.sh
. ci/env.sh
cargo build --release -p whiteout 2>&1 | tail -n 3
bin="$CARGO_TARGET_DIR/release/whiteout"
if [ -n "${DISPLAY:-}" ]; then
  exec "$bin" run --scene "${SCENE:-smoke}" "$@"
else
  echo "no DISPLAY: capturing headless into ./out" >&2
  exec "$bin" capture --scene "${SCENE:-smoke}" --out out --frames 30 "$@"
fi
