"""Figures of merit of a simulated drive (spec §8).

- :func:`thd`, :func:`thd_spread`: harmonic distortion of a phase current over an integer
  number of fundamental periods, two definitions (below);
- :func:`switching_frequency`: average device switching frequency;
- :func:`ripple`, :func:`rms_error`: speed and torque ripple, current tracking error;
- :func:`step_response`: load-step dip ``e_max`` and recovery time ``t_c``.

THD definitions. The window is the last ``N`` samples covering the largest (or the
requested) integer number ``P`` of fundamental periods, ``N = round(P fs / f1)``. DC and the
harmonics ``h = 1..H`` (``H = n_harmonics``, fewer if ``h f1`` would reach ``fs / 2``) are
fitted to the window by linear least squares on ``cos``/``sin`` at the exact frequencies
``h f1``; the Gram matrix of that fit is known in closed form (geometric sums), so the fit is
exact for any ``fs / f1``, integer or not, at the cost of two passes over the window per
harmonic. With the amplitudes ``I_h`` and the fit residual ``e`` (everything that is neither
DC nor a harmonic up to ``H``: interharmonics, harmonics above ``H``, broadband ripple):

- ``thd50 = 100 sqrt(sum_{h=2..H} I_h^2) / I_1`` percent (spec §8, H = 50 by default);
- ``td = 100 sqrt(sum_{h=2..H} I_h^2 + 2 mean(e^2)) / I_1`` percent: all non-fundamental
  content up to Nyquist, DC excluded; ``td >= thd50`` by construction. When ``fs / f1`` is an
  integer this is exactly the Parseval (FFT) total distortion of the window.

FCS-MPC ripple is broadband, so both depend on the window; :func:`thd_spread` reports them
over disjoint sub-windows.

References
----------
spec §8; paper Tables 2 and 4 (THD of the phase currents) and Fig. 5, 8 (speed dip and
recovery after a load step).
"""

from __future__ import annotations

import math
from typing import Any, Optional

import numpy as np

from ..errors import ArrayShapeError, ArrayTypeError, ParameterError, StateIndexError
from ..switching import STATES
from .checks import finite_positive as _finite_positive
from .checks import signal as _signal
from .distortion import MIN_FUNDAMENTAL, MIN_RATIO, ThdResult, ThdSpread, thd, thd_spread

_LEGS = np.array(STATES, dtype=np.int8)
#: Leg transitions between two states (``switching.transitions``) as a table: one lookup
#: per period instead of comparing three legs.
_TRANSITIONS = np.count_nonzero(_LEGS[:, None, :] != _LEGS[None, :, :], axis=2).astype(np.int8)


def switching_frequency(states: Any, ts: float, initial: Optional[int] = None) -> float:
    """Average device switching frequency ``f_sw = transitions / (6 T)``, Hz (spec §8).

    Each leg transition turns on one of the leg's two switches, so this is the turn-on rate
    of one switch averaged over the six. ``T = len(states) ts``.

    Parameters
    ----------
    states : array_like of int, shape (n,)
        Applied switching-state indices 0..7, one per period.
    ts : float
        Period, s.
    initial : int, optional
        The state applied just before the window; when given, the transitions into
        ``states[0]`` count too.
    """
    ts = _finite_positive("ts", ts)
    arr = np.asarray(states)
    if arr.ndim != 1 or arr.shape[0] < 1:
        raise ArrayShapeError(f"states has shape {arr.shape}, not allowed: expected (n,), n >= 1")
    if initial is not None:
        arr = np.concatenate([np.asarray([initial]), arr])
    if arr.dtype.kind not in "iu":
        raise ArrayTypeError(
            f"states (with initial = {initial!r}) have dtype {arr.dtype}, not allowed: "
            "expected integers 0..7"
        )
    if arr.min() < 0 or arr.max() > 7:
        bad = arr[(arr < 0) | (arr > 7)][0]
        raise StateIndexError(f"states contains {int(bad)}, not allowed: expected indices 0..7")
    count = int(np.sum(_TRANSITIONS[arr[:-1], arr[1:]], dtype=np.int64))
    n = arr.shape[0] - (initial is not None)
    return count / (6.0 * n * ts)


def _pair(x: Any, reference: Any) -> tuple[np.ndarray, np.ndarray]:
    xs = _signal("x", x)
    ref = np.asarray(reference, dtype=float)
    if ref.ndim and ref.shape != xs.shape:
        raise ArrayShapeError(
            f"reference has shape {ref.shape}, not allowed: expected a scalar or {xs.shape}"
        )
    if not np.isfinite(ref).all():
        raise ParameterError("reference contains non-finite values, not allowed")
    return xs, ref


