"""``pmsm-fcs reproduce --quick`` (run once for the module with its default ensembles, and
once with ``--ensemble 1``, the single runs of earlier versions) and ``simulate``: files
written, the results.json schema with every metric's statistics and every run's settings,
figures referenced (PNG and SVG), verdicts that follow the stated rule from the intervals and
do not change with the ensemble seed; the studies beyond the paper (Pareto, agreement,
robustness, the speed-loop bandwidth)."""

from __future__ import annotations

import copy
import json
import re

import numpy as np
import pytest

import pmsm_fcs as pf
from pmsm_fcs import cli
from pmsm_fcs import simulation as sim
from pmsm_fcs.analysis import pareto as fronts
from pmsm_fcs.analysis import statistics
from pmsm_fcs.experiments import agreement, ensemble, paper, pareto, robustness, sensitivity
from pmsm_fcs.report import findings as findings_text
from pmsm_fcs.report import paper as report

RUN_KEYS = {
    "scenario",
    "window",
    "variant",
    "label",
    "strategy",
    "horizon",
    "im_cost",
    "speed_loop",
    "eso",
    "ts",
    "load_nm",
    "t0",
    "t1",
    "metrics",
}
METRIC_KEYS = {
    "thd50",
    "td",
    "f_sw_hz",
    "speed_ripple_pp_rpm",
    "torque_ripple_std_nm",
    "e_max_rpm",
    "t_c_s",
}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


# Session-scoped (used here only): the module's tests can go to any xdist worker.
@pytest.fixture(scope="session")
def quick(quick_reproduction):
    """``reproduce --quick``, run once for the session (tests/conftest.py)."""
    out, doc, md, _ = quick_reproduction
    return out, copy.deepcopy(doc), md


@pytest.fixture(scope="session")
def quick1(quick_reproduction1):
    """``reproduce --quick --ensemble 1``: one run per row, member 0 (theta_e0 = 0), run once
    for the session (tests/conftest.py)."""
    out, doc = quick_reproduction1
    return out, copy.deepcopy(doc)


@pytest.mark.slow
def test_reproduce_writes_report_json_and_figures(quick):
    out, doc, md = quick
    figures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert {"fig4_steady.png", "fig5_load_step.png", "fig8_experiment.png", "ts_sweep.png"} <= set(
        figures
    )
    assert {"spectrum_steady.png", "spectrum_50hz.png", "thd_spread.png", "sensitivity.png"} <= set(
        figures
    )
    for name in figures:
        data = (out / name).read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 10_000, name
        svg = (out / name).with_suffix(".svg").read_text()
        assert svg.lstrip().startswith("<?xml") and "<svg" in svg, name
    assert sorted(doc["files"]) == sorted(
        p.name for p in out.iterdir() if p.suffix != ".md" and p.name != "results.json"
    )
    for heading in (
        "## Findings",
        "## 1. Steady state",
        "## 2. Steady state at zero load",
        "## 3. Load step",
        "## 4. Experiment-like",
        "## 5. THD at a 50 Hz",
        "## 6. Sample times",
        "## 10. The load-step dip against the speed-loop bandwidth",
        "## results.json",
    ):
        assert heading in md
    assert doc["quick"] is True and doc["periods_simulated"] > 0
    assert doc["elapsed_s"] > 0.0


@pytest.mark.slow
def test_results_json_schema(quick):
    _, doc, _ = quick
    runs = doc["runs"]
    assert len(runs) >= len(paper.plan(True))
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
    for key in paper.MAIN:
        for ts in paper.SAMPLE_TIMES:
            m = paper.find(runs, "steady", key, "load", ts)
            assert m is not None and all(m["thd_valid"].values()), (key, ts)
    # No load: the fundamental is ~0 and THD is flagged, not printed.
    m = paper.find(runs, "steady", "mpcc", "no_load")
    assert m["thd50"] == {"a": None, "b": None, "c": None} and not any(m["thd_valid"].values())
    # A load step to 2 N m gives a dip below the reference.
    assert paper.find(runs, "experiment", "im", "step_up")["e_max_rpm"] < 0.0


@pytest.mark.slow
def test_report_tables_print_the_json_numbers(quick):
    _, doc, md = quick
    m = paper.find(doc["runs"], "steady", "mpcc", "load")
    row = next(line for line in md.splitlines() if line.startswith("| MPCC |"))
    assert report._abc(m["thd50"]) in row and "1.034 / 1.046 / 1.040" in row
    m = paper.find(doc["runs"], "experiment", "im_dc", "step_up")
    assert f"{m['e_max_rpm']:.2f}" in md


