#!/bin/sh
# The cost of the certified adaptive precision against plain f32 on whole renders: every example
# scene (or the scenes given) with its own integrator and with `aov`, one thread, the render's own
# time (the CLI's "… s" figure, so scene loading and image writing are not counted), best of RUNS
# runs each, f32 and adaptive alternating so that both see the same load.
#
#   scripts/adaptive_cost.sh [SCENE.toml ...]
#   RUNS=5 WIDTH=1280 HEIGHT=960 scripts/adaptive_cost.sh scenes/cornell.toml
#
# Prints one line per scene and integrator: `scene integrator f32_s adaptive_s ratio`. Needs a
# release build (`cargo build --release`). Issue 14's target is ratio ≤ 1.3 on every line; a
# ratio measured on a loaded machine is noisy (re-run, or raise RUNS).
set -eu
cd "$(dirname "$0")/.."
RUNS=${RUNS:-3}
WIDTH=${WIDTH:-640}
HEIGHT=${HEIGHT:-480}
BIN=./target/release/raycheck
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
[ $# -gt 0 ] || set -- scenes/*.toml
seconds() {
    # The render's own time: the last "N.NNN s" at the end of the summary line.
    "$BIN" render "$@" --threads 1 --width "$WIDTH" --height "$HEIGHT" -o "$OUT/img.exr" 2>&1 |
        grep -oE '[0-9.]+ s$' | head -1 | cut -d' ' -f1
}
for scene in "$@"; do
    for integrator in default aov; do
        set --
        [ "$integrator" = aov ] && set -- --integrator aov
        best32=""
        bestad=""
        i=0
        while [ "$i" -lt "$RUNS" ]; do
            t32=$(seconds "$scene" "$@" --precision f32)
            tad=$(seconds "$scene" "$@" --precision adaptive)
            best32=$(awk -v a="$t32" -v b="$best32" 'BEGIN { print (b == "" || a < b) ? a : b }')
            bestad=$(awk -v a="$tad" -v b="$bestad" 'BEGIN { print (b == "" || a < b) ? a : b }')
            i=$((i + 1))
        done
        awk -v s="$(basename "$scene" .toml)" -v g="$integrator" -v a="$best32" -v b="$bestad" \
            'BEGIN { printf "%-18s %-8s %8.3f %8.3f %6.3f\n", s, g, a, b, b / a }'
    done
done
