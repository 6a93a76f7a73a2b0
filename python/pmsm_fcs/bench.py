"""``pmsm-fcs bench``: how long one decision takes, measured, against the control period.

Example::

    pmsm-fcs bench                        # all strategies, a table
    pmsm-fcs bench --strategies im-2 full-3 --budget-us 50 --json bench.json
    pmsm-fcs bench --quick                # seconds, fewer decisions

For each strategy (``single``, ``full-2``, ``full-3``, ``full-4``, ``im-2``, ``im-3`` by
default) it measures, on the same recorded measurements:

- **in-core**: ``Controller::decide`` of the Rust core, timed inside Rust over at least
  1,000,000 decisions after a warm-up (``pmsm_fcs._core._time_decisions``). Each decision
  sits between two reads of the monotonic clock (``std::time::Instant``); the clock's own
  cost (the median of 200,000 back-to-back pairs) is measured, reported and subtracted from
  every latency (the raw figures are in the JSON). The batch mean is the time of the same
  number of decisions back to back divided by their number, with no per-call clock.
- **Python call**: ``ctrl.decide(...)`` from Python, each call between two
  ``time.perf_counter_ns()`` reads (their overhead measured and subtracted the same way),
  and a batch mean; ``+call`` is the Python batch mean minus the in-core batch mean. A
  call that converts the same seven arguments and does nothing (``_null_decide``) is timed
  alongside: the floor of any call into the module.
- **reference**: the pure-Python :class:`pmsm_fcs.reference.Controller` (fewer calls, capped
  in time), and the speed-up of the core and of the Python call against it.
- **evaluations** per level, summed from the ``evaluations`` of the timed decisions, and
  for the searches that prune (``bnb``, ``sphere``) the mean, p99.9 and maximum of the
  nodes visited (stage-cost evaluations) per decision.
- **sphere decoding** is warm-started as a drive runs it: each decision gets the previous
  decision's ``sequence`` (the recorded periods are consecutive); ``budget`` counts the
  decisions that stopped at the node budget (``_core.DEFAULT_NODE_BUDGET``).
- **costs**: a spec ``name-N`` uses ``--cost`` (default l1); ``name-N-l2`` (or ``-l1``)
  sets it per strategy. The default list has the l1 strategies, then the l2 ones.
- **margin** ``budget / p99.9`` of the in-core latency, and a verdict: ``fits`` when the
  margin is at least 2 (the current loop is not alone in a period: sampling, the speed loop,
  PWM update and communication need the rest), ``tight`` from 1 to 2, ``too slow`` below 1.

The measurements come from one closed-loop run (:func:`record_states`): the paper's drive
with the IM-2 controller and the PI speed loop, started from rest to 1000 rpm (the current
at its limit for about 90 ms), a 5 N m load step at 0.2 s and its removal at 0.3 s. Every
strategy sees these same ``(i_d, i_q, theta_e, w_e, i_d*, i_q*, u(k))``, cycled.

The numbers are this machine's, under its present load: the table's header names the CPU,
the cores, the build profile and SIMD features of the loaded module, the version and the
commit. Nothing here asserts a speed; targets belong to the benchmarks' readers.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Optional

import numpy as np

from . import _core, outputs, reference
from .bench_table import format_table
from .errors import ParameterError

#: The strategies measured by default, as ``name-horizon`` specs.
DEFAULT_STRATEGIES = (
    "single", "full-2", "full-3", "full-4", "im-2", "im-3",
    "bnb-2", "bnb-3", "bnb-4", "bnb-5", "bnb-6",
    "single-l2", "bnb-2-l2", "bnb-3-l2", "bnb-4-l2", "bnb-5-l2", "bnb-6-l2",
    "sphere-2-l2", "sphere-3-l2", "sphere-4-l2", "sphere-5-l2", "sphere-6-l2",
    "sphere-7-l2", "sphere-8-l2", "sphere-9-l2", "sphere-10-l2",
)  # fmt: skip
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
#: Margins (budget / p99.9) from which a strategy "fits", or is "tight".
FITS_MARGIN = 2.0
TIGHT_MARGIN = 1.0
#: Clock pairs sampled in Python to measure ``perf_counter_ns``'s overhead.
PY_CLOCK_SAMPLES = 20_000


@dataclass(frozen=True)
class Spec:
    """One strategy to measure: ``strategy``, ``horizon`` and ``cost`` as the controllers
    take them."""

    strategy: str
    horizon: int
    cost: str = _core.DEFAULT_COST

    @property
    def name(self) -> str:
        base = "single" if self.strategy == "single" else f"{self.strategy}-{self.horizon}"
        return base if self.cost == _core.DEFAULT_COST else f"{base}-{self.cost}"


def parse_spec(text: str, cost: Optional[str] = None) -> Spec:
    """``"single"``, ``"full-3"``, ``"im-2"`` (or ``"full"``, ``"im"``: the default horizon
    of ``_core.STRATEGIES``), optionally with a cost suffix from ``_core.COSTS``:
    ``"bnb-5-l2"``, ``"single-l2"``. Without a suffix the cost is ``cost`` (default l1)."""
    text = text.strip().lower()
    head, _, last = text.rpartition("-")
    if head and last in _core.COSTS:
        text, cost = head, last
    if cost is None:
        cost = _core.DEFAULT_COST
    if cost not in _core.COSTS:
        raise ParameterError(
            f"cost {cost!r} is not allowed: expected one of {', '.join(_core.COSTS)}"
        )
    spec = _parse_strategy(text)
    return Spec(spec.strategy, spec.horizon, cost)


def _parse_strategy(text: str) -> Spec:
    name, _, horizon = text.partition("-")
    table = _core.STRATEGIES  # the core's strategy table: name -> (min, max, default)
    if name not in table:
        allowed = ", ".join(
            k if lo == hi else f"{k}-N (N = {lo} to {hi})" for k, (lo, hi, _) in table.items()
        )
        raise ParameterError(f"strategy {text!r} is not allowed: expected one of {allowed}")
    lo, hi, default = table[name]
    if not horizon:
        return Spec(name, default)
    if not horizon.isdigit() or not lo <= int(horizon) <= hi:
        raise ParameterError(
            f"strategy {text!r} is not allowed: the horizon of {name!r} must be {lo} to {hi}"
        )
    return Spec(name, int(horizon))


# -- the measurements -------------------------------------------------------------------
STATE_FIELDS = ("i_d", "i_q", "theta_e", "w_e", "i_d_ref", "i_q_ref", "applied")


def record_states() -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The controller inputs of every period of one closed-loop run, and its description.

    Returns the seven arrays ``decide`` takes (``applied`` is ``u(k)``, the state the
    inverter holds during the period: the decision of ``k - 1``) and a JSON-able summary.
    """
    from .simulation import SimConfig, Steps, rpm_to_rad_s, run

    motor = _core.MotorParams.paper()
    config = SimConfig(
        motor=motor,
        strategy="im",
        horizon=2,
        speed_loop="pi",
        w_ref=rpm_to_rad_s(1000.0),
        t_load=Steps(0.0, ((0.2, 5.0), (0.3, 0.0))),
        t_end=0.4,
        # The recorded states include decisions with iq* at the protection limit (the
        # hardest case for the limit test), as the benchmark has always timed them.
        i_q_limit=motor.i_max,
    )
    r = run(config)
    # Without measurement noise the controller saw the true state: these are its inputs.
    states = {
        "i_d": r.i_d,
        "i_q": r.i_q,
        "theta_e": r.theta_e,
        "w_e": motor.p * r.w_m,
        "i_d_ref": r.i_d_ref,
        "i_q_ref": r.i_q_ref,
    }
    states = {k: np.ascontiguousarray(v, dtype=np.float64) for k, v in states.items()}
    states["applied"] = np.ascontiguousarray(r.state, dtype=np.uint8)
    saturated = float(np.mean(np.abs(r.i_q_ref) >= motor.i_max))
    about = {
        "source": "pmsm_fcs.simulation.run",
        "scenario": "paper motor, IM-2 + PI speed loop, 0 -> 1000 rpm from rest, load "
        "0 -> 5 N m at 0.2 s -> 0 at 0.3 s, 0.4 s at ts = 30 us",
        "count": int(len(r.t)),
        "saturated_fraction": saturated,
    }
    return states, about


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


