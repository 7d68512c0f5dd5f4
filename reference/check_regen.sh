#!/usr/bin/env bash
# Regenerate the deterministic references (aov, and embree / direct / whitted where the scene has them)
# of the given scenes (default: every scene with committed references) with the pinned
# generator into a temporary folder and compare them with the committed ones in
# reference/images/SCENE. Exit 1 on any difference beyond the rules.
#
#   reference/check_regen.sh [--report] [SCENE ...]
#
# The rules (regen_tolerance.toml): a scene of spheres and disks only must match bit for bit;
# a scene with a triangle mesh or a cylinder goes through Embree's ISA-dependent kernels (and
# CPU-dependent code in Mitsuba) and must match within per-channel tolerances set from the
# measured cross-CPU spread (README.md, "Determinism across CPUs"). --report prints the spread
# of every differing channel. REGEN_SCENES_DIR overrides the scene folder (used by
# test_regen_check.py to check perturbed copies).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
report=()
if [[ "${1:-}" == "--report" ]]; then report=(--report); shift; fi
scenes_dir="${REGEN_SCENES_DIR:-$here/scenes}"
if [[ $# -eq 0 ]]; then
    set -- $(cd "$here/images" && ls -d */ | tr -d /)
fi
for scene in "$@"; do
    [[ -d "$here/images/$scene" ]] || { echo "check_regen: no committed references in $here/images/$scene" >&2; exit 1; }
done

# Step 1: the pinned environment (idempotent).
"$here/setup_venv.sh"
py="$here/.venv/bin/python"

# Step 2: regenerate the deterministic outputs of all scenes into a temporary folder (one
# generator run: Mitsuba's start-up is paid once).
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
"$py" "$here/generate.py" --scenes-dir "$scenes_dir" --scene "$@" --only aov,embree,direct,whitted \
    --out "$tmp" >"$tmp/generate.log" || { cat "$tmp/generate.log" >&2; exit 1; }

# Step 3: compare every deterministic file that the committed folder holds.
status=0
for scene in "$@"; do
    committed="$here/images/$scene"
    files=()
    for f in mitsuba_aov.exr embree.exr mitsuba_direct.exr mitsuba_whitted.exr; do
        [[ -f "$committed/$f" ]] && files+=("$f")
    done
    echo "check_regen: $scene"
    if "$py" "$here/compare_exr.py" "$tmp/$scene" "$committed" --files "${files[@]}" \
        --rules "$here/regen_tolerance.toml" --scene-file "$scenes_dir/$scene.toml" "${report[@]}"; then
        :
    else
        echo "check_regen: $scene DIFFERS from the committed references" >&2
        status=1
    fi
done
[[ $status -eq 0 ]] && echo "check_regen: $# scene(s) match the committed references"
exit $status
