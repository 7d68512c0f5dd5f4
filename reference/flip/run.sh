#!/usr/bin/env bash
# Set up the pinned venv and regenerate tests/data/metrics/flip_expected.json.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
"$here/setup_venv.sh"
"$here/.venv/bin/python" "$here/flip_expected.py"
