"""The regime map: FCS against FOC + SVPWM over the pulse number ``f_sw / f_1``.

Geyer and Quevedo (IEEE TPEL 30(3), 2015) report that long horizons beat space-vector
modulation at *low* switching frequency; what counts is the pulse number, the switchings
per fundamental period. This study measures where that regime starts for this drive.

- The paper's motor at held speed (:data:`SPEEDS_RPM`; the speed is not a state, so every
  point is the same operating point), ``i_q* = 4.76 A`` (5 N m), ``i_d* = 0``, started at
  that current. The paper's motor needs no high-speed variant: at 2000 rpm its voltage
  (about 157 V of the 180 V that SVPWM reaches linearly at 311 V) still holds the load,
  and the low pulse numbers come from low carriers and large ``lambda_sw``.
- FOC + SVPWM at the carriers ``P f_1`` for the pulse numbers :data:`PULSES`; the FCS
  curves (:data:`CURVES`) over the grid :data:`TS_GRID` x :data:`C_GRID` (``lambda_sw =
  c di_1``, :func:`pmsm_fcs.experiments.pareto_curves.lambda_sw`), the sample times
  scaled with the speed. The replayed current has 16 points a period for FCS (one smooth
  piece a period; measured: TD within 0.2 % of 128 points, single step at 25 and 400 us,
  sphere-5 at 50 us, IM-2 at 100 us) and 64 for PWM (:data:`POINTS`).
- Window: after :data:`SETTLE_PERIODS` fundamental periods (FOC's current loop, of
  bandwidth ``0.05 / ts = 0.05 P f_1``, has settled for 6 of its time constants there at
  P = 5, more above), :data:`WINDOW_PERIODS` whole periods; distortion of phase a's
  current between the samples (``Results.metrics``), ``f_sw`` from the leg edges. The
  cost of a run is about ``(settle + window) P ts f_sw`` periods whatever the speed, so
  the map is cheap only with short windows in fundamental periods.
- Per speed and target pulse number: each curve's TD on its front in ``P``, interpolated
  member by member; the lowest and its margin over the next (Welch interval); each FCS
  curve against FOC + SVPWM by the report's rule (claim: lower TD, sign -). The claim
  *holds below* the largest target ``P`` up to which, at every target, a long horizon
  (:data:`LONG`) is lower than FOC + SVPWM with its interval excluding 0.

References
----------
Issue 19 item 5; spec §4 (``lambda_sw``), "Distortion of the real current".
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Optional

from ..simulation import SimConfig, rpm_to_rad_s
from . import ensemble, runs
from .ensemble import Member
from .pareto_curves import CURVES as PARETO_CURVES
from .pareto_curves import lambda_sw
from .yardstick import FOC, FOC_LABEL, compare

#: Speeds [rpm] of the full and the quick map.
SPEEDS_RPM = (1000.0, 2000.0)
SPEEDS_RPM_QUICK = (2000.0,)
#: Target pulse numbers f_sw / f_1 (FOC's carriers are P f_1).
PULSES = (5.0, 7.0, 10.0, 14.0, 20.0, 30.0, 50.0, 70.0, 100.0)
PULSES_QUICK = (5.0, 10.0, 20.0, 50.0)
#: The FCS curves (keys of the Pareto study's), full and quick.
CURVES = ("single", "im2", "bnb5", "sphere5_l2", "sphere10_l2")
CURVES_QUICK = ("single", "im2", "sphere5_l2", "sphere10_l2")
#: The long horizons of the claim.
LONG = ("bnb5", "sphere5_l2", "sphere10_l2")
#: FCS sample times [s] at 1000 rpm, scaled by 1000 rpm / speed (the same ``ts f_1``, so
#: about the same pulse numbers, at every speed), and switching weights (full, quick).
TS_GRID = (25e-6, 60e-6, 150e-6, 400e-6)
C_GRID = (0.0, 0.3, 1.0)
TS_GRID_QUICK = (60e-6, 400e-6)
C_GRID_QUICK = (0.0, 0.5)
#: Fundamental periods settled before the window, and in the window (full, quick).
SETTLE_PERIODS = 4
WINDOW_PERIODS = 8
WINDOW_PERIODS_QUICK = 4
#: Instants a period of the replayed current: (FCS, FOC). FCS has no edge inside its
#: period, so its current is one smooth piece there; PWM's has up to seven.
POINTS = (16, 64)
#: q current of 5 N m on the paper's motor [A].
I_Q = 4.76


@dataclass(frozen=True)
class Point:
    """One run of the map: a controller at one speed, period and weight."""

    quick: bool
    speed_rpm: float
    curve: str
    ts: float
    c: float = 0.0

    @property
    def f1(self) -> float:
        """The fundamental [Hz] of the paper's motor (4 pole pairs) at this speed."""
        return 4.0 * self.speed_rpm / 60.0

    @property
    def window(self) -> tuple[float, float]:
        n = WINDOW_PERIODS_QUICK if self.quick else WINDOW_PERIODS
        t0 = SETTLE_PERIODS / self.f1
        return t0, t0 + n / self.f1


def config(point: Point) -> SimConfig:
    """The run of one point (module docstring)."""
    from .. import _core

    motor = _core.MotorParams.paper()
    common: dict[str, Any] = dict(
        ts=point.ts,
        speed_loop="none",
        held_speed=True,
        w_m0=rpm_to_rad_s(point.speed_rpm),
        i_q_ref=I_Q,
        i_q0=I_Q,
        t_end=point.window[1] + 0.5 * point.ts,
    )
    if point.curve == FOC:
        return SimConfig(motor, strategy="foc", modulator="svpwm", **common)
    cv = next(c for c in PARETO_CURVES if c.key == point.curve)
    extra = {"cost": cv.norm} if cv.norm != "l1" else {}
    return SimConfig(
        motor,
        strategy=cv.strategy,
        horizon=cv.horizon,
        lambda_sw=lambda_sw(motor, point.ts, point.c),
        **extra,
        **common,
    )