def test_verdicts_follow_the_rule_on_the_intervals():
    """``compare`` applies the one rule per phase and on the mean of the phases."""

    def rec(values_by_phase, dev=0.0):
        stats = {"thd50": {ph: statistics.summary(v) for ph, v in values_by_phase.items()}}
        per = [statistics.mean(t) for t in zip(*values_by_phase.values())]
        stats["thd50"]["mean_abc"] = statistics.summary(per)
        stats["speed_mean_dev_rpm"] = statistics.summary([dev] * len(per))
        return {"stats": stats, "metrics": {"speed_mean_dev_rpm": dev}}

    low = rec({ph: [1.0, 1.1, 0.9, 1.05] for ph in "abc"})
    high = rec({ph: [2.0, 2.2, 1.9, 2.1] for ph in "abc"})
    c = findings_text.compare(low, high, "thd50", -24.0)
    assert {v["verdict"] for v in c.values()} == {"reproduces"} and set(c) == {*"abc", "mean"}
    c = findings_text.compare(high, low, "thd50", -24.0)
    assert {v["verdict"] for v in c.values()} == {"does not reproduce"}
    mixed = rec({"a": [0.5, 1.5, 2.5, 1.0], "b": [1.0, 1.1, 0.9, 1.05], "c": [1.0, 1.1, 0.9, 1.0]})
    c = findings_text.compare(mixed, high, "thd50", -24.0)
    assert c["a"]["verdict"] == "not resolved" and c["b"]["verdict"] == "reproduces"
    drifting = rec({ph: [1.0, 1.1, 0.9, 1.05] for ph in "abc"}, dev=-3.0)
    c = findings_text.compare(drifting, high, "thd50", -24.0)
    assert c["mean"]["verdict"] == "not comparable" and "not steady" in c["mean"]["reason"]


@pytest.mark.slow
def test_findings_follow_the_numbers(quick):
    _, doc, _ = quick
    runs = copy.deepcopy(doc["runs"])
    im = paper.find_record(runs, "steady", "im", "load")
    mp = paper.find_record(runs, "steady", "mpcc", "load")

    def scale(k):  # IM's members := k times MPCC's, per phase and on the mean
        for ph in (*"abc", "mean_abc"):
            vals = [k * v for v in mp["stats"]["thd50"][ph]["values"]]
            im["stats"]["thd50"][ph] = statistics.summary(vals)

    scale(0.5)
    text = report.findings(runs, quick=True)[0]
    assert text.startswith("**THD, IM MPCC against MPCC") and ": reproduces**" in text
    assert "-50.0 % [" in text
    scale(2.0)
    assert ": does not reproduce**" in report.findings(runs, quick=True)[0]
    # Members that straddle MPCC's: the interval of the difference contains 0.
    for ph in (*"abc", "mean_abc"):
        m = mp["stats"]["thd50"][ph]["values"]
        im["stats"]["thd50"][ph] = statistics.summary(
            [v * f for v, f in zip(m, (0.5, 1.5, 0.7, 1.3))]
        )
    assert ": not resolved**" in report.findings(runs, quick=True)[0]


def test_simulate_command(tmp_path, capsys):
    npz, csv = tmp_path / "run.npz", tmp_path / "run.csv"
    argv = [
        "simulate",
        "--scenario",
        "experiment",
        "--quick",
        "--strategy",
        "im",
        "--horizon",
        "2",
        "--eso",
        "--t-end",
        "0.3",
        "--out",
        str(npz),
        "--csv",
        str(csv),
    ]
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
    # A factor outside what can be simulated is refused by the parser, with the range.
    with pytest.raises(SystemExit) as exit_:
        cli.main(["simulate", "--scenario", "steady", "--mismatch", "ld=-1", "--out", str(npz)])
    assert exit_.value.code == 2
    assert "FACTOR -1 is not allowed: expected from 0.01 to 100" in capsys.readouterr().err
    # A value the parser cannot judge alone is an error message and exit code 2, no traceback.
    bad = ["simulate", "--scenario", "steady", "--t-end", "1e-6", "--out", str(npz)]
    assert cli.main(bad) == 2
    assert "t_end = 1e-06 is not allowed" in capsys.readouterr().err


# -- the studies beyond the paper (equal switching frequency, what degrades) ------------------
@pytest.mark.slow
def test_report_holds_the_studies_with_their_figures(quick):
    out, doc, md = quick
    for heading in (
        "## 7. THD against switching frequency",
        "## 8. Does the IM search",
        "## 9. Model mismatch and sensor faults",
    ):
        assert heading in md
    for name in ("pareto.png", "robustness.png"):
        assert f"]({name})" in md
        data = (out / name).read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 10_000, name
    assert {"pareto", "agreement", "robustness", "executor", "engine"} <= set(doc)
    assert doc["engine"] in ("rust", "python") and doc["executor"]


