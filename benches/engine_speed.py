"""Closed-loop speed: periods of control simulated per second of wall time.

There is one closed loop (``rust/sim``); this measures it through the package's entry
points, per strategy, side by side in one run (medians of ``--reps`` repetitions):

- one drive, ``simulation.run``: a short run (0.1 s of drive time, 3,333 periods) and a
  long one (1 s), end to end from ``SimConfig`` to ``Results``: the difference is the
  per-call cost (configuration, tuning, building the results);
- a batch of ``--batch`` drives (default 1024, threads = CPUs): ``simulation.run_batch``
  end to end (drive-periods per second), and the Rust call alone
  (``_core.simulate_closed_loop`` on arrays prepared beforehand, without building Results).

The workload: the paper's motor at 1000 rpm (flying start), PI speed loop, a 2 N m load step
half-way, 30 us. Targets: one drive >= 150,000 periods/s, batch of 1024 >= 5,000,000
drive-periods/s on 2 cores. The machine's load average is printed, because other processes
on the same cores lower every figure.

Run: ``python benches/engine_speed.py [--quick] [--reps 3] [--json FILE]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from functools import partial
from typing import Any, Callable

import numpy as np

import pmsm_fcs as pf
from pmsm_fcs import _core
from pmsm_fcs.simulation import SimConfig, Steps, rpm_to_rad_s, run, run_batch, sample_profile

STRATEGIES = (("single", 1), ("im", 2), ("full", 2))
TARGET_ONE = 150_000
TARGET_BATCH = 5_000_000


def workload(strategy: str, horizon: int, n_periods: int, ts: float = 30e-6) -> SimConfig:
    w = rpm_to_rad_s(1000.0)
    t_end = n_periods * ts
    return SimConfig(
        motor=pf.MotorParams.paper(),
        ts=ts,
        strategy=strategy,
        horizon=horizon,
        w_ref=w,
        w_m0=w,
        t_load=Steps(0.0, ((t_end / 2, 2.0),)),
        t_end=t_end,
    )


def median_rate(fn: Callable[[], Any], work: int, reps: int) -> float:
    """Median of ``work / seconds`` over ``reps`` calls (after one untimed warm-up)."""
    fn()
    rates = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        rates.append(work / (time.perf_counter() - t0))
    return statistics.median(rates)


def core_batch_call(configs: list[SimConfig]) -> Callable[[], Any]:
    """The Rust batch call alone, on arrays prepared here (not timed)."""
    first = configs[0]
    t = np.arange(first.n_periods) * first.ts
    rows = [
        np.stack([sample_profile(getattr(c, name), t, name) for c in configs])
        for name in ("w_ref", "t_load", "i_q_ref")
    ]
    ctrl = first.controller()
    parts = [[getattr(c, p) for c in configs] for p in ("drive", "speed", "sensors")]

    def call() -> Any:
        return _core.simulate_closed_loop(ctrl, *parts, *rows)

    return call


def measure(args: argparse.Namespace) -> list[dict[str, Any]]:
    k_short, k_long = (600, 6000) if args.quick else (3333, 33333)
    k_batch = 300 if args.quick else 3333
    b = args.batch
    rows = []
    for strategy, horizon in STRATEGIES:
        short, long = workload(strategy, horizon, k_short), workload(strategy, horizon, k_long)
        batch = [workload(strategy, horizon, k_batch)] * b
        row = {
            "strategy": f"{strategy}-{horizon}",
            "one_short": median_rate(partial(run, short), k_short, args.reps),
            "one_long": median_rate(partial(run, long), k_long, args.reps),
            "batch": median_rate(partial(run_batch, batch), b * k_batch, args.reps),
            "batch_core": median_rate(core_batch_call(batch), b * k_batch, args.reps),
        }
        rows.append(row)
        print(f"  measured {row['strategy']}", flush=True)
    return rows


def report(rows: list[dict[str, Any]], args: argparse.Namespace) -> str:
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    lines = [
        f"pmsm-fcs {pf.__version__}, {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} CPUs, load average {load[0]:.2f} (1 min) before the run; "
        f"vector level {pf.simd_level()}",
        f"medians of {args.reps} repetitions; batch of {args.batch} drives, threads = CPUs",
        "",
        "strategy | one drive, periods/s      | batch, drive-periods/s",
        "         | short run    long run     | end to end   core call",
    ]
    for r in rows:
        lines.append(
            f"{r['strategy']:8} | {r['one_short']:>10,.0f}  {r['one_long']:>11,.0f}  | "
            f"{r['batch']:>10,.0f}  {r['batch_core']:>10,.0f}"
        )
    worst_one = min(min(r["one_short"], r["one_long"]) for r in rows)
    worst_batch = min(r["batch"] for r in rows)
    lines += [
        "",
        f"target one drive >= {TARGET_ONE:,}/s: slowest {worst_one:,.0f}/s "
        f"({'met' if worst_one >= TARGET_ONE else 'NOT met'})",
        f"target batch >= {TARGET_BATCH:,}/s: slowest strategy {worst_batch:,.0f}/s end to end "
        f"({'met' if worst_batch >= TARGET_BATCH else 'NOT met'})",
    ]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short runs (seconds)")
    parser.add_argument("--reps", type=int, default=3, help="repetitions per figure")
    parser.add_argument("--batch", type=int, default=1024, help="drives in the batch")
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = parser.parse_args()
    rows = measure(args)
    print(report(rows, args))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"reps": args.reps, "batch": args.batch, "rows": rows}, fh, indent=2)


if __name__ == "__main__":
    main()
