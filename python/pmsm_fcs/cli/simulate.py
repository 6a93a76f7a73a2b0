"""``pmsm-fcs simulate``: one drive in closed loop, your own or one of the paper's scenarios.

Your own drive (docs/user-guide.md, "The simulate command")::

    pmsm-fcs simulate --motor examples/motors/servo_2p2nm.toml --speed 0:1000,0.1:-1000 \
        --load 0:0,0.05:1.5 --strategy im --horizon 2 --out run.csv --plot run.svg

A paper scenario::

    pmsm-fcs simulate --scenario load_step --strategy im --horizon 2 --eso --out run.npz

prints the run's metrics (always, also without ``--out``); ``--out`` writes every logged
array of :class:`pmsm_fcs.simulation.Results` in the format its extension names (``.npz``,
``.csv`` with its metadata in the sidecar ``<name>.json``, ``.mat``), to exactly that path;
``--plot`` draws the run (png, svg or pdf by extension). Every path is checked before the
run, every file is written whole or not at all, and a number outside what can be simulated
is refused before any work.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
import warnings
from pathlib import Path
from typing import Any, Optional

from ..errors import ParameterError
from ..experiments import scenarios
from .args import add_horizon_and_cost, bounded, bounded_int
from .simulate_inputs import MAX_LOAD, MAX_RPM, MAX_T, i_d_ref, mismatch, read_series, steps
from .simulate_outputs import OUT_FORMATS, PLOT_FORMATS, check_memory, check_outputs, publish
from .simulate_report import print_run

__all__ = ["OUT_FORMATS", "PLOT_FORMATS", "main", "read_series", "register", "save"]

#: save: kept importable from here (it writes one output, as one set with its sidecar).
from .simulate_outputs import save  # noqa: E402


def _scenario_lines() -> str:
    width = max(len(n) for n in scenarios.names())
    lines = [f"  {n:<{width}}  {scenarios.get(n).description}" for n in scenarios.names()]
    return "scenarios (--scenario NAME):\n" + "\n".join(lines)


def register(subparsers: Any) -> None:
    """Add the ``simulate`` subcommand (see :mod:`pmsm_fcs.cli`)."""
    from .. import _core

    p = subparsers.add_parser(
        "simulate",
        help="simulate one drive (your motor and profiles, or a paper scenario); "
        "metrics, .npz/.csv/.mat, a figure",
        description="Simulate one drive in closed loop: your motor (--motor) with your speed "
        "and load profiles, or one of the paper's scenarios (--scenario). Prints the "
        "metrics; --out saves the traces, --plot draws them. Units: SI, speeds in rpm on "
        "the command line, conventions in docs/conventions.md.",
        epilog=_scenario_lines(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    g = p.add_argument_group("the drive")
    g.add_argument("--scenario", default=None, choices=scenarios.names(), metavar="NAME",
                   help="one of the paper's scenarios (listed below), instead of "
                   "--speed/--load")  # fmt: skip
    g.add_argument("--quick", action="store_true", help="the scenario's short variant")
    g.add_argument("--motor", default=None, metavar="FILE",
                   help="the motor, a TOML or JSON file (MotorParams.from_file; default the "
                   "paper's motor)")  # fmt: skip
    g.add_argument("--speed", type=steps(MAX_RPM, "rpm"), default=None, metavar="T:RPM,...",
                   help="speed reference steps, t [s] : speed [rpm] (default 0:1000)")  # fmt: skip
    g.add_argument("--speed-csv", default=None, metavar="FILE",
                   help="speed reference time series, rows t [s], speed [rpm]")  # fmt: skip
    g.add_argument("--load", type=steps(MAX_LOAD, "N m"), default=None, metavar="T:NM,...",
                   help="load torque steps, t [s] : torque [N m] (default 0:0)")  # fmt: skip
    g.add_argument("--load-csv", default=None, metavar="FILE",
                   help="load torque time series, rows t [s], torque [N m]")  # fmt: skip
    g.add_argument("--held-speed", action="store_true",
                   help="a dynamometer holds the speed at the first --speed value (the load "
                   "is ignored)")  # fmt: skip
    g.add_argument("--t-end", type=bounded(0.0, MAX_T, "s", lo_open=True), default=None,
                   help="duration [s], up to 100 (default: the scenario's, or 0.1 s after the "
                   "last profile change)")  # fmt: skip
    g.add_argument("--dead-time", type=bounded(0.0, 1e-4, "s"), default=0.0,
                   help="inverter dead time [s] per leg transition, in the plant "
                   "(default 0: ideal)")  # fmt: skip
    g = p.add_argument_group("the current controller")
    # Names, horizon ranges and defaults come from the core's strategy table (spec §5).
    table = _core.STRATEGIES
    g.add_argument("--strategy", default=_core.DEFAULT_STRATEGY,
                   choices=tuple(table) + tuple(_core.MODULATED_STRATEGIES),
                   help="current controller (default %(default)s; foc, deadbeat and "
                   "modulation_limit are modulated: PWM with the carrier period --ts)")  # fmt: skip
    g.add_argument("--modulator", default=None, choices=_core.MODULATORS,
                   help="carrier modulator of a modulated --strategy (default svpwm)")  # fmt: skip
    g.add_argument("--current-bandwidth", type=bounded(1.0, 1e6, "Hz"), default=None,
                   help="current-loop bandwidth of foc [Hz] (default 0.05 / ts)")  # fmt: skip
    add_horizon_and_cost(g)
    g.add_argument("--im-cost", default=None, choices=_core.IM_COSTS,
                   help=f"what IM compares (im only; default {_core.DEFAULT_IM_COST})")  # fmt: skip
    g.add_argument("--lambda-sw", type=bounded(0.0, 1e3, "A"), default=0.0,
                   help="switching-effort weight per leg transition (spec §4)")  # fmt: skip
    g.add_argument("--angle-offset", type=bounded(0.0, 1.0), default=0.0,
                   help="angle of the voltage model, a fraction of a period of w_e ts, 0 to 1 "
                   "(docs/conventions.md, hold convention; default 0)")  # fmt: skip
    g.add_argument("--node-budget", type=bounded_int(1, 2**31 - 1), default=None,
                   help="stage-cost evaluations a decision may make (sphere only; default "
                   f"{_core.DEFAULT_NODE_BUDGET})")  # fmt: skip
    g.add_argument("--beam-width", type=bounded_int(0, _core.MAX_BEAM_WIDTH), default=None,
                   help="nodes per level of the beam that gives sphere decoding its first "
                   f"radius, 0 to {_core.MAX_BEAM_WIDTH} (sphere only; default "
                   f"{_core.DEFAULT_BEAM_WIDTH}: none)")  # fmt: skip
    g.add_argument("--relaxed-bound", action="store_true", default=None,
                   help="sphere decoding with Geyer and Quevedo's bound as well (l2 with "
                   "--lambda-sw > 0; fewer evaluations, not less time: "
                   "docs/sphere-decoding.md; sphere only; default off)")  # fmt: skip
    g.add_argument("--ts", type=bounded(1e-6, 1e-3, "s"), default=30e-6,
                   help="sample time [s], 1e-6 to 1e-3 (default 30e-6)")  # fmt: skip
    g.add_argument("--mismatch", type=mismatch, action="append", default=[],
                   metavar="NAME=FACTOR",
                   help="scale a parameter of the controller's model; repeatable")  # fmt: skip
    g = p.add_argument_group("references and the speed loop")
    g.add_argument("--speed-loop", default=None, choices=_core.SPEED_LOOPS,
                   help="speed controller (default pi; none takes iq* from --iq)")  # fmt: skip
    g.add_argument("--eso", action="store_true", help="ESO speed loop with compensation")
    g.add_argument("--eso-gains", default=None, choices=_core.ESO_PRESETS,
                   help="the ESO's gains (with --eso; default paper)")  # fmt: skip
    g.add_argument("--alpha", type=bounded(0.1, 1e5, "rad/s"), default=None,
                   help="speed-loop bandwidth [rad/s] (default 2 pi 20 Hz)")  # fmt: skip
    g.add_argument("--iq", type=steps(1e4, "A"), default=None, metavar="T:A,...",
                   help="iq* steps, t [s] : current [A], with --speed-loop none")  # fmt: skip
    g.add_argument("--id-ref", type=i_d_ref, default=0.0, metavar="A|mtpa",
                   help="d-axis reference: a constant [A] or mtpa (default 0)")  # fmt: skip
    g.add_argument("--iq-limit", type=bounded(0.0, 1e4, "A", lo_open=True), default=None,
                   help="where the speed loop saturates iq* [A] (default: the one-period "
                   "ripple bound below i_max; i_max is the paper's setting)")  # fmt: skip
    g = p.add_argument_group("sensors")
    g.add_argument("--current-noise", type=bounded(0.0, 100.0, "A"), default=0.0,
                   help="phase-current noise std [A], up to 100")  # fmt: skip
    g.add_argument("--speed-noise", type=bounded(0.0, 1e3, "rad/s"), default=0.0,
                   help="speed noise std [rad/s], up to 1000")  # fmt: skip
    g.add_argument("--current-offset", type=bounded(-100.0, 100.0, "A"), nargs=3,
                   default=(0.0, 0.0, 0.0),
                   metavar=("A", "B", "C"), help="phase-current sensor offsets [A]")  # fmt: skip
    g.add_argument("--seed", type=bounded_int(0, 2**63 - 1), default=0,
                   help="seed of the measurement noise")  # fmt: skip
    g = p.add_argument_group("outputs")
    g.add_argument("--out", default=None,
                   help="write the traces to this file, format by extension: "
                   f"{', '.join(OUT_FORMATS)} (.csv: metadata in <name>.json; default: print "
                   "the metrics only)")  # fmt: skip
    g.add_argument("--csv", default=None, help="also write this CSV file")
    g.add_argument("--plot", default=None, metavar="FILE",
                   help=f"draw the run to this file: {', '.join(PLOT_FORMATS)} by "
                   "extension")  # fmt: skip
    p.add_argument(
        "--engine", default="auto", choices=("auto", "rust"), help=argparse.SUPPRESS
    )  # kept for compatibility: one loop, in Rust
    p.set_defaults(func=main)


def main(args: Any) -> int:
    """Run ``pmsm-fcs simulate`` with parsed arguments; returns the exit code."""
    try:
        return _simulate(args)
    except ParameterError as exc:  # a bad value: say which, without a traceback
        print(f"pmsm-fcs simulate: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # the disk filled up or went away while writing
        print(f"pmsm-fcs simulate: error: writing failed: {exc}", file=sys.stderr)
        return 1
    except MemoryError:  # past the estimate of check_memory: say so, without a traceback
        print("pmsm-fcs simulate: error: out of memory: expected a shorter --t-end, a longer "
              "--ts, or fewer outputs; no file was written", file=sys.stderr)  # fmt: skip
        return 1


def _motor(args: Any) -> Any:
    from .. import _core, motors

    if args.motor is None:
        return _core.MotorParams.paper()
    if not os.path.lexists(args.motor):
        raise ParameterError(f"--motor = {args.motor!r} is not allowed: no such file")
    try:
        return motors.from_file(args.motor)
    except ParameterError as exc:
        raise ParameterError(f"--motor: {exc}") from None


#: The controller options that one strategy alone reads, and that strategy.
_READ_BY = {"node_budget": "sphere", "beam_width": "sphere", "relaxed_bound": "sphere",
            "im_cost": "im"}  # fmt: skip


def _ignored(args: Any, speed_loop: str) -> list[str]:
    """The options given that the chosen strategy or loop does not read (warned, not
    refused: the run is the same without them)."""
    found = [
        f"--{name.replace('_', '-')} is ignored by --strategy {args.strategy} (only {reader} "
        "reads it)"
        for name, reader in _READ_BY.items()
        if getattr(args, name) is not None and args.strategy != reader
    ]
    if args.eso_gains is not None and speed_loop != "eso":
        found.append(f"--eso-gains is ignored by the {speed_loop} speed loop (only --eso reads it)")
    if speed_loop == "none":
        for option, value in (("--alpha", args.alpha), ("--iq-limit", args.iq_limit)):
            if value is not None:
                found.append(f"{option} is ignored with --speed-loop none (no speed loop)")
    elif args.iq is not None:
        found.append(
            f"--iq is ignored by the {speed_loop} speed loop (only --speed-loop none reads it)"
        )
    if args.held_speed and (args.load is not None or args.load_csv is not None):
        found.append(
            "--load/--load-csv is ignored with --held-speed (the dynamometer holds the speed)"
        )
    if args.quick and args.scenario is None:
        found.append("--quick is ignored without --scenario (it picks a scenario's short variant)")
    return found


def _last_change(*profiles: Any) -> float:
    return max((p.changes[-1][0] for p in profiles if getattr(p, "changes", ())), default=0.0)


def _config(args: Any) -> tuple[Any, Optional[Any]]:
    """The SimConfig of the command line, and the scenario (None for one's own drive)."""
    from .. import _core
    from ..simulation import SimConfig, Steps, rpm_to_rad_s

    own = {
        "--speed": args.speed, "--speed-csv": args.speed_csv, "--load": args.load,
        "--load-csv": args.load_csv, "--iq": args.iq, "--held-speed": args.held_speed or None,
    }  # fmt: skip
    for a, b in (("--speed", "--speed-csv"), ("--load", "--load-csv")):
        if own[a] is not None and own[b] is not None:
            raise ParameterError(f"{a} and {b} are not allowed together: give one of them")
    if args.eso and args.speed_loop not in (None, "eso"):
        raise ParameterError(f"--eso and --speed-loop {args.speed_loop} are not allowed together")
    speed_loop = "eso" if args.eso else (args.speed_loop or "pi")
    for text in _ignored(args, speed_loop):
        print(f"pmsm-fcs simulate: warning: {text}", file=sys.stderr)
    # The defaults of the options that are None so that giving one can be noticed.
    args.im_cost = args.im_cost or _core.DEFAULT_IM_COST
    args.eso_gains = args.eso_gains or "paper"
    motor = _motor(args)
    ctrl_motor = motor.replace(**{k: getattr(motor, k) * f for k, f in args.mismatch})
    options: dict[str, Any] = dict(
        controller_motor=ctrl_motor,
        strategy=args.strategy,
        horizon=args.horizon,
        im_cost=args.im_cost,
        lambda_sw=args.lambda_sw,
        cost=args.cost,
        angle_offset=args.angle_offset,
        **{
            n: getattr(args, n) if args.strategy == "sphere" else None
            for n, reader in _READ_BY.items()
            if reader == "sphere"
        },  # fmt: skip
        speed_loop=speed_loop,
        eso=args.eso_gains,
        ts=args.ts,
        i_d_ref=args.id_ref,
        i_q_limit=args.iq_limit,  # None: the simulator's default, also for a scenario
        dead_time=args.dead_time,
        current_noise_std=args.current_noise,
        speed_noise_std=args.speed_noise,
        current_offset=tuple(args.current_offset),
        seed=args.seed,
    )
    if args.alpha is not None:
        options["alpha"] = args.alpha
    if args.strategy in _core.MODULATED_STRATEGIES:  # a modulated controller reads none of these
        for name in ("horizon", "im_cost", "lambda_sw", "cost", "angle_offset", "node_budget",
                     "beam_width", "relaxed_bound"):  # fmt: skip
            options.pop(name)
        options.update(modulator=args.modulator, current_bandwidth=args.current_bandwidth)
    elif args.modulator is not None or args.current_bandwidth is not None:
        raise ParameterError(
            f"--modulator and --current-bandwidth are not allowed with --strategy "
            f"{args.strategy}: only {', '.join(_core.MODULATED_STRATEGIES)} read them"
        )
    if args.scenario is not None:
        given = [k for k, v in own.items() if v is not None]
        if given:
            raise ParameterError(
                f"--scenario and {given[0]} are not allowed together: a scenario has its own "
                "profiles"
            )
        scenario = scenarios.get(args.scenario, args.quick)
        if args.t_end is not None:
            t_end = args.t_end
            scenario = dataclasses.replace(
                scenario,
                t_end=t_end,
                windows=tuple(w for w in scenario.windows if w.t1 <= t_end),
                events=tuple(e for e in scenario.events if e.t_end <= t_end),
            )
        return scenario.config(motor=motor, **options), scenario
    speed = args.speed
    if args.speed_csv is not None:
        speed = read_series(args.speed_csv, MAX_RPM, "rpm", print, "--speed-csv")
    if speed is None:
        speed = Steps(1000.0)
    load = args.load
    if args.load_csv is not None:
        load = read_series(args.load_csv, MAX_LOAD, "N m", print, "--load-csv")
    if load is None:
        load = Steps(0.0)
    w_ref = Steps(rpm_to_rad_s(speed.initial),
                  tuple((t, rpm_to_rad_s(v)) for t, v in speed.changes))  # fmt: skip
    t_end = args.t_end
    if t_end is None:
        t_end = _last_change(speed, load, args.iq) + 0.1
    if args.iq is not None:
        options["i_q_ref"] = args.iq
    if args.held_speed:
        options.update(held_speed=True, w_m0=w_ref.initial)
    name = Path(args.motor).stem if args.motor else "paper motor"
    return SimConfig(motor=motor, w_ref=w_ref, t_load=load, t_end=t_end, label=name,
                     **options), None  # fmt: skip


def _simulate(args: Any) -> int:
    from ..sweep import simulate

    # Output paths first (against the inputs too), before anything is read or run.
    check_outputs(args)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            cfg, scenario = _config(args)
        except argparse.ArgumentTypeError as exc:
            raise ParameterError(str(exc)) from None
    for w in caught:  # the motor's plausibility, as one line each
        print(f"pmsm-fcs simulate: warning: {w.message}", file=sys.stderr)
    check_memory(args, cfg)
    start = time.perf_counter()
    r = simulate(cfg, args.engine)
    wall = time.perf_counter() - start
    figure = r.plot() if args.plot is not None else None
    files = publish(r, args, figure)
    print_run(args, cfg, scenario, r, wall)
    if files:
        print("wrote " + ", ".join(files))
    return 0
