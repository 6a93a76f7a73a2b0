"""The ``pmsm-fcs bench`` subcommand: its options (:func:`register`) and its run
(:func:`main`): the document, then the tables or the JSON."""

from __future__ import annotations

import json
import sys
from typing import Any

from .. import _core, outputs
from ..errors import ParameterError
from .run import BYTES_PER_DECISION, DECISIONS, MAX_DECISIONS, QUICK_DECISIONS, run_bench
from .spec import DEFAULT_STRATEGIES, parse_spec
from .table import format_table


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
            from . import capi

            doc["capi"] = capi.run(specs, doc["settings"]["decisions"], say, doc["strategies"])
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
    print(format_report(doc))
    if args.json:
        outputs.write_text(args.json, json.dumps(doc, indent=2) + "\n")
        print(f"\nwrote {args.json}")
    return 0


def format_report(doc: dict[str, Any]) -> str:
    """The whole text report of a document: the bench's tables, then the vector levels'
    and the C API's sections when the document has them."""
    text = format_table(doc)
    if "simd" in doc:
        from . import simd

        text += simd.format_section(doc)
    if "capi" in doc:
        from . import capi

        text += capi.format_section(doc)
    return text
