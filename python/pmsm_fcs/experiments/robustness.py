"""What degrades under model mismatch and sensor faults, for MPCC, IM MPCC and IM MPCC+DC.

Each fault is run on the ``robustness`` scenario (1000 rpm, load 0 -> 5 N m: the step's dip
``e_max`` and recovery ``t_c``, then a steady window under load) and compared with the
clean run of the same controller:

- model mismatch, one parameter at a time, the controllers' model (current prediction and
  speed-loop tuning) off from the plant's: L (Ld and Lq together) -30 % and +30 %, psi_f
  -20 % and +20 %, Rs -50 % and +50 %, J x0.5 and x2 (:data:`MISMATCHES`);
- sensor faults (:data:`SENSOR_FAULTS`): Gaussian noise on each phase current, on the
  speed, on the electrical angle, and a constant offset of the phase-a current sensor.

A metric *degrades* when it is worse than the clean run's by more than
:data:`DEGRADE_FRACTION` of it (THD50 also only where the 95 % Welch interval of the
ensemble difference excludes 0; with one member, outside the clean run's sub-window range):
THD50, TD, current tracking error (RMS of ``|i* - i|`` on the true currents), speed ripple
(peak to peak), torque ripple (std), ``|e_max|`` and ``t_c``.

References
----------
spec §1 (separate controller and plant parameters), 8 (metrics); paper eq. 4-7 (the
prediction the mismatch falsifies), 22-24 (ESO); the report states what degrades
(the mismatch table and figure).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Optional

from .. import sweep
from ..analysis import statistics
from ..simulation import rpm_to_rad_s
from . import ensemble, records, runs, scenarios
from . import settings as _settings
from .ensemble import Member

#: The three controllers of the paper: (label, strategy, horizon, speed loop).
CONTROLLERS = {
    "mpcc": ("MPCC", "single", 1, "pi"),
    "im": ("IM MPCC", "im", 2, "pi"),
    "im_dc": ("IM MPCC+DC", "im", 2, "eso"),
}
#: Worse than clean by more than this fraction counts as degraded.
DEGRADE_FRACTION = 0.10


@dataclass(frozen=True)
class Fault:
    """One deviation from the clean run: scaled controller parameters or sensor errors."""

    key: str
    label: str
    kind: str  # "clean", "mismatch" or "sensor"
    scale: tuple[tuple[str, float], ...] = ()
    sensor: tuple[tuple[str, Any], ...] = ()


CLEAN = Fault("clean", "clean", "clean")
MISMATCHES = (
    Fault("l-30", "L -30 %", "mismatch", (("ld", 0.7), ("lq", 0.7))),
    Fault("l+30", "L +30 %", "mismatch", (("ld", 1.3), ("lq", 1.3))),
    Fault("psi-20", "psi -20 %", "mismatch", (("psi_f", 0.8),)),
    Fault("psi+20", "psi +20 %", "mismatch", (("psi_f", 1.2),)),
    Fault("r-50", "R -50 %", "mismatch", (("rs", 0.5),)),
    Fault("r+50", "R +50 %", "mismatch", (("rs", 1.5),)),
    Fault("j_x0.5", "J x0.5", "mismatch", (("j", 0.5),)),
    Fault("j_x2", "J x2", "mismatch", (("j", 2.0),)),
)
#: Sensor errors: 0.05 A is 0.5 % of i_max (a 12-bit converter over +-20 A with Hall-sensor
#: noise); 1 rpm of speed noise; 0.005 rad (0.3 deg electrical) of angle noise; an offset of
#: 1 % of i_max on phase a.
SENSOR_FAULTS = (
    Fault("i_noise", "current noise 0.05 A", "sensor", sensor=(("current_noise_std", 0.05),)),
    Fault(
        "w_noise", "speed noise 1 rpm", "sensor", sensor=(("speed_noise_std", rpm_to_rad_s(1.0)),)
    ),
    Fault("th_noise", "angle noise 0.005 rad", "sensor", sensor=(("angle_noise_std", 0.005),)),
    Fault(
        "offset", "phase-a offset 0.1 A", "sensor", sensor=(("current_offset", (0.1, 0.0, 0.0)),)
    ),
)
FAULTS = (CLEAN, *MISMATCHES, *SENSOR_FAULTS)
_FAULT = {f.key: f for f in FAULTS}

#: (key, label, unit, decimals) of the metrics compared; lower is better for all of them.
METRICS = (
    ("thd50", "THD50", "%", 2),
    ("td", "TD", "%", 2),
    ("i_rms_error_a", "current error", "A", 3),
    ("speed_ripple_pp_rpm", "speed ripple pp", "rpm", 2),
    ("torque_ripple_std_nm", "torque ripple std", "N m", 3),
    ("e_max_abs_rpm", "|e_max|", "rpm", 2),
    ("t_c_s", "t_c", "s", 3),
)


@dataclass(frozen=True)
class Case:
    """One run: a controller of :data:`CONTROLLERS` with one fault of :data:`FAULTS`."""

    controller: str
    fault: str
    quick: bool
    engine: str = "auto"
    members: tuple[Member, ...] = (Member(0, 0.0, None),)
    seed: int = ensemble.DEFAULT_SEED


def config(case: Case) -> Any:
    """The :class:`~pmsm_fcs.simulation.SimConfig` of one case."""
    from .. import _core

    motor = _core.MotorParams.paper()
    fault = _FAULT[case.fault]
    _, strategy, horizon, loop = CONTROLLERS[case.controller]
    ctrl = motor.replace(**{name: getattr(motor, name) * k for name, k in fault.scale})
    s = scenarios.get("robustness", case.quick)
    return s.config(
        motor,
        strategy=strategy,
        horizon=horizon,
        speed_loop=loop,
        controller_motor=ctrl,
        seed=1,
        **dict(fault.sensor),
    )


def run_case(case: Case) -> dict[str, Any]:
    """Simulate one case once per ensemble member; the ensemble means of its steady and
    load-step metrics, ``stats`` and ``n`` (a sweep task)."""
    return runs.run_need(need(case))


def need(case: Case) -> runs.Need:
    """The ensemble of one case (:mod:`pmsm_fcs.experiments.runs`)."""
    base = config(case)
    configs = tuple(m.apply(base) for m in case.members)
    measured = runs.measured_fraction(scenarios.get("robustness", case.quick))
    return runs.Need("robustness", f"{case.controller} {case.fault}", configs, measure,
                     combine, case, measured)  # fmt: skip


def measure(case: Case, index: int, r: Any) -> dict[str, Any]:
    """Member ``index``'s metrics (:func:`metrics_of`; the sub-window range of member 0)."""
    return metrics_of(case, r, index == 0)


