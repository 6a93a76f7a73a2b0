"""The reproduction's runs: what each section needs of which ensemble, every distinct run
made once, the members of an ensemble in one batch call, and the work each will take.

A section states its needs as :class:`Need` s: the member configurations of one ensemble,
a ``measure`` applied to each member's :class:`~pmsm_fcs.simulation.Results` (the metrics
of that member) and a ``combine`` of the members' measures (the section's entry). Runs are
identified by their complete configuration (:func:`run_key`), so two sections that need
the same run (the paper's IM row and the agreement study's IM-2 run, the speed-loop study
at the default bandwidth and the paper's load-step rows) share it: :func:`units` merges
their needs into one :class:`Unit`, simulated once and measured by each.

A unit is one sweep task: its members run in one :func:`pmsm_fcs.simulation.run_batch`
call (the Rust loop releases the GIL; with ``threads=None`` the members use every CPU), in
chunks of at most :data:`MAX_BATCH_PERIODS` logged periods so that the arrays of a batch
stay near 150 MB. A unit reports the periods it simulated and the time its simulation and
each section's measures took (:func:`run_unit`), for ``results.json``'s ``timings``.

The work of a unit (the progress bar's step) is its periods times the measured cost of a
period of its controller (:func:`calibrate`: a short run of each distinct controller,
measured once at the start), plus the periods its needs measure (their windows) times the
measured cost of measuring one (the sampled and the continuous THD of three phases, timed
once on a long signal).
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Callable, Optional

#: Logged periods per batch call (about 140 bytes each: 150 MB of arrays at most).
MAX_BATCH_PERIODS = 1_000_000
#: Periods of the calibration run of each controller, and samples of the measure's.
CALIBRATION_PERIODS = 600
CALIBRATION_SAMPLES = 20_000


@dataclass(frozen=True)
class Need:
    """One section's use of one ensemble (module docstring).

    ``measure(arg, i, results)`` gives member ``i``'s entry, ``combine(arg, entries)`` the
    section's entry of the ensemble; both module-level functions (they pickle by name).
    """

    section: str
    label: str
    configs: tuple[Any, ...]
    measure: Callable[[Any, int, Any], Any]
    combine: Callable[[Any, list[Any]], Any]
    arg: Any
    #: The fraction of each member's periods its measure reads (its windows), for the
    #: predicted work of measuring (:func:`work`).
    measured: float = 1.0


@dataclass(frozen=True)
class Unit:
    """Distinct member configurations and the needs that use them (one sweep task).

    ``uses[u] = (need, positions)``: member ``i`` of the need is ``configs[positions[i]]``.
    """

    configs: tuple[Any, ...]
    uses: tuple[tuple[Need, tuple[int, ...]], ...]
    threads: Optional[int] = 1

    @property
    def label(self) -> str:
        return " + ".join(f"{n.section} {n.label}" for n, _ in self.uses)

    @property
    def periods(self) -> int:
        return sum(c.n_periods for c in self.configs)


def _canonical(data: Any) -> str:
    return json.dumps(data, sort_keys=True, default=repr, separators=(",", ":"))


def run_key(config: Any) -> str:
    """The identity of one run: a digest of its complete configuration (``to_dict``)."""
    return hashlib.sha256(_canonical(config.to_dict()).encode()).hexdigest()


def need_key(need: Need, identity: str) -> str:
    """The identity of a need's entry: its runs, what measures them, and ``identity`` (the
    package version and the core's build, :func:`pmsm_fcs.experiments.cache.identity`)."""
    data = {
        "identity": identity,
        "section": need.section,
        "measure": f"{need.measure.__module__}.{need.measure.__qualname__}",
        "combine": f"{need.combine.__module__}.{need.combine.__qualname__}",
        "arg": repr(need.arg),
        "runs": [run_key(c) for c in need.configs],
    }
    return hashlib.sha256(_canonical(data).encode()).hexdigest()


def units(needs: Sequence[Need], threads: Optional[int] = 1) -> list[Unit]:
    """The needs merged into units: a run two needs share is made once (module docstring)."""
    groups: list[tuple[list[Any], list[str], list[tuple[Need, tuple[int, ...]]]]] = []
    where: dict[str, int] = {}
    for need in needs:
        keys = [run_key(c) for c in need.configs]
        g = next((where[k] for k in keys if k in where), None)
        if g is None:
            g = len(groups)
            groups.append(([], [], []))
        configs, have, uses = groups[g]
        positions = []
        for k, c in zip(keys, need.configs):
            if k not in where:
                where[k] = g
                configs.append(c)
                have.append(k)
            positions.append(have.index(k))
        uses.append((need, tuple(positions)))
    return [Unit(tuple(c), tuple(u), threads) for c, _, u in groups]


