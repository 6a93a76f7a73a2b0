"""How the load-step dip and its recovery depend on the speed-loop bandwidth ``alpha``.

The paper gives neither the bandwidth of its speed loop nor the ESO's feedback gain, so a
single dip in our simulation can land near the paper's number by coincidence of a tuning.
This study runs the ``experiment`` scenario (1000 rpm, load 0 -> 2 N m, paper Fig. 8) with
the IM search (N = 2) for ``alpha = 2 pi f`` with ``f`` from 5 to 40 Hz and three speed
loops, each tuned from that one ``alpha``:

- ``pi``: the PI, ``kp = 2 alpha k``, ``ki = alpha^2 k`` (both poles at ``-alpha``);
- ``eso_paper``: the ESO with the paper's observer gains ``b1 = 1200``, ``b2 = 4000``;
- ``eso_bw``: the ESO in bandwidth form, ``b1 = 2 w0``, ``b2 = w0^2`` with ``w0 = 5 alpha``.

The ESO's feedback gain follows one rule in both ESO rows: ``kp = k alpha``
(``k = 2 J / (3 p psi_f)``), which puts the pole of the compensated loop at ``-alpha``
(paper eq. 24). Each point is an ensemble (:mod:`pmsm_fcs.experiments.ensemble`); a point
whose speed is not steady before the step (mean deviation over the 50 ms before it beyond
the recovery band) is marked so, as is a recovery that does not happen within the run.

References
----------
Paper eq. 22-24 (ESO), Fig. 8; spec §6 (speed-loop tuning), §8 (e_max, t_c).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import simulation as sim
from .. import sweep
from . import ensemble, records, runs, scenarios
from . import settings as _settings
from .ensemble import Member
from .scenarios import SPEED_BAND_RPM

#: Bandwidths [Hz] (alpha = 2 pi f) of the full and the quick run.
ALPHA_HZ = (5.0, 7.5, 10.0, 15.0, 20.0, 30.0, 40.0)
ALPHA_HZ_QUICK = (5.0, 10.0, 20.0, 40.0)
#: The speed loops: key -> (label, speed_loop, eso preset).
LOOPS = {
    "pi": ("PI", "pi", "paper"),
    "eso_paper": ("ESO, paper's gains (b1 = 1200, b2 = 4000)", "eso", "paper"),
    "eso_bw": ("ESO, bandwidth form (w0 = 5 alpha)", "eso", "bandwidth"),
}
#: Observer bandwidth of the bandwidth-form ESO, as a multiple of alpha.
W0_PER_ALPHA = 5.0
#: Span before the step [s] over which the speed must already be steady.
BEFORE_S = 0.05
SCENARIO = "experiment"
KP_RULE = _settings.ESO_KP_RULE


@dataclass(frozen=True)
class Point:
    """One speed loop at one bandwidth, as an ensemble (a sweep task's argument)."""

    loop: str
    alpha_hz: float
    quick: bool
    engine: str = "auto"
    members: tuple[Member, ...] = (Member(0, 0.0, None),)
    seed: int = ensemble.DEFAULT_SEED


def config(point: Point) -> sim.SimConfig:
    """The configuration of one point (member 0's, before the ensemble perturbation)."""
    _, loop, eso = LOOPS[point.loop]
    alpha = sim.TWO_PI * point.alpha_hz
    s = scenarios.get(SCENARIO, point.quick)
    return s.config(
        strategy="im",
        horizon=2,
        speed_loop=loop,
        eso=eso,
        alpha=alpha,
        eso_w0=W0_PER_ALPHA * alpha,
    )


def measure(point: Point, index: int, r: Any) -> dict[str, Any]:
    """One member's dip, recovery and the speed before the step."""
    s = scenarios.get(SCENARIO, point.quick)
    e = s.events[0]
    motor = r.metadata["motor"]
    k_t = 1.5 * motor["p"] * motor["psi_f"]
    before, after = s.load_at(e.t_step - r.ts), s.load_at(e.t_step)
    m = records.event_metrics(r.window(e.t_step - r.ts, e.t_end), e.t_step, before, after, k_t)
    pre = r.window(e.t_step - BEFORE_S, e.t_step)
    dev = float(np.mean(sim.rad_s_to_rpm(pre.w_m - pre.w_ref)))
    return {
        "e_max_rpm": m["e_max_rpm"],
        "t_c_s": m["t_c_s"] if m["speed_settled"] else None,
        "t_c_torque_s": m["t_c_torque_s"],
        "settled": bool(m["speed_settled"]),
        "speed_dev_before_rpm": dev,
        "steady_before": abs(dev) <= SPEED_BAND_RPM,
        "periods": len(r),
    }


def combine(point: Point, per: list[dict[str, Any]]) -> dict[str, Any]:
    """The ensemble entry of a point: the means, ``stats`` and ``settings``."""
    out, stats = ensemble.combine(per)
    cfg = config(point)
    out.update(
        loop=point.loop,
        label=LOOPS[point.loop][0],
        alpha_hz=point.alpha_hz,
        alpha_rad_s=sim.TWO_PI * point.alpha_hz,
        periods=sum(p["periods"] for p in per),
        n=len(per),
        stats=stats,
        settings=_settings.settings(cfg, point.members, point.seed),
    )
    if not out["settled"]:
        out["t_c_s"] = None
    return out


def need(point: Point) -> runs.Need:
    """The ensemble of one point (:mod:`pmsm_fcs.experiments.runs`)."""
    base = config(point)
    configs = tuple(m.apply(base) for m in point.members)
    label = f"{point.loop} alpha=2pi{point.alpha_hz:g}"
    # Its measure reads the load event (no THD): little next to the simulation.
    return runs.Need("sensitivity", label, configs, measure, combine, point, 0.0)


def run_point(point: Point) -> dict[str, Any]:
    """Simulate one point once per member; the ensemble means, ``stats`` and ``settings``."""
    return runs.run_need(need(point))


def needs(quick: bool, engine: str, members: tuple[Member, ...], seed: int) -> list[runs.Need]:
    """Every speed loop at every bandwidth of the (quick) grid, as ensembles."""
    return [need(t.arg) for t in tasks(quick, engine, members, seed)]


def tasks(
    quick: bool,
    engine: str,
    members: tuple[Member, ...] = (Member(0, 0.0, None),),
    seed: int = ensemble.DEFAULT_SEED,
) -> list[sweep.Task]:
    """Every speed loop at every bandwidth of the (quick) grid."""
    grid = ALPHA_HZ_QUICK if quick else ALPHA_HZ
    return [
        sweep.Task(
            run_point,
            Point(loop, f, quick, engine, members, seed),
            cost=2.0 * len(members),
            label=f"sensitivity {loop} alpha=2pi{f:g}",
        )
        for loop in LOOPS
        for f in grid
    ]


def summarise(results: Sequence[dict[str, Any]], quick: bool = False) -> dict[str, Any]:
    """The points in grid order, with the rules that tuned them."""
    return {
        "quick": quick,
        "scenario": SCENARIO,
        "strategy": "im",
        "horizon": 2,
        "alpha_hz": list(ALPHA_HZ_QUICK if quick else ALPHA_HZ),
        "loops": {k: v[0] for k, v in LOOPS.items()},
        "w0_per_alpha": W0_PER_ALPHA,
        "rules": {
            "pi": _settings.PI_RULE,
            "eso_kp": KP_RULE,
            "eso_paper": _settings.ESO_GAIN_RULES["paper"],
            "eso_bw": _settings.ESO_GAIN_RULES["bandwidth"] + f", w0 = {W0_PER_ALPHA:g} alpha",
        },
        "speed_band_rpm": SPEED_BAND_RPM,
        "before_s": BEFORE_S,
        "points": list(results),
    }


def point(summary: dict[str, Any], loop: str, alpha_hz: float) -> Any:
    """The point of ``loop`` at ``alpha_hz`` in a summary, or None."""
    for p in summary["points"]:
        if p["loop"] == loop and math.isclose(p["alpha_hz"], alpha_hz):
            return p
    return None


__all__ = [
    "ALPHA_HZ",
    "ALPHA_HZ_QUICK",
    "KP_RULE",
    "LOOPS",
    "Point",
    "combine",
    "config",
    "measure",
    "need",
    "needs",
    "point",
    "run_point",
    "summarise",
    "tasks",
]
