"""``pmsm_fcs/SpeedControl-v0``: the mechanical loop of the project's plant as a gymnasium
environment (pmsm_fcs.envs.speed; spec, "Reinforcement-learning environments")."""

import numpy as np
import pytest

import pmsm_fcs as pf

gym = pytest.importorskip("gymnasium")
pe = pytest.importorskip("pmsm_fcs.envs")
from gymnasium.utils.env_checker import check_env  # noqa: E402

ID = "pmsm_fcs/SpeedControl-v0"


def test_registered_and_check_env_passes():
    env = gym.make(ID, t_load=0.5)
    assert isinstance(env.unwrapped, pe.SpeedControlEnv)
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert obs["w_m"][0] == 0.0 and obs["applied"] == 0  # from standstill, V0


def episode(seed: int, **options) -> list:
    env = gym.make(ID, max_steps=200, **options)
    obs, _ = env.reset(seed=seed)
    out = [obs["w_ref"][0]]
    for a in np.random.default_rng(seed).integers(0, 8, 200):
        obs, r, term, trunc, _ = env.step(int(a))
        out += [obs["w_m"][0], obs["i_dq"][0], obs["i_dq"][1], r]
        if term or trunc:
            break
    return out


def test_a_seeded_episode_repeats_and_another_seed_draws_another_reference():
    assert episode(4, t_load=1.0) == episode(4, t_load=1.0)
    assert episode(4)[0] != episode(5)[0]  # the drawn speed reference
    limit = pe.SpeedOptions.check().w_ref_limit
    assert all(abs(episode(s)[0]) <= limit for s in range(5))


def test_the_controller_in_the_env_runs_as_pmsm_fcs_run_with_its_mechanical_loop():
    motor, ts, i_q_ref, t_load = pf.MotorParams.paper(), 30e-6, 4.76, 1.5
    env = gym.make(ID, w_ref=50.0, t_load=t_load, max_steps=1000)
    ctrl = pf.Controller(motor, ts=ts, strategy="single")
    obs, _ = env.reset(seed=0)
    w_m, rewards = [], []
    for _ in range(1000):
        w_m.append(obs["w_m"][0])
        d = ctrl.decide(*obs["i_dq"], obs["theta_e"][0], obs["w_e"][0], 0.0, i_q_ref,
                        obs["applied"])  # fmt: skip
        obs, r, terminated, truncated, _ = env.step(d.state)
        rewards.append(r)
    assert truncated and not terminated
    same = pf.run(pf.SimConfig(motor=motor, ts=ts, strategy="single", speed_loop="none",
                               speed_divider=1, i_q_ref=i_q_ref, t_load=t_load,
                               t_end=1000 * ts))  # fmt: skip
    assert np.max(np.abs(np.array(w_m) - same.w_m)) < 1e-9
    assert w_m[-1] > w_m[500] > w_m[100] > 0.0  # 5 N m of current against 1.5 N m of load
    assert rewards[-1] == pytest.approx(-abs(50.0 - obs["w_m"][0]), abs=1e-12)


def test_bad_options_name_the_argument():
    with pytest.raises(pf.ParameterError, match="w_ref = 500.0"):
        gym.make(ID, w_ref=500.0)
    with pytest.raises(pf.ParameterError, match="t_load = nan"):
        gym.make(ID, t_load=float("nan"))
    with pytest.raises(pf.ParameterError, match="w_ref_limit = -1"):
        gym.make(ID, w_ref_limit=-1)
    env = gym.make(ID)
    env.reset(seed=0)
    with pytest.raises(pf.StateIndexError, match="action = 9"):
        env.unwrapped.step(9)


def test_make_vec_gives_the_native_vector_env_equal_to_lone_drives():
    n, options = 3, dict(t_load=0.5, max_steps=40)
    venv = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entrypoint", **options)
    assert isinstance(venv, pe.SpeedControlVectorEnv) and venv.num_envs == n
    obs, _ = venv.reset(seed=9)
    assert venv.observation_space.contains(obs) and set(obs) == set(pe.speed.OBSERVED)
    assert len(set(obs["w_ref"][:, 0])) == n  # every drive draws its own reference
    seeds = np.random.default_rng(9).integers(0, 2**63, size=n, dtype=np.int64)  # as drawn
    lone = [pe.SpeedOptions.check(**options).plants(1) for _ in range(n)]
    for env, s in zip(lone, seeds):
        env.reset([int(s)])
    actions = np.random.default_rng(3).integers(0, 8, (45, n))
    for a in actions:  # past the truncation at 40: the autoreset runs
        obs, r, term, trunc, _ = venv.step(a)
        assert venv.observation_space.contains(obs)
        for b, env in enumerate(lone):
            out = env.step(np.array([a[b]], dtype=np.uint8))
            w_m, reward = out[6][0, 0], out[8][0]
            assert (obs["w_m"][b, 0], r[b]) == (w_m, reward)
