"""The C API's decision latency, for ``pmsm-fcs bench --capi``, with the naive C baseline
(:mod:`pmsm_fcs.bench.naive`) and the build helpers that ``tests/test_capi.py`` shares
(:mod:`pmsm_fcs.bench.cbuild`), whose names this module also gives.

From a source checkout (the C API is not part of the wheel) it builds the static library
``rust/capi`` (``cargo build --release -p pmsm-fcs-capi``), compiles the timing driver
``benches/c/time_decide.c`` against it with the machine's ``cc -O2``, and runs it on the
bench's recorded states for every strategy. The driver times each ``pmsm_fcs_decide`` call
(for sphere decoding ``pmsm_fcs_decide_warm``, warm-started from the previous decision's
sequence, as the in-core column runs it) between two reads of
``clock_gettime(CLOCK_MONOTONIC)`` (the clock Rust's ``Instant`` reads), subtracts the
median cost of a pair of reads, and also times the same number of calls back to back (the
batch mean). It walks the states in the in-core column's order (warm-up, timed calls,
batch, one index throughout), so its evaluation counts and budget hits are the in-core
column's, decision for decision. Its per-call latencies go through
:func:`pmsm_fcs.bench.timing.stats`, the same statistics as the in-core and Python columns, so the
three can be read side by side: in-core (Rust calling the core), C (a C caller through the
ABI: pointer checks, the unwind guard, copying the decision out), Python (one
``ctrl.decide`` call).

It also builds the naive C baseline ``benches/c/naive_decide.c`` (a plain second
implementation of single, full-N and im-N with the L1 cost, not linked to the core) with
``cc -O3 -march=native`` and with a portable ``cc -O2`` (both ``-ffp-contract=off``, as the
core never fuses), and for every strategy it implements reports its batch mean (the minimum
of :data:`NAIVE_REPEATS` batches of the same number of decisions as the in-core batch, over
the same states in the same order), the ratio in-core / naive of the batch means (below 1:
the core is faster) and the agreement of its decisions with the core's
(``Controller.decide_batch``) on every recorded state (:func:`run_naive`). The in-core
module is a portable build (SSE2), so ``portable`` is the like-for-like baseline and
``native`` the one a C compiler gets from this CPU's instruction set.

In the JSON document this is ``capi.naive_c``: ``source``, ``compilers`` (build -> command),
``repeats``, ``batch`` (what the numbers are) and ``strategies``, one entry per spec in the
bench's order: ``name``, ``implemented`` (false, and nothing else, for bnb, sphere, l2 and
horizons it lacks), ``builds`` (``native``, ``portable``: ``decisions``, ``warmup``,
``repeats``, ``batch_means_ns`` (each batch), ``batch_mean_ns`` (their minimum),
``batch_mean_median_ns``, ``evaluations_per_level_mean``, ``limited``, ``fault``,
``agreement``), ``agreement`` (the native build's: ``rows``, ``same_state``, ``fraction``,
``mismatched_rows`` (the first few), ``cost_finite_differs``, ``cost_max_abs_diff``,
``cost_max_rel_diff``), ``core_batch_mean_ns`` (this run's in-core batch mean) and
``core_over_naive`` (build -> in-core / naive batch mean).
"""

from __future__ import annotations

import json
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Callable, Optional

import numpy as np

from .cbuild import (
    COST_CODES,
    IM_COST_CODES,
    STRATEGY_CODES,
    _tool,
    build_library,
    compile_c,
    native_libs,
    source_root,
    target_dir,
)
from .naive import (
    NAIVE_BUILDS,
    NAIVE_HORIZONS,
    NAIVE_MISMATCHES_LISTED,
    NAIVE_REPEATS,
    agreement,
    compile_naive,
    core_decisions,
    format_naive,
    naive_compiler,
    naive_implements,
    run_naive,
    run_naive_exe,
    time_naive,
)
from .states import STATE_FIELDS, record_states
from .timing import stats

#: Clock pairs the driver samples for the clock's overhead.
CLOCK_SAMPLES = 200_000


def write_states(path: Path, states: dict[str, np.ndarray]) -> int:
    """The bench's states as rows of seven float64 (``applied`` as a float), native order."""
    rows = np.column_stack([np.asarray(states[k], dtype=np.float64) for k in STATE_FIELDS])
    np.ascontiguousarray(rows).tofile(path)
    return len(rows)