@pytest.mark.slow
def test_pareto_points_fronts_and_the_equal_fsw_table(quick):
    _, doc, md = quick
    pa = doc["pareto"]
    l1 = {"single", "im2", "im2_dc", "full2", "full3", "bnb5"}
    keys = l1 | set(pareto.L2_KEYS)
    assert pa["bnb_available"] is True
    assert pa["curves"] == list(pareto.L1_KEYS + pareto.L2_KEYS)
    n_ts = {k: len(pa["l2"]["quick_ts"].get(k, pa["grid"]["ts"])) for k in keys}
    assert pa["l2"]["quick_ts"] == {"sphere10_l2": [30e-6, 60e-6]}
    assert len(pa["points"]) == sum(n_ts.values()) * len(pa["grid"]["c"])
    for p in pa["points"]:
        assert p["f_sw_hz"] > 0.0
        if p["holds"]:
            assert 0.0 < p["thd50"] <= p["td"] < 100.0 and abs(p["speed_mean_dev_rpm"]) <= 2.0
        else:
            assert p["thd50"] is None and p["reason"]
    # A larger switching weight at the same Ts switches less (the sweep does what it says).
    for key in keys:
        for ts in pa["l2"]["quick_ts"].get(key, pa["grid"]["ts"]):
            f = [p["f_sw_hz"] for p in pa["points"] if p["curve"] == key and p["ts"] == ts]
            assert f[0] > f[-1], (key, ts)
    # The table is the fronts read at the target frequencies, and "best" is their minimum.
    for m in ("thd50", "td"):
        assert pa["equal_fsw"][m], m
        for row in pa["equal_fsw"][m]:
            for key, v in row["values"].items():
                assert v == fronts.at([tuple(x) for x in pa["fronts"][m][key]], row["f_sw_hz"])
            have = {k: v for k, v in row["values"].items() if v is not None}
            assert row["best"] == min(have, key=have.get) and row["best"] in row["tied"]
    row = pa["equal_fsw"]["td"][0]
    assert f"| {row['f_sw_hz'] / 1e3:.1f} | " in md
    # The l1 table compares the l1 curves only; the l2 one reads the l2 fronts, and each
    # verdict is the sign of its Welch interval (an ensemble here).
    assert all(set(r["values"]) <= l1 for m in ("thd50", "td") for r in pa["equal_fsw"][m])
    l2 = pa["l2"]
    assert l2["base"] == "single_l2" and l2["curves"] == list(pareto.L2_KEYS)
    for m in ("thd50", "td"):
        assert l2["equal_fsw"][m], m
        for row in l2["equal_fsw"][m]:
            for key, v in row["values"].items():
                assert v == fronts.at([tuple(x) for x in pa["fronts"][m][key]], row["f_sw_hz"])
            for key, vs in row["vs_base"].items():
                base = row["values"]["single_l2"]
                assert vs["rel"] == pytest.approx(100 * (row["values"][key] / base - 1))
                lo, hi = vs["rel_ci95"]
                assert lo <= hi
                want = "lower" if hi < 0 else "higher" if lo > 0 else "not resolved"
                assert vs["verdict"] == want
    hits = l2["budget_hit_fraction"]
    assert set(hits) == {"sphere5_l2", "sphere10_l2"} and all(0 <= v <= 1 for v in hits.values())
    assert "### Long horizons at the squared cost" in md
    assert "**Long horizons at the squared cost, TD, against single step (l2)" in md


def test_pareto_front_and_interpolation():
    pts = [(1.0, 5.0), (2.0, 3.0), (2.0, 4.0), (3.0, 3.5), (4.0, 1.0), (0.5, 9.0)]
    assert fronts.front(pts) == [(0.5, 9.0), (1.0, 5.0), (2.0, 3.0), (4.0, 1.0)]
    fr = fronts.front(pts)
    assert fronts.at(fr, 3.0) == pytest.approx(2.0) and fronts.at(fr, 1.0) == 5.0
    assert fronts.at(fr, 0.4) is None and fronts.at(fr, 4.1) is None and fronts.at([], 1.0) is None
    assert fronts.front([(1.0, float("nan")), (2.0, 1.0)]) == [(2.0, 1.0)]
    assert fronts.weights(fr, 3.0) == (2, 0.5) and fronts.weights(fr, 4.0) == (2, 1.0)
    assert fronts.weights(fr, 0.4) is None and fronts.weights([], 1.0) is None
    m = pf.MotorParams.paper()
    assert pareto.lambda_sw(m, 30e-6, 0.5) == pytest.approx(0.5 * (2 / 3) * 311 * 30e-6 / 8.5e-3)


