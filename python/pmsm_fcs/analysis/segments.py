"""Harmonic distortion of the current between the samples when each period is one piece
(spec, "Distortion of the real current"; used by the reproduction's records).

An FCS controller without dead time holds one voltage over each period, so the current
between two samples is one smooth piece of the plant's solution: over a period of 10 to
80 us it is the straight line between the samples to within the curvature of the back-EMF
and the R/L decay. Measured against the plant's replay at 128 points a period
(:func:`pmsm_fcs.analysis.continuous.fine_currents`; the pareto study's single step,
IM-2 and sphere-10 at 10, 30 and 80 us): TD within 0.04 %, THD50 within 0.04 %
(tests/test_segments.py checks 0.5 % against the replay on closed-loop runs).

For that piecewise-linear current the fit of :func:`pmsm_fcs.analysis.distortion.thd` is
taken in continuous time, exactly: the same least squares (DC and harmonics 1..H over the
last whole fundamental periods of the segments), with sums over samples replaced by
integrals over the window. A line between samples is a sum of triangles ("hats") centred
on the samples, whose transform is ``ts sinc^2(Omega ts / 2)``, so the projection on a
harmonic is the samples' DTFT times that factor, with the two half hats at the window's
ends added apart. The mean square is the exact integral of each segment's square. The
cost is that of the samples' own THD, a sixteenth to a sixty-fourth of the replay's.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import ArrayShapeError
from .distortion import (
    MIN_FUNDAMENTAL,
    MIN_RATIO,
    ThdResult,
    dtft,
    harmonics_below_nyquist,
    normal_matrix,
    result,
)

#: Terms of the series of :func:`_half_hat` (``|z| <= pi`` below Nyquist: the next term is
#: below 1e-20 of the first).
_TERMS = 30


def _half_hat(z: np.ndarray) -> np.ndarray:
    """``q(z) = integral_0^1 (1 - s) exp(z s) ds = (e^z - 1 - z) / z^2``, by its series
    ``sum_m z^m / (m + 2)!`` (the closed form cancels for small ``z``)."""
    out = np.zeros_like(z)
    term = np.full_like(z, 0.5)
    for m in range(_TERMS):
        out += term
        term = term * z / (m + 3)
    return out


def _integral_exp(omega: np.ndarray, length: float) -> np.ndarray:
    """``integral_0^length exp(j omega t) dt``, in the form that does not cancel."""
    half = 0.5 * omega * length
    return length * np.exp(1j * half) * np.sinc(half / math.pi)


def thd_linear(
    x: Any,
    ts: float,
    f1: float,
    n_harmonics: int = 50,
    min_ratio: float = MIN_RATIO,
    min_fundamental: float = MIN_FUNDAMENTAL,
) -> ThdResult:
    """:func:`~pmsm_fcs.analysis.distortion.thd` of the signal that runs straight between
    the samples ``x[k]`` at ``k ts``, over the last whole fundamental periods of its
    ``len(x) - 1`` segments (module docstring): ``td`` counts the ripple between the
    samples, which the samples' own THD does not see."""
    return thd_linear_phases([x], ts, f1, n_harmonics, min_ratio, min_fundamental)[0]


def thd_linear_phases(
    xs: Any,
    ts: float,
    f1: float,
    n_harmonics: int = 50,
    min_ratio: float = MIN_RATIO,
    min_fundamental: float = MIN_FUNDAMENTAL,
) -> tuple[ThdResult, ...]:
    """:func:`thd_linear` of each of several signals of one length (the three phase
    currents of a window): the DTFT's table and the normal matrix are computed once. Each
    result is :func:`thd_linear`'s of that signal, bit for bit."""
    rows = [np.asarray(x, dtype=float) for x in xs]
    for w in rows:
        if w.ndim != 1 or w.shape[0] < 2:
            raise ArrayShapeError(f"x has shape {w.shape}, not allowed: expected (n,) with n >= 2")
    if not rows or len({w.shape for w in rows}) != 1:
        shapes = [w.shape for w in rows]
        raise ArrayShapeError(f"xs have shapes {shapes}, not allowed: expected one length")
    fs = 1.0 / ts
    spp = fs / f1
    size = rows[0].shape[0]
    periods = int(math.floor((size - 1) / spp + 1e-9))
    if periods < 1:
        raise ArrayShapeError(
            f"x has {size - 1} segments, not allowed: one fundamental period needs "
            f"{spp:.6g} at ts = {ts:g} s, f1 = {f1:g} Hz"
        )
    n = int(round(periods * spp))  # segments in the window
    w = np.stack(rows)[:, size - n - 1 :]
    length = n * ts
    h_max = harmonics_below_nyquist(n_harmonics, fs, f1)
    step = 2.0 * math.pi * f1 * ts
    # The mean (trapezoid: exact for lines), then everything about the signal less it.
    mean = np.array([ts * (float(x.sum()) - 0.5 * (x[0] + x[-1])) / length for x in w])
    wc = w - mean[:, None]
    # Projections: interior hats by the DTFT, the window's two half hats apart.
    z = 1j * step * np.arange(1, h_max + 1)
    hat = np.sinc(step * np.arange(1, h_max + 1) / (2.0 * math.pi)) ** 2
    re, im = dtft(wc, step, h_max)
    first, edge, last = _half_hat(z) - hat, np.exp(z * n), _half_hat(-z) - hat
    gram = normal_matrix(
        lambda om: _integral_exp(om / ts, length), length, step * np.arange(1, h_max + 1)
    )
    out = []
    for r in range(w.shape[0]):
        x = wc[r]
        proj = ts * hat * (re[r] + 1j * im[r])
        proj += ts * x[0] * first
        proj += ts * x[-1] * edge * last
        rhs = np.empty(2 * h_max + 1)
        rhs[0] = 0.0  # the integral of the signal less its mean
        rhs[1::2], rhs[2::2] = proj.real, proj.imag
        coef = np.linalg.solve(gram, rhs)
        a, b = x[:-1], x[1:]
        energy = ts * float(np.sum(a * a + a * b + b * b)) / 3.0
        resid2 = max(energy - float(coef @ rhs), 0.0) / length
        # The rms about the fit's DC: about the mean (``energy``), plus the shift between
        # them (the integral of the signal less its mean is 0).
        ac_rms = math.sqrt(energy / length + float(coef[0]) ** 2)
        coef[0] += mean[r]
        out.append(
            result(coef, resid2, ac_rms, periods, length, float(min_ratio), float(min_fundamental))
        )
    return tuple(out)


__all__ = ["thd_linear", "thd_linear_phases"]
