"""The Rust closed loop (pmsm_fcs.engine, rust/sim) against the Python loop (simulation.run).

Tolerance: both loops perform the same IEEE-754 operations in the same order (the RK4 stages
of ``Plant._rk4_scalar``, the held-speed matrix exponential, the sensor transforms) and call
the platform's libm for sin and cos, so they are expected to agree bit for bit; on the
development machine they do (maximum difference 0). The comparison allows ``TOL`` = 1e-9 in
A, rad/s, rad and N m so that a libm or numpy cos differing by an ulp (1e-16 relative), which
a stable loop carries along at about that relative size, does not fail the test, while any
real difference in the model or the loop (effects of 1e-3 and more) does. The switching
sequences must be identical; if they ever part, the test demands proof that the decision
that parted them was a near-tie (the same decision flips between the two engines' inputs,
which differ by less than ``TOL``) and compares the runs up to that period only.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import pmsm_fcs as pf
from pmsm_fcs import _core
from pmsm_fcs.engine import run_rust, run_rust_batch
from pmsm_fcs.errors import ArrayShapeError, ArrayTypeError, ParameterError
from pmsm_fcs.simulation import (
    RESULT_FIELDS,
    SimConfig,
    Steps,
    rpm_to_rad_s,
    run,
    run_batch,
)
from pmsm_fcs.transforms import dq_to_abc

TOL = 1e-9
FLOATS = ("i_d", "i_q", "i_a", "i_b", "i_c", "w_m", "theta_e", "T_e", "i_q_ref")
MOTOR = pf.MotorParams.paper()
W_1000 = rpm_to_rad_s(1000.0)
LOAD_STEP = Steps(0.0, ((0.05, 5.0),))


def config(**kw) -> SimConfig:
    base = dict(motor=MOTOR, w_ref=W_1000, t_end=0.1)  # 3333 periods at 30 us
    base.update(kw)
    return SimConfig(**base)


CASES = {
    "single-pi": config(strategy="single"),
    "im2-pi": config(strategy="im", horizon=2),
    "full2-pi": config(strategy="full", horizon=2),
    "single-pi-load-step": config(strategy="single", t_load=LOAD_STEP),
    "im2-eso-load-step": config(strategy="im", speed_loop="eso", t_load=LOAD_STEP),
    "full2-eso-bandwidth-flying-start": config(  # the ESO starts at z1 = measured speed
        strategy="full", speed_loop="eso", eso="bandwidth", t_load=LOAD_STEP, w_m0=W_1000 / 2
    ),
    "im3-accumulated-lambda": config(
        strategy="im", horizon=3, im_cost="accumulated", lambda_sw=0.05, t_end=0.05
    ),
    "held-speed-iq-steps": config(
        strategy="im",
        speed_loop="none",
        held_speed=True,
        w_m0=W_1000,
        i_q_ref=Steps(0.0, ((0.01, 5.0), (0.03, -3.0))),
        t_end=0.05,
    ),
    "reversal-ld-ne-lq-mismatch": config(
        strategy="single",
        motor=MOTOR.replace(lq=12e-3, b=1e-3),
        controller_motor=MOTOR.replace(rs=1.5),
        w_ref=Steps(W_1000 / 2, ((0.04, -W_1000 / 2),)),
        theta_e0=-1.0,
        i_d0=0.5,
    ),
    "noise-and-offset": config(
        strategy="im",
        current_noise_std=0.05,
        speed_noise_std=0.5,
        angle_noise_std=2e-3,
        current_offset=(0.03, 0.0, -0.02),
        seed=7,
    ),
}


def first_divergence(a: np.ndarray, b: np.ndarray) -> int:
    diff = np.flatnonzero(a != b)
    return int(diff[0]) if diff.size else len(a)


def assert_near_tie(cfg: SimConfig, py, rs, j: int) -> None:
    """state[j] is the decision of period j-1: it must flip between the two engines' inputs."""
    assert not cfg.noisy, "a noisy run's measured inputs are not logged: no near-tie proof"
    k = j - 1
    ctrl = cfg.controller()
    p = float(cfg.controller_motor.p)
    gaps = [abs(float(getattr(py, f)[k]) - float(getattr(rs, f)[k])) for f in FLOATS]
    assert max(gaps) < TOL, f"inputs at {k} differ by {max(gaps)}: not a near-tie"
    decisions = [
        ctrl.decide(r.i_d[k], r.i_q[k], r.theta_e[k], p * r.w_m[k], 0.0, r.i_q_ref[k], r.state[k])
        for r in (py, rs)
    ]
    assert [d.state for d in decisions] == [py.state[j], rs.state[j]]
    assert abs(decisions[0].cost - decisions[1].cost) < 1e-6