@pytest.mark.slow
def test_agreement_table(quick):
    _, doc, md = quick
    rows = doc["agreement"]["rows"]
    assert {(r["horizon"], r["im_cost"]) for r in rows} == {
        (h, c) for h in (2, 3) for c in ("terminal", "accumulated")
    }
    for r in rows:
        # The method's check: IM re-deciding the logged periods gives its logged decisions.
        assert r["replayed"] == 1.0
        for c in agreement.CLASSES:
            assert r["periods"][c] > 0 and 0.0 <= r["agree"][c] <= 1.0, (r, c)
    run = doc["agreement"]["runs"][0]
    assert run["classes"]["all"]["n"] == run["periods"]
    term = next(r for r in rows if r["horizon"] == 2 and r["im_cost"] == "terminal")
    assert f"{100 * term['agree']['steady']:.1f}" in md


@pytest.mark.slow
def test_robustness_table_and_what_degrades(quick):
    _, doc, md = quick
    rb = doc["robustness"]
    assert len(rb["runs"]) == len(robustness.CONTROLLERS) * len(robustness.FAULTS)
    by = {(r["fault"], r["controller"]): r for r in rb["runs"]}
    for key, changes in rb["changes"].items():
        fault, c = key.split("/")
        for m, ch in changes.items():
            assert ch["degrades"] == robustness.degrades(m, by[(fault, c)], by[("clean", c)])
    # Halving J (the speed loop's tuning) deepens every controller's dip, and section 9 says so.
    for c in robustness.CONTROLLERS:
        assert by[("j_x0.5", c)]["e_max_abs_rpm"] > 1.2 * by[("clean", c)]["e_max_abs_rpm"]
    assert "**J x0.5:** degrades" in md and "|e_max| (MPCC" in md


def test_degrades_rule():
    clean = {"td": 5.0, "thd50": 1.0, "thd50_range_a": [0.9, 1.3], "t_c_s": 0.03, "settled": True}
    assert robustness.degrades("td", {"td": 5.6}, clean)
    assert not robustness.degrades("td", {"td": 5.4}, clean)  # within 10 %
    assert not robustness.degrades("td", {"td": 2.0}, clean)  # better
    assert not robustness.degrades("thd50", {"thd50": 1.2}, clean)  # inside the scatter
    assert robustness.degrades("thd50", {"thd50": 1.4}, clean)
    lost = {"t_c_s": None, "settled": False}
    assert robustness.degrades("t_c_s", lost, clean)  # no recovery within the run
    assert not robustness.degrades("t_c_s", lost, dict(clean, **lost))  # nor had the clean one


@pytest.mark.slow
def test_unsteady_rows_say_so_and_experiments_are_not_compared(quick):
    _, doc, md = quick
    runs = copy.deepcopy(doc["runs"])
    im = paper.find_record(runs, "steady", "im", "load")
    mp = paper.find_record(runs, "steady", "mpcc", "load")
    im["stats"]["speed_mean_dev_rpm"]["values"][1] = -3.0  # one member still drifting
    c = findings_text.compare(im, mp, "thd50", -24.0)
    assert c["mean"]["verdict"] == "not comparable" and "3.0 rpm" in c["mean"]["reason"]
    # IM MPCC+DC (paper's gains) has not settled in the Table 2 window: no number beside the
    # paper's, in the table itself.
    dc = paper.find_record(doc["runs"], "steady", "im_dc", "load")
    assert abs(dc["metrics"]["speed_mean_dev_rpm"]) > 2.0
    section1 = md.split("## 1. Steady state")[1].split("## 2.")[0]
    row = next(line for line in section1.splitlines() if line.startswith("| IM MPCC+DC |"))
    cells = row.split("|")[2:-1]
    assert cells[0].strip() == "not steady" and cells[1].strip() == "not steady"
    assert report._abc(dc["metrics"]["thd50"]) not in row
    assert "0.737 / 0.776 / 0.759" in row
    # The rig's numbers (offsets, 50 Hz THD) against a noiseless simulation: not compared.
    assert "offset at 1000 rpm, zero load, IM against MPCC: not comparable: noiseless" in md
    assert "THD at 50 Hz, IM against MPCC: not comparable: noiseless simulation" in md


