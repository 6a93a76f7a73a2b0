"""pmsm_fcs.envs: the gymnasium environments on the Rust plant (issue 22, item 2)."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import pmsm_fcs as pf
import pmsm_fcs.envs as pe

ID = "pmsm_fcs/CurrentControl-v0"
TS = 30e-6
W_M = 1000.0 * math.pi / 30.0


def test_import_registers_the_environment_and_check_env_passes():
    assert ID in gym.registry
    env = gym.make(ID, i_q_ref=4.76, i_d_ref=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no checker warning either
        check_env(env.unwrapped, skip_render_check=True)
    env_random = gym.make(ID, random_start=True, max_steps=50)
    check_env(env_random.unwrapped, skip_render_check=True)


def test_reset_starts_as_run_does_and_random_start_draws_from_the_seed():
    env = gym.make(ID, i_d_ref=0.0, i_q_ref=4.76)
    obs, info = env.reset(seed=1)
    assert info == {}
    assert obs["i_dq"].tolist() == [0.0, 0.0] and obs["theta_e"].tolist() == [0.0]
    assert obs["applied"] == 0 and obs["ref_dq"].tolist() == [0.0, 4.76]
    assert obs["w_e"][0] == pytest.approx(4 * W_M, rel=1e-15)
    env = gym.make(ID, random_start=True)
    a, _ = env.reset(seed=7)
    b, _ = env.reset(seed=7)
    c, _ = env.reset(seed=8)
    assert a["i_dq"].tolist() == b["i_dq"].tolist() != c["i_dq"].tolist()
    assert 0.0 < a["theta_e"][0] < 2 * math.pi and a["theta_e"][0] != c["theta_e"][0]
    limit = pf.simulation.default_i_q_limit(pf.MotorParams.paper(), TS)
    assert np.all(np.abs(a["i_dq"]) <= limit) and np.all(np.abs(a["ref_dq"]) <= limit)


def _episode(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    trace = [obs["i_dq"].copy(), obs["ref_dq"].copy()]
    rewards = []
    for a in actions:
        obs, r, term, trunc, _ = env.step(int(a))
        trace.append(obs["i_dq"].copy())
        rewards.append(r)
        if term or trunc:
            break
    return np.concatenate(trace), np.array(rewards)


def test_seeding_reproduces_an_episode_and_other_seeds_differ():
    env = gym.make(ID, random_start=True, max_steps=200)
    actions = np.random.default_rng(0).integers(0, 8, 200)
    a = _episode(env, 3, actions)
    b = _episode(env, 3, actions)
    c = _episode(env, 4, actions)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[0][:4], c[0][:4])  # other references and start
    # References drawn per episode (None): a second episode without a seed draws anew.
    env.reset(seed=5)
    first = env.unwrapped._envs.reset()[3].copy()
    second = env.unwrapped._envs.reset()[3]
    assert not np.array_equal(first, second)


def _our_controller_in_env(ctrl, steps, **options):
    env = gym.make(ID, max_steps=steps, **options)
    obs, _ = env.reset(seed=0)
    i_d, i_q, states, rewards = [], [], [], []
    for _ in range(steps):
        i_d.append(obs["i_dq"][0])
        i_q.append(obs["i_dq"][1])
        states.append(obs["applied"])
        d = ctrl.decide(obs["i_dq"][0], obs["i_dq"][1], obs["theta_e"][0], obs["w_e"][0],
                        obs["ref_dq"][0], obs["ref_dq"][1], obs["applied"])  # fmt: skip
        obs, r, term, trunc, _ = env.step(d.state)
        rewards.append(r)
        assert not term
    assert trunc
    return np.array(i_d), np.array(i_q), np.array(states), np.array(rewards)


@pytest.mark.parametrize(("strategy", "horizon"), [("single", 1), ("im", 2), ("bnb", 3)])
def test_our_controller_in_the_env_gives_the_currents_of_run(strategy, horizon):
    motor = pf.MotorParams.paper()
    ctrl = pf.Controller(motor, ts=TS, strategy=strategy, horizon=horizon)
    steps = 2000
    i_d, i_q, states, rewards = _our_controller_in_env(
        ctrl, steps, motor=motor, ts=TS, w_m=W_M, i_d_ref=0.0, i_q_ref=4.76
    )
    ours = pf.run(
        pf.SimConfig(
            motor=motor,
            ts=TS,
            strategy=strategy,
            horizon=horizon,
            speed_loop="none",
            speed_divider=1,
            i_q_ref=4.76,
            held_speed=True,
            w_m0=W_M,
            t_end=steps * TS,
        )  # fmt: skip
    )
    assert len(ours.i_d) == steps
    np.testing.assert_allclose(i_d, ours.i_d, rtol=0, atol=1e-9)
    np.testing.assert_allclose(i_q, ours.i_q, rtol=0, atol=1e-9)
    assert np.array_equal(states, ours.state)
    assert len(set(states.tolist())) >= 6  # a real closed loop, not a constant
    # The reward is minus the L1 stage cost of the current at k+1 (lambda_sw = 0).
    want = -(np.abs(0.0 - ours.i_d[1:]) + np.abs(4.76 - ours.i_q[1:]))
    np.testing.assert_allclose(rewards[:-1], want, rtol=0, atol=1e-9)


def test_the_reward_counts_switching_with_lambda_sw_and_l2():
    env = gym.make(ID, i_d_ref=1.0, i_q_ref=2.0, cost="l2", lambda_sw=0.5)
    env.reset(seed=0)
    obs, r, *_ = env.step(3)  # V0 held this period, V3 (010) next: one transition
    e = np.array([1.0, 2.0]) - obs["i_dq"]
    assert r == pytest.approx(-(e @ e + 0.5), rel=1e-12)
    assert obs["applied"] == 3
    obs2, r2, *_ = env.step(3)  # no transition
    e2 = np.array([1.0, 2.0]) - obs2["i_dq"]
    assert r2 == pytest.approx(-(e2 @ e2), rel=1e-12)
    assert not np.array_equal(obs["i_dq"], obs2["i_dq"])  # V3 acted in the second period


def test_an_episode_terminates_at_the_current_limit_and_truncates_at_max_steps():
    env = gym.make(ID, i_d_ref=0.0, i_q_ref=0.0, current_limit=3.0, max_steps=10_000)
    env.reset(seed=0)
    steps, term = 0, False
    while not term and steps < 10_000:
        obs, r, term, trunc, _ = env.step(1)  # V1 held: the current grows past 3 A
        steps += 1
    assert term and not trunc and max(abs(obs["i_dq"])) > 3.0 and steps < 1000
    assert env.observation_space.contains(obs)  # the last observation too
    env = gym.make(ID, max_steps=5)
    env.reset(seed=0)
    flags = [env.step(0)[2:4] for _ in range(5)]
    assert flags == [(False, False)] * 4 + [(False, True)]


def test_bad_options_and_actions_get_the_projects_errors():
    with pytest.raises(pf.ParameterError, match="ts = -1"):
        gym.make(ID, ts=-1.0)
    with pytest.raises(pf.ParameterError, match="action = 'pwm'"):
        gym.make(ID, action="pwm")
    with pytest.raises(pf.ParameterError, match="max_steps = 0"):
        gym.make(ID, max_steps=0)
    with pytest.raises(pf.ParameterError, match="i_q_ref = nan"):
        gym.make(ID, i_q_ref=float("nan"))
    with pytest.raises(pf.ParameterError, match="cost = 'l3'"):
        gym.make(ID, cost="l3")
    env = gym.make(ID)
    env.reset(seed=0)
    with pytest.raises(pf.StateIndexError, match="action = 8"):
        env.unwrapped.step(8)
    with pytest.raises(pf.ParameterError, match="options = "):
        env.reset(options={"speed": 1.0})
    with pytest.raises(pf.ParameterError, match="num_envs = 0"):
        gym.make_vec(ID, num_envs=0, vectorization_mode="vector_entry_point")
    venv = gym.make_vec(ID, num_envs=2)  # gymnasium's default mode is the native env here
    assert isinstance(venv, pe.CurrentControlVectorEnv)
    with pytest.raises(pf.ParameterError, match=r"seed = \[1, 2\]"):
        venv.reset(seed=[1, 2])
    with pytest.raises(pf.ParameterError, match="options = "):
        venv.reset(options={"speed": 1.0})


def test_make_vec_gives_the_native_vector_env_equal_to_lone_drives():
    n = 6
    venv = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point",
                        random_start=True, max_steps=30)  # fmt: skip
    assert isinstance(venv, pe.CurrentControlVectorEnv) and venv.num_envs == n
    obs, _ = venv.reset(seed=11)
    assert venv.observation_space.contains(obs)
    assert obs["i_dq"].shape == (n, 2) and obs["applied"].shape == (n,)
    assert len({tuple(r) for r in obs["ref_dq"]}) == n  # every drive draws its own
    rng = np.random.default_rng(1)
    for k in range(70):  # past two truncations: the autoreset runs
        actions = rng.integers(0, 8, n)
        before = obs
        obs, r, term, trunc, info = venv.step(actions)
        assert venv.observation_space.contains(obs)
        assert r.shape == (n,) and term.dtype == np.bool_ and info == {}
        if k in (30, 61):  # the step after a truncation resets: reward 0, V0, new refs
            assert np.all(r == 0.0) and np.all(obs["applied"] == 0)
            assert not np.array_equal(obs["ref_dq"], before["ref_dq"])
        else:
            assert np.all(r < 0.0)
        assert np.all(trunc == (k in (29, 60)))
    # Drive b of the vector env is the single env with the same options and references.
    venv = pe.CurrentControlVectorEnv(num_envs=3, i_d_ref=-1.0, i_q_ref=3.0, max_steps=100)
    env = pe.CurrentControlEnv(i_d_ref=-1.0, i_q_ref=3.0, max_steps=100)
    obs_v, _ = venv.reset(seed=0)
    obs_1, _ = env.reset(seed=0)
    actions = rng.integers(0, 8, (50, 3))
    for a in actions:
        obs_v, r_v, *_ = venv.step(a)
        obs_1, r_1, *_ = env.step(int(a[2]))
        assert obs_v["i_dq"][2].tolist() == obs_1["i_dq"].tolist() and r_v[2] == r_1


def test_vector_reset_mask_resets_only_the_chosen_drives():
    venv = pe.CurrentControlVectorEnv(num_envs=4, random_start=True)
    obs, _ = venv.reset(seed=2)
    obs, *_ = venv.step(np.array([1, 2, 3, 4]))
    mask = np.array([True, False, True, False])
    new, _ = venv.reset(options={"reset_mask": mask})
    assert np.array_equal(new["i_dq"][~mask], obs["i_dq"][~mask])
    assert not np.array_equal(new["i_dq"][mask], obs["i_dq"][mask])
    assert new["applied"].tolist() == [0, 2, 0, 4]
    with pytest.raises(pf.ArrayShapeError, match="reset_mask"):
        venv.reset(options={"reset_mask": np.array([True])})
    with pytest.raises(pf.ArrayShapeError, match="actions has length 2"):
        venv.step(np.array([1, 2]))
    with pytest.raises(pf.StateIndexError, match=r"actions\[1\] = 9"):
        venv.step(np.array([1, 9, 0, 0]))
