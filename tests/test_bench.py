"""``pmsm-fcs bench``: the report's structure and counts (no timing is asserted here)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import pmsm_fcs as pf
from pmsm_fcs import _core, bench, cli

#: Evaluations per level of each strategy (spec §5), as the bench must measure them.
COUNTS = {
    "single": [8],
    "full-2": [8, 64],
    "full-3": [8, 64, 512],
    "im-2": [8, 16],
    "im-3": [8, 16, 32],
}
LATENCY_KEYS = {"mean_ns", "p50_ns", "p99_ns", "p99_9_ns", "max_ns"}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    path = tmp_path_factory.mktemp("bench") / "bench.json"
    argv = ["bench", "--quick", "--decisions", "3000", "--budget-us", "25", "--json", str(path),
            "--strategies", "single", "full-2,full-3", "im-2", "im-3"]  # fmt: skip
    assert cli.main(argv) == 0
    return json.loads(path.read_text())


def test_header_names_the_machine_and_the_build(report):
    h = report["header"]
    assert h["version"] == pf.__version__
    assert h["build_profile"] in ("release", "debug")
    assert h["build_profile"] == _core._build_info()["profile"]
    assert isinstance(h["cpu"], str) and h["cpu"]
    assert isinstance(h["cores"], int) and h["cores"] >= 1
    assert "commit" in h and isinstance(h["target_features"], list)


def test_settings_and_states_are_recorded(report):
    s = report["settings"]
    assert s["budget_us"] == 25.0 and s["decisions"] == 3000 and s["quick"] is True
    st = report["states"]
    assert st["source"] == "pmsm_fcs.simulation.run"
    assert st["count"] == 13_333  # 0.4 s at 30 us
    assert 0.0 < st["saturated_fraction"] < 1.0  # the start-up at the limit, then not


def test_every_strategy_is_reported_in_order_with_measured_counts(report):
    names = [r["name"] for r in report["strategies"]]
    assert names == ["single", "full-2", "full-3", "im-2", "im-3"]
    for r in report["strategies"]:
        core = r["core"]
        assert core["decisions"] == 3000 and core["warmup"] >= 1000
        ev = core["evaluations"]
        # No decision of a closed-loop run is a fault, so every one counts the full tree.
        assert ev["fault"] == 0
        assert ev["per_level_min"] == ev["per_level_max"] == COUNTS[r["name"]]
        assert ev["per_level_mean"] == [float(c) for c in COUNTS[r["name"]]]
        assert ev["total_mean"] == sum(COUNTS[r["name"]])


def test_latency_statistics_are_ordered_and_consistent(report):
    for r in report["strategies"]:
        for part in (r["core"], r["core"]["raw"], r["python"], r["reference"]):
            assert LATENCY_KEYS <= part.keys()
            assert 0.0 <= part["p50_ns"] <= part["p99_ns"] <= part["p99_9_ns"] <= part["max_ns"]
        core, raw = r["core"], r["core"]["raw"]
        # The clock's overhead is subtracted, never added.
        assert core["clock_overhead_ns"] > 0.0
        assert core["p50_ns"] <= raw["p50_ns"] and core["max_ns"] <= raw["max_ns"]
        assert core["batch_mean_ns"] > 0.0
        assert core["batch_chunk_mean_ns"]["min"] <= core["batch_chunk_mean_ns"]["max"]
        assert r["python"]["calls"] == bench.QUICK_PYTHON_CALLS
        assert 20 <= r["reference"]["calls"] <= bench.QUICK_REFERENCE_CALLS
        b = r["budget"]
        assert b["budget_ns"] == 25_000.0
        assert b["margin"] == pytest.approx(25_000.0 / core["p99_9_ns"])
        assert b["verdict"] == bench.verdict(b["margin"])
        assert r["speedup"]["core_vs_reference"] == pytest.approx(
            r["reference"]["mean_ns"] / core["batch_mean_ns"]
        )


def test_the_table_lists_every_strategy(report):
    text = bench.format_table(report)
    assert report["header"]["cpu"] in text
    for r in report["strategies"]:
        assert any(line.startswith(r["name"] + " ") for line in text.splitlines())


def test_verdicts_follow_the_margin():
    assert bench.verdict(2.0) == "fits"
    assert bench.verdict(1.99) == "tight"
    assert bench.verdict(1.0) == "tight"
    assert bench.verdict(0.5) == "too slow"


@pytest.mark.parametrize(
    ("text", "name", "horizon"),
    [("single", "single", 1), ("full-4", "full", 4), ("IM-3", "im", 3), ("full", "full", 2)],
)
def test_strategy_specs_parse(text, name, horizon):
    assert bench.parse_spec(text) == bench.Spec(name, horizon)


@pytest.mark.parametrize("text", ["im-1", "full-5", "mpc-2", "im-x", "single-2"])
def test_bad_strategy_specs_are_refused_by_name(text, capsys):
    with pytest.raises(pf.ParameterError, match=text):
        bench.parse_spec(text)
    assert cli.main(["bench", "--quick", "--strategies", text]) == 2
    assert text in capsys.readouterr().err


def test_timing_inputs_are_checked():
    ctrl = pf.Controller(pf.MotorParams.paper(), strategy="single")
    x = np.zeros(4)
    applied = np.zeros(4, dtype=np.uint8)
    with pytest.raises(pf.ParameterError, match="decisions"):
        _core._time_decisions(ctrl, x, x, x, x, x, x, applied, 0, 0)
    with pytest.raises(pf.ParameterError, match="warmup"):
        _core._time_decisions(ctrl, x, x, x, x, x, x, applied, 10, -1)
    with pytest.raises(pf.ArrayShapeError):
        _core._time_decisions(ctrl, x, x, x, x, x, np.zeros(3), applied, 10, 0)
    with pytest.raises(pf.StateIndexError):
        _core._time_decisions(ctrl, x, x, x, x, x, x, applied + 8, 10, 0)
    with pytest.raises(pf.ParameterError, match="budget_us"):
        bench.run_bench([bench.Spec("single", 1)], budget_us=-1.0, quick=True)


def test_core_timing_counts_faults_and_cycles_the_states():
    # Two states, one of them not finite: over 6 decisions, 3 are faults with no evaluation.
    ctrl = pf.Controller(pf.MotorParams.paper(), strategy="im", horizon=3)
    i_d = np.array([0.5, np.nan])
    z = np.zeros(2)
    raw = _core._time_decisions(ctrl, i_d, z, z, z, z, z, np.zeros(2, dtype=np.uint8), 6, 0)
    assert raw["decisions"] == 6 and raw["fault"] == 3 and raw["limited"] == 0
    assert raw["evaluations"] == [3 * 8, 3 * 16, 3 * 32]
    assert raw["evaluations_min"] == [0, 0, 0] and raw["evaluations_max"] == [8, 16, 32]
    assert len(raw["per_call_ns"]) == 6 and raw["per_call_ns"].dtype == np.uint64
    assert len(raw["chunk_ns"]) >= 1 and raw["batch_ns"] >= 0


@pytest.mark.parametrize(
    ("text", "name", "horizon", "cost"),
    [
        ("bnb-5-l2", "bnb", 5, "l2"),
        ("sphere-10-l2", "sphere", 10, "l2"),
        ("single-l2", "single", 1, "l2"),
        ("full-3-l1", "full", 3, "l1"),
        ("sphere", "sphere", _core.STRATEGIES["sphere"][2], "l1"),
    ],
)
def test_strategy_specs_with_a_cost_parse(text, name, horizon, cost):
    spec = bench.parse_spec(text)
    assert spec == bench.Spec(name, horizon, cost)
    assert bench.parse_spec(f"{name}-{horizon}", cost=cost) == spec
    assert spec.name.endswith("-l2") == (cost == "l2")


def test_sphere_bench_reports_nodes_and_budget_hits():
    doc = bench.run_bench([bench.Spec("sphere", 8, "l2")], decisions=3000, quick=True)
    (r,) = doc["strategies"]
    ev = r["core"]["evaluations"]
    assert r["cost"] == "l2" and r["name"] == "sphere-8-l2"
    assert 8 <= ev["total_mean"] <= ev["total_p99_9"] <= ev["total_max"]
    assert ev["total_max"] <= _core.DEFAULT_NODE_BUDGET
    assert 0 <= ev["budget_hits"] <= 3000
    table = bench.format_table(doc)
    assert "sphere-8-l2" in table and "budget" in table


def test_the_header_names_the_vector_level(report):
    h = report["header"]
    assert h["simd_levels"] == list(pf.simd_levels())
    # Without --simd the bench runs at the widest level the CPU has.
    assert h["simd_level"] == h["simd_levels"][-1]


def test_simd_caps_the_level_for_the_run_and_restores_it(tmp_path, capsys):
    before = pf.simd_level()
    path = tmp_path / "b.json"
    argv = ["bench", "--quick", "--decisions", "2000", "--strategies", "single",
            "--simd", "baseline", "--json", str(path)]  # fmt: skip
    assert cli.main(argv) == 0
    assert json.loads(path.read_text())["header"]["simd_level"] == "baseline"
    assert pf.simd_level() == before
    with pytest.raises(SystemExit) as exit_:
        cli.main(["bench", "--quick", "--simd", "sse9"])
    assert exit_.value.code == 2
    assert "argument --simd: invalid choice: 'sse9'" in capsys.readouterr().err


def test_simd_compare_times_every_level_of_the_dispatched_strategies(tmp_path, capsys):
    before = pf.simd_level()
    path = tmp_path / "b.json"
    argv = ["bench", "--quick", "--decisions", "2000", "--strategies", "single", "full-3",
            "im-3", "bnb-3", "sphere-4-l2", "--simd-compare", "--json", str(path)]  # fmt: skip
    assert cli.main(argv) == 0
    sec = json.loads(path.read_text())["simd"]
    assert sec["levels"] == list(pf.simd_levels()) and sec["active"] == before
    # bnb and sphere are compiled once: only single, full and IM are timed per level.
    assert [r["name"] for r in sec["strategies"]] == ["single", "full-3", "im-3"]
    for r in sec["strategies"]:
        spec = bench.parse_spec(r["name"])
        own = pf.Controller(pf.MotorParams.paper(), strategy=spec.strategy,
                            horizon=spec.horizon).simd_levels  # fmt: skip
        assert list(r["batch_mean_ns"]) == own
        for level in own:
            times = r["batch_mean_ns"][level]
            assert len(times) == sec["rounds"] and all(t > 0 for t in times)
            assert r["median_ns"][level] == float(np.median(times))
            assert r["min_ns"][level] == min(times)
        assert r["ratio_to_baseline"]["baseline"] == 1.0
    assert pf.simd_level() == before
    # The table shows the section.
    assert cli.main(argv[:-2]) == 0
    out = capsys.readouterr().out
    assert "vector levels" in out and "full-3" in out.split("vector levels")[1]


def test_state_minima_are_each_states_fastest_pass():
    # Three states, warm-up 1: call i decides state (1 + i) % 3; two full passes and a
    # partial third (ignored).
    lat = np.array([50, 7, 30, 9, 60, 5, 1], dtype=np.uint64)
    st = bench.state_minima(lat, warmup=1, states=3, offset=2.0)
    assert st["passes"] == 2
    # Per state (rotated): min(50, 9) = 9, min(7, 60) = 7, min(30, 5) = 5, less the offset.
    assert st["max_ns"] == 7.0 and st["p50_ns"] == 5.0
    assert st["mean_ns"] == pytest.approx((7 + 5 + 3) / 3)
    assert bench.state_minima(lat[:5], warmup=0, states=3, offset=0.0) is None


def test_state_minima_are_reported_when_the_states_are_passed_twice():
    doc = bench.run_bench([bench.Spec("single", 1)], decisions=30_000, quick=True)
    core = doc["strategies"][0]["core"]
    st = core["state_min"]
    assert st["passes"] == 30_000 // doc["states"]["count"] == 2
    # The fastest pass of each state is at most its latency in any pass.
    assert st["max_ns"] <= core["max_ns"] and st["p50_ns"] <= core["p99_ns"]
    b = doc["strategies"][0]["budget"]
    assert b["margin_state"] == pytest.approx(b["budget_ns"] / st["p99_9_ns"])
    assert b["verdict_state"] == bench.verdict(b["margin_state"])
    quick = bench.run_bench([bench.Spec("single", 1)], decisions=3000, quick=True)
    assert quick["strategies"][0]["core"]["state_min"] is None


def test_a_family_of_its_own_adds_its_rows_through_the_table(monkeypatch):
    # The extension point for new strategy families (bench.families): an entry in FAMILIES
    # chooses the controllers and adds the family's own keys to its rows; a family without
    # a pure-Python reference reports none, and the tables show "-" for it.
    seen = []

    def extra(spec, ctrl, states):
        seen.append((spec.name, len(states["i_d"])))
        return {"own": {"decisions_seen": len(states["i_d"]), "horizon": ctrl.horizon}}

    own = bench.Family(controller=bench.FCS.controller, reference=None, extras=(extra,))
    monkeypatch.setitem(bench.FAMILIES, "im", own)
    doc = bench.run_bench([bench.parse_spec("im-2"), bench.parse_spec("single")],
                          decisions=1500, quick=True)  # fmt: skip
    im, single = doc["strategies"]
    assert seen == [("im-2", doc["states"]["count"])]
    assert im["own"] == {"decisions_seen": doc["states"]["count"], "horizon": 2}
    assert im["reference"] is None and im["speedup"]["core_vs_reference"] is None
    assert im["core"]["evaluations"]["per_level_max"] == COUNTS["im-2"]
    assert "own" not in single and single["reference"]["calls"] > 0
    # Its rows: in-core, Python and reference (the reference's four columns "-"), margin.
    rows = [line for line in bench.format_table(doc).splitlines() if line.startswith("im-2")]
    assert len(rows) == 3 and rows[1].split()[-4:] == ["-", "-", "-", "-"]
