#!/usr/bin/env bash
# Create reference/.venv and install the pinned requirements into it.
# Idempotent: a stamp file holds the sha256 of requirements.txt (plus the python version);
# when it matches, nothing is done.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="$here/.venv"
req="$here/requirements.txt"
stamp="$venv/.requirements.sha256"
python="${PYTHON:-python3}"

# Step 1: the wanted state = hash of the requirements and the interpreter's version.
want="$( { cat "$req"; "$python" --version 2>&1; } | sha256sum | cut -d' ' -f1)"

# Step 2: skip when the venv already holds exactly this state.
if [[ -x "$venv/bin/python" && -f "$stamp" && "$(cat "$stamp")" == "$want" ]]; then
    echo "setup_venv: $venv is up to date"
    exit 0
fi

# Step 3: (re)create the venv and install the pinned packages.
echo "setup_venv: creating $venv"
rm -rf "$venv"
"$python" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req"

# Step 4: prove the imports work before writing the stamp.
"$venv/bin/python" - <<'PY'
import mitsuba as mi, drjit as dr, embreex, numpy as np
mi.set_variant("scalar_rgb")
print("setup_venv: mitsuba", mi.__version__, "drjit", dr.__version__, "numpy", np.__version__)
PY
echo "$want" > "$stamp"
echo "setup_venv: done"
