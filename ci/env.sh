# Sourced by ci/test.sh and ci/demo.sh: the cargo target directory lives in a cache outside
# the clone, so only a fresh machine pays for the first build.
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-/root/.cache/whiteout/target}"
export CARGO_TERM_COLOR="${CARGO_TERM_COLOR:-never}"
# Every GPU test and every capture in CI runs under Khronos validation with sync validation.
export WHITEOUT_VALIDATION="${WHITEOUT_VALIDATION:-1}"
