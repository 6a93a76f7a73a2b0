"""Every script in examples/ runs as is."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

#: Subprocesses and whole builds: part of the slow set (deselect with -m 'not slow').
pytestmark = pytest.mark.slow

#: motulator needs Python >= 3.12: its example runs in the environment that
#: tests/test_adapters_motulator.py builds, where its output and figure are checked.
OTHER_PYTHON = {"motulator_drive.py"}
EXAMPLES = sorted(
    p
    for p in (Path(__file__).parent.parent / "examples").glob("*.py")
    if p.name not in OTHER_PYTHON
)


def test_there_are_examples():
    assert EXAMPLES


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(script, tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg", "PMSM_FCS_EXAMPLE_OUT": str(tmp_path)}
    proc = subprocess.run(
        [sys.executable, str(script)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.strip(), "an example should say what it did"
    # Every example saves its figure there, which the documentation gallery shows.
    assert [p.stat().st_size > 10_000 for p in tmp_path.glob("*.png")] == [True]
