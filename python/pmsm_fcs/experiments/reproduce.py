"""``pmsm-fcs reproduce`` as a function: run the paper's plan and the studies beyond it as one
sweep, then write ``results.json``, the figures and ``report.md``.

The plan (:mod:`pmsm_fcs.experiments.plan`) lists every section's ensembles; each ensemble
is one task of one sweep (:mod:`pmsm_fcs.sweep`), its members in one batch call, and a run
two sections need is made once. Local processes by default, one process with ``workers=1``,
a Dask cluster with ``scheduler="tcp://host:port"``; the results do not depend on which.
With ``cache``, entries whose complete settings did not change are reused. Beyond the paper:
THD against switching frequency (:mod:`pmsm_fcs.experiments.pareto`), how often IM picks the
exact search's vector (:mod:`pmsm_fcs.experiments.agreement`), and what degrades under model
mismatch and sensor faults (:mod:`pmsm_fcs.experiments.robustness`). The text and figures
are rendered by :mod:`pmsm_fcs.report`; nothing is fitted to the paper.
"""

from __future__ import annotations

import json
import time
from functools import partial
from pathlib import Path
from typing import Any, Optional

from .. import outputs, sweep
from ..errors import ParameterError
from . import (
    agreement,
    ensemble,
    pareto,
    plan,
    regime,
    rig,
    robustness,
    scenarios,
    sensitivity,
    yardstick,
)
from .cache import Cache
from .paper import PAPER, SAMPLE_TIMES, VARIANTS, sweep_rows, sweep_series

#: The studies beyond the paper, in report order: (name, module).
STUDIES = (
    ("pareto", pareto),
    ("agreement", agreement),
    ("robustness", robustness),
    ("sensitivity", sensitivity),
    ("yardstick", yardstick),
    ("regime", regime),
    ("rig", rig),
)
#: The studies whose runs are ensembles (agreement counts decisions of single runs).
ENSEMBLE_STUDIES = ("pareto", "robustness", "sensitivity", "yardstick", "regime", "rig")


