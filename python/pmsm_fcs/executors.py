"""Where a sweep's tasks run: one process, local processes, or Dask (:mod:`pmsm_fcs.sweep`).

- :class:`SerialExecutor`: in this process, one after the other (``workers=1``);
- :class:`ProcessExecutor`: local processes (``concurrent.futures.ProcessPoolExecutor``,
  ``os.cpu_count()`` workers by default); a worker that dies (killed by a signal, out of
  memory) ends the sweep with a :class:`WorkerDied` that names the task it was running,
  the signal, and carries the results of the tasks that finished;
- :class:`DaskExecutor`: a Dask distributed cluster at a scheduler address
  (``tcp://host:port``); needs the optional dependency ``dask[distributed]``
  (``pip install 'pmsm-fcs[dask]'``), imported only when asked for. Every worker must have
  the same pmsm-fcs installed.

A :class:`Task` is a module-level function and one picklable argument; the functions are
pickled by reference and the arguments by value.
"""

from __future__ import annotations

import os
import signal
from abc import ABC, abstractmethod
from collections.abc import Iterator, Sequence
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from typing import Any, Callable, Optional

from .errors import ParameterError


@dataclass(frozen=True)
class Task:
    """One unit of work: ``fn(arg)``.

    Parameters
    ----------
    fn : callable
        A module-level function (so that it pickles by reference).
    arg : object
        Its only argument; must pickle.
    cost : float
        Cost estimate (for :func:`pmsm_fcs.sweep.run`'s progress bar: predicted seconds of
        one core); the executors start the dearest tasks first, so that two workers do not
        wait on one long task at the end.
    label : str
        Names the task in error messages.
    """

    fn: Callable[[Any], Any]
    arg: Any
    cost: float = 1.0
    label: str = ""


def call(task: Task) -> Any:
    """Run one task (the function the executors ship to their workers)."""
    return task.fn(task.arg)


@dataclass(frozen=True)
class Failed:
    """The result of a task that raised, under ``errors="collect"``.

    Attributes
    ----------
    label : str
        The task's label (or its function's name).
    error : str
        The exception's class and message, e.g. ``"ParameterError: t_load[633] = ..."``.
    """

    label: str
    error: str

    def __str__(self) -> str:
        return f"sweep task {self.label!r} failed: {self.error}"


def call_collecting(task: Task) -> Any:
    """:func:`call`, with an exception turned into a :class:`Failed` result."""
    try:
        return call(task)
    except Exception as exc:  # the sweep keeps going and reports this task by name
        return Failed(task.label or task.fn.__name__, f"{type(exc).__name__}: {exc}")


class Executor(ABC):
    """Runs tasks; :meth:`imap` yields ``(index, result)`` as tasks finish."""

    #: Short description for reports ("serial", "4 local processes", "dask at ...").
    description: str = ""

    @abstractmethod
    def imap(self, tasks: Sequence[Task]) -> Iterator[tuple[int, Any]]:
        """Run ``tasks``; yield ``(index into tasks, result)`` in completion order."""

    def close(self) -> None:  # noqa: B027 (optional hook: most executors hold nothing)
        """Release workers or connections (idempotent)."""

    def abort(self) -> None:
        """Stop at once, abandoning unfinished work (after Ctrl-C, SIGTERM or an error)."""
        self.close()

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, exc_type: Any, *exc: Any) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


def _order(tasks: Sequence[Task]) -> list[int]:
    """Submission order: dearest first, ties in task order."""
    return sorted(range(len(tasks)), key=lambda i: (-tasks[i].cost, i))


def _failed(task: Task, exc: BaseException) -> RuntimeError:
    return RuntimeError(f"sweep task {task.label or task.fn.__name__!r} failed: {exc!r}")


def _one_blas_thread() -> Any:
    """Limit this process's numeric libraries to one thread, if ``threadpoolctl`` is there.

    The environment variables of :data:`_WORKER_ENV` act only before numpy loads, too late
    in this process; threadpoolctl changes the running libraries. Without it, nothing is
    changed (measured: a serial ``reproduce --quick`` took 19 s instead of 9.5 s on a busy
    2-core machine, OpenBLAS's idle threads competing for the cores).
    """
    try:
        from threadpoolctl import threadpool_limits  # type: ignore[import-not-found,import-untyped,unused-ignore]
    except ImportError:
        return nullcontext()
    return threadpool_limits(limits=1)


class SerialExecutor(Executor):
    """Everything in this process, in task order (no pickling)."""

    description = "serial (1 process)"

    def imap(self, tasks: Sequence[Task]) -> Iterator[tuple[int, Any]]:
        with _one_blas_thread():
            for i, task in enumerate(tasks):
                yield i, call(task)


