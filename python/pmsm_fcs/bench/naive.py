"""The naive C baseline of ``pmsm-fcs bench --capi``: ``benches/c/naive_decide.c`` (a plain
second implementation of single, full-N and im-N with the L1 cost, not linked to the core),
compiled, timed on the bench's states and checked against the core's decisions
(:func:`run_naive`); its rows of the report (:func:`format_naive`). What the numbers are:
:mod:`pmsm_fcs.bench.capi`."""

from __future__ import annotations

import json
import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Callable, Optional

import numpy as np

from .. import _core
from .cbuild import STRATEGY_CODES, _tool, source_root
from .states import STATE_FIELDS

#: What the naive C baseline (``benches/c/naive_decide.c``) implements: strategy -> lowest
#: and highest horizon, with the L1 cost (and the bench's defaults: no switching weight, no
#: angle offset, the terminal IM cost). Other specs show "-".
NAIVE_HORIZONS = {"single": (1, 1), "full": (1, 4), "im": (2, 4)}
#: The naive baseline's builds: name -> optimisation flags (after ``cc -std=c99``).
NAIVE_BUILDS = {"native": ("-O3", "-march=native"), "portable": ("-O2",)}
#: Batches of the naive baseline per strategy and build; its batch mean is their minimum.
NAIVE_REPEATS = 3
#: Mismatched rows listed in the JSON (all are counted).
NAIVE_MISMATCHES_LISTED = 20


def naive_implements(strategy: str, horizon: int, cost: str) -> bool:
    """Whether ``benches/c/naive_decide.c`` implements the spec (:data:`NAIVE_HORIZONS`)."""
    lo, hi = NAIVE_HORIZONS.get(strategy, (1, 0))
    return cost == "l1" and lo <= horizon <= hi


def naive_compiler(build: str) -> list[str]:
    """The compiler command of a naive build (:data:`NAIVE_BUILDS`), without the files.
    ``-ffp-contract=off``: no fused multiply-add, as in the core (Rust never contracts), so
    that the two round alike."""
    return [_tool("cc"), "-std=c99", *NAIVE_BUILDS[build], "-ffp-contract=off", "-Wall",
            "-Wextra", "-Werror", "-pedantic"]  # fmt: skip


def compile_naive(out: Path, build: str = "native", root: Optional[Path] = None,
                  source: Optional[Path] = None) -> Path:  # fmt: skip
    """Compiles the naive baseline (or ``source``, a variant of it) as ``build``."""
    root = root or source_root()
    src = source or root / "benches" / "c" / "naive_decide.c"
    subprocess.run([*naive_compiler(build), str(src), "-lm", "-o", str(out)], check=True,
                   cwd=root)  # fmt: skip
    return out


