"""FOC's step response at the regime map's lowest pulse number (issue 19 item 1): the
given-gains option of step_response, the continuous-time PI's textbook gains, the
figure's files and its text."""

from __future__ import annotations

import math

import numpy as np
import pytest

import pmsm_fcs as pf
from pmsm_fcs.modulated import continuous_gains, step_response
from pmsm_fcs.report.figures.step import step_figure, step_summary
from pmsm_fcs.report.step import step_markdown


def test_continuous_gains_are_the_bandwidth_rule():
    m = pf.MotorParams.paper()
    kp, ki = continuous_gains(m, 100.0)
    assert kp == pytest.approx(2 * math.pi * 100.0 * m.ld)
    assert ki == pytest.approx(2 * math.pi * 100.0 * m.rs)


def test_given_gains_change_the_response_and_drop_the_design_curve():
    own = step_response(pulse_number=5.0, bandwidth_ratio=0.2)
    f_c = 0.2 / float(own["ts"])
    given = step_response(pulse_number=5.0, bandwidth_ratio=0.2,
                          gains=continuous_gains(pf.MotorParams.paper(), f_c))  # fmt: skip
    assert "expected" in own and "expected" not in given
    assert not np.allclose(own["i_q"], given["i_q"])
    # Both reach the reference: the given gains keep the integrator.
    assert own["i_q"][-1] == pytest.approx(4.0, abs=1e-3)
    assert given["i_q"][-1] == pytest.approx(4.0, abs=1e-3)


def test_the_summary_figure_and_text(tmp_path):
    rows = step_summary()
    assert {(r["design"], r["bandwidth_ratio"]) for r in rows} == {
        (d, x) for d in ("discrete", "continuous") for x in (0.05, 0.2)
    }
    by = {(r["design"], r["bandwidth_ratio"]): r for r in rows}
    # The discrete design has no overshoot; the continuous PI at the fast bandwidth has.
    assert by["discrete", 0.2]["overshoot_pct"] < 1e-9
    assert by["continuous", 0.2]["overshoot_pct"] > 1.0
    assert all(r["pulse_number"] == 5.0 for r in rows)
    files = step_figure(tmp_path / "foc_step.png")
    assert files == ["foc_step.png", "foc_step.svg"]
    assert all((tmp_path / f).stat().st_size > 1000 for f in files)
    text = "".join(step_markdown(rows, files[0]))
    assert "f_sw / f_1 = 5" in text and "![FOC step response](foc_step.png)" in text
    assert f"{by['continuous', 0.2]['overshoot_pct']:.1f} % (continuous-time PI" in text
    assert step_markdown(None, None) == []
