"""The GEM adapter's batched agent, cascaded environments, reference limit and the
project's errors for malformed observations (issue 22 items 3-4, issue 21 item 12)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import pmsm_fcs as pf
from pmsm_fcs.adapters import gem

MOTOR = pf.MotorParams.paper()
TS = 30e-6
W_M = 1000.0 * math.pi / 30.0


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", module="gymnasium")  # its checker on GEM's spaces
        yield


class Counting:
    """A controller that counts the calls of each decision method."""

    def __init__(self, ctrl):
        self._ctrl = ctrl
        self.calls = {"decide": 0, "decide_batch": 0}

    def __getattr__(self, name):
        return getattr(self._ctrl, name)

    def decide(self, *a, **k):
        self.calls["decide"] += 1
        return self._ctrl.decide(*a, **k)

    def decide_batch(self, *a, **k):
        self.calls["decide_batch"] += 1
        return self._ctrl.decide_batch(*a, **k)


def _i_sq(layout, state):
    j = layout.names.index("i_sq")
    return state[..., j] * layout.limits[j]


def test_vector_agent_decides_every_drive_in_one_call_as_lone_agents_do():
    n, steps = 3, 300
    ctrl = Counting(pf.Controller(MOTOR, ts=TS, strategy="single"))
    venv = gem.make_vec_env(MOTOR, TS, n, w_m=W_M, i_d_ref=0.0, i_q_ref=4.76)
    agent = gem.VectorAgent(ctrl, venv)
    obs, _ = venv.reset(seed=0)
    agent.reset()
    batched = []
    for _ in range(steps):
        obs, *_ = venv.step(agent.act(obs))
        batched.append(_i_sq(agent.layout, obs[0]))
    assert ctrl.calls == {"decide": 0, "decide_batch": steps}
    batched = np.array(batched)
    env = gem.make_env(MOTOR, TS, w_m=W_M, i_d_ref=0.0, i_q_ref=4.76)
    lone = gem.Agent(pf.Controller(MOTOR, ts=TS, strategy="single"), env)
    o, _ = env.reset(seed=0)
    lone.reset()
    alone = []
    for _ in range(steps):
        o, *_ = env.step(lone.act(o))
        alone.append(_i_sq(lone.layout, o[0]))
    # Every drive starts alike (GEM's constant references and zero state): each equals the
    # lone agent's run exactly, and tracks the reference.
    for b in range(n):
        assert np.array_equal(batched[:, b], np.array(alone))
    assert abs(np.mean(batched[150:, 0]) - 4.76) < 0.1


def test_vector_agent_restarts_finished_drives_from_v0():
    venv = gem.make_vec_env(MOTOR, TS, 2, w_m=W_M, i_d_ref=0.0, i_q_ref=4.76)
    ctrl = pf.Controller(MOTOR, ts=TS, strategy="single")
    agent = gem.VectorAgent(ctrl, venv)
    obs, _ = venv.reset(seed=0)
    for _ in range(5):
        obs, *_ = venv.step(agent.act(obs))
    assert np.all(agent.applied != 0)
    agent.act(obs, np.array([True, False]))  # drive 0 ended: the next step resets it
    held = agent.applied.copy()
    obs, *_ = venv.step(gem.vector.BINARY[held])
    agent.act(obs)
    m = agent.layout.measured(obs[0])
    want = [
        ctrl.decide(*m[b, :3], MOTOR.p * m[b, 3], 0.0, 4.76, applied).state
        for b, applied in enumerate((0, held[1]))
    ]
    assert agent.applied.tolist() == want
    with pytest.raises(pf.ArrayShapeError, match="done has shape"):
        agent.act(obs, np.array([True]))
    with pytest.raises(pf.ParameterError, match="num_envs = 0"):
        gem.make_vec_env(MOTOR, TS, 0)
    with pytest.raises(pf.ParameterError, match="DeadTimeProcessor"):
        gem.VectorAgent(ctrl, gem.make_vec_env(MOTOR, TS, 1, dead_time=False))


@pytest.mark.parametrize(
    ("obs", "error", "match"),
    [
        ((np.zeros(14),), pf.ParameterError, "obs = a tuple of 1 items"),
        ((np.zeros(14), np.zeros(2), 0), pf.ParameterError, "obs = a tuple of 3 items"),
        ((np.zeros(3), np.zeros(2)), pf.ArrayShapeError, r"obs state has shape \(3,\)"),
        ((np.zeros(14), np.zeros(5)), pf.ArrayShapeError, "obs reference has shape"),
        ((["a"] * 14, np.zeros(2)), pf.ArrayTypeError, "obs state = "),
        ((np.zeros((2, 14)), np.zeros(2)), pf.ArrayShapeError, "obs state has shape"),
        (None, pf.ArrayShapeError, r"obs state has shape \(\)"),
    ],
)
def test_malformed_observations_get_the_projects_errors(obs, error, match):
    env = gem.make_env(MOTOR, TS, w_m=W_M, i_d_ref=0.0, i_q_ref=4.76)
    agent = gem.Agent(pf.Controller(MOTOR, ts=TS, strategy="single"), env)
    with pytest.raises(error, match=match) as info:
        agent.act(obs)
    assert isinstance(info.value, pf.PmsmFcsError)
    assert agent.loop.applied == 0  # nothing was decided


def test_a_reference_beyond_the_limit_warns_once_and_saturates():
    env = gem.make_env(MOTOR, TS, w_m=W_M, i_d_ref=0.0, i_q_ref=4.76)
    agent = gem.Agent(pf.Controller(MOTOR, ts=TS, strategy="single"), env)
    obs, _ = env.reset(seed=0)
    with pytest.warns(gem.ReferenceLimitWarning, match="i_q_ref = 15.0 A exceeds"):
        agent.act(obs, i_q_ref=15.0)
    cost = agent.last_decision.cost
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        agent.reset()
        agent.act(obs, i_q_ref=16.0)  # warned once already
        assert agent.last_decision.cost == cost  # both saturated at i_max = 10 A
        agent.reset()
        agent.act(obs, i_q_ref=MOTOR.i_max)
        assert agent.last_decision.cost == cost


def _trace(env, agent, name, steps):
    """``steps`` periods of ``agent`` in ``env`` from a reset: state ``name`` [SI] after
    each, and the last observation; the episode must not end."""
    system = env.unwrapped.physical_system
    j = list(system.state_names).index(name)
    obs, _ = env.reset(seed=0)
    agent.reset()
    values = []
    for _ in range(steps):
        obs, _, term, _, _ = env.step(agent.act(obs))
        assert not term
        values.append(obs[0][j] * system.limits[j])
    return np.array(values), obs


def test_torque_agent_tracks_gems_torque_reference():
    env = gem.make_torque_env(MOTOR, TS, w_m=W_M, torque_ref=5.0)
    agent = gem.TorqueAgent(pf.Controller(MOTOR, ts=TS, strategy="single"), env)
    torque, obs = _trace(env, agent, "torque", 1200)
    assert abs(np.mean(torque[400:]) - 5.0) < 0.1
    # Too much torque for the current limit: warned, saturated.
    with pytest.warns(gem.ReferenceLimitWarning, match="i_q_ref"):
        gem.TorqueAgent(agent.controller, env, torque_ref=20.0).act(obs)


def test_current_for_torque_solves_eq_3_with_mtpa():
    salient = MOTOR.replace(ld=5e-3, lq=12e-3)
    for m in (MOTOR, salient):
        i_d, i_q = gem.current_for_torque(m, 6.0)
        t = 1.5 * m.p * (m.psi_f * i_q + (m.ld - m.lq) * i_d * i_q)
        assert t == pytest.approx(6.0, rel=1e-12)
        assert i_d == pytest.approx(pf.simulation.mtpa_i_d(m, i_q), abs=1e-12)
    assert gem.current_for_torque(salient, 6.0)[0] < 0.0


def test_speed_agent_brings_gems_free_motor_to_the_speed_reference():
    env = gem.make_speed_env(MOTOR, TS, w_ref=50.0)
    agent = gem.SpeedAgent(pf.Controller(MOTOR, ts=TS, strategy="single"), env)
    assert agent.immediate  # GEM's speed env runs without its dead-time wrapper
    w, _ = _trace(env, agent, "omega", 2000)
    assert abs(np.mean(w[1700:]) - 50.0) < 1.0 and max(w) < 55.0 and w[300] < 20.0
    eso = pf.Eso.from_bandwidth(MOTOR, 10 * TS, 5 * 2 * math.pi * 20, 2 * math.pi * 20)
    assert gem.SpeedAgent(agent.controller, env, speed_loop=eso).speed_loop is eso
    with pytest.raises(pf.ParameterError, match="speed_loop = "):
        gem.SpeedAgent(agent.controller, env, speed_loop=object())
    with pytest.raises(pf.ParameterError, match="speed_divider = 0"):
        gem.SpeedAgent(agent.controller, env, speed_divider=0)
    current_env = gem.make_env(MOTOR, TS, w_m=W_M, i_d_ref=0.0, i_q_ref=4.76)
    with pytest.raises(pf.ParameterError, match="w_ref = None"):
        gem.SpeedAgent(agent.controller, current_env)
