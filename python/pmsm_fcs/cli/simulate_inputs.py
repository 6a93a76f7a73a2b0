"""What ``pmsm-fcs simulate`` reads from its command line and its profile files: the
``T:VALUE`` steps, the ``t,value`` time series, ``--mismatch`` and ``--id-ref``, with the
bounds that refuse a typo before any work."""

from __future__ import annotations

import argparse
import csv
import io
import math
from typing import Any, Callable, Optional

from .. import outputs
from ..errors import ParameterError
from .args import bounded

MOTOR_FIELDS = ("rs", "ld", "lq", "psi_f", "j", "b")
#: A model parameter may be off from the plant's by a factor of at most 100 either way.
FACTOR = bounded(0.01, 100.0)
#: Bounds of the profiles given on the command line: far beyond any drive of this kind,
#: near enough that a typo (an extra three zeros) is refused.
MAX_RPM = 1e5
MAX_LOAD = 1e4
MAX_T = 100.0


def mismatch(text: str) -> tuple[str, float]:
    name, _, value = text.partition("=")
    if name not in MOTOR_FIELDS or not value:
        raise argparse.ArgumentTypeError(
            f"--mismatch {text!r} is not allowed: expected NAME=FACTOR with NAME one of "
            f"{', '.join(MOTOR_FIELDS)}"
        )
    try:
        return name, FACTOR(value)
    except argparse.ArgumentTypeError as exc:
        raise argparse.ArgumentTypeError(f"--mismatch {text!r}: FACTOR {exc}") from None


def points(pairs: list[tuple[float, float]], what: str, bound: float) -> Any:
    """A :class:`~pmsm_fcs.simulation.Steps` from (t, value) points: each value holds from
    its time until the next point's; before the first point (if it is after 0) the value
    is 0."""
    from ..simulation import Steps

    last = -1.0
    for t, v in pairs:
        if not (0.0 <= t <= MAX_T) or t <= last:
            raise argparse.ArgumentTypeError(
                f"{what}: time {t:g} is not allowed: expected times from 0 to {MAX_T:g} s, "
                "strictly increasing"
            )
        if not abs(v) <= bound:
            raise argparse.ArgumentTypeError(
                f"{what}: value {v:g} is not allowed: expected -{bound:g} to {bound:g}"
            )
        last = t
    if not pairs:
        raise argparse.ArgumentTypeError(f"{what}: expected at least one point T:VALUE")
    if pairs[0][0] == 0.0:
        return Steps(pairs[0][1], tuple(pairs[1:]))
    return Steps(0.0, tuple(pairs))


def steps(bound: float, unit: str) -> Any:
    """The type of ``--speed``/``--load``/``--iq``: ``T:VALUE[,T:VALUE...]`` (t in s)."""

    def parse(text: str) -> Any:
        pairs = []
        for item in text.split(","):
            t, sep, v = item.strip().partition(":")
            try:
                if not sep:
                    raise ValueError
                pairs.append((float(t), float(v)))
            except ValueError:
                raise argparse.ArgumentTypeError(
                    f"{text!r} is not allowed: expected T:VALUE pairs separated by commas, "
                    f"t in s and the value in {unit} (like 0:1000,0.2:500)"
                ) from None
        return points(pairs, repr(text), bound)

    parse.__name__ = "profile"
    return parse


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def read_series(
    path: Any,
    bound: float,
    unit: str,
    note: Optional[Callable[[str], None]] = None,
    option: str = "path",
) -> Any:
    """A time-series CSV ``t,value`` (t in s, value in ``unit``) as a piecewise-constant
    profile (each row holds until the next).

    The file is read by the rule of :mod:`pmsm_fcs.outputs` (a regular file, or ``-`` for
    standard input; UTF-8, a spreadsheet's byte-order mark dropped). The first row is a
    header when none of its cells is a number, and only then; ``note``, when given, is
    told which the reading took. Every error names the file, the line and what was
    expected.
    """
    text = outputs.read_input(option, path)
    where = "standard input" if str(path) == "-" else str(path)
    expected = f"expected two numbers t,value (t in s, the value in {unit})"
    reader = csv.reader(io.StringIO(text, newline=""))
    pairs: list[tuple[float, float]] = []
    header = None
    last = -math.inf
    try:
        for row in reader:
            line = reader.line_num
            if not row or not any(c.strip() for c in row):
                continue
            if not pairs and header is None and not any(_is_number(c) for c in row):
                header = ",".join(row)
                continue
            try:
                if len(row) != 2:
                    raise ValueError
                t, v = float(row[0]), float(row[1])
            except ValueError:
                sep = next((c for c in ";\t|" if len(row) == 1 and c in row[0]), None)
                hint = f" separated by a comma, not {sep!r}" if sep else ""
                raise ParameterError(
                    f"{where} line {line} = {','.join(row)!r} is not allowed: {expected}{hint}"
                ) from None
            if not (0.0 <= t <= MAX_T) or t <= last:
                raise ParameterError(
                    f"{where} line {line}: time {t:g} is not allowed: expected times from 0 "
                    f"to {MAX_T:g} s, strictly increasing"
                )
            if not abs(v) <= bound:
                raise ParameterError(
                    f"{where} line {line}: value {v:g} is not allowed: expected -{bound:g} "
                    f"to {bound:g} {unit}"
                )
            last = t
            pairs.append((t, v))
    except csv.Error as exc:
        raise ParameterError(f"{where} line {reader.line_num}: {exc}: {expected}") from None
    if not pairs:
        raise ParameterError(f"{where}: no rows of numbers: {expected}")
    if note is not None:
        took = f"header {header!r} skipped" if header is not None else "no header"
        note(f"{where}: {took}, {len(pairs)} point{'s' * (len(pairs) != 1)} read")
    try:
        return points(pairs, where, bound)
    except argparse.ArgumentTypeError as exc:
        raise ParameterError(str(exc)) from None


def i_d_ref(text: str) -> Any:
    if text == "mtpa":
        return "mtpa"
    return bounded(-1e4, 1e4, "A")(text)
