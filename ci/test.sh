#!/usr/bin/env bash
# The whole test suite: setup (apt packages, shaderc), then unit tests, GPU tests on lavapipe
# under validation, CLI tests, frame captures against ci/golden, and the window under Xvfb —
# all as `cargo test`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash ci/setup.sh
. ci/env.sh
cargo test --workspace --no-fail-fast
