"""Figures of the studies: the sample-time sweep, THD against switching frequency (Pareto
fronts with bands), mismatch and sensor faults, and the dip against the speed-loop
bandwidth."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, Optional

import matplotlib.ticker
import numpy as np

from ._common import LEGEND, STYLES, _save, _style, _subplots


def sweep_figure(
    path: Any,
    ts_us: Sequence[float],
    series: Mapping[str, Mapping[str, Sequence[float]]],
    errors: Optional[Mapping[str, Mapping[str, Sequence[Any]]]] = None,
    steady: Optional[Mapping[str, Sequence[bool]]] = None,
) -> list[str]:
    """Metrics against the sample time, one line per controller, error bars the 95 %
    interval (``errors[label][metric]``: per sample time ``[lo, hi]`` or None); points whose
    window is not steady (``steady[label]``) are drawn as large open circles.

    ``series[label][metric]`` holds one value per entry of ``ts_us``; the metrics drawn are
    ``thd50``, ``td`` [%] (mean of the phases), ``f_sw_hz`` and ``torque_std`` [N m].
    """
    panels = (
        ("thd50", "THD to h = 50, mean of phases [%]", 1.0),
        ("td", "total distortion, mean of phases [%]", 1.0),
        ("f_sw_hz", "device switching frequency [kHz]", 1e-3),
        ("torque_std", "torque ripple std [N m]", 1.0),
    )
    fig, axes = _subplots((11, 7), 2, 2)
    for ax, (key, ylabel, scale) in zip(axes.ravel(), panels):
        for i, (label, values) in enumerate(series.items()):
            y = np.asarray(values[key], dtype=float) * scale
            st = _style(i)
            x = np.asarray(ts_us, dtype=float) * (1.0 + 0.012 * (i - 1.5))  # side by side
            yerr = None
            if errors and errors.get(label, {}).get(key) is not None:
                ci = [e if e is not None else (math.nan, math.nan) for e in errors[label][key]]
                lo, hi = np.asarray(ci, dtype=float).T * scale
                yerr = np.vstack([np.nan_to_num(y - lo), np.nan_to_num(hi - y)])
            ax.errorbar(
                x,
                y,
                yerr=yerr,
                ls=st["ls"],
                color=st["color"],
                marker=st["marker"],
                ms=4,
                capsize=2,
                lw=1.0,
                label=label,
            )
            bad = np.array([not ok for ok in (steady or {}).get(label, [True] * len(x))])
            if bad.any():
                ax.plot(
                    x[bad],
                    y[bad],
                    "o",
                    ms=10,
                    mfc="none",
                    mec=st["color"],
                    mew=1.0,
                    label=f"{label}: not steady" if key == "td" else None,
                )
        ax.set_xlabel("sample time Ts [us]")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    axes[0, 1].legend(**LEGEND)
    fig.tight_layout()
    return _save(fig, path)


def pareto_figure(
    path: Any,
    points: Sequence[Mapping[str, Any]],
    fronts: Mapping[str, Mapping[str, Sequence[Sequence[float]]]],
    labels: Mapping[str, str],
    l2: Optional[Sequence[str]] = None,
) -> list[str]:
    """THD50 and TD against the device switching frequency: dots every point that holds,
    lines the Pareto fronts of the ensemble means, shaded the 95 % intervals of the front
    points (one colour and line style per curve). The curves of the squared cost (``l2``;
    default: the keys ending in ``_l2``) have open markers and thicker lines."""
    hollow = set(l2 if l2 is not None else (k for k in labels if k.endswith("_l2")))
    fig, axes = _subplots((12, 5), 1, 2)
    for ax, (m, ylabel) in zip(
        axes, (("thd50", "THD to h = 50, mean of phases [%]"), ("td", "total distortion [%]"))
    ):
        front_panel(ax, points, fronts[m], labels, m, hollow, 1e3)
        log_axes(ax)
        ax.set_xlabel("average device switching frequency [kHz]")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3, which="both")
    axes[0].set_title(
        "dots: points that hold the operating point; lines: fronts of the "
        "ensemble means; shaded: 95 % intervals"
        + ("; open markers, thick lines: squared (l2) cost" if hollow else ""),
        fontsize=8,
    )
    axes[1].legend(**LEGEND)
    fig.tight_layout()
    return _save(fig, path)


def log_axes(ax: Any) -> None:
    """Both axes logarithmic, plain numbers at 1, 2, 5 per decade."""
    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(matplotlib.ticker.LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}"))
        axis.set_minor_formatter(matplotlib.ticker.NullFormatter())


def front_panel(
    ax: Any,
    points: Sequence[Mapping[str, Any]],
    fronts: Mapping[str, Sequence[Sequence[float]]],
    labels: Mapping[str, str],
    m: str,
    hollow: Any = (),
    x_div: float = 1.0,
) -> None:
    """One measure's points (``f_sw_hz / x_div`` against ``m``, those that hold), fronts and
    the 95 % intervals of the front points, one colour and line style per curve of
    ``labels`` (``hollow``: open markers, thick lines)."""
    for i, (key, label) in enumerate(labels.items()):
        st = _style(i)
        face = {"mfc": "none", "mew": 1.2} if key in hollow else {}
        pts = [p for p in points if p["curve"] == key and p["holds"]]
        ax.plot(
            [p["f_sw_hz"] / x_div for p in pts],
            [p[m] for p in pts],
            st["marker"],
            color=st["color"],
            alpha=0.35,
            ms=3.5,
            **face,
        )
        fr = np.asarray(fronts.get(key, []), dtype=float).reshape(-1, 2)
        ax.plot(
            fr[:, 0] / x_div,
            fr[:, 1],
            ls=st["ls"],
            color=st["color"],
            lw=2.2 if key in hollow else 1.4,
            marker=st["marker"],
            ms=5 if key in hollow else 4,
            label=label,
            **face,
        )
        lo, hi = [], []
        for f, v in fr:
            p = next((p for p in pts if p["f_sw_hz"] == f and p[m] == v), None)
            ci = (p or {}).get("stats", {}).get(m, {}).get("ci95") if p else None
            lo.append(ci[0] if ci else v)
            hi.append(ci[1] if ci else v)
        if len(fr):
            ax.fill_between(fr[:, 0] / x_div, lo, hi, color=st["color"], alpha=0.2, lw=0)


def robustness_figure(
    path: Any,
    cases: Sequence[tuple[str, str]],
    controllers: Mapping[str, str],
    values: Mapping[tuple[str, str], Mapping[str, Any]],
    panels: Sequence[tuple[str, str]],
) -> list[str]:
    """Grouped bars: one group per case (fault), one bar per controller, one panel per metric.

    ``cases`` are (key, label); ``values[(case, controller)][metric]`` the ensemble means
    (None or inf are left out), with ``stats[metric]["ci95"]`` drawn as error bars;
    ``panels`` are (metric, axis label). The clean run's value of each controller is drawn
    as a line across the panel in its colour and hatch style.
    """
    fig, axes = _subplots((13, 2.8 * len(panels)), len(panels), 1, sharex=True, squeeze=False)
    x = np.arange(len(cases))
    width = 0.8 / max(1, len(controllers))
    hatches = ("", "//", "..", "xx")
    for ax, (metric, ylabel) in zip(axes[:, 0], panels):
        for j, (ckey, clabel) in enumerate(controllers.items()):
            ys, err = [], []
            for case, _ in cases:
                run = values.get((case, ckey), {})
                v = run.get(metric)
                ok = v is not None and np.isfinite(v)
                ys.append(v if ok else np.nan)
                ci = (run.get("stats") or {}).get(metric, {}).get("ci95") if ok else None
                err.append((v - ci[0], ci[1] - v) if ci else (0.0, 0.0))
            ax.bar(
                x + (j - (len(controllers) - 1) / 2) * width,
                ys,
                width,
                color=f"C{j}",
                hatch=hatches[j % len(hatches)],
                edgecolor="white",
                label=clabel,
                yerr=np.asarray(err).T,
                error_kw={"lw": 0.7, "capsize": 1.5},
            )
            clean = ys[0] if cases and cases[0][0] == "clean" else np.nan
            if np.isfinite(clean):
                ax.axhline(clean, color=f"C{j}", ls=STYLES[j][0], lw=0.8)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.grid(alpha=0.3, axis="y")
    axes[0, 0].legend(**LEGEND)
    axes[-1, 0].set_xticks(x)
    axes[-1, 0].set_xticklabels([label for _, label in cases], rotation=30, ha="right", fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def sensitivity_figure(
    path: Any,
    points: Sequence[Mapping[str, Any]],
    loops: Mapping[str, str],
    paper: Mapping[str, float],
    default_hz: float,
) -> list[str]:
    """|e_max| and t_c of the 2 N m load step against the speed-loop bandwidth, one line
    per speed loop, error bars the 95 % intervals; open markers where the speed was not
    steady before the step or did not recover within the run (no t_c then)."""
    fig, axes = _subplots((11, 4.6), 1, 2)
    handles, missing = [], []
    for i, (key, label) in enumerate(loops.items()):
        mine = sorted((p for p in points if p["loop"] == key), key=lambda p: p["alpha_hz"])
        st = _style(i)
        handles.append(
            axes[0].plot([], [], ls=st["ls"], color=st["color"], marker=st["marker"], label=label)[
                0
            ]
        )
        for ax, metric in zip(axes, ("e_max_rpm", "t_c_s")):
            xs, ys, err, bad = [], [], [], []
            for p in mine:
                v = p[metric]
                if v is None:
                    continue
                v = abs(v) if metric == "e_max_rpm" else v
                ci = (p.get("stats") or {}).get(metric, {}).get("ci95")
                if ci is not None and metric == "e_max_rpm":
                    ci = (
                        sorted(abs(c) for c in ci)
                        if ci[0] * ci[1] > 0
                        else [0.0, max(map(abs, ci))]
                    )
                xs.append(p["alpha_hz"])
                ys.append(v)
                err.append((v - ci[0], ci[1] - v) if ci else (0.0, 0.0))
                bad.append(not p["steady_before"])
            if not xs:
                missing.append(label)
                continue
            ax.errorbar(
                xs,
                ys,
                yerr=np.asarray(err).T,
                ls=st["ls"],
                color=st["color"],
                marker=st["marker"],
                ms=5,
                capsize=2,
                lw=1.1,
            )
            for x, y, b in zip(xs, ys, bad):
                if b:
                    ax.plot(x, y, "o", ms=11, mfc="none", mec="k", mew=0.8)
    handles.append(
        axes[0].plot(
            [],
            [],
            "o",
            ms=11,
            mfc="none",
            mec="k",
            mew=0.8,
            label="speed not steady before the step",
        )[0]
    )
    for name, v in paper.items():
        axes[0].axhline(abs(v), color="0.4", lw=0.8, ls=(0, (1, 2)))
        axes[0].annotate(
            f"paper's rig, {name}: {abs(v):g} rpm",
            (0.01, abs(v)),
            xycoords=("axes fraction", "data"),
            fontsize=7,
            va="bottom",
        )
    if missing:
        axes[1].text(
            0.02,
            0.02,
            "no recovery within the run: " + "; ".join(missing),
            transform=axes[1].transAxes,
            fontsize=7,
            va="bottom",
        )
    for ax, ylabel in zip(axes, ("|e_max|, speed dip [rpm]", "t_c, recovery into +-2 rpm [s]")):
        ax.axvline(default_hz, color="0.5", lw=0.8, ls=":")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_major_locator(matplotlib.ticker.FixedLocator([5, 7.5, 10, 15, 20, 30, 40]))
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}"))
            axis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.yaxis.set_major_locator(matplotlib.ticker.LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
        ax.set_xlabel("speed-loop bandwidth alpha / (2 pi) [Hz]")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3, which="both")
    axes[0].set_title(
        "load 0 -> 2 N m at 1000 rpm, IM-2; dotted vertical: the report's "
        "alpha; bars: 95 % intervals",
        fontsize=8,
    )
    axes[1].legend(handles=handles, **LEGEND)
    fig.tight_layout()
    return _save(fig, path)
