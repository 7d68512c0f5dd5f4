#!/bin/sh
# The whole test suite, from a fresh Debian machine (as root): set-up, build, tests.
set -eu
cd "$(dirname "$0")/.."
./scripts/setup.sh
cargo build --release --all-targets
cargo test --release
# The precision table runs end to end (a small sample; the full table is 1e5 rays per cell).
cargo run --release --quiet --example ulp_table -- --rays 500 >/dev/null
echo "test-all: OK"
