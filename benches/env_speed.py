"""Environment speed: steps per second of ``pmsm_fcs/CurrentControl-v0`` against GEM.

Side by side in one run (medians of ``--reps`` repetitions, each ``--steps`` steps after
an untimed warm-up), with random switching actions drawn beforehand (so the figures are
the environments', not the random generator's):

- this project's native vector environment
  (``gymnasium.make_vec("pmsm_fcs/CurrentControl-v0", num_envs=N)``) at N = 1, 256 and
  4096 drives: drive-steps per second through ``VectorEnv.step``, end to end (the
  observation dict, rewards and flags built every step);
- the single environment (``gymnasium.make``, with gymnasium's checker wrappers);
- GEM's ``Finite-CC-PMSM-v0`` (``pmsm_fcs.adapters.gem.make_env``: the same motor, period
  and held speed, its dead-time wrapper), stepped alone; a gymnasium vector env of N GEM
  drives steps them one after the other in Python, so N drives run at this rate / N.

The paper's motor at 1000 rpm, 30 us, references i_d* = 0, i_q* = 4.76 A. Goal: >= 5 M
drive-steps/s at 4096 drives, 1000 times GEM. The machine's load average is printed,
because other processes on the same cores lower every figure.

Run: ``python benches/env_speed.py [--reps 5] [--steps 200] [--json FILE]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import time
import warnings
from typing import Any, Callable

import gymnasium as gym
import numpy as np

import pmsm_fcs as pf
import pmsm_fcs.envs  # noqa: F401  (registers the environment)

ID = "pmsm_fcs/CurrentControl-v0"
OPTIONS = dict(ts=30e-6, w_m=1000.0 * math.pi / 30.0, i_d_ref=0.0, i_q_ref=4.76)
SIZES = (1, 256, 4096)
GOAL_RATE = 5_000_000
GOAL_RATIO = 1000.0


def median_rate(run: Callable[[], int], reps: int) -> tuple[float, float]:
    """Medians of steps per second of wall time and per second of this process's CPU
    time over ``reps`` calls of ``run`` (which returns its steps). On a shared machine
    the CPU-time rate is what a core of one's own would give."""
    run()
    wall, cpu = [], []
    for _ in range(reps):
        t0, c0 = time.perf_counter(), time.process_time()
        n = run()
        wall.append(n / (time.perf_counter() - t0))
        cpu.append(n / max(time.process_time() - c0, 1e-9))
    return statistics.median(wall), statistics.median(cpu)


def vector_rate(n: int, steps: int, reps: int) -> tuple[float, float]:
    venv = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point", **OPTIONS)
    venv.reset(seed=0)
    actions = np.random.default_rng(0).integers(0, 8, (steps, n))

    def run() -> int:
        for a in actions:
            venv.step(a)
        return steps * n

    return median_rate(run, reps)


def single_rate(steps: int, reps: int) -> tuple[float, float]:
    env = gym.make(ID, **OPTIONS)
    env.reset(seed=0)
    actions = np.random.default_rng(0).integers(0, 8, steps).tolist()

    def run() -> int:
        for a in actions:
            env.step(a)
        return steps

    return median_rate(run, reps)


def gem_rate(steps: int, reps: int) -> tuple[float, float]:
    from pmsm_fcs.adapters import gem

    o = OPTIONS
    env = gem.make_env(pf.MotorParams.paper(), o["ts"], w_m=o["w_m"], i_d_ref=0.0, i_q_ref=4.76)
    actions = np.random.default_rng(0).integers(0, 8, steps).tolist()

    def run() -> int:
        env.reset(seed=0)
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        return steps

    return median_rate(run, reps)


def measure(reps: int, steps: int) -> dict[str, Any]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium's checker on GEM's spaces
        out: dict[str, Any] = {
            "machine": platform.processor() or platform.machine(),
            "cpus": os.cpu_count(),
            "load_average": os.getloadavg()[0],
            "reps": reps,
            "steps": steps,
            "gem": gem_rate(steps, reps),
            "single": single_rate(steps, reps),
            "vector": {n: vector_rate(n, steps, reps) for n in SIZES},
        }
    out["load_average_end"] = os.getloadavg()[0]
    return out


def report(r: dict[str, Any]) -> str:
    gem_wall, gem_cpu = r["gem"]
    lines = [
        f"{r['machine']}, {r['cpus']} CPUs, load average {r['load_average']:.1f} at the "
        f"start, {r['load_average_end']:.1f} at the end; "
        f"medians of {r['reps']} x {r['steps']} steps",
        "",
        "| environment | drives | steps/s (wall) | vs GEM | steps per CPU-second | vs GEM |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    rows = [("GEM Finite-CC-PMSM-v0", 1, r["gem"])]
    rows.append(("pmsm_fcs/CurrentControl-v0, gymnasium.make", 1, r["single"]))
    rows += [("pmsm_fcs/CurrentControl-v0, make_vec", n, v) for n, v in r["vector"].items()]
    for name, n, (wall, cpu) in rows:
        lines.append(
            f"| {name} | {n} | {wall:,.0f} | {wall / gem_wall:,.0f} | {cpu:,.0f} | "
            f"{cpu / gem_cpu:,.0f} |"
        )
    wall, cpu = r["vector"][max(SIZES)]
    for label, rate, ref in (("wall", wall, gem_wall), ("CPU", cpu, gem_cpu)):
        met = rate >= GOAL_RATE and rate / ref >= GOAL_RATIO
        lines.append(
            f"goal at {max(SIZES)} drives ({label} time): >= {GOAL_RATE:,} steps/s and "
            f">= {GOAL_RATIO:,.0f} x GEM: " + ("met" if met else "NOT met")
        )
    return "\n".join(lines)


def main(argv: Any = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--json", help="also write the figures to this file")
    args = ap.parse_args(argv)
    r = measure(args.reps, args.steps)
    print(report(r))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(r, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
