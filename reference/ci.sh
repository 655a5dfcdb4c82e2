#!/usr/bin/env bash
# CI entry point of the Python reference side: create reference/.venv if missing, install the
# pinned requirements (wheels only), run pytest on reference/tests. Exits non-zero on any
# failure, including pytest's exit code 5 (no tests collected).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="$here/.venv"
py="${PYTHON:-$(command -v python3.11 || command -v python3)}"

if [ ! -x "$venv/bin/python" ]; then
    echo "ci.sh: creating $venv with $("$py" --version 2>&1)"
    "$py" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --only-binary=:all: \
    -r "$here/requirements.txt"

set +e
"$venv/bin/python" -m pytest -q -p no:cacheprovider "$here/tests" "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
    echo "ci.sh: pytest collected no tests; that is a failure" >&2
    exit 1
fi
exit "$rc"
