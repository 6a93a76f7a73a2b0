"""The vector-instruction levels of single, full and IM (``pf.simd_levels``).

Every level this CPU has must decide exactly as the plain-Python reference (bit for bit,
as ``test_hypothesis_controller`` checks the default level), and a batch must come out the
same at every level; the level is chosen from what the CPU reports and can only be capped.
"""

from __future__ import annotations

import platform
from pathlib import Path

import numpy as np
import pytest
from test_hypothesis_controller import (
    check_rust_equals_reference,
    check_rust_equals_reference_at_the_extremes,
)

import pmsm_fcs as pf

LEVELS = pf.simd_levels()
# The searches compiled per vector level (Controller.simd_levels).
ENUMERATIONS = [
    ("single", 1), ("full", 1), ("full", 2), ("full", 3), ("full", 4), ("im", 2), ("im", 3),
    ("im", 4),
]  # fmt: skip
EXAMPLES = {("full", 4): 20, ("full", 3): 60, ("im", 4): 100}


@pytest.fixture
def level(request):
    """Runs the test at the level ``request.param`` and restores the previous one."""
    previous = pf.set_simd_level(request.param)
    assert pf.simd_level() == request.param
    yield request.param
    pf.set_simd_level(previous)


@pytest.mark.parametrize("level", LEVELS, indirect=True)
@pytest.mark.parametrize(("strategy", "horizon"), ENUMERATIONS)
def test_every_level_equals_the_reference(level, strategy, horizon):
    check_rust_equals_reference(strategy, horizon, EXAMPLES.get((strategy, horizon), 150))


@pytest.mark.parametrize("level", LEVELS, indirect=True)
@pytest.mark.parametrize(("strategy", "horizon"), [c for c in ENUMERATIONS if c[1] <= 3])
def test_every_level_equals_the_reference_at_the_extremes(level, strategy, horizon):
    check_rust_equals_reference_at_the_extremes(strategy, horizon, 100)


def test_a_batch_is_the_same_at_every_level():
    rng = np.random.default_rng(3)
    n = 4_000
    motor = pf.MotorParams.paper()
    cols = dict(
        i_d=rng.uniform(-12, 12, n),
        i_q=rng.uniform(-12, 12, n),
        theta_e=rng.uniform(-7, 7, n),
        w_e=rng.uniform(-3000, 3000, n),
        i_d_ref=rng.uniform(-2, 2, n),
        i_q_ref=rng.uniform(-11, 11, n),
        applied=rng.integers(0, 8, n).astype(np.uint8),
    )
    previous = pf.simd_level()
    try:
        for strategy, horizon in ENUMERATIONS:
            ctrl = pf.Controller(motor, strategy=strategy, horizon=horizon, lambda_sw=0.01)
            results = []
            for name in LEVELS:
                pf.set_simd_level(name)
                results.append(ctrl.decide_batch(**cols, details=True))
            for other in results[1:]:
                for key, value in results[0].items():
                    np.testing.assert_array_equal(other[key], value, err_msg=key, strict=True)
    finally:
        pf.set_simd_level(previous)


def _cpu_flags() -> set[str]:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("flags"):
            return set(line.split(":", 1)[1].split())
    raise AssertionError("no flags line in /proc/cpuinfo")


@pytest.mark.skipif(
    platform.machine() != "x86_64" or not Path("/proc/cpuinfo").is_file(),
    reason="the CPU's flags are read from Linux's /proc/cpuinfo on x86-64",
)
def test_the_levels_are_what_the_cpu_reports():
    flags = _cpu_flags()
    expected = ["baseline"]
    if "avx2" in flags:
        expected.append("avx2")
        if "avx512f" in flags:
            expected.append("avx512")
    assert LEVELS == expected
    # Without a cap the widest is used.
    assert pf.simd_level() == expected[-1]


def test_set_simd_level_returns_the_previous_level_and_checks_its_argument():
    start = pf.simd_level()
    try:
        assert pf.set_simd_level("baseline") == start
        assert pf.simd_level() == "baseline"
        assert pf.set_simd_level(LEVELS[-1]) == "baseline"
        with pytest.raises(pf.ParameterError, match=r"level = 'sse9'.*baseline"):
            pf.set_simd_level("sse9")
        with pytest.raises(pf.ArgumentTypeError, match="level"):
            pf.set_simd_level(2)
        assert pf.simd_level() == LEVELS[-1], "a bad argument changes nothing"
    finally:
        pf.set_simd_level(start)


def test_each_controller_names_the_levels_its_search_runs_at():
    motor = pf.MotorParams.paper()

    def levels(strategy, horizon, **kw):
        return pf.Controller(motor, strategy=strategy, horizon=horizon, **kw).simd_levels

    # Compiled once: the baseline only.
    for strategy, horizon in [("bnb", 3), ("bnb", 6), ("sphere", 5)]:
        assert levels(strategy, horizon) == ["baseline"]
    # AVX-512 only where it measured faster (full-3); the others stop at AVX2.
    assert levels("full", 3) == LEVELS
    for strategy, horizon in [("single", 1), ("full", 2), ("full", 4), ("im", 2), ("im", 4)]:
        assert levels(strategy, horizon) == LEVELS[:2]
    start = pf.simd_level()
    try:
        for name in LEVELS:
            pf.set_simd_level(name)
            for strategy, horizon in [("full", 3), ("single", 1), ("bnb", 3)]:
                ctrl = pf.Controller(motor, strategy=strategy, horizon=horizon)
                own = ctrl.simd_levels
                # The level it uses: the cap, lowered to its own widest.
                assert ctrl.simd_level == own[min(LEVELS.index(name), len(own) - 1)]
    finally:
        pf.set_simd_level(start)
