"""The distortion of the lines between the samples (pmsm_fcs.analysis.segments) and the
blocked DTFT under every THD (pmsm_fcs.analysis.distortion.dtft)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pmsm_fcs as pf
from pmsm_fcs.analysis import continuous, distortion, segments
from pmsm_fcs.simulation import rpm_to_rad_s


def _interpolated(x: np.ndarray, m: int) -> np.ndarray:
    """The lines between the samples at ``m`` instants a segment (left ends)."""
    frac = np.arange(m) / m
    return (x[:-1, None] + (x[1:] - x[:-1])[:, None] * frac[None, :]).ravel()


@settings(max_examples=25, deadline=None)
@given(
    n=st.integers(1, 20_000),
    step=st.floats(1e-4, 3.0),
    h_max=st.integers(1, 50),
    seed=st.integers(0, 2**32 - 1),
)
def test_dtft_equals_the_direct_sums(n, step, h_max, seed):
    w = np.random.default_rng(seed).standard_normal(n)
    re, im = distortion.dtft(w, step, h_max)
    ang = step * np.outer(np.arange(n), np.arange(1, h_max + 1))
    scale = np.sqrt(n)  # the sums' size for unit-variance samples
    assert np.max(np.abs(re - w @ np.cos(ang))) < 1e-10 * scale
    assert np.max(np.abs(im - w @ np.sin(ang))) < 1e-10 * scale


def _ripple_signal(seed: int, n: int = 3001, ts: float = 30e-6, f1: float = 1 / 0.015):
    # 500 segments a fundamental period: the windows of both THDs are the same 6 periods.
    rng = np.random.default_rng(seed)
    t = np.arange(n) * ts
    x = 4.76 * np.sin(2 * np.pi * f1 * t + 0.4) + 0.05 * np.sin(2 * np.pi * 5 * f1 * t)
    return x + 0.1 * rng.standard_normal(n), ts, f1


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_thd_linear_is_the_limit_of_the_sampled_lines(seed):
    # The THD of the lines sampled at m points a segment tends to the exact integral's
    # as 1/m^2 (the left-end rule on lines): 64 and 256 points bracket the convergence.
    x, ts, f1 = _ripple_signal(seed)
    exact = segments.thd_linear(x, ts, f1)
    err = {}
    for m in (64, 256):
        fine = distortion.thd(_interpolated(x, m), m / ts, f1)
        err[m] = abs(fine.td / exact.td - 1.0)
        assert abs(fine.fundamental / exact.fundamental - 1.0) < 1e-3
    assert err[256] < 1e-5
    assert err[256] < err[64] / 8.0  # 1/m^2: 16 times (8: room for rounding)
    assert exact.valid and exact.periods == math.floor((len(x) - 1) * ts * f1 + 1e-9)


def test_thd_linear_of_a_line_through_a_pure_sinusoid():
    # Samples of a pure sinusoid: the lines between them have the fundamental
    # A sinc^2(w ts / 2) (a hat's transform) and the ripple of the chords, which the
    # samples' own THD does not see: the chord's error of x'' = -w^2 x over a segment is
    # (w^2 / 2) s (1 - s) ts^2 x, whose part about its mean has the rms sqrt(1 / 180), so
    # TD = 100 sqrt(1 / 180) (w ts)^2 / 2 to leading order in w ts.
    ts, f1, a = 50e-6, 50.0, 3.0
    x = a * np.cos(2 * np.pi * f1 * np.arange(20_001) * ts)
    got = segments.thd_linear(x, ts, f1)
    sampled = distortion.thd(x, 1 / ts, f1)
    w_ts = 2 * np.pi * f1 * ts
    assert got.fundamental == pytest.approx(a * np.sinc(w_ts / (2 * np.pi)) ** 2, rel=1e-6)
    assert got.td == pytest.approx(100 * math.sqrt(1 / 180) * w_ts**2 / 2, rel=1e-3)
    assert sampled.td < 1e-2 * got.td


def test_thd_linear_refuses_too_few_segments():
    with pytest.raises(pf.errors.ArrayShapeError, match="segments"):
        segments.thd_linear(np.ones(10), 30e-6, 66.7)


@pytest.mark.parametrize("strategy,horizon,ts", [("single", 1, 10e-6), ("im", 2, 80e-6)])
def test_one_piece_runs_agree_with_the_plant_replay(strategy, horizon, ts):
    # The claim of the module docstring: the lines between the samples are the current of
    # an FCS run to within 0.5 % of TD and THD50 (the plant's replay at 128 points).
    m = pf.MotorParams.paper()
    cfg = pf.SimConfig(motor=m, strategy=strategy, horizon=horizon, ts=ts, t_end=0.2,
                       w_ref=rpm_to_rad_s(1000.0), t_load=5.0)  # fmt: skip
    r = pf.run(cfg)
    t0, t1 = 0.1, 0.2
    assert continuous.one_piece(r)
    lines = continuous.continuous_thd(r, t0, t1)["a"]
    w = r.window(t0, t1)
    fine = continuous.fine_currents(r, t0, t1, 128)[0]
    replay = distortion.thd(fine, 128 / ts, continuous.fundamental_hz(w))
    assert lines.valid and replay.valid
    assert abs(lines.td / replay.td - 1.0) < 5e-3
    assert abs(lines.thd50 / replay.thd50 - 1.0) < 5e-3


def test_modulated_and_dead_time_runs_are_not_one_piece():
    m = pf.MotorParams.paper()
    assert not continuous.one_piece(pf.run(pf.SimConfig(motor=m, t_end=0.002, dead_time=1e-6)))
    foc = pf.SimConfig(motor=m, t_end=0.002, strategy="foc", modulator="svpwm")
    assert not continuous.one_piece(pf.run(foc))


@settings(max_examples=25, deadline=None)
@given(
    n=st.integers(300, 9000),
    spp=st.floats(40.0, 290.0),
    noise=st.floats(0.0, 0.3),
    seed=st.integers(0, 2**32 - 1),
)
def test_the_phases_at_once_are_each_phase_alone_bit_for_bit(n, spp, noise, seed):
    """``thd_phases`` and ``thd_linear_phases`` (the records' one fit for three phases)
    give every phase exactly what ``thd`` and ``thd_linear`` give it alone: the shared
    table and normal matrix change no bit."""
    rng = np.random.default_rng(seed)
    k = np.arange(n)
    xs = [np.sin(2 * np.pi * k / spp + ph) + noise * rng.standard_normal(n) for ph in (0, 2, 4)]
    fs = 1e5
    together = distortion.thd_phases(xs, fs, fs / spp)
    linear = segments.thd_linear_phases(xs, 1.0 / fs, fs / spp)
    for x, a, b in zip(xs, together, linear):
        alone, alone_linear = (
            distortion.thd(x, fs, fs / spp),
            segments.thd_linear(x, 1.0 / fs, fs / spp),
        )
        for got, want in ((a, alone), (b, alone_linear)):
            assert (got.td, got.thd50, got.dc, got.fundamental) == (
                want.td,
                want.thd50,
                want.dc,
                want.fundamental,
            ) or (math.isnan(got.td) and math.isnan(want.td))
            np.testing.assert_array_equal(got.harmonics, want.harmonics)


def test_the_phases_at_once_refuse_signals_of_different_lengths():
    x = np.sin(np.arange(1000) / 10.0)
    for f in (lambda xs: distortion.thd_phases(xs, 1e4, 1e4 / 62.8),
              lambda xs: segments.thd_linear_phases(xs, 1e-4, 1e4 / 62.8)):  # fmt: skip
        with pytest.raises(pf.errors.ArrayShapeError, match="one length"):
            f([x, x[:-1]])