def time_spec(exe: Path, states_file: Path, work: Path, strategy: str, horizon: int,
              decisions: int, cost: str = "l1") -> dict[str, Any]:  # fmt: skip
    """Runs the driver for one strategy; the same statistics as the bench's other columns."""
    warmup = max(1_000, decisions // 10)
    lat, clock = work / "latency.bin", work / "clock.bin"
    out = subprocess.run(
        [str(exe), str(states_file), str(STRATEGY_CODES[strategy]), str(horizon),
         str(COST_CODES[cost]), str(decisions), str(warmup), str(CLOCK_SAMPLES), str(lat),
         str(clock)],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    raw = json.loads(out.stdout)
    per_call = np.fromfile(lat, dtype=np.int64).astype(np.float64)
    overhead = float(np.median(np.fromfile(clock, dtype=np.int64)))
    n = int(raw["decisions"])
    # As the in-core column computes them (pmsm_fcs.bench.timing.time_core), so the two agree.
    levels = np.asarray(raw["evaluations"][:horizon], dtype=np.float64) / n
    return {
        "decisions": n,
        "warmup": warmup,
        **stats(per_call, overhead),
        "raw": stats(per_call),
        "batch_mean_ns": raw["batch_ns"] / n,
        "clock_overhead_ns": overhead,
        "evaluations_total_mean": float(levels.sum()),
        "evaluations_per_level_mean": [float(v) for v in levels],
        "budget_hits": int(raw["budget_hits"]),
    }


def run(specs: Sequence[Any], decisions: int,
        progress: Optional[Callable[[str], None]] = None,
        core_rows: Optional[Sequence[dict]] = None) -> dict[str, Any]:  # fmt: skip
    """The ``capi`` section of the bench's document: one entry per spec, in order, and the
    naive C baseline's section (``naive_c``, :func:`run_naive`; ``core_rows`` are the
    bench's ``strategies``, for the in-core batch means of the same run)."""
    say = progress or (lambda _msg: None)
    root = source_root()
    say("building the C API (cargo build --release -p pmsm-fcs-capi)")
    lib = build_library(root)
    states, _ = record_states()
    results = []
    with tempfile.TemporaryDirectory(prefix="pmsm-fcs-capi-") as tmp:
        work = Path(tmp)
        exe = compile_c([root / "benches" / "c" / "time_decide.c"], work / "time_decide", lib,
                        root)  # fmt: skip
        states_file = work / "states.f64"
        write_states(states_file, states)
        for spec in specs:
            say(f"timing {spec.name} through the C API")
            r = time_spec(exe, states_file, work, spec.strategy, spec.horizon, decisions,
                          spec.cost)  # fmt: skip
            results.append({"name": spec.name, **r})
        naive = run_naive(specs, decisions, states, states_file, work, core_rows, root, say)
    return {
        "library": str(lib),
        "compiler": f"{_tool('cc')} -std=c99 -O2",
        "clock": "clock_gettime(CLOCK_MONOTONIC), median pair overhead subtracted",
        "strategies": results,
        "naive_c": naive,
    }


def format_section(doc: dict[str, Any]) -> str:
    """The C API's rows beside the in-core and Python figures of the same strategies. The
    medians (p50) are the fair comparison of the three callers on a shared machine: a batch
    mean moves with whatever else runs; ``C-core`` and ``Py-C`` are differences of p50s."""
    capi = doc["capi"]
    by_name = {r["name"]: r for r in doc["strategies"]}
    rows = capi["strategies"]
    naive = format_naive(capi["naive_c"]) if "naive_c" in capi else []
    if not rows:
        return "\n".join(["", "", "one call from C through the C API: no strategies", *naive])
    lines = [
        "",  # a blank line after the bench's own table
        "",
        f"one call from C through the C API [ns] ({rows[0]['decisions']:,} decisions each; "
        f"clock overhead {rows[0]['clock_overhead_ns']:.0f} ns subtracted), beside the "
        "in-core and Python figures",
        f"{'':<9}{'--------- C ---------':>32}{'-- in-core --':>16}{'--- Python ---':>16}",
        f"{'strategy':<9}{'p50':>8}{'p99':>8}{'p99.9':>8}{'batch':>8}{'p50':>8}{'batch':>8}"
        f"{'p50':>8}{'batch':>8}{'C-core':>8}{'Py-C':>8}",
    ]
    nan = float("nan")
    for r in rows:
        ref = by_name.get(r["name"], {})
        core, py = ref.get("core", {}), ref.get("python", {})
        c50, k50, p50 = r["p50_ns"], core.get("p50_ns", nan), py.get("p50_ns", nan)
        lines.append(
            f"{r['name']:<9}{c50:>8,.0f}{r['p99_ns']:>8,.0f}{r['p99_9_ns']:>8,.0f}"
            f"{r['batch_mean_ns']:>8,.0f}{k50:>8,.0f}{core.get('batch_mean_ns', nan):>8,.0f}"
            f"{p50:>8,.0f}{py.get('batch_mean_ns', nan):>8,.0f}{c50 - k50:>8,.0f}"
            f"{p50 - c50:>8,.0f}"
        )
    return "\n".join(lines + naive)


__all__ = [
    "CLOCK_SAMPLES",
    "COST_CODES",
    "IM_COST_CODES",
    "NAIVE_BUILDS",
    "NAIVE_HORIZONS",
    "NAIVE_MISMATCHES_LISTED",
    "NAIVE_REPEATS",
    "STRATEGY_CODES",
    "agreement",
    "build_library",
    "compile_c",
    "compile_naive",
    "core_decisions",
    "format_naive",
    "format_section",
    "native_libs",
    "naive_compiler",
    "naive_implements",
    "run",
    "run_naive",
    "run_naive_exe",
    "source_root",
    "target_dir",
    "time_naive",
    "time_spec",
    "write_states",
]
