"""scripts/compare_verdicts.py: the seed-rerun check of issue 23 (rows paired by name)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "compare_verdicts.py"


def _run(tmp_path: Path, a: dict, b: dict) -> subprocess.CompletedProcess:
    pa, pb = tmp_path / "a.json", tmp_path / "b.json"
    pa.write_text(json.dumps(a))
    pb.write_text(json.dumps(b))
    return subprocess.run([sys.executable, str(SCRIPT), str(pa), str(pb)],
                          capture_output=True, text=True)  # fmt: skip


def _rows(*cells: tuple[float, str]) -> dict:
    return {"td": [{"f_sw_hz": f, "vs_base": {"x": {"verdict": v}}} for f, v in cells]}


def test_a_tie_is_not_a_flip_and_rows_pair_by_frequency(tmp_path):
    # The second run lacks the 2 kHz row: the 4 kHz rows still pair up.
    a = _rows((2000.0, "lower"), (4000.0, "not resolved"))
    b = _rows((4000.0, "higher"))
    out = _run(tmp_path, a, b)
    assert out.returncode == 0, out.stdout
    assert "0 agree" not in out.stdout and "1 move to or from a tie, 0 flip" in out.stdout
    assert "td[f_sw_hz=4000]" in out.stdout and "one file only" in out.stdout


def test_a_flip_fails(tmp_path):
    out = _run(tmp_path, _rows((4000.0, "lower")), _rows((4000.0, "higher")))
    assert out.returncode == 1
    assert "FLIPS: /td[f_sw_hz=4000]/vs_base/x: lower -> higher" in out.stdout
