#!/usr/bin/env bash
# The main job from a fresh clone: makes .venv, installs pmsm-fcs (compiling the Rust
# core in release mode) and reproduces the paper's experiments into ./reproduce
# (report.md, results.json, figures). Extra arguments go to `pmsm-fcs reproduce`.
# Each ensemble's results are kept in .cache/reproduce, keyed by its complete settings and
# the build: a rerun after changing one setting recomputes only what it changed.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
# shellcheck disable=SC1091
. .venv/bin/activate
python -m pip install -q --upgrade pip
python -m pip install -q ".[report]"
pmsm-fcs reproduce --cache .cache/reproduce "$@"
