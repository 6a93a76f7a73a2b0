#!/usr/bin/env bash
# Builds the API reference from the docstrings into docs/_build/api (HTML, by pdoc).
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x .venv/bin/python ] || bash scripts/test.sh --co -q >/dev/null
. .venv/bin/activate
MPLBACKEND=Agg python -W error -m pdoc --docformat numpy -o docs/_build/api pmsm_fcs
echo "API reference: docs/_build/api/index.html"
