"""The vector-instruction levels side by side, for ``pmsm-fcs bench --simd-compare``.

Single step, full enumeration and IM are compiled once per level (``pf.simd_levels()``:
``baseline`` = SSE2 on x86-64, ``avx2``, ``avx512``; each search up to the widest that
measured faster for it, ``Controller.simd_levels``) and the widest the CPU has is used
(``rust/core/src/simd.rs``); the decisions are the same numbers at every level, only the
instructions differ. This times each such strategy's in-core batch mean at every level in
interleaved rounds (level by level within a round, the rounds one after another, so that a
change of the machine's load falls on every level alike) on the bench's recorded states,
and reports the median and the minimum over the rounds and the ratio of each level's median
to the baseline's: measured side by side in one run.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Callable, Optional

import numpy as np

from .. import _core
from .families import TS, family
from .states import STATE_FIELDS

#: Interleaved rounds per strategy.
ROUNDS = 5


def batch_mean_ns(ctrl: Any, states: dict[str, np.ndarray], decisions: int) -> float:
    """The in-core batch mean [ns] of ``decisions`` decisions of ``ctrl`` (after a warm-up)."""
    cols = [states[k] for k in STATE_FIELDS]
    raw = _core._time_decisions(ctrl, *cols, decisions, max(1_000, decisions // 10))
    return float(raw["batch_ns"]) / int(raw["decisions"])


def run(
    specs: Sequence[Any],
    states: dict[str, np.ndarray],
    decisions: int,
    progress: Optional[Callable[[str], None]] = None,
    rounds: int = ROUNDS,
) -> dict[str, Any]:
    """The ``simd`` section of the bench document for the dispatched strategies of
    ``specs`` (:class:`~pmsm_fcs.bench.spec.Spec` objects)."""
    say = progress or (lambda _msg: None)
    levels = list(_core.simd_levels())
    active = _core.simd_level()
    rows = []
    try:
        for spec in specs:
            ctrl = family(spec).controller(spec, TS)
            # The levels its search is compiled for (none: a family without vector levels).
            own = list(getattr(ctrl, "simd_levels", ()))
            if len(own) < 2:
                continue
            say(f"timing {spec.name} at every vector level ({', '.join(own)})")
            times: dict[str, list[float]] = {name: [] for name in own}
            for _ in range(rounds):
                for name in own:
                    _core.set_simd_level(name)
                    times[name].append(batch_mean_ns(ctrl, states, decisions))
            median = {k: float(np.median(v)) for k, v in times.items()}
            rows.append(
                {
                    "name": spec.name,
                    "batch_mean_ns": times,
                    "median_ns": median,
                    "min_ns": {k: float(min(v)) for k, v in times.items()},
                    "ratio_to_baseline": {k: v / median["baseline"] for k, v in median.items()},
                }
            )
    finally:
        _core.set_simd_level(active)
    return {
        "levels": levels,
        "active": active,
        "rounds": rounds,
        "decisions": decisions,
        "strategies": rows,
    }


def format_section(doc: dict[str, Any]) -> str:
    """The ``simd`` section as text."""
    sec = doc["simd"]
    if not sec["strategies"]:
        return ("\n\nvector levels: none of these strategies is compiled per level "
                "(single, full-N, im-N are)")  # fmt: skip
    levels = sec["levels"]
    lines = [
        "",
        "",
        f"vector levels, in-core batch mean [ns]: median (min) of {sec['rounds']} interleaved "
        f"rounds of {sec['decisions']:,} decisions; ratio = median / baseline's median; "
        f"'-': not compiled for that level (the rest of this bench ran at {sec['active']})",
        f"{'strategy':<13}" + "".join(f"{name:>24}" for name in levels),
    ]
    for r in sec["strategies"]:
        cells = "".join(
            (f"{r['median_ns'][k]:>9,.0f} ({r['min_ns'][k]:,.0f}) "
             f"x{r['ratio_to_baseline'][k]:.2f}" if k in r["median_ns"] else "-").rjust(24)
            for k in levels
        )  # fmt: skip
        lines.append(f"{r['name']:<13}{cells}")
    return "\n".join(lines)
