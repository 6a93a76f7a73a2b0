"""Modulated controllers and modulators: the Rust core against the plain-Python reference,
bit for bit, over random sequences of steps; the Python surface (errors, reset, result)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pmsm_fcs as pf
from pmsm_fcs import reference
from pmsm_fcs.errors import ParameterError

from strategies import angles, currents, motors, references, sample_times, speeds

strategies_ = st.sampled_from(pf._core.MODULATED_STRATEGIES)
modulators = st.sampled_from(pf._core.MODULATORS)
limits = st.sampled_from(pf._core.VOLTAGE_LIMITS)
bandwidths = st.one_of(st.none(), st.floats(1.0, 20_000.0))
gains = st.one_of(st.none(), st.tuples(st.floats(0.0, 100.0), st.floats(0.0, 1e5)))
steps = st.lists(
    st.tuples(currents, currents, angles, speeds, references, references), min_size=1, max_size=30
)


def bits(x):
    """The exact bits (``hex`` tells -0.0 from 0.0)."""
    return tuple(float(v).hex() for v in x)


@settings(max_examples=300, deadline=None)
@given(motors(), sample_times, strategies_, modulators, limits, bandwidths, gains, steps)
def test_rust_equals_the_reference_bit_for_bit(
    motor, ts, strategy, modulator, limit, f_c, kpki, seq
):
    kw = dict(
        ts=ts, strategy=strategy, modulator=modulator, current_bandwidth=f_c, voltage_limit=limit
    )
    if kpki is not None:
        kw.update(kp=kpki[0], ki=kpki[1])
    rust = pf.ModulatedController(motor, **kw)
    ref = reference.ModulatedController(motor, **kw)
    assert [x.hex() for x in rust.gains] == [x.hex() for x in ref.gains]
    for m in seq:
        a, b = rust.step(*m), ref.step(*m)
        assert bits(a.duty) == bits(b.duty), m
        assert bits(a.u_dq) == bits(b.u_dq), m
        assert bits(a.u_ab) == bits(b.u_ab), m
        assert a.limited == b.limited
        assert bits(rust.integral) == bits(ref.integral)
        assert all(0.0 <= d <= 1.0 for d in a.duty)


huge = st.sampled_from([1e300, -1e300, 1e154, -1e160, 1.7e308, 5e-324])
extreme_steps = st.lists(
    st.tuples(*(st.one_of(v, huge) for v in (currents, currents, angles, speeds))),
    min_size=1,
    max_size=8,
)


@settings(max_examples=150, deadline=None)
@given(strategies_, modulators, extreme_steps)
def test_extreme_inputs_agree_and_apply_no_voltage_on_overflow(strategy, modulator, seq):
    motor = pf.MotorParams.paper()
    rust = pf.ModulatedController(motor, ts=1e-4, strategy=strategy, modulator=modulator)
    ref = reference.ModulatedController(motor, ts=1e-4, strategy=strategy, modulator=modulator)
    for i_d, i_q, theta_e, w_e in seq:
        m = (i_d, i_q, theta_e, w_e, 0.0, 4.0)
        a, b = rust.step(*m), ref.step(*m)
        assert (bits(a.duty), bits(a.u_dq), a.limited) == (bits(b.duty), bits(b.u_dq), b.limited)
        assert all(0.0 <= d <= 1.0 for d in a.duty) and all(math.isfinite(u) for u in a.u_ab)


voltages = st.floats(-800.0, 800.0, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(voltages, voltages, st.floats(10.0, 1000.0), modulators)
def test_modulate_equals_the_reference(u_a, u_b, vdc, modulator):
    assert bits(pf.modulate(u_a, u_b, vdc, modulator)) == bits(
        reference.modulate(u_a, u_b, vdc, modulator)
    )


def test_svpwm_duties_are_min_max_injection():
    # The textbook closed form at a sector-1 point: d_a - d_c = |u| sqrt3 cos(th - 30deg) / vdc.
    vdc, mag, th = 311.0, 150.0, math.radians(20.0)
    d = pf.modulate(mag * math.cos(th), mag * math.sin(th), vdc)
    t1 = math.sqrt(3) * mag / vdc * math.sin(math.radians(60.0) - th)
    t2 = math.sqrt(3) * mag / vdc * math.sin(th)
    t0 = 1.0 - t1 - t2
    assert d == pytest.approx((t1 + t2 + t0 / 2, t2 + t0 / 2, t0 / 2), abs=1e-14)


def test_reset_restarts_and_the_result_is_small():
    c = pf.ModulatedController(pf.MotorParams.paper(), ts=1e-4, current_bandwidth=500.0)
    first = c.step(0.0, 0.0, 0.1, 300.0, 0.0, 3.0)
    for _ in range(5):
        c.step(0.5, 1.0, 0.2, 300.0, 0.0, 3.0)
    assert c.integral != (0.0, 0.0)
    c.reset()
    assert c.integral == (0.0, 0.0)
    again = c.step(0.0, 0.0, 0.1, 300.0, 0.0, 3.0)
    assert again.duty == first.duty and again.u_dq == first.u_dq
    assert len(again.duty) == 3 and len(again.u_dq) == 2 and again.limited is False
    assert "ModulatedStep" in repr(again)
    assert c.strategy == "foc" and c.modulator == "svpwm" and c.voltage_limit == "hexagon"


@pytest.mark.parametrize(
    "kw, name",
    [
        (dict(strategy="pi"), "strategy"),
        (dict(modulator="sine"), "modulator"),
        (dict(voltage_limit="square"), "voltage_limit"),
        (dict(current_bandwidth=-5.0), "current_bandwidth"),
        (dict(kp=1.0), "ki"),
        (dict(kp=-1.0, ki=1.0), "kp"),
        (dict(ts=0.0), "ts"),
    ],
)
def test_bad_options_name_the_argument(kw, name):
    for cls in (pf.ModulatedController, reference.ModulatedController):
        with pytest.raises(ParameterError, match=rf"^{name} = "):
            cls(pf.MotorParams.paper(), **kw)


def test_a_non_finite_measurement_is_an_error_and_changes_nothing():
    for cls in (pf.ModulatedController, reference.ModulatedController):
        c = cls(pf.MotorParams.paper(), ts=1e-4)
        c.step(0.0, 1.0, 0.0, 100.0, 0.0, 2.0)
        before = c.integral
        with pytest.raises(ParameterError, match=r"^w_e = "):
            c.step(0.0, 1.0, 0.0, math.inf, 0.0, 2.0)
        assert c.integral == before


def test_bench_times_foc_and_deadbeat_beside_the_fcs_strategies():
    import numpy as np

    from pmsm_fcs.bench.measure import measure
    from pmsm_fcs.bench.spec import DEFAULT_STRATEGIES, parse_spec
    from pmsm_fcs.bench.states import STATE_FIELDS

    assert {"foc", "deadbeat"} <= set(DEFAULT_STRATEGIES)
    n = 50
    k = np.arange(n, dtype=np.float64)
    states = {
        "i_d": 0.01 * np.sin(k),
        "i_q": 4.0 + 0.1 * np.cos(k),
        "theta_e": 0.0126 * k,
        "w_e": np.full(n, 418.9),
        "i_d_ref": np.zeros(n),
        "i_q_ref": np.full(n, 4.76),
        "applied": np.zeros(n, dtype=np.uint8),
    }
    args = list(zip(*(states[f].tolist() for f in STATE_FIELDS)))
    for name in ("foc", "deadbeat", "single"):
        spec = parse_spec(name)
        assert spec.name == name
        row = measure(spec, states, args, 30e3, 200, 100, 20, 0.5, 0.0)
        assert row["core"]["decisions"] == 200 and row["reference"]["calls"] == 20
        evaluations = row["core"]["evaluations"]["total_mean"]
        assert (evaluations == 0) == (name != "single")
