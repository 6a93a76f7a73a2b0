"""The order and the arithmetic of costs shared by the reference's searches (spec §4)."""

from __future__ import annotations

from .params import INF, MAX


def _saturate_cost(x: float) -> float:
    """A feasible cost that overflowed is the largest finite double (spec §4)."""
    return MAX if x == INF else x


def _add(a: float, b: float) -> float:
    """The sum of two costs: ``inf`` (beyond the limit) if either is, else saturated."""
    if a == INF or b == INF:
        return INF
    return _saturate_cost(a + b)


def _precedes(a: tuple[float, int, int], b: tuple[float, int, int]) -> bool:
    """spec §4 order: lower cost, then fewer transitions from the parent, then index."""
    return a[0] < b[0] or (a[0] == b[0] and (a[1] < b[1] or (a[1] == b[1] and a[2] < b[2])))


def _best_index(keys: list[tuple[float, int, int]], skip=None) -> int:
    best = -1
    for k in keys:
        if skip is not None and skip(k[2]):
            continue
        if best < 0 or _precedes(k, keys[best]):
            best = k[2]
    return best
