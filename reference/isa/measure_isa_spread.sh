#!/usr/bin/env bash
# Measure how the deterministic references depend on Embree's ISA on this machine: regenerate
# aov/embree/direct of every scene with Embree's default kernels and with each pinned ISA (through
# embree_isa_shim.c), print the per-channel spread against the default, and whether the
# regeneration rules (regen_tolerance.toml) admit it. Also against the committed set.
#
#   reference/isa/measure_isa_spread.sh [ISA ...]        (default: avx2 sse4.2)
#
# Needs a C compiler (cc). Takes ~2 s of CPU per regeneration.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ref="$here/.."
py="$ref/.venv/bin/python"
[[ $# -gt 0 ]] || set -- avx2 sse4.2
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
cc -O2 -shared -fPIC -o "$tmp/shim.so" "$here/embree_isa_shim.c" -ldl

# Step 1: the default kernels, then each pinned ISA (the shim prints the config it passes).
"$py" "$ref/generate.py" --only aov,embree,direct --out "$tmp/default" >/dev/null
for isa in "$@"; do
    EMBREE_EXTRA_CONFIG="isa=$isa" LD_PRELOAD="$tmp/shim.so" \
        "$py" "$ref/generate.py" --only aov,embree,direct --out "$tmp/$isa" 2>&1 >/dev/null |
        sort | uniq -c
done

# Step 2: the spread of each against the default kernels, and of the committed set.
scenes=$(cd "$ref/images" && ls -d */ | tr -d /)
for other in "$@" committed; do
    for s in $scenes; do
        dir="$tmp/$other/$s"; [[ $other == committed ]] && dir="$ref/images/$s"
        files=$(cd "$tmp/default/$s" && ls *.exr)
        echo "== $other vs default kernels: $s"
        # The default folder holds this run's meta.json (shape_kinds), so it goes first.
        "$py" "$ref/compare_exr.py" "$tmp/default/$s" "$dir" --files $files --report \
            --rules "$ref/regen_tolerance.toml" --scene-file "$ref/scenes/$s.toml" || true
    done
done
