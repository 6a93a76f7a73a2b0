"""THD against switching frequency: who is best at equal average device switching frequency.

The paper compares its controllers at equal sample time, where they do not switch equally
often (section 1 of the report). A fair comparison holds the switching frequency equal:
every strategy (one curve each) is run over a grid of sample times ``Ts`` and switching-effort
weights ``lambda_sw`` (spec §4), each run gives a point (``f_sw``, THD), and the curves are
compared along their Pareto fronts at common ``f_sw``.

- Operating point: 1000 rpm, 5 N m (the report's section 1), closed speed loop: the
  ``pareto`` scenario, which starts at that operating point and measures in a window as
  long as ``steady``'s load window after 0.06 s of settling
  (:data:`~pmsm_fcs.experiments.scenarios.PARETO_SETTLE_S` says why that suffices).
- ``lambda_sw = c * di_1`` with ``di_1 = (2/3) Vdc Ts / min(Ld, Lq)``, the largest current
  change one active vector makes in one period: the penalty of a leg transition is then the
  same fraction of the ripple at every ``Ts``, so one grid of ``c`` serves all sample times
  (a fixed ``lambda_sw`` in amperes would freeze a single-step controller at small ``Ts``,
  where no switch buys back more than ``di_1``).
- A point counts only if the drive holds its operating point: the mean speed within
  :data:`HOLD_RPM` of the reference and a valid THD on every phase. A too large weight
  makes a short-horizon controller stop switching when the one-step gain of a switch is
  below its price; those points are listed as lost. The ESO curve uses the bandwidth gains:
  with the paper's observer gains the speed is still recovering from the load step in the
  window.
- Long horizons at the squared cost: the curves with ``norm = "l2"`` use the squared
  current error (``cost="l2"``, spec §4; Geyer and Quevedo 2014), single-step and sphere
  decoding at N = 5 and 10 (warm-started in the closed loop); they are compared with the
  l2 single-step curve at equal ``f_sw`` (:func:`long_horizon`), apart from the l1 table,
  which keeps the curves of the paper's cost. Sphere decoding stops at its node budget
  (``_core.DEFAULT_NODE_BUDGET`` evaluations): ``budget_hit_fraction`` of a point is the
  share of the window's decisions at the budget (then the best sequence found is applied,
  which may not be the optimum).
- Front: the points no other point of the curve beats in both ``f_sw`` and THD; a curve's
  THD at a given ``f_sw`` is interpolated linearly in ``f_sw`` between neighbouring front
  points (never extrapolated).

The grid is :mod:`pmsm_fcs.experiments.pareto_curves`, the fronts and tables
:mod:`pmsm_fcs.experiments.pareto_tables`; this module runs the points.

References
----------
spec §4 (``lambda_sw``), §8 (THD, ``f_sw``); the question "who is best at equal switching
frequency"; paper Table 2 (the equal-``Ts`` comparison this replaces).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from .. import sweep
from ..analysis import metrics
from ..analysis.pareto import at, front
from ..simulation import rad_s_to_rpm, rpm_to_rad_s
from . import ensemble, records, runs, scenarios
from . import settings as _settings
from .ensemble import Member
from .pareto_curves import (
    C_GRID,
    C_GRID_QUICK,
    CURVES,
    HOLD_RPM,
    L1_KEYS,
    L2_BASE,
    L2_KEYS,
    MEASURES,
    TARGETS_HZ,
    TS_GRID,
    TS_GRID_QUICK,
    Curve,
    lambda_sw,
)
from .pareto_tables import long_horizon, summarise

#: The scenario of the study (its ``load`` window).
SCENARIO = "pareto"


@dataclass(frozen=True)
class Point:
    """One run of the sweep: a curve at one sample time and one switching weight."""

    curve: Curve
    ts: float
    c: float
    quick: bool
    engine: str = "auto"
    members: tuple[Member, ...] = (Member(0, 0.0, None),)
    seed: int = ensemble.DEFAULT_SEED


def run_point(point: Point) -> dict[str, Any]:
    """Simulate one point once per ensemble member; the ensemble means (a point holds when
    every member holds), ``stats`` and ``n`` (a sweep task)."""
    return runs.run_need(need(point))


def need(point: Point) -> runs.Need:
    """The ensemble of one point (:mod:`pmsm_fcs.experiments.runs`)."""
    base = _config(point)
    label = f"{point.curve.key} ts={point.ts * 1e6:g}us c={point.c:g}"
    configs = tuple(m.apply(base) for m in point.members)
    measured = runs.measured_fraction(scenarios.get(SCENARIO, point.quick))
    return runs.Need("pareto", label, configs, measure, combine, point, measured)


def combine(point: Point, per: list[dict[str, Any]]) -> dict[str, Any]:
    """The ensemble entry of a point from its members' :func:`measure`."""
    out, stats = ensemble.combine(per)
    if not out["holds"]:
        out["thd50"] = out["td"] = None
        failed = [p["reason"] for p in per if p["reason"]]
        out["reason"] = failed[0] if failed else out["reason"]
    out["periods"] = sum(p["periods"] for p in per)
    out["stats"] = stats
    out["n"] = len(per)
    out["settings"] = _settings.settings(_config(point), point.members, point.seed)
    return out


