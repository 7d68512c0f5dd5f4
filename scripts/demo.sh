#!/bin/sh
# The main job: set up, build, and run the demo on the embedded default scene.
set -eu
cd "$(dirname "$0")/.."
./scripts/setup.sh
cargo run --release --quiet -- demo
