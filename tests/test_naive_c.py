"""The naive C baseline ``benches/c/naive_decide.c`` against the core, and its section of
``pmsm-fcs bench --capi``.

The baseline is a second, plain implementation of single, full-N and im-N (L1 cost): the
bench compares the core's speed with it, which means something only if it makes the core's
decisions. These tests compile it (both builds of the bench) and hold it to the core's
``decide_batch`` on the bench's recorded states and on states beyond the limit, at any
angle and speed, and with non-finite inputs: the same state on every row, the same cost up
to rounding, the evaluation counts of spec §5. Variants of the source with one rule changed
(the tie rule, the second best of IM, the delay compensation, the step angles) must
disagree, so the agreement check can fail.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from pmsm_fcs import bench, bench_capi

ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "benches" / "c" / "naive_decide.c"

#: Every strategy and horizon the baseline implements.
IMPLEMENTED = [(s, h) for s, (lo, hi) in bench_capi.NAIVE_HORIZONS.items()
               for h in range(lo, hi + 1)]  # fmt: skip
#: Costs of the same objective, computed with other roundings (libm's sine and cosine
#: instead of the core's, G u_d instead of (G u_a) c + (G u_b) s, ...): a few ulps of the
#: currents (about 2e-15 A at 10 A) per term, summed over at most four steps; per row it
#: is scaled by |theta_e| above 1 rad, because the baseline forms each step's angle as
#: theta_e + n w_e Ts, which rounds at the ulp of theta_e (the core rotates instead), and
#: moves the input terms (G |u| = 0.73 A for the paper's motor) by as much in radians.
COST_TOLERANCE = 1e-12


def state_set() -> dict[str, np.ndarray]:
    """The bench's recorded states (all of them), then states beyond the limit at any
    angle and speed, states tracking their references closely, and special rows: rest,
    far beyond the limit (limited), non-finite measurements (fault), an angle at which
    the core uses the platform's sine."""
    recorded, _ = bench.record_states()
    rows = [list(recorded[k].tolist()) for k in bench.STATE_FIELDS]
    rng = np.random.default_rng(27)
    extra = []
    for _ in range(400):
        i_d, i_q = rng.uniform(-14.0, 14.0, 2)
        extra.append((i_d, i_q, rng.uniform(-20.0, 20.0), rng.uniform(-3000.0, 3000.0),
                      *rng.uniform(-12.0, 12.0, 2), int(rng.integers(0, 8))))  # fmt: skip
    # Tracking: references within a few tenths of an ampere of the current, where a zero
    # vector is often the level-1 best and IM's second best (an active vector) can still
    # win through its branch.
    for _ in range(300):
        i_d, i_q = rng.uniform(-3.0, 3.0), rng.uniform(-10.0, 10.0)
        extra.append((i_d, i_q, rng.uniform(-math.pi, math.pi), rng.uniform(-2000.0, 2000.0),
                      i_d + rng.normal(0.0, 0.3), i_q + rng.normal(0.0, 0.3),
                      int(rng.integers(0, 8))))  # fmt: skip
    nan, inf = math.nan, math.inf
    extra += [
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0),
        (0.0, 0.0, 0.0, 0.0, 0.0, 5.0, 7),
        (9.99, -9.99, 1.0, 2000.0, 10.0, -10.0, 3),
        (30.0, 30.0, 2.0, 1000.0, 0.0, 5.0, 1),  # far beyond the limit: limited
        (-25.0, 12.0, -1.0, -1500.0, 0.0, 0.0, 6),
        (1.0, 2.0, 3.0e6, 400.0, 0.0, 3.0, 2),  # |theta| >= 2^20: the platform's sine
        (1.0, 2.0, 0.5, 1.0e5, 0.0, 3.0, 2),  # w_e ts of 3 rad
        (nan, 0.0, 0.0, 0.0, 0.0, 1.0, 1),
        (0.0, inf, 0.0, 0.0, 0.0, 1.0, 4),
        (0.0, 0.0, nan, 0.0, 0.0, 1.0, 2),
        (0.0, 0.0, 0.0, -inf, 0.0, 1.0, 5),
        (0.0, 0.0, 0.0, 0.0, 0.0, -inf, 3),
    ]
    for k, column in enumerate(zip(*extra)):
        rows[k] += list(column)
    out = {k: np.asarray(v, dtype=np.float64) for k, v in zip(bench.STATE_FIELDS, rows)}
    out["applied"] = out["applied"].astype(np.uint8)
    return out


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """The two builds of the bench, the state set and its file."""
    path = tmp_path_factory.mktemp("naive")
    exes = {b: bench_capi.compile_naive(path / f"naive_{b}", b, ROOT)
            for b in bench_capi.NAIVE_BUILDS}  # fmt: skip
    states = state_set()
    states_file = path / "states.f64"
    bench_capi.write_states(states_file, states)
    return path, exes, states, states_file


def run(exe: Path, work_dir: Path, states_file: Path, strategy: str, horizon: int) -> dict:
    return bench_capi.run_naive_exe(exe, states_file, work_dir, strategy, horizon,
                                    decisions=2_000, repeats=1)  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("build", list(bench_capi.NAIVE_BUILDS))