def ripple(x: Any, reference: Any = None) -> dict[str, float]:
    """Ripple of ``x`` about a reference (spec §8: speed and torque ripple in a window).

    With ``d = x - reference`` (``reference`` defaults to the mean of ``x``; a scalar or an
    array like ``x``): ``max_dev = max |d|``, ``pp = max d - min d`` (peak to peak, equal to
    ``max x - min x`` for a constant reference), ``std`` the standard deviation of ``d``
    (ddof = 0), ``mean_dev`` the mean of ``d`` (a steady offset).
    """
    xs = _signal("x", x)
    xs, ref = _pair(xs, xs.mean() if reference is None else reference)
    d = xs - ref
    return {
        "max_dev": float(np.abs(d).max()),
        "pp": float(d.max() - d.min()),
        "std": float(d.std()),
        "mean_dev": float(d.mean()),
    }


def rms_error(x: Any, ref: Any) -> float:
    """Root-mean-square of ``x - ref`` (``ref`` a scalar or an array like ``x``)."""
    xs, r = _pair(x, ref)
    return float(np.sqrt(np.mean((xs - r) ** 2)))


def step_response(
    t: Any,
    y: Any,
    y_ref: Any,
    t_step: float,
    band: float,
    t_end: Optional[float] = None,
) -> dict[str, Any]:
    """Dip and recovery after a step (spec §8; the paper's ``e_max`` and ``t_c``).

    Over ``t_step <= t <= t_end`` (default: the last sample) with ``e = y - y_ref``:

    - ``e_max``: the signed extreme of ``e`` (largest ``|e|``; e.g. -8.3 rpm for a dip),
      ``t_e_max`` the time of it;
    - ``t_c``: the time from ``t_step`` until ``|e|`` enters ``band`` for good (stays inside
      up to ``t_end``), the crossing interpolated linearly between samples; 0 if ``|e|``
      never leaves the band, ``nan`` if it is outside at ``t_end``;
    - ``settled``: ``t_c`` is finite.

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing sample times, s.
    y : array_like, shape (n,)
    y_ref : float or array_like, shape (n,)
    t_step, band : float
        Step time (inside ``t``) and the half-width of the band (> 0), units of ``y``.
    t_end : float, optional
    """
    ts = _signal("t", t, 2)
    if not (np.diff(ts) > 0).all():
        raise ParameterError("t is not allowed: expected strictly increasing times")
    ys, ref = _pair(y, y_ref)
    if ys.shape != ts.shape:
        raise ArrayShapeError(f"y has shape {ys.shape}, not allowed: expected {ts.shape} like t")
    band = _finite_positive("band", band)
    t_end_v = float(ts[-1]) if t_end is None else float(t_end)
    t_step = float(t_step)
    if not (ts[0] <= t_step <= t_end_v <= ts[-1]):
        raise ParameterError(
            f"t_step = {t_step!r}, t_end = {t_end!r} are not allowed: expected "
            f"t[0] = {ts[0]!r} <= t_step <= t_end <= t[-1] = {ts[-1]!r}"
        )
    sel = np.flatnonzero((ts >= t_step) & (ts <= t_end_v))
    e = (ys - ref)[sel]
    tw = ts[sel]
    k = int(np.argmax(np.abs(e)))
    out = np.flatnonzero(np.abs(e) > band)
    if out.size == 0:
        t_c = 0.0
    elif out[-1] == e.shape[0] - 1:
        t_c = math.nan
    else:
        i = int(out[-1])
        # e is outside at i and inside at i + 1: cross the nearer edge, e linear between.
        edge = math.copysign(band, e[i])
        frac = (e[i] - edge) / (e[i] - e[i + 1])
        t_c = float(tw[i] + frac * (tw[i + 1] - tw[i])) - t_step
    return {
        "e_max": float(e[k]),
        "t_e_max": float(tw[k]),
        "t_c": t_c,
        "settled": bool(math.isfinite(t_c)),
    }


__all__ = [
    "MIN_FUNDAMENTAL",
    "MIN_RATIO",
    "ThdResult",
    "ThdSpread",
    "ripple",
    "rms_error",
    "step_response",
    "switching_frequency",
    "thd",
    "thd_spread",
]
