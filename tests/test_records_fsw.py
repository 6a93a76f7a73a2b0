"""records.f_sw_hz of a modulated row is the plant's leg edges over 6 T (issue 19, item
3's f_sw), not the state code's transitions; an FCS row keeps the transitions."""

from __future__ import annotations

import numpy as np
import pytest

import pmsm_fcs as pf
from pmsm_fcs.analysis import metrics
from pmsm_fcs.experiments import records

MOTOR = pf.MotorParams.paper()


def _run(strategy: str, ts: float) -> pf.Results:
    w = pf.simulation.rpm_to_rad_s(1000.0)
    return pf.run(pf.SimConfig(MOTOR, strategy=strategy, ts=ts, held_speed=True, w_m0=w,
                               speed_loop="none", i_q_ref=4.76, t_end=0.05))  # fmt: skip


def test_a_modulated_row_counts_leg_edges():
    ts = 1.0 / 6500.0
    r = _run("foc", ts).window(0.02, 0.05)
    rec = records.window_metrics(r, 0.0, MOTOR.p, spreads=False)
    edges = float(np.sum(r.edges)) / (6.0 * len(r) * ts)
    assert rec["f_sw_hz"] == edges
    # Centre-aligned SVPWM: every leg switches twice a carrier period.
    assert rec["f_sw_hz"] == pytest.approx(6500.0, rel=0.01)
    assert rec["f_sw_hz"] != metrics.switching_frequency(r.state, ts)


def test_an_fcs_row_keeps_the_state_transitions():
    r = _run("single", 30e-6).window(0.02, 0.05)
    rec = records.window_metrics(r, 0.0, MOTOR.p, spreads=False)
    assert rec["f_sw_hz"] == metrics.switching_frequency(r.state, r.ts)