def run_unit(unit: Unit) -> dict[str, Any]:
    """Simulate a unit's members in batch calls and measure them for every need (a sweep
    task). Returns ``outputs`` (one per use), ``periods``, ``sim`` and per use ``measure``
    timings (``wall_s``, ``cpu_s``)."""
    from ..simulation import run_batch

    entries: list[list[Any]] = [[None] * len(n.configs) for n, _ in unit.uses]
    users: dict[int, list[tuple[int, int]]] = {}
    for u, (_, positions) in enumerate(unit.uses):
        for i, p in enumerate(positions):
            users.setdefault(p, []).append((u, i))
    sim_t = [0.0, 0.0]
    meas_t = [[0.0, 0.0] for _ in unit.uses]
    for chunk in _chunks(unit.configs):
        w0, c0 = time.perf_counter(), time.process_time()
        results = run_batch([unit.configs[p] for p in chunk], threads=unit.threads)
        sim_t[0] += time.perf_counter() - w0
        sim_t[1] += time.process_time() - c0
        for p, r in zip(chunk, results):
            for u, i in users.get(p, []):
                need = unit.uses[u][0]
                w0, c0 = time.perf_counter(), time.process_time()
                entries[u][i] = need.measure(need.arg, i, r)
                meas_t[u][0] += time.perf_counter() - w0
                meas_t[u][1] += time.process_time() - c0
        del results
    outputs = []
    for u, (need, _) in enumerate(unit.uses):
        w0, c0 = time.perf_counter(), time.process_time()
        outputs.append(need.combine(need.arg, entries[u]))
        meas_t[u][0] += time.perf_counter() - w0
        meas_t[u][1] += time.process_time() - c0
    return {
        "outputs": outputs,
        "periods": unit.periods,
        "sim": {"wall_s": sim_t[0], "cpu_s": sim_t[1]},
        "measure": [{"wall_s": w, "cpu_s": c} for w, c in meas_t],
    }


def _chunks(configs: Sequence[Any]) -> list[list[int]]:
    """Positions of ``configs`` in batches of at most :data:`MAX_BATCH_PERIODS` periods."""
    out: list[list[int]] = [[]]
    periods = 0
    for p, c in enumerate(configs):
        if out[-1] and periods + c.n_periods > MAX_BATCH_PERIODS:
            out.append([])
            periods = 0
        out[-1].append(p)
        periods += c.n_periods
    return out


def run_need(need: Need) -> Any:
    """One need on its own (what the studies' ``run_point``/``run_case`` functions are)."""
    return run_unit(units([need])[0])["outputs"][0]


def controller_of(config: Any) -> tuple[Any, ...]:
    """What sets the cost of a period: the fields a batch shares (controller, period,
    plant integrator; :data:`pmsm_fcs.simulation.config.SHARED`)."""
    from ..simulation.config import SHARED

    return tuple(repr(getattr(config, name)) for name in SHARED)


def measured_fraction(scenario: Any) -> float:
    """The share of a run of ``scenario`` inside its steady windows, where the records take
    the THD (the dearest measure; the load events' metrics are cheap), at most 1."""
    return min(1.0, sum(w.t1 - w.t0 for w in scenario.windows) / scenario.t_end)


def calibrate(configs: Sequence[Any]) -> dict[Any, float]:
    """Seconds per period of each distinct controller among ``configs`` (one run of
    :data:`CALIBRATION_PERIODS` periods each, of the first configuration that has it), and
    under the key ``"measure"`` the seconds per measured period: the sampled and the
    continuous THD of three phases (the dearest metrics) over a signal of
    :data:`CALIBRATION_SAMPLES` samples."""
    import numpy as np

    from ..analysis import metrics
    from ..analysis.segments import thd_linear
    from ..simulation import run_batch

    def seconds(config: Any, periods: int) -> float:
        t0 = time.perf_counter()
        run_batch([config.replace(t_end=periods * config.ts)], threads=1)
        return time.perf_counter() - t0

    cost: dict[Any, float] = {}
    # A call has a fixed part (profiles sampled, arrays made): timed once on a run of 10
    # periods (best of 3) and taken off, so that the cost is the marginal one of a period.
    fixed = min(seconds(configs[0], 10) for _ in range(3)) if configs else 0.0
    for c in configs:
        kind = controller_of(c)
        if kind not in cost:
            spent = seconds(c, CALIBRATION_PERIODS)
            # Never below half the whole: timing noise must not make a controller free.
            cost[kind] = max(spent - fixed, 0.5 * spent) / CALIBRATION_PERIODS
    k = np.arange(CALIBRATION_SAMPLES)
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    for phase in range(3):
        x = np.sin(2 * np.pi * k / 300.0 + phase) + 0.05 * rng.standard_normal(k.size)
        metrics.thd(x, 3e4, 100.0)
        thd_linear(x, 1.0 / 3e4, 100.0)  # the records' continuous figure of an FCS run
    cost["measure"] = (time.perf_counter() - t0) / CALIBRATION_SAMPLES
    return cost


def work(unit: Unit, cost: dict[Any, float]) -> float:
    """The predicted seconds (one core) of ``unit``: its periods times the cost per period
    of its controller, plus each need's measured periods times the cost of measuring one
    (:func:`calibrate`)."""
    per = cost.get(controller_of(unit.configs[0]), 0.0)
    measured = sum(n.measured * sum(c.n_periods for c in n.configs) for n, _ in unit.uses)
    return per * unit.periods + cost.get("measure", 0.0) * measured


__all__ = [
    "CALIBRATION_PERIODS",
    "MAX_BATCH_PERIODS",
    "Need",
    "Unit",
    "calibrate",
    "measured_fraction",
    "controller_of",
    "need_key",
    "run_key",
    "run_need",
    "run_unit",
    "units",
    "work",
]