#: Thread counts of the numeric libraries in worker processes: the processes are the
#: parallelism. (OpenBLAS's own threads, one set per process, spin while they wait and
#: made a 2-process sweep on a busy 2-core machine 20 times slower than one process.)
#: And glibc's allocator keeps freed blocks up to 32 MiB in the heap instead of returning
#: them to the kernel: each task's traces (about 0.2 KB a drive-period) are then the last
#: task's memory again, not fresh pages the kernel faults in and clears (measured: a
#: 16-drive batch of 1 M drive-periods, repeated in one process, 0.375 -> 0.272 us a
#: drive-period). Other C libraries ignore the two variables.
_WORKER_ENV = {
    "OPENBLAS_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "MALLOC_MMAP_THRESHOLD_": str(32 << 20),
    "MALLOC_TRIM_THRESHOLD_": str(1 << 30),
}


@contextmanager
def _worker_environment() -> Iterator[None]:
    """Set :data:`_WORKER_ENV` (where the user has not) while worker processes start."""
    added = {k: v for k, v in _WORKER_ENV.items() if k not in os.environ}
    os.environ.update(added)
    try:
        yield
    finally:
        for k in added:
            os.environ.pop(k, None)


class ProcessExecutor(Executor):
    """Local worker processes (``concurrent.futures.ProcessPoolExecutor``).

    The workers are spawned (fresh interpreters, not forks), with the numeric libraries
    limited to one thread each (:data:`_WORKER_ENV`, unless set in the environment).

    Parameters
    ----------
    workers : int, optional
        Number of processes; default ``os.cpu_count()``.
    """

    def __init__(self, workers: Optional[int] = None) -> None:
        cpus = os.cpu_count() or 1
        asked = _check_workers(cpus if workers is None else workers)
        #: More processes than CPUs only cost memory (each holds an interpreter and numpy).
        self.workers = min(asked, cpus)
        self.capped = self.workers < asked
        self.description = f"{self.workers} local processes" + (
            f" (asked for {asked}: capped at the {cpus} CPUs)" if self.capped else ""
        )
        self._pool: Any = None
        self._started: Any = None

    def imap(self, tasks: Sequence[Task]) -> Iterator[tuple[int, Any]]:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed
        from concurrent.futures.process import BrokenProcessPool

        ctx = multiprocessing.get_context("spawn")
        if self._pool is None:
            self._started = ctx.SimpleQueue()
            self._pool = ProcessPoolExecutor(
                max_workers=max(1, min(self.workers, len(tasks))),  # no idle processes
                mp_context=ctx,
                initializer=_worker_init,
                initargs=(self._started,),
            )
        while not self._started.empty():  # reports of an earlier sweep on this pool
            self._started.get()
        # The pool starts its processes on the first submissions: inside the environment.
        with _worker_environment():
            futures = {self._pool.submit(_call_reporting, i, tasks[i]): i for i in _order(tasks)}
        finished: dict[int, Any] = {}
        try:
            for fut in as_completed(futures):
                i = futures[fut]
                exc = fut.exception()
                if isinstance(exc, BrokenProcessPool):
                    raise self._died(tasks, finished) from None
                if exc is not None:
                    raise _failed(tasks[i], exc) from exc
                finished[i] = fut.result()
                yield i, finished[i]
        finally:
            for fut in futures:
                fut.cancel()

    def _died(self, tasks: Sequence[Task], finished: dict[int, Any]) -> WorkerDied:
        """The :class:`WorkerDied` of a broken pool: which tasks were running in which
        process, and how each process ended (a negative exit code is the signal)."""
        started: dict[int, int] = {}
        while not self._started.empty():
            i, pid = self._started.get()
            started[i] = pid
        procs = dict(getattr(self._pool, "_processes", None) or {})
        for proc in procs.values():
            proc.join(timeout=5)
        running = [(i, pid) for i, pid in started.items() if i not in finished]
        ends = {pid: _how_it_ended(p.exitcode) for pid, p in procs.items()}
        # The process that broke the pool is the one that did not end by the pool's own
        # SIGTERM (the pool terminates the others once one has died).
        culprits = [(i, pid) for i, pid in running if procs.get(pid) is not None
                    and procs[pid].exitcode != -signal.SIGTERM] or running  # fmt: skip
        died = [(tasks[i].label or tasks[i].fn.__name__, pid, ends.get(pid, "unknown"))
                for i, pid in culprits]  # fmt: skip
        if not died:  # a worker that ended before it started a task (e.g. at its start-up)
            died = [("(none started)", pid, how) for pid, how in ends.items()]
        return WorkerDied(died, finished, len(tasks))

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def abort(self) -> None:
        """Terminate the workers now: a running task is not waited for (its result is
        abandoned), so Ctrl-C or SIGTERM ends the sweep within a second, no process left."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        # The pool has no public terminate; its processes are in _processes (CPython 3.9+).
        processes = list(getattr(pool, "_processes", {}).values())
        for proc in processes:
            proc.terminate()
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in processes:
            proc.join(timeout=5)


#: In a worker process: where it reports the task it starts (set by :func:`_worker_init`).
_STARTED: Any = None


def _worker_init(started: Any = None) -> None:
    """In each worker: Ctrl-C reaches the whole process group, but only the parent acts on
    it (it terminates the workers); a worker ignores SIGINT instead of printing a traceback.
    ``started`` is the queue on which the worker reports each task it starts."""
    global _STARTED
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _STARTED = started


def _call_reporting(index: int, task: Task) -> Any:
    """:func:`call` in a worker, after reporting ``(index, pid)``: if the process dies, the
    parent knows which task it was running."""
    if _STARTED is not None:
        _STARTED.put((index, os.getpid()))
    return call(task)


def _how_it_ended(exitcode: Optional[int]) -> str:
    """A process's end in words: ``killed by signal SIGKILL (9)``, ``exit code 1``."""
    if exitcode is None:
        return "still running"
    if exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = "signal"
        hint = " (the kernel's out-of-memory killer sends it, too)" if -exitcode == 9 else ""
        return f"killed by signal {name} ({-exitcode}){hint}"
    return f"exit code {exitcode}"