@pytest.mark.slow
def test_reproduce_on_a_dask_cluster_gives_the_same_report_numbers(quick1, tmp_path):
    distributed = pytest.importorskip("distributed")
    _, doc = quick1  # ran on local processes
    out = tmp_path / "dask"
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        argv = ["reproduce", "--quick", "--ensemble", "1", "--out", str(out), "--no-progress",
                "--scheduler", cluster.scheduler_address]  # fmt: skip
        assert cli.main(argv) == 0
    text = (out / "results.json").read_text()
    assert "Infinity" not in text and "NaN" not in text  # strict JSON
    other = json.loads(text)
    assert other["executor"].startswith("Dask cluster at tcp://")
    for key in ("runs", "pareto", "agreement", "robustness", "sensitivity", "periods_simulated",
                "engine", "ensemble"):  # fmt: skip
        assert other[key] == doc[key], key


#: Keys whose values describe the run, not its numbers (timing, version, executor).
VOLATILE = {"elapsed_s", "version", "executor", "engine"}


#: Tolerance of a float of results.json against the fixture. The simulation is Rust's and
#: bit-exact on any CPU (tests/test_simd.py checks every vector level against the baseline),
#: but every number here passes through numpy after it (FFTs, means, standard deviations,
#: fits), whose kernels are picked by CPU (SSE, AVX2, AVX-512; OpenBLAS likewise) and round
#: differently: measured between AVX-512, AVX2 and the Sandybridge/SSE baseline
#: (NPY_DISABLE_CPU_FEATURES, OPENBLAS_CORETYPE), 2,298 of the quick run's ~38,700 numbers
#: differ, by at most 1.6e-14 of max(|value|, 1). The unit of comparison is
#: max(|value|, 1) because the metrics are in units where the drive's quantities are of
#: order 1 or more (%, rpm, N m, Hz, A): a float below 1 is a spread or a difference of such
#: values (a standard deviation across sub-windows, a relative scatter, ``worse_by``) and
#: carries their rounding, not its own. 1e-12 is 60 times the measured worst and some 4,500
#: ulps, far below any change of behaviour (one different decision moves a metric by more
#: than 1e-9).
FLOAT_TOLERANCE = 1e-12


def _fixture_mismatches(expected, got, path=""):
    """Where ``got`` departs from ``expected`` on the keys and list entries ``expected`` has
    (later versions add keys and entries): the structure (keys, kinds) and every string,
    bool, None and integer exactly (counts are the Rust engine's, the same on any CPU);
    floats within :data:`FLOAT_TOLERANCE`."""
    if isinstance(expected, dict):
        if not isinstance(got, dict):
            yield path, expected, got
            return
        for key, value in expected.items():
            if key in VOLATILE:
                continue
            if key not in got:
                yield f"{path}/{key}", value, "missing"
            else:
                yield from _fixture_mismatches(value, got[key], f"{path}/{key}")
    elif isinstance(expected, list):
        if not isinstance(got, list) or len(got) < len(expected):  # entries may be added
            yield path, expected, got
            return
        for i, (e, g) in enumerate(zip(expected, got)):
            yield from _fixture_mismatches(e, g, f"{path}[{i}]")
    elif isinstance(expected, float) and type(got) is float:
        scale = max(abs(expected), abs(got), 1.0)
        if not (abs(expected - got) <= FLOAT_TOLERANCE * scale):  # NaN compares unequal
            yield path, expected, got
    elif type(expected) is not type(got) or expected != got:
        yield path, expected, got


def test_the_fixture_comparison_is_exact_where_it_must_be():
    """The comparison itself: a float within the tolerance passes, one beyond it, an
    integer off by one, a changed string, a missing list entry or key all fail."""
    doc = {"a": [1.0, 2, "x", None, True], "b": {"std": 1e-4, "n": 3}, "elapsed_s": 1.0}
    assert not list(_fixture_mismatches(doc, copy.deepcopy(doc)))
    near = copy.deepcopy(doc)
    near["a"][0] = 1.0 + 1e-14
    near["b"]["std"] = 1e-4 + 1e-14  # a spread: its rounding is that of order-1 values
    near["elapsed_s"] = 5.0  # volatile
    assert not list(_fixture_mismatches(doc, near))
    for change in (
        lambda d: d["a"].__setitem__(0, 1.0 + 1e-10),
        lambda d: d["a"].__setitem__(1, 3),
        lambda d: d["a"].__setitem__(1, 2.0),  # an integer count became a float
        lambda d: d["a"].__setitem__(2, "y"),
        lambda d: d["a"].__setitem__(3, 0.0),
        lambda d: d["a"].__setitem__(4, False),
        lambda d: d["a"].pop(),
        lambda d: d["b"].pop("n"),
        lambda d: d["b"].__setitem__("std", float("nan")),
    ):
        bad = copy.deepcopy(doc)
        change(bad)
        assert list(_fixture_mismatches(doc, bad)), bad


