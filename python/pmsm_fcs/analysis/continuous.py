"""Distortion of the real current, between the samples (spec, "Distortion of the real
current"): what :meth:`pmsm_fcs.simulation.Results.metrics` returns.

The samples at ``t_k`` see a current at one point of each period: for FCS, whose edges
sit at the samples, the ripple's extremes; for centre-aligned PWM, where the ripple
crosses its mean. Neither is the current that heats the motor. Here the run is replayed
period by period on its own plant (``pmsm_fcs._core.fine_currents``: each period from its
logged state with its logged duty cycles and load, the pieces between the leg edges exact
at held speed, RK4 at free speed) at ``points`` equally spaced instants a period, and
:func:`~pmsm_fcs.analysis.distortion.thd` reads that series (``fs = points / ts``): the
Riemann sum of ``i^2`` over ``points`` instants is exact for every harmonic of the
period below ``points``. Measured (FOC + SVPWM at 1000 rpm, 5 N m, carriers 4 to 33 kHz;
FCS single step): 32 points give TD up to 0.4 % low for SVPWM, 64 points are within 0.03 %
of 256 (tests/test_metrics_continuous.py checks 64 against 128 and against an independent
oversampled current).
"""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

import numpy as np

from .. import _core
from ..errors import ParameterError
from ..switching import STATES
from ..transforms import ab_to_abc
from .checks import positive_int
from .distortion import thd
from .metrics import switching_frequency
from .segments import thd_linear_phases

#: Instants per period of the replayed current (measured: see the module docstring).
DEFAULT_POINTS = 64
#: The strategies whose duty cycles are not their switching states'.
_LEGS = np.array(STATES, dtype=float)


def _plant_config(meta: dict[str, Any]) -> Any:
    """The run's plant part, rebuilt from its metadata."""
    from ..simulation.parts import PlantConfig, motor_from_dict

    kw = {f.name: meta[f.name] for f in fields(PlantConfig) if f.name in meta}
    kw["motor"] = motor_from_dict("motor", meta["motor"])
    return PlantConfig(**kw)


def _duty(r: Any) -> np.ndarray:
    """The duty cycles of each period, shape (K, 3): logged, or an FCS state's legs."""
    if r.duty is not None:
        return np.ascontiguousarray(r.duty, dtype=float)
    if r.metadata.get("modulator"):
        raise ParameterError(
            "results of a modulated run without their duty cycles (a CSV file keeps only "
            "RESULT_FIELDS) are not allowed: the current between the samples needs them; "
            "save such runs with save_npz"
        )
    return _LEGS[np.asarray(r.state, dtype=np.intp)]


def fine_currents(r: Any, t0: float, t1: float, points: int = DEFAULT_POINTS) -> np.ndarray:
    """The phase currents [A] of the periods with ``t0 <= t_k < t1`` at ``points``
    instants a period, shape (3, n points): ``i_a, i_b, i_c`` at ``t_k + j ts / points``."""
    points = positive_int("points", points)
    keep = np.flatnonzero((r.t >= t0 - 1e-12) & (r.t < t1 - 1e-12))
    if keep.size == 0:
        r.window(t0, t1)  # raises the window's own error
    k0, k1 = int(keep[0]), int(keep[-1]) + 1
    duty = _duty(r)
    cols = [r.i_d, r.i_q, r.w_m, r.theta_e, r.T_L, duty[:, 0], duty[:, 1], duty[:, 2]]
    before = tuple(float(c[k0 - 1]) for c in cols) if k0 > 0 else None
    ab = _core.fine_currents(
        _plant_config(r.metadata),
        r.ts,
        *(np.ascontiguousarray(c[k0:k1], dtype=float) for c in cols),
        points,
        before,
    ).reshape(-1, 2)
    return np.array(ab_to_abc(ab[:, 0], ab[:, 1]))


def fundamental_hz(r: Any) -> float:
    """The fundamental of a window [Hz]: ``p |mean w_m| / 2 pi``."""
    return float(r.metadata["motor"]["p"]) * abs(float(np.mean(r.w_m))) / (2.0 * math.pi)