def assert_same_run(cfg: SimConfig, py, rs) -> None:
    assert len(py) == len(rs) == cfg.n_periods
    j = first_divergence(py.state, rs.state)
    if j < len(py):
        assert_near_tie(cfg, py, rs, j)
    for name in FLOATS:
        a, b = getattr(py, name)[:j], getattr(rs, name)[:j]
        worst = float(np.max(np.abs(a - b)))
        assert worst <= TOL, f"{name}: max |python - rust| = {worst}"
    for name in ("state", "evaluations", "limited", "fault", "t", "T_L", "w_ref", "i_d_ref"):
        np.testing.assert_array_equal(getattr(py, name)[:j], getattr(rs, name)[:j], name)


@pytest.mark.parametrize("name", list(CASES))
def test_rust_loop_matches_python_loop(name: str) -> None:
    cfg = CASES[name]
    py, rs = run(cfg), run_rust(cfg)
    assert_same_run(cfg, py, rs)
    # The runs did something worth comparing: the states switch and the currents move.
    assert len(np.unique(rs.state)) >= 4
    assert np.ptp(rs.i_q) > 1.0


def test_results_have_the_python_fields_dtypes_and_metadata() -> None:
    cfg = CASES["im2-eso-load-step"]
    py, rs = run(cfg), run_rust(cfg)
    for name in RESULT_FIELDS:
        assert getattr(rs, name).dtype == getattr(py, name).dtype, name
        assert getattr(rs, name).shape == (cfg.n_periods,), name
    assert rs.metadata == cfg.to_dict() == py.metadata
    i_a, i_b, i_c = dq_to_abc(rs.i_d, rs.i_q, rs.theta_e)
    for got, want in ((rs.i_a, i_a), (rs.i_b, i_b), (rs.i_c, i_c)):  # formed in Rust
        np.testing.assert_allclose(got, want, rtol=0.0, atol=TOL)
    m = cfg.motor
    np.testing.assert_allclose(rs.T_e, 1.5 * m.p * m.psi_f * rs.i_q, rtol=1e-14, atol=1e-14)
    # A closed loop, not a replay: accelerating at the limit (10.5 N m / 0.008 kg m^2 needs
    # 0.08 s to 1000 rpm), iq* sits at i_max and the speed climbs.
    early = rs.t < 0.04
    assert np.all(rs.i_q_ref[early] == MOTOR.i_max)
    assert np.all(np.diff(rs.w_m[early][::100]) > 0.0)


def batch_configs() -> list[SimConfig]:
    """Seven drives of one controller: plants, loops, references, loads, noise all differ."""
    out = []
    for i in range(7):
        out.append(
            config(
                motor=MOTOR.replace(rs=1.3 * (1 + 0.1 * i), j=0.008 * (1 + 0.3 * i)),
                controller_motor=MOTOR,
                strategy="im",
                speed_loop=("pi", "eso", "none")[i % 3],
                i_q_ref=2.0 + i,
                w_ref=rpm_to_rad_s(300.0 + 100.0 * i),
                t_load=Steps(0.0, ((0.02 + 0.002 * i, 1.0 + 0.3 * i),)),
                current_noise_std=0.02 if i in (1, 4) else 0.0,
                seed=i,
                t_end=0.04 if i < 6 else 0.03,  # the last one is shorter: cut
            )
        )
    return out


def test_batch_equals_lone_runs_bit_for_bit_for_any_threads() -> None:
    # Drives 0-3 run as one lock-step group, 4-6 alone; none of that may show.
    cfgs = batch_configs()
    lone = [run_rust(c) for c in cfgs]
    for threads in (1, 2):
        batch = run_rust_batch(cfgs, threads=threads)
        for b, (a, r) in enumerate(zip(lone, batch)):
            assert len(r) == cfgs[b].n_periods
            for name in RESULT_FIELDS:
                np.testing.assert_array_equal(getattr(a, name), getattr(r, name), f"{b} {name}")
            assert a.metadata == r.metadata
    assert not np.array_equal(lone[0].state, lone[1].state[: len(lone[0])])


def test_batch_matches_python_batch() -> None:
    cfgs = batch_configs()[:5]
    for cfg, py, rs in zip(cfgs, run_batch(cfgs), run_rust_batch(cfgs)):
        assert_same_run(cfg, py, rs)


def test_the_speed_loop_objects_are_copied_not_advanced() -> None:
    cfg = CASES["im2-pi"]
    pi = cfg.speed_controller()
    pi.integral = 1.25
    eso = _core.Eso.paper(MOTOR, 10 * cfg.ts, cfg.alpha)
    eso.reset(3.0, -2.0)
    k = 500
    t = np.arange(k) * cfg.ts
    w, z = np.full(k, W_1000), np.zeros(k)
    out = _core.simulate_closed_loop(cfg.controller(), MOTOR, pi, w, z, z)
    assert pi.integral == 1.25
    # The copy started from the object's integrator: the first iq* is kp e + 1.25.
    assert out["i_q_ref"][0] == min(pi.kp * W_1000 + 1.25, MOTOR.i_max)
    _core.simulate_closed_loop(cfg.controller(), MOTOR, eso, w, z, z)
    assert (eso.z1, eso.z2) == (3.0, -2.0)
    assert t.shape == out["w_m"].shape