def combine(case: Case, per: list[dict[str, Any]]) -> dict[str, Any]:
    """The ensemble entry of a case from its members' :func:`measure`."""
    out, stats = ensemble.combine(per)
    out["periods"] = sum(p["periods"] for p in per)
    if not out["settled"]:
        out["t_c_s"] = None
    out["stats"] = stats
    out["n"] = len(per)
    out["settings"] = _settings.settings(config(case), case.members, case.seed)
    return out


def needs(quick: bool, engine: str, members: tuple[Member, ...], seed: int) -> list[runs.Need]:
    """Every controller with every fault, as ensembles."""
    return [need(t.arg) for t in tasks(quick, engine, members, seed)]


def metrics_of(case: Case, r: Any, spreads: bool = True) -> dict[str, Any]:
    """The metrics of one simulated member ``r`` of ``case`` (``spreads``: the sub-window
    range of THD50, kept of member 0 only)."""
    import numpy as np

    s = scenarios.get("robustness", case.quick)
    base = {"controller": case.controller, "fault": case.fault}
    recs = records.scenario_records(s, r, base, spreads)
    steady = next(x["metrics"] for x in recs if x["window"] == "load")
    step = next(x["metrics"] for x in recs if x["window"] == "step_up")
    w = next(x for x in s.windows if x.name == "load")
    rw = r.window(w.t0, w.t1)
    err = np.sqrt(np.mean((rw.i_d_ref - rw.i_d) ** 2 + (rw.i_q_ref - rw.i_q) ** 2))
    e_max = step["e_max_rpm"]
    return {
        "controller": case.controller,
        "fault": case.fault,
        "thd50": records.mean_abc(steady["thd50"]),
        "td": records.mean_abc(steady["td"]),
        "thd50_range_a": None
        if steady["thd50_spread"] is None
        else [steady["thd50_spread"]["a"]["min"], steady["thd50_spread"]["a"]["max"]],
        "i_rms_error_a": records.num(err),
        "speed_ripple_pp_rpm": steady["speed_ripple_pp_rpm"],
        "speed_mean_dev_rpm": steady["speed_mean_dev_rpm"],
        "speed_max_dev_rpm": steady["speed_max_dev_rpm"],
        "torque_ripple_std_nm": steady["torque_ripple_std_nm"],
        "f_sw_hz": steady["f_sw_hz"],
        "e_max_rpm": e_max,
        "e_max_abs_rpm": None if e_max is None else abs(e_max),
        "t_c_s": step["t_c_s"] if step["speed_settled"] else None,
        "settled": bool(step["speed_settled"]),
        "limited_fraction": steady["limited_fraction"],
        "periods": len(r),
    }


