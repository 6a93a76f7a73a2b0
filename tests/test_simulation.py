"""Closed-loop simulation (pmsm_fcs.simulation): speed held, currents bounded, the timing
of the loop (one period of computation delay, speed loop every divider periods), batch ==
single runs, noise determinism, results I/O and input validation."""

from __future__ import annotations

import csv
import dataclasses
import json
import math

import numpy as np
import pytest

import pmsm_fcs as pf
from pmsm_fcs import simulation as sim
from pmsm_fcs.errors import ParameterError
from pmsm_fcs.plant import Plant, simulate_open_loop
from pmsm_fcs.transforms import dq_to_abc

MOTOR = pf.MotorParams.paper()
W_1000 = sim.rpm_to_rad_s(1000.0)
#: The speed must stay within this band [rpm] of 1000 rpm once settled (the report's t_c
#: band; the measured worst deviation at zero load is about 0.7 rpm).
BAND_RPM = 2.0
CONTROLLERS = [("single", 1), ("im", 2), ("full", 2)]


def one_period_ripple(motor, ts: float, w_m_max: float) -> float:
    """Largest current change over one period: ts max|di/dt| from the dq model (eq. 1-2)
    with |u| <= 2/3 Vdc, |i| <= i_max and the largest electrical speed."""
    w_e = motor.p * w_m_max
    l_min = min(motor.ld, motor.lq)
    rate = ((2.0 / 3.0) * motor.vdc + motor.rs * motor.i_max
            + w_e * max(motor.ld, motor.lq) * motor.i_max + w_e * motor.psi_f) / l_min  # fmt: skip
    return ts * rate


def assert_currents_bounded(r: sim.Results, motor=MOTOR) -> None:
    bound = motor.i_max + one_period_ripple(motor, r.ts, float(np.abs(r.w_m).max()))
    assert np.all(np.isfinite(r.i_d)) and np.all(np.isfinite(r.i_q))
    assert np.abs(r.i_d).max() <= bound
    assert np.abs(r.i_q).max() <= bound


@pytest.mark.parametrize("speed_loop", ["pi", "eso"])
@pytest.mark.parametrize("strategy,horizon", CONTROLLERS)
def test_closed_loop_reaches_and_holds_1000_rpm(strategy, horizon, speed_loop):
    cfg = sim.SimConfig(MOTOR, strategy=strategy, horizon=horizon, speed_loop=speed_loop,
                        w_ref=W_1000, t_end=0.5)  # fmt: skip
    r = sim.run(cfg)
    rpm = sim.rad_s_to_rpm(r.window(0.25, 0.5).w_m)
    assert np.abs(rpm - 1000.0).max() < BAND_RPM
    # The start-up asks for far more than i_max: the speed loop saturates at its limit (by
    # default the ripple bound below i_max) and the controller keeps the sampled currents
    # within i_max plus one period's ripple.
    assert r.i_q_ref.max() == pytest.approx(sim.default_i_q_limit(MOTOR, cfg.ts))
    assert sim.default_i_q_limit(MOTOR, cfg.ts) < MOTOR.i_max
    assert_currents_bounded(r)
    assert not r.fault.any()


def test_state_logged_at_k_is_the_decision_made_at_k_minus_1():
    cfg = sim.SimConfig(MOTOR, strategy="im", w_ref=W_1000, t_load=1.0, t_end=0.03)
    r = sim.run(cfg)
    assert r.state[0] == 0  # u(0) = V0
    # Re-decide every instant from the logged measurements with a fresh controller, given
    # u(k) = state[k]: the result must be the state logged one period later.
    ctrl = pf.Controller(MOTOR, ts=cfg.ts, strategy="im", horizon=2)
    n = len(r) - 1
    decided = ctrl.decide_batch(r.i_d[:n].copy(), r.i_q[:n].copy(), r.theta_e[:n].copy(),
                                MOTOR.p * r.w_m[:n], r.i_d_ref[:n].copy(),
                                r.i_q_ref[:n].copy(), r.state[:n].copy())  # fmt: skip
    np.testing.assert_array_equal(decided, r.state[1:])
    # The state must change somewhere, or this would prove nothing.
    assert len(np.unique(r.state)) > 3


