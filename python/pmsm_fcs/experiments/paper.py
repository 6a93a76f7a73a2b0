"""The paper's experiments as a plan: which controller rows run which scenarios at which
sample times, how one run is configured, and the records (metrics per window and event) it
yields.

The rows are the paper's three controllers, MPCC (single-step, PI speed loop), IM MPCC (im,
N = 2, PI) and IM MPCC+DC (im, N = 2, ESO with the paper's gains), and three references the
paper does not show: an ESO with bandwidth gains, the IM search with accumulated instead of
terminal cost, and 2-step full enumeration. Steady state is also swept over the sample times
10, 20, 30 and 50 us. The metrics are those of spec §8 (:mod:`pmsm_fcs.experiments.records`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from .. import simulation as sim
from .. import sweep
from ..analysis import metrics
from . import ensemble, records, runs, scenarios
from . import settings as _settings
from .ensemble import Member
from .records import mean_abc
from .scenarios import Scenario

SAMPLE_TIMES = (10e-6, 20e-6, 30e-6, 50e-6)
TS_MAIN = 30e-6


@dataclass(frozen=True)
class Variant:
    """One controller of the comparison (current controller + speed loop)."""

    key: str
    label: str
    strategy: str
    horizon: int
    speed_loop: str
    eso: str = "paper"
    im_cost: str = "terminal"


VARIANTS = {
    v.key: v
    for v in (
        Variant("mpcc", "MPCC", "single", 1, "pi"),
        Variant("im", "IM MPCC", "im", 2, "pi"),
        Variant("im_dc", "IM MPCC+DC", "im", 2, "eso", "paper"),
        Variant("im_dc_bw", "IM MPCC+DC (ESO w0 = 5 alpha)", "im", 2, "eso", "bandwidth"),
        Variant("im_acc", "IM MPCC (accumulated cost)", "im", 2, "pi", im_cost="accumulated"),
        Variant("full2", "2-step MPCC (full enumeration)", "full", 2, "pi"),
    )
}
#: The paper's three controllers.
MAIN = ("mpcc", "im", "im_dc")
#: Rows of the steady-state tables (30 us), of the load-step tables, of the 50 Hz table.
STEADY = MAIN + ("im_dc_bw", "im_acc", "full2")
DYNAMIC = ("mpcc", "im", "im_dc", "im_dc_bw")
THD50HZ = MAIN + ("im_acc", "full2")

#: The paper's numbers (spec §10), to compare against, never to tune to. load_step_exp:
#: (e_max [rpm], t_c speed [s], t_c torque [s]); offsets_exp: (speed [rpm], torque [N m]).
PAPER: dict[str, dict[str, tuple[float, ...]]] = {
    "thd_sim": {
        "mpcc": (1.034, 1.046, 1.040),
        "im": (0.773, 0.796, 0.792),
        "im_dc": (0.737, 0.776, 0.759),
    },
    "thd_exp": {"mpcc": (10.552, 10.519, 10.538), "im": (8.012, 8.133, 8.087)},
    "offsets_exp": {"mpcc": (4.35, 0.28), "im": (2.31, 0.19)},
    "load_step_exp": {"im": (-8.32, 0.23, 0.045), "im_dc": (-4.19, 0.15, 0.022)},
}


# -- the plan --------------------------------------------------------------------------
def sweep_rows(quick: bool) -> tuple[str, ...]:
    """The controllers of the sample-time sweep."""
    return MAIN + (("im_acc",) if quick else ("im_acc", "full2"))


def plan(quick: bool) -> list[tuple[str, str, float]]:
    """The runs as (scenario, variant, ts), in execution order."""
    sweep = sweep_rows(quick)
    runs = [("steady", v, ts) for ts in SAMPLE_TIMES for v in sweep]
    runs += [("steady", v, TS_MAIN) for v in STEADY if v not in sweep]
    runs += [("thd50hz", v, TS_MAIN) for v in THD50HZ]
    runs += [("experiment", v, TS_MAIN) for v in DYNAMIC]
    runs += [("load_step", v, TS_MAIN) for v in DYNAMIC]
    return runs


#: (scenario, variant) pairs whose traces the figures need (at TS_MAIN).
FIGURE_RUNS = {
    ("steady", "mpcc"),
    ("steady", "im"),
    ("thd50hz", "mpcc"),
    ("thd50hz", "im"),
    ("experiment", "im"),
    ("experiment", "im_dc"),
    ("experiment", "im_dc_bw"),
    ("load_step", "im"),
    ("load_step", "im_dc"),
    ("load_step", "im_dc_bw"),
}


def config(scenario: Scenario, variant: Variant, ts: float) -> sim.SimConfig:
    """The simulation of one scenario with one controller row at sample time ``ts``."""
    return scenario.config(
        strategy=variant.strategy,
        horizon=variant.horizon,
        speed_loop=variant.speed_loop,
        eso=variant.eso,
        im_cost=variant.im_cost,
        ts=ts,
    )


# -- metrics ---------------------------------------------------------------------------
def evaluate(
    scenario: Scenario, variant: Variant, r: sim.Results, spreads: bool = True
) -> list[dict[str, Any]]:
    """The JSON records (one per steady window and one per load event) of one run
    (``spreads``: :func:`pmsm_fcs.experiments.records.window_metrics`)."""
    base = {
        "scenario": scenario.name,
        "variant": variant.key,
        "label": variant.label,
        "strategy": variant.strategy,
        "horizon": variant.horizon,
        "im_cost": variant.im_cost,
        "speed_loop": variant.speed_loop,
        "eso": variant.eso,
        "ts": r.ts,
    }
    return records.scenario_records(scenario, r, base, spreads)


# -- running ---------------------------------------------------------------------------
#: The reference member (theta_e0 = 0, the scenario's own noise seed): a one-member ensemble.
REFERENCE = (Member(0, 0.0, None),)


@dataclass(frozen=True)
class Job:
    """One ensemble of runs of the paper's scenarios (a sweep task's argument)."""

    scenario: str
    variant: str
    ts: float
    quick: bool
    engine: str
    keep_trace: bool = False
    members: tuple[Member, ...] = REFERENCE
    seed: int = ensemble.DEFAULT_SEED


def ensemble_records(
    per_member: Sequence[Sequence[dict[str, Any]]], settings: Optional[dict[str, Any]] = None
) -> list[dict[str, Any]]:
    """One record per window of the members' records: ensemble means in ``metrics``, their
    statistics in ``stats`` (with ``mean_abc`` for the per-phase THDs), and ``settings``
    (its ``window`` set to the record's)."""
    out = []
    for j, rec0 in enumerate(per_member[0]):
        m, st = ensemble.combine([p[j]["metrics"] for p in per_member])
        for key in ("thd50", "td"):
            pm = ensemble.phase_mean_stats(st, key)
            if pm is not None:
                st[key]["mean_abc"] = pm
        rec = dict(rec0, metrics=m, stats=st, n=len(per_member))
        if settings is not None:
            rec["settings"] = dict(settings, window=[rec0["t0"], rec0["t1"]])
        out.append(rec)
    return out


#: Control periods between the samples the figures keep of a trace (the speed-loop period).
FIGURE_DECIMATE = 10
#: Electrical-angle bins of the phase-current profile.
ANGLE_BINS = 72


def figure_data(scenario: Scenario, r: sim.Results) -> dict[str, Any]:
    """What the figures need of one member: decimated speed and torque (5 ms centred mean),
    full-rate speed over the last two electrical periods of each window, the harmonic
    amplitudes of i_a in each window (percent of the fundamental, the THD's window) and
    i_a against the electrical angle (mean, min, max in :data:`ANGLE_BINS` bins)."""
    d = FIGURE_DECIMATE
    n_mean = max(1, int(round(5e-3 / r.ts)))
    c = np.concatenate([[0.0], np.cumsum(r.T_e)])
    i = np.arange(len(r))
    lo, hi = np.maximum(i - n_mean // 2, 0), np.minimum(i + n_mean - n_mean // 2, len(r))
    torque = (c[hi] - c[lo]) / (hi - lo)
    out: dict[str, Any] = {
        "t": r.t[::d].copy(),
        "speed_rpm": sim.rad_s_to_rpm(r.w_m[::d]),
        "w_ref_rpm": sim.rad_s_to_rpm(r.w_ref[::d]),
        "torque_nm": torque[::d].copy(),
        "load_nm": r.T_L[::d].copy(),
        "windows": {},
    }
    p = r.metadata["motor"]["p"]
    for w in scenario.windows:
        rw = r.window(w.t0, w.t1)
        f1 = p * abs(float(np.mean(rw.w_m))) / sim.TWO_PI
        span = 2.0 / f1 if f1 > 0 else 0.02
        zoom = r.window(w.t1 - span, w.t1)
        entry: dict[str, Any] = {
            "t0": w.t0,
            "t1": w.t1,
            "f1_hz": f1,
            "zoom_t": zoom.t.copy(),
            "zoom_speed_rpm": sim.rad_s_to_rpm(zoom.w_m),
            "harmonics_pct": None,
            "thd_window_s": None,
        }
        res = metrics.thd(rw.i_a, 1.0 / r.ts, f1) if f1 > 0 else None
        if res is not None and res.valid:
            entry["harmonics_pct"] = 100.0 * res.harmonics / res.harmonics[0]
            entry["thd_window_s"] = res.window_s
        bins = np.floor((rw.theta_e % sim.TWO_PI) / sim.TWO_PI * ANGLE_BINS).astype(int)
        bins = np.clip(bins, 0, ANGLE_BINS - 1)
        counts = np.bincount(bins, minlength=ANGLE_BINS)
        prof = np.full((3, ANGLE_BINS), np.nan)
        have = counts > 0
        prof[0, have] = np.bincount(bins, rw.i_a, ANGLE_BINS)[have] / counts[have]
        for b in np.flatnonzero(have):
            vals = rw.i_a[bins == b]
            prof[1, b], prof[2, b] = vals.min(), vals.max()
        entry["angle_profile_a"] = prof
        out["windows"][w.name] = entry
    return out


def run_job(job: Job) -> dict[str, Any]:
    """Simulate one scenario with one controller row, once per ensemble member; the
    ensemble's records (and, if asked, every member's figure data)."""
    return runs.run_need(need(job))


def need(job: Job) -> runs.Need:
    """The ensemble of one row (:mod:`pmsm_fcs.experiments.runs`)."""
    base = config(scenarios.get(job.scenario, job.quick), VARIANTS[job.variant], job.ts)
    label = f"{job.scenario} {job.variant} {job.ts * 1e6:g}us"
    configs = tuple(m.apply(base) for m in job.members)
    measured = runs.measured_fraction(scenarios.get(job.scenario, job.quick))
    return runs.Need("paper", label, configs, measure, combine, job, measured)


def measure(job: Job, index: int, r: sim.Results) -> dict[str, Any]:
    """Member ``index``'s records (the sub-window spreads of member 0) and figure data."""
    scenario, variant = scenarios.get(job.scenario, job.quick), VARIANTS[job.variant]
    return {
        "records": evaluate(scenario, variant, r, spreads=index == 0),
        "periods": len(r),
        "figure": figure_data(scenario, r) if job.keep_trace else None,
    }


def combine(job: Job, per: list[dict[str, Any]]) -> dict[str, Any]:
    """The ensemble's records, periods and (if kept) the members' figure data."""
    base = config(scenarios.get(job.scenario, job.quick), VARIANTS[job.variant], job.ts)
    st = _settings.settings(base, job.members, job.seed)
    return {
        "records": ensemble_records([p["records"] for p in per], st),
        "periods": sum(p["periods"] for p in per),
        "trace": [p["figure"] for p in per] if job.keep_trace else None,
        "key": (job.scenario, job.variant),
    }


def summarise(outputs: Sequence[dict[str, Any]], quick: bool = False) -> dict[str, Any]:
    """The records of every row, the figure runs' traces by (scenario, variant), periods."""
    out: dict[str, Any] = {"records": [], "traces": {}, "periods": 0}
    for res in outputs:
        out["records"] += res["records"]
        out["periods"] += res["periods"]
        if res["trace"] is not None:
            out["traces"][tuple(res["key"])] = res["trace"]
    return out


def needs(quick: bool, engine: str, members: tuple[Member, ...], seed: int) -> list[runs.Need]:
    """The paper's runs (:func:`plan`) as ensembles."""
    return [need(t.arg) for t in tasks(quick, engine, members, seed)]


def tasks(
    quick: bool,
    engine: str,
    members: tuple[Member, ...] = REFERENCE,
    seed: int = ensemble.DEFAULT_SEED,
) -> list[sweep.Task]:
    """The paper's runs (:func:`plan`) as sweep tasks, one ensemble each."""
    out = []
    for name, key, ts in plan(quick):
        periods = scenarios.get(name, quick).t_end / ts * len(members)
        keep = ts == TS_MAIN and (name, key) in FIGURE_RUNS
        out.append(
            sweep.Task(
                run_job,
                Job(name, key, ts, quick, engine, keep, members, seed),
                cost=periods * 8.0 ** VARIANTS[key].horizon,
                label=f"{name} {key} {ts * 1e6:g}us",
            )
        )
    return out


def find_record(
    records: Sequence[dict], scenario: str, variant: str, window: str, ts: float = TS_MAIN
) -> Optional[dict]:
    """One whole record (metrics, stats, settings), or None."""
    for rec in records:
        key = (rec["scenario"], rec["variant"], rec["window"])
        if key == (scenario, variant, window) and abs(rec["ts"] - ts) < 1e-12:
            return rec
    return None


def find(
    records: Sequence[dict], scenario: str, variant: str, window: str, ts: float = TS_MAIN
) -> Optional[dict]:
    """The metrics (ensemble means) of one record, or None."""
    rec = find_record(records, scenario, variant, window, ts)
    return None if rec is None else rec["metrics"]


def steady_check(rec: Optional[dict]) -> tuple[bool, Optional[float]]:
    """(steady, worst mean speed deviation [rpm]) of a steady-window record: steady when
    every member's mean speed in the window is within the recovery band of the reference."""
    if rec is None:
        return False, None
    st = (rec.get("stats") or {}).get("speed_mean_dev_rpm")
    vals = st["values"] if st else [rec["metrics"]["speed_mean_dev_rpm"]]
    vals = [v for v in vals if v is not None]
    if not vals:
        return False, None
    worst = max(vals, key=abs)
    return abs(worst) <= scenarios.SPEED_BAND_RPM, worst


def sweep_steady(records: Sequence[dict], key: str) -> list[bool]:
    """Per sample time, whether the window of :func:`sweep_series` is steady."""
    return [steady_check(find_record(records, "steady", key, "load", ts))[0] for ts in SAMPLE_TIMES]


def sweep_series(records: Sequence[dict], key: str) -> dict[str, list]:
    """One controller's steady metrics (5 N m) over the sample times, for the figure."""
    out: dict[str, list] = {"thd50": [], "td": [], "f_sw_hz": [], "torque_std": []}
    for ts in SAMPLE_TIMES:
        m = find(records, "steady", key, "load", ts) or {}
        out["thd50"].append(mean_abc(m.get("thd50")))
        out["td"].append(mean_abc(m.get("td")))
        out["f_sw_hz"].append(m.get("f_sw_hz"))
        out["torque_std"].append(m.get("torque_ripple_std_nm"))
    return {k: [math.nan if v is None else v for v in vs] for k, vs in out.items()}


def _ci_at(stats: dict, *path: str) -> Any:
    """``stats[path...]["ci95"]``, or None where the path or the interval is missing."""
    node: Any = stats
    for p in path:
        node = node.get(p) if isinstance(node, dict) else None
    return None if node is None else node.get("ci95")


def sweep_errors(records: Sequence[dict], key: str) -> dict[str, list]:
    """The 95 % intervals ([lo, hi] or None) of :func:`sweep_series`' values."""
    out: dict[str, list] = {"thd50": [], "td": [], "f_sw_hz": [], "torque_std": []}
    for ts in SAMPLE_TIMES:
        rec = find_record(records, "steady", key, "load", ts)
        st = (rec or {}).get("stats") or {}
        out["thd50"].append(_ci_at(st, "thd50", "mean_abc"))
        out["td"].append(_ci_at(st, "td", "mean_abc"))
        out["f_sw_hz"].append(_ci_at(st, "f_sw_hz"))
        out["torque_std"].append(_ci_at(st, "torque_ripple_std_nm"))
    return out
