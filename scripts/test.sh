#!/usr/bin/env bash
# All tests, Rust and Python, from a fresh clone: makes .venv, installs the package with its
# test extras (this compiles the Rust extension), then checks formatting and lints, runs
# cargo test (with rust/capi/tests/header.rs: the C header include/pmsm_fcs.h is what the
# source generates), builds the core and the C API without std, and runs pytest (which
# builds and runs the C test of the C API, tests/test_capi.py).
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/step.sh
. scripts/step.sh
PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
# shellcheck disable=SC1091
. .venv/bin/activate
export PYO3_PYTHON="$PWD/.venv/bin/python"
step "venv and pip"
python -m pip install -q --upgrade pip
# The FMU binary (pmsm-fcs export-fmu, tests/test_fmu.py), built before the install.
step "FMU binary (C API release build)"
bash scripts/build_fmu.sh
step "pip install -e .[test]"
python -m pip install -q -e ".[test]"

step "cargo fmt / clippy"
cargo fmt --all -- --check
cargo clippy --workspace --all-targets -q -- -D warnings
step "cargo test (core, sim, capi; capi's header test checks include/pmsm_fcs.h)"
# Set, the header test would rewrite the header instead of checking it.
unset PMSM_FCS_WRITE_HEADER
PROPTEST_CASES=${PROPTEST_CASES:-2000} cargo test -q -p pmsm-fcs-core -p pmsm-fcs-sim -p pmsm-fcs-capi
step "no_std build of the core and of the C API"
cargo build -q -p pmsm-fcs-core --no-default-features --lib
cargo rustc -q -p pmsm-fcs-capi --no-default-features --lib --crate-type rlib
step "ruff"
ruff check .
ruff format --check .
step "stubs match the compiled module"
python -m mypy.stubtest pmsm_fcs._core
step "pytest"
# -n auto: one pytest worker per CPU (pytest-xdist); loadgroup keeps the tests of a module
# with a module-scoped fixture on one worker (tests/conftest.py).
python -m pytest -n auto --dist loadgroup "$@"
step "documentation site (warnings are errors)"
bash scripts/docs.sh
