"""``pmsm-fcs reproduce --quick`` (run once for the module, about 20 s) and ``simulate``:
files written, the results.json schema, figures referenced, findings computed from the
numbers rather than canned."""

from __future__ import annotations

import copy
import json
import re

import numpy as np
import pytest

from pmsm_fcs import cli, report
from pmsm_fcs import simulation as sim

RUN_KEYS = {"scenario", "window", "variant", "label", "strategy", "horizon", "im_cost",
            "speed_loop", "eso", "ts", "load_nm", "t0", "t1", "metrics"}  # fmt: skip
METRIC_KEYS = {"thd50", "td", "f_sw_hz", "speed_ripple_pp_rpm", "torque_ripple_std_nm",
               "e_max_rpm", "t_c_s"}  # fmt: skip
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    assert cli.main(["reproduce", "--quick", "--out", str(out), "--no-progress"]) == 0
    doc = json.loads((out / "results.json").read_text())
    return out, doc, (out / "report.md").read_text()


def test_reproduce_writes_report_json_and_figures(quick):
    out, doc, md = quick
    figures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert {"fig4_steady.png", "fig5_load_step.png", "fig8_experiment.png",
            "ts_sweep.png"} <= set(figures)  # fmt: skip
    for name in figures:
        data = (out / name).read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 10_000, name
    for heading in ("## Findings", "## 1. Steady state", "## 2. Steady state at zero load",
                    "## 3. Load step", "## 4. Experiment-like", "## 5. THD at a 50 Hz",
                    "## 6. Sample times", "## results.json"):  # fmt: skip
        assert heading in md
    assert doc["quick"] is True and doc["periods_simulated"] > 0
    assert doc["elapsed_s"] < 120.0  # generous: the brief's budget is one minute


def test_results_json_schema(quick):
    _, doc, _ = quick
    runs = doc["runs"]
    assert len(runs) >= len(report.plan(True))
    for run in runs:
        assert RUN_KEYS <= set(run), run.keys()
        m = run["metrics"]
        assert METRIC_KEYS <= set(m)
        assert run["speed_loop"] in ("pi", "eso") and run["im_cost"] in ("terminal", "accumulated")
        assert run["strategy"] in ("single", "im", "full") and run["ts"] > 0
        for key in ("thd50", "td"):
            if m[key] is not None:
                assert set(m[key]) == {"a", "b", "c"}
                assert all(v is None or 0.0 < v < 100.0 for v in m[key].values())
        if run["window"].startswith("step"):  # load events
            assert m["thd50"] is None and isinstance(m["e_max_rpm"], float)
            assert m["speed_ripple_pp_rpm"] is None
        else:
            assert m["e_max_rpm"] is None and m["t_c_s"] is None
            assert m["f_sw_hz"] > 1000.0 and m["torque_ripple_std_nm"] > 0.0
    # Every paper controller at every sample time, at 5 N m.
    for key in report.MAIN:
        for ts in report.SAMPLE_TIMES:
            m = report.find(runs, "steady", key, "load", ts)
            assert m is not None and all(m["thd_valid"].values()), (key, ts)
    # No load: the fundamental is ~0 and THD is flagged, not printed.
    m = report.find(runs, "steady", "mpcc", "no_load")
    assert m["thd50"] == {"a": None, "b": None, "c": None} and not any(m["thd_valid"].values())
    # A load step to 2 N m gives a dip below the reference.
    assert report.find(runs, "experiment", "im", "step_up")["e_max_rpm"] < 0.0


def test_report_tables_print_the_json_numbers(quick):
    _, doc, md = quick
    m = report.find(doc["runs"], "steady", "mpcc", "load")
    row = next(line for line in md.splitlines() if line.startswith("| MPCC |"))
    assert report._abc(m["thd50"]) in row and "1.034 / 1.046 / 1.040" in row
    m = report.find(doc["runs"], "experiment", "im_dc", "step_up")
    assert f"{m['e_max_rpm']:.2f}" in md


def test_verdicts():
    assert report._verdict(-30.0, -24.0) == "reproduces"
    assert report._verdict(-5.0, -24.0) == "reproduces in direction, not in size"
    assert report._verdict(10.0, -24.0) == "does not reproduce"
    assert report._verdict(None, -24.0).startswith("cannot")


def test_findings_follow_the_numbers(quick):
    _, doc, _ = quick
    runs = copy.deepcopy(doc["runs"])
    im = report.find(runs, "steady", "im", "load")
    mp = report.find(runs, "steady", "mpcc", "load")
    # Make IM's THD half of MPCC's: the sentence must turn into "reproduces".
    im["thd50"] = {ph: 0.5 * v for ph, v in mp["thd50"].items()}
    text = report.findings(runs, quick=True)[0]
    assert text.startswith("**THD, IM MPCC against MPCC") and "reproduces." in text
    assert "-50.0 %" in text
    im["thd50"] = {ph: 2.0 * v for ph, v in mp["thd50"].items()}
    assert "does not reproduce" in report.findings(runs, quick=True)[0]
    # Within the window-to-window scatter a difference is not claimed either way.
    im["thd50_spread"] = mp["thd50_spread"]
    assert "not resolved" in report.findings(runs, quick=True)[0]


def test_simulate_command(tmp_path, capsys):
    npz, csv = tmp_path / "run.npz", tmp_path / "run.csv"
    argv = ["simulate", "--scenario", "experiment", "--quick", "--strategy", "im", "--horizon",
            "2", "--eso", "--t-end", "0.3", "--out", str(npz), "--csv", str(csv)]  # fmt: skip
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert "experiment" in out and "periods" in out and "no_load: THD50" in out
    r = sim.Results.load_npz(npz)
    assert len(r) == 10_000 and r.metadata["speed_loop"] == "eso"
    assert r.metadata["strategy"] == "im" and r.metadata["horizon"] == 2
    assert np.all(np.isfinite(r.w_m)) and csv.stat().st_size > 100_000
    with pytest.raises(SystemExit):
        cli.main(["simulate", "--scenario", "nope", "--out", str(npz)])
    with pytest.raises(SystemExit):
        cli.main(["simulate", "--scenario", "steady", "--mismatch", "x=2", "--out", str(npz)])
    # A bad value is an error message and exit code 2, not a traceback.
    bad = ["simulate", "--scenario", "steady", "--mismatch", "ld=-1", "--out", str(npz)]
    assert cli.main(bad) == 2
    assert "ld = " in capsys.readouterr().err