def test_state_at_k_is_applied_during_period_k():
    # Held speed, fixed current reference: the logged currents must be exactly what the
    # plant gives when the logged states are applied over [k ts, (k+1) ts) with no delay.
    w_m = sim.rpm_to_rad_s(600.0)
    cfg = sim.SimConfig(MOTOR, strategy="single", speed_loop="none", i_q_ref=3.0,
                        held_speed=True, w_m0=w_m, t_end=0.01)  # fmt: skip
    r = sim.run(cfg)
    ol = simulate_open_loop(MOTOR, cfg.ts, r.state[:-1].astype(np.int64), w_m)
    np.testing.assert_allclose(ol.i_d, r.i_d, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ol.i_q, r.i_q, rtol=0, atol=1e-12)
    assert r.i_q[len(r) // 2 :].mean() == pytest.approx(3.0, abs=0.2)


@pytest.mark.parametrize("divider", [10, 7])
def test_speed_loop_runs_every_divider_periods_with_the_measured_speed(divider):
    cfg = sim.SimConfig(MOTOR, strategy="single", speed_divider=divider, w_ref=W_1000,
                        w_m0=sim.rpm_to_rad_s(995.0), t_load=sim.Steps(0.0, ((0.01, 2.0),)),
                        t_end=0.03)  # fmt: skip
    r = sim.run(cfg)
    changes = np.flatnonzero(np.diff(r.i_q_ref)) + 1
    assert len(changes) > 5
    assert np.all(changes % divider == 0)
    # Replay the speed loop on the logged speed with a fresh PI of the documented tuning.
    pi = pf.SpeedPi.from_bandwidth(MOTOR, divider * cfg.ts, sim.DEFAULT_ALPHA)
    for k in range(0, len(r), divider):
        iq = pi.output(r.w_ref[k], r.w_m[k])
        pi.update(r.w_ref[k], r.w_m[k], iq)
        assert np.all(r.i_q_ref[k : k + divider] == iq)


def test_eso_starts_at_the_measured_speed_and_is_fed_the_applied_iq_ref():
    # 10 rpm below the reference: with z1 = measured speed the first output is kp * 10 rpm
    # (about 1 A), not the saturated output that z1 = 0 would give.
    w_ref, w0 = W_1000, sim.rpm_to_rad_s(990.0)
    cfg = sim.SimConfig(MOTOR, strategy="single", speed_loop="eso", w_ref=w_ref, w_m0=w0,
                        t_load=1.0, t_end=0.01)  # fmt: skip
    r = sim.run(cfg)
    kp = MOTOR.k_inertia * sim.DEFAULT_ALPHA
    assert r.i_q_ref[0] == pytest.approx(kp * (w_ref - w0), rel=1e-12)
    assert 0.5 < r.i_q_ref[0] < 0.8 * MOTOR.i_max
    eso = pf.Eso.paper(MOTOR, 10 * cfg.ts, sim.DEFAULT_ALPHA)
    eso.reset(w0, 0.0)
    for k in range(0, len(r), 10):
        iq = eso.output(r.w_ref[k])
        eso.update(r.w_m[k], iq)
        assert np.all(r.i_q_ref[k : k + 10] == iq)


def test_batch_equals_single_runs_bit_for_bit():
    base = sim.SimConfig(MOTOR, strategy="im", w_ref=W_1000, t_end=0.02)
    configs = [
        base,
        base.replace(speed_loop="eso", t_load=sim.Steps(0.0, ((0.005, 3.0),)), t_end=0.015),
        base.replace(
            current_noise_std=0.05,
            speed_noise_std=0.1,
            angle_noise_std=1e-3,
            seed=7,
            current_offset=(0.1, 0.0, -0.1),
        ),  # fmt: skip
        base.replace(motor=MOTOR.replace(rs=1.6), w_m0=50.0),  # the plant may differ per drive
    ]
    batch = sim.run_batch(configs)
    for cfg, got in zip(configs, batch):
        want = sim.run(cfg)
        assert len(got) == cfg.n_periods
        for name, a in want.arrays().items():
            np.testing.assert_array_equal(getattr(got, name), a, err_msg=name)
        assert got.metadata == want.metadata


def test_batch_rejects_drives_that_cannot_share_a_controller():
    a = sim.SimConfig(MOTOR, strategy="im", t_end=0.001)
    with pytest.raises(ParameterError, match="strategy"):
        sim.run_batch([a, a.replace(strategy="single")])
    with pytest.raises(ParameterError, match="ts"):
        sim.run_batch([a, a.replace(ts=20e-6)])
    with pytest.raises(ParameterError, match="configs"):
        sim.run_batch([])


def test_progress_reports_every_period_once():
    seen: list[int] = []
    cfg = sim.SimConfig(MOTOR, strategy="single", t_end=0.2)
    sim.run(cfg, progress=seen.append)
    assert sum(seen) == cfg.n_periods and len(seen) > 2


def test_noise_is_seeded_and_changes_the_measurement():
    cfg = sim.SimConfig(MOTOR, strategy="single", w_ref=W_1000, t_end=0.01,
                        current_noise_std=0.1, seed=3)  # fmt: skip
    a, b = sim.run(cfg), sim.run(cfg)
    np.testing.assert_array_equal(a.state, b.state)
    np.testing.assert_array_equal(a.i_q, b.i_q)
    c = sim.run(cfg.replace(seed=4))
    clean = sim.run(cfg.replace(current_noise_std=0.0))
    assert not np.array_equal(a.state, c.state)
    assert not np.array_equal(a.state, clean.state)


def test_current_offset_shifts_the_controlled_current():
    # A +0.5 A offset on the phase-a sensor: the controller regulates the measured current,
    # so the true alpha current (= i_a) carries -(2/3) 0.5 A of DC.
    cfg = sim.SimConfig(MOTOR, strategy="single", speed_loop="none", i_q_ref=3.0,
                        held_speed=True, w_m0=sim.rpm_to_rad_s(750.0), t_end=0.1,
                        current_offset=(0.5, 0.0, 0.0))  # fmt: skip
    r = sim.run(cfg).window(0.02, 0.1)
    assert r.i_a.mean() == pytest.approx(-1.0 / 3.0, abs=0.03)
    clean = sim.run(cfg.replace(current_offset=(0.0, 0.0, 0.0))).window(0.02, 0.1)
    assert abs(clean.i_a.mean()) < 0.05


def test_torque_is_the_plants():
    m = MOTOR.replace(lq=12e-3)  # Ld != Lq: reluctance torque counts
    cfg = sim.SimConfig(m, strategy="single", w_ref=W_1000, t_end=0.005)
    r = sim.run(cfg)
    plant = Plant(m, batch=len(r))
    plant.reset(i_d=r.i_d, i_q=r.i_q, w_m=r.w_m, theta_e=r.theta_e)
    np.testing.assert_allclose(r.T_e, plant.torque(), rtol=1e-15, atol=1e-15)
    for got, want in zip((r.i_a, r.i_b, r.i_c), dq_to_abc(r.i_d, r.i_q, r.theta_e)):
        np.testing.assert_array_equal(got, want)


def test_results_window_npz_and_csv(tmp_path):
    cfg = sim.SimConfig(MOTOR, strategy="im", w_ref=W_1000, t_end=0.003)
    r = sim.run(cfg)
    w = r.window(0.001, 0.002)
    assert np.all((w.t >= 0.001 - 1e-12) & (w.t < 0.002))
    assert len(w) in (33, 34) and w.metadata["window"] == [0.001, 0.002]
    with pytest.raises(ParameterError, match="window"):
        r.window(1.0, 2.0)
    r.save_npz(tmp_path / "r.npz")
    back = sim.Results.load_npz(tmp_path / "r.npz")
    for name, a in r.arrays().items():
        np.testing.assert_array_equal(getattr(back, name), a)
    assert back.metadata == json.loads(json.dumps(r.metadata))
    assert back.metadata["strategy"] == "im" and back.metadata["horizon"] == 2
    r.save_csv(tmp_path / "r.csv")
    with open(tmp_path / "r.csv") as fh:
        rows = list(csv.reader(fh))
    # No comment line: the header first, the metadata in the sidecar r.json.
    assert json.loads((tmp_path / "r.json").read_text()) == back.metadata
    assert rows[0] == [sim.results.column_name(n) for n in sim.RESULT_FIELDS]
    assert rows[0][:3] == ["t [s]", "i_d [A]", "i_q [A]"] and rows[0][-2:] == [
        "u_alpha [V]",
        "u_beta [V]",
    ]
    assert len(rows) == len(r) + 1
    col = rows[0].index("i_q [A]")
    assert [float(x[col]) for x in rows[1:]] == r.i_q.tolist()  # repr() round-trips
    again = sim.Results.load_csv(tmp_path / "r.csv")
    for name, a in r.arrays().items():
        np.testing.assert_array_equal(getattr(again, name), a, err_msg=name)
        assert getattr(again, name).dtype == a.dtype, name
    assert again.metadata == back.metadata


def test_steps_profile():
    s = sim.Steps(1.0, ((0.1, 2.0), (0.2, -3.0)))
    np.testing.assert_array_equal(s(np.array([0.0, 0.0999, 0.1, 0.15, 0.2, 5.0])),
                                  [1.0, 1.0, 2.0, 2.0, -3.0, -3.0])  # fmt: skip
    for bad in (((0.2, 1.0), (0.1, 2.0)), ((-1.0, 1.0),), ((0.1, math.nan),)):
        with pytest.raises(ParameterError, match="changes"):
            sim.Steps(0.0, bad)
    t = np.arange(5) * 0.5
    np.testing.assert_array_equal(sim.sample_profile(lambda x: 2.0 * x, t, "w_ref"), 2.0 * t)
    np.testing.assert_array_equal(
        sim.sample_profile(lambda x: 1.0 if x >= 1.0 else 0.0, t, "w_ref"), [0, 0, 1, 1, 1]
    )
    with pytest.raises(ParameterError, match="t_load"):
        sim.sample_profile("5", t, "t_load")


@pytest.mark.parametrize(
    "field,value",
    [("ts", 0.0), ("ts", math.nan), ("t_end", -1.0), ("speed_loop", "fuzzy"), ("eso", "x"),
     ("alpha", 0.0), ("speed_divider", 0), ("speed_divider", 2.5), ("current_noise_std", -1.0),
     ("current_offset", (0.0, 0.0)), ("w_m0", math.inf), ("strategy", "mpc"), ("horizon", 9),
     ("seed", -1)],
)  # fmt: skip
def test_config_validation_names_the_argument(field, value):
    with pytest.raises(ParameterError, match=field):
        sim.SimConfig(MOTOR, **{field: value})


def test_mismatched_and_faulty_sensors_stay_stable():
    # Controller model off from the plant (L +30 %, psi -20 %, R +50 %, J x2), noisy and
    # offset sensors, a load step: the drive stays near the reference, currents bounded.
    ctrl = MOTOR.replace(ld=1.3 * MOTOR.ld, lq=1.3 * MOTOR.lq, psi_f=0.8 * MOTOR.psi_f,
                         rs=1.5 * MOTOR.rs, j=2.0 * MOTOR.j)  # fmt: skip
    for speed_loop, band in (("pi", BAND_RPM), ("eso", 25.0)):
        cfg = sim.SimConfig(MOTOR, controller_motor=ctrl, strategy="im", speed_loop=speed_loop,
                            w_ref=W_1000, t_load=sim.Steps(0.0, ((0.3, 2.0),)), t_end=0.6,
                            current_noise_std=0.05, speed_noise_std=0.05,
                            current_offset=(0.1, -0.05, 0.0), seed=1)  # fmt: skip
        r = sim.run(cfg)
        rpm = sim.rad_s_to_rpm(r.window(0.5, 0.6).w_m)
        assert np.abs(rpm - 1000.0).max() < band, speed_loop
        # The sensors' error adds to what the controller's limit lets through.
        assert_currents_bounded(r, MOTOR.replace(i_max=MOTOR.i_max + 0.5))


# -- the configuration's typed parts ----------------------------------------------------
def _varied_configs() -> list[sim.SimConfig]:
    base = sim.SimConfig(MOTOR, w_ref=W_1000, t_end=0.01)
    return [
        base,
        base.replace(strategy="full", horizon=3, im_cost="accumulated", lambda_sw=0.1),
        base.replace(speed_loop="eso", eso="bandwidth", eso_w0=500.0, speed_divider=7),
        base.replace(
            controller_motor=MOTOR.replace(rs=2.0),
            t_load=sim.Steps(0.0, ((0.005, 2.0),)),
            current_noise_std=0.1,
            current_offset=(0.1, 0.0, -0.1),
            seed=5,
        ),
        base.replace(held_speed=True, speed_loop="none", i_q_ref=3.0, w_m0=50.0, substeps=2),
    ]


def test_from_dict_rebuilds_an_equal_config_that_runs_the_same():
    for cfg in _varied_configs():
        back = sim.SimConfig.from_dict(cfg.to_dict())
        assert back == cfg
        assert back.to_dict() == cfg.to_dict()
        assert sim.SimConfig.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg
    cfg = _varied_configs()[3]
    a, b = sim.run(cfg), sim.run(sim.SimConfig.from_dict(sim.run(cfg).metadata))
    np.testing.assert_array_equal(a.state, b.state)
    with pytest.raises(ParameterError, match="w_ref.*function"):
        sim.SimConfig.from_dict(sim.SimConfig(MOTOR, w_ref=lambda t: t).to_dict())


def test_flat_keywords_route_to_the_parts_and_read_through():
    cfg = sim.SimConfig(MOTOR, strategy="full", alpha=50.0, substeps=3, seed=4, t_end=0.2)
    assert (cfg.current_loop.strategy, cfg.speed.alpha) == ("full", 50.0)
    assert (cfg.drive.substeps, cfg.sensors.seed, cfg.profiles.t_end) == (3, 4, 0.2)
    assert (cfg.strategy, cfg.alpha, cfg.substeps, cfg.seed, cfg.t_end) == ("full", 50.0, 3, 4, 0.2)
    # Every flat name belongs to exactly one part, and to_dict has them all (and the label).
    names = [f.name for _, cls in sim.PARTS for f in dataclasses.fields(cls) if f.init]
    assert len(names) == len(set(names))
    assert set(cfg.to_dict()) == set(names) | {"label"}
    # Whole parts may be passed, and flat keywords change them.
    again = sim.SimConfig(
        current_loop=cfg.current_loop, speed=cfg.speed, drive=cfg.drive, sensors=cfg.sensors,
        profiles=cfg.profiles, seed=9,
    )  # fmt: skip
    assert again.seed == 9 and again.replace(seed=4) == cfg
    with pytest.raises(TypeError, match="'stratgy'"):
        sim.SimConfig(MOTOR, stratgy="im")


def test_defaults_are_the_simulators_and_the_controllers():
    from pmsm_fcs import _core

    cfg = sim.SimConfig(MOTOR)
    assert cfg.speed_divider == _core.DEFAULT_SPEED_DIVIDER == 10
    assert cfg.substeps == _core.DEFAULT_SUBSTEPS == Plant(MOTOR).substeps == 4
    assert sim.SPEED_LOOPS == tuple(_core.SPEED_LOOPS)
    # The controller options take the Controller's own defaults (one place: the binding).
    ctrl = _core.Controller(MOTOR)
    for name in sim.ControllerSpec.options():
        assert getattr(cfg, name) == getattr(ctrl, name, None), name
    assert cfg.horizon == 2 and cfg.replace(strategy="single").horizon == 1
    # A modulated strategy takes the ModulatedController's defaults, the FCS options None.
    foc = sim.SimConfig(MOTOR, strategy="foc")
    mod = _core.ModulatedController(MOTOR)
    for name in ("ts", "modulator", "current_bandwidth", "voltage_limit"):
        assert getattr(foc, name) == getattr(mod, name), name
    assert foc.horizon is None and foc.lambda_sw is None


def test_the_controller_part_forwards_every_controller_keyword():
    """ControllerSpec's fields are the Controller's keywords, so a new Controller option
    fails this test until it is added there (the one Python place for it)."""
    import inspect

    from pmsm_fcs import _core

    keywords = list(inspect.signature(_core.Controller).parameters)[1:]  # after the motor
    # And the modulated controller's, but its explicit gains (SimConfig tunes by bandwidth).
    modulated = list(inspect.signature(_core.ModulatedController).parameters)[1:]
    keywords += [k for k in modulated if k not in keywords and k not in ("kp", "ki")]
    assert sorted(sim.ControllerSpec.options()) == sorted(keywords)
    # Built once and shared, not rebuilt to validate or to read the horizon.
    cfg = sim.SimConfig(MOTOR, strategy="bnb")
    assert cfg.controller() is cfg.controller() and cfg.controller().horizon == cfg.horizon


def test_shared_is_derived_from_the_parts():
    # Every controller option (one controller serves a batch) and the plant's kind.
    controller = {"controller_motor", *sim.ControllerSpec.options()}
    assert set(sim.SHARED) == controller | {"speed_divider", "held_speed", "substeps"}
    assert {"strategy", "horizon", "cost", "node_budget", "lambda_sw"} <= set(sim.SHARED)


def test_parts_are_validated_where_they_are_built():
    with pytest.raises(ParameterError, match="motor = None"):
        sim.SimConfig(motor=None)
    with pytest.raises(ParameterError, match="speed_loop = 'x'"):
        sim.SpeedLoopConfig(speed_loop="x")
    with pytest.raises(ParameterError, match="substeps = 0"):
        sim.PlantConfig(MOTOR, substeps=0)
    with pytest.raises(ParameterError, match="w_ref = 'fast'"):
        sim.Profiles(w_ref="fast")
    with pytest.raises(ParameterError, match="horizon"):
        sim.ControllerSpec(MOTOR, strategy="single", horizon=3)
    with pytest.raises(ParameterError, match="speed_noise_std = 1e"):
        sim.run(sim.SimConfig(MOTOR, speed_noise_std=1e308, t_end=0.001))


def test_configs_pickle_and_run_the_same():
    import pickle

    for cfg in _varied_configs():
        back = pickle.loads(pickle.dumps(cfg))
        assert back == cfg and back.controller().horizon == cfg.horizon
    cfg = _varied_configs()[1]
    np.testing.assert_array_equal(
        sim.run(pickle.loads(pickle.dumps(cfg))).state, sim.run(cfg).state
    )


# --- modulated controllers in the closed loop (spec, "The edges plant") -------------------


def test_a_modulated_strategy_is_configured_like_the_fcs_ones():
    cfg = sim.SimConfig(MOTOR, strategy="deadbeat", modulator="spwm", ts=1e-4, t_end=0.01)
    assert cfg.current_loop.modulated and cfg.modulator == "spwm" and cfg.horizon is None
    assert isinstance(cfg.controller(), pf.ModulatedController)
    back = sim.SimConfig.from_dict(cfg.to_dict())
    assert back == cfg and back.voltage_limit == "hexagon"
    r = sim.run(cfg)
    # Two edges a period per leg unless a leg is clamped: every period has some.
    assert r.duty.shape == (len(r), 3) and (r.edges[1:] > 0).all()
    assert not sim.SimConfig(MOTOR, strategy="im").current_loop.modulated
    with pytest.raises(pf.ParameterError, match="horizon = 2 is not allowed with strategy"):
        sim.SimConfig(MOTOR, strategy="foc", horizon=2)
    with pytest.raises(pf.ParameterError, match="modulator = 'svpwm' is not allowed"):
        sim.SimConfig(MOTOR, strategy="im", modulator="svpwm")
    with pytest.raises(pf.ParameterError, match="modulator"):
        sim.SimConfig(MOTOR, strategy="foc", modulator="sine")


def test_a_window_is_a_read_only_view_with_the_masks_samples():
    """``Results.window`` slices (no copy: the ensembles' measures take a window of every
    member) and the slice holds exactly the samples ``t0 <= t < t1``; its arrays cannot be
    written, so the run they view cannot be changed through them. A run whose ``t`` does
    not increase still gets the mask's samples."""
    r = sim.run(sim.SimConfig(pf.MotorParams.paper(), strategy="single", t_end=0.01))
    t0, t1 = 0.0031, 0.0072
    w = r.window(t0, t1)
    keep = (r.t >= t0 - 1e-12) & (r.t < t1 - 1e-12)
    for name, v in w.arrays().items():
        np.testing.assert_array_equal(v, getattr(r, name)[keep])
        assert np.shares_memory(v, getattr(r, name)) and not v.flags.writeable
    with pytest.raises(ValueError):
        w.i_a[0] = 0.0
    assert r.i_a.flags.writeable  # the run's own arrays stay writable
    shuffled = dataclasses.replace(r, t=r.t[::-1].copy())
    back = shuffled.window(t0, t1)
    np.testing.assert_array_equal(
        back.t, shuffled.t[(shuffled.t >= t0 - 1e-12) & (shuffled.t < t1 - 1e-12)]
    )
