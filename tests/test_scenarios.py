"""Scenario presets (pmsm_fcs.scenarios): data that validates, lookups that fail clearly.
(The over-current scenario's test, for every strategy, is in test_robustness.py.)"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import pmsm_fcs as pf
from pmsm_fcs import scenarios
from pmsm_fcs import simulation as sim
from pmsm_fcs.errors import ParameterError
from pmsm_fcs.scenarios import Event, Scenario, Window
from pmsm_fcs.simulation import Steps

MOTOR = pf.MotorParams.paper()


def test_presets_are_data_with_quick_twins():
    assert set(scenarios.PRESETS) == set(scenarios.QUICK_PRESETS) == set(scenarios.names())
    expected = {"steady", "load_step", "experiment", "thd50hz", "overcurrent", "robustness"}
    assert expected <= set(scenarios.names())
    for name in scenarios.names():
        full, quick = scenarios.get(name), scenarios.get(name, quick=True)
        assert full.name == quick.name == name
        assert quick.t_end < full.t_end
        # Same kinds of windows and events, and the same references and loads.
        assert [w.name for w in full.windows] == [w.name for w in quick.windows]
        assert [e.name for e in full.events] == [e.name for e in quick.events]
        assert full.speed_rpm.initial == quick.speed_rpm.initial
        assert [v for _, v in full.load_nm.changes] == [v for _, v in quick.load_nm.changes]
        # Re-validating a copy of the data must pass (construction validates).
        assert dataclasses.replace(full) == full
        assert full.to_dict()["name"] == name


def test_scenario_numbers_are_the_papers():
    steady = scenarios.get("steady")
    assert steady.speed_rpm_at(0.0) == 1000.0
    loads = {w.name: steady.load_at(w.t0) for w in steady.windows}
    assert loads == {"no_load": 0.0, "load": 5.0}
    step = scenarios.get("load_step")
    assert [v for _, v in step.load_nm.changes] == [5.0, 0.0]
    exp = scenarios.get("experiment")
    assert exp.load_at(exp.t_end) == 2.0 and exp.speed_rpm_at(0.0) == 1000.0
    thd = scenarios.get("thd50hz")
    assert thd.f1_hz(thd.windows[0], MOTOR.p) == pytest.approx(50.0)


@pytest.mark.parametrize("quick", [False, True])
def test_robustness_scenario_has_a_step_then_a_steady_window_under_load(quick):
    s = scenarios.get("robustness", quick)
    (step,), (w,) = s.events, s.windows
    assert s.load_at(step.t_step - 1e-9) == 0.0 and s.load_at(step.t_step) == 5.0
    # The window follows the event's span and the load is constant in it.
    assert step.t_end <= w.t0 < w.t1 == s.t_end and s.load_at(w.t0) == 5.0
    assert s.speed_rpm_at(0.0) == s.speed_rpm_at(s.t_end) == 1000.0


def test_unknown_scenario_names_itself():
    with pytest.raises(ParameterError, match="'fig9'.*steady"):
        scenarios.get("fig9")
    with pytest.raises(ParameterError, match="'nope'"):
        scenarios.get("nope", quick=True)


@pytest.mark.parametrize(
    "change,match",
    [
        (dict(t_end=0.0), "t_end"),
        (dict(windows=(Window("w", 0.5, 2.0),)), "window 'w'"),
        (dict(windows=(Window("w", 0.1, 0.4),)), "constant"),  # the load changes at 0.3
        (dict(events=(Event("e", 0.2, 0.5),)), "event 'e'"),  # no load change at 0.2
        (dict(windows=(Window("x", 0.0, 0.1), Window("x", 0.5, 0.6))), "unique"),
    ],
)
def test_invalid_scenarios_are_refused(change, match):
    base = dict(name="t", description="", speed_rpm=Steps(1000.0),
                load_nm=Steps(0.0, ((0.3, 1.0),)), t_end=1.0)  # fmt: skip
    with pytest.raises(ParameterError, match=match):
        Scenario(**{**base, **change})


def test_config_carries_the_scenario_and_the_overrides():
    s = scenarios.get("load_step", quick=True)
    ctrl = MOTOR.replace(ld=1.2 * MOTOR.ld)
    cfg = s.config(strategy="full", horizon=2, speed_loop="eso", eso="bandwidth", ts=20e-6,
                   controller_motor=ctrl, current_noise_std=0.02, seed=5)  # fmt: skip
    assert (cfg.strategy, cfg.horizon, cfg.speed_loop, cfg.eso, cfg.ts) == (
        "full", 2, "eso", "bandwidth", 20e-6,
    )  # fmt: skip
    assert cfg.controller_motor == ctrl and cfg.motor == MOTOR
    assert cfg.current_noise_std == 0.02 and cfg.seed == 5 and cfg.t_end == s.t_end
    t = np.array([0.0, s.events[0].t_step, s.events[1].t_step])
    np.testing.assert_allclose(sim.sample_profile(cfg.w_ref, t, "w_ref"),
                               sim.rpm_to_rad_s(1000.0))  # fmt: skip
    np.testing.assert_array_equal(sim.sample_profile(cfg.t_load, t, "t_load"), [0.0, 5.0, 0.0])
    with pytest.raises(ParameterError, match="speed_loop"):
        s.config(speed_loop="p")
