"""pmsm_fcs.envs with action="duty": leg duty cycles through the edges plant (issue 22,
item 2; spec "Reinforcement-learning environments")."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from scipy.linalg import expm

import pmsm_fcs as pf
import pmsm_fcs.envs as pe
from pmsm_fcs import _core

ID = "pmsm_fcs/CurrentControl-v0"
TS = 30e-6
W_M = 1000.0 * math.pi / 30.0
#: Leg levels (a, b, c) of the states in the project's order (spec §2).
LEGS = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 1, 1), (0, 0, 1), (1, 0, 1), (1, 1, 1)]


def test_check_env_passes_with_duty_actions():
    env = gym.make(ID, action="duty", i_d_ref=0.0, i_q_ref=4.76)
    assert env.action_space == gym.spaces.Box(0.0, 1.0, (3,), np.float64)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no checker warning either
        check_env(env.unwrapped, skip_render_check=True)
    check_env(gym.make(ID, action="duty", random_start=True, max_steps=50).unwrapped,
              skip_render_check=True)  # fmt: skip


def test_a_state_as_duties_is_the_switching_action_bit_for_bit():
    options = {"i_d_ref": 0.0, "i_q_ref": 4.76, "random_start": True, "max_steps": 200}
    fcs = pe.CurrentControlEnv(**options)
    pwm = pe.CurrentControlEnv(action="duty", **options)
    obs_s, _ = fcs.reset(seed=3)
    obs_d, _ = pwm.reset(seed=3)
    states = [1, *np.random.default_rng(0).integers(0, 8, 80).tolist()]  # V1 first
    resets = 0
    for s in states:
        obs_s, r_s, *_ = fcs.step(s)
        obs_d, r_d, *_ = pwm.step(np.array(LEGS[s], dtype=float))
        for key in ("i_dq", "theta_e", "applied_duty"):
            assert obs_d[key].tolist() == obs_s[key].tolist(), key
        assert obs_d["applied"] == obs_s["applied"] and r_d == r_s  # lambda_sw = 0
        resets += r_s == 0.0  # the step after a termination starts a new episode
        assert obs_s["applied"] == (0 if r_s == 0.0 else s)
    assert resets < len(states) / 2


#: expm of the held-speed model over a piece, by piece length (one motor and speed here).
PHI: dict[float, np.ndarray] = {}


def closed_form_period(i_dq, theta, duty, motor, w_e):
    """One period of centre-aligned PWM: each piece between the leg edges advanced by
    scipy's expm of the held-speed model (spec §7), the voltage vector held in alpha-beta."""
    rs, ld, lq, psi = motor.rs, motor.ld, motor.lq, motor.psi_f
    a = np.zeros((5, 5))
    a[0, :] = [-rs / ld, w_e * lq / ld, 1 / ld, 0, 0]
    a[1, :] = [-w_e * ld / lq, -rs / lq, 0, 1 / lq, -w_e * psi / lq]
    a[2, 3], a[3, 2] = w_e, -w_e
    voltages = _core.Plant.voltages(motor.vdc)
    on = [TS * (1 - d) / 2 for d in duty]
    off = [TS * (1 + d) / 2 for d in duty]
    cuts = sorted({0.0, TS, *(t for t in on + off if 0 < t < TS)})
    x = np.array([*i_dq, 0.0, 0.0, 1.0])
    for t0, t1 in zip(cuts, cuts[1:]):
        mid = 0.5 * (t0 + t1)
        state = LEGS.index(tuple(int(on[x_] <= mid < off[x_]) for x_ in range(3)))
        u_a, u_b = voltages[state]
        c, s = math.cos(theta), math.sin(theta)
        x[2], x[3] = c * u_a + s * u_b, -s * u_a + c * u_b
        tau = t1 - t0
        if tau not in PHI:  # the same few piece lengths every period
            PHI[tau] = expm(a * tau)
        x = PHI[tau] @ x
        theta += w_e * (t1 - t0)
    return x[:2], theta % (2 * math.pi)


