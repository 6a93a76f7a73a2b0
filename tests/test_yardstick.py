"""The yardstick against FOC + SVPWM and the regime map (issue 19 items 4-5): the
comparison at a common x and its verdicts by the report's rule, the map's runs (FOC's
pulse number is its carrier over f_1), and the report text. The sections in the quick
reproduction are checked in tests/test_report.py (its module fixture)."""

from __future__ import annotations

import pytest

from pmsm_fcs.analysis import statistics
from pmsm_fcs.analysis.verdicts import DOES_NOT, NOT_RESOLVED, REPRODUCES
from pmsm_fcs.experiments import regime, yardstick
from pmsm_fcs.report.yardstick import regime_markdown


def entry(curve, x, values, holds=True):
    """An ensemble entry as the sections' ``combine`` makes it (``td``, ``thd50`` alike)."""
    st = statistics.summary(values)
    return {
        "curve": curve,
        "f_sw_hz": x,
        "holds": holds,
        "td": st["mean"],
        "thd50": st["mean"],
        "stats": {"td": st, "thd50": st},
    }


def test_compare_interpolates_members_and_judges_by_the_rule():
    base = entry(yardstick.FOC, 5.0, [2.0, 2.1, 1.9, 2.0])
    curves = {
        # Lower than FOC at x = 5 (interpolated half way between its front points).
        "low": [entry("low", 4.0, [1.0, 1.1, 0.9, 1.0]), entry("low", 6.0, [0.8, 0.9, 0.7, 0.8])],
        "high": [entry("high", 4.0, [4.0, 4.2, 3.8, 4]), entry("high", 6.0, [3.0, 3.1, 2.9, 3])],
        # Overlapping: the interval of the difference contains 0.
        "tie": [entry("tie", 4.0, [1.5, 2.5, 1.8, 2.3]), entry("tie", 6.0, [1.4, 2.4, 1.7, 2.2])],
        # Its front ends below x = 5: no value there.
        "short": [entry("short", 2.0, [1.0, 1.0, 1.1, 0.9]), entry("short", 3.0, [0.9] * 4)],
    }
    out = yardstick.compare(curves, base, 5.0)["td"]
    v = out["values"]
    assert v["low"]["mean"] == pytest.approx(0.9)  # (1.0 + 0.8) / 2
    assert v["low"]["verdict"] == REPRODUCES and v["low"]["diff_ci95"][1] < 0.0
    assert v["high"]["verdict"] == DOES_NOT and v["high"]["diff_ci95"][0] > 0.0
    lo, hi = v["tie"]["diff_ci95"]
    assert v["tie"]["verdict"] == NOT_RESOLVED and lo <= 0.0 <= hi
    assert v["short"]["mean"] is None and v["short"]["verdict"] == NOT_RESOLVED
    assert out["best"] == "low" and out["second"] == "tie"  # tie: 1.975 at x = 5, FOC 2.0
    assert out["margin"] == pytest.approx(1.975 - 0.9)
    assert out["margin_ci95"][0] > 0.0


def test_a_front_point_that_does_not_hold_is_left_out():
    base = entry(yardstick.FOC, 5.0, [2.0, 2.1, 1.9, 2.0])
    pts = [entry("x", 4.0, [1.0] * 4, holds=False), entry("x", 6.0, [1.0, 1.1, 0.9, 1.0])]
    v = yardstick.compare({"x": pts}, base, 5.0)["td"]["values"]["x"]
    assert v["mean"] is None  # the front starts at 6


def row(p, verdicts):
    vals = {k: {"mean": 1.0, "ci95": [0.9, 1.1], "verdict": v} for k, v in verdicts.items()}
    vals["foc_svpwm"] = {"mean": 1.5, "ci95": [1.4, 1.6]}
    td = {
        "values": vals,
        "best": "sphere5_l2",
        "second": "foc_svpwm",
        "margin": 0.5,
        "margin_ci95": [0.3, 0.7],
    }
    return {"pulse_number": p, "target": p, "td": td}


def test_the_claim_holds_up_to_the_last_pulse_number_a_long_horizon_wins_from_below():
    rows = [
        row(5, {"sphere5_l2": REPRODUCES, "single": DOES_NOT}),
        row(10, {"sphere10_l2": REPRODUCES, "sphere5_l2": NOT_RESOLVED}),
        row(20, {"sphere5_l2": NOT_RESOLVED}),
        row(50, {"sphere5_l2": REPRODUCES}),
    ]
    assert regime._holds_below(rows) == 10
    assert regime._holds_below(rows[2:]) is None
    # single beating FOC does not count: it is not a long horizon.
    assert regime._holds_below([row(5, {"single": REPRODUCES})]) is None
    rg = {
        "labels": {
            "single": "single",
            "sphere5_l2": "sphere-5",
            "sphere10_l2": "sphere-10",
            "bnb5": "bnb-5",
            "foc_svpwm": "FOC + SVPWM",
        },
        "long": list(regime.LONG),
        "points": [{"n": 4}],
        "pulses": [5, 10],
        "grid": {"ts": [5e-5], "c": [0.0]},
        "window_periods": 5,
        "settle_periods": 6,
        "claim": "c",
        "speeds": [
            {"speed_rpm": 2000.0, "f1_hz": 133.3, "rows": rows, "long_wins_up_to_pulse_number": 10}
        ],
    }
    md = "\n".join(regime_markdown(rg, "regime.png"))
    assert "claim holds" in md and "up to P = 10.0" in md and "](regime.png)" in md


def test_the_maps_points_cover_the_pulse_numbers_and_its_foc_switches_at_p_f1():
    pts = regime.points(True)
    foc = [p for p in pts if p.curve == yardstick.FOC]
    assert [round(1.0 / (p.ts * p.f1), 9) for p in foc] == list(regime.PULSES_QUICK)
    assert {p.curve for p in pts} == {yardstick.FOC, *regime.CURVES_QUICK}
    # One FOC run at P = 10, 2000 rpm: its measured pulse number is its carrier's.
    from pmsm_fcs import simulation as sim

    p = next(p for p in foc if p.ts * p.f1 == pytest.approx(0.1))
    cfg = regime.config(p)
    assert cfg.held_speed and cfg.speed_loop == "none"
    m = regime.measure(p, 0, sim.run(cfg))
    assert m["holds"] and m["f_sw_hz"] == pytest.approx(10.0, rel=0.01)
    assert 0.0 < m["thd50"] < m["td"] < 100.0
    # FOC's samples sit where its ripple crosses the mean: they see less than the current.
    assert m["td_sampled"] < m["td"]