def run_naive_exe(exe: Path, states_file: Path, work: Path, strategy: str, horizon: int,
                  decisions: int, repeats: int = NAIVE_REPEATS, motor: Any = None,
                  ts: float = 30e-6) -> dict[str, Any]:  # fmt: skip
    """Runs the naive baseline once: its JSON line, and each row's decision (``state``,
    ``cost`` arrays, in row order). ``motor``: the paper's by default (the bench's)."""
    m = motor if motor is not None else _core.MotorParams.paper()
    warmup = max(1_000, decisions // 10)  # as time_spec and the in-core bench
    out = work / "naive_decisions.f64"
    params = [repr(float(v)) for v in (m.rs, m.ld, m.lq, m.psi_f, m.vdc, m.i_max, ts)]
    proc = subprocess.run(
        [str(exe), str(states_file), str(STRATEGY_CODES[strategy]), str(horizon),
         str(decisions), str(warmup), str(repeats), str(out), *params],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    raw = json.loads(proc.stdout)
    rows = np.fromfile(out, dtype=np.float64).reshape(-1, 2)
    raw["state"] = rows[:, 0].astype(np.uint8)
    raw["cost"] = rows[:, 1]
    return raw


def core_decisions(strategy: str, horizon: int, cost: str, states: dict[str, np.ndarray],
                   ts: float = 30e-6) -> dict[str, np.ndarray]:  # fmt: skip
    """The core's decision on every recorded state (``decide_batch``, the bench's motor)."""
    ctrl = _core.Controller(_core.MotorParams.paper(), ts=ts, strategy=strategy,
                            horizon=horizon, cost=cost)  # fmt: skip
    return ctrl.decide_batch(*(states[k] for k in STATE_FIELDS), details=True)


def agreement(naive: dict[str, np.ndarray], core: dict[str, np.ndarray]) -> dict[str, Any]:
    """How the naive decisions compare with the core's, row by row: the rows, those with
    the same state, the first mismatched rows, and the costs (the objective each minimised:
    equal up to rounding where both are finite, ``+inf`` on the same rows)."""
    state, cost = np.asarray(naive["state"]), np.asarray(naive["cost"])
    c_state, c_cost = np.asarray(core["state"]), np.asarray(core["cost"])
    same = state == c_state
    finite = np.isfinite(cost) & np.isfinite(c_cost)
    diff = np.abs(cost[finite] - c_cost[finite])
    rel = diff / np.maximum(np.abs(c_cost[finite]), np.finfo(np.float64).tiny)
    return {
        "rows": int(len(state)),
        "same_state": int(same.sum()),
        "fraction": float(same.mean()),
        "mismatched_rows": [int(k) for k in np.flatnonzero(~same)[:NAIVE_MISMATCHES_LISTED]],
        "cost_finite_differs": int((np.isfinite(cost) != np.isfinite(c_cost)).sum()),
        "cost_max_abs_diff": float(diff.max()) if diff.size else 0.0,
        "cost_max_rel_diff": float(rel.max()) if rel.size else 0.0,
    }


def time_naive(exe: Path, states_file: Path, work: Path, strategy: str, horizon: int,
               decisions: int, core: dict[str, np.ndarray]) -> dict[str, Any]:  # fmt: skip
    """One naive build on one strategy: batch means and the agreement with ``core``."""
    raw = run_naive_exe(exe, states_file, work, strategy, horizon, decisions)
    n = int(raw["decisions"])
    means = [b / n for b in raw["batch_ns"]]
    valid = int(raw["rows"]) - int(raw["fault"])
    return {
        "decisions": n,
        "warmup": int(raw["warmup"]),
        "repeats": len(means),
        "batch_means_ns": means,
        "batch_mean_ns": min(means),
        "batch_mean_median_ns": float(np.median(means)),
        # Counted where the naive code evaluates, over the agreement pass (one decision per
        # recorded state); a fault decision evaluates nothing.
        "evaluations_per_level_mean": [e / max(valid, 1) for e in raw["evaluations"]],
        "limited": int(raw["limited"]),
        "fault": int(raw["fault"]),
        "agreement": agreement(raw, core),
    }


def run_naive(specs: Sequence[Any], decisions: int, states: dict[str, np.ndarray],
              states_file: Path, work: Path, core_rows: Optional[Sequence[dict]] = None,
              root: Optional[Path] = None,
              progress: Optional[Callable[[str], None]] = None) -> dict[str, Any]:  # fmt: skip
    """The ``naive_c`` section of the ``capi`` document: for every spec the naive baseline
    implements, each build's batch means and agreement, the in-core batch mean of the same
    run (from ``core_rows``, the bench's ``strategies``) and the ratio in-core / naive;
    ``{"name": ..., "implemented": False}`` for the others."""
    say = progress or (lambda _msg: None)
    root = root or source_root()
    exes = {}
    for build in NAIVE_BUILDS:
        exes[build] = compile_naive(work / f"naive_decide_{build}", build, root)
    by_name = {r["name"]: r for r in core_rows or ()}
    results = []
    for spec in specs:
        if not naive_implements(spec.strategy, spec.horizon, spec.cost):
            results.append({"name": spec.name, "implemented": False})
            continue
        core = core_decisions(spec.strategy, spec.horizon, spec.cost, states)
        builds = {}
        for build, exe in exes.items():
            say(f"timing {spec.name} in the naive C baseline ({build})")
            builds[build] = time_naive(exe, states_file, work, spec.strategy, spec.horizon,
                                       decisions, core)  # fmt: skip
        in_core = by_name.get(spec.name, {}).get("core", {}).get("batch_mean_ns")
        results.append({
            "name": spec.name,
            "implemented": True,
            "builds": builds,
            "agreement": builds["native"]["agreement"],
            "core_batch_mean_ns": in_core,
            "core_over_naive": {
                b: (in_core / r["batch_mean_ns"] if in_core is not None else None)
                for b, r in builds.items()
            },
        })  # fmt: skip
    return {
        "source": "benches/c/naive_decide.c",
        "compilers": {b: " ".join(naive_compiler(b)) for b in NAIVE_BUILDS},
        "repeats": NAIVE_REPEATS,
        "batch": f"batch_mean_ns: the minimum of {NAIVE_REPEATS} batches of `decisions` "
        "decisions back to back, each over the in-core batch's states in its order; "
        "core_over_naive: the in-core batch mean of this run over it (< 1: the core is "
        "faster); agreement: the naive state against Controller.decide_batch on every "
        "recorded state",
        "strategies": results,
    }


def format_naive(naive: dict[str, Any]) -> list[str]:
    """The naive C baseline's rows: its batch means (native and portable builds), the
    in-core batch mean of the same run, in-core / naive (below 1: the core is faster) and
    the decisions that agree with the core's; "-" for the specs it does not implement."""
    rows = naive["strategies"]
    done = [r for r in rows if r["implemented"]]
    n = done[0]["builds"]["native"]["decisions"] if done else 0
    lines = [
        "",
        f"naive C baseline ({naive['source']}) [ns]: batch mean, the minimum of "
        f"{naive['repeats']} batches of {n:,} decisions; native: "
        f"{' '.join(NAIVE_BUILDS['native'])}, portable: {' '.join(NAIVE_BUILDS['portable'])}; "
        "core/naive below 1: the core is faster; agree: the naive state equals the core's, "
        "of all recorded states",
        f"{'strategy':<13}{'native':>9}{'portable':>9}{'in-core':>9}{'core/naive':>12}"
        f"{'core/port':>11}{'agree':>17}",
    ]
    for r in rows:
        if not r["implemented"]:
            lines.append(f"{r['name']:<13}{'-':>9}{'-':>9}{'-':>9}{'-':>12}{'-':>11}{'-':>17}")
            continue
        nat, port = r["builds"]["native"], r["builds"]["portable"]
        core = r["core_batch_mean_ns"]
        ratio = r["core_over_naive"]
        # The worse build's count (both builds round alike; a difference would show here).
        worst = min(nat["agreement"]["same_state"], port["agreement"]["same_state"])
        agree = f"{worst:,}/{r['agreement']['rows']:,}"
        lines.append(
            f"{r['name']:<13}{nat['batch_mean_ns']:>9,.0f}{port['batch_mean_ns']:>9,.0f}"
            + (f"{core:>9,.0f}{ratio['native']:>12.2f}{ratio['portable']:>11.2f}"
               if core is not None else f"{'-':>9}{'-':>12}{'-':>11}")
            + f"{agree:>17}"
        )  # fmt: skip
    return lines
