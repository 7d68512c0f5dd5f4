#!/bin/sh
# Are two raycheck binaries the same renderer, bit for bit? Renders a grid of scenes × integrators
# × precisions with both and compares the `.npz` outputs byte for byte (an `.npz` holds every
# channel in float64, MPFR values correctly rounded: equal files are equal results).
#
#   scripts/bitgrid.sh OLD_BINARY NEW_BINARY [PRECISION...]
#
# Default precisions: f32 f64 adaptive mp:24 mp:53 dd (add mp:64 mp:256 … as arguments). Each
# render is 80×60, 4 spp, one thread (thread count never changes a result, but one thread keeps
# the two runs comparable in time). Prints a DIFF line per pair that differs and a FAILED line
# per render that fails; exits 1 if any does. Use it for every change meant to keep results, a
# speed change above all (issue texts: "bit-identical, or re-blessed with a stated reason").
# Build the binaries with plain `cargo build --release` (a `cargo test` build enables the test
# kit and is another program). The path renders jitter their samples; the AOV renders sample
# exact pixel centres, where rays meet shared edges exactly (cornell_box: the walls' edges), so
# they are the ones that see a change in how ties between primitives are decided.
set -eu
cd "$(dirname "$0")/.."
if [ $# -lt 2 ]; then
    echo "usage: scripts/bitgrid.sh OLD_BINARY NEW_BINARY [PRECISION...]" >&2
    exit 2
fi
old=$1
new=$2
shift 2
[ $# -gt 0 ] || set -- f32 f64 adaptive mp:24 mp:53 dd
for b in "$old" "$new"; do
    [ -x "$b" ] || { echo "bitgrid: $b is not an executable" >&2; exit 2; }
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
bad=0
pairs=0
for spec in "scenes/slide19.toml whitted" "scenes/mesh.toml aov" "scenes/cornell.toml whitted" \
    "reference/scenes/slide19_path.toml path" "reference/scenes/cornell_box.toml path" \
    "reference/scenes/glass.toml path" "reference/scenes/quadric.toml aov" \
    "reference/scenes/quadric.toml direct" "reference/scenes/cornell_box.toml aov"; do
    scene=${spec% *}
    integrator=${spec#* }
    for p in "$@"; do
        ok=1
        for side in old new; do
            if [ "$side" = old ]; then bin=$old; else bin=$new; fi
            if ! "$bin" render "$scene" --integrator "$integrator" --precision "$p" --threads 1 \
                --spp 4 --width 80 --height 60 -o "$work/$side.npz" >"$work/$side.log" 2>&1; then
                echo "FAILED $side ($bin): $scene $integrator $p: $(tail -n 1 "$work/$side.log")"
                ok=0
            fi
        done
        pairs=$((pairs + 1))
        if [ "$ok" = 0 ]; then
            bad=$((bad + 1))
        elif ! cmp -s "$work/old.npz" "$work/new.npz"; then
            echo "DIFF $scene $integrator $p"
            bad=$((bad + 1))
        fi
        rm -f "$work/old.npz" "$work/new.npz"
    done
done
echo "bitgrid: $pairs pairs, $bad differ or fail"
[ "$bad" = 0 ]
