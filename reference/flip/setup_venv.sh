#!/usr/bin/env bash
# Create reference/flip/.venv and install the pinned requirements into it.
# Idempotent: a stamp file holds the sha256 of requirements.txt (plus the python version);
# when it matches, nothing is done.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="$here/.venv"
req="$here/requirements.txt"
stamp="$venv/.requirements.sha256"
python="${PYTHON:-python3}"

want="$( { cat "$req"; "$python" --version 2>&1; } | sha256sum | cut -d' ' -f1)"
if [[ -x "$venv/bin/python" && -f "$stamp" && "$(cat "$stamp")" == "$want" ]]; then
    echo "setup_venv: $venv is up to date"
    exit 0
fi

echo "setup_venv: creating $venv"
rm -rf "$venv"
"$python" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req"

# Prove the import works before writing the stamp.
"$venv/bin/python" -c 'import flip_evaluator, numpy; print("setup_venv: flip_evaluator and numpy", numpy.__version__, "import")'
echo "$want" > "$stamp"
echo "setup_venv: done"
