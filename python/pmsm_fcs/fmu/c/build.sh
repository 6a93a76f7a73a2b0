#!/bin/sh
# Builds the FMU's binary from these C sources and the pmsm-fcs C API library.
#
#   sh build.sh LIBPMSM_FCS_CAPI OUT
#
# LIBPMSM_FCS_CAPI: libpmsm_fcs_capi.a of the same pmsm-fcs version, built for the target
#   from the pmsm-fcs source with Rust (cargo build --release -p pmsm-fcs-capi
#   [--target TRIPLE]; it lands in target/[TRIPLE/]release/).
# OUT: binaries/<platform>/pmsm_fcs_fmu.so inside the unzipped FMU (linux64 for x86-64
#   Linux), the name being the modelIdentifier of modelDescription.xml.
# CC (default cc): a C99 compiler for the target. PMSM_FCS_INCLUDE (default: this folder):
#   where pmsm_fcs.h is. The link flags are GNU ld's (Linux); the libraries after the
#   archive are what the Rust standard library needs there (rustc --print
#   native-static-libs). Only the fmi2* functions and pmsm_fcs_fmu_* are exported.
set -eu
HERE=$(cd "$(dirname "$0")" && pwd)
LIB=$1
OUT=$2
mkdir -p "$(dirname "$OUT")"
${CC:-cc} -std=c99 -O2 -fPIC -shared -fvisibility=hidden -Wall -Wextra \
  -I"$HERE" -I"$HERE/fmi2" -I"${PMSM_FCS_INCLUDE:-$HERE}" \
  "$HERE/fmi2.c" "$HERE/lifecycle.c" "$HERE/variables.c" "$HERE/resources.c" \
  "$LIB" -o "$OUT" -Wl,--exclude-libs,ALL -Wl,--gc-sections -Wl,-z,defs -s \
  -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc
