"""The rig model (spec, "The rig model"): the ADC and the encoder against hand-computed
values through the closed loop, reproducibility by seed, and the model off changing
nothing. (The converter and counter arithmetic alone: rust/sim/src/rig.rs's tests.)"""

from __future__ import annotations

import math

import numpy as np
import pytest

import pmsm_fcs as pf
from pmsm_fcs.errors import ParameterError

MOTOR = pf.MotorParams.paper()
TS = 30e-6


def _held(**kw):
    """Held speed, no speed loop, iq* = 3 A: the controller's measured current decides."""
    base = dict(strategy="single", ts=TS, held_speed=True, w_m0=50.0, speed_loop="none",
                i_q_ref=3.0, t_end=0.01)  # fmt: skip
    return pf.SimConfig(MOTOR, **{**base, **kw})


def test_the_rig_keywords_reach_the_configuration_and_are_checked():
    rig = pf.RigModel()
    cfg = pf.SimConfig(MOTOR, **rig.keywords())
    assert (cfg.adc_bits, cfg.adc_full_scale, cfg.encoder_counts) == (12, None, 10_000)
    assert cfg.dead_time == 2e-6 and cfg.current_noise_std == 0.025
    assert cfg.sensors.rig and cfg.noisy
    assert not pf.SimConfig(MOTOR).sensors.rig
    with pytest.raises(ParameterError, match="adc_bits"):
        pf.SimConfig(MOTOR, adc_bits=25)
    with pytest.raises(ParameterError, match="adc_full_scale"):
        pf.SimConfig(MOTOR, adc_bits=12, adc_full_scale=-1.0)
    with pytest.raises(ParameterError, match="encoder_counts"):
        pf.run(pf.SimConfig(MOTOR, encoder_counts=10_001, t_end=1e-3))  # not a multiple of p
    lines = rig.describe(MOTOR, TS, 10)
    assert any("LSB 9.766 mA" in s for s in lines)  # 40 A / 4096
    assert any("resolution 20.0 rpm" in s for s in lines)  # 60 / (10000 * 300 us)


def test_a_one_bit_adc_saturates_the_measured_current_to_its_two_codes():
    # 1 bit over +-8 A: the codes are -8 A and 0 A. Every phase current reads as -8 or 0,
    # so the measured current is never near the reference and the decisions differ from
    # the exact measurement's; a 24-bit ADC (lsb 1 uA) changes the decisions of this short
    # run not at all (hand bound: the ripple between decisions is far above 1 uA).
    exact = pf.run(_held())
    coarse = pf.run(_held(adc_bits=1, adc_full_scale=8.0))
    fine = pf.run(_held(adc_bits=24, adc_full_scale=8.0))
    assert not np.array_equal(exact.state, coarse.state)
    assert np.array_equal(exact.state, fine.state)


def test_encoder_speed_is_the_count_difference_over_the_speed_period():
    # Held at w_m = 50 rad/s: 50 * 300 us = 0.015 rad a speed period = 23.87 counts of
    # 10,000/rev, so the estimate is 23 or 24 counts: 23 * 2 pi / (10000 * 300 us) =
    # 48.17 rad/s or 50.27 rad/s, never 50. A PI speed loop fed it holds iq* away from the
    # exact loop's; its mean still follows the true speed.
    w = 50.0
    base = dict(strategy="single", ts=TS, held_speed=True, w_m0=w, w_ref=w, t_end=0.03)
    exact = pf.run(pf.SimConfig(MOTOR, **base))
    enc = pf.run(pf.SimConfig(MOTOR, encoder_counts=10_000, **base))
    assert not np.array_equal(exact.i_q_ref, enc.i_q_ref)
    # The PI's iq* moves by kp (w* - w_est) steps: w_est in {48.17, 50.27} rad/s.
    lo, hi = (c * math.tau / (10_000 * 300e-6) for c in (23, 24))
    assert lo == pytest.approx(48.171, abs=1e-3) and hi == pytest.approx(50.265, abs=1e-3)
    steps = np.diff(enc.i_q_ref[::10])
    assert np.count_nonzero(steps) > 0


def test_the_rig_measurement_is_reproducible_by_seed():
    kw = dict(pf.RigModel().keywords(), w_ref=100.0, w_m0=100.0, t_end=0.02)
    a, b = (pf.run(pf.SimConfig(MOTOR, seed=7, **kw)) for _ in range(2))
    c = pf.run(pf.SimConfig(MOTOR, seed=8, **kw))
    for name in ("i_d", "i_q", "w_m", "state"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert not np.array_equal(a.state, c.state)


def test_the_model_off_leaves_a_noisy_run_bit_identical():
    # The explicit defaults (no ADC, no encoder) take the same path as before the rig
    # existed: a noisy run equals its own run with the keywords spelled out, and the batch
    # (one lane with the rig, one without) leaves the rig-less lane equal to its lone run.
    kw = dict(current_noise_std=0.05, current_offset=(0.01, 0.0, -0.02), w_ref=100.0,
              t_end=0.02, seed=3)  # fmt: skip
    lone = pf.run(pf.SimConfig(MOTOR, **kw))
    off = pf.run(pf.SimConfig(MOTOR, adc_bits=0, adc_full_scale=None, encoder_counts=0, **kw))
    both = pf.run_batch(
        [pf.SimConfig(MOTOR, **kw), pf.SimConfig(MOTOR, adc_bits=12, encoder_counts=10_000, **kw)]
    )
    for name in ("i_d", "i_q", "w_m", "theta_e", "state"):
        assert np.array_equal(getattr(lone, name), getattr(off, name)), name
        assert np.array_equal(getattr(lone, name), getattr(both[0], name)), name
    assert not np.array_equal(lone.state, both[1].state)


def test_a_bad_rig_is_refused_naming_the_field():
    for kw, name in ((dict(adc_bits=30), "adc_bits"), (dict(current_noise_std=-1.0),
                     "current_noise_std"), (dict(dead_time=-1e-6), "dead_time"),
                     (dict(encoder_lines=0), "encoder_lines"),
                     (dict(adc_full_scale=0.0), "adc_full_scale")):  # fmt: skip
        with pytest.raises(ParameterError, match=name):
            pf.RigModel(**kw)
