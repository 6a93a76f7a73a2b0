"""Building C against the C API, for ``pmsm-fcs bench --capi`` and ``tests/test_capi.py``:
the source checkout, the tools, the static library, a C compile, and the C API's codes."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Optional

from ..errors import ParameterError

#: Strategy codes of the C API (``PMSM_FCS_STRATEGY_*`` in ``include/pmsm_fcs.h``).
STRATEGY_CODES = {"single": 0, "full": 1, "im": 2, "bnb": 3, "sphere": 4}
#: ``PMSM_FCS_IM_COST_*``.
IM_COST_CODES = {"terminal": 0, "accumulated": 1}
#: ``PMSM_FCS_COST_*``: the error measure of the stage cost (spec §4), l1 the paper's.
COST_CODES = {"l1": 0, "l2": 1}


def source_root() -> Path:
    """The source checkout this package runs from; a :class:`ParameterError` otherwise."""
    root = Path(__file__).resolve().parents[3]
    needed = ("rust/capi/Cargo.toml", "include/pmsm_fcs.h", "benches/c/time_decide.c",
              "benches/c/naive_decide.c")  # fmt: skip
    if not all((root / p).is_file() for p in needed):
        raise ParameterError(
            "--capi is not available: it needs a source checkout of pmsm-fcs (rust/capi, "
            f"include/pmsm_fcs.h), not an installed wheel (package at {root})"
        )
    return root


def _tool(name: str) -> str:
    path = shutil.which(os.environ.get(name.upper(), name))
    if path is None:
        raise ParameterError(f"--capi is not available: {name!r} is not on PATH")
    return path


def target_dir(root: Path) -> Path:
    """Cargo's target directory (``CARGO_TARGET_DIR`` or ``root/target``)."""
    env = os.environ.get("CARGO_TARGET_DIR")
    return Path(env) if env else root / "target"


def build_library(root: Optional[Path] = None) -> Path:
    """Builds the C API's static library in release mode; returns the ``.a`` path."""
    root = root or source_root()
    subprocess.run([_tool("cargo"), "build", "--release", "-q", "-p", "pmsm-fcs-capi"],
                   cwd=root, check=True)  # fmt: skip
    lib = target_dir(root) / "release" / "libpmsm_fcs_capi.a"
    if not lib.is_file():
        raise ParameterError(f"cargo built no static library at {lib}")
    return lib


def native_libs() -> list[str]:
    """What a static Rust library with std needs from the system when linked from C
    (``rustc --print native-static-libs`` on the platforms we build on)."""
    if sys.platform == "darwin":
        return ["-lSystem", "-lc", "-lm"]
    return ["-lgcc_s", "-lutil", "-lrt", "-lpthread", "-lm", "-ldl", "-lc"]


def compile_c(sources: Sequence[Path], out: Path, lib: Path, root: Optional[Path] = None,
              opt: str = "-O2") -> Path:  # fmt: skip
    """Compiles C99 ``sources`` with every warning an error and links them to ``lib``."""
    root = root or source_root()
    cmd = [_tool("cc"), "-std=c99", opt, "-Wall", "-Wextra", "-Werror", "-pedantic",
           "-I", str(root / "include"), *map(str, sources), str(lib), *native_libs(),
           "-o", str(out)]  # fmt: skip
    subprocess.run(cmd, check=True, cwd=root)
    return out
