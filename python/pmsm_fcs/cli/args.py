"""Argument types of the command line that refuse what cannot be simulated, with the range.

``argparse`` turns a :class:`argparse.ArgumentTypeError` into one line (``error: argument
--ts: ...``) and exit status 2, before any work starts.
"""

from __future__ import annotations

import argparse
import math
from typing import Any, Callable


def bounded(lo: float, hi: float, unit: str = "", *, lo_open: bool = False) -> Callable:
    """A float type accepting ``lo <= x <= hi`` (``lo < x`` with ``lo_open``)."""
    low = "above" if lo_open else "from"
    allowed = f"{low} {lo:g} to {hi:g}" + (f" {unit}" if unit else "")

    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        ok = math.isfinite(x) and (lo < x if lo_open else lo <= x) and x <= hi
        if not ok:
            raise argparse.ArgumentTypeError(f"{text} is not allowed: expected {allowed}")
        return x

    parse.__name__ = "number"  # what argparse names in "invalid number value"
    return parse


def bounded_int(lo: int, hi: int) -> Callable:
    """An integer type accepting ``lo <= n <= hi``."""

    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not lo <= n <= hi:
            raise argparse.ArgumentTypeError(f"{text} is not allowed: expected {lo} to {hi}")
        return n

    parse.__name__ = "integer"
    return parse


def add_horizon_and_cost(parser: Any) -> None:
    """``--horizon`` and ``--cost`` of the current controller on ``parser`` (a parser or an
    argument group): the names, horizon ranges and defaults of the core's strategy table
    (spec §5) and its stage-cost norms (spec §4), for every command that builds one."""
    from .. import _core

    table = _core.STRATEGIES
    parser.add_argument("--horizon", type=int, default=None,
                        help="prediction horizon N; default and range per strategy: " + ", ".join(
                            f"{name} {d} ({lo}-{hi})" for name, (lo, hi, d) in table.items()
                        ))  # fmt: skip
    parser.add_argument("--cost", default=_core.DEFAULT_COST, choices=_core.COSTS,
                        help="stage cost norm (spec §4; default %(default)s)")  # fmt: skip


__all__ = ["add_horizon_and_cost", "bounded", "bounded_int"]
