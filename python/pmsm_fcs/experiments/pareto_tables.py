"""The comparison of the THD-against-switching-frequency study: Pareto fronts per curve, the
equal-``f_sw`` table of the paper's cost with its winners and ties, and the long horizons
at the squared cost against single step (:func:`long_horizon`), from the study's points
(:mod:`pmsm_fcs.experiments.pareto`).

A curve's front is its points that no other point of the curve beats in both ``f_sw`` and
THD; its THD at a given ``f_sw`` is interpolated linearly between neighbouring front points
(never extrapolated). With ensembles, two curves tie where the 95 % Welch interval of the
difference contains 0; with one member, within the median sub-window scatter.

References
----------
spec §8 (THD, ``f_sw``); the question "who is best at equal switching frequency".
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Optional

import numpy as np

from ..analysis import statistics
from ..analysis.pareto import at, front, weights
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
)


def _members_at(
    results: Sequence[dict[str, Any]], curve: str, m: str, fr: Sequence[Any], f_sw: float
) -> Optional[dict[str, Any]]:
    """Statistics of the members' ``m`` at ``f_sw`` along a curve's front: each member's
    values at the two neighbouring front points, interpolated with the front's weights."""
    wt = weights(fr, f_sw)
    if wt is None:
        return None
    i, w = wt
    cols = []
    for f, y in fr[i : i + 2]:
        p = next(
            (
                r
                for r in results
                if r["curve"] == curve and r["holds"] and (r["f_sw_hz"], r[m]) == (f, y)
            ),
            None,
        )
        st = None if p is None else (p.get("stats") or {}).get(m)
        if st is None:
            return None
        cols.append(st["values"])
    if len(cols) == 1 or w == 0.0:
        vals = cols[0]
    else:
        vals = [None if a is None or b is None else (1 - w) * a + w * b for a, b in zip(*cols)]
    return statistics.summary(vals)


def summarise(results: Sequence[dict[str, Any]], quick: bool) -> dict[str, Any]:
    """Fronts, the equal-f_sw table of the l1 curves and its winners, and the comparison of
    the long l2 horizons with l2 single-step (``l2``, :func:`long_horizon`), from the points
    of :func:`tasks`."""
    present = [c.key for c in CURVES if any(r["curve"] == c.key for r in results)]
    keys = [k for k in present if k in L1_KEYS]
    fronts = {
        m: {
            k: front([(r["f_sw_hz"], r[m]) for r in results if r["curve"] == k and r["holds"]])
            for k in present
        }
        for m in MEASURES
    }
    table: dict[str, Any] = {}
    resolution = {}
    for m in MEASURES:
        resolution[m] = _resolution(results, m, L1_KEYS)
        rows = []
        for target in TARGETS_HZ:
            vals = {k: at(fronts[m][k], target) for k in keys}
            have = {k: v for k, v in vals.items() if v is not None}
            if len(have) < 2:
                continue
            ranked = sorted(have, key=lambda k: have[k])
            best = have[ranked[0]]
            row = {
                "f_sw_hz": target,
                "values": vals,
                "best": ranked[0],
                "margin": have[ranked[1]] / best - 1.0,
                "tied": [k for k in ranked if have[k] / best - 1.0 <= resolution[m]],
                "tie_rule": "resolution",
            }
            members = {k: _members_at(results, k, m, fronts[m][k], target) for k in have}
            if all(v is not None and v["n"] >= 2 for v in members.values()):
                # Ensembles: tied with the lowest where the Welch interval of the difference
                # contains 0 (the report's rule), not by the sub-window scatter of one run.
                row["ci95"] = {k: v["ci95"] for k, v in members.items()}
                row["tied"] = [ranked[0]] + [
                    k
                    for k in ranked[1:]
                    if statistics.difference(members[k], members[ranked[0]])["ci95"][0] <= 0.0
                ]
                row["tie_rule"] = "welch"
            rows.append(row)
        table[m] = rows
    return {
        "quick": quick,
        "bnb_available": any(r["curve"] == "bnb5" for r in results),
        "hold_rpm": HOLD_RPM,
        "grid": {
            "ts": list(TS_GRID_QUICK if quick else TS_GRID),
            "c": list(C_GRID_QUICK if quick else C_GRID),
        },
        "curves": present,
        "points": list(results),
        "fronts": {m: {k: [list(p) for p in v] for k, v in fr.items()} for m, fr in fronts.items()},
        "equal_fsw": table,
        "resolution": resolution,
        "l2": long_horizon(results, fronts, quick),
    }


