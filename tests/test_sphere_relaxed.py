"""Geyer and Quevedo's bound in sphere decoding (``relaxed_bound=True``: the relaxed
problem's cost-to-go, spec "Sphere decoding: bounds and certificate"; l2 with
``lambda_sw > 0``): the core against the reference bit for bit; admissible: it never prunes
the optimum, against full enumeration and branch and bound at N <= 6 and against the search
without it at N = 7 and 8; ``lower_bound <= optimum <= cost`` against the exact search at
N <= 10 on closed-loop-like states; off by default, and a switch that changes the search.
"""

from __future__ import annotations

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import pmsm_fcs as pf
from pmsm_fcs import reference
from pmsm_fcs.reference import sphere as reference_sphere

from strategies import measurements, motors, offsets, previous_sequences, sample_times

#: Switching weights that engage the bound (the reproduction's grid is 0.073 to 0.585).
positive_lambdas = st.one_of(st.sampled_from([0.073, 0.146, 0.366, 0.585]), st.floats(0.01, 2.0))

#: Near the paper motor's operating range (i_max = 10 A): closed-loop-like states.
near = st.tuples(
    st.floats(-3.0, 3.0), st.floats(-9.0, 9.0), st.floats(-50.0, 50.0),
    st.floats(-2200.0, 2200.0), st.floats(-2.0, 2.0), st.floats(-9.0, 9.0), st.integers(0, 7),
)  # fmt: skip


def _applies(motor, kw, m) -> bool:
    """Whether the reference's decision of ``m`` uses the relaxed bound (asked for unless
    ``kw`` says ``relaxed_bound=False``)."""
    seen = []
    original = reference_sphere.relaxed_of

    def spy(ctrl, step):
        r = original(ctrl, step)
        seen.append(r is not None)
        return r

    reference_sphere.relaxed_of = spy
    try:
        reference.Controller(
            motor, **{"relaxed_bound": True, **kw, "node_budget": 9 * kw["horizon"]}
        ).decide(*m)
    finally:
        reference_sphere.relaxed_of = original
    return bool(seen and seen[0])


@pytest.mark.parametrize("horizon", [2, 3, 4, 6, 8])
def test_the_relaxed_bound_equals_the_reference(horizon):
    applied = []

    @settings(max_examples={2: 120, 3: 80, 4: 50}.get(horizon, 25), deadline=None)
    @given(
        motor=motors(),
        m=st.one_of(measurements(), near),
        lam=positive_lambdas,
        offset=offsets,
        ts=sample_times,
        previous=previous_sequences,
        budget=st.integers(9 * horizon, 30 * horizon + 200),
    )
    def check(motor, m, lam, offset, ts, previous, budget):
        kw = dict(ts=ts, strategy="sphere", horizon=horizon, lambda_sw=lam, cost="l2",
                  angle_offset=offset, node_budget=budget, relaxed_bound=True)  # fmt: skip
        d = pf.Controller(motor, **kw).decide(*m, previous=previous)
        r = reference.Controller(motor, **kw).decide(*m, previous=previous)
        assert (d.state, d.evaluations, d.limited, d.fault) == (
            r.state, r.evaluations, r.limited, r.fault)  # fmt: skip
        assert d.cost == r.cost and d.sequence == r.sequence and d.budget_hit == r.budget_hit
        assert (d.lower_bound, d.gap) == (r.lower_bound, r.gap)
        applied.append(_applies(motor, kw, m))

    check()
    # The bound was in play (not gated off) in most decisions.
    assert sum(applied) > 0.5 * len(applied), f"applied in {sum(applied)} of {len(applied)}"


@pytest.mark.parametrize("horizon", [2, 3, 4, 5, 6])
def test_the_relaxed_bound_never_prunes_the_optimum_of_full_enumeration(horizon):
    # Full enumeration at N <= 4, branch and bound (held to it) at 5 and 6: the same
    # state, cost bit for bit and limit flag, with the bound in play.
    @settings(max_examples={5: 40, 6: 25}.get(horizon, 150), deadline=None)
    @given(motor=motors(), m=st.one_of(measurements(), near), lam=positive_lambdas,
           ts=sample_times, previous=previous_sequences)  # fmt: skip
    def check(motor, m, lam, ts, previous):
        kw = dict(ts=ts, horizon=horizon, lambda_sw=lam, cost="l2")
        other = pf.Controller(motor, strategy="full" if horizon <= 4 else "bnb", **kw).decide(*m)
        sph = pf.Controller(
            motor,
            strategy="sphere",
            node_budget=pf._core.MAX_NODE_BUDGET,
            relaxed_bound=True,
            **kw,
        ).decide(*m, previous=previous)
        assert not sph.budget_hit
        assert (sph.state, sph.cost, sph.limited) == (other.state, other.cost, other.limited)
        assert sph.lower_bound == sph.cost and sph.gap == 0.0

    check()


@pytest.mark.parametrize("horizon", [7, 8])
def test_the_relaxed_bound_never_prunes_the_optimum_of_the_search_without_it(horizon):
    # Beyond branch and bound's horizons: the core's exact search with the bound against
    # the reference's exact search without it, on closed-loop-like states of the paper motor.
    @settings(max_examples=6, deadline=None)
    @given(m=near, lam=st.sampled_from([0.073, 0.146, 0.366, 0.585]))
    def check(m, lam):
        motor = pf.MotorParams.paper()
        kw = dict(strategy="sphere", horizon=horizon, lambda_sw=lam, cost="l2",
                  node_budget=pf._core.MAX_NODE_BUDGET)  # fmt: skip
        d = pf.Controller(motor, relaxed_bound=True, **kw).decide(*m)
        r = reference.Controller(motor, **kw).decide(*m)
        assert not d.budget_hit and not r.budget_hit
        assert (d.state, d.cost, d.limited) == (r.state, r.cost, r.limited)

    check()