def added_periods(doc):
    """The periods of the runs added to the quick reproduction since the fixture was first
    recorded (the sensitivity study, the Pareto study's l2 curves, the yardstick's FOC runs,
    the regime map): the fixture's ``periods_simulated`` is stored without them
    (``tests/fixtures/record_quick_results.py`` uses this too)."""
    added = sum(p["periods"] for p in doc["sensitivity"]["points"])
    added += sum(p["periods"] for p in doc["pareto"]["points"] if p["curve"] in pareto.L2_KEYS)
    added += sum(p["periods"] for p in doc["yardstick"]["foc"])
    return added + sum(p["periods"] for p in doc["regime"]["points"])


@pytest.mark.slow
def test_quick_results_equal_the_recorded_fixture(quick1):
    """The numbers of ``reproduce --quick --ensemble 1`` stay those recorded before the
    restructuring (``tests/fixtures/reproduce_quick_results.json``) on every key the fixture
    has: a one-member ensemble is the single run of earlier versions, and a refactoring that
    changes a result is a behaviour change and must say so by updating the fixture. Counts,
    flags and text are compared exactly, floats within :data:`FLOAT_TOLERANCE` (what numpy
    computes differs in the last bits between CPUs; CI runs this test a second time on the
    baseline kernels, ``.ci/run``). Keys added since (``stats``, ``settings``, ``n``, the
    sensitivity study, the Pareto study's l2 curves, ...) are not in the fixture;
    ``periods_simulated`` grew by exactly the periods of the added runs."""
    from pathlib import Path

    fixture = Path(__file__).parent / "fixtures" / "reproduce_quick_results.json"
    expected = json.loads(fixture.read_text())
    doc = copy.deepcopy(quick1[1])
    added = added_periods(doc)
    assert added > 0
    assert doc.pop("periods_simulated") == expected.pop("periods_simulated") + added
    differ = list(_fixture_mismatches(expected, doc))
    assert not differ, (len(differ), differ[:10])
    assert doc["ensemble"]["n"] == 1 and doc["ensemble"]["theta_e0"] == [0.0]


def _leaves(metrics, stats, path=""):
    """(path, value, stats node) for every number of a metrics dict (spreads excluded)."""
    for key, value in metrics.items():
        if key in ensemble.ONE_RUN:
            continue
        if isinstance(value, dict):
            yield from _leaves(value, (stats or {}).get(key), f"{path}/{key}")
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            yield f"{path}/{key}", value, (stats or {}).get(key)


@pytest.mark.slow
def test_every_metric_has_its_interval_and_every_run_its_settings(quick):
    _, doc, md = quick
    n = ensemble.default_n(True)
    assert doc["ensemble"]["n"] == n and len(doc["ensemble"]["theta_e0"]) == n
    assert f"ensemble of n = {n} runs" in md and "t-interval" in md
    assert "How a verdict is reached" in md
    for run in doc["runs"]:
        assert run["n"] == n
        checked = 0
        for path, value, st in _leaves(run["metrics"], run["stats"]):
            assert st is not None, (run["scenario"], run["variant"], run["window"], path)
            assert {"mean", "std", "ci95", "n", "values"} <= set(st)
            assert st["n"] == n and len(st["values"]) == n
            assert value == pytest.approx(st["mean"], rel=1e-12, abs=1e-12)
            lo, hi = st["ci95"]
            assert lo <= value <= hi
            checked += 1
        assert checked >= 8  # a load event has 8 or 9 numbers (t_c if settled)
        for key in ("thd50", "td"):
            if run["metrics"][key] is not None and all(run["metrics"][key].values()):
                assert run["stats"][key]["mean_abc"]["n"] == n
        s = run["settings"]
        assert s["window"] == [run["t0"], run["t1"]]
        assert s["ensemble"]["theta_e0"] == doc["ensemble"]["theta_e0"]
        assert s["config"]["ts"] == run["ts"] and s["config"]["strategy"] == run["strategy"]
        assert s["speed_loop"]["kind"] == run["speed_loop"] and s["speed_loop"]["kp"] > 0
        if run["speed_loop"] == "eso":
            assert s["speed_loop"]["b1"] > 0 and "kp = k alpha" in s["speed_loop"]["rule"]
        assert s["plant"]["substeps"] == 4 and s["initial_state"]["w_m0"] == 0.0
    for p in doc["pareto"]["points"] + doc["robustness"]["runs"] + doc["sensitivity"]["points"]:
        assert p["n"] == n and p["settings"]["ensemble"]["n"] == n and p["stats"]