def one_piece(r: Any) -> bool:
    """Whether every period of ``r`` is one piece of one voltage: an FCS run (no
    modulator: its duty cycles, if logged, are its states' legs) without dead time, whose
    only edges are at the samples."""
    meta = r.metadata
    return not meta.get("modulator") and not float(meta.get("dead_time") or 0.0)


def continuous_thd(
    r: Any, t0: float, t1: float, points: int = DEFAULT_POINTS, n_harmonics: int = 50
) -> dict[str, Any]:
    """:func:`~pmsm_fcs.analysis.distortion.thd` of each phase's current between the
    samples over ``t0 <= t_k < t1``, by phase name: for a :func:`one_piece` run the exact
    fit of the lines between its samples (:func:`pmsm_fcs.analysis.segments.thd_linear`,
    within 0.04 % of the replay and a few hundred times cheaper), otherwise of the replay
    at ``points`` a period (:func:`fine_currents`)."""
    w = r.window(t0, t1)
    f1 = fundamental_hz(w)
    if one_piece(r):
        phases = [getattr(w, "i_" + ph) for ph in "abc"]
        return dict(zip("abc", thd_linear_phases(phases, r.ts, f1, n_harmonics)))
    fine = fine_currents(r, t0, t1, points)
    return {ph: thd(fine[i], points / r.ts, f1, n_harmonics) for i, ph in enumerate("abc")}


def run_metrics(
    r: Any,
    t0: float,
    t1: float,
    points: int = DEFAULT_POINTS,
    phase: str = "a",
    n_harmonics: int = 50,
) -> dict[str, Any]:
    """Distortion of one phase current and the switching frequency over ``t0 <= t < t1``.

    Returns a dict: ``thd50``, ``td`` [%] of the current between the samples (the last
    whole fundamental periods of the window, :func:`fine_currents` at ``points`` a
    period); ``thd50_sampled``, ``td_sampled`` [%] of the samples at ``t_k`` alone (the
    figures the project reported before, over the same periods); ``f_sw`` [Hz], the leg
    edges of the window over ``6 T`` (the plant's count, dead time included; for results
    without it, the state transitions); ``f1`` [Hz], the fundamental (``p |mean w_m| / 2
    pi``); ``periods``, ``points``, ``fundamental`` (amplitude [A], continuous) and
    ``valid`` (both figures valid; see :func:`~pmsm_fcs.analysis.distortion.thd`).
    """
    if phase not in ("a", "b", "c"):
        raise ParameterError(f"phase = {phase!r} is not allowed: expected 'a', 'b' or 'c'")
    w = r.window(t0, t1)
    ts = r.ts
    f1 = float(r.metadata["motor"]["p"]) * abs(float(np.mean(w.w_m))) / (2.0 * math.pi)
    sampled = thd(getattr(w, "i_" + phase), 1.0 / ts, f1, n_harmonics)
    fine = fine_currents(r, t0, t1, points)["abc".index(phase)]
    cont = thd(fine, points / ts, f1, n_harmonics)
    n = len(w)
    if w.edges is not None:
        f_sw = float(np.sum(w.edges, dtype=np.int64)) / (6.0 * n * ts)
    else:
        k0 = int(np.flatnonzero(r.t >= w.t[0])[0])
        f_sw = switching_frequency(w.state, ts, initial=int(r.state[k0 - 1]) if k0 else None)
    return {
        "thd50": cont.thd50,
        "td": cont.td,
        "f_sw": f_sw,
        "thd50_sampled": sampled.thd50,
        "td_sampled": sampled.td,
        "f1": f1,
        "periods": cont.periods,
        "points": points,
        "fundamental": cont.fundamental,
        "valid": bool(cont.valid and sampled.valid),
    }


__all__ = [
    "DEFAULT_POINTS",
    "continuous_thd",
    "fine_currents",
    "fundamental_hz",
    "one_piece",
    "run_metrics",
]