def verdict(margin: float) -> str:
    """The plain verdict for a margin ``budget / p99.9`` (see the module docstring)."""
    if margin >= FITS_MARGIN:
        return "fits"
    if margin >= TIGHT_MARGIN:
        return "tight"
    return "too slow"


def measure(spec: Spec, states: dict[str, np.ndarray], args: list[tuple], budget_ns: float,
            decisions: int, python_calls: int, reference_calls: int, reference_seconds: float,
            py_overhead: float) -> dict[str, Any]:  # fmt: skip
    """Everything the bench reports for one strategy."""
    ts, strategy, horizon, cost = 30e-6, spec.strategy, spec.horizon, spec.cost
    ctrl = _core.Controller(
        _core.MotorParams.paper(), ts=ts, strategy=strategy, horizon=horizon, cost=cost
    )
    core = time_core(ctrl, states, decisions)
    py = time_calls(ctrl.decide, args, python_calls, py_overhead)
    py["added_ns"] = py["batch_mean_ns"] - core["batch_mean_ns"]
    ref_ctrl = reference.Controller(
        reference.MotorParams.paper(), ts=ts, strategy=strategy, horizon=horizon, cost=cost
    )
    ref = time_calls(ref_ctrl.decide, args, reference_calls, py_overhead, reference_seconds,
                     batch=False)  # fmt: skip
    margin = _margin(budget_ns, core["p99_9_ns"])
    st = core["state_min"]
    margin_state = _margin(budget_ns, st["p99_9_ns"]) if st else None
    return {
        "name": spec.name,
        "strategy": spec.strategy,
        "horizon": spec.horizon,
        "cost": spec.cost,
        "core": core,
        "python": py,
        "reference": ref,
        "speedup": {
            "core_vs_reference": ref["mean_ns"] / core["batch_mean_ns"],
            "python_vs_reference": ref["mean_ns"] / py["mean_ns"] if py["mean_ns"] else None,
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


def _margin(budget_ns: float, p99_9_ns: float) -> float:
    """``budget / p99.9`` (infinite for a p99.9 of 0)."""
    return budget_ns / p99_9_ns if p99_9_ns > 0 else float("inf")


# -- the header -------------------------------------------------------------------------
def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo`` on Linux, else ``platform``)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith(("model name", "hardware", "processor\t: arm")):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def git_commit() -> Optional[str]:
    """The commit of the source checkout this package runs from, or None (a wheel)."""
    root = Path(__file__).resolve().parents[2]
    if not (root / "rust" / "core" / "Cargo.toml").is_file() or not (root / ".git").exists():
        return None
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, timeout=5, check=True)  # fmt: skip
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "-uno"],
                               capture_output=True, text=True, timeout=5, check=True)  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")