@pytest.mark.slow
def test_headline_verdicts_do_not_change_with_the_ensemble_seed(quick):
    """The verdicts at 1000 rpm, 5 N m (IM against MPCC, IM+DC against IM; per phase and on
    the mean) from ensembles drawn with other seeds equal those of the quick run."""
    _, doc, _ = quick

    def verdicts_of(records):
        return {
            claim: {ph: v["verdict"] for ph, v in c.items()}
            for claim, c in findings_text.headline(records).items()
        }

    base = verdicts_of(doc["runs"])
    assert base["im_vs_mpcc"]["mean"] == "does not reproduce"
    assert base["im_dc_vs_im"]["mean"] == "not comparable"
    n = ensemble.default_n(True)
    for seed in (1, 2):
        members = ensemble.members(n, seed)
        records = []
        for key in ("mpcc", "im", "im_dc"):
            job = paper.Job("steady", key, paper.TS_MAIN, True, "auto", False, members, seed)
            records += paper.run_job(job)["records"]
        assert verdicts_of(records) == base, seed


@pytest.mark.slow
def test_sensitivity_study_table_and_rules(quick):
    _, doc, md = quick
    se = doc["sensitivity"]
    assert se["alpha_hz"] == list(sensitivity.ALPHA_HZ_QUICK)
    assert len(se["points"]) == len(sensitivity.LOOPS) * len(se["alpha_hz"])
    assert "kp = k alpha" in se["rules"]["eso_kp"]
    for loop in sensitivity.LOOPS:
        dips = [abs(sensitivity.point(se, loop, f)["e_max_rpm"]) for f in se["alpha_hz"]]
        assert dips == sorted(dips, reverse=True), loop  # a faster loop dips less
        for f in se["alpha_hz"]:
            p = sensitivity.point(se, loop, f)
            sl = p["settings"]["speed_loop"]
            assert sl["alpha_hz"] == pytest.approx(f)
            if sl["kind"] == "eso":
                assert sl["kp"] == pytest.approx(sl["k"] * 2 * np.pi * f)
    section = md.split("## 10. The load-step dip")[1].split("## How the numbers")[0]
    assert section.count("\n| ESO, paper's gains") == len(se["alpha_hz"])


def test_results_json_doc_is_the_one_in_docs():
    """``docs/results-json.md`` holds the layout the report prints (one text, two places)."""
    from pathlib import Path

    doc = (Path(__file__).parents[1] / "docs" / "results-json.md").read_text()
    assert doc.endswith(report.JSON_DOC)
    for key in ("`stats`", "`ci95`", "`settings`", "`sensitivity`", "`ensemble`", "`files`"):
        assert key in report.JSON_DOC, key


def test_reproduce_refuses_a_bad_ensemble_before_the_work(tmp_path, capsys):
    out = tmp_path / "r"
    assert cli.main(["reproduce", "--quick", "--ensemble", "0", "--out", str(out)]) == 2
    assert "ensemble = 0 is not allowed: expected an integer >= 1" in capsys.readouterr().err
    assert cli.main(["reproduce", "--quick", "--seed", "-1", "--out", str(out)]) == 2
    assert "seed = -1 is not allowed" in capsys.readouterr().err
    assert not out.exists() or not any(out.iterdir())


def test_equal_fsw_ties_follow_the_welch_rule_with_ensembles():
    """Two curves whose members overlap tie; a curve clearly above does not."""

    def pt(curve, f, vals):
        st = statistics.summary(vals)
        return {"curve": curve, "f_sw_hz": f, "thd50": st["mean"], "td": st["mean"],
                "holds": True, "scatter": {"thd50": 0.0, "td": 0.0},
                "stats": {"thd50": st, "td": st}}  # fmt: skip

    pts = []
    for f, base in ((2000.0, 4.0), (6000.0, 2.0)):
        pts += [pt("single", f, [base, base + 0.2, base - 0.1, base + 0.1]),
                pt("full2", f, [base + 0.05, base - 0.1, base + 0.15, base]),
                pt("im2", f, [2 * base, 2 * base + 0.1, 2 * base - 0.1, 2 * base])]  # fmt: skip
    s = pareto.summarise(pts, quick=True)
    row = next(r for r in s["equal_fsw"]["thd50"] if r["f_sw_hz"] == 4000.0)
    assert row["tie_rule"] == "welch" and set(row["ci95"]) == {"single", "full2", "im2"}
    assert set(row["tied"]) == {"single", "full2"} and row["best"] in row["tied"]
    # Interpolated half way: each member's value is the mean of its two front points'.
    lo, hi = row["ci95"]["im2"]
    assert lo < 6.0 < hi