def _resolution(results: Sequence[dict[str, Any]], m: str, curves: Sequence[str]) -> float:
    """The median relative sub-window scatter of ``m`` over the points of ``curves`` that
    hold (the one-run tie rule; each table its own curves')."""
    sc = [
        r["scatter"][m]
        for r in results
        if r["curve"] in curves and r["holds"] and r["scatter"][m] is not None
    ]
    return float(np.median(sc)) if sc else 0.0


def long_horizon(
    results: Sequence[dict[str, Any]],
    fronts: dict[str, dict[str, Any]],
    quick: bool,
) -> dict[str, Any]:
    """The l2 curves against l2 single-step (:data:`L2_BASE`) at equal ``f_sw``.

    Per measure, one row per target frequency inside the base's front and at least one
    other l2 front: ``values`` and ``ci95`` per curve (``None`` outside its range) and, per
    long horizon, ``vs_base``: ``rel`` (percent, ``value / base - 1``), the Welch interval
    ``rel_ci95`` of the difference relative to the base (None with one member) and
    ``verdict``: ``lower`` or ``higher`` when the interval excludes 0, else ``not resolved``
    (with one member: ``lower``/``higher`` only beyond ``resolution``, the median sub-window
    scatter of the l2 points). ``budget_hit_fraction``: per sphere curve, the largest share
    of decisions at the node budget over its points that hold.
    """
    keys = [k for k in L2_KEYS if any(r["curve"] == k for r in results)]
    resolution = {m: _resolution(results, m, keys) for m in MEASURES}
    table: dict[str, list[dict[str, Any]]] = {}
    for m in MEASURES:
        rows = []
        if L2_BASE not in keys:
            table[m] = rows
            continue
        for target in TARGETS_HZ:
            vals = {k: at(fronts[m][k], target) for k in keys}
            if vals[L2_BASE] is None or all(vals[k] is None for k in keys if k != L2_BASE):
                continue
            members = {
                k: _members_at(results, k, m, fronts[m][k], target)
                for k in keys
                if vals[k] is not None
            }
            base = members.get(L2_BASE)
            vs: dict[str, Any] = {}
            for k in keys:
                if k == L2_BASE or vals[k] is None:
                    continue
                rel = 100.0 * (vals[k] / vals[L2_BASE] - 1.0)
                d = (
                    statistics.difference(members[k], base)
                    if members.get(k) is not None and base is not None
                    else None
                )
                if d is not None:
                    lo, hi = d["rel_ci95"]
                    verdict = "lower" if hi < 0.0 else "higher" if lo > 0.0 else "not resolved"
                    vs[k] = {"rel": rel, "rel_ci95": [lo, hi], "verdict": verdict}
                else:
                    lim = 100.0 * resolution[m]
                    verdict = "lower" if rel < -lim else "higher" if rel > lim else "not resolved"
                    vs[k] = {"rel": rel, "rel_ci95": None, "verdict": verdict}
            rows.append(
                {
                    "f_sw_hz": target,
                    "values": vals,
                    "ci95": {
                        k: (v["ci95"] if v is not None and v["n"] >= 2 else None)
                        for k, v in members.items()
                    },
                    "vs_base": vs,
                }
            )
        table[m] = rows
    hits = {
        c.key: max(
            (
                r.get("budget_hit_fraction", 0.0)
                for r in results
                if r["curve"] == c.key and r["holds"]
            ),
            default=None,
        )
        for c in CURVES
        if c.key in keys and c.strategy == "sphere"
    }
    return {
        "base": L2_BASE,
        "curves": keys,
        "equal_fsw": table,
        "budget_hit_fraction": hits,
        "resolution": resolution,
        "quick_ts": {
            c.key: list(c.quick_ts) for c in CURVES if c.key in keys and quick and c.quick_ts
        },
    }


__all__ = ["long_horizon", "summarise"]
