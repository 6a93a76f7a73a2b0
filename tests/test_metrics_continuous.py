"""Distortion of the real current (spec, "Distortion of the real current") and the
modulated controllers in the closed loop over the edges plant (spec, "The edges plant").

The continuous figures of ``Results.metrics`` come from the run replayed at 64 points a
period (``pmsm_fcs._core.fine_currents``, the pieces between leg edges). They are checked
against an independent oversampled current: every logged period restarted from its
logged state on the Python ``Plant``, stepped exactly at held speed in 256 sub-steps of
``ts / 256``, each with the period-average voltage of the pole pattern over that
sub-step (the exact pattern for an FCS state).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

import pmsm_fcs as pf
from pmsm_fcs import _core
from pmsm_fcs import simulation as sim
from pmsm_fcs.analysis.continuous import DEFAULT_POINTS
from pmsm_fcs.analysis.distortion import thd

MOTOR = pf.MotorParams.paper()
W_1000 = sim.rpm_to_rad_s(1000.0)
I_Q = 4.76  # 5 N m


def held(strategy, t_end=0.05, **kw):
    return sim.SimConfig(
        MOTOR, strategy=strategy, speed_loop="none", held_speed=True, w_m0=W_1000,
        i_q_ref=I_Q, t_end=t_end, **kw,
    )  # fmt: skip


def pole_average(duty, ts, a, b):
    """Each leg's share of ``[a, b)`` with the gate high (centre-aligned pulses), (B, 3)."""
    on, off = 0.5 * ts * (1.0 - duty), 0.5 * ts * (1.0 + duty)
    return np.clip(np.minimum(off, b) - np.maximum(on, a), 0.0, None) / (b - a)


def oversampled_td(r, t0, t1, n=256):
    """TD of phase a from the independent oversampled current (module docstring)."""
    k = np.flatnonzero((r.t >= t0) & (r.t < t1))
    plant = sim.Plant(MOTOR, batch=len(k), held_speed=True)
    plant.reset(i_d=r.i_d[k], i_q=r.i_q[k], w_m=r.w_m[k], theta_e=r.theta_e[k])
    ts, h = r.ts, r.ts / n
    i_a = np.empty((len(k), n))
    for j in range(n):
        x = plant.state
        i_a[:, j] = x.i_d * np.cos(x.theta_e) - x.i_q * np.sin(x.theta_e)
        d = pole_average(r.duty[k], ts, j * h, (j + 1) * h)
        u_al = MOTOR.vdc * (2.0 / 3.0) * (d[:, 0] - 0.5 * (d[:, 1] + d[:, 2]))
        u_be = MOTOR.vdc * (d[:, 1] - d[:, 2]) / math.sqrt(3.0)
        plant.step(np.c_[u_al, u_be], h)
    f1 = MOTOR.p * W_1000 / (2 * math.pi)
    return thd(i_a.ravel(), n / ts, f1).td


@pytest.fixture(scope="module")
def runs():
    return {
        "single": sim.run(held("single")),
        "foc": sim.run(held("foc", modulator="svpwm", ts=1 / 6500)),
    }


@pytest.mark.parametrize("name", ["single", "foc"])
def test_continuous_td_agrees_with_an_oversampled_current(runs, name):
    r = runs[name]
    m = r.metrics(0.01, 0.05)
    over = oversampled_td(r, 0.01, 0.05)
    assert m["valid"] and m["points"] == DEFAULT_POINTS == 64
    assert abs(m["td"] - over) < 0.005 * over, (m["td"], over)
    # Twice the points change it by far less than 0.5 % (32 points: 0.4 % for SVPWM).
    assert abs(r.metrics(0.01, 0.05, points=128)["td"] - m["td"]) < 0.001 * m["td"]


def test_the_samples_overstate_fcs_and_miss_pwm_distortion(runs):
    # FCS switches at the samples, which see the ripple's extremes; centre-aligned PWM is
    # sampled where its ripple crosses the mean (the finding (2)).
    fcs, pwm = runs["single"].metrics(0.01, 0.05), runs["foc"].metrics(0.01, 0.05)
    assert fcs["td_sampled"] > 1.15 * fcs["td"], fcs
    assert pwm["td_sampled"] < 0.5 * pwm["td"], pwm
    for m in (fcs, pwm):
        assert set(m) >= {"thd50", "td", "f_sw", "thd50_sampled", "td_sampled"}