def check_ensemble(n: Any, seed: Any) -> None:
    """Raise :class:`ParameterError` unless ``n`` is an integer >= 1 and ``seed`` >= 0."""
    for name, value, low in (("ensemble", n, 1), ("seed", seed, 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ParameterError(f"{name} = {value!r} is not allowed: expected an integer >= {low}")


def execute(
    quick: bool,
    show_progress: bool = True,
    executor: Optional[sweep.Executor] = None,
    engine: str = "auto",
    ensemble_n: Optional[int] = None,
    seed: int = ensemble.DEFAULT_SEED,
    cache: Any = None,
) -> dict[str, Any]:
    """Run everything as one sweep (:func:`pmsm_fcs.experiments.plan.execute`).

    ``ensemble_n`` members per run (default :func:`pmsm_fcs.experiments.ensemble.default_n`)
    drawn with ensemble seed ``seed``; ``cache``: a directory (or
    :class:`~pmsm_fcs.experiments.cache.Cache`) whose entries are reused and where new
    ones are stored. Returns a dict with ``records`` (the paper's runs), ``traces`` (per
    figure run, the figure data of every member), ``periods`` (of the distinct runs behind
    the results, each once), ``engine``, ``ensemble`` (n, seed, the rule, the members),
    ``timings`` and one summary per study (``pareto``, ``agreement``, ``robustness``,
    ``sensitivity``).
    """
    n = ensemble.default_n(quick) if ensemble_n is None else ensemble_n
    check_ensemble(n, seed)
    members = ensemble.members(n, seed)
    engine = sweep.engine_name(engine)  # decided here, so every worker runs the same loop
    if cache is not None and not isinstance(cache, Cache):
        cache = Cache(cache)
    entries, timings = plan.execute(quick, members, seed, engine, executor, show_progress, cache)
    base = plan.SECTIONS[0].summarise(entries["paper"], quick)
    out: dict[str, Any] = {
        "records": base["records"],
        "traces": base["traces"],
        "periods": timings["periods_distinct"],
        "engine": engine,
        "timings": timings,
        "ensemble": {
            "n": n,
            "seed": seed,
            "rule": ensemble.RULE,
            "interval": "95 % Student t-interval of the mean (ddof = 1); differences: Welch",
            "theta_e0": [m.theta_e0 for m in members],
            "noise_seeds": [m.noise_seed for m in members],
        },
    }
    for section in plan.SECTIONS[1:]:
        used = (out[name] for name in section.uses)
        out[section.name] = section.summarise(entries[section.name], quick, *used)
    return out


def reproduce(
    out: Any = "reproduce",
    quick: bool = False,
    show_progress: bool = True,
    workers: Optional[int] = None,
    scheduler: Optional[str] = None,
    engine: str = "auto",
    ensemble_n: Optional[int] = None,
    seed: int = ensemble.DEFAULT_SEED,
    cache: Any = None,
) -> Path:
    """Run everything; write ``report.md``, ``results.json`` and the figures into ``out``.

    ``workers`` and ``scheduler`` choose the executor (:func:`pmsm_fcs.sweep.make_executor`),
    ``engine`` the closed loop (:func:`pmsm_fcs.sweep.engine_name`), ``ensemble_n`` and
    ``seed`` the ensembles, ``cache`` a directory of reusable entries (:func:`execute`).
    """
    from .. import __version__
    from ..report.paper import markdown

    out_dir = outputs.check_dir("out", out)  # before the work, not after it
    check_ensemble(ensemble.default_n(quick) if ensemble_n is None else ensemble_n, seed)
    store = None if cache is None else Cache(cache)  # before the work, too
    start = time.perf_counter()
    with sweep.make_executor(workers, scheduler) as executor:
        res = execute(quick, show_progress, executor, engine, ensemble_n, seed, store)
        executor_text = executor.description
        serial = isinstance(executor, sweep.SerialExecutor)
    # Everything is written into a staging folder and moved into out_dir only when all of it
    # was written: a full disk or an interruption leaves the previous results whole.
    with outputs.staged_dir(out_dir) as stage:
        _write(stage, res, quick, executor_text, start, __version__, markdown, not serial)
    return out_dir


def _figures_beside(fn: Any, *args: Any) -> Any:
    """``fn(*args)`` in a second process, as a future (``fork`` where the platform has it:
    the figures of the closed-loop runs are half of the report's drawing, about 10 s of a
    full run on one core, and the machine's other core is idle by then); ``None`` where
    no such process can be made, and the caller draws them itself."""
    import concurrent.futures
    import multiprocessing

    if "fork" not in multiprocessing.get_all_start_methods():
        return None
    pool = concurrent.futures.ProcessPoolExecutor(1, multiprocessing.get_context("fork"))
    future = pool.submit(fn, *args)
    pool.shutdown(wait=False)
    return future


def _write(
    out_dir: Path,
    res: dict[str, Any],
    quick: bool,
    executor_text: str,
    start: float,
    version: str,
    markdown: Any,
    beside: bool = False,
) -> None:
    """The figures, ``results.json`` and ``report.md`` of one reproduction, into ``out_dir``
    (with ``beside``, the closed-loop figures in a second process meanwhile)."""
    from ..report.figures import (
        pareto_figure,
        report_figures,
        robustness_figure,
        sensitivity_figure,
        subwindow_figure,
        sweep_figure,
    )
    from .paper import STEADY, find_record, steady_check, sweep_errors, sweep_steady
    from .scenarios import SPEED_BAND_RPM

    drawing = time.perf_counter()
    records_ = res["records"]
    labels = {k: v.label for k, v in VARIANTS.items()}
    closed_loop = (out_dir, res["traces"], partial(scenarios.get, quick=quick), labels,
                   SPEED_BAND_RPM)  # fmt: skip
    pending = _figures_beside(report_figures, *closed_loop) if beside else None
    files = {} if pending is not None else report_figures(*closed_loop)
    series = {VARIANTS[k].label: sweep_series(records_, k) for k in sweep_rows(quick)}
    errors = {VARIANTS[k].label: sweep_errors(records_, k) for k in sweep_rows(quick)}
    ts_us = [ts * 1e6 for ts in SAMPLE_TIMES]
    steady = {VARIANTS[k].label: sweep_steady(records_, k) for k in sweep_rows(quick)}
    files["sweep"] = sweep_figure(out_dir / "ts_sweep.png", ts_us, series, errors, steady)
    rows = []
    for k in STEADY:
        rec = find_record(records_, "steady", k, "load")
        note = "" if steady_check(rec)[0] else " (not steady)"
        rows.append((VARIANTS[k].label + note, rec))
    files["subwindows"] = subwindow_figure(
        out_dir / "thd_spread.png",
        [(label, rec) for label, rec in rows if rec is not None],
        "THD50 at 1000 rpm, 5 N m, 30 us: spread over the ensemble and over one run's sub-windows",
    )
    pa = res["pareto"]
    pareto_labels = {c.key: c.label for c in pareto.CURVES if c.key in pa["curves"]}
    files["pareto"] = pareto_figure(out_dir / "pareto.png", pa["points"], pa["fronts"],
                                    pareto_labels)  # fmt: skip
    rb = res["robustness"]
    files["robustness"] = robustness_figure(
        out_dir / "robustness.png",
        [(f.key, f.label) for f in robustness.FAULTS],
        {k: v[0] for k, v in robustness.CONTROLLERS.items()},
        {(r["fault"], r["controller"]): r for r in rb["runs"]},
        [
            ("thd50", "THD50 [%]"),
            ("i_rms_error_a", "current error [A]"),
            ("e_max_abs_rpm", "|e_max| [rpm]"),
        ],
    )
    se = res["sensitivity"]
    files["sensitivity"] = sensitivity_figure(
        out_dir / "sensitivity.png",
        se["points"],
        se["loops"],
        {"IM": PAPER["load_step_exp"]["im"][0], "IM+DC": PAPER["load_step_exp"]["im_dc"][0]},
        sim_default_alpha_hz(),
    )
    from ..report.figures.yardstick import regime_figure, yardstick_figure

    files["yardstick"] = yardstick_figure(out_dir / "yardstick.png", res["yardstick"])
    files["regime"] = regime_figure(out_dir / "regime.png", res["regime"])
    from ..report.figures.step import step_figure, step_summary

    files["foc_step"] = step_figure(out_dir / "foc_step.png")
    res["foc_step"] = step_summary()
    if pending is not None:
        files = {**pending.result(), **files}
    figures = {k: v[0] for k, v in files.items()}
    elapsed = time.perf_counter() - start
    doc = {
        "version": version,
        "quick": quick,
        "elapsed_s": elapsed,
        "periods_simulated": res["periods"],
        "executor": executor_text,
        "engine": res["engine"],
        "timings": dict(res["timings"], elapsed_s=elapsed, figures_s=elapsed - (drawing - start)),
        "paper": PAPER,
        "ensemble": res["ensemble"],
        "files": sorted(name for pair in files.values() for name in pair),
        "scenarios": {n: scenarios.get(n, quick).to_dict() for n in scenarios.names()},
        "runs": records_,
        **{name: res[name] for name, _ in STUDIES},
        "foc_step": res["foc_step"],
    }
    (out_dir / "results.json").write_text(json.dumps(doc, indent=1))
    run_info = {"executor": executor_text, "engine": res["engine"], "timings": doc["timings"]}
    text = markdown(records_, figures, quick, elapsed, res["periods"], res, run_info)
    (out_dir / "report.md").write_text(text)


def sim_default_alpha_hz() -> float:
    """The speed-loop bandwidth of the paper's rows [Hz]."""
    from ..simulation import DEFAULT_ALPHA, TWO_PI

    return DEFAULT_ALPHA / TWO_PI