@pytest.mark.slow
def test_the_one_run_figures_of_earlier_versions_still_draw(tmp_path):
    """``steady_figure``, ``load_step_figure`` and ``phase_currents_figure`` keep their
    signatures (Results in) and now also write SVG."""
    from pmsm_fcs import sweep
    from pmsm_fcs.experiments import scenarios
    from pmsm_fcs.report import figures

    s = scenarios.get("steady", True)
    r = sweep.simulate(s.config(strategy="single", horizon=1))
    runs = [("MPCC", r)]
    figures.steady_figure(tmp_path / "a.png", runs, (0.18, 0.2), (0.57, 0.6), (990.0, 1010.0))
    figures.load_step_figure(tmp_path / "b.png", runs, "load step", (0.2, 0.6), (970.0, 1010.0))
    figures.phase_currents_figure(tmp_path / "c.png", runs, (0.57, 0.6), "5 N m")
    for name in "abc":
        assert (tmp_path / f"{name}.png").read_bytes()[:8] == PNG_MAGIC
        assert "<svg" in (tmp_path / f"{name}.svg").read_text()


def _rule_holds(values):
    """Every FCS cell's verdict follows the report's rule from its Welch interval (claim:
    lower than FOC + SVPWM)."""
    for key, v in values.items():
        if key == "foc_svpwm" or v is None:
            continue
        ci = v["diff_ci95"]
        if ci is None:
            assert v["verdict"] == "not resolved", (key, v)
        else:
            want = "reproduces" if ci[1] < 0 else "does not reproduce" if ci[0] > 0 else None
            assert v["verdict"] == (want or "not resolved"), (key, v)
            assert ci[0] <= v["diff"] <= ci[1]


def _lowest_is_lowest(cmp):
    have = {k: v["mean"] for k, v in cmp["values"].items() if v and v.get("mean") is not None}
    if have:
        assert cmp["best"] == min(have, key=have.get)
        if len(have) > 1:
            assert cmp["margin"] >= 0.0 and cmp["second"] in have


@pytest.mark.slow
def test_the_yardstick_and_the_regime_map_sections(quick):
    """Issue 19 items 4-5 in the quick run: the sections, their figures, the keys of
    results.json, FOC + SVPWM at its carrier, and the verdicts by the rule."""
    from pmsm_fcs.experiments import regime, yardstick

    out, doc, md = quick
    assert "## 11. Against FOC + SVPWM" in md and "## 12. The regime map" in md
    for name in ("yardstick", "regime"):
        assert f"]({name}.png)" in md and {f"{name}.png", f"{name}.svg"} <= set(doc["files"])
        assert (out / f"{name}.png").read_bytes()[:8] == PNG_MAGIC
        assert doc["timings"]["sections"][name]["periods"] > 0
    ys = doc["yardstick"]
    assert {"foc", "points", "fronts", "equal_fsw", "claim", "carriers_hz", "curves",
            "labels", "settings"} <= set(ys)  # fmt: skip
    assert [e["carrier_hz"] for e in ys["foc"]] == list(yardstick.CARRIERS_HZ_QUICK)
    for e in ys["foc"]:  # closed speed loop at 1000 rpm, 5 N m: every leg at the carrier
        assert e["holds"] and e["n"] == ensemble.QUICK_N
        assert abs(e["f_sw_hz"] - e["carrier_hz"]) < 0.01 * e["carrier_hz"], e
        assert 0.0 < e["thd50"] < e["td"] and e["td_sampled"] < e["td"]
    assert set(ys["curves"]) <= set(yardstick.FCS_CURVES) and "single" in ys["curves"]
    # The FCS points are the Pareto study's runs, read with their continuous figures.
    pa = {(p["curve"], p["ts"], p["c"]): p for p in doc["pareto"]["points"]}
    for k, pts in ys["points"].items():
        for p in pts:
            assert p["td"] == (pa[k, p["ts"], p["c"]]["td_continuous"] if p["holds"] else None)
    judged = 0
    for r in ys["equal_fsw"]:
        for m in ("thd50", "td"):
            _rule_holds(r[m]["values"])
            _lowest_is_lowest(r[m])
            judged += sum(v.get("diff_ci95") is not None for v in r[m]["values"].values() if v)
    assert judged > 0
    rg = doc["regime"]
    assert {"points", "speeds", "claim", "long", "pulses", "speeds_rpm", "grid"} <= set(rg)
    assert [s["speed_rpm"] for s in rg["speeds"]] == list(regime.SPEEDS_RPM_QUICK)
    for sp in rg["speeds"]:
        assert [r["target"] for r in sp["rows"]] == list(regime.PULSES_QUICK)
        for r in sp["rows"]:
            assert r["pulse_number"] == pytest.approx(r["target"], rel=0.01)
            for m in ("thd50", "td"):
                _rule_holds(r[m]["values"])
                _lowest_is_lowest(r[m])
        assert sp["long_wins_up_to_pulse_number"] == regime._holds_below(sp["rows"])