@settings(max_examples=30, deadline=None)
@given(m=near, horizon=st.integers(5, 10), lam=st.sampled_from([0.073, 0.146, 0.366, 0.585]),
       budget=st.integers(200, 4000))  # fmt: skip
def test_the_certificate_holds_with_the_relaxed_bound(m, horizon, lam, budget):
    motor = pf.MotorParams.paper()
    kw = dict(strategy="sphere", horizon=horizon, lambda_sw=lam, cost="l2")
    d = pf.Controller(motor, node_budget=max(budget, 9 * horizon), relaxed_bound=True, **kw)
    d = d.decide(*m)
    exact = pf.Controller(motor, node_budget=pf._core.MAX_NODE_BUDGET, **kw).decide(*m)
    assume(not exact.budget_hit and not exact.limited)
    assert d.lower_bound <= exact.cost <= d.cost
    if d.cost > exact.cost:
        assert d.gap > 0.0
    if not d.budget_hit:
        assert (d.state, d.cost) == (exact.state, exact.cost)


def test_the_certificate_holds_on_closed_loop_states_at_horizon_10():
    # The bench's recorded run, warm-started as a drive, at the default budget.
    from pmsm_fcs.bench import sphere
    from pmsm_fcs.bench.states import record_states

    states, _ = record_states()
    motor = pf.MotorParams.paper()
    hits = 0
    for lam in (0.146, 0.585):
        kw = dict(strategy="sphere", horizon=10, lambda_sw=lam, cost="l2")
        ctrl = pf.Controller(motor, node_budget=1500, relaxed_bound=True, **kw)
        exact = pf.Controller(motor, node_budget=pf._core.MAX_NODE_BUDGET, **kw)
        for sl in sphere.windows(states, 30).values():
            for d, e in sphere.chain(ctrl, states, sl, exact):
                assert not e.budget_hit
                assert d.lower_bound <= e.cost <= d.cost
                assert d.cost == e.cost or d.gap > 0.0
                hits += d.budget_hit
    assert hits > 0, "the budget never stopped the search: the certificate was not tested"


def test_the_bound_is_off_where_it_does_not_apply():
    motor = pf.MotorParams.paper()
    m = (0.5, 3.0, 0.3, 418.0, 0.0, 4.0, 1)
    base = dict(strategy="sphere", horizon=6, angle_offset=0.0)
    # Off unless asked for.
    assert not _applies(motor, {**base, "lambda_sw": 0.146, "cost": "l2",
                                "relaxed_bound": False}, m)  # fmt: skip
    assert _applies(motor, {**base, "lambda_sw": 0.146, "cost": "l2"}, m)
    assert not _applies(motor, {**base, "lambda_sw": 0.0, "cost": "l2"}, m)
    assert not _applies(motor, {**base, "lambda_sw": 0.146, "cost": "l1"}, m)
    # A switching weight so small that Z is ill-conditioned: gated off.
    assert not _applies(motor, {**base, "lambda_sw": 1e-9, "cost": "l2"}, m)


def test_the_bound_is_off_by_default_and_the_switch_changes_the_search():
    # The same closed-loop-like decisions: the default (no relaxed bound) is the reference
    # without it, bit for bit; asking for it keeps the optimum and, somewhere, saves
    # evaluations of the exact search (the count comes from the code that evaluates).
    motor = pf.MotorParams.paper()
    kw = dict(strategy="sphere", horizon=8, lambda_sw=0.366, cost="l2",
              node_budget=pf._core.MAX_NODE_BUDGET)  # fmt: skip
    plain, relaxed = pf.Controller(motor, **kw), pf.Controller(motor, relaxed_bound=True, **kw)
    assert (plain.relaxed_bound, relaxed.relaxed_bound) == (False, True)
    assert "relaxed_bound=True" in repr(relaxed) and "relaxed_bound" not in repr(plain)
    ref = reference.Controller(motor, **kw)
    saved = 0
    for m in [(0.5, 3.0, 0.3, 418.0, 0.0, 4.0, 1), (-1.0, 6.0, 2.0, 900.0, 0.0, 8.0, 3),
              (0.0, -2.0, 4.0, -600.0, -1.0, -5.0, 6)]:  # fmt: skip
        a, b, r = plain.decide(*m), relaxed.decide(*m), ref.decide(*m)
        assert (a.state, a.cost, a.evaluations, a.sequence) == (
            r.state, r.cost, r.evaluations, r.sequence)  # fmt: skip
        assert (b.state, b.cost, b.sequence) == (a.state, a.cost, a.sequence)
        assert sum(b.evaluations) <= sum(a.evaluations)
        saved += sum(a.evaluations) - sum(b.evaluations)
    assert saved > 0


@pytest.mark.parametrize("bad", [1, 0, "yes", None, 1.0])
def test_relaxed_bound_takes_a_truth_value_only(bad):
    motor = pf.MotorParams.paper()
    for make in (pf.Controller, reference.Controller):
        with pytest.raises((pf.ParameterError, TypeError)) as info:
            make(motor, strategy="sphere", horizon=4, relaxed_bound=bad)
        assert "relaxed_bound" in str(info.value)
