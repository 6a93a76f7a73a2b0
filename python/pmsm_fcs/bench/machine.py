"""Where and with what the bench's numbers were measured: the document's ``header``."""

from __future__ import annotations

import os
import platform
import subprocess
from pathlib import Path
from typing import Any, Optional

import numpy as np

from .. import _core


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo`` on Linux, else ``platform``)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith(("model name", "hardware", "processor\t: arm")):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def git_commit() -> Optional[str]:
    """The commit of the source checkout this package runs from, or None (a wheel)."""
    root = Path(__file__).resolve().parents[3]
    if not (root / "rust" / "core" / "Cargo.toml").is_file() or not (root / ".git").exists():
        return None
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, timeout=5, check=True)  # fmt: skip
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "-uno"],
                               capture_output=True, text=True, timeout=5, check=True)  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")


def header() -> dict[str, Any]:
    """Where and with what the numbers were measured."""
    build = dict(_core._build_info())
    usable: Optional[int]
    try:
        usable = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        usable = os.cpu_count()
    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "cores_usable": usable,
        "build_profile": build["profile"],
        "target_arch": build["target_arch"],
        "target_features": list(build["target_features"]),
        # The vector level of single, full and IM (chosen at run time; each search goes up
        # to its own widest, Controller.simd_levels).
        "simd_level": _core.simd_level(),
        "simd_levels": list(_core.simd_levels()),
        "version": _core.__version__,
        "commit": git_commit(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "platform": platform.platform(),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }
