#!/usr/bin/env bash
# ci/update-goldens.sh [SCENE…]: the only way goldens are (re)written. It runs the golden tests
# of the given built-in scenes with WHITEOUT_UPDATE_GOLDENS=1: each scene's capture PNG
# (demo/tests/cli.rs), its two DOT views (demo/tests/graph.rs), its barrier exemption lists
# engine/tests/data/barrier-exemptions/<scene>[.window|.views].txt (engine/tests/
# barrier_mutation.rs, which deletes every barrier of each mutated frame in turn: up to
# two minutes a scene) and, for `lightmap`, the baked light map demo/scenes/lightmap_room.exr
# (engine/tests/lightmap.rs). A golden that already
# matches is left as it is. Without a scene it updates every scene and records this machine's
# build anew in ci/golden/MESA_VERSION (goldens made on another Mesa are only replaced whole).
# Say in the commit that goldens were regenerated, which, and why.
# The render graph's own frame.dot: WHITEOUT_UPDATE_GOLDENS=1 cargo test -p rendergraph --test dot_golden
# One scene's exemption lists alone: WHITEOUT_UPDATE_GOLDENS=1 WHITEOUT_GOLDEN_SCENES=SCENE
#   cargo test -p whiteout-engine --test barrier_mutation -- SCENE_barriers_are_each_caught
set -euo pipefail
cd "$(dirname "$0")/.."
. ci/env.sh
scenes=("$@")
if [ ${#scenes[@]} -eq 0 ]; then
    for f in demo/scenes/*.toml; do scenes+=("$(basename "$f" .toml)"); done
    rm -f ci/golden/MESA_VERSION
fi
filters=()
barrier_filters=()
for s in "${scenes[@]}"; do
    if [ ! -f "demo/scenes/$s.toml" ]; then
        echo "update-goldens: $s is not a built-in scene (demo/scenes/$s.toml)" >&2
        exit 2
    fi
    filters+=("${s}_capture_matches_golden")
    barrier_filters+=("${s}_barriers_are_each_caught_when_deleted")
done
export WHITEOUT_UPDATE_GOLDENS=1
export WHITEOUT_GOLDEN_SCENES="${scenes[*]}"
cargo test -p whiteout --test cli -- "${filters[@]}"
cargo test -p whiteout --test graph -- graph_dot_is_deterministic_matches_golden_and_renders
if [[ " ${scenes[*]} " == *" lightmap "* ]]; then
    cargo test -p whiteout-engine --test lightmap -- built_in_room_light_map_is_its_f64_bake
fi
cargo test -p whiteout-engine --test barrier_mutation -- "${barrier_filters[@]}"
echo "update-goldens: what changed (commit it saying these goldens were regenerated on purpose):"
git status --short -- ci/golden demo/scenes/lightmap_room.exr engine/tests/data/barrier-exemptions
