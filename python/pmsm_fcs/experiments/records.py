"""The JSON records of one closed-loop run: steady-window and load-step metrics (spec §8).

:func:`window_metrics` and :func:`event_metrics` turn a :class:`~pmsm_fcs.simulation.Results`
window into a JSON-able dict (NaN and inf become ``None``); :func:`scenario_records` makes
one record per steady window and per load event of a :class:`~pmsm_fcs.scenarios.Scenario`.
The keys are documented in :data:`pmsm_fcs.report.paper.JSON_DOC`. Shared by ``pmsm-fcs
reproduce`` and the sweeps of :mod:`pmsm_fcs.experiments.pareto` and
:mod:`pmsm_fcs.experiments.robustness`, so a
number means the same everywhere in the report.

References
----------
spec §8; paper Tables 2-4 (THD), Fig. 5 and 8 (e_max, t_c).
"""

from __future__ import annotations

import math
from typing import Any, Optional

import numpy as np

from .. import simulation as sim
from ..analysis import metrics
from ..analysis.continuous import continuous_thd
from ..analysis.distortion import thd_phases
from ..simulation.current import MODULATED_STRATEGIES
from .scenarios import SPEED_BAND_RPM, TORQUE_BAND_FRACTION, Scenario

#: Disjoint sub-windows over which the THD's scatter is reported.
N_SUBWINDOWS = 4
PHASES = ("a", "b", "c")


