"""The virtual environment in which motulator runs: ``target/motulator-venv``.

motulator needs Python >= 3.12; this project's environment may be older (3.11 on CI). So
this builds a virtual environment of a Python >= 3.12 (``PMSM_FCS_MOTULATOR_PYTHON`` if
set, else pyenv's 3.12/3.13, which this project's machines carry, else ``python3.12`` or
``python3.13`` on PATH) with motulator from PyPI, in the range the adapter supports, and
this project's wheel, built with maturin from the checkout. The one implementation of it:
tests/test_adapters_motulator.py and the documentation build (docs/conf.py, which runs
examples/motulator_drive.py there for the gallery) both call :func:`ensure`.

The venv is rebuilt when it does not import motulator in range. The wheel is rebuilt and
reinstalled when the package's sources (``rust/``, ``python/pmsm_fcs``, ``include/``, the
manifests) differ from those of the wheel installed, recorded as a digest in the venv, so
the tests and the docs in one CI run build it once.

``python scripts/motulator_venv.py`` prepares it and prints its Python.
"""

from __future__ import annotations

import glob
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENV = ROOT / "target" / "motulator-venv"
#: The motulator range the adapter supports (``pmsm_fcs.adapters.motulator.SUPPORTED``,
#: the ``motulator`` extra of pyproject.toml).
MOTULATOR_PIN = "motulator>=0.18,<0.19"
_IN_RANGE = (
    "import importlib.metadata as m; v = tuple(int(x) for x in "
    "m.version('motulator').split('.')[:2]); assert (0, 18) <= v < (0, 19)"
)
#: The digest of the sources of the wheel installed in the venv.
STAMP = VENV / "pmsm-fcs-sources.sha256"
#: What goes into the wheel (files under the directories, and the files).
SOURCES = ("rust", "python/pmsm_fcs", "include", "Cargo.toml", "Cargo.lock", "pyproject.toml")


class MotulatorVenvError(RuntimeError):
    """The venv cannot be made: no Python >= 3.12, or a step failed (its output quoted)."""


def base_python() -> str:
    """A Python >= 3.12 to make the venv with."""
    given = os.environ.get("PMSM_FCS_MOTULATOR_PYTHON")
    if given:
        return given
    home = os.path.expanduser("~")
    found = sorted(glob.glob(f"{home}/.pyenv/versions/3.12.*/bin/python"))
    found += sorted(glob.glob(f"{home}/.pyenv/versions/3.13.*/bin/python"))
    found += [p for p in (shutil.which("python3.12"), shutil.which("python3.13")) if p]
    if not found:
        raise MotulatorVenvError(
            "motulator needs Python >= 3.12 and none was found: set "
            "PMSM_FCS_MOTULATOR_PYTHON to one, or install it with pyenv (3.12 or 3.13)"
        )
    return found[0]


def run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    """``cmd``, which must succeed (else :class:`MotulatorVenvError` with its output)."""
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=1800, **kw)
    if proc.returncode != 0:
        raise MotulatorVenvError(
            f"{' '.join(cmd)} failed ({proc.returncode})\n{proc.stdout[-2000:]}\n"
            f"{proc.stderr[-3000:]}"
        )
    return proc


def sources_digest() -> str:
    """SHA-256 over the wheel's sources (paths and contents; build products left out)."""
    h = hashlib.sha256()
    files: list[Path] = []
    for name in SOURCES:
        p = ROOT / name
        files += sorted(q for q in p.rglob("*") if q.is_file()) if p.is_dir() else [p]
    for f in files:
        rel = f.relative_to(ROOT)
        if "__pycache__" in rel.parts or f.suffix in (".so", ".pyc", ".pyd"):
            continue
        h.update(str(rel).encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def ensure() -> Path:
    """The venv's Python, with motulator in range and a wheel of the current sources."""
    py = VENV / "bin" / "python"
    probe = subprocess.run([str(py), "-c", _IN_RANGE], capture_output=True) if py.exists() else None
    ok = probe is not None and probe.returncode == 0
    if not ok:
        shutil.rmtree(VENV, ignore_errors=True)
        run([base_python(), "-m", "venv", str(VENV)])
        run([str(py), "-m", "pip", "install", "-q", "--upgrade", "pip"])
        run([str(py), "-m", "pip", "install", "-q", MOTULATOR_PIN])
    digest = sources_digest()
    if STAMP.exists() and STAMP.read_text().strip() == digest:
        return py
    with tempfile.TemporaryDirectory(prefix="pmsm-fcs-wheel-") as wheels:
        run([sys.executable, "-m", "maturin", "build", "--release", "-q", "--out", wheels],
            cwd=ROOT)  # fmt: skip
        (wheel,) = Path(wheels).glob("*.whl")
        run([str(py), "-m", "pip", "install", "-q", str(wheel)])  # its dependencies
        run([str(py), "-m", "pip", "install", "-q", "--force-reinstall", "--no-deps",
             str(wheel)])  # fmt: skip
    STAMP.write_text(digest + "\n")
    return py


if __name__ == "__main__":
    try:
        print(ensure())
    except MotulatorVenvError as e:
        sys.exit(str(e))
