#!/usr/bin/env bash
# The whole test suite: setup (apt packages, shaderc), then unit tests, GPU tests on lavapipe
# under validation, CLI tests, frame captures against ci/golden, and the window under Xvfb —
# all as `cargo test`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash ci/setup.sh
. ci/env.sh
# The target cache outlives clones: drop the stale copies earlier builds left in it.
python3 ci/prune-target.py "$CARGO_TARGET_DIR"
# setup.sh installed every tool and asset the tests use, so a missing one is a failure, not a
# skip, on every machine that runs this command (the tests' "missing in CI" guards read CI).
export CI="${CI:-1}"
cargo test --workspace --no-fail-fast
