"""The report's sections "Against FOC + SVPWM" and "The regime map" (from ``results.json``'s
``yardstick`` and ``regime``, :mod:`pmsm_fcs.experiments.yardstick`,
:mod:`pmsm_fcs.experiments.regime`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Optional

from ..analysis.verdicts import DOES_NOT, NOT_RESOLVED, REPRODUCES
from .timings import section_timing

#: The verdict of the claim "X lower than FOC + SVPWM", in the words of the comparison.
WORDS = {REPRODUCES: "lower", DOES_NOT: "higher", NOT_RESOLVED: "not resolved"}
NAMES = {"thd50": "THD50", "td": "TD"}


def _ci(v: Optional[Mapping[str, Any]], nd: int = 2) -> str:
    if not v or v.get("mean") is None:
        return "-"
    ci = v.get("ci95")
    text = f"{v['mean']:.{nd}f}"
    return text if not ci else f"{text} [{ci[0]:.{nd}f}, {ci[1]:.{nd}f}]"


def _cell(v: Optional[Mapping[str, Any]]) -> str:
    if not v or v.get("mean") is None:
        return "-"
    return f"{_ci(v)}, {WORDS.get(v.get('verdict', ''), v.get('verdict', ''))}"


def _margin(row: Mapping[str, Any], labels: Mapping[str, str]) -> str:
    best = row.get("best")
    if best is None:
        return "-"
    if row.get("second") is None:
        return labels[best]
    ci = row.get("margin_ci95")
    tail = "" if not ci else f" [{ci[0]:.2f}, {ci[1]:.2f}]"
    return f"{labels[best]}, by {row['margin']:.2f}{tail} pp to {labels[row['second']]}"


def _table(
    rows: list[Mapping[str, Any]],
    m: str,
    curves: list[str],
    labels: Mapping[str, str],
    first: tuple[str, Any],
) -> list[str]:
    head = [first[0], "FOC + SVPWM", *(labels[k] for k in curves), "lowest"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        v = r[m]["values"]
        cells = [
            first[1](r),
            _ci(v["foc_svpwm"]),
            *(_cell(v.get(k)) for k in curves),
            _margin(r[m], labels),
        ]
        out.append("| " + " | ".join(cells) + " |")
    return out


def yardstick_markdown(
    ys: Mapping[str, Any], figure: Optional[str], timing: Optional[Mapping[str, Any]] = None
) -> list[str]:
    """The section "Against FOC + SVPWM"."""
    labels, curves = ys["labels"], ys["curves"]
    n = ys["foc"][0]["n"] if ys["foc"] else 0
    md = [
        "## 11. Against FOC + SVPWM: the field's yardstick (1000 rpm, 5 N m)\n",
        "FOC (complex-vector dq PI with decoupling and delay compensation, the core's "
        "default current-loop bandwidth 0.05 / ts) with centre-aligned SVPWM at carriers "
        f"{', '.join(f'{c / 1e3:g}' for c in ys['carriers_hz'])} kHz, beside the FCS fronts "
        "of the Pareto study (the same runs, swept by lambda_sw; not run again), all in the "
        "`pareto` scenario. The distortion is that of the current between the samples "
        "(FOC's replayed on the plant at 64 points a period; the FCS fronts' the exact fit "
        "of the lines between their samples, within 0.04 % of the replay), mean of "
        f"the three phases; f_sw from the plant's leg edges. Ensembles of {n} members, 95 % "
        "intervals; each FCS front is interpolated at FOC's measured f_sw member by member. "
        f'The claim judged by the report\'s rule: "{ys["claim"]}"; a cell says *lower* '
        "(reproduces), *higher* (does not reproduce) or *not resolved* (the Welch interval "
        "of the difference contains 0); '-': the front does not reach that f_sw."
        + section_timing(timing, "wall_s", "worker time")
        + "\n",
    ]
    for m in ("td", "thd50"):
        md += [f"{NAMES[m]} [%] at FOC's f_sw:\n"]
        md += _table(
            ys["equal_fsw"],
            m,
            curves,
            labels,
            ("f_sw [kHz]", lambda r: f"{r['f_sw_hz'] / 1e3:.2f}"),
        )
        md.append("")
    if figure:
        md.append(f"![FCS fronts against FOC + SVPWM]({figure})\n")
    return md


def regime_markdown(
    rg: Mapping[str, Any], figure: Optional[str], timing: Optional[Mapping[str, Any]] = None
) -> list[str]:
    """The section "The regime map"."""
    labels = rg["labels"]
    n = next((p["n"] for p in rg["points"]), 0)
    md = [
        "## 12. The regime map: FCS against FOC + SVPWM over the pulse number\n",
        "The paper's motor at held speed, i_q* = 4.76 A (5 N m), started at that current; "
        "phase a; "
        f"FOC + SVPWM at carriers P f_1 for P = {', '.join(f'{p:g}' for p in rg['pulses'])}; "
        f"the FCS curves over Ts = {', '.join(f'{t * 1e6:g}' for t in rg['grid']['ts'])} us "
        "at 1000 rpm (scaled by 1000 rpm / speed) "
        f"and lambda_sw = c di_1 with c = {', '.join(f'{c:g}' for c in rg['grid']['c'])}; "
        f"window: {rg['window_periods']} fundamental periods after {rg['settle_periods']}; "
        f"distortion of the current between the samples; ensembles of {n} members. The "
        f'x of each row is FOC\'s measured pulse number. Claim: "{rg["claim"]}" (Geyer and '
        "Quevedo 2015: long horizons beat SVM at low switching frequency); cells as in the "
        "section above; 'lowest' gives the winner and its margin over the next, in "
        "percentage points with the Welch interval."
        + section_timing(timing, "wall_s", "worker time")
        + "\n",
    ]
    for sp in rg["speeds"]:
        curves = [k for k in labels if k != "foc_svpwm"]
        md += [f"TD [%] at {sp['speed_rpm']:g} rpm (f_1 = {sp['f1_hz']:.1f} Hz):\n"]
        md += _table(
            sp["rows"],
            "td",
            curves,
            labels,
            ("P = f_sw / f_1", lambda r: f"{r['pulse_number']:.1f}"),
        )
        md.append("")
        md.append(f"{_answer(sp, rg, labels)}\n")
    if figure:
        md.append(f"![the regime map]({figure})\n")
    return md


def _answer(sp: Mapping[str, Any], rg: Mapping[str, Any], labels: Mapping[str, str]) -> str:
    """Whether the long horizons beat FOC + SVPWM at this speed, and from which P down."""
    long = ", ".join(labels[k] for k in rg["long"] if k in labels)
    up_to = sp["long_wins_up_to_pulse_number"]
    wins = [
        r["pulse_number"]
        for r in sp["rows"]
        if any((r["td"]["values"].get(k) or {}).get("verdict") == REPRODUCES for k in rg["long"])
    ]
    if up_to is not None:
        return (
            f"**At {sp['speed_rpm']:g} rpm the claim holds** for the long horizons "
            f"({long}) from the lowest pulse number up to P = {up_to:.1f}: there a long "
            "horizon has the lower TD with its interval excluding 0."
        )
    if wins:
        return (
            f"At {sp['speed_rpm']:g} rpm a long horizon ({long}) has the lower TD at "
            f"P = {', '.join(f'{w:.1f}' for w in wins)} only, not from the lowest "
            "pulse number on."
        )
    return (
        f"**At {sp['speed_rpm']:g} rpm the claim does not hold**: no long horizon ({long}) "
        "has a lower TD than FOC + SVPWM, with its interval excluding 0, at any pulse "
        "number of the map."
    )


__all__ = ["regime_markdown", "yardstick_markdown"]