def num(x: Any) -> Optional[float]:
    """A finite float, or None (JSON null) for NaN / inf / missing."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def spread(x: np.ndarray, fs: float, f1: float) -> dict[str, Any]:
    """THD over disjoint sub-windows: per window values and their min, max, mean, std."""
    s = metrics.thd_spread(x, fs, f1, n_windows=N_SUBWINDOWS)
    return {
        key: dict(
            values=[num(v) for v in getattr(s, key)],
            periods=int(s.periods),
            window_s=float(s.window_s),
            **{k: num(v) for k, v in s.stats[key].items()},
        )
        for key in ("thd50", "td")
    }


def switching_frequency(r: sim.Results) -> Optional[float]:
    """``f_sw`` [Hz] of a window (spec §8): for a modulated controller (``foc``,
    ``deadbeat``, ``modulation_limit``), whose state code does not say how often its legs
    switch inside a period, the plant's leg edges over ``6 T``
    (:meth:`~pmsm_fcs.simulation.Results.metrics`' ``f_sw``); for FCS, the state
    transitions over ``6 T`` (the figure the paper's tables use)."""
    if r.metadata.get("strategy") in MODULATED_STRATEGIES and r.edges is not None:
        return num(float(np.sum(r.edges, dtype=np.int64)) / (6.0 * len(r) * r.ts))
    return num(metrics.switching_frequency(r.state, r.ts))


def window_metrics(
    r: sim.Results, load: float, pole_pairs: int, spreads: bool = True
) -> dict[str, Any]:
    """Steady-state metrics of one window (spec §8).

    ``spreads=False`` leaves the sub-window spreads out (``None``): an ensemble keeps them
    of member 0 only, so the other members need not compute them.

    The THD's fundamental is the mean electrical frequency in the window: equal to the
    reference's in steady state, and still the right one where a slow speed loop has not
    yet brought the speed back (the reference's frequency would smear the fundamental).
    """
    fs = 1.0 / r.ts
    f1 = pole_pairs * abs(float(np.mean(r.w_m))) / (2.0 * math.pi)
    # One fit for the three phases (they share the DTFT table and the normal matrix).
    thd = dict(zip(PHASES, thd_phases([getattr(r, "i_" + ph) for ph in PHASES], fs, f1)))
    cont = continuous_thd(r, float(r.t[0]), float(r.t[-1]) + 0.5 * r.ts)
    sub = {ph: spread(getattr(r, "i_" + ph), fs, f1) for ph in PHASES} if spreads else None
    speed = metrics.ripple(sim.rad_s_to_rpm(r.w_m), reference=sim.rad_s_to_rpm(r.w_ref))
    torque = metrics.ripple(r.T_e, reference=load)
    return {
        "thd50": {ph: num(thd[ph].thd50) for ph in PHASES},
        "td": {ph: num(thd[ph].td) for ph in PHASES},
        "thd50_continuous": {ph: num(cont[ph].thd50) for ph in PHASES},
        "td_continuous": {ph: num(cont[ph].td) for ph in PHASES},
        "f_sw_hz": switching_frequency(r),
        "speed_ripple_pp_rpm": num(speed["pp"]),
        "torque_ripple_std_nm": num(torque["std"]),
        "e_max_rpm": None,
        "t_c_s": None,
        "f1_hz": f1,
        "thd_valid": {ph: bool(thd[ph].valid) for ph in PHASES},
        "thd_reason": {ph: thd[ph].reason for ph in PHASES},
        "fundamental_a": {ph: num(thd[ph].fundamental) for ph in PHASES},
        "thd_periods": int(thd["a"].periods),
        "thd_window_s": num(thd["a"].window_s),
        "thd50_spread": None if sub is None else {ph: sub[ph]["thd50"] for ph in PHASES},
        "td_spread": None if sub is None else {ph: sub[ph]["td"] for ph in PHASES},
        "speed_max_dev_rpm": num(speed["max_dev"]),
        "speed_mean_dev_rpm": num(speed["mean_dev"]),
        "torque_max_dev_nm": num(torque["max_dev"]),
        "torque_ripple_pp_nm": num(torque["pp"]),
        "i_d_rms_error_a": num(metrics.rms_error(r.i_d, r.i_d_ref)),
        "i_q_rms_error_a": num(metrics.rms_error(r.i_q, r.i_q_ref)),
        "evaluations_mean": float(np.mean(r.evaluations)),
        "limited_fraction": float(np.mean(r.limited)),
    }


def event_metrics(r: sim.Results, t_step: float, before: float, after: float,
                  k_t: float) -> dict[str, Any]:  # fmt: skip
    """Load-step metrics: speed dip e_max [rpm], recovery t_c [s], torque-command recovery.

    The torque's recovery is taken on the command ``k_t iq*`` of the speed loop: the
    measured torque carries the switching ripple (std about 0.2 to 0.4 N m at 30 us), more
    than any sensible band.
    """
    rpm, ref = sim.rad_s_to_rpm(r.w_m), sim.rad_s_to_rpm(r.w_ref)
    speed = metrics.step_response(r.t, rpm, ref, t_step, SPEED_BAND_RPM)
    band = TORQUE_BAND_FRACTION * abs(after - before)
    torque = metrics.step_response(r.t, k_t * r.i_q_ref, after, t_step, band)
    return {
        "thd50": None,
        "td": None,
        "thd50_continuous": None,
        "td_continuous": None,
        "f_sw_hz": switching_frequency(r),
        "speed_ripple_pp_rpm": None,
        "torque_ripple_std_nm": None,
        "e_max_rpm": num(speed["e_max"]),
        "t_c_s": num(speed["t_c"]),
        "speed_band_rpm": SPEED_BAND_RPM,
        "speed_settled": bool(speed["settled"]),
        "t_c_torque_s": num(torque["t_c"]),
        "torque_band_fraction": TORQUE_BAND_FRACTION,
        "load_before_nm": before,
        "evaluations_mean": float(np.mean(r.evaluations)),
        "limited_fraction": float(np.mean(r.limited)),
    }


def mean_abc(d: Optional[dict]) -> Optional[float]:
    """Mean over the phases a, b, c of a ``{a, b, c}`` dict, skipping ``None``; None if empty."""
    vals = [] if d is None else [d[ph] for ph in PHASES if d[ph] is not None]
    return float(np.mean(vals)) if vals else None


def scenario_records(
    scenario: Scenario, r: sim.Results, base: dict[str, Any], spreads: bool = True
) -> list[dict]:
    """One record per steady window and per load event of ``scenario`` in the run ``r``.

    Each record is ``base`` plus ``window``, ``load_nm``, ``t0``, ``t1`` and ``metrics``;
    ``spreads`` as in :func:`window_metrics`.
    """
    motor = r.metadata["motor"]
    out = []
    for w in scenario.windows:
        load = scenario.load_at(w.t0)
        m = window_metrics(r.window(w.t0, w.t1), load, motor["p"], spreads)
        out.append(dict(base, window=w.name, load_nm=load, t0=w.t0, t1=w.t1, metrics=m))
    k_t = 1.5 * motor["p"] * motor["psi_f"]
    for e in scenario.events:
        before, after = scenario.load_at(e.t_step - r.ts), scenario.load_at(e.t_step)
        # From one sample before the step, so that the span contains t_step itself.
        m = event_metrics(r.window(e.t_step - r.ts, e.t_end), e.t_step, before, after, k_t)
        out.append(dict(base, window=e.name, load_nm=after, t0=e.t_step, t1=e.t_end, metrics=m))
    return out


__all__ = [
    "N_SUBWINDOWS",
    "PHASES",
    "event_metrics",
    "mean_abc",
    "num",
    "scenario_records",
    "spread",
    "window_metrics",
]