def test_a_constant_duty_at_held_speed_is_the_closed_form_and_counts_its_edges():
    motor = pf.MotorParams.paper()
    w_e = motor.p * W_M
    duty = np.array([0.8, 0.35, 0.1])
    env = pe.CurrentControlEnv(action="duty", i_d_ref=0.0, i_q_ref=4.76)
    costly = pe.CurrentControlEnv(action="duty", i_d_ref=0.0, i_q_ref=4.76, lambda_sw=0.25)
    obs, _ = env.reset(seed=0)
    costly.reset(seed=0)
    i_dq, theta = obs["i_dq"], float(obs["theta_e"][0])
    worst = 0.0
    applied = np.zeros(3)  # u(0) = V0
    for _ in range(40):
        obs, r, *_ = env.step(duty)
        _, r_sw, *_ = costly.step(duty)
        i_dq, theta = closed_form_period(i_dq, theta, applied, motor, w_e)
        worst = max(worst, float(np.max(np.abs(obs["i_dq"] - i_dq))))
        assert obs["theta_e"][0] == pytest.approx(theta, abs=1e-9)
        # V0 has no edge; a pulse on every leg has two: lambda_sw * 6 / 2.
        edges = 0 if applied.sum() == 0 else 6
        assert r - r_sw == pytest.approx(0.25 * edges / 2, abs=1e-12)
        i_dq, theta, applied = obs["i_dq"], float(obs["theta_e"][0]), duty
        assert obs["applied_duty"].tolist() == duty.tolist() and obs["applied"] == 0
    assert worst < 1e-9  # A; the held-speed pieces are exact (spec "The edges plant")
    assert abs(obs["i_dq"][1]) > 0.1  # the duty drives a current: the check is not empty


def test_the_vector_env_is_the_single_envs_and_seeding_reproduces():
    n = 3
    options = {"action": "duty", "random_start": True, "max_steps": 25}
    venv = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point", **options)
    assert isinstance(venv, pe.CurrentControlVectorEnv)
    assert venv.action_space.shape == (n, 3)
    singles = [pe.CurrentControlEnv(**options) for _ in range(n)]

    def episode(seed):
        obs, _ = venv.reset(seed=seed)
        # The vector env seeds drive b from its seeded generator: reseed the lone envs'
        # drives with the same seeds (the generator draws them in order).
        seeds = pe.options.drive_seeds(gym.utils.seeding.np_random(seed)[0], n)
        for env, s in zip(singles, seeds):
            env.reset(seed=0)
            env._envs.reset([s])
        rng = np.random.default_rng(seed)
        trace = []
        for _ in range(60):  # past two truncations
            duties = rng.uniform(0.0, 1.0, (n, 3))
            obs, r, term, trunc, _ = venv.step(duties)
            assert venv.observation_space.contains(obs)
            for b, env in enumerate(singles):
                o, r1, te1, tr1, _ = env.step(duties[b])
                assert o["i_dq"].tolist() == obs["i_dq"][b].tolist() and r1 == r[b]
                assert o["applied_duty"].tolist() == obs["applied_duty"][b].tolist()
                assert (te1, tr1) == (term[b], trunc[b])
            trace.append((obs["i_dq"].copy(), obs["ref_dq"].copy(), r.copy()))
        return trace

    first, again, other = episode(5), episode(5), episode(6)
    assert all(np.array_equal(a, b) for s, t in zip(first, again) for a, b in zip(s, t))
    assert not np.array_equal(first[-1][0], other[-1][0])


def test_bad_duty_actions_get_the_projects_errors():
    env = pe.CurrentControlEnv(action="duty")
    env.reset(seed=0)
    with pytest.raises(pf.ParameterError, match=r"actions\[0\] = \[1.5, 0.0, 0.0\]"):
        env.step([1.5, 0.0, 0.0])
    with pytest.raises(pf.ParameterError, match=r"actions\[0\] = \[NaN"):
        env.step([float("nan"), 0.0, 0.0])
    with pytest.raises(pf.ArrayShapeError, match=r"action has shape \(2,\)"):
        env.step([0.5, 0.5])
    with pytest.raises(pf.ArrayTypeError, match="action = 'a'"):
        env.step("a")
    venv = pe.CurrentControlVectorEnv(num_envs=2, action="duty")
    venv.reset(seed=0)
    with pytest.raises(pf.ArrayShapeError, match=r"actions has shape \(3,\)"):
        venv.step(np.zeros(3))