@pytest.mark.parametrize(("strategy", "horizon"), IMPLEMENTED)
def test_the_naive_c_makes_the_core_decisions(work, build, strategy, horizon):
    path, exes, states, states_file = work
    naive = run(exes[build], path, states_file, strategy, horizon)
    core = bench_capi.core_decisions(strategy, horizon, "l1", states)
    a = bench_capi.agreement(naive, core)
    n = len(states["i_d"])
    assert a["rows"] == n and naive["rows"] == n
    assert a["same_state"] == n, a
    assert a["mismatched_rows"] == []
    # The same objective: +inf on the same rows (limited, fault), else equal to rounding.
    assert a["cost_finite_differs"] == 0, a
    both = np.isfinite(core["cost"])
    assert both.sum() > n // 2
    diff = np.abs(naive["cost"][both] - core["cost"][both])
    tolerance = COST_TOLERANCE * np.maximum(1.0, np.abs(states["theta_e"][both]))
    assert (diff <= tolerance).all(), np.flatnonzero(both)[diff > tolerance]
    # The flags the core raises, on the same number of rows: the fallback and the faults
    # are exercised, not only the common case.
    assert naive["limited"] == int(core["limited"].sum()) > 0
    assert naive["fault"] == int(core["fault"].sum()) == 5
    # Nothing pruned: the counts of spec §5 on every finite row, as the core counts them.
    counts = [8] + ([8 * 2**level for level in range(1, horizon)] if strategy == "im"
                    else [8 ** (level + 1) for level in range(1, horizon)])  # fmt: skip
    valid = n - naive["fault"]
    assert naive["evaluations"] == [c * valid for c in counts]
    core_counts = np.asarray(core["evaluations"])[~core["fault"]].sum(axis=0)
    assert core_counts.tolist() == naive["evaluations"]


@pytest.mark.slow
def test_the_state_set_decides_ties_by_the_rule(work):
    # The agreement above would not notice a wrong tie rule if no row needed it: V0 and V7
    # give the same prediction and cost, so every row where the core applies V7 is a tie
    # that the leg transitions decide (the lower index would give V0).
    _, _, states, _ = work
    for strategy, horizon in IMPLEMENTED:
        core = bench_capi.core_decisions(strategy, horizon, "l1", states)
        applied = core["state"][~core["fault"]]
        assert (applied == 7).sum() > 10, (strategy, horizon)
        assert (applied == 0).sum() > 10, (strategy, horizon)


#: One rule of the baseline changed at a time: (what, the line, its replacement, the
#: strategies that must then disagree with the core somewhere).
MUTANTS = [
    ("the tie rule without the leg transitions (the lower index wins)",
     "    if (c->transitions[parent][a] != c->transitions[parent][b]) {",
     "    if (0) {", IMPLEMENTED),
    ("the second best of IM may share the best's voltage (V0 next to V7)",
     "        if (skip >= 0 && same_voltage(j, skip)) {",
     "        if (skip >= 0 && j == skip && same_voltage(j, skip)) {",
     [("im", 2), ("im", 3), ("im", 4)]),
    ("no delay compensation (i(k) taken for i(k+1))",
     "    predict(c, m->w_e, m->i_d, m->i_q, m->applied, cos_t, sin_t, &i_d, &i_q);",
     "    i_d = m->i_d + 0.0 * cos_t * sin_t;\n    i_q = m->i_q;", IMPLEMENTED),
    ("step n rotated by theta_e + (n - 1) w_e Ts",
     "        double angle = m->theta_e + (n + 1) * m->w_e * c->ts;",
     "        double angle = m->theta_e + n * m->w_e * c->ts;", IMPLEMENTED),
    ("the limit test without absolute values (the paper's eq. 9 as written)",
     "    if (!(fabs(i_d) <= st->c->i_max && fabs(i_q) <= st->c->i_max)) {",
     "    if (!(i_d <= st->c->i_max && i_q <= st->c->i_max)) {", IMPLEMENTED),
]  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize(("what", "line", "replacement", "strategies"), MUTANTS,
                         ids=[m[0] for m in MUTANTS])  # fmt: skip
def test_a_changed_rule_is_caught_by_the_agreement(work, what, line, replacement, strategies):
    path, _, states, states_file = work
    source = SOURCE.read_text()
    assert source.count(line) == 1, f"the line to change is not in {SOURCE.name}: {line!r}"
    variant = path / "variant.c"
    variant.write_text(source.replace(line, replacement))
    exe = bench_capi.compile_naive(path / "variant", "portable", ROOT, variant)
    for strategy, horizon in strategies:
        naive = run(exe, path, states_file, strategy, horizon)
        core = bench_capi.core_decisions(strategy, horizon, "l1", states)
        a = bench_capi.agreement(naive, core)
        assert a["same_state"] < a["rows"], (what, strategy, horizon)


