"""Harmonic distortion of a sampled signal over whole fundamental periods (spec §8).

:func:`thd` and :func:`thd_spread` (the definitions of ``thd50`` and ``td`` are in
:mod:`pmsm_fcs.analysis.metrics`, which re-exports both); the arguments' checks shared
with the other metrics live in :mod:`pmsm_fcs.analysis.checks`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np

from ..errors import ArrayShapeError, ParameterError
from .checks import finite_positive as _finite_positive
from .checks import positive_int as _positive_int
from .checks import signal as _signal

#: Default validity thresholds of :func:`thd` (see its docstring).
MIN_RATIO = 0.5
MIN_FUNDAMENTAL = 1e-9


@dataclass(frozen=True)
class ThdResult:
    """Distortion of one window; see the module docstring for the definitions.

    Attributes
    ----------
    thd50, td : float
        Percent; ``nan`` when not ``valid``.
    fundamental : float
        Amplitude ``I_1`` (peak, in the units of the signal).
    periods : int
        Integer number of fundamental periods in the window.
    window_s : float
        Window length, s (``N / fs``).
    valid : bool
        False when the fundamental is too small for a ratio to mean anything.
    reason : str
        Why not valid ('' when valid).
    n_harmonics : int
        Harmonics fitted (the requested number, or fewer below Nyquist).
    harmonics : ndarray
        Amplitudes ``I_1 .. I_H``.
    dc : float
        Mean of the fit (the DC component).
    """

    thd50: float
    td: float
    fundamental: float
    periods: int
    window_s: float
    valid: bool
    reason: str = ""
    n_harmonics: int = 0
    harmonics: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    dc: float = 0.0


@dataclass(frozen=True)
class ThdSpread:
    """:func:`thd` over disjoint sub-windows of equal integer numbers of periods.

    Attributes
    ----------
    thd50, td : ndarray
        Per window, percent, oldest window first (``nan`` where not valid).
    valid : ndarray of bool
    periods : int
        Fundamental periods per window.
    window_s : float
        Length of one window, s (the windows differ by at most one sample).
    results : tuple of ThdResult
    stats : dict
        ``{"thd50": {"min", "max", "mean", "std"}, "td": {...}}`` over the valid windows
        (``std`` with ``ddof = 1``; ``nan`` where fewer windows than needed are valid).
    """

    thd50: np.ndarray
    td: np.ndarray
    valid: np.ndarray
    periods: int
    window_s: float
    results: tuple[ThdResult, ...]
    stats: dict[str, dict[str, float]]


def _geometric_sum(omega: np.ndarray, n: int) -> np.ndarray:
    """``S(omega) = sum_{k=0}^{n-1} exp(j omega k)`` in closed form (Dirichlet kernel)."""
    half = 0.5 * omega
    den = np.sin(half)
    zero = np.abs(den) < 1e-300  # omega is exactly 0 here (harmonic pairs never reach 2 pi)
    ratio = np.where(zero, float(n), np.sin(n * half) / np.where(zero, 1.0, den))
    return np.exp(1j * half * (n - 1)) * ratio


#: Largest block of :func:`dtft` (its cosine table is BLOCK x 2H floats, in cache).
BLOCK = 4096


def dtft(w: np.ndarray, step: float, h_max: int) -> tuple[np.ndarray, np.ndarray]:
    """``sum_k w_k cos(h step k)`` and ``sum_k w_k sin(h step k)`` for h = 1..h_max.

    In blocks of about ``sqrt(n)`` samples (at most :data:`BLOCK`), so that the table and
    the blocks' turns cost about the same number of cosines: one table of ``cos, sin(h
    step i)`` over a block, and one matrix product for all blocks; each block's sums are
    then turned by its start ``k0`` (``cos(a + b) = cos a cos b - sin a sin b``). The
    angles are taken directly, not by recurrence, so the error does not grow with the
    window (a recurrence of ``z^h`` over 2.5 M samples drifts by about 1e-10). The
    product runs on the caller's BLAS: the reproduction's workers and
    :func:`pmsm_fcs.executors._one_blas_thread` hold
    it to one thread (a threaded BLAS on a loaded machine took 20 times as long).

    ``w`` of shape ``(m, n)`` gives ``(m, h_max)`` arrays: m signals of one length (the
    three phases of a window) share the table and the turns (the cosines, most of the
    cost); each row's sums are formed as a lone signal's are, so they are the same bits.
    """
    rows = np.atleast_2d(w)
    m, n = rows.shape
    h = np.arange(1, h_max + 1, dtype=float)
    block = int(min(BLOCK, max(64, math.isqrt(n))))
    nb = n // block
    re = np.zeros((m, h_max))
    im = np.zeros((m, h_max))
    if nb:
        ang = step * np.outer(np.arange(block, dtype=float), h)
        table = np.concatenate([np.cos(ang), np.sin(ang)], axis=1)
        start = step * np.outer(np.arange(nb, dtype=float) * block, h)
        cs, sn = np.cos(start), np.sin(start)
        for r in range(m):
            # One product per signal, of the shape a lone signal's has: the same bits.
            sums = rows[r, : nb * block].reshape(nb, block) @ table
            c, s = sums[:, :h_max], sums[:, h_max:]
            re[r] += np.einsum("bh,bh->h", cs, c) - np.einsum("bh,bh->h", sn, s)
            im[r] += np.einsum("bh,bh->h", sn, c) + np.einsum("bh,bh->h", cs, s)
    if nb * block < n:
        ang = step * np.outer(np.arange(nb * block, n, dtype=float), h)
        cos_t, sin_t = np.cos(ang), np.sin(ang)
        for r in range(m):
            tail = rows[r, nb * block :]
            re[r] += tail @ cos_t
            im[r] += tail @ sin_t
    return (re[0], im[0]) if np.ndim(w) == 1 else (re, im)


def normal_matrix(s_of: Any, total: float, om: np.ndarray) -> np.ndarray:
    """The normal equations' matrix of DC and harmonics at the angular steps ``om``, from
    ``s_of(omega)``, the sum (or integral) of ``exp(j omega k)`` over the window, by the
    product-to-sum identities; ``total`` is the window's count (or length)."""
    h_max = om.shape[0]
    s_minus = s_of(om[:, None] - om[None, :])
    s_plus = s_of(om[:, None] + om[None, :])
    s_one = s_of(om)
    gram = np.empty((2 * h_max + 1, 2 * h_max + 1))
    gram[0, 0] = total
    gram[0, 1::2], gram[0, 2::2] = s_one.real, s_one.imag
    gram[1::2, 0], gram[2::2, 0] = s_one.real, s_one.imag
    gram[1::2, 1::2] = 0.5 * (s_minus + s_plus).real  # cos a cos b
    gram[2::2, 2::2] = 0.5 * (s_minus - s_plus).real  # sin a sin b
    gram[1::2, 2::2] = 0.5 * (s_plus - s_minus).imag  # cos a sin b
    gram[2::2, 1::2] = gram[1::2, 2::2].T
    return gram


