"""The Rust controllers against the plain-Python reference, on random inputs.

The reference performs the same floating-point operations in the same order, and
the sine and cosine are the same written-out fdlibm algorithm on both sides
(``rust/core/src/math.rs``, ``reference.sin_cos``), so the applied
state, the per-level counts, the flags *and the cost* must agree bit for bit: no tolerance.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pmsm_fcs as pf
from pmsm_fcs import reference

from strategies import (
    CONFIGS,
    assert_same_decision,
    assert_same_sphere_decision,
    costs,
    lambdas,
    measurements,
    motors,
    offsets,
    previous_sequences,
    sample_times,
)

# The reference is slow at large trees (full-4: 4680 evaluations in Python).
EXAMPLES = {
    ("full", 4): 25,
    ("full", 3): 80,
    ("im", 4): 120,
    ("bnb", 4): 60,
    ("bnb", 5): 25,
    ("sphere", 4): 60,
}


# Bit for bit: the same operations in the same order (see the module docstring).
_same = assert_same_decision


@pytest.mark.parametrize(("strategy", "horizon"), CONFIGS)
def test_rust_equals_reference(strategy, horizon):
    check_rust_equals_reference(strategy, horizon, EXAMPLES.get((strategy, horizon), 200))


def check_rust_equals_reference(strategy: str, horizon: int, max_examples: int) -> None:
    """Rust and the reference, bit for bit, on random motors, settings and measurements
    (also run at every vector level by ``test_simd``)."""

    @settings(
        max_examples=max_examples,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow],
    )
    @given(
        motor=motors(),
        ts=sample_times,
        lam=lambdas,
        offset=offsets,
        im_cost=st.sampled_from(pf._core.IM_COSTS),
        cost=costs,
        m=measurements(),
    )
    def check(motor, ts, lam, offset, im_cost, cost, m):
        kw = dict(
            ts=ts,
            strategy=strategy,
            horizon=horizon,
            lambda_sw=lam,
            im_cost=im_cost,
            angle_offset=offset,
            cost=cost,
        )
        d = pf.Controller(motor, **kw).decide(*m)
        r = reference.Controller(motor, **kw).decide(*m)
        _same(d, r)
        assert not math.isnan(d.cost)
        assert 0 <= d.state <= 7

    check()


@settings(max_examples=60, deadline=None)
@given(
    cfg=st.sampled_from([c for c in CONFIGS if c[1] <= 3]),
    batch=st.lists(measurements(), min_size=1, max_size=12),
    cost=costs,
)
def test_batch_equals_single_decisions(cfg, batch, cost):
    strategy, horizon = cfg
    ctrl = pf.Controller(pf.MotorParams.paper(), strategy=strategy, horizon=horizon, cost=cost)
    cols = list(zip(*batch))
    arrays = [np.array(c, dtype=np.float64) for c in cols[:6]]
    applied = np.array(cols[6], dtype=np.int64)
    out = ctrl.decide_batch(*arrays, applied, details=True)
    states = ctrl.decide_batch(*arrays, applied.astype(np.uint8))
    for k, m in enumerate(batch):
        d = ctrl.decide(*m)
        assert out["state"][k] == d.state == states[k]
        assert out["cost"][k] == d.cost
        assert tuple(out["evaluations"][k]) == d.evaluations
        assert bool(out["limited"][k]) == d.limited
        assert bool(out["fault"][k]) == d.fault


@settings(max_examples=150, deadline=None)
@given(horizon=st.sampled_from([2, 3, 4]), motor=motors(), m=measurements(), lam=lambdas)
def test_im_applies_best_or_second_best_of_level_one(horizon, motor, m, lam):
    d = pf.Controller(motor, strategy="im", horizon=horizon, lambda_sw=lam).decide(*m)
    if d.limited:
        return
    level1 = reference.Controller(motor, strategy="single", lambda_sw=lam).candidates(*m)
    keys = sorted((g, n, j) for j, (_, g, n) in enumerate(level1))
    best = keys[0][2]
    second = next(k[2] for k in keys if not pf.switching.same_voltage(k[2], best))
    assert d.state in (best, second)


@pytest.mark.parametrize(
    "horizon", [h for s, h in CONFIGS if s == "bnb" and h <= pf._core.STRATEGIES["full"][1]]
)
def test_branch_and_bound_is_full_enumeration(horizon):
    # Same state, cost (bit for bit), limit flag: the exact optimum and the tie rule of spec §4,
    # with the switching weight and the current limit in play (currents beyond i_max).
    @settings(max_examples={4: 40, 3: 120}.get(horizon, 300), deadline=None)
    @given(
        motor=motors(), m=measurements(), lam=lambdas, offset=offsets, ts=sample_times, cost=costs
    )
    def check(motor, m, lam, offset, ts, cost):
        kw = dict(ts=ts, horizon=horizon, lambda_sw=lam, angle_offset=offset, cost=cost)
        full = pf.Controller(motor, strategy="full", **kw).decide(*m)
        bnb = pf.Controller(motor, strategy="bnb", **kw).decide(*m)
        assert (bnb.state, bnb.cost, bnb.limited, bnb.fault) == (
            full.state,
            full.cost,
            full.limited,
            full.fault,
        )
        assert bnb.total_evaluations <= full.total_evaluations
        assert bnb.evaluations[0] == 8

    check()


@settings(max_examples=150, deadline=None)
@given(motor=motors(), m=measurements(), lam=lambdas)
def test_full_horizon_one_is_single(motor, m, lam):
    single = pf.Controller(motor, strategy="single", lambda_sw=lam).decide(*m)
    full = pf.Controller(motor, strategy="full", horizon=1, lambda_sw=lam).decide(*m)
    assert (single.state, single.cost, single.evaluations, single.limited) == (
        full.state,
        full.cost,
        full.evaluations,
        full.limited,
    )


@settings(max_examples=100, deadline=None)
@given(motor=motors(), m=measurements(), horizon=st.sampled_from([2, 3]))
def test_full_cost_is_a_lower_bound_of_every_sequence_it_could_apply(motor, m, horizon):
    # The full search's cost is the minimum over all 8^N summed costs; in particular no
    # greedy (IM accumulated) path can be cheaper.
    full = pf.Controller(motor, strategy="full", horizon=horizon).decide(*m)
    im = pf.Controller(motor, strategy="im", horizon=horizon, im_cost="accumulated").decide(*m)
    assert full.cost <= im.cost


@settings(max_examples=100, deadline=None)
@given(m=measurements())
def test_non_finite_measurement_gives_a_fault_decision(m):
    bad = list(m)
    bad[hash(m) % 6] = float("nan")
    for strategy, horizon in CONFIGS:
        d = pf.Controller(pf.MotorParams.paper(), strategy=strategy, horizon=horizon).decide(*bad)
        r = reference.Controller(pf.MotorParams.paper(), strategy=strategy, horizon=horizon)
        _same(d, r.decide(*bad))
        assert d.fault and d.state in (0, 7)
        assert d.evaluations == (0,) * horizon


SPHERE_SMALL = [h for s, h in CONFIGS if s == "sphere"]


@pytest.mark.parametrize("horizon", SPHERE_SMALL)
def test_sphere_equals_the_reference_decoder(horizon):
    # The plain-Python decoder (reference._decide_sphere) against the core, bit for bit:
    # state, cost, counts, flags, the sequence and the budget flag, with random warm
    # starts and budgets from the smallest allowed (the budget is hit) to the default.
    @settings(max_examples={4: 60, 3: 120}.get(horizon, 200), deadline=None)
    @given(
        motor=motors(),
        m=measurements(),
        lam=lambdas,
        offset=offsets,
        ts=sample_times,
        cost=costs,
        previous=previous_sequences,
        budget=st.one_of(st.none(), st.integers(9 * horizon, 40 * horizon)),
    )
    def check(motor, m, lam, offset, ts, cost, previous, budget):
        kw = dict(
            ts=ts,
            strategy="sphere",
            horizon=horizon,
            lambda_sw=lam,
            angle_offset=offset,
            cost=cost,
            node_budget=budget,
        )
        d = pf.Controller(motor, **kw).decide(*m, previous=previous)
        r = reference.Controller(motor, **kw).decide(*m, previous=previous)
        # The certificate too, bit for bit; a gap only where the budget stopped the search.
        assert_same_sphere_decision(d, r)
        assert d.lower_bound <= d.cost and (d.budget_hit or d.gap == 0.0)
        assert d.sequence[0] == d.state
        assert sum(d.evaluations) <= pf.Controller(motor, **kw).node_budget

    check()


@pytest.mark.parametrize("horizon", [6, 8])
def test_sphere_equals_the_reference_decoder_at_long_horizons_with_small_budgets(horizon):
    # Where the cost-to-go bounds act on most levels: the reference against the core with
    # budgets small enough for Python (the budget is hit, the certificate is reported).
    @settings(max_examples=25, deadline=None)
    @given(
        motor=motors(),
        m=measurements(),
        lam=lambdas,
        cost=costs,
        previous=previous_sequences,
        budget=st.integers(9 * horizon, 30 * horizon),
    )
    def check(motor, m, lam, cost, previous, budget):
        kw = dict(strategy="sphere", horizon=horizon, lambda_sw=lam, cost=cost, node_budget=budget)
        d = pf.Controller(motor, **kw).decide(*m, previous=previous)
        r = reference.Controller(motor, **kw).decide(*m, previous=previous)
        assert_same_sphere_decision(d, r)

    check()


@pytest.mark.parametrize("horizon", [h for h in SPHERE_SMALL if h <= 4])
def test_sphere_is_full_enumeration_with_the_squared_error(horizon):
    # The same state, cost (bit for bit) and limit flag as full enumeration with l2, the
    # switching weight and the current limit in play, whatever the warm start.
    @settings(max_examples={4: 40, 3: 120}.get(horizon, 300), deadline=None)
    @given(
        motor=motors(),
        m=measurements(),
        lam=lambdas,
        offset=offsets,
        ts=sample_times,
        previous=previous_sequences,
    )
    def check(motor, m, lam, offset, ts, previous):
        kw = dict(ts=ts, horizon=horizon, lambda_sw=lam, angle_offset=offset, cost="l2")
        full = pf.Controller(motor, strategy="full", **kw).decide(*m)
        sph = pf.Controller(
            motor, strategy="sphere", node_budget=pf._core.MAX_NODE_BUDGET, **kw
        ).decide(*m, previous=previous)
        assert not sph.budget_hit
        assert (sph.state, sph.cost, sph.limited, sph.fault) == (
            full.state,
            full.cost,
            full.limited,
            full.fault,
        )
        # The warm start adds at most its steps 2 to N-1 and the eight last states.
        assert sph.total_evaluations <= full.total_evaluations + horizon + 6
        assert sph.lower_bound == sph.cost and sph.gap == 0.0

    check()


@pytest.mark.parametrize("horizon", [5, 6])
def test_sphere_is_branch_and_bound_on_sampled_states(horizon):
    # Beyond full's horizons: the sphere decoder against branch and bound (itself held to
    # full enumeration), with l2, on a sample of states from the closed-loop ranges.
    @settings(max_examples=40, deadline=None)
    @given(motor=motors(), m=measurements(), lam=lambdas, previous=previous_sequences)
    def check(motor, m, lam, previous):
        kw = dict(horizon=horizon, lambda_sw=lam, cost="l2")
        bnb = pf.Controller(motor, strategy="bnb", **kw).decide(*m)
        sph = pf.Controller(
            motor, strategy="sphere", node_budget=pf._core.MAX_NODE_BUDGET, **kw
        ).decide(*m, previous=previous)
        assert (sph.state, sph.cost, sph.limited) == (bnb.state, bnb.cost, bnb.limited)

    check()


def test_sphere_batch_with_warm_starts_equals_single_decisions():
    rng = np.random.default_rng(7)
    n, h = 200, 6
    cols = [rng.uniform(-12, 12, n) for _ in range(2)] + [
        rng.uniform(-10, 10, n),
        rng.uniform(-2000, 2000, n),
        rng.uniform(-5, 5, n),
        rng.uniform(-10, 10, n),
    ]
    applied = rng.integers(0, 8, n).astype(np.uint8)
    previous = rng.integers(0, 8, (n, h + 1)).astype(np.uint8)
    ctrl = pf.Controller(pf.MotorParams.paper(), strategy="sphere", horizon=h, cost="l2")
    out = ctrl.decide_batch(*cols, applied, details=True, previous=previous)
    assert out["sequence"].shape == (n, h)
    for k in range(n):
        d = ctrl.decide(*(float(c[k]) for c in cols), int(applied[k]), previous=list(previous[k]))
        assert out["state"][k] == d.state and out["cost"][k] == d.cost
        assert bool(out["budget_hit"][k]) == d.budget_hit
        if not d.limited:
            assert tuple(out["sequence"][k]) == d.sequence


# -- the extremes: subnormal-scale motors, huge references and currents ---------------
from strategies import extreme_cases  # noqa: E402


@pytest.mark.parametrize(("strategy", "horizon"), [c for c in CONFIGS if c[1] <= 3])
def test_rust_equals_reference_at_the_extremes(strategy, horizon):
    check_rust_equals_reference_at_the_extremes(strategy, horizon, 150)


def check_rust_equals_reference_at_the_extremes(
    strategy: str, horizon: int, max_examples: int
) -> None:
    """Bit for bit also where norms would underflow, costs overflow and predictions are
    huge: the limit test and the costs stay exact, and a finite cost that overflows is
    the largest double (never inf, which means "beyond the limit")."""

    @settings(
        max_examples=max_examples, deadline=None, suppress_health_check=[HealthCheck.too_slow]
    )
    @given(case=extreme_cases(), lam=lambdas, cost=costs, ts=sample_times)
    def check(case, lam, cost, ts):
        motor, m = case
        kw = dict(ts=ts, strategy=strategy, horizon=horizon, lambda_sw=lam, cost=cost)
        d = pf.Controller(motor, **kw).decide(*m)
        r = reference.Controller(motor, **kw).decide(*m)
        _same(d, r)
        assert not math.isnan(d.cost)
        if d.cost == math.inf:
            assert d.limited
        if not d.limited:
            # The applied state's own prediction is inside the limit (spec §4).
            level1 = reference.Controller(motor, strategy="single", ts=ts).candidates(*m)
            p = level1[d.state][0]
            assert abs(p[0]) <= motor.i_max and abs(p[1]) <= motor.i_max

    check()


@pytest.mark.parametrize("horizon", [1, 2, 3, 4])
def test_bnb_and_sphere_are_full_enumeration_at_the_extremes(horizon):
    @settings(max_examples={4: 40, 3: 100}.get(horizon, 200), deadline=None)
    @given(case=extreme_cases(), lam=lambdas, cost=costs)
    def check(case, lam, cost):
        motor, m = case
        kw = dict(horizon=horizon, lambda_sw=lam, cost=cost)
        full = pf.Controller(motor, strategy="full", **kw).decide(*m)
        bnb = pf.Controller(motor, strategy="bnb", **kw).decide(*m)
        sph = pf.Controller(
            motor, strategy="sphere", node_budget=pf._core.MAX_NODE_BUDGET, **kw
        ).decide(*m)
        for d in (bnb, sph):
            assert (d.state, d.cost, d.limited) == (full.state, full.cost, full.limited)

    check()


def test_overflowing_costs_are_not_limited():
    # Every candidate is within the limit, but the l1 sum over two steps of a 9e307
    # reference overflows: the cost saturates at the largest double, not inf.
    import sys

    for impl in (pf, reference):
        d = impl.Controller(pf.MotorParams.paper(), strategy="full", horizon=2).decide(
            0, 1.5, 0.3, 418.9, 0, 9e307, 4
        )
        assert not d.limited and d.cost == sys.float_info.max


def test_subnormal_scale_motor_respects_the_limit():
    # vdc = 1e-200, i_max = 1e-202: the input terms are as large as the limit; the state
    # applied must keep its own prediction inside it, like the reference.
    motor = pf.MotorParams.paper().replace(vdc=1e-200, i_max=1e-202)
    m = (9.5e-203, 0.0, 0.0, 0.0, 1.2e-202, 0.0, 0)
    level1 = reference.Controller(motor, strategy="single").candidates(*m)
    for strategy, horizon in [("single", 1), ("full", 2), ("bnb", 3), ("im", 2), ("sphere", 3)]:
        d = pf.Controller(motor, strategy=strategy, horizon=horizon).decide(*m)
        r = reference.Controller(motor, strategy=strategy, horizon=horizon).decide(*m)
        _same(d, r)
        if not d.limited:
            p = level1[d.state][0]
            assert abs(p[0]) <= motor.i_max and abs(p[1]) <= motor.i_max
