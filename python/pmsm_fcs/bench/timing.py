"""The clocks and the statistics of ``pmsm-fcs bench``: a compiled controller timed inside
Rust (:func:`time_core`), a Python callable timed from Python (:func:`time_calls`), and the
latency statistics every column shares (:func:`stats`)."""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any, Callable, Optional

import numpy as np

from .. import _core
from .states import STATE_FIELDS

#: Clock pairs sampled in Python to measure ``perf_counter_ns``'s overhead.
PY_CLOCK_SAMPLES = 20_000


def stats(ns: np.ndarray, offset: float = 0.0) -> dict[str, float]:
    """Mean, p50, p99, p99.9 and max of latencies [ns] minus ``offset`` (floored at 0)."""
    # One float64 copy, worked on in place (a million or more latencies: no temporaries).
    x = np.array(ns, dtype=np.float64)
    np.subtract(x, offset, out=x)
    np.maximum(x, 0.0, out=x)
    mean, top = float(x.mean()), float(x.max())
    p50, p99, p999 = np.percentile(x, [50.0, 99.0, 99.9], overwrite_input=True)
    return {
        "mean_ns": mean,
        "p50_ns": float(p50),
        "p99_ns": float(p99),
        "p99_9_ns": float(p999),
        "max_ns": top,
    }


def time_core(ctrl: Any, states: dict[str, np.ndarray], decisions: int) -> dict[str, Any]:
    """In-core latency of ``ctrl`` (a compiled controller), timed inside Rust."""
    warmup = max(1_000, decisions // 10)
    i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref, applied = (states[k] for k in STATE_FIELDS)
    raw = _core._time_decisions(
        ctrl, i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref, applied, decisions, warmup
    )
    clock = np.asarray(raw["clock_ns"], dtype=np.float64)
    overhead = float(np.median(clock))
    n = int(raw["decisions"])
    chunks = np.asarray(raw["chunk_ns"], dtype=np.float64) / (n / len(raw["chunk_ns"]))
    levels = np.asarray(raw["evaluations"], dtype=np.float64) / n
    totals = raw["total_evaluations"]  # uint32, the core's own buffer: reordered in place
    return {
        "decisions": n,
        "warmup": int(raw["warmup"]),
        **stats(raw["per_call_ns"], overhead),
        "raw": stats(raw["per_call_ns"]),
        "state_min": state_minima(raw["per_call_ns"], int(raw["warmup"]), len(i_d), overhead),
        "batch_mean_ns": raw["batch_ns"] / n,
        "batch_chunk_mean_ns": {"min": float(chunks.min()), "max": float(chunks.max())},
        "clock_overhead_ns": overhead,
        "evaluations": {
            "per_level_mean": [float(v) for v in levels],
            "per_level_min": [int(v) for v in raw["evaluations_min"]],
            "per_level_max": [int(v) for v in raw["evaluations_max"]],
            "total_mean": float(levels.sum()),
            "total_p99_9": float(np.percentile(totals, 99.9, overwrite_input=True)),
            "total_max": int(totals.max()),
            "limited": int(raw["limited"]),
            "fault": int(raw["fault"]),
            # Sphere decoding only: decisions stopped at the node budget (warm-started from
            # the previous decision's sequence, as a drive would run it).
            "budget_hits": int(raw["budget_hits"]),
        },
    }


def state_minima(per_call_ns: np.ndarray, warmup: int, states: int,
                 offset: float) -> Optional[dict[str, Any]]:  # fmt: skip
    """The latency of each recorded state at its fastest over the passes the timed calls
    made through the states, and the statistics of these minima over the states (``None``
    with fewer than two passes).

    The calls cycle through the states with one index from the warm-up on, and a state's
    work is the same in every pass (sphere decoding's warm start included: the previous
    decision is the same), so what differs between passes is the machine: preemption and
    interrupts, which a dedicated core would not have. The p99.9 of these minima is the
    searches' own tail; the plain p99.9 keeps the machine's in it.
    """
    passes = len(per_call_ns) // states
    if passes < 2:
        return None
    # Call i decides state (warmup + i) % states: column j of the reshaped latencies is
    # one state (rotated by warmup % states, which the statistics do not see).
    minima = np.asarray(per_call_ns[: passes * states]).reshape(passes, states).min(axis=0)
    return {"passes": passes, **stats(minima, offset)}


def python_clock_overhead() -> float:
    """Median of back-to-back ``time.perf_counter_ns()`` pairs [ns]."""
    pc = time.perf_counter_ns
    pairs = []
    for _ in range(PY_CLOCK_SAMPLES):
        t0 = pc()
        t1 = pc()
        pairs.append(t1 - t0)
    return float(np.median(pairs))


def time_calls(
    fn: Callable[..., Any],
    args: Sequence[tuple],
    calls: int,
    overhead: float,
    seconds: Optional[float] = None,
    batch: bool = True,
) -> dict[str, Any]:
    """Per-call latency of ``fn(*a)`` over ``args`` (cycled), then (``batch``) the same
    calls again without per-call clock reads. With ``seconds``, stop early once that much
    time has gone by (the pure-Python reference at large horizons)."""
    pc = time.perf_counter_ns
    m = len(args)
    lat = []
    deadline = None if seconds is None else pc() + int(seconds * 1e9)
    for k in range(calls):
        a = args[k % m]
        t0 = pc()
        fn(*a)
        t1 = pc()
        lat.append(t1 - t0)
        if deadline is not None and t1 > deadline and k >= 20:
            break
    n = len(lat)
    batch_mean: Optional[float] = None
    if batch:
        todo = [args[k % m] for k in range(n)]
        t0 = pc()
        for a in todo:
            fn(*a)
        batch_mean = (pc() - t0) / n
    return {
        "calls": n,
        **stats(np.asarray(lat), overhead),
        "raw": stats(np.asarray(lat)),
        "batch_mean_ns": batch_mean,
        "clock_overhead_ns": overhead,
    }
