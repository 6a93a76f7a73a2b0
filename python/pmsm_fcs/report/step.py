"""The text beside the FOC step-response figure (:mod:`pmsm_fcs.report.figures.step`):
the overshoot of each design at the regime map's lowest pulse number, from
``results.json``'s ``foc_step``."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Optional


def step_markdown(rows: Optional[Sequence[dict]], figure: Optional[str]) -> list[str]:
    """The FOC step response at the map's lowest pulse number (issue 19 item 1)."""
    if not rows:
        return []
    o = {(r["design"], r["bandwidth_ratio"]): r for r in rows}
    ratios = sorted({r["bandwidth_ratio"] for r in rows})
    parts = [
        f"f_c = {o['discrete', x]['f_c_hz']:.1f} Hz: overshoot "
        f"{o['discrete', x]['overshoot_pct']:.1f} % (discrete design) against "
        f"{o['continuous', x]['overshoot_pct']:.1f} % (continuous-time PI, kp = w_c L = "
        f"{o['continuous', x]['kp']:.2f}, ki = w_c R = {o['continuous', x]['ki']:.0f})"
        for x in ratios
    ]
    return [
        f"FOC's step response at the map's lowest pulse number, f_sw / f_1 = "
        f"{rows[0]['pulse_number']:g} (i_q* 2 -> 4 A, exact average plant, "
        "`pmsm_fcs.modulated.step_response`; both with the same delay compensation and "
        "decoupling, only the PI gains differ): " + "; ".join(parts) + ".\n",
        f"![FOC step response]({figure})\n" if figure else "",
    ]


__all__ = ["step_markdown"]