def _harmonic_fit(w: np.ndarray, step: float, h_max: int) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares fit of DC and harmonics 1..h_max to each row of ``w`` (shape (m, n));
    ``step = 2 pi f1 / fs``.

    Returns the coefficients ``[c0, a_1, b_1, ..., a_H, b_H]`` of
    ``c0 + sum a_h cos(h step k) + b_h sin(h step k)`` per row (shape (m, 2H + 1)) and the
    mean square of each residual, ``(|w|^2 - c . A^T w) / n`` (the normal equations'
    Pythagoras, on ``w`` less its mean so that a large DC cancels nothing), which needs no
    second pass to rebuild the fit. The rows share the normal matrix.
    """
    m, n = w.shape
    mean = np.array([float(x.mean()) for x in w])
    wc = w - mean[:, None]
    rhs = np.empty((m, 2 * h_max + 1))
    rhs[:, 0] = [x.sum() for x in wc]
    rhs[:, 1::2], rhs[:, 2::2] = dtft(wc, step, h_max)
    # A^T A from closed-form geometric sums.
    gram = normal_matrix(lambda om: _geometric_sum(om, n), float(n), step * np.arange(1, h_max + 1))
    # Solved row by row (as a lone signal is: the same bits; the factorisation is cheap).
    coef = np.stack([np.linalg.solve(gram, rhs[r]) for r in range(m)])
    resid2 = np.empty(m)
    for r in range(m):
        e2 = float(np.einsum("i,i->", wc[r], wc[r])) - float(coef[r] @ rhs[r])
        resid2[r] = max(e2, 0.0) / n
    coef[:, 0] += mean
    return coef, resid2


def _thd_windows(
    w: np.ndarray,
    fs: float,
    f1: float,
    periods: int,
    n_harmonics: int,
    min_ratio: float,
    min_fundamental: float,
) -> tuple[ThdResult, ...]:
    """The :class:`ThdResult` of each row of ``w`` (shape (m, n)), one fit for all."""
    h_max = harmonics_below_nyquist(n_harmonics, fs, f1)
    coef, resid2 = _harmonic_fit(w, 2.0 * math.pi * f1 / fs, h_max)
    window_s = w.shape[1] / fs
    return tuple(
        result(
            c,
            float(e2),
            float(np.sqrt(np.mean((x - c[0]) ** 2))),
            periods,
            window_s,
            min_ratio,
            min_fundamental,
        )  # fmt: skip
        for x, c, e2 in zip(w, coef, resid2)
    )


def _thd_window(
    w: np.ndarray,
    fs: float,
    f1: float,
    periods: int,
    n_harmonics: int,
    min_ratio: float,
    min_fundamental: float,
) -> ThdResult:
    return _thd_windows(w[None, :], fs, f1, periods, n_harmonics, min_ratio, min_fundamental)[0]


def harmonics_below_nyquist(n_harmonics: int, fs: float, f1: float) -> int:
    """The harmonics of ``f1`` a fit at the rate ``fs`` takes: at most ``n_harmonics``,
    strictly below Nyquist."""
    return min(n_harmonics, math.ceil(fs / (2.0 * f1)) - 1)


def result(
    coef: np.ndarray,
    resid2: float,
    ac_rms: float,
    periods: int,
    window_s: float,
    min_ratio: float,
    min_fundamental: float,
) -> ThdResult:
    """The :class:`ThdResult` of a harmonic fit (``coef`` as :func:`_harmonic_fit` gives
    it, ``resid2`` the mean square of its residual, ``ac_rms`` the rms without DC)."""
    amps = np.hypot(coef[1::2], coef[2::2])
    i1 = float(amps[0])
    harm2 = float(np.sum(amps[1:] ** 2))
    reason = ""
    if not i1 >= min_fundamental:
        reason = f"fundamental amplitude {i1:.3g} is below min_fundamental = {min_fundamental:g}"
    elif i1 / math.sqrt(2.0) < min_ratio * ac_rms:
        reason = (
            f"fundamental rms {i1 / math.sqrt(2.0):.3g} is below min_ratio = {min_ratio:g} "
            f"times the rms without DC ({ac_rms:.3g}): the signal is mostly not at f1"
        )
    if reason:
        thd50 = td = math.nan
    else:
        thd50 = 100.0 * math.sqrt(harm2) / i1
        td = 100.0 * math.sqrt(harm2 + 2.0 * resid2) / i1
    return ThdResult(
        thd50=thd50,
        td=td,
        fundamental=i1,
        periods=periods,
        window_s=window_s,
        valid=not reason,
        reason=reason,
        n_harmonics=amps.shape[0],
        harmonics=amps,
        dc=float(coef[0]),
    )


def _check_thd_args(x: Any, fs: Any, f1: Any, n_harmonics: Any) -> tuple[np.ndarray, float, float]:
    fs, f1 = _finite_positive("fs", fs), _finite_positive("f1", f1)
    if not f1 < fs / 2.0:
        raise ParameterError(f"f1 = {f1!r} is not allowed: expected below fs / 2 = {fs / 2.0!r}")
    _positive_int("n_harmonics", n_harmonics, 2)
    return _signal("x", x), fs, f1


def _whole_periods(n_samples: int, spp: float) -> int:
    # The tolerance keeps an exact multiple of the period from being lost to rounding.
    return int(math.floor(n_samples / spp + 1e-9))


def thd(
    x: Any,
    fs: float,
    f1: float,
    n_harmonics: int = 50,
    periods: Optional[int] = None,
    min_ratio: float = MIN_RATIO,
    min_fundamental: float = MIN_FUNDAMENTAL,
) -> ThdResult:
    """Harmonic distortion of ``x`` over an integer number of fundamental periods (spec §8).

    Parameters
    ----------
    x : array_like, shape (n,)
        Samples of one phase current (or any signal) at the rate ``fs``.
    fs : float
        Sampling rate, Hz.
    f1 : float
        Fundamental frequency, Hz (the electrical frequency ``w_e / 2 pi``), below fs / 2.
    n_harmonics : int
        Highest harmonic H in ``thd50`` (>= 2); harmonics at or above Nyquist are dropped.
    periods : int, optional
        Use the last ``periods`` fundamental periods; default as many as fit.
    min_ratio : float
        The result is flagged not valid when the fundamental's rms is below ``min_ratio``
        times the rms of ``x`` without DC (default 0.5, i.e. ``td`` above ~173 %: the signal
        is then mostly not a fundamental, as for the current of an unloaded drive).
    min_fundamental : float
        Absolute floor on ``I_1`` in the units of ``x`` (default 1e-9); also flags not valid.

    Returns
    -------
    ThdResult

    Raises
    ------
    ParameterError
        Non-finite samples, ``fs``/``f1`` not positive or ``f1 >= fs / 2``, ``periods`` more
        than fit; ArrayShapeError for fewer samples than one fundamental period.
    """
    return thd_phases([x], fs, f1, n_harmonics, periods, min_ratio, min_fundamental)[0]


def thd_phases(
    xs: Any,
    fs: float,
    f1: float,
    n_harmonics: int = 50,
    periods: Optional[int] = None,
    min_ratio: float = MIN_RATIO,
    min_fundamental: float = MIN_FUNDAMENTAL,
) -> tuple[ThdResult, ...]:
    """:func:`thd` of each of several signals of one length at one ``fs`` and ``f1`` (the
    three phase currents of a window): the DTFT's table and the normal matrix are computed
    once. Each result is :func:`thd`'s of that signal, bit for bit."""
    checked = [_check_thd_args(x, fs, f1, n_harmonics) for x in xs]
    if not checked:
        raise ParameterError("xs = [] is not allowed: expected at least one signal")
    shapes = [c[0].shape for c in checked]
    if len(set(shapes)) != 1:
        raise ArrayShapeError(f"xs have shapes {shapes}, not allowed: expected one length")
    w = np.stack([c[0] for c in checked])
    fs, f1 = checked[0][1], checked[0][2]
    spp = fs / f1
    available = _whole_periods(w.shape[1], spp)
    if available < 1:
        raise ArrayShapeError(
            f"x has {w.shape[1]} samples, not allowed: one fundamental period needs "
            f"{spp:.6g} samples at fs = {fs:g} Hz, f1 = {f1:g} Hz"
        )
    if periods is None:
        use = available
    else:
        use = _positive_int("periods", periods)
        if use > available:
            raise ParameterError(
                f"periods = {periods!r} is not allowed: x holds only {available} whole periods"
            )
    n = int(round(use * spp))
    return _thd_windows(
        w[:, w.shape[1] - n :], fs, f1, use, n_harmonics, float(min_ratio), float(min_fundamental)
    )


