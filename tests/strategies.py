"""hypothesis strategies shared by the property tests, and the comparison of a core decision
with the reference's."""

from __future__ import annotations

import math

from hypothesis import strategies as st

import pmsm_fcs as pf

#: Horizons above which the pure-Python reference is too slow for property tests (bnb-6
#: visits up to 8^6 leaves in Python); the Rust tests cover those horizons.
REFERENCE_MAX_HORIZON = {"bnb": 5, "sphere": 4}

#: A previous decision's sequence for sphere decoding's warm start (or none).
previous_sequences = st.one_of(st.none(), st.lists(st.integers(0, 7), max_size=12))

#: (strategy, horizon) pairs the controllers accept (spec §5), from the core's table.
ALL_CONFIGS = [
    (name, n) for name, (lo, hi, _) in pf._core.STRATEGIES.items() for n in range(lo, hi + 1)
]
#: The pairs checked against the reference.
CONFIGS = [(s, n) for s, n in ALL_CONFIGS if n <= REFERENCE_MAX_HORIZON.get(s, n)]
#: Every strategy at its default horizon.
DEFAULTS = [(name, default) for name, (_, _, default) in pf._core.STRATEGIES.items()]

PAPER = pf.MotorParams.paper()

# Currents inside and beyond i_max = 10 A, speeds of both signs up to ~5000 rpm electrical.
currents = st.floats(-16.0, 16.0, allow_nan=False)
references = st.floats(-12.0, 12.0, allow_nan=False)
angles = st.floats(-50.0, 50.0, allow_nan=False)
speeds = st.floats(-2200.0, 2200.0, allow_nan=False)
states = st.integers(0, 7)
lambdas = st.one_of(st.just(0.0), st.floats(0.0, 2.0))
offsets = st.one_of(st.just(0.0), st.floats(0.0, 1.0))
costs = st.sampled_from(pf._core.COSTS)
sample_times = st.sampled_from([10e-6, 20e-6, 30e-6, 50e-6, 100e-6])


@st.composite
def motors(draw):
    """The paper's motor, or a random salient or non-salient one."""
    if draw(st.booleans()):
        return PAPER
    return pf.MotorParams(
        rs=draw(st.floats(0.05, 5.0)),
        ld=draw(st.floats(1e-3, 30e-3)),
        lq=draw(st.floats(1e-3, 30e-3)),
        psi_f=draw(st.floats(0.02, 0.5)),
        p=draw(st.integers(1, 8)),
        j=draw(st.floats(1e-4, 0.1)),
        vdc=draw(st.floats(24.0, 700.0)),
        i_max=draw(st.floats(1.0, 20.0)),
    )


@st.composite
def measurements(draw):
    """The seven arguments of ``decide``."""
    return (
        draw(currents),
        draw(currents),
        draw(angles),
        draw(speeds),
        draw(references),
        draw(references),
        draw(states),
    )


@st.composite
def speed_inputs(draw, n_max: int = 60):
    """A sequence of (w_ref, w_m, disturbance on iq) for the speed-loop blocks."""
    n = draw(st.integers(1, n_max))
    w = st.floats(-600.0, 600.0, allow_nan=False)
    return [(draw(w), draw(w), draw(st.floats(-15.0, 15.0))) for _ in range(n)]


#: Scales of the extreme regime (spec §4, every finite input the validators accept): a
#: motor's voltage and current limit scaled down to subnormal-scale products or up.
SCALES = [1e-200, 1e-300, 1e-310, 1e100, 1e150]


@st.composite
def extreme_cases(draw):
    """A motor at an extreme scale and a measurement for it: currents around its limit or
    huge, references at its scale or huge (so that l1 sums and l2 squares overflow)."""
    scale = draw(st.sampled_from([*SCALES, 1.0]))
    base = draw(motors())
    motor = base.replace(vdc=base.vdc * scale, i_max=base.i_max * scale)
    i_max = motor.i_max
    current = st.one_of(
        st.floats(-1.6, 1.6).map(lambda x: x * i_max),
        st.sampled_from([1e300, -1e300, 9e307, 1e154, -1e160, 5e-324]),
    )
    reference = st.one_of(
        st.floats(-1.2, 1.2).map(lambda x: x * i_max),
        st.sampled_from([9e307, -9e307, 1.7e308, 1e200, -1e160, 1e154]),
    )
    m = (
        draw(current),
        draw(current),
        draw(angles),
        draw(speeds),
        draw(reference),
        draw(reference),
        draw(states),
    )
    return motor, m


def assert_same_decision(d, r) -> None:
    """The core's decision ``d`` is the reference's ``r``: state, counts, flags and the cost
    bit for bit (the same operations in the same order; NaN against NaN)."""
    assert d.state == r.state
    assert d.evaluations == r.evaluations
    assert d.limited == r.limited
    assert d.fault == r.fault
    assert d.cost == r.cost or (math.isnan(d.cost) and math.isnan(r.cost))


def assert_same_sphere_decision(d, r) -> None:
    """:func:`assert_same_decision`, and sphere decoding's sequence, budget flag and
    certificate (``lower_bound``, ``gap``) bit for bit."""
    assert_same_decision(d, r)
    assert d.sequence == r.sequence and d.budget_hit == r.budget_hit
    assert (d.lower_bound, d.gap) == (r.lower_bound, r.gap)
