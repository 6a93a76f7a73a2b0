#!/usr/bin/env bash
# Builds the documentation site into docs/_build/html (not committed) with Sphinx:
# myst-parser for the Markdown of docs/, autodoc for the API reference, sphinx-gallery
# running examples/ (and examples/fmu/) with their figures; docs/conf.py says what is where.
# Warnings are errors (-W, all of them reported: --keep-going), and an example that fails
# stops the build, so a broken reference or example fails CI (scripts/test.sh runs this).
# Inside an active virtual environment (as scripts/test.sh calls it) it uses that one;
# otherwise it makes .venv and installs the package with its test extras first.
# Rebuilds from scratch with CLEAN=1 (the gallery reruns only the examples that changed).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ -z "${VIRTUAL_ENV:-}" ]; then
  [ -x .venv/bin/python ] || "$PY" -m venv .venv
  # shellcheck disable=SC1091
  . .venv/bin/activate
  [ -f python/pmsm_fcs/fmu/_built/pmsm_fcs.h ] || bash scripts/build_fmu.sh
  python -m pip install -q -e ".[test]"
fi
if [ "${CLEAN:-0}" = 1 ]; then rm -rf docs/_build docs/gallery docs/_generated; fi
MPLBACKEND=Agg python -m sphinx -b html -W --keep-going -q docs docs/_build/html
echo "documentation site: docs/_build/html/index.html"
