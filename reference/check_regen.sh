#!/usr/bin/env bash
# Regenerate the deterministic references of one scene (aov, and embree / direct where the
# scene has them) with the pinned generator into a temporary folder and compare them with the
# committed ones in reference/images/SCENE. Exit 1 on any difference.
#
#   reference/check_regen.sh SCENE [TOLERANCE]
#
# TOLERANCE (relative, default 0 = bit-identical): Mitsuba's aov/direct at pixel centres and
# Embree's ray casts were measured to be bit-reproducible across runs on this machine kind.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
scene="${1:?usage: check_regen.sh SCENE [TOLERANCE]}"
tol="${2:-0}"
committed="$here/images/$scene"
[[ -d "$committed" ]] || { echo "check_regen: no committed references in $committed" >&2; exit 1; }

# Step 1: the pinned environment (idempotent).
"$here/setup_venv.sh"
py="$here/.venv/bin/python"

# Step 2: regenerate the deterministic outputs into a temporary folder.
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
"$py" "$here/generate.py" --scene "$scene" --only aov,embree,direct --out "$tmp"

# Step 3: compare every deterministic file that the committed folder holds.
files=()
for f in mitsuba_aov.exr embree.exr mitsuba_direct.exr; do
    [[ -f "$committed/$f" ]] && files+=("$f")
done
if "$py" "$here/compare_exr.py" "$tmp/$scene" "$committed" --files "${files[@]}" --tolerance "$tol"; then
    echo "check_regen: $scene matches the committed references"
else
    echo "check_regen: $scene DIFFERS from the committed references" >&2
    exit 1
fi
