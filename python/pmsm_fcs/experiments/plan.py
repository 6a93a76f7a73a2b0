"""The reproduction's plan: its sections in report order, and the execution that runs
every section's ensembles as one sweep, each distinct run once, with the cache.

A section is a name, a ``needs(quick, engine, members, seed)`` that lists its ensembles
(:class:`pmsm_fcs.experiments.runs.Need`) and a ``summarise(entries, quick, *used)`` that
turns its entries (and the summaries of the earlier sections it ``uses``) into what
``results.json`` holds under its name. :data:`SECTIONS` is the
registry; a new section (say, a comparison against FOC + SVPWM) is one more
:class:`Section` there, with its module beside the others, and a report text in
:mod:`pmsm_fcs.report`.

:func:`execute` asks every section for its needs, takes what the cache has
(:mod:`pmsm_fcs.experiments.cache`), merges the rest into units that share runs
(:func:`pmsm_fcs.experiments.runs.units`), predicts each unit's work from one short
calibration run per controller, runs the units as one sweep and stores each entry as soon
as its unit finishes (so a run that dies keeps what finished). ``timings`` says, per
section, the seconds of worker time spent on it (its simulations and its measures), the
periods simulated for it, its ensembles and how many were reused from the cache or shared
with another section.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Callable, Optional

from .. import sweep
from ..executors import _one_blas_thread
from . import (
    agreement,
    ensemble,
    paper,
    pareto,
    regime,
    rig,
    robustness,
    runs,
    sensitivity,
    yardstick,
)
from .cache import Cache, identity


@dataclass(frozen=True)
class Section:
    """One section of the reproduction (module docstring)."""

    name: str
    needs: Callable[[bool, str, tuple[ensemble.Member, ...], int], list[runs.Need]]
    summarise: Callable[..., Any]
    #: Earlier sections whose summaries ``summarise`` also takes, in this order (the
    #: yardstick reads the Pareto study's FCS points instead of running them again).
    uses: tuple[str, ...] = ()


#: The sections in report order: the paper's runs, then the studies beyond the paper.
SECTIONS: tuple[Section, ...] = (
    Section("paper", paper.needs, paper.summarise),
    Section("pareto", pareto.needs, pareto.summarise),
    Section("agreement", agreement.needs, agreement.summarise),
    Section("robustness", robustness.needs, robustness.summarise),
    Section("sensitivity", sensitivity.needs, sensitivity.summarise),
    Section("yardstick", yardstick.needs, yardstick.summarise, ("pareto",)),
    Section("regime", regime.needs, regime.summarise),
    Section("rig", rig.needs, rig.summarise),
)


def execute(
    quick: bool,
    members: tuple[ensemble.Member, ...],
    seed: int,
    engine: str,
    executor: Optional[sweep.Executor] = None,
    show_progress: bool = True,
    cache: Optional[Cache] = None,
    sections: Sequence[Section] = SECTIONS,
) -> tuple[dict[str, list[Any]], dict[str, Any]]:
    """Every section's entries (``{name: [entry per need]}``) and the ``timings``."""
    threads = None if isinstance(executor, sweep.SerialExecutor) or executor is None else 1
    needs = {s.name: s.needs(quick, engine, members, seed) for s in sections}
    ident = identity() if cache is not None else ""
    entries: dict[str, list[Any]] = {name: [None] * len(ns) for name, ns in needs.items()}
    where: dict[int, tuple[str, int, str]] = {}
    todo: list[runs.Need] = []
    timings = {name: _blank(len(ns)) for name, ns in needs.items()}
    for name, ns in needs.items():
        for k, need in enumerate(ns):
            key = runs.need_key(need, ident) if cache is not None else ""
            got = cache.get(key) if cache is not None else None
            if got is not None:
                entries[name][k] = got
                timings[name]["reused"] += 1
                continue
            where[id(need)] = (name, k, key)
            todo.append(need)
    t0 = time.perf_counter()
    units = runs.units(todo, threads)
    # Timed as the workers run: the numeric libraries on one thread (a multi-threaded BLAS on
    # a busy machine made the THD 27 times slower in this process than in a worker).
    with _one_blas_thread():
        cost = runs.calibrate([u.configs[0] for u in units]) if units else {}
    calibration_s = time.perf_counter() - t0
    tasks = [sweep.Task(runs.run_unit, u, runs.work(u, cost), u.label) for u in units]
    for u, task in zip(units, tasks):
        owner = where[id(u.uses[0][0])][0]
        timings[owner]["predicted_s"] += task.cost
        for need, _ in u.uses[1:]:  # their runs are made for the unit's first need
            timings[where[id(need)][0]]["shared"] += 1

    def store(i: int, res: dict[str, Any]) -> None:
        unit = units[i]
        owner = where[id(unit.uses[0][0])][0]
        t = timings[owner]
        t["periods"] += res["periods"]
        t["wall_s"] += res["sim"]["wall_s"]
        t["cpu_s"] += res["sim"]["cpu_s"]
        for (need, _), out, spent in zip(unit.uses, res["outputs"], res["measure"]):
            name, k, key = where[id(need)]
            entries[name][k] = out
            timings[name]["wall_s"] += spent["wall_s"]
            timings[name]["cpu_s"] += spent["cpu_s"]
            if cache is not None:
                cache.put(key, out)

    sweep.run(tasks, executor, show_progress, desc="reproduce", on_result=store)
    distinct = {
        runs.run_key(c): c.n_periods for ns in needs.values() for n in ns for c in n.configs
    }
    return entries, {
        "sections": timings,
        "calibration_s": calibration_s,
        "periods_distinct": sum(distinct.values()),
        "runs_distinct": len(distinct),
        "cache": None if cache is None else str(cache.dir),
    }


def _blank(n: int) -> dict[str, Any]:
    return {"ensembles": n, "reused": 0, "shared": 0, "periods": 0, "wall_s": 0.0, "cpu_s": 0.0,
            "predicted_s": 0.0}  # fmt: skip


__all__ = ["SECTIONS", "Section", "execute"]