def _stats(values: np.ndarray) -> dict[str, float]:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return {"min": math.nan, "max": math.nan, "mean": math.nan, "std": math.nan}
    return {
        "min": float(v.min()),
        "max": float(v.max()),
        "mean": float(v.mean()),
        "std": float(v.std(ddof=1)) if v.size > 1 else math.nan,
    }


def thd_spread(x: Any, fs: float, f1: float, n_windows: int = 4, **kw: Any) -> ThdSpread:
    """:func:`thd` over ``n_windows`` disjoint, adjacent windows at the end of ``x``.

    Each window holds ``P // n_windows`` whole fundamental periods, where ``P`` is the number
    of whole periods in ``x``; window boundaries are rounded to samples. ``kw`` goes to
    :func:`thd` (``n_harmonics``, ``min_ratio``, ``min_fundamental``).

    Returns
    -------
    ThdSpread
    """
    w, fs, f1 = _check_thd_args(x, fs, f1, kw.get("n_harmonics", 50))
    n_windows = _positive_int("n_windows", n_windows)
    unknown = set(kw) - {"n_harmonics", "min_ratio", "min_fundamental"}
    if unknown:
        raise ParameterError(
            f"{sorted(unknown)} not allowed: thd_spread passes on only n_harmonics, "
            "min_ratio and min_fundamental"
        )
    spp = fs / f1
    per = _whole_periods(w.shape[0], spp) // n_windows
    if per < 1:
        raise ArrayShapeError(
            f"x has {w.shape[0]} samples, not allowed: {n_windows} windows of at least one "
            f"period need {n_windows * spp:.6g} samples"
        )
    start = w.shape[0] - int(round(n_windows * per * spp))
    edges = [start + int(round(k * per * spp)) for k in range(n_windows + 1)]
    args = (
        kw.get("n_harmonics", 50),
        float(kw.get("min_ratio", MIN_RATIO)),
        float(kw.get("min_fundamental", MIN_FUNDAMENTAL)),
    )
    results = tuple(_thd_window(w[a:b], fs, f1, per, *args) for a, b in zip(edges[:-1], edges[1:]))
    thd50 = np.array([r.thd50 for r in results])
    td = np.array([r.td for r in results])
    return ThdSpread(
        thd50=thd50,
        td=td,
        valid=np.array([r.valid for r in results]),
        periods=per,
        window_s=per / f1,
        results=results,
        stats={"thd50": _stats(thd50), "td": _stats(td)},
    )


__all__ = [
    "MIN_FUNDAMENTAL",
    "MIN_RATIO",
    "ThdResult",
    "ThdSpread",
    "thd",
    "thd_phases",
    "thd_spread",
]
