#!/bin/sh
# Soak runs: the seeded property suites with random seeds and many cases, `raycheck probe` at
# several magnitudes and fuzzing at scale, shardable across machines (one CI matrix job a shard).
#
#   scripts/soak.sh [--shards N --shard I] [--cases C] [--seed S] [--fuzz-seconds T]
#                   [--only props,probe,fuzz] [--out FILE]
#   scripts/soak.sh --merge shard*.json
#
# Shard I (1 ≤ I ≤ N) runs every part with its own seed S + I − 1, so N machines see N disjoint
# random streams: the seed reaches the property suites as RAYCHECK_TEST_SEED (mixed into every
# per-test seed by tests/support), with PROPTEST_CASES=C (properties run C cases, measurement
# loops scale by C/64); `raycheck probe --seed` with C·32 rays per intersector at magnitudes 1,
# 1e3 and 1e6; and each fuzz target for T seconds (default 60) with libFuzzer `-seed`, from the
# committed seeds plus a fresh scratch corpus. Without --seed, S is drawn from /dev/urandom
# and recorded, so a failing shard is reproduced with `--seed S --shards N --shard I`.
#
# Each shard writes a JSON summary (default soak-shard-I.json): seed, cases, per suite the
# tests passed and failed, per probe row the queries, bound violations and false hits/misses,
# per fuzz target executions and crashes (with artifact paths). --merge sums shard summaries,
# checks that they come from one run (same N, S, C; every shard 1..N present once) and exits
# non-zero when any shard failed. A shard fails on any failing test, any probe bound violation
# (the error bounds are claimed sound for every formulation) or any fuzz crash.
set -eu
cd "$(dirname "$0")/.."

shards=1
shard=1
cases=256
seed=""
fuzz_seconds=60
only="props,probe,fuzz"
out=""
merge=0
while [ $# -gt 0 ]; do
    case $1 in
        --shards) shards=$2; shift 2 ;;
        --shard) shard=$2; shift 2 ;;
        --cases) cases=$2; shift 2 ;;
        --seed) seed=$2; shift 2 ;;
        --fuzz-seconds) fuzz_seconds=$2; shift 2 ;;
        --only) only=$2; shift 2 ;;
        --out) out=$2; shift 2 ;;
        --merge) merge=1; shift; break ;;
        *) echo "soak: unknown argument \`$1\` (see the header of $0)" >&2; exit 2 ;;
    esac
done

if [ "$merge" = 1 ]; then
    [ $# -gt 0 ] || { echo "soak: --merge needs shard JSON files" >&2; exit 2; }
    exec python3 scripts/soak_merge.py "$@"
fi

num() { case $2 in '' | *[!0-9]*) echo "soak: $1 must be a non-negative integer, got \`$2\`" >&2; exit 2 ;; esac; }
num --shards "$shards"; num --shard "$shard"; num --cases "$cases"; num --fuzz-seconds "$fuzz_seconds"
if [ "$shards" -lt 1 ] || [ "$shard" -lt 1 ] || [ "$shard" -gt "$shards" ]; then
    echo "soak: need 1 ≤ --shard ≤ --shards, got shard $shard of $shards" >&2
    exit 2
fi
if [ -z "$seed" ]; then
    # 62 random bits: the shard seeds S + I − 1 stay below 2^64.
    seed=$(od -An -N8 -tu8 /dev/urandom | tr -d ' ')
    seed=$((seed % 4611686018427387904))
fi
num --seed "$seed"
shard_seed=$((seed + shard - 1))
out=${out:-soak-shard-$shard.json}
work=$(mktemp -d "${TMPDIR:-/tmp}/raycheck-soak.XXXXXX")
echo "soak: shard $shard/$shards, seed $seed (shard seed $shard_seed), $cases cases, parts $only; logs in $work" >&2
start=$(date +%s)

has() { case ",$only," in *",$1,"*) return 0 ;; *) return 1 ;; esac; }

# The property suites: every test binary whose cases come from tests/support's seeds.
suites="real bounds extremes watertight acne oracle known_answers bvh invalid_input"
if has props; then
    cargo build --release --tests --quiet
    for s in $suites; do
        echo "soak: suite $s" >&2
        t0=$(date +%s)
        if RAYCHECK_TEST_SEED=$shard_seed PROPTEST_CASES=$cases \
            cargo test --release --quiet --test "$s" -- --test-threads=2 >"$work/suite-$s.log" 2>&1; then
            rc=0
        else
            rc=$?
        fi
        echo "$s $rc $(($(date +%s) - t0))" >>"$work/suites.txt"
    done
fi

if has probe; then
    cargo build --release --quiet
    rays=$((cases * 32))
    for m in 1 1e3 1e6; do
        echo "soak: probe at magnitude $m, $rays rays" >&2
        ./target/release/raycheck probe --rays "$rays" --seed "$shard_seed" --magnitude "$m" \
            --json "$work/probe-$m.json" >"$work/probe-$m.log" 2>&1 || echo "$m" >>"$work/probe-failed.txt"
    done
fi

if has fuzz; then
    if ! cargo fuzz --version >/dev/null 2>&1; then
        sh scripts/setup.sh
        cargo install cargo-fuzz --version 0.13.2 --locked
    fi
    echo "soak: building fuzz targets" >&2
    cargo fuzz build -s none -a >"$work/fuzz-build.log" 2>&1
    # libFuzzer's -seed is 32-bit and 0 means "random": a non-zero value from the shard seed.
    fseed=$((shard_seed % 4294967295 + 1))
    for t in sphere plane disc triangle quadric box scene obj; do
        echo "soak: fuzz $t for $fuzz_seconds s" >&2
        scratch="$work/corpus-$t"
        artifacts="fuzz/artifacts/$t"
        mkdir -p "$scratch" "$artifacts"
        ls "$artifacts" >"$work/fuzz-$t.before"
        if cargo fuzz run -s none -a "$t" "$scratch" "fuzz/corpus/$t" -- \
            -max_total_time="$fuzz_seconds" -seed="$fseed" -print_final_stats=1 \
            >"$work/fuzz-$t.log" 2>&1; then
            rc=0
        else
            rc=$?
        fi
        ls "$artifacts" >"$work/fuzz-$t.after"
        echo "$t $rc" >>"$work/fuzz.txt"
    done
fi

python3 scripts/soak_merge.py --shard-summary "$work" "$out" \
    --shards "$shards" --shard "$shard" --seed "$seed" --shard-seed "$shard_seed" \
    --cases "$cases" --fuzz-seconds "$fuzz_seconds" --only "$only" --seconds "$(($(date +%s) - start))"
