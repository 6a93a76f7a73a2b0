"""What ``pmsm-fcs simulate`` prints about a run: the drive, the controller, the extremes,
and the metrics (a scenario's windows, or one's own drive's last tenth)."""

from __future__ import annotations

import json
from typing import Any, Optional

from ..errors import ParameterError


def print_own_metrics(cfg: Any, r: Any) -> None:
    """The metrics of one's own drive: over the last tenth of the run (at least one period)
    the speed and its error, the mean torque and currents; the switching frequency; the
    phase-current THD there when the speed is steady enough for one."""
    import numpy as np

    from ..analysis import metrics
    from ..simulation import rad_s_to_rpm

    n = len(r)
    tail = slice(n - max(1, n // 10), n)
    rpm = rad_s_to_rpm(r.w_m[tail])
    err = rpm - rad_s_to_rpm(r.w_ref[tail])
    t0 = r.t[tail][0]
    print(f"last {1e3 * (r.t[-1] - t0 + r.ts):.1f} ms: speed {rpm.mean():.2f} rpm "
          f"(max |error| {np.abs(err).max():.2f} rpm), T_e {r.T_e[tail].mean():.4f} N m "
          f"(std {r.T_e[tail].std():.4f}), i_d {r.i_d[tail].mean():.4f} A, i_q "
          f"{r.i_q[tail].mean():.4f} A (iq* {r.i_q_ref[tail].mean():.4f} A)")  # fmt: skip
    f_sw = metrics.switching_frequency(r.state, r.ts)
    if r.edges is not None:  # the plant's leg edges (PWM, dead time included)
        f_sw = float(r.edges[tail].sum()) / (6.0 * len(r.edges[tail]) * r.ts)
    line = f"switching frequency {f_sw / 1e3:.2f} kHz"
    f1 = cfg.motor.p * abs(float(r.w_m[tail].mean())) / (2 * np.pi)
    try:
        m = r.metrics(float(r.t[tail][0]), float(r.t[-1]) + 0.5 * r.ts)
        if m["valid"]:
            line += (f"; i_a over {m['periods']} periods of {f1:.1f} Hz: THD50 "
                     f"{m['thd50']:.2f} %, TD {m['td']:.2f} % (the current between the "
                     f"samples; of the samples: THD50 {m['thd50_sampled']:.2f} %, TD "
                     f"{m['td_sampled']:.2f} %)")  # fmt: skip
    except ParameterError:  # too short a window, or no rotation: no THD to report
        pass
    print(line)


def print_run(args: Any, cfg: Any, scenario: Optional[Any], r: Any, wall: float) -> None:
    """The summary of the run ``r`` of ``cfg`` (``scenario`` None: one's own drive), which
    took ``wall`` seconds."""
    from ..experiments import paper as rep
    from ..report import text as tx

    ctrl = cfg.controller()
    horizon = getattr(ctrl, "horizon", None)  # a modulated controller has its modulator
    speed_loop = cfg.speed_loop
    name = f"{args.strategy}-{horizon}" if horizon else f"{args.strategy} + {cfg.modulator}"
    label = f"{name}, {speed_loop}" + (
        f" ({args.eso_gains})" * (speed_loop == "eso")
    )
    if scenario is not None:
        print(f"{scenario.name}: {scenario.description}")
    else:
        print(f"{cfg.label}: {json.dumps(cfg.motor.to_dict())}")
    extras = []
    if cfg.i_d_ref != 0.0:
        extras.append(f"id* {cfg.i_d_ref}")
    if speed_loop != "none":
        extras.append(f"iq* limit {cfg.i_q_limit_in_force:.3f} A")
    if cfg.dead_time:
        extras.append(f"dead time {cfg.dead_time * 1e6:g} us")
    print(f"controller {label}, ts = {args.ts * 1e6:g} us, {len(r):,} periods, "
          f"{wall:.2f} s wall ({len(r) / wall:,.0f} periods/s)"
          + "".join(f", {e}" for e in extras))  # fmt: skip
    print(f"max |i_d|, |i_q| = {abs(r.i_d).max():.3f}, {abs(r.i_q).max():.3f} A; "
          f"limited decisions: {int(r.limited.sum())}; faults: {int(r.fault.sum())}")  # fmt: skip
    if scenario is None:
        print_own_metrics(cfg, r)
    else:
        variant = rep.Variant("cli", label, args.strategy, horizon, speed_loop,
                              args.eso_gains, args.im_cost)  # fmt: skip
        try:
            records = rep.evaluate(scenario, variant, r)
        except ParameterError as exc:  # a window too short for a THD, say
            print(f"metrics not computed: {exc}")
            records = []
        for rec in records:
            m = rec["metrics"]
            if m["thd50"] is not None:
                print(f"  {rec['window']:>9}: THD50 a/b/c {tx.abc(m['thd50'], 2)} %, "
                      f"TD {tx.abc(m['td'], 2)} %, f_sw {tx.khz(m)} kHz, speed pp "
                      f"{tx.f(m['speed_ripple_pp_rpm'], 2)} rpm, torque std "
                      f"{tx.f(m['torque_ripple_std_nm'])} N m")  # fmt: skip
            else:
                print(f"  {rec['window']:>9}: e_max {tx.f(m['e_max_rpm'], 2)} rpm, t_c "
                      f"{tx.f(m['t_c_s'])} s, t_c torque {tx.f(m['t_c_torque_s'])} s")  # fmt: skip
