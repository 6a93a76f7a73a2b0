"""Sphere decoding with a beam for its first radius (``beam_width``, spec "Sphere
decoding: beam"): the core against the reference bit for bit, and the certificate against
the exact search (``MAX_NODE_BUDGET``) on random and closed-loop states at N <= 10:
``lower_bound <= optimum <= cost``, and every decision that is not optimal has ``gap > 0``.
"""

from __future__ import annotations

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import pmsm_fcs as pf
from pmsm_fcs import reference

from strategies import (
    assert_same_sphere_decision,
    costs,
    lambdas,
    measurements,
    motors,
    previous_sequences,
)


def _most(horizon: int, width: int) -> int:
    """The least budget that admits the beam: level one, the warm start, the beam's most
    work and the first dive."""
    return 8 + horizon + 8 * width * (horizon - 1) + 8 * horizon


@pytest.mark.parametrize("horizon", [3, 5, 7])
def test_the_beam_equals_the_reference(horizon):
    @settings(max_examples={3: 30, 5: 12}.get(horizon, 6), deadline=None)
    @given(
        motor=motors(),
        m=measurements(),
        lam=lambdas,
        cost=costs,
        previous=previous_sequences,
        width=st.integers(1, 8),
        extra=st.integers(-40, 200),
    )
    def check(motor, m, lam, cost, previous, width, extra):
        budget = max(9 * horizon, _most(horizon, width) + extra)
        kw = dict(strategy="sphere", horizon=horizon, lambda_sw=lam, cost=cost,
                  node_budget=budget, beam_width=width)  # fmt: skip
        d = pf.Controller(motor, **kw).decide(*m, previous=previous)
        r = reference.Controller(motor, **kw).decide(*m, previous=previous)
        assert_same_sphere_decision(d, r)
        assert sum(d.evaluations) <= budget

    check()


def _certified(d, exact) -> bool:
    """The certificate holds against the exact decision; True when ``d`` is suboptimal."""
    assert not exact.budget_hit
    if exact.limited:
        return False
    assert d.lower_bound <= exact.cost <= d.cost
    if d.cost > exact.cost:
        assert d.gap > 0.0
        return True
    return False


#: Near the paper motor's operating range (i_max = 10 A), where the budget binds and the
#: exact search finishes.
near = st.tuples(
    st.floats(-3.0, 3.0), st.floats(-9.0, 9.0), st.floats(-50.0, 50.0),
    st.floats(-2200.0, 2200.0), st.floats(-2.0, 2.0), st.floats(-9.0, 9.0), st.integers(0, 7),
)  # fmt: skip


@settings(max_examples=40, deadline=None)
@given(
    m=near,
    horizon=st.integers(3, 10),
    lam=st.sampled_from([0.0, 0.073, 0.146, 0.366]),
    cost=costs,
    width=st.integers(1, pf._core.MAX_BEAM_WIDTH),
    extra=st.integers(0, 3000),
)
def test_the_certificate_holds_on_random_states(m, horizon, lam, cost, width, extra):
    motor = pf.MotorParams.paper()
    kw = dict(strategy="sphere", horizon=horizon, lambda_sw=lam, cost=cost)
    budget = min(_most(horizon, width) + extra, pf._core.MAX_NODE_BUDGET)
    d = pf.Controller(motor, node_budget=budget, beam_width=width, **kw).decide(*m)
    exact = pf.Controller(motor, node_budget=pf._core.MAX_NODE_BUDGET, **kw).decide(*m)
    assume(not exact.budget_hit)
    _certified(d, exact)


def test_the_certificate_holds_on_closed_loop_states():
    # The bench's recorded run, warm-started as a drive, at N = 10 where the budget binds.
    from pmsm_fcs.bench import sphere
    from pmsm_fcs.bench.states import record_states

    states, _ = record_states()
    motor = pf.MotorParams.paper()
    wins = sphere.windows(states, 40)
    suboptimal = 0
    for lam in (0.146, 0.366):
        kw = dict(strategy="sphere", horizon=10, lambda_sw=lam, cost="l2")
        ctrl = pf.Controller(motor, node_budget=1200, beam_width=8, **kw)
        exact = pf.Controller(motor, node_budget=pf._core.MAX_NODE_BUDGET, **kw)
        for sl in wins.values():
            for d, e in sphere.chain(ctrl, states, sl, exact):
                suboptimal += _certified(d, e)
    assert suboptimal > 0, "no decision was suboptimal: the certificate was not tested"


def test_beam_width_is_checked_and_reported():
    motor = pf.MotorParams.paper()
    c = pf.Controller(motor, strategy="sphere", horizon=10, beam_width=5)
    assert c.beam_width == 5
    assert pf.Controller(motor).beam_width == pf._core.DEFAULT_BEAM_WIDTH
    for bad in (-1, pf._core.MAX_BEAM_WIDTH + 1):
        with pytest.raises(ValueError, match="beam_width"):
            pf.Controller(motor, strategy="sphere", horizon=10, beam_width=bad)
        with pytest.raises(ValueError, match="beam_width"):
            reference.Controller(motor, strategy="sphere", horizon=10, beam_width=bad)
