"""How often the paper's IM search picks the vector of the exact search at the same horizon.

The IM search (paper eq. 14-21) keeps two branches per node; full enumeration (eq. 12) is
exact. Along closed-loop runs of the IM controller, every logged period is decided again,
from the same measurements and the same ``u(k)``, by full enumeration at the same horizon
(``decide_batch`` over the logged arrays: the runs are clean, so the logged plant state is
the measurement). Counted per class of period:

- ``steady``: the steady windows of the ``steady`` scenario (1000 rpm, zero load and 5 N m);
- ``start-up``: the ``steady`` scenario from rest until the speed first comes within
  :data:`~pmsm_fcs.scenarios.SPEED_BAND_RPM` of the reference (the speed loop asks for
  ``i_max``: the current limit is active);
- ``load step``: the first :data:`LOAD_SPAN` s after each load step of ``load_step``;
- ``current step``: held speed 1000 rpm, the q-current reference stepping every
  :data:`STEP_EVERY` s through :data:`STEP_LEVELS`; the periods with ``|iq* - iq| >``
  :data:`LARGE_ERROR` A (the controller is slewing), and the rest (``between steps``).

Both IM costs are compared: the paper's terminal cost (eq. 19-21) and the accumulated one.
As a check of the method, the IM controller itself re-decides every period as well and must
reproduce the logged decisions exactly (``replayed``).

References
----------
Paper eq. 12 (full enumeration), 14-21 (IM search); spec §4-5.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import sweep
from ..simulation import SimConfig, Steps, rad_s_to_rpm, rpm_to_rad_s
from . import runs, scenarios
from .scenarios import SPEED_BAND_RPM

#: Seconds after a load step counted as its transient.
LOAD_SPAN = 0.05
#: Current-step runs: period [s] and the q-current levels [A] cycled through.
STEP_EVERY = 2e-3
STEP_LEVELS = (4.0, -4.0, 8.0, 0.0, -8.0, 2.0)
#: |iq* - iq| [A] above which a period counts as slewing after a current step.
LARGE_ERROR = 1.0
HORIZONS = (2, 3)
IM_COSTS = ("terminal", "accumulated")
CLASSES = ("steady", "start-up", "load step", "current step", "between steps")
RUNS = ("steady", "load_step", "current_steps")


@dataclass(frozen=True)
class Case:
    """One closed-loop IM run whose decisions are compared with the exact search."""

    run: str
    horizon: int
    im_cost: str
    quick: bool
    engine: str = "auto"


def current_steps_config(horizon: int, im_cost: str, quick: bool) -> SimConfig:
    """Held speed 1000 rpm, no speed loop, ``iq*`` stepping through :data:`STEP_LEVELS`."""
    from .. import _core

    t_end = 0.1 if quick else 0.3
    n = int(round(t_end / STEP_EVERY))
    changes = tuple(((k + 1) * STEP_EVERY, STEP_LEVELS[k % len(STEP_LEVELS)]) for k in range(n - 1))
    return SimConfig(
        _core.MotorParams.paper(),
        strategy="im",
        horizon=horizon,
        im_cost=im_cost,
        speed_loop="none",
        held_speed=True,
        w_m0=rpm_to_rad_s(1000.0),
        i_q_ref=Steps(STEP_LEVELS[-1], changes),
        t_end=t_end,
        label="current_steps",
    )


def _config(case: Case) -> tuple[SimConfig, Any]:
    if case.run == "current_steps":
        return current_steps_config(case.horizon, case.im_cost, case.quick), None
    s = scenarios.get(case.run, case.quick)
    return s.config(strategy="im", horizon=case.horizon, im_cost=case.im_cost), s


def _classes(case: Case, r: Any, s: Any, n: int) -> dict[str, np.ndarray]:
    """Boolean masks over the periods 0..n-1 of the run, one per class."""
    t = r.t[:n]
    masks = {}
    if case.run == "steady":
        masks["steady"] = np.zeros(n, dtype=bool)
        for w in s.windows:
            masks["steady"] |= (t >= w.t0) & (t < w.t1)
        err = np.abs(rad_s_to_rpm(r.w_m[:n] - r.w_ref[:n]))
        first = int(np.argmax(err <= SPEED_BAND_RPM)) if (err <= SPEED_BAND_RPM).any() else n
        masks["start-up"] = np.arange(n) < first
    elif case.run == "load_step":
        masks["load step"] = np.zeros(n, dtype=bool)
        for e in s.events:
            masks["load step"] |= (t >= e.t_step) & (t < e.t_step + LOAD_SPAN)
    else:
        large = np.abs(r.i_q_ref[:n] - r.i_q[:n]) > LARGE_ERROR
        masks["current step"], masks["between steps"] = large, ~large
    return masks


def run_case(case: Case) -> dict[str, Any]:
    """Simulate one IM run and compare its decisions with full enumeration (a sweep task)."""
    return runs.run_need(need(case))


def need(case: Case) -> runs.Need:
    """The one run of a case (:mod:`pmsm_fcs.experiments.runs`)."""
    label = f"{case.run} im-{case.horizon} {case.im_cost}"
    return runs.Need("agreement", label, (_config(case)[0],), measure, _only, case)


def _only(case: Case, per: list[dict[str, Any]]) -> dict[str, Any]:
    return per[0]


def needs(quick: bool, engine: str, members: Any = None, seed: Any = None) -> list[runs.Need]:
    """One run per (scenario, horizon, IM cost); single runs (member 0), not ensembles."""
    return [need(t.arg) for t in tasks(quick, engine)]


def measure(case: Case, index: int, r: Any) -> dict[str, Any]:
    """The decisions of the run ``r`` compared with full enumeration, per class."""
    from .. import _core

    cfg, s = _config(case)
    n = len(r) - 1  # the decision made at k is state[k + 1]
    m = cfg.controller_motor
    args = (
        np.ascontiguousarray(r.i_d[:n]),
        np.ascontiguousarray(r.i_q[:n]),
        np.ascontiguousarray(r.theta_e[:n]),
        np.ascontiguousarray(m.p * r.w_m[:n]),
        np.ascontiguousarray(r.i_d_ref[:n]),
        np.ascontiguousarray(r.i_q_ref[:n]),
        np.ascontiguousarray(r.state[:n], dtype=np.uint8),
    )
    im = np.asarray(cfg.controller().decide_batch(*args))
    exact = _core.Controller(m, ts=cfg.ts, strategy="full", horizon=case.horizon)
    full = np.asarray(exact.decide_batch(*args))
    logged = r.state[1 : n + 1]
    same = im == full
    out: dict[str, Any] = {
        "run": case.run,
        "horizon": case.horizon,
        "im_cost": case.im_cost,
        "periods": n,
        "replayed": int(np.count_nonzero(im == logged)),
        "classes": {},
    }
    for name, mask in _classes(case, r, s, n).items():
        out["classes"][name] = {"n": int(mask.sum()), "agree": int(np.count_nonzero(same & mask))}
    out["classes"]["all"] = {"n": n, "agree": int(np.count_nonzero(same))}
    return out


def tasks(quick: bool, engine: str) -> list[sweep.Task]:
    """One run per (scenario, horizon, IM cost)."""
    return [
        sweep.Task(
            run_case,
            Case(run, h, cost, quick, engine),
            cost=(3.0 if run == "load_step" else 1.0) * 8.0**h,
            label=f"agreement {run} im-{h} {cost}",
        )
        for run in RUNS
        for h in HORIZONS
        for cost in IM_COSTS
    ]


def summarise(results: Sequence[dict[str, Any]], quick: bool = False) -> dict[str, Any]:
    """Agreement fractions per (horizon, IM cost) and class, pooled over the runs."""
    rows = []
    for h in HORIZONS:
        for cost in IM_COSTS:
            mine = [r for r in results if r["horizon"] == h and r["im_cost"] == cost]
            counts = {c: [0, 0] for c in CLASSES}
            for r in mine:
                for c, v in r["classes"].items():
                    if c in counts:
                        counts[c][0] += v["agree"]
                        counts[c][1] += v["n"]
            rows.append(
                {
                    "horizon": h,
                    "im_cost": cost,
                    "agree": {c: (a / n if n else None) for c, (a, n) in counts.items()},
                    "periods": {c: n for c, (_, n) in counts.items()},
                    "replayed": sum(r["replayed"] for r in mine)
                    / max(1, sum(r["periods"] for r in mine)),
                }
            )
    return {
        "quick": quick,
        "rows": rows,
        "runs": list(results),
        "large_error_a": LARGE_ERROR,
        "load_span_s": LOAD_SPAN,
    }


__all__ = [
    "CLASSES",
    "Case",
    "current_steps_config",
    "measure",
    "need",
    "needs",
    "run_case",
    "summarise",
    "tasks",
]
