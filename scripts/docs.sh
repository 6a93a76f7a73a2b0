#!/usr/bin/env bash
# Builds the API reference from the docstrings into docs/_build/api (HTML, by pdoc).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
# shellcheck disable=SC1091
. .venv/bin/activate
python -m pip install -q -e ".[test]"
MPLBACKEND=Agg python -W error -m pdoc --docformat numpy -o docs/_build/api pmsm_fcs
echo "API reference: docs/_build/api/index.html"
