"""The C API's decision latency, for ``pmsm-fcs bench --capi``; and the build helpers that
``tests/test_capi.py`` shares.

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
:func:`pmsm_fcs.bench.stats`, the same statistics as the in-core and Python columns, so the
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
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Callable, Optional

import numpy as np

from .errors import ParameterError

#: Strategy codes of the C API (``PMSM_FCS_STRATEGY_*`` in ``include/pmsm_fcs.h``).
STRATEGY_CODES = {"single": 0, "full": 1, "im": 2, "bnb": 3, "sphere": 4}
#: ``PMSM_FCS_IM_COST_*``.
IM_COST_CODES = {"terminal": 0, "accumulated": 1}
#: ``PMSM_FCS_COST_*``: the error measure of the stage cost (spec §4), l1 the paper's.
COST_CODES = {"l1": 0, "l2": 1}
#: Clock pairs the driver samples for the clock's overhead.
CLOCK_SAMPLES = 200_000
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


def source_root() -> Path:
    """The source checkout this package runs from; a :class:`ParameterError` otherwise."""
    root = Path(__file__).resolve().parents[2]
    needed = ("rust/capi/Cargo.toml", "include/pmsm_fcs.h", "benches/c/time_decide.c",
              "benches/c/naive_decide.c")  # fmt: skip
    if not all((root / p).is_file() for p in needed):
        raise ParameterError(
            "--capi is not available: it needs a source checkout of pmsm-fcs (rust/capi, "
            f"include/pmsm_fcs.h), not an installed wheel (package at {root})"
        )
    return root


def _tool(name: str) -> str:
    path = shutil.which(os.environ.get(name.upper(), name))
    if path is None:
        raise ParameterError(f"--capi is not available: {name!r} is not on PATH")
    return path


def target_dir(root: Path) -> Path:
    """Cargo's target directory (``CARGO_TARGET_DIR`` or ``root/target``)."""
    env = os.environ.get("CARGO_TARGET_DIR")
    return Path(env) if env else root / "target"


def build_library(root: Optional[Path] = None) -> Path:
    """Builds the C API's static library in release mode; returns the ``.a`` path."""
    root = root or source_root()
    subprocess.run([_tool("cargo"), "build", "--release", "-q", "-p", "pmsm-fcs-capi"],
                   cwd=root, check=True)  # fmt: skip
    lib = target_dir(root) / "release" / "libpmsm_fcs_capi.a"
    if not lib.is_file():
        raise ParameterError(f"cargo built no static library at {lib}")
    return lib


def native_libs() -> list[str]:
    """What a static Rust library with std needs from the system when linked from C
    (``rustc --print native-static-libs`` on the platforms we build on)."""
    if sys.platform == "darwin":
        return ["-lSystem", "-lc", "-lm"]
    return ["-lgcc_s", "-lutil", "-lrt", "-lpthread", "-lm", "-ldl", "-lc"]


def compile_c(sources: Sequence[Path], out: Path, lib: Path, root: Optional[Path] = None,
              opt: str = "-O2") -> Path:  # fmt: skip
    """Compiles C99 ``sources`` with every warning an error and links them to ``lib``."""
    root = root or source_root()
    cmd = [_tool("cc"), "-std=c99", opt, "-Wall", "-Wextra", "-Werror", "-pedantic",
           "-I", str(root / "include"), *map(str, sources), str(lib), *native_libs(),
           "-o", str(out)]  # fmt: skip
    subprocess.run(cmd, check=True, cwd=root)
    return out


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
    from . import _core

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
    from . import _core
    from .bench import STATE_FIELDS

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


def write_states(path: Path, states: dict[str, np.ndarray]) -> int:
    """The bench's states as rows of seven float64 (``applied`` as a float), native order."""
    from .bench import STATE_FIELDS

    rows = np.column_stack([np.asarray(states[k], dtype=np.float64) for k in STATE_FIELDS])
    np.ascontiguousarray(rows).tofile(path)
    return len(rows)


def time_spec(exe: Path, states_file: Path, work: Path, strategy: str, horizon: int,
              decisions: int, cost: str = "l1") -> dict[str, Any]:  # fmt: skip
    """Runs the driver for one strategy; the same statistics as the bench's other columns."""
    from .bench import stats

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
    # As the in-core column computes them (pmsm_fcs.bench.time_core), so the two agree.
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
    from .bench import record_states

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
