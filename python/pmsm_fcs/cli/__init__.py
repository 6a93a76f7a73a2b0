"""The ``pmsm-fcs`` command: ``reproduce``, ``simulate`` and ``bench``.

Each subcommand lives in its own module, which provides ``register(subparsers)`` (adds
its parser and sets ``func``); this file only assembles them.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading
from collections.abc import Sequence
from typing import Optional

#: (module, subcommand) pairs, imported lazily so ``--help`` stays fast.
SUBCOMMANDS = (
    ("pmsm_fcs.cli.reproduce", "reproduce"),
    ("pmsm_fcs.cli.simulate", "simulate"),
    ("pmsm_fcs.bench", "bench"),
    ("pmsm_fcs.cli.fmu", "export-fmu"),
)


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    parser = argparse.ArgumentParser(
        prog="pmsm-fcs",
        description="FCS-MPC current control of PMSM drives: reproduce the paper, "
        "simulate one scenario, benchmark the controllers' latency.",
    )
    parser.add_argument("--version", action="version", version=f"pmsm-fcs {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module, _name in SUBCOMMANDS:
        importlib.import_module(module).register(sub)
    return parser


class Terminated(BaseException):
    """SIGTERM, raised in the main thread like Ctrl-C's KeyboardInterrupt, so that the same
    clean-up runs (the sweep's workers are stopped, no output is left half-written)."""


def _terminate(signum: int, frame: object) -> None:
    raise Terminated


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the command; the exit status: 0, 1 (writing failed), 2 (bad input), 130 (Ctrl-C),
    143 (SIGTERM). An interruption prints one line, never a traceback."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if main_thread else None
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print(f"pmsm-fcs {args.command}: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print(f"pmsm-fcs {args.command}: terminated", file=sys.stderr)
        return 143
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous)
