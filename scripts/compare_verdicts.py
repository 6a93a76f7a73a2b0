#!/usr/bin/env python3
"""Every verdict of two reproductions side by side: ``python scripts/compare_verdicts.py
A/results.json B/results.json`` lists the verdicts that differ (by their path in the
file) and counts those that agree, for the check that a rerun with another ensemble seed
(``pmsm-fcs reproduce --seed 1``) changes no verdict beyond its own uncertainty (issue 23).

A change between "not resolved" and a resolved verdict is a tie at the edge of the
interval, and is listed apart from a flip between "reproduces" and "does not reproduce"
(or "lower" and "higher"), which would be a changed finding. Exit status 1 on a flip.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Iterator
from typing import Any

TIES = {"not resolved", "not comparable"}
#: The fields that name a row of a list (the first one a row has).
IDS = ("f_sw_hz", "pulse_number", "speed_rpm", "ts", "c")


def verdicts(node: Any, path: str = "") -> Iterator[tuple[str, str]]:
    """``(path, verdict)`` of every ``"verdict"`` string under ``node``."""
    if isinstance(node, dict):
        for key, value in node.items():
            if key == "verdict" and isinstance(value, str):
                yield path, value
            else:
                yield from verdicts(value, f"{path}/{key}")
    elif isinstance(node, list):
        for i, value in enumerate(node):
            # A row is named by what it is at (a frequency, a pulse number, a speed), so
            # that rows of two runs pair up even where one run has a row the other lacks.
            name = next((f"{k}={value[k]:g}" for k in IDS if isinstance(value, dict)
                         and isinstance(value.get(k), (int, float))), str(i))  # fmt: skip
            yield from verdicts(value, f"{path}[{name}]")


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    a, b = (dict(verdicts(json.load(open(p, encoding="utf-8")))) for p in argv)
    same = sorted(k for k in a if k in b and a[k] == b[k])
    ties = sorted(k for k in a if k in b and a[k] != b[k] and (a[k] in TIES or b[k] in TIES))
    flips = sorted(k for k in a if k in b and a[k] != b[k] and k not in ties)
    only = sorted(set(a) ^ set(b))
    print(f"{len(same)} verdicts agree, {len(ties)} move to or from a tie, {len(flips)} flip; "
          f"{len(only)} are in one file only")  # fmt: skip
    for title, keys in (("ties", ties), ("FLIPS", flips)):
        for k in keys:
            print(f"{title}: {k}: {a[k]} -> {b[k]}")
    for k in only:
        print(f"one file only: {k}: {a.get(k, b.get(k))}")
    return 1 if flips else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
