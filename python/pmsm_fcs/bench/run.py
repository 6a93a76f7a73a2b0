"""The bench's document (:func:`run_bench`): every strategy measured on the same recorded
states, with the header and the settings that say how."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Callable, Optional

from .. import _core
from ..errors import ParameterError
from .machine import header
from .measure import FITS_MARGIN, TIGHT_MARGIN, measure
from .spec import Spec
from .states import STATE_FIELDS, record_states
from .timing import python_clock_overhead, time_calls

#: Decisions timed in-core (the issue's minimum) and in quick mode.
DECISIONS = 1_000_000
QUICK_DECISIONS = 20_000
#: The most decisions timed per strategy: each keeps its latency and evaluation count in
#: memory (12 bytes, in Rust) and the statistics take 8 more while they run, so the bound
#: needs about 2 GB; where even fewer do not fit, the run stops with an error at once (the
#: buffers are allocated before any decision is timed).
MAX_DECISIONS = 100_000_000
BYTES_PER_DECISION = 20
#: Python calls timed per strategy; the reference's calls and its time cap [s].
PYTHON_CALLS = 200_000
QUICK_PYTHON_CALLS = 5_000
REFERENCE_CALLS = 20_000
QUICK_REFERENCE_CALLS = 200
REFERENCE_SECONDS = 2.0
QUICK_REFERENCE_SECONDS = 0.15


def run_bench(
    specs: Sequence[Spec],
    budget_us: float = 30.0,
    decisions: Optional[int] = None,
    quick: bool = False,
    progress: Optional[Callable[[str], None]] = None,
    simd_compare: bool = False,
) -> dict[str, Any]:
    """Measure every strategy in ``specs``; the document that ``--json`` writes.
    ``simd_compare``: also time single, full-N and IM-N at every vector level
    (:mod:`pmsm_fcs.bench.simd`, the document's ``simd`` key)."""
    if not (isinstance(budget_us, (int, float)) and budget_us > 0 and budget_us < 1e12):
        raise ParameterError(f"budget_us = {budget_us!r} is not allowed: expected a number > 0")
    if decisions is None:
        decisions = QUICK_DECISIONS if quick else DECISIONS
    if (
        isinstance(decisions, bool)
        or not isinstance(decisions, int)
        or not 1 <= decisions <= MAX_DECISIONS
    ):
        raise ParameterError(
            f"decisions = {decisions!r} is not allowed: expected an integer from 1 to "
            f"{MAX_DECISIONS:,} (each decision timed keeps about {BYTES_PER_DECISION} bytes "
            "in memory)"
        )
    python_calls = QUICK_PYTHON_CALLS if quick else PYTHON_CALLS
    reference_calls = QUICK_REFERENCE_CALLS if quick else REFERENCE_CALLS
    reference_seconds = QUICK_REFERENCE_SECONDS if quick else REFERENCE_SECONDS
    say = progress or (lambda _msg: None)
    say("recording the states from a closed-loop run")
    states, about = record_states()
    args = list(zip(*(states[k].tolist() for k in STATE_FIELDS)))
    py_overhead = python_clock_overhead()
    say("timing the bare call into the module")
    null = time_calls(_core._null_decide, args, python_calls, py_overhead)
    results = []
    for spec in specs:
        say(f"timing {spec.name}")
        results.append(measure(spec, states, args, budget_us * 1e3, decisions, python_calls,
                               reference_calls, reference_seconds, py_overhead))  # fmt: skip
    doc = {
        "schema": "pmsm-fcs-bench/1",
        "header": header(),
        "settings": {
            "budget_us": float(budget_us),
            "decisions": decisions,
            "python_calls": python_calls,
            "reference_calls": reference_calls,
            "reference_seconds": reference_seconds,
            "quick": quick,
            "clock_core": "std::time::Instant (CLOCK_MONOTONIC), median pair overhead "
            "subtracted from each latency",
            "clock_python": "time.perf_counter_ns, median pair overhead subtracted",
            "percentiles": "numpy.percentile, linear interpolation",
            "verdict": f"fits: margin >= {FITS_MARGIN}; tight: >= {TIGHT_MARGIN}; else too slow",
        },
        "states": about,
        "null_call": null,
        "strategies": results,
    }
    if simd_compare:
        from . import simd

        doc["simd"] = simd.run(specs, states, decisions, say)
    return doc
