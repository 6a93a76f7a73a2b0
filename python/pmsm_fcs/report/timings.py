"""The report header's account of where the time went (``results.json``'s ``timings``)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Optional


def _periods(n: float) -> str:
    return f"{n / 1e6:.1f} M" if n >= 1e5 else f"{n:,.0f}"


def timings_markdown(timings: Optional[dict[str, Any]]) -> str:
    """One paragraph and a table: per section the worker seconds (wall and CPU) of its
    simulations and measures, the periods simulated for it, its ensembles, and how many were
    reused from the cache or shared with another section."""
    if not timings:
        return ""
    rows = [
        "| section | wall [s] | CPU [s] | periods simulated | ensembles | reused (cache) "
        "| shared |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, t in timings["sections"].items():
        rows.append(
            f"| {name} | {t['wall_s']:.1f} | {t['cpu_s']:.1f} | {_periods(t['periods'])} | "
            f"{t['ensembles']} | {t['reused']} | {t['shared']} |"
        )
    reused = sum(t["reused"] for t in timings["sections"].values())
    total = sum(t["ensembles"] for t in timings["sections"].values())
    cache = timings.get("cache")
    if cache is None:
        note = "no cache (`--cache DIR` keeps the entries for a rerun)"
    elif reused:
        note = f"{reused} of {total} ensembles reused from the cache in `{cache}`"
    else:
        note = f"nothing reused from the cache in `{cache}` (every entry computed and stored)"
    text = (
        f"Time: {timings.get('elapsed_s', 0.0):.0f} s wall in all, "
        f"{timings['calibration_s']:.1f} s of it the calibration of the progress bar"
        + (f", {timings['figures_s']:.0f} s drawing the figures" if "figures_s" in timings else "")
        + "; "
        f"{timings['runs_distinct']} distinct runs, {_periods(timings['periods_distinct'])} "
        f"control periods; {note}. Per section, the seconds its simulations and measures "
        "took in the workers (they overlap in time when several workers run), and the runs "
        "shared with an earlier section (simulated once, for the section that lists them "
        "first):\n"
    )
    return text + "\n" + "\n".join(rows) + "\n"


def section_timing(t: Optional[Mapping[str, Any]], seconds: str = "cpu_s",
                   what: str = "worker CPU") -> str:  # fmt: skip
    """The sentence a section's text ends with: its runs' seconds (``timings[seconds]``,
    ``"cpu_s"`` or ``"wall_s"``), periods and ensembles; empty without timings."""
    if not t:
        return ""
    return (
        f" Its runs took {t[seconds]:.1f} s of {what} ({t['periods']:,} periods, "
        f"{t['ensembles']} ensembles)."
    )


__all__ = ["section_timing", "timings_markdown"]