@pytest.mark.slow
def test_bench_capi_reports_the_naive_c_beside_the_core(tmp_path, capsys):
    from pmsm_fcs import cli

    path = tmp_path / "bench.json"
    names = ["single", "full-2", "im-3", "bnb-2", "single-l2"]
    argv = ["bench", "--quick", "--decisions", "2000", "--capi", "--json", str(path),
            "--strategies", *names]  # fmt: skip
    assert cli.main(argv) == 0
    doc = json.loads(path.read_text())
    naive = doc["capi"]["naive_c"]
    assert naive["source"] == "benches/c/naive_decide.c"
    assert set(naive["compilers"]) == {"native", "portable"}
    assert "-O3 -march=native" in naive["compilers"]["native"]
    assert naive["repeats"] == bench_capi.NAIVE_REPEATS
    rows = naive["strategies"]
    assert [r["name"] for r in rows] == names
    assert [r["implemented"] for r in rows] == [True, True, True, False, False]
    assert rows[3] == {"name": "bnb-2", "implemented": False}
    n_states = doc["states"]["count"]
    for r, core in zip(rows[:3], doc["strategies"]):
        assert r["core_batch_mean_ns"] == core["core"]["batch_mean_ns"]
        for build, b in r["builds"].items():
            assert b["decisions"] == 2000 and b["warmup"] == 1000
            assert len(b["batch_means_ns"]) == b["repeats"] == bench_capi.NAIVE_REPEATS
            assert b["batch_mean_ns"] == min(b["batch_means_ns"]) > 0
            assert b["batch_mean_ns"] <= b["batch_mean_median_ns"] <= max(b["batch_means_ns"])
            assert r["core_over_naive"][build] == pytest.approx(
                core["core"]["batch_mean_ns"] / b["batch_mean_ns"], rel=1e-15
            )
            assert b["agreement"]["rows"] == n_states
            assert b["agreement"]["same_state"] == n_states, (r["name"], build)
            # The counts per level, as the in-core column counted them.
            assert b["evaluations_per_level_mean"] == core["core"]["evaluations"]["per_level_mean"]
        assert r["agreement"] == r["builds"]["native"]["agreement"]
        # Like for like: the in-core batch timed as often as each build, interleaved.
        ci = r["core_interleaved"]
        assert len(ci["batch_means_ns"]) == bench_capi.NAIVE_REPEATS
        assert ci["batch_mean_ns"] == min(ci["batch_means_ns"]) > 0
        for build, b in r["builds"].items():
            assert r["core_min_over_naive"][build] == ci["batch_mean_ns"] / b["batch_mean_ns"]
    table = capsys.readouterr().out
    section, like = table.split("naive C baseline")[1].split("\nwrote ")[0].split("like for like")
    like_rows = [line.split()[0] for line in like.splitlines()[2:] if line.strip()]
    assert like_rows == names[:3]  # the implemented ones
    section = section.splitlines()
    body = {line.split()[0]: line.split() for line in section[2:] if line.strip()}
    assert list(body) == names
    assert body["bnb-2"][1:] == ["-"] * 6 and body["single-l2"][1:] == ["-"] * 6
    assert body["im-3"][-1] == f"{n_states:,}/{n_states:,}"


def test_the_naive_section_formats():
    build = {"decisions": 10, "batch_mean_ns": 80.0, "agreement": {"same_state": 5}}
    doc = {
        "strategies": [],
        "capi": {
            "strategies": [],
            "naive_c": {
                "source": "benches/c/naive_decide.c",
                "repeats": 3,
                "strategies": [
                    {"name": "single", "implemented": True, "core_batch_mean_ns": 40.0,
                     "core_over_naive": {"native": 0.5, "portable": 0.25},
                     "agreement": {"rows": 6, "same_state": 6},
                     "builds": {"native": {**build, "agreement": {"same_state": 6}},
                                "portable": {**build, "batch_mean_ns": 160.0}}},
                    {"name": "sphere-4-l2", "implemented": False},
                ],
            },
        },
    }  # fmt: skip
    lines = bench_capi.format_section(doc).splitlines()
    rows = {line.split()[0]: line.split() for line in lines if line.startswith(("single", "sp"))}
    # The worse build's agreement is shown (5 of 6: the portable one here).
    assert rows["single"] == ["single", "80", "160", "40", "0.50", "0.25", "5/6"]
    assert rows["sphere-4-l2"] == ["sphere-4-l2"] + ["-"] * 6
    assert any("minimum of 3 batches of 10 decisions" in line for line in lines)


def test_naive_implements_what_the_c_source_accepts():
    # The table that picks the strategies matches the C program's own check.
    text = SOURCE.read_text()
    assert "(strategy == 1 && horizon >= 1 && horizon <= 4)" in text
    assert "(strategy == 2 && horizon >= 2 && horizon <= 4)" in text
    assert bench_capi.NAIVE_HORIZONS == {"single": (1, 1), "full": (1, 4), "im": (2, 4)}
    assert bench_capi.naive_implements("im", 3, "l1")
    assert not bench_capi.naive_implements("im", 3, "l2")
    assert not bench_capi.naive_implements("full", 5, "l1")
    assert not bench_capi.naive_implements("bnb", 2, "l1")
    assert not bench_capi.naive_implements("sphere", 4, "l1")
