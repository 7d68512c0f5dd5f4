#!/bin/sh
# The whole test suite, from a fresh Debian machine (as root): set-up, build, tests, the
# regression suite against the committed references, a regeneration check proving the committed
# references come from the pinned Mitsuba/Embree generator, and a short fuzzing run.
set -eu
cd "$(dirname "$0")/.."
start=$(date +%s)
step() { echo "== test-all: $* ($(($(date +%s) - start)) s)"; }

step setup
./scripts/setup.sh

step build
cargo build --release --all-targets

step "cargo test"
cargo test --release

step "regression suite"
cargo run --release --quiet -- regress reference/manifest.toml

step "reference regeneration (Mitsuba aov/direct, Embree)"
reference/check_regen.sh sphere_plane_point
reference/check_regen.sh mesh

step "precision table (small sample)"
cargo run --release --quiet --example ulp_table -- --rays 500 >/dev/null

step "fuzzing"
./scripts/fuzz.sh --ci

step "OK"