def test_foc_svpwm_switches_at_its_carrier_frequency_and_tracks(runs):
    r = runs["foc"]
    m = r.metrics(0.01, 0.05)
    assert abs(m["f_sw"] - 6500.0) < 0.01 * 6500.0, m["f_sw"]
    late = r.t >= 0.01
    assert abs(r.i_q[late].mean() - I_Q) < 0.05 and abs(r.i_d[late].mean()) < 0.05
    assert r.duty.shape == (len(r), 3) and not r.fault.any()
    # The FCS count is the state transitions', as switching_frequency counts them.
    s = runs["single"]
    k = np.flatnonzero(s.t >= 0.01)
    want = pf.metrics.switching_frequency(s.state[k], s.ts, initial=int(s.state[k[0] - 1]))
    assert s.metrics(0.01, 0.05)["f_sw"] == pytest.approx(want, rel=1e-12)


def test_the_replayed_current_is_the_piecewise_exact_solution():
    # One period of three pulses replayed at 8 points against scipy's expm of the 5 x 5
    # held-speed system, piece by piece between the six edges: 1e-9 A.
    ts, w_m = 100e-6, 90.0
    w_e = MOTOR.p * w_m
    x0 = dict(i_d=0.4, i_q=3.0, w_m=w_m, theta_e=1.1)
    duty = np.array([0.6, 0.3, 0.85])
    drive = sim.PlantConfig(MOTOR, held_speed=True, w_m0=w_m)
    cols = [[x0[k]] for k in ("i_d", "i_q", "w_m", "theta_e")] + [[0.0]] + [[d] for d in duty]
    got = _core.fine_currents(drive, ts, *(np.array(c) for c in cols), 8).reshape(-1, 2)
    m = MOTOR
    a = np.zeros((5, 5))
    a[0, :3] = [-m.rs / m.ld, w_e * m.lq / m.ld, 1 / m.ld]
    a[1, [0, 1, 3, 4]] = [-w_e * m.ld / m.lq, -m.rs / m.lq, 1 / m.lq, -w_e * m.psi_f / m.lq]
    a[2, 3], a[3, 2] = w_e, -w_e
    on, off = 0.5 * ts * (1 - duty), 0.5 * ts * (1 + duty)
    cuts = np.unique(np.r_[0.0, on, off, np.arange(8) * ts / 8, ts])
    i, th = np.array([x0["i_d"], x0["i_q"]]), x0["theta_e"]
    want = {}
    for t_a, t_b in zip(cuts[:-1], cuts[1:]):
        if np.any(np.isclose(t_a, np.arange(8) * ts / 8, rtol=0, atol=1e-15)):
            c, s = math.cos(th), math.sin(th)
            want[round(t_a / (ts / 8))] = (i[0] * c - i[1] * s, i[0] * s + i[1] * c)
        legs = ((on <= t_a) & (t_a < off)).astype(float)
        u_al = m.vdc * (2 / 3) * (legs[0] - 0.5 * (legs[1] + legs[2]))
        u_be = m.vdc * (legs[1] - legs[2]) / math.sqrt(3)
        c, s = math.cos(th), math.sin(th)
        z = np.r_[i, u_al * c + u_be * s, u_be * c - u_al * s, 1.0]
        i = (expm(a * (t_b - t_a)) @ z)[:2]
        th += w_e * (t_b - t_a)
    assert sorted(want) == list(range(8))
    np.testing.assert_allclose(got, [want[j] for j in range(8)], rtol=0, atol=1e-9)
    assert np.ptp(got[:, 0]) > 0.05  # the current moved between the points


def test_simulate_runs_foc_with_svpwm_and_prints_both_distortions(tmp_path, capsys):
    from pmsm_fcs import cli

    out = tmp_path / "foc.npz"
    code = cli.main([
        "simulate", "--strategy", "foc", "--modulator", "svpwm", "--held-speed",
        "--speed", "0:1000", "--speed-loop", "none", "--iq", "0:4.76",
        "--ts", str(1 / 6500), "--t-end", "0.5", "--out", str(out),
    ])  # fmt: skip
    text = capsys.readouterr().out
    assert code == 0 and "foc + svpwm" in text and "switching frequency 6.50 kHz" in text
    assert "the current between the samples" in text and "TD 0.00 %" in text  # samples
    r = sim.Results.load_npz(out)
    assert r.duty is not None and r.metadata["strategy"] == "foc"
    assert r.metrics(0.3, 0.5)["f_sw"] == pytest.approx(6500.0, rel=1e-9)
    code = cli.main(["simulate", "--strategy", "im", "--modulator", "svpwm", "--t-end", "0.01"])
    assert code != 0 and "--modulator and --current-bandwidth are not allowed" in (
        capsys.readouterr().err
    )
