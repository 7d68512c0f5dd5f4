#!/bin/sh
# Wall time of `raycheck render` against Mitsuba 3 scalar_rgb on the same scenes and spp, in the
# same run on the same machine. Both exclude scene loading: raycheck's summary line times the
# pixel loop (after the BVH build); time_mitsuba.py times mi.render after a warm-up render.
# Each is run REPEATS times (default 3); the fastest run is reported.
#
#   scripts/time_vs_mitsuba.sh [REPEATS] [THREADS]
set -eu
cd "$(dirname "$0")/.."
repeats="${1:-3}"
threads="${2:-2}"
./scripts/setup.sh
reference/setup_venv.sh >/dev/null
cargo build --release --quiet
py=reference/.venv/bin/python
printf '%-22s %-7s %6s %6s %12s %12s %8s\n' scene integr spp prec raycheck_s mitsuba_s ratio
for spec in "cornell_box path 256" "glass path 256" "slide19_path path 256" \
            "sphere_plane_point direct 1" "mesh aov 1" "far_from_origin aov 1"; do
    set -- $spec
    scene=$1 integ=$2 spp=$3
    for prec in f32 f64; do
        best_r="" best_m=""
        i=0
        while [ "$i" -lt "$repeats" ]; do
            r=$(./target/release/raycheck render "reference/scenes/$scene.toml" --integrator "$integ" \
                --spp "$spp" --precision "$prec" --threads "$threads" -o "/tmp/raycheck-timing.exr" \
                | sed -n '1s/.* \([0-9.]*\) s$/\1/p')
            m=$("$py" reference/time_mitsuba.py "reference/scenes/$scene.toml" --integrator "$integ" \
                --spp "$spp" --threads "$threads" | sed -E 's/.*: ([0-9.]+) s.*/\1/')
            best_r=$(printf '%s\n%s\n' "${best_r:-$r}" "$r" | sort -g | head -1)
            best_m=$(printf '%s\n%s\n' "${best_m:-$m}" "$m" | sort -g | head -1)
            i=$((i + 1))
        done
        printf '%-22s %-7s %6s %6s %12s %12s %8.2f\n' "$scene" "$integ" "$spp" "$prec" "$best_r" "$best_m" \
            "$(awk "BEGIN { print $best_r / $best_m }")"
    done
done
rm -f /tmp/raycheck-timing.exr /tmp/raycheck-timing.png