def measure(point: Point, index: int, run: Any) -> dict[str, Any]:
    """One member: f_sw, the pulse number and the distortion of phase a in the window
    (:func:`pmsm_fcs.analysis.continuous.run_metrics`, :data:`POINTS` a period)."""
    from ..analysis.continuous import run_metrics

    t0, t1 = point.window
    m = run_metrics(run, t0, t1, points=POINTS[point.curve == FOC])
    return {
        "curve": point.curve,
        "speed_rpm": point.speed_rpm,
        "ts": point.ts,
        "c": point.c,
        "f_sw": m["f_sw"],
        "f_sw_hz": m["f_sw"] / point.f1,
        "thd50": m["thd50"],
        "td": m["td"],
        "thd50_sampled": m["thd50_sampled"],
        "td_sampled": m["td_sampled"],
        "holds": bool(m["valid"]),
        "periods": len(run),
    }


def combine(point: Point, per: list[dict[str, Any]]) -> dict[str, Any]:
    """The ensemble entry of a point (``f_sw_hz`` holds the pulse number, the x of the
    fronts)."""
    out, stats = ensemble.combine(per)
    out["pulse_number"] = out["f_sw_hz"]
    out["periods"] = sum(p["periods"] for p in per)
    out["stats"] = stats
    out["n"] = len(per)
    return out


def points(quick: bool) -> list[Point]:
    """Every run of the map."""
    speeds = SPEEDS_RPM_QUICK if quick else SPEEDS_RPM
    pulses = PULSES_QUICK if quick else PULSES
    grid_ts, grid_c = (TS_GRID_QUICK, C_GRID_QUICK) if quick else (TS_GRID, C_GRID)
    out = []
    for n in speeds:
        f1 = 4.0 * n / 60.0
        out += [Point(quick, n, FOC, 1.0 / (p * f1)) for p in pulses]
        out += [
            Point(quick, n, k, ts * 1000.0 / n, c)
            for k in (CURVES_QUICK if quick else CURVES)
            for ts in grid_ts
            for c in grid_c
        ]
    return out


def needs(quick: bool, engine: str, members: tuple[Member, ...], seed: int) -> list[runs.Need]:
    """The map's ensembles."""
    out = []
    for p in points(quick):
        cfg = config(p)
        measured = (p.window[1] - p.window[0]) / (p.window[1] + 0.5 * p.ts)
        label = f"{p.curve} {p.speed_rpm:g}rpm ts={p.ts * 1e6:.4g}us c={p.c:g}"
        out.append(
            runs.Need(
                "regime", label, tuple(m.apply(cfg) for m in members), measure, combine, p, measured
            )
        )
    return out


def _holds_below(rows: Sequence[dict[str, Any]]) -> Optional[float]:
    """The largest target P up to which a long horizon beats FOC at every target (None if
    not at the lowest)."""
    last = None
    for r in sorted(rows, key=lambda r: r["pulse_number"]):
        td = r["td"]["values"]
        if not any(td.get(k, {}) and td[k].get("verdict") == "reproduces" for k in LONG):
            break
        last = r["pulse_number"]
    return last


def summarise(entries: Sequence[dict[str, Any]], quick: bool) -> dict[str, Any]:
    """``results.json``'s ``regime``: per speed and target pulse number, each curve's TD and
    THD50 with intervals, the lowest and by how much, the verdicts against FOC + SVPWM,
    and from which pulse number down the long horizons win."""
    speeds = SPEEDS_RPM_QUICK if quick else SPEEDS_RPM
    pulses = PULSES_QUICK if quick else PULSES
    per_speed = []
    for n in speeds:
        here = [e for e in entries if e["speed_rpm"] == n]
        curves: dict[str, list[dict[str, Any]]] = {}
        for e in here:
            if e["curve"] != FOC:
                curves.setdefault(e["curve"], []).append(e)
        foc = {round(e["f_sw_hz"] or 0.0, 1): e for e in here if e["curve"] == FOC}
        rows = []
        for p in pulses:
            base = min(foc.values(), key=lambda e: abs((e["f_sw_hz"] or 0.0) - p))
            x = base["f_sw_hz"]
            if x is None:
                continue
            rows.append({"pulse_number": x, "target": p, **compare(curves, base, x)})
        per_speed.append(
            {
                "speed_rpm": n,
                "f1_hz": 4.0 * n / 60.0,
                "rows": rows,
                "long_wins_up_to_pulse_number": _holds_below(rows),
            }
        )
    labels = {c.key: c.label for c in PARETO_CURVES if c.key in (CURVES_QUICK if quick else CURVES)}
    return {
        "quick": quick,
        "claim": "X has lower TD (continuous) than FOC + SVPWM at equal pulse number",
        "long": list(LONG),
        "pulses": list(pulses),
        "speeds_rpm": list(speeds),
        "grid": {
            "ts": list(TS_GRID_QUICK if quick else TS_GRID),
            "c": list(C_GRID_QUICK if quick else C_GRID),
        },
        "window_periods": WINDOW_PERIODS_QUICK if quick else WINDOW_PERIODS,
        "settle_periods": SETTLE_PERIODS,
        "labels": dict(labels, **{FOC: FOC_LABEL}),
        "points": list(entries),
        "speeds": per_speed,
    }


__all__ = [
    "CURVES",
    "LONG",
    "PULSES",
    "SPEEDS_RPM",
    "Point",
    "config",
    "measure",
    "needs",
    "points",
    "summarise",
]
