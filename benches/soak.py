"""Soak: 10 s of simulated time (333,333 periods at 30 us) in closed loop, checked for
drift, NaN and memory growth.

Run: python benches/soak.py [--seconds 10] [--strategy im] [--horizon 2] [--speed-loop pi]

The speed reference alternates 1000 / 750 rpm and the load 0 / 5 N m every second, so the
run crosses many transients. For every second it prints the speed error and q-current
tracking error over its last 0.2 s (after the transient) and the largest current; it
fails (exit 1) on any NaN, on a current above i_max plus one period's ripple, or when the
end-of-second speed error of the last second exceeds that of the first by more than
0.5 rpm (drift). Memory: the process's resident set after the first run and after two more
identical runs whose results are dropped (a leak would grow it); then ten million
decisions of the Rust core alone.
"""

from __future__ import annotations

import argparse
import resource
import sys
import time

import numpy as np

import pmsm_fcs as pf
from pmsm_fcs.simulation import SimConfig, Steps, rpm_to_rad_s, run


def rss_mb() -> float:
    """Current resident set size of this process [MB] (Linux /proc; else the peak)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def config(seconds: float, strategy: str, horizon: int, speed_loop: str) -> SimConfig:
    n = int(seconds)
    w = Steps(
        rpm_to_rad_s(1000.0),
        tuple((k, rpm_to_rad_s(750.0 if k % 2 else 1000.0)) for k in range(1, n)),
    )
    load = Steps(0.0, tuple((k + 0.5, 5.0 if k % 2 == 0 else 0.0) for k in range(n)))
    return SimConfig(motor=pf.MotorParams.paper(), ts=30e-6, strategy=strategy,
                     horizon=horizon, speed_loop=speed_loop, eso="bandwidth",
                     w_ref=w, t_load=load, t_end=seconds)  # fmt: skip


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--strategy", default="im")
    ap.add_argument("--horizon", type=int, default=2)
    ap.add_argument("--speed-loop", default="pi", choices=["pi", "eso"])
    args = ap.parse_args()
    cfg = config(args.seconds, args.strategy, args.horizon, args.speed_loop)
    i_max = cfg.motor.i_max
    rss0 = rss_mb()
    t0 = time.perf_counter()
    res = run(cfg)
    wall = time.perf_counter() - t0
    rss1 = rss_mb()
    arrays_mb = sum(a.nbytes for a in res.arrays().values()) / 2**20
    print(f"{len(res):,} periods ({args.seconds:g} s simulated) in {wall:.1f} s wall "
          f"({len(res) / wall:,.0f} periods/s), {args.strategy}-{args.horizon}, "
          f"{args.speed_loop}")  # fmt: skip
    ok = True
    finite = all(np.all(np.isfinite(a)) for a in res.arrays().values() if a.dtype.kind == "f")
    print(f"all arrays finite: {finite}")
    ok &= finite
    # Bound: i_max plus the largest change of the current in one period (|di/dt| ts with
    # the full DC-link voltage and the back-EMF at the top speed over the inductance).
    w_e = cfg.motor.p * rpm_to_rad_s(1000.0)
    ripple = cfg.ts * (cfg.motor.vdc + w_e * cfg.motor.psi_f) / min(cfg.motor.ld, cfg.motor.lq)
    errs = []
    print(" second | speed err [rpm] | iq rms err [A] | max |i_dq| [A]")
    for k in range(int(args.seconds)):
        win = res.window(k + 0.8, k + 1.0)
        e = pf.simulation.rad_s_to_rpm(np.mean(win.w_m - win.w_ref))
        iq = float(np.sqrt(np.mean((win.i_q - win.i_q_ref) ** 2)))
        whole = res.window(k, k + 1.0)
        imax = float(max(np.max(np.abs(whole.i_d)), np.max(np.abs(whole.i_q))))
        errs.append(abs(e))
        print(f" {k + 1:6d} | {e:15.3f} | {iq:14.3f} | {imax:13.3f}")
        ok &= imax <= i_max + ripple
    drift = errs[-1] - errs[0]
    print(f"drift of the end-of-second speed error (last - first): {drift:+.3f} rpm")
    ok &= drift <= 0.5
    run(cfg)
    run(cfg)
    rss3 = rss_mb()
    print(f"RSS: before {rss0:.0f} MB, after one run {rss1:.0f} MB, after three "
          f"{rss3:.0f} MB; result arrays {arrays_mb:.0f} MB")  # fmt: skip
    ok &= rss3 <= rss1 + 16  # the later runs' results are freed: no growth beyond noise
    # The Rust core alone: ten million decisions, resident set before and after.
    ctrl = pf.Controller(cfg.motor, strategy=args.strategy, horizon=args.horizon)
    n = len(res)
    args7 = (res.i_d, res.i_q, res.theta_e, cfg.motor.p * res.w_m, res.i_d_ref, res.i_q_ref,
             res.state.astype(np.int64))  # fmt: skip
    ctrl.decide_batch(*args7)
    before = rss_mb()
    for _ in range(max(1, 10_000_000 // n)):
        ctrl.decide_batch(*args7)
    print(f"core: {max(1, 10_000_000 // n) * n:,} decisions, RSS {before:.0f} -> "
          f"{rss_mb():.0f} MB")  # fmt: skip
    ok &= rss_mb() <= before + 8
    print("soak:", "PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
