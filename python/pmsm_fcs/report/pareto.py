"""The text of the Pareto study (:mod:`pmsm_fcs.experiments.pareto`): findings and
the report section."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Optional

from ..experiments.pareto import CURVES, L1_KEYS
from . import text as tx

_LABEL = {c.key: c.label for c in CURVES}


def _wins(rows: Sequence[dict]) -> str:
    """Who is lowest how often; a lead inside the resolution counts as a tie."""
    counts: dict[str, int] = {}
    for row in rows:
        key = row["best"] if len(row["tied"]) == 1 else "tie"
        counts[key] = counts.get(key, 0) + 1
    ranked = sorted(counts.items(), key=lambda kv: -kv[1])
    return ", ".join(f"{_LABEL.get(k, 'a tie')} at {n}" for k, n in ranked) + f" of {len(rows)}"


def findings(summary: dict[str, Any]) -> list[str]:
    """Sentences on who wins at equal f_sw (computed from the table)."""
    out = []
    for m, name in (("thd50", "THD50"), ("td", "TD")):
        rows = summary["equal_fsw"][m]
        if not rows:
            continue
        res = 100 * summary["resolution"][m]
        tie = (
            "a lead whose 95 % Welch interval contains 0 is a tie"
            if rows[0].get("tie_rule") == "welch"
            else f"a lead below {res:.1f} %, the median sub-window scatter, is a tie"
        )
        out.append(
            f"**Equal switching frequency, {name}:** lowest {_wins(rows)} compared frequencies "
            f"({tx.f(rows[0]['f_sw_hz'] / 1e3, 1)} to {tx.f(rows[-1]['f_sw_hz'] / 1e3, 1)} kHz; "
            f"{tie})."
        )
    rows = summary["equal_fsw"]["td"]
    pair = [r for r in rows if r["values"].get("im2") and r["values"].get("single")]
    if pair:
        ratios = [r["values"]["im2"] / r["values"]["single"] - 1.0 for r in pair]
        out.append(
            f"**IM-2 (paper) against single-step MPCC at equal f_sw:** TD "
            f"{tx.signed(100 * min(ratios))} to {tx.signed(100 * max(ratios))} over "
            f"{len(pair)} frequencies ({tx.f(pair[0]['f_sw_hz'] / 1e3, 1)} to "
            f"{tx.f(pair[-1]['f_sw_hz'] / 1e3, 1)} kHz)."
        )
    out += long_horizon_findings(summary)
    return out


def _khz(values: Sequence[float]) -> str:
    return ", ".join(tx.f(v / 1e3, 1) for v in values) + " kHz"


def _interval(v: dict[str, Any]) -> str:
    """``-12 % [-15, -9]``: the change against the base and its Welch interval."""
    ci = v.get("rel_ci95")
    out = tx.signed(v["rel"])
    return out + (f" [{ci[0]:+.0f}, {ci[1]:+.0f}]" if ci else "")


def _verdicts(rows: Sequence[dict], key: str) -> Optional[str]:
    """One sentence on ``key`` against the l2 base over the rows where both exist."""
    have = [r for r in rows if key in r["vs_base"]]
    if not have:
        return None
    by: dict[str, list[dict]] = {}
    for r in have:
        by.setdefault(r["vs_base"][key]["verdict"], []).append(r)
    parts = []
    lower = by.get("lower", [])
    if lower:
        rels = [r["vs_base"][key]["rel"] for r in lower]
        best = min(lower, key=lambda r: r["vs_base"][key]["rel"])
        lo, hi = f"{-max(rels):.0f}", f"{-min(rels):.0f}"
        parts.append(
            f"lower at {len(lower)} of {len(have)} frequencies, by "
            f"{lo if lo == hi else lo + ' to ' + hi} % (largest at "
            f"{tx.f(best['f_sw_hz'] / 1e3, 1)} kHz: {_interval(best['vs_base'][key])})"
        )
    else:
        parts.append(f"lower at none of {len(have)} frequencies")
    for word in ("not resolved", "higher"):
        rs = by.get(word, [])
        if rs:
            parts.append(
                f"{word} at {_khz([r['f_sw_hz'] for r in rs])} ("
                + ", ".join(_interval(r["vs_base"][key]) for r in rs)
                + ")"
            )
    return f"{_LABEL[key]}: " + "; ".join(parts)


def _budget_note(l2: dict[str, Any]) -> str:
    """The sphere curves that stop at their node budget, with the share of decisions."""
    hit = {k: v for k, v in (l2.get("budget_hit_fraction") or {}).items() if v}
    if not hit:
        return ""
    return (
        " Sphere decoding stopped at its node budget (so the sequence applied may not be the "
        "optimum) at up to "
        + ", ".join(f"{tx.f(100 * v, 1)} % of the decisions of {_LABEL[k]}" for k, v in hit.items())
        + "."
    )


def long_horizon_findings(summary: dict[str, Any]) -> list[str]:
    """Does a long horizon beat single-step at equal f_sw with the squared cost? (Computed
    from ``summary["l2"]``.)"""
    l2 = summary.get("l2")
    if not l2:
        return []
    out = []
    base = l2["base"]
    for m, name in (("thd50", "THD50"), ("td", "TD")):
        rows = l2["equal_fsw"].get(m) or []
        sentences = [s for k in l2["curves"] if k != base and (s := _verdicts(rows, k)) is not None]
        if not sentences:
            continue
        out.append(
            f"**Long horizons at the squared cost, {name}, against {_LABEL[base]} at equal "
            f"f_sw** (change of the ensemble mean, 95 % Welch interval in brackets): "
            + "; ".join(sentences)
            + "."
            + (_budget_note(l2) if m == "td" else "")
        )
    return out


def markdown(summary: dict[str, Any], figure: Optional[str]) -> list[str]:
    """The report section."""
    keys = [k for k in summary["curves"] if k in L1_KEYS]
    grid = summary["grid"]
    md = [
        "## 7. THD against switching frequency: who is best at equal f_sw\n",
        f"Each curve is one controller swept over Ts = "
        f"{', '.join(f'{t * 1e6:g}' for t in grid['ts'])} us and lambda_sw = c di_1 with c = "
        f"{', '.join(f'{c:g}' for c in grid['c'])}, where di_1 = (2/3) Vdc Ts / L is the current "
        "change of one active vector in one period (so the weight is the same fraction of the "
        "ripple at every Ts). Operating point: section 1's (1000 rpm, 5 N m), in a window as "
        "long as section 1's, after 0.06 s of settling from a start at that operating point "
        "(the `pareto` scenario; the speed is back within the hold band after 0.04 s). A point "
        f"counts if its mean speed in the window is within {summary['hold_rpm']:g} rpm of the "
        "reference (a steady window) and every phase has a valid THD. The ESO curve uses the "
        "bandwidth gains (w0 = 5 alpha): with the paper's gains the speed is still recovering "
        "from the load step in section 1's window, which is no steady point. Values "
        "below are interpolated linearly along each curve's Pareto front (its non-dominated "
        "points), never extrapolated; "
        "`-`: outside the curve's range. THD50 and TD in percent, mean of the three phases, "
        "of the samples at the period starts (section 1's definition: FCS against FCS, as "
        "since version 0.1; each point's `thd50_continuous` and `td_continuous` in "
        "results.json are those of the current between the samples, which section 11 "
        "compares with FOC + SVPWM). "
        "With ensembles, a curve ties with the lowest when the 95 % Welch interval of the "
        "difference contains 0 (the members' values interpolated along the front with the "
        "front's weights); with one run, when its value lies within the resolution of the "
        "lowest (the median over all points of the relative std of phase a's value over 4 "
        f"disjoint sub-windows: THD50 {100 * summary['resolution']['thd50']:.1f} %, TD "
        f"{100 * summary['resolution']['td']:.1f} %). Every point is the mean "
        f"over an ensemble of n = {summary['points'][0].get('n', 1) if summary['points'] else 0}"
        " runs (a point holds when every member holds); the figure shades the 95 % intervals "
        "of the front points, results.json has them all (`pareto.points[].stats`).\n",
    ]
    for m, name in (("thd50", "THD50"), ("td", "TD (all distortion up to Nyquist)")):
        rows = []
        for row in summary["equal_fsw"][m]:
            vals = row["values"]
            if len(row["tied"]) == 1:
                best = f"{_LABEL[row['best']]} (next +{100 * row['margin']:.0f} %)"
            else:
                best = "tie: " + ", ".join(_LABEL[k] for k in row["tied"])
            cells = [tx.f(vals[k], 2) if vals[k] is not None else "-" for k in keys]
            rows.append([tx.f(row["f_sw_hz"] / 1e3, 1), *cells, best])
        md += [
            f"{name} at equal f_sw:\n",
            tx.table(["f_sw [kHz]"] + [_LABEL[k] for k in keys] + ["lowest"], rows),
        ]
    lost = [p for p in summary["points"] if not p["holds"]]
    if lost:
        by: dict[str, list[str]] = {}
        for p in lost:
            by.setdefault(p["curve"], []).append(f"{p['ts'] * 1e6:g} us / c = {p['c']:g}")
        md.append(
            "Points without a steady operating point (left out): "
            + "; ".join(f"{_LABEL[k]}: {', '.join(v)}" for k, v in by.items())
            + ". Too large a weight stops a short horizon from switching at all once one "
            "switch gains less than its price within the horizon.\n"
        )
    md += _long_horizon_section(summary)
    if figure:
        md.append(f"![THD against switching frequency]({figure})\n")
    return md


def _long_horizon_section(summary: dict[str, Any]) -> list[str]:
    """The l2 curves against l2 single-step: the table and the verdicts."""
    l2 = summary.get("l2")
    if not l2 or not l2["curves"]:
        return []
    base, keys = l2["base"], l2["curves"]
    longs = [k for k in keys if k != base]
    hits = l2.get("budget_hit_fraction") or {}
    quick_ts = l2.get("quick_ts") or {}
    intro = [
        "The same grid and ensembles with the squared current error as the cost "
        "(`cost=l2`, (i_d* - i_d)^2 + (i_q* - i_q)^2 plus lambda_sw times the leg "
        "transitions, as Geyer and Quevedo), single step and sphere decoding at N = 5 and "
        "10, warm-started in the closed loop from the previous optimal sequence. Each long "
        "horizon is compared with single step at the same cost, at equal f_sw along the "
        "fronts: the change of the ensemble mean and the 95 % Welch interval of the "
        "difference, relative to single step; *lower*/*higher* when the interval excludes 0, "
        "else *not resolved*.",
    ]
    if quick_ts:
        intro.append(
            " In this quick run "
            + "; ".join(
                f"{_LABEL[k]} has Ts = {', '.join(f'{t * 1e6:g}' for t in v)} us only"
                for k, v in quick_ts.items()
            )
            + " (a decision costs up to the node budget)."
        )
    if hits:
        intro.append(
            " Decisions at the node budget (the best sequence found applied, possibly not "
            "the optimum), the largest share over a curve's points that hold: "
            + ", ".join(f"{_LABEL[k]} {tx.f(100 * v, 1)} %" for k, v in hits.items())
            + "."
        )
    md = ["### Long horizons at the squared cost\n", "".join(intro) + "\n"]
    for m, name in (("thd50", "THD50"), ("td", "TD")):
        rows = []
        for row in l2["equal_fsw"].get(m) or []:
            cells = [
                tx.f(row["values"][k], 2) if row["values"][k] is not None else "-" for k in keys
            ]
            vs = [
                f"{_interval(row['vs_base'][k])} {row['vs_base'][k]['verdict']}"
                if k in row["vs_base"]
                else "-"
                for k in longs
            ]
            rows.append([tx.f(row["f_sw_hz"] / 1e3, 1), *cells, *vs])
        if rows:
            md += [
                f"{name} [%] at equal f_sw, squared cost:\n",
                tx.table(
                    ["f_sw [kHz]"]
                    + [_LABEL[k] for k in keys]
                    + [f"{_LABEL[k]} vs {_LABEL[base]}" for k in longs],
                    rows,
                ),
            ]
    found = long_horizon_findings(summary)
    if found:
        md.append("\n".join(f"- {s}" for s in found) + "\n")
    return md
