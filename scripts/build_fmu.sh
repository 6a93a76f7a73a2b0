#!/usr/bin/env bash
# Builds the FMU's binary for this platform into python/pmsm_fcs/fmu/_built/ (not
# committed): the C wrapper python/pmsm_fcs/fmu/c/ linked with the C API's static library
# (rust/capi), and a copy of include/pmsm_fcs.h for the FMU's sources/. `pmsm-fcs
# export-fmu` packs them; the wheel ships them ([tool.maturin] include). scripts/test.sh
# and scripts/wheel_check.sh run this before they install or build the package.
set -euo pipefail
cd "$(dirname "$0")/.."
TARGET=${CARGO_TARGET_DIR:-target}
cargo build -q --release -p pmsm-fcs-capi
OUT=python/pmsm_fcs/fmu/_built
mkdir -p "$OUT/linux64"
PMSM_FCS_INCLUDE=include sh python/pmsm_fcs/fmu/c/build.sh \
  "$TARGET/release/libpmsm_fcs_capi.a" "$OUT/linux64/pmsm_fcs_fmu.so"
cp include/pmsm_fcs.h "$OUT/pmsm_fcs.h"
echo "FMU binary: $OUT/linux64/pmsm_fcs_fmu.so"
