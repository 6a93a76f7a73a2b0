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
# Two lanes side by side. The release builds, the FMU binary (pmsm-fcs export-fmu,
# tests/test_fmu.py) and the editable install, spend most of their time in single-threaded
# steps (one codegen unit, fat LTO) under cargo's lock on target/release; the Rust checks
# build in target/debug under another lock and fill the second CPU. The build lane's log is
# printed when it ends (also when it fails); nothing below needs it before then.
BUILD_LOG=$(mktemp)
(
  _STEP_NAME=  # the steps of this lane are timed in its own log
  step "FMU binary (C API release build)"
  bash scripts/build_fmu.sh
  step "pip install -e .[test]"
  python -m pip install -q -e ".[test]"
  _step_end
) >"$BUILD_LOG" 2>&1 &
BUILD_PID=$!
trap '_step_end; kill "$BUILD_PID" 2>/dev/null || true' EXIT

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
step "waiting for the build lane (FMU binary, pip install -e)"
BUILD_OK=0
wait "$BUILD_PID" || BUILD_OK=$?
sed 's/^/  [build] /' "$BUILD_LOG"
rm -f "$BUILD_LOG"
[ "$BUILD_OK" = 0 ] || { echo "the build lane failed (exit $BUILD_OK)"; exit 1; }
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
