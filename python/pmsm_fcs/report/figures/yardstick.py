"""The figures of the yardstick (FCS fronts against FOC + SVPWM over f_sw) and of the
regime map (the same over the pulse number, one row of panels per speed)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from ...analysis.pareto import front
from ._common import LEGEND, _save, _subplots
from .studies import front_panel, log_axes, pareto_figure

PANELS = (
    ("thd50", "THD50, current between the samples [%]"),
    ("td", "TD, current between the samples [%]"),
)


def _foc_front(points: Sequence[Mapping[str, Any]], m: str, key: str) -> list[list[float]]:
    """FOC's points that hold, by f_sw (its distortion falls with the carrier: they are
    its front, drawn as one line)."""
    pts = sorted(
        (p["f_sw_hz"], p[m])
        for p in points
        if p["curve"] == key and p["holds"] and p[m] is not None
    )
    return [list(p) for p in pts]


def yardstick_figure(path: Any, ys: Mapping[str, Any]) -> list[str]:
    """THD50 and TD against f_sw: the FCS fronts and FOC + SVPWM (``results.json``'s
    ``yardstick``)."""
    foc = ys["foc"]
    fcs = [p for pts in ys["points"].values() for p in pts]
    points = fcs + list(foc)
    fronts = {
        m: dict(ys["fronts"][m], foc_svpwm=_foc_front(foc, m, "foc_svpwm")) for m, _ in PANELS
    }
    labels = {k: ys["labels"][k] for k in [*ys["curves"], "foc_svpwm"]}
    return pareto_figure(path, points, fronts, labels)


def regime_figure(path: Any, rg: Mapping[str, Any]) -> list[str]:
    """THD50 and TD against the pulse number f_sw / f_1, one row per speed
    (``results.json``'s ``regime``): every curve's front and FOC + SVPWM."""
    speeds = rg["speeds_rpm"]
    fig, axes = _subplots((12, 4.2 * len(speeds)), len(speeds), 2, squeeze=False)
    labels = dict(rg["labels"])
    for row, n in zip(axes, speeds):
        pts = [p for p in rg["points"] if p["speed_rpm"] == n]
        for ax, (m, ylabel) in zip(row, PANELS):
            fronts = {}
            for key in labels:
                have = [
                    (p["f_sw_hz"], p[m])
                    for p in pts
                    if p["curve"] == key and p["holds"] and p[m] is not None
                ]
                fronts[key] = (
                    _foc_front(pts, m, key)
                    if key == "foc_svpwm"
                    else [list(q) for q in front(have)]
                )
            front_panel(ax, pts, fronts, labels, m, {"foc_svpwm"})
            log_axes(ax)
            ax.set_xlabel("pulse number f_sw / f_1")
            ax.set_ylabel(ylabel)
            ax.set_title(f"{n:g} rpm (f_1 = {4 * n / 60:.1f} Hz), held speed, 5 N m", fontsize=9)
            ax.grid(alpha=0.3, which="both")
        row[1].legend(**LEGEND)
    fig.tight_layout()
    return _save(fig, path)


__all__ = ["regime_figure", "yardstick_figure"]
