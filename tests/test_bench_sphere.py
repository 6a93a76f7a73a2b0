"""Sphere decoding's certificate in the bench (pmsm_fcs.bench.sphere): the gap of the sphere
rows and the honest table's cells, on a few closed-loop states."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import pmsm_fcs as pf
from pmsm_fcs import _core
from pmsm_fcs.bench import sphere
from pmsm_fcs.bench.states import record_states


@pytest.fixture(scope="module")
def states():
    return record_states()[0]


def test_a_cell_compares_each_decision_with_the_exact_search(states):
    motor = _core.MotorParams.paper()
    wins = sphere.windows(states, 40)
    assert [sl.stop - sl.start for sl in wins.values()] == [40, 40]
    # A budget small enough to stop the search at N = 8 with a switching weight.
    row = sphere.cell(motor, 8, 0.146, 200, states, wins, passes=2)
    assert row["decisions"] == 80 and row["exact_unfinished"] == 0
    assert row["budget_hit"] > 0.5
    # Every decision worse than the optimum has a gap (a gap of 0 proves optimality).
    assert row["unflagged"] == 0 and row["gap"]["share_positive"] >= row["suboptimal"]
    assert 0 < row["gap"]["mean"] <= row["gap"]["worst"] <= 1.0
    e = row["evaluations"]
    assert e["mean"] <= e["p99"] <= e["p99_9"] <= e["max"] <= 200
    t = row["time_state_min_ns"]
    assert 0 < t["mean"] <= t["max"] and t["p99_9"] <= row["time_ns"]["p99_9"] + 1e-9
    json.dumps(row)


def test_the_chain_warm_starts_from_the_previous_decision(states):
    ctrl = pf.Controller(pf.MotorParams.paper(), strategy="sphere", horizon=6, cost="l2")
    pairs = sphere.chain(ctrl, states, slice(100, 110))
    row = [states[k][100] for k in sphere.STATE_FIELDS]
    first = ctrl.decide(*row[:6], int(row[6]))
    assert pairs[0][0].sequence == first.sequence and pairs[0][1] is None
    row = [states[k][101] for k in sphere.STATE_FIELDS]
    second = ctrl.decide(*row[:6], int(row[6]), previous=first.sequence)
    assert pairs[1][0].sequence == second.sequence


def test_gap_statistics():
    g = sphere.gap_stats(np.array([0.0, 0.0, 0.5, math.inf]))
    assert g["share_positive"] == 0.5 and g["worst"] == math.inf
    assert sphere.gap_stats(np.array([0.0, 0.0]))["mean"] == 0.0


def test_the_sphere_rows_of_the_bench_carry_the_certificate():
    doc = pf.bench.run_bench([pf.bench.Spec("sphere", 6, "l2")], decisions=2000, quick=True)
    (r,) = doc["strategies"]
    assert set(r["gap"]) == {"mean", "p99", "worst", "share_positive"}
    assert r["unflagged"] == 0 and 0.0 <= r["suboptimal"] <= r["gap"]["share_positive"] + 1e-12


def test_the_beam_rows_carry_their_width(states):
    rows = sphere.beams(states, [(300, 4)], horizon=6, length=20, passes=1)
    assert len(rows) == len(sphere.lambdas(_core.MotorParams.paper()))
    assert all(r["beam_width"] == 4 and r["node_budget"] == 300 for r in rows)
    assert all(r["unflagged"] == 0 and r["evaluations"]["max"] <= 300 for r in rows)
    assert "| 300, K = 4 |" in sphere.format_rows(rows)
    (default,) = sphere.frontier(states, budgets=(300,), horizon=6, length=20, passes=1)[:1]
    assert default["beam_width"] == _core.DEFAULT_BEAM_WIDTH


def test_the_relaxed_rows_use_the_bound_and_save_evaluations(states):
    # Geyer and Quevedo's bound at the default budget beside the same cells without it:
    # the same windows and warm starts, so the exact optima are the same and the bound can
    # only remove nodes (fewer evaluations in the mean, at lambda_sw > 0).
    rows = sphere.relaxed(states, horizons=(7,), length=20, passes=1)
    motor = _core.MotorParams.paper()
    assert [r["lambda_sw"] for r in rows] == sphere.lambdas(motor)
    assert all(r["relaxed_bound"] and r["unflagged"] == 0 for r in rows)
    assert "| 4000, relaxed |" in sphere.format_rows(rows)
    wins = sphere.windows(states, 20)
    for r in rows:
        plain = sphere.cell(motor, 7, r["lambda_sw"], r["node_budget"], states, wins,
                            timed=False)  # fmt: skip
        assert not plain["relaxed_bound"]
        if r["lambda_sw"] == 0.0:
            assert r["evaluations"] == plain["evaluations"]
        else:
            assert r["evaluations"]["mean"] < plain["evaluations"]["mean"]