class WorkerDied(RuntimeError):
    """A worker process ended while running a task (killed by a signal, out of memory).

    Attributes
    ----------
    running : list of (label, pid, how)
        The task(s) the dead process was running, its pid and how it ended.
    finished : dict
        ``{task index: result}`` of the tasks that had finished: kept, not lost.
    total : int
        The number of tasks of the sweep.
    """

    def __init__(self, running: list[tuple[str, int, str]], finished: dict[int, Any],
                 total: int) -> None:  # fmt: skip
        self.running, self.finished, self.total = running, finished, total
        what = "; ".join(f"task {label!r} in worker process {pid}, {how}"
                         for label, pid, how in running) or "a worker process died"  # fmt: skip
        super().__init__(
            f"sweep stopped: {what}; {len(finished)} of {total} tasks had finished (their "
            "results are kept)"
        )


def _distributed() -> Any:
    """The ``distributed`` package, or an error that says how to install it."""
    try:
        import distributed
    except ImportError as exc:
        raise ModuleNotFoundError(
            "scheduler given, but the Dask executor needs the optional dependency "
            "dask[distributed], which is not installed: pip install 'pmsm-fcs[dask]'",
            name="distributed",
        ) from exc
    return distributed


class DaskExecutor(Executor):
    """Tasks on a Dask distributed cluster.

    Parameters
    ----------
    scheduler : str
        The scheduler's address, e.g. ``tcp://10.0.0.5:8786`` (what ``dask scheduler``
        prints, or ``LocalCluster().scheduler_address``).
    timeout : float
        Seconds to wait for the connection.

    Raises
    ------
    ParameterError
        For an address without a protocol (``tcp://``).
    ConnectionError
        When no scheduler answers at the address within ``timeout``.
    ModuleNotFoundError
        When ``distributed`` is not installed.
    """

    def __init__(self, scheduler: str, timeout: float = 30.0) -> None:
        if not isinstance(scheduler, str) or "://" not in scheduler:
            raise ParameterError(
                f"scheduler = {scheduler!r} is not allowed: expected an address such as "
                "'tcp://host:8786'"
            )
        distributed = _distributed()
        self.scheduler = scheduler
        try:
            self._client = distributed.Client(scheduler, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise ConnectionError(
                f"scheduler = {scheduler!r}: no Dask scheduler answered within {timeout:g} s "
                f"({exc})"
            ) from exc
        self.description = f"Dask cluster at {scheduler}"

    def imap(self, tasks: Sequence[Task]) -> Iterator[tuple[int, Any]]:
        distributed = _distributed()
        order = _order(tasks)
        # pure=False: never let Dask merge two tasks that happen to hash alike.
        futures = self._client.map(call, [tasks[i] for i in order], pure=False)
        index = {fut.key: i for fut, i in zip(futures, order)}
        try:
            # Our client is not the default one (set_as_default=False): name its loop.
            for fut in distributed.as_completed(futures, loop=self._client.loop):
                i = index[fut.key]
                if fut.status == "error":
                    exc = fut.exception()
                    raise _failed(tasks[i], exc) from exc
                yield i, fut.result()
        finally:
            self._client.cancel(futures)

    def close(self) -> None:
        if self._client is not None:
            self._client.close()
            self._client = None


def _check_workers(workers: Any) -> int:
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"workers = {workers!r} is not allowed: expected an integer >= 1")
    return workers


def make_executor(workers: Optional[int] = None, scheduler: Optional[str] = None) -> Executor:
    """The executor for the command-line options ``--workers`` and ``--scheduler``.

    A scheduler address gives a :class:`DaskExecutor` (``workers`` must then be None);
    ``workers=1`` a :class:`SerialExecutor`; otherwise a :class:`ProcessExecutor` with
    ``workers`` (default ``os.cpu_count()``) processes.
    """
    if scheduler is not None:
        if workers is not None:
            raise ParameterError(
                f"workers = {workers!r} is not allowed with scheduler = {scheduler!r}: the "
                "Dask cluster decides its workers"
            )
        return DaskExecutor(scheduler)
    if workers is not None and _check_workers(workers) == 1:
        return SerialExecutor()
    if workers is None and (os.cpu_count() or 1) == 1:
        return SerialExecutor()
    return ProcessExecutor(workers)


__all__ = [
    "DaskExecutor",
    "Executor",
    "Failed",
    "ProcessExecutor",
    "SerialExecutor",
    "Task",
    "WorkerDied",
    "call",
    "call_collecting",
    "make_executor",
]