def _config(point: Point) -> Any:
    from .. import _core

    s = scenarios.get(SCENARIO, point.quick)
    motor = _core.MotorParams.paper()
    cv = point.curve
    load = s.load_at(0.0)
    # The l1 curves' configuration is left as before (their recorded settings unchanged).
    extra = {"cost": cv.norm} if cv.norm != "l1" else {}
    return s.config(
        motor,
        strategy=cv.strategy,
        horizon=cv.horizon,
        speed_loop=cv.speed_loop,
        eso=cv.eso,
        ts=point.ts,
        lambda_sw=lambda_sw(motor, point.ts, point.c),
        # Started at the operating point: the speed of the reference, the q current of
        # the load (torque = 1.5 p psi_f iq, spec §7).
        w_m0=rpm_to_rad_s(s.speed_rpm_at(0.0)),
        i_q0=load / (1.5 * motor.p * motor.psi_f),
        **extra,
    )


def measure(point: Point, index: int, run: Any) -> dict[str, Any]:
    """One member's entry: f_sw, THD and whether it holds the operating point (member 0
    also the sub-window scatter)."""
    from .. import _core

    s = scenarios.get(SCENARIO, point.quick)
    w = next(x for x in s.windows if x.name == "load")
    motor = _core.MotorParams.paper()
    cv = point.curve
    lam = lambda_sw(motor, point.ts, point.c)
    spreads = index == 0
    r = run.window(w.t0, w.t1)
    ref_rpm = s.speed_rpm_at(w.t0)
    dev = float(np.mean(rad_s_to_rpm(r.w_m))) - ref_rpm
    out: dict[str, Any] = {
        "curve": cv.key,
        "ts": point.ts,
        "c": point.c,
        "lambda_sw": lam,
        "f_sw_hz": records.num(metrics.switching_frequency(r.state, r.ts)),
        "speed_mean_dev_rpm": dev,
        "evaluations_mean": float(np.mean(r.evaluations)),
        "thd50": None,
        "td": None,
        "holds": False,
        "reason": "",
        "periods": len(run),
    }
    if cv.strategy == "sphere":
        # A decision at the budget has no room for one more node of 8 evaluations.
        budget = _core.DEFAULT_NODE_BUDGET
        out["budget_hit_fraction"] = float(np.mean(r.evaluations > budget - 8))
    if abs(dev) > HOLD_RPM:
        out["reason"] = f"mean speed {dev:+.0f} rpm off the reference"
        return out
    m = records.window_metrics(r, s.load_at(w.t0), motor.p, spreads=False)
    if not all(m["thd_valid"].values()):
        out["reason"] = "THD not valid: " + m["thd_reason"]["a"]
        return out
    sub = records.spread(r.i_a, 1.0 / r.ts, m["f1_hz"]) if spreads else None
    out.update(
        thd50=records.mean_abc(m["thd50"]),
        td=records.mean_abc(m["td"]),
        # The current between the samples (the yardstick against FOC + SVPWM reads these).
        thd50_continuous=records.mean_abc(m["thd50_continuous"]),
        td_continuous=records.mean_abc(m["td_continuous"]),
        holds=True,
        i_q_rms_error_a=m["i_q_rms_error_a"],
        torque_ripple_std_nm=m["torque_ripple_std_nm"],
        # Scatter over disjoint sub-windows (phase a; of member 0, the others' would not be
        # used), relative: the resolution of a comparison.
        scatter={k: _rel_std(sub[k]) if sub else None for k in MEASURES},
    )
    return out


def _rel_std(spread: dict[str, Any]) -> Optional[float]:
    if spread["std"] is None or not spread["mean"]:
        return None
    return float(spread["std"] / spread["mean"])


def points(
    quick: bool,
    engine: str,
    members: tuple[Member, ...] = (Member(0, 0.0, None),),
    seed: int = ensemble.DEFAULT_SEED,
) -> list[Point]:
    """Every curve this build has, over the (quick) grid of Ts and c."""
    grid_ts, grid_c = (TS_GRID_QUICK, C_GRID_QUICK) if quick else (TS_GRID, C_GRID)

    def ts_of(cv: Curve) -> tuple[float, ...]:
        return cv.quick_ts if quick and cv.quick_ts is not None else grid_ts

    return [
        Point(cv, ts, c, quick, engine, members, seed)
        for cv in CURVES
        for ts in ts_of(cv)
        for c in grid_c
    ]


def needs(quick: bool, engine: str, members: tuple[Member, ...], seed: int) -> list[runs.Need]:
    """The study's ensembles (:mod:`pmsm_fcs.experiments.runs`)."""
    return [need(p) for p in points(quick, engine, members, seed)]


def tasks(
    quick: bool,
    engine: str,
    members: tuple[Member, ...] = (Member(0, 0.0, None),),
    seed: int = ensemble.DEFAULT_SEED,
) -> list[sweep.Task]:
    """The sweep: one task per point (:func:`run_point`)."""
    t_end = scenarios.get(SCENARIO, quick).t_end
    return [
        sweep.Task(
            run_point,
            p,
            cost=t_end / p.ts * p.curve.cost * len(members),
            label=f"pareto {p.curve.key} ts={p.ts * 1e6:g}us c={p.c:g}",
        )
        for p in points(quick, engine, members, seed)
    ]


__all__ = [
    "CURVES",
    "C_GRID",
    "HOLD_RPM",
    "L1_KEYS",
    "L2_BASE",
    "L2_KEYS",
    "SCENARIO",
    "TARGETS_HZ",
    "TS_GRID",
    "Curve",
    "Point",
    "at",
    "combine",
    "front",
    "lambda_sw",
    "long_horizon",
    "measure",
    "need",
    "needs",
    "points",
    "run_point",
    "summarise",
    "tasks",
]