def header() -> dict[str, Any]:
    """Where and with what the numbers were measured."""
    build = dict(_core._build_info())
    usable: Optional[int]
    try:
        usable = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        usable = os.cpu_count()
    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "cores_usable": usable,
        "build_profile": build["profile"],
        "target_arch": build["target_arch"],
        "target_features": list(build["target_features"]),
        # The vector level of single, full and IM (chosen at run time; each search goes up
        # to its own widest, Controller.simd_levels).
        "simd_level": _core.simd_level(),
        "simd_levels": list(_core.simd_levels()),
        "version": _core.__version__,
        "commit": git_commit(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "platform": platform.platform(),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }


# -- the run ----------------------------------------------------------------------------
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
    (:mod:`pmsm_fcs.bench_simd`, the document's ``simd`` key)."""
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
        from . import bench_simd

        doc["simd"] = bench_simd.run(specs, states, decisions, say)
    return doc


# -- the command ------------------------------------------------------------------------
def register(subparsers: Any) -> None:
    """Add the ``bench`` subcommand (see :mod:`pmsm_fcs.cli`)."""
    p = subparsers.add_parser(
        "bench",
        help="measure each controller's decision latency against a control period",
        description="Time one decision of each strategy in the Rust core, through one "
        "Python call and in the pure-Python reference, on measurements recorded from a "
        "closed-loop run; compare the in-core p99.9 with the budget.",
    )
    p.add_argument("--strategies", nargs="+", default=list(DEFAULT_STRATEGIES),
                   metavar="SPEC",
                   help=", ".join(k if lo == hi else f"{k}-N (N = {lo}..{hi})"
                                  for k, (lo, hi, _) in _core.STRATEGIES.items())
                   + "; a suffix -l1 or -l2 picks the cost, as in bnb-5-l2 "
                   "(default: %(default)s)")  # fmt: skip
    p.add_argument("--cost", choices=list(_core.COSTS), default=_core.DEFAULT_COST,
                   help="cost of the strategies given without a suffix (a suffix such as "
                   "bnb-5-l2 sets it per strategy; default %(default)s)")  # fmt: skip
    p.add_argument("--budget-us", type=float, default=30.0,
                   help="control period to compare with [us] (default 30)")  # fmt: skip
    p.add_argument("--decisions", type=int, default=None,
                   help=f"in-core decisions per strategy, 1 to {MAX_DECISIONS:,} (default "
                   f"{DECISIONS:,}; --quick {QUICK_DECISIONS:,})")  # fmt: skip
    p.add_argument("--json", metavar="FILE", default=None,
                   help="also write the results as JSON ('-' for stdout, no table)")  # fmt: skip
    p.add_argument("--quick", action="store_true", help="fewer decisions: ends in seconds")
    p.add_argument("--simd", choices=["auto", *_core.simd_levels()], default="auto",
                   help="vector instructions of single, full-N and im-N for this run "
                   "(default auto: the widest this CPU has; the same results at every "
                   "level)")  # fmt: skip
    p.add_argument(
        "--simd-compare",
        action="store_true",
        help="also time single, full-N and im-N at every vector level, interleaved",
    )
    p.add_argument("--capi", action="store_true",
                   help="also time each decision through the C API (needs a source checkout, "
                   "cargo and cc)")  # fmt: skip
    p.set_defaults(func=main)


def main(args: Any) -> int:
    """Run ``pmsm-fcs bench`` with parsed ``args``; 0 on success, 2 on a bad argument (or a
    ``--decisions`` that does not fit in memory)."""
    try:
        if args.json is not None and args.json != "-":
            outputs.check_file("--json", args.json)  # before the work, not after it
        cost = getattr(args, "cost", None)
        specs = [parse_spec(t, cost) for text in args.strategies for t in text.split(",") if t]
        if not specs:
            raise ParameterError("--strategies is empty: expected at least one strategy")

        def say(msg: str) -> None:
            print(f"bench: {msg}", file=sys.stderr, flush=True)

        level = getattr(args, "simd", "auto")
        previous = _core.set_simd_level(_core.simd_levels()[-1] if level == "auto" else level)
        try:
            doc = run_bench(specs, args.budget_us, args.decisions, args.quick, say,
                            simd_compare=getattr(args, "simd_compare", False))  # fmt: skip
        finally:
            _core.set_simd_level(previous)
        if getattr(args, "capi", False):
            from . import bench_capi

            doc["capi"] = bench_capi.run(
                specs, doc["settings"]["decisions"], say, doc["strategies"]
            )
    except ParameterError as exc:
        print(f"pmsm-fcs bench: error: {exc}", file=sys.stderr)
        return 2
    except MemoryError as exc:
        n = args.decisions if args.decisions is not None else (
            QUICK_DECISIONS if args.quick else DECISIONS)  # fmt: skip
        print(f"pmsm-fcs bench: error: --decisions {n:,} does not fit in memory (about "
              f"{n * BYTES_PER_DECISION / 1e9:.2g} GB needed): {exc}; fewer decisions "
              "would", file=sys.stderr)  # fmt: skip
        return 2
    if args.json == "-":
        json.dump(doc, sys.stdout, indent=2)
        print()
        return 0
    text = format_table(doc)
    if "simd" in doc:
        from . import bench_simd

        text += bench_simd.format_section(doc)
    print(text + (bench_capi.format_section(doc) if "capi" in doc else ""))
    if args.json:
        outputs.write_text(args.json, json.dumps(doc, indent=2) + "\n")
        print(f"\nwrote {args.json}")
    return 0
