"""The modulated current loop at the lowest pulse number of the regime map (f_sw / f_1 = 5)
on an exact average plant written independently of the controller (spec §12)."""

from __future__ import annotations

import numpy as np
import pytest

from pmsm_fcs.modulated import step_response


@pytest.mark.parametrize("ratio", [0.05, 0.1, 0.2, 0.4])
def test_foc_step_is_the_designed_first_order_response(ratio):
    r = step_response(pulse_number=5.0, bandwidth_ratio=ratio)
    assert not r["limited"].any()
    after = r["k"] >= 1
    np.testing.assert_allclose(r["i_q"][after], r["expected"][after], rtol=0, atol=1e-9)
    # Decoupled: the d axis does not move; well damped: no overshoot, monotone.
    assert np.abs(r["i_d"]).max() < 1e-9
    assert r["i_q"].max() <= 4.0 + 1e-9
    assert np.all(np.diff(r["i_q"][after]) >= -1e-12)
    # At k = 1 the step has not acted yet (one period of computation delay).
    assert r["i_q"][1] == pytest.approx(2.0, abs=1e-9)


def test_deadbeat_step_lands_after_the_delay():
    r = step_response(pulse_number=5.0, strategy="deadbeat")
    assert r["i_q"][1] == pytest.approx(2.0, abs=1e-9)
    np.testing.assert_allclose(r["i_q"][2:], 4.0, atol=1e-9)
    assert np.abs(r["i_d"]).max() < 1e-9


def pwm_run(pulse_number: float, ratio: float, periods: int = 300):
    """The loop with the centre-aligned pulses applied edge by edge: each piece between two
    edges solved exactly (:func:`pmsm_fcs.modulated._period` over the piece), an oracle for
    the controller's bias correction, independent of the project's plant."""
    import math

    import pmsm_fcs as pf
    from pmsm_fcs.modulated import _period

    motor = pf.MotorParams.paper()
    w = 1000.0 * 2.0 * math.pi / 60.0 * motor.p
    ts = 2.0 * math.pi / w / pulse_number
    ctrl = pf.ModulatedController(motor, ts=ts, current_bandwidth=ratio / ts)
    i, theta, duty, i_q = 0j, 0.0, (0.5, 0.5, 0.5), []
    for _ in range(periods):
        out = ctrl.step(i.real, i.imag, theta, w, 0.0, 4.0)
        i_q.append(i.imag)
        edges = [(0.5 * ts * (1 - d), 0.5 * ts * (1 + d)) for d in duty]
        times = sorted({0.0, ts, *(t for pair in edges for t in pair)})
        for t0, t1 in zip(times, times[1:]):
            a, b, c = (1.0 if on <= 0.5 * (t0 + t1) < off else 0.0 for on, off in edges)
            u = complex(2 / 3 * motor.vdc * (a - (b + c) / 2), motor.vdc / math.sqrt(3) * (b - c))
            i = _period(motor, i, theta + w * t0, w, u, t1 - t0)
        theta += w * ts
        duty = out.duty
    return np.array(i_q)


def test_under_pwm_the_mean_current_settles_on_the_reference_at_pulse_number_5():
    # Without the prediction-error correction the mean i_q settled 0.036 A (0.9 %) low here.
    i_q = pwm_run(5.0, 0.1)
    assert abs(i_q[-50:].mean() - 4.0) < 1e-4
    assert i_q[-50:].max() < 4.05 and i_q[-50:].min() > 3.95