def test_progress_is_told_the_periods() -> None:
    seen: list[int] = []
    cfg = CASES["single-pi"].replace(t_end=0.003)
    run_rust(cfg, progress=seen.append)
    run_rust_batch([cfg, cfg], progress=seen.append)
    assert seen == [100, 100]


@dataclasses.dataclass(frozen=True)
class _FutureConfig(SimConfig):
    """A SimConfig with a feature the Rust engine has not ported."""

    dead_time: float = 0.0


def test_a_feature_not_ported_is_refused_by_name() -> None:
    run_rust(_FutureConfig(motor=MOTOR, t_end=0.001))  # at its default: fine
    with pytest.raises(ParameterError, match=r"dead_time = 2e-06 .*not ported"):
        run_rust(_FutureConfig(motor=MOTOR, t_end=0.001, dead_time=2e-6))
    with pytest.raises(ParameterError, match=r"configs\[0\]"):
        run_rust_batch([object()])  # type: ignore[list-item]


def test_batch_drives_must_share_the_controller() -> None:
    cfgs = [config(strategy="im"), config(strategy="single")]
    with pytest.raises(ParameterError, match=r"configs\[1\]\.strategy"):
        run_rust_batch(cfgs)
    with pytest.raises(ParameterError, match="non-empty"):
        run_rust_batch([])


K = 20
CTRL = _core.Controller(MOTOR)
OK = np.zeros(K)


def _single(**kw):
    args = dict(controller=CTRL, motor=MOTOR, speed_loop=None, w_ref=OK, t_load=OK, i_q_ref=OK)
    args.update(kw)
    return _core.simulate_closed_loop(**args)


def _batch(**kw):
    z = np.zeros((2, K))
    args = dict(
        controller=CTRL, motors=[MOTOR] * 2, speed_loops=[None] * 2, w_ref=z, t_load=z, i_q_ref=z
    )
    args.update(kw)
    return _core.simulate_closed_loop_batch(**args)


NAN_AT_3 = np.where(np.arange(K) == 3, math.nan, 0.0)

BAD_INPUTS = [
    (_single, dict(t_load=np.zeros(K - 1)), ArrayShapeError, "t_load has length 19"),
    (_single, dict(w_ref=NAN_AT_3), ParameterError, r"w_ref\[3\] = NaN"),
    (_single, dict(w_ref=np.zeros(K, dtype=np.int64)), ArrayTypeError, "w_ref"),
    (_single, dict(w_ref=np.zeros(2 * K)[::2]), ArrayShapeError, "w_ref must be C-contiguous"),
    (
        _single,
        dict(w_ref=np.zeros(0), t_load=np.zeros(0), i_q_ref=np.zeros(0)),
        ArrayShapeError,
        "w_ref has length 0",
    ),
    (_single, dict(speed_loop="pi"), ArrayTypeError, "speed_loop = 'pi'"),
    (_single, dict(speed_divider=0), ParameterError, "speed_divider = 0"),
    (_single, dict(speed_divider=True), ParameterError, "speed_divider = True"),
    (_single, dict(substeps=0), ParameterError, "substeps = 0"),
    (_single, dict(ts=-1.0), ParameterError, "ts = -1.0"),
    (_single, dict(x0=(math.inf, 0.0, 0.0, 0.0)), ParameterError, r"x0\[0\] = inf"),
    (_single, dict(noise=np.zeros((K, 4))), ArrayShapeError, r"noise has shape \[20, 4\]"),
    (
        _single,
        dict(motor=MOTOR.replace(ld=1.0), held_speed=True, x0=(0, 0, math.nan, 0)),
        ParameterError,
        "w_m = NaN",
    ),
    (_batch, dict(motors=[MOTOR]), ArrayShapeError, "motors has 1 items"),
    (_batch, dict(t_load=np.zeros((3, K))), ArrayShapeError, r"t_load has shape \[3, 20\]"),
    (_batch, dict(w_ref=np.zeros(K)), ArrayTypeError, "w_ref must be a 2-D"),
    (_batch, dict(noisy=np.array([True, False])), ParameterError, "noisy"),
    (_batch, dict(threads=0), ParameterError, "threads = 0"),
    (
        _batch,
        dict(x0=np.array([[0, 0, 0, 0], [0, 0, 0, math.nan]], dtype=float)),
        ParameterError,
        r"drive 1: x0\[3\] = NaN",
    ),
    (_batch, dict(speed_loops=[None, 3]), ArrayTypeError, "speed_loops"),
]


@pytest.mark.parametrize(("call", "kw", "error", "message"), BAD_INPUTS)
def test_bad_inputs_raise_project_errors_naming_the_argument(call, kw, error, message) -> None:
    with pytest.raises(error, match=message):
        call(**kw)