def tasks(
    quick: bool,
    engine: str,
    members: tuple[Member, ...] = (Member(0, 0.0, None),),
    seed: int = ensemble.DEFAULT_SEED,
) -> list[sweep.Task]:
    """Every controller with every fault (the clean runs included)."""
    return [
        sweep.Task(
            run_case,
            Case(c, f.key, quick, engine, members, seed),
            cost=(2.0 if c != "mpcc" else 1.0) * len(members),
            label=f"robustness {c} {f.key}",
        )
        for c in CONTROLLERS
        for f in FAULTS
    ]


def value(run: dict[str, Any], metric: str) -> Optional[float]:
    """``run[metric]``, with ``t_c`` infinite where the speed did not recover in the run."""
    if metric == "t_c_s" and not run["settled"]:
        return math.inf
    return run[metric]


def _worse(metric: str, run: dict[str, Any], clean: dict[str, Any]) -> Optional[float]:
    """Relative worsening of ``run`` against the clean run (None: not comparable)."""
    new, old = value(run, metric), value(clean, metric)
    if new is None or old is None:
        return None
    if math.isinf(new) or math.isinf(old):
        return math.inf if math.isinf(new) and not math.isinf(old) else None
    if old == 0:
        return None
    return (new - old) / abs(old)


def degrades(metric: str, run: dict[str, Any], clean: dict[str, Any]) -> bool:
    """Whether ``metric`` of ``run`` is worse than the clean run's (module docstring)."""
    w = _worse(metric, run, clean)
    if w is None or w <= DEGRADE_FRACTION:
        return False
    a = (run.get("stats") or {}).get(metric)
    b = (clean.get("stats") or {}).get(metric)
    if metric == "thd50" and a and b and a["n"] >= 2 and b["n"] >= 2:
        # Ensembles: also beyond the interval of the difference (Welch, 95 %).
        d = statistics.difference(a, b)
        return d is not None and d["ci95"][0] > 0.0
    if metric == "thd50":  # one run: beyond the clean window-to-window scatter
        hi = clean["thd50_range_a"][1]
        return hi is None or run["thd50"] > hi
    return True


def summarise(results: Sequence[dict[str, Any]], quick: bool = False) -> dict[str, Any]:
    """The runs by (fault, controller), and per fault the metrics that degrade."""
    by = {(r["fault"], r["controller"]): r for r in results}
    changes = {}
    for f in FAULTS[1:]:
        for c in CONTROLLERS:
            run, clean = by.get((f.key, c)), by.get(("clean", c))
            if run is None or clean is None:
                continue
            changes[f"{f.key}/{c}"] = {
                m: {"worse_by": _finite(_worse(m, run, clean)), "degrades": degrades(m, run, clean)}
                for m, *_ in METRICS
            }
    return {
        "quick": quick,
        "runs": list(results),
        "changes": changes,
        "degrade_fraction": DEGRADE_FRACTION,
    }


def _finite(x: Optional[float]) -> Optional[float]:
    return None if x is None or not math.isfinite(x) else x


__all__ = [
    "CONTROLLERS",
    "FAULTS",
    "MISMATCHES",
    "SENSOR_FAULTS",
    "Case",
    "Fault",
    "combine",
    "config",
    "degrades",
    "measure",
    "need",
    "needs",
    "run_case",
    "summarise",
    "tasks",
]
