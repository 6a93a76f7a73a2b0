"""The ``reproduce`` subcommand (:func:`pmsm_fcs.experiments.reproduce.reproduce`)."""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

from .. import outputs, sweep
from ..errors import ParameterError
from ..experiments.reproduce import reproduce

#: What ``pip install 'pmsm-fcs[report]'`` adds, for the figures and the progress bar.
REPORT_EXTRA = ("matplotlib", "tqdm")


def register(subparsers: Any) -> None:
    """Add the ``reproduce`` subcommand (see :mod:`pmsm_fcs.cli`)."""
    p = subparsers.add_parser(
        "reproduce",
        help="run the paper's scenarios; write report.md, results.json and figures",
        description="Simulate the paper's scenarios for MPCC, IM MPCC and IM MPCC+DC and "
        "compare with the paper's numbers; then the studies beyond the paper (THD against "
        "switching frequency, IM against the exact search, mismatch and sensor faults). "
        "Needs no configuration.",
    )
    p.add_argument("--out", default="reproduce", help="output directory (default ./reproduce)")
    p.add_argument("--quick", action="store_true", help="shorter runs (under a minute)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="local worker processes (default: one per CPU; 1 = in this process)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="send the runs to a Dask cluster, e.g. tcp://host:8786 (needs pmsm-fcs[dask])",
    )
    p.add_argument(
        "--engine",
        default="auto",
        choices=sweep.ENGINES,
        help=argparse.SUPPRESS,  # kept for compatibility: one closed loop, in Rust
    )
    p.add_argument(
        "--ensemble",
        type=int,
        default=None,
        metavar="N",
        help="runs per ensemble: members differ in the initial rotor angle (uniform over an "
        "electrical period) and, with noise, the noise seed (default 16; 4 with --quick; "
        "1 = the single reference runs of earlier versions)",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=0,
        help="ensemble seed: which members are drawn (default 0, whose member 0 is the "
        "reference run)",
    )
    p.add_argument(
        "--cache",
        default=None,
        metavar="DIR",
        help="keep each ensemble's results in DIR, keyed by its complete settings (with the "
        "package version and the core's build); a rerun reuses what did not change and the "
        "report says what was reused",
    )
    p.set_defaults(func=_main)


def _main(args: Any) -> int:
    try:
        outputs.check_dir("--out", args.out)  # before the work, not after it
        cpus = os.cpu_count() or 1
        if args.workers is not None and args.workers > cpus:
            print(f"pmsm-fcs reproduce: --workers {args.workers} capped at the {cpus} CPUs",
                  file=sys.stderr)  # fmt: skip
        out = reproduce(
            args.out,
            args.quick,
            not args.no_progress,
            args.workers,
            args.scheduler,
            args.engine,
            args.ensemble,
            args.seed,
            args.cache,
        )
    except ModuleNotFoundError as exc:
        why = (
            exc
            if exc.name not in REPORT_EXTRA
            else (f"the report needs {exc.name}: pip install 'pmsm-fcs[report]'")
        )
        print(f"pmsm-fcs reproduce: error: {why}", file=sys.stderr)
        return 2
    except (ParameterError, ConnectionError) as exc:
        print(f"pmsm-fcs reproduce: error: {exc}", file=sys.stderr)
        return 2
    except sweep.WorkerDied as exc:
        keep = (
            f"the finished ensembles are in the cache {args.cache}: a rerun with the same "
            "--cache reuses them"
            if args.cache
            else "rerun with --cache DIR to keep finished ensembles across a failure"
        )
        print(f"pmsm-fcs reproduce: error: {exc}; {keep}", file=sys.stderr)
        return 1
    except OSError as exc:  # the disk filled up while writing: the previous results stay
        print(
            f"pmsm-fcs reproduce: error: writing the results failed ({exc}); "
            f"{args.out} keeps what it had",
            file=sys.stderr,
        )
        return 1
    print(f"wrote {out / 'report.md'}, {out / 'results.json'} and the figures")
    return 0
