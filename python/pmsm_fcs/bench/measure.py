"""One strategy's row of the bench (:func:`measure`): the in-core, Python-call and
reference timings, the speed-ups, and the margin against the control period."""

from __future__ import annotations

from typing import Any

import numpy as np

from .families import TS, family
from .spec import Spec
from .timing import time_calls, time_core

#: Margins (budget / p99.9) from which a strategy "fits", or is "tight".
FITS_MARGIN = 2.0
TIGHT_MARGIN = 1.0


def verdict(margin: float) -> str:
    """The plain verdict for a margin ``budget / p99.9`` (see :mod:`pmsm_fcs.bench`)."""
    if margin >= FITS_MARGIN:
        return "fits"
    if margin >= TIGHT_MARGIN:
        return "tight"
    return "too slow"


def measure(spec: Spec, states: dict[str, np.ndarray], args: list[tuple], budget_ns: float,
            decisions: int, python_calls: int, reference_calls: int, reference_seconds: float,
            py_overhead: float) -> dict[str, Any]:  # fmt: skip
    """Everything the bench reports for one strategy."""
    fam = family(spec)
    ctrl = fam.controller(spec, TS)
    core = time_core(ctrl, states, decisions)
    py = time_calls(fam.call(ctrl), args, python_calls, py_overhead)
    py["added_ns"] = py["batch_mean_ns"] - core["batch_mean_ns"]
    ref = None
    if fam.reference is not None:
        ref = time_calls(fam.call(fam.reference(spec, TS)), args, reference_calls, py_overhead,
                         reference_seconds, batch=False)  # fmt: skip
    margin = _margin(budget_ns, core["p99_9_ns"])
    st = core["state_min"]
    margin_state = _margin(budget_ns, st["p99_9_ns"]) if st else None
    row = {
        "name": spec.name,
        "strategy": spec.strategy,
        "horizon": spec.horizon,
        "cost": spec.cost,
        "core": core,
        "python": py,
        "reference": ref,
        "speedup": {
            "core_vs_reference": ref["mean_ns"] / core["batch_mean_ns"] if ref else None,
            "python_vs_reference": (
                ref["mean_ns"] / py["mean_ns"] if ref and py["mean_ns"] else None
            ),  # fmt: skip
        },
        "budget": {
            "budget_ns": budget_ns,
            "margin": margin,
            "verdict": verdict(margin),
            "max_exceeds_budget": core["max_ns"] > budget_ns,
            # The same against the states' own tail (``core.state_min``), when measured.
            "margin_state": margin_state,
            "verdict_state": verdict(margin_state) if margin_state is not None else None,
        },
    }
    for extra in fam.extras:
        row.update(extra(spec, ctrl, states))
    return row


def _margin(budget_ns: float, p99_9_ns: float) -> float:
    """``budget / p99.9`` (infinite for a p99.9 of 0)."""
    return budget_ns / p99_9_ns if p99_9_ns > 0 else float("inf")
