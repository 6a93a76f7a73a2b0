"""Many independent runs through an executor: one process, local processes, or Dask.

A sweep is a list of :class:`Task` s, each a module-level function and one picklable
argument (typically a frozen dataclass holding a :class:`~pmsm_fcs.simulation.SimConfig`
with :class:`~pmsm_fcs.simulation.Steps` profiles). :func:`run` hands them to an
:class:`Executor` (:mod:`pmsm_fcs.executors`: this process, local processes, or a Dask
cluster) and returns the results in task order, with a tqdm progress bar that counts work
(the tasks' ``cost``, :mod:`pmsm_fcs.progress`), not tasks.

The functions are pickled by reference and the arguments by value, and a task's result
depends on its argument only (simulations are deterministic, their noise is seeded by the
configuration), so a sweep gives identical results whichever executor ran it and in
whatever order the tasks finished.

:func:`simulate` is the simulation a task should call (:func:`pmsm_fcs.simulation.run`,
the closed loop of ``rust/sim``). With ``errors="collect"`` a failed task does not end the
sweep: its result is a :class:`Failed` that names the task and says what went wrong, and
the other tasks' results are kept.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, Optional

from .errors import ParameterError
from .executors import (
    DaskExecutor,
    Executor,
    Failed,
    ProcessExecutor,
    SerialExecutor,
    Task,
    WorkerDied,
    _check_workers,  # noqa: F401 (the names of before the split stay importable here)
    _distributed,  # noqa: F401
    _order,  # noqa: F401
    call,
    call_collecting,
    make_executor,
)
from .progress import Remaining

#: Names :func:`simulate` accepts for its engine, kept for compatibility: there is one
#: closed loop (Rust), and ``"auto"`` means it.
ENGINES = ("auto", "rust")
#: What :func:`run` does with a task that raises: stop the sweep, or keep going.
ERRORS = ("raise", "collect")


def run(
    tasks: Iterable[Task],
    executor: Optional[Executor] = None,
    progress: bool = True,
    desc: str = "sweep",
    errors: str = "raise",
    on_result: Optional[Any] = None,
) -> list[Any]:
    """Run every task; the results in task order.

    Parameters
    ----------
    tasks : iterable of Task
    executor : Executor, optional
        Default :class:`SerialExecutor`. It is not closed here (reuse it for more sweeps).
    progress : bool
        Show a tqdm bar. It counts work: a finished task adds its ``cost`` (predicted
        seconds of one core); the remaining time is :class:`pmsm_fcs.progress.Remaining`'s.
    desc : str
        The bar's label.
    errors : {"raise", "collect"}
        ``"raise"``: the first task that raises ends the sweep (in this process its own
        exception, from a worker a RuntimeError naming the task; a worker process that dies
        gives :class:`pmsm_fcs.executors.WorkerDied`, which names the task it ran and the
        signal). ``"collect"``: every task runs; a failed one's result is a
        :class:`Failed` naming it, the others are kept.
    on_result : callable, optional
        Called as ``on_result(index, result)`` when each task finishes (in this process),
        e.g. to store it before the sweep ends.
    """
    from tqdm import tqdm  # type: ignore[import-untyped]

    tasks = list(tasks)
    if not all(isinstance(t, Task) for t in tasks):
        bad = next(t for t in tasks if not isinstance(t, Task))
        raise ParameterError(f"tasks contains {bad!r}, not allowed: expected Task objects")
    if errors not in ERRORS:
        raise ParameterError(f"errors = {errors!r} is not allowed: expected one of {ERRORS}")
    if errors == "collect":
        tasks = [Task(call_collecting, t, t.cost, t.label or t.fn.__name__) for t in tasks]
    executor = SerialExecutor() if executor is None else executor
    results: list[Any] = [None] * len(tasks)
    done = [False] * len(tasks)
    total = float(sum(t.cost for t in tasks))
    remaining = Remaining(total)
    fmt = "{desc}: {percentage:3.0f}% |{bar}| {n:.0f}/{total:.0f} work [{elapsed}{postfix}]"
    with tqdm(total=total, desc=desc, disable=not progress, bar_format=fmt) as bar:
        for i, result in executor.imap(tasks):
            results[i], done[i] = result, True
            if on_result is not None:
                on_result(i, result)
            bar.update(min(tasks[i].cost, total - bar.n))  # float sums may overshoot
            left = remaining.update(tasks[i].cost, bar.format_dict["elapsed"])
            if left is not None:
                bar.set_postfix_str(f"< {tqdm.format_interval(left)} left", refresh=False)
    if not all(done):  # an executor that lost a task must not pass silently
        raise RuntimeError(f"sweep lost {done.count(False)} of {len(tasks)} tasks")
    return results


def engine_name(engine: str = "auto") -> str:
    """The engine :func:`simulate` uses: always ``"rust"`` (the only closed loop; the
    argument is kept for compatibility and accepts ``"auto"`` or ``"rust"``)."""
    if engine not in ENGINES:
        raise ParameterError(
            f"engine = {engine!r} is not allowed: expected one of {ENGINES} (there is one "
            "closed loop, in Rust)"
        )
    return "rust"


def simulate(config: Any, engine: str = "auto") -> Any:
    """One closed-loop run of ``config`` (:func:`pmsm_fcs.simulation.run`); ``engine`` is
    checked (see :func:`engine_name`) and otherwise ignored."""
    from .simulation import run as run_simulation

    engine_name(engine)
    return run_simulation(config)


@dataclass(frozen=True)
class SimJob:
    """A closed-loop run as a sweep task's argument: a configuration (and an engine name,
    kept for compatibility: ``"auto"`` or ``"rust"``)."""

    config: Any
    engine: str = "auto"


def simulate_summary(job: SimJob) -> dict[str, Any]:
    """Run ``job`` and reduce it to a small dict (a ready-made sweep task function).

    Keys: ``label``, ``periods``, ``f_sw_hz`` (whole run), ``i_d_rms_error_a``,
    ``i_q_rms_error_a``, ``w_m_final`` [rad/s], ``limited`` (decisions that used the limit
    fallback) and ``sha256``, a digest of every logged array, so that two sweeps can be
    compared bit for bit without shipping the arrays.
    """
    import hashlib

    import numpy as np

    from . import metrics

    r = simulate(job.config, job.engine)
    digest = hashlib.sha256()
    for name, a in r.arrays().items():
        digest.update(name.encode())
        digest.update(np.ascontiguousarray(a).tobytes())
    return {
        "label": job.config.label,
        "periods": len(r),
        "f_sw_hz": metrics.switching_frequency(r.state, r.ts),
        "i_d_rms_error_a": metrics.rms_error(r.i_d, r.i_d_ref),
        "i_q_rms_error_a": metrics.rms_error(r.i_q, r.i_q_ref),
        "w_m_final": float(r.w_m[-1]),
        "limited": int(np.count_nonzero(r.limited)),
        "sha256": digest.hexdigest(),
    }


__all__ = [
    "ENGINES",
    "ERRORS",
    "DaskExecutor",
    "Executor",
    "Failed",
    "ProcessExecutor",
    "SerialExecutor",
    "SimJob",
    "Task",
    "WorkerDied",
    "call",
    "call_collecting",
    "engine_name",
    "make_executor",
    "run",
    "simulate",
    "simulate_summary",
]
