"""``pmsm-fcs export-fmu``: an FMI 2.0 co-simulation FMU of the current controller.

::

    pmsm-fcs export-fmu controller.fmu --strategy im --horizon 2 --ts 30e-6 \
        --motor examples/motors/servo_2p2nm.toml

writes the FMU (:func:`pmsm_fcs.fmu.export_fmu`; docs/spec.md, "FMU"): the binary for this
platform from the installed package (no compiler needed), the C sources, and the motor and
options as the start values of its parameters. One ``doStep`` of ``--ts`` is one period.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ..errors import ParameterError
from .args import add_horizon_and_cost, bounded, bounded_int


def register(subparsers: Any) -> None:
    from .. import _core

    p = subparsers.add_parser(
        "export-fmu",
        help="write an FMI 2.0 co-simulation FMU of the current controller",
        description="Write an FMI 2.0 co-simulation FMU of the current controller: one "
        "doStep of --ts is one control period (inputs i_d, i_q, theta_e, w_e, i_d_ref, "
        "i_q_ref; outputs state, s_a, s_b, s_c, cost, limited, fault, budget_hit).",
    )
    p.add_argument("out", metavar="OUT.fmu", help="the FMU file to write")
    p.add_argument("--motor", default=None, metavar="FILE",
                   help="the motor, a TOML or JSON file (default the paper's motor)")  # fmt: skip
    table = _core.STRATEGIES  # names, horizon ranges and defaults: the core's (spec §5)
    p.add_argument("--strategy", default=_core.DEFAULT_STRATEGY, choices=tuple(table),
                   help="current controller (default %(default)s)")  # fmt: skip
    add_horizon_and_cost(p)
    p.add_argument("--lambda-sw", type=bounded(0.0, 1e3, "A"), default=0.0,
                   help="switching-effort weight per leg transition (spec §4)")  # fmt: skip
    p.add_argument("--node-budget", type=bounded_int(1, 2**31 - 1), default=None,
                   help="sphere decoding's stage-cost evaluations per decision")  # fmt: skip
    p.add_argument("--beam-width", type=bounded_int(0, 64), default=None,
                   help="sphere decoding's beam: nodes per level of its first radius, 0 to 64 "
                   "(default 0: none)")  # fmt: skip
    p.add_argument("--relaxed-bound", action="store_true",
                   help="sphere decoding also prunes with Geyer and Quevedo's relaxed "
                   "cost-to-go (fewer evaluations, not less time; default off)")  # fmt: skip
    p.add_argument("--ts", type=bounded(1e-6, 1e-3, "s"), default=30e-6,
                   help="control period = the FMU's step size [s] (default 30e-6)")  # fmt: skip
    p.add_argument("--state0", type=bounded_int(0, 7), default=0,
                   help="the state applied before the first step (default 0)")  # fmt: skip
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .. import MotorParams
    from ..fmu import export_fmu

    try:
        motor = MotorParams.from_file(args.motor) if args.motor else MotorParams.paper()
        path = export_fmu(args.out, motor, ts=args.ts, strategy=args.strategy,
                          horizon=args.horizon, cost=args.cost, lambda_sw=args.lambda_sw,
                          node_budget=args.node_budget, state0=args.state0,
                          beam_width=args.beam_width,
                          relaxed_bound=args.relaxed_bound)  # fmt: skip
    except (ParameterError, ValueError) as exc:
        print(f"pmsm-fcs export-fmu: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"pmsm-fcs export-fmu: error: writing failed: {exc}", file=sys.stderr)
        return 1
    print(f"wrote {path}")
    return 0
