#!/usr/bin/env bash
# Create workflow/.venv (if missing) with the pinned Snakemake of workflow/requirements.txt:
# wheels only, but for connection_pool (a pure-Python package PyPI has only as a source archive).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="$here/.venv"
py="${PYTHON:-$(command -v python3.11 || command -v python3)}"
if [ ! -x "$venv/bin/python" ]; then
    echo "setup.sh: creating $venv with $("$py" --version 2>&1)"
    "$py" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
    --only-binary=:all: --no-binary=connection_pool -r "$here/requirements.txt"
"$venv/bin/snakemake" --version >/dev/null
