"""The field's yardstick: the FCS fronts against FOC + SVPWM at equal switching frequency.

A drive engineer's first question is whether any FCS controller beats field-oriented
control with space-vector PWM switching as often. This section answers it at the
operating point of the Pareto study (1000 rpm, 5 N m, closed speed loop, the ``pareto``
scenario) with the distortion of the real current (the plant's current between the
samples, :mod:`pmsm_fcs.analysis.continuous`): the samples alone overstate FCS's ripple
and see almost none of centre-aligned PWM's (issue 19).

- FOC + SVPWM (``strategy="foc"``, ``modulator="svpwm"``, the core's default current-loop
  bandwidth ``0.05 / ts``) at carriers :data:`CARRIERS_HZ`; the carrier period is the
  control period. Its ``f_sw`` is measured from the plant's leg edges.
- The FCS fronts are the Pareto study's runs (:data:`FCS_CURVES`, swept by ``lambda_sw``
  over its grid of sample times), read, not run again: their entries carry
  ``thd50_continuous`` and ``td_continuous``.
- At each FOC carrier, each FCS front's THD50 and TD are interpolated at FOC's measured
  ``f_sw`` member by member (:func:`members_at`), and judged by the report's rule
  (:func:`pmsm_fcs.analysis.verdicts.verdict`) on the claim "X has lower distortion than
  FOC + SVPWM at equal f_sw" (sign -): *reproduces* = the FCS curve is lower, *does not
  reproduce* = higher, *not resolved* = the Welch interval contains 0.

References
----------
Issue 19 items 3-4; Geyer and Quevedo, IEEE TPEL 30(3), 2015 (long horizons against SVM).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Optional

import numpy as np

from ..analysis import statistics
from ..analysis.pareto import front
from ..analysis.verdicts import verdict
from ..simulation import rad_s_to_rpm, rpm_to_rad_s
from . import ensemble, records, runs, scenarios
from . import settings as _settings
from .ensemble import Member
from .pareto_curves import CURVES, HOLD_RPM
from .pareto_tables import _members_at

#: The FCS curves of the Pareto study set beside FOC + SVPWM.
FCS_CURVES = ("single", "im2", "bnb5", "sphere5_l2", "sphere10_l2")
#: FOC's key and label.
FOC = "foc_svpwm"
FOC_LABEL = "FOC + SVPWM"
#: Carrier frequencies [Hz] of the full and the quick run.
CARRIERS_HZ = (1.5e3, 2e3, 3e3, 4e3, 5e3, 6.5e3, 8e3, 10e3, 12e3, 15e3)
CARRIERS_HZ_QUICK = (1.5e3, 4e3, 8e3, 15e3)
#: The measures compared (the continuous figures).
MEASURES = ("thd50", "td")
#: The claim judged at each frequency: FCS lower than FOC + SVPWM (the sign of the change).
CLAIM_SIGN = -1.0
SCENARIO = "pareto"


def foc_config(quick: bool, carrier_hz: float, speed_rpm: Optional[float] = None) -> Any:
    """The FOC + SVPWM run of the ``pareto`` scenario at one carrier."""
    from .. import _core

    s = scenarios.get(SCENARIO, quick)
    motor = _core.MotorParams.paper()
    return s.config(
        motor,
        strategy="foc",
        modulator="svpwm",
        ts=1.0 / carrier_hz,
        w_m0=rpm_to_rad_s(s.speed_rpm_at(0.0)),
        i_q0=s.load_at(0.0) / (1.5 * motor.p * motor.psi_f),
    )


def edge_f_sw(w: Any) -> Optional[float]:
    """Leg edges of a window over ``6 T`` [Hz] (the plant's count, spec "Distortion of the
    real current")."""
    if w.edges is None or len(w) == 0:
        return None
    return float(np.sum(w.edges, dtype=np.int64)) / (6.0 * len(w) * w.ts)


def window_distortion(w: Any, load: float, pole_pairs: int) -> dict[str, Any]:
    """THD50 and TD [%] of the window's current between the samples (mean of the phases)
    and of its samples, ``f_sw`` from the edges and whether the THD is valid."""
    m = records.window_metrics(w, load, pole_pairs, spreads=False)
    return {
        "f_sw_hz": edge_f_sw(w),
        "thd50": records.mean_abc(m["thd50_continuous"]),
        "td": records.mean_abc(m["td_continuous"]),
        "thd50_sampled": records.mean_abc(m["thd50"]),
        "td_sampled": records.mean_abc(m["td"]),
        "valid": all(m["thd_valid"].values()),
        "reason": m["thd_reason"]["a"],
    }


def measure(arg: tuple[bool, float], index: int, run: Any) -> dict[str, Any]:
    """One member of an FOC + SVPWM run (``arg = (quick, carrier)``): f_sw, distortion,
    and whether it holds the operating point (as the Pareto study's points)."""
    quick, carrier_hz = arg
    s = scenarios.get(SCENARIO, quick)
    w_ = next(x for x in s.windows if x.name == "load")
    w = run.window(w_.t0, w_.t1)
    dev = float(np.mean(rad_s_to_rpm(w.w_m))) - s.speed_rpm_at(w_.t0)
    out = {
        "curve": FOC,
        "carrier_hz": carrier_hz,
        "speed_mean_dev_rpm": dev,
        "periods": len(run),
        "holds": False,
    }
    d = window_distortion(w, s.load_at(w_.t0), int(run.metadata["motor"]["p"]))
    out.update(d)
    out["holds"] = abs(dev) <= HOLD_RPM and d["valid"]
    if not out["holds"]:
        out["reason"] = d["reason"] or f"mean speed {dev:+.0f} rpm off the reference"
    return out


def combine(arg: tuple[bool, float], per: list[dict[str, Any]]) -> dict[str, Any]:
    """The ensemble entry of one carrier."""
    out, stats = ensemble.combine(per)
    out["periods"] = sum(p["periods"] for p in per)
    out["stats"] = stats
    out["n"] = len(per)
    return out


def needs(quick: bool, engine: str, members: tuple[Member, ...], seed: int) -> list[runs.Need]:
    """The FOC + SVPWM ensembles (the FCS runs are the Pareto study's)."""
    out = []
    measured = runs.measured_fraction(scenarios.get(SCENARIO, quick))
    for fc in CARRIERS_HZ_QUICK if quick else CARRIERS_HZ:
        configs = tuple(m.apply(foc_config(quick, fc)) for m in members)
        out.append(
            runs.Need(
                "yardstick", f"foc {fc:g} Hz", configs, measure, combine, (quick, fc), measured
            )
        )
    return out


def members_at(points: Sequence[dict[str, Any]], m: str, x: float) -> Optional[dict[str, Any]]:
    """Statistics of one curve's members' ``m`` at ``x`` (``f_sw_hz``) along its front
    (:func:`pmsm_fcs.experiments.pareto_tables._members_at`); None outside the front."""
    fr = front([(p["f_sw_hz"], p[m]) for p in points if p["holds"] and p[m] is not None])
    key = points[0]["curve"] if points else ""
    return _members_at(points, key, m, fr, x)


def compare(
    curves: dict[str, list[dict[str, Any]]], base: dict[str, Any], x: float
) -> dict[str, Any]:
    """At ``x``: per measure, each curve's value, interval and verdict against ``base`` (an
    ensemble entry with ``stats``), the lowest of all and its margin over the next."""
    out: dict[str, Any] = {}
    for m in MEASURES:
        b = (base.get("stats") or {}).get(m) if base["holds"] else None
        row: dict[str, Any] = {FOC: _brief(b)}
        for key, pts in curves.items():
            st = members_at(pts, m, x)
            v = verdict(st, b, CLAIM_SIGN)
            d = v["diff"]
            row[key] = dict(
                _brief(st) or {"mean": None, "ci95": None},
                verdict=v["verdict"],
                reason=v["reason"],
                diff=None if d is None else d["diff"],
                diff_ci95=None if d is None else d["ci95"],
            )
        have = {k: r["mean"] for k, r in row.items() if r and r.get("mean") is not None}
        ranked = sorted(have, key=lambda k: have[k])
        best: dict[str, Any] = {"best": ranked[0] if ranked else None}
        if len(ranked) >= 2:
            st0 = _stats_of(curves, base, ranked[0], m, x)
            st1 = _stats_of(curves, base, ranked[1], m, x)
            d = statistics.difference(st1, st0) if st0 and st1 else None
            best.update(
                second=ranked[1],
                margin=have[ranked[1]] - have[ranked[0]],
                margin_ci95=None if d is None else d["ci95"],
            )
        out[m] = {"values": row, **best}
    return out


def _stats_of(
    curves: dict[str, list[dict[str, Any]]], base: dict[str, Any], key: str, m: str, x: float
) -> Optional[dict[str, Any]]:
    if key == FOC:
        return (base.get("stats") or {}).get(m)
    return members_at(curves[key], m, x)


def _brief(st: Optional[dict[str, Any]]) -> Optional[dict[str, Any]]:
    if st is None or st.get("mean") is None:
        return None
    return {"mean": st["mean"], "ci95": st.get("ci95"), "n": st.get("n")}


def fcs_points(pareto_summary: dict[str, Any]) -> dict[str, list[dict[str, Any]]]:
    """The Pareto study's points of :data:`FCS_CURVES`, their continuous figures as
    ``thd50``/``td`` (with their member statistics)."""
    out: dict[str, list[dict[str, Any]]] = {}
    for p in pareto_summary["points"]:
        if p["curve"] not in FCS_CURVES:
            continue
        st = p.get("stats") or {}
        q = {
            "curve": p["curve"],
            "f_sw_hz": p["f_sw_hz"],
            "holds": p["holds"],
            "thd50": p.get("thd50_continuous") if p["holds"] else None,
            "td": p.get("td_continuous") if p["holds"] else None,
            "ts": p["ts"],
            "c": p["c"],
            "n": p.get("n"),
            "stats": {"thd50": st.get("thd50_continuous"), "td": st.get("td_continuous")},
        }
        out.setdefault(p["curve"], []).append(q)
    return {k: out[k] for k in FCS_CURVES if k in out}


def summarise(
    entries: Sequence[dict[str, Any]], quick: bool, pareto_summary: dict[str, Any]
) -> dict[str, Any]:
    """``results.json``'s ``yardstick``: the FOC points, the FCS fronts (continuous) and,
    per carrier, the comparison at FOC's measured f_sw (:func:`compare`)."""
    curves = fcs_points(pareto_summary)
    rows = []
    for e in entries:
        if e["f_sw_hz"] is None:
            continue
        rows.append(
            {
                "carrier_hz": e["carrier_hz"],
                "f_sw_hz": e["f_sw_hz"],
                **compare(curves, e, e["f_sw_hz"]),
            }
        )
    labels = {c.key: c.label for c in CURVES if c.key in curves}
    return {
        "quick": quick,
        "claim": "X has lower distortion (continuous) than FOC + SVPWM at equal f_sw",
        "operating_point": {"speed_rpm": 1000.0, "load_nm": 5.0, "scenario": SCENARIO},
        "carriers_hz": list(CARRIERS_HZ_QUICK if quick else CARRIERS_HZ),
        "curves": list(curves),
        "labels": dict(labels, **{FOC: FOC_LABEL}),
        "foc": list(entries),
        "fronts": {
            m: {
                k: [
                    list(p)
                    for p in front(
                        [(q["f_sw_hz"], q[m]) for q in pts if q["holds"] and q[m] is not None]
                    )
                ]
                for k, pts in curves.items()
            }
            for m in MEASURES
        },
        "points": curves,
        "equal_fsw": rows,
        "settings": _settings.settings(
            foc_config(quick, 4e3), (Member(0, 0.0, None),), ensemble.DEFAULT_SEED
        ),
    }


__all__ = [
    "CARRIERS_HZ",
    "CARRIERS_HZ_QUICK",
    "FCS_CURVES",
    "FOC",
    "combine",
    "compare",
    "fcs_points",
    "foc_config",
    "measure",
    "members_at",
    "needs",
    "summarise",
    "window_distortion",
]
