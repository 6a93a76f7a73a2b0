"""The eight switching states of the two-level inverter (SPEC 2), in plain Python.

Order (index: Sa Sb Sc): V0 000, V1 100, V2 110, V3 010, V4 011, V5 001, V6 101, V7 111.
"""

from __future__ import annotations

import math

STATES: tuple[tuple[int, int, int], ...] = (
    (0, 0, 0),
    (1, 0, 0),
    (1, 1, 0),
    (0, 1, 0),
    (0, 1, 1),
    (0, 0, 1),
    (1, 0, 1),
    (1, 1, 1),
)


def transitions(a: int, b: int) -> int:
    """Number of inverter legs that change state going from state ``a`` to ``b``."""
    return sum(x != y for x, y in zip(STATES[a], STATES[b]))


def same_voltage(a: int, b: int) -> bool:
    """True when ``a`` and ``b`` apply the same voltage (equal, or V0 and V7)."""
    return a == b or (a in (0, 7) and b in (0, 7))


def nearest_zero_vector(applied: int) -> int:
    """The zero vector (V0 or V7) reached from ``applied`` with fewer leg transitions."""
    return 0 if transitions(applied, 0) <= transitions(applied, 7) else 7


def voltages_ab(vdc: float) -> list[tuple[float, float]]:
    """Alpha-beta voltage of each state, amplitude-invariant Clarke (SPEC 2).

    ``u_a = (2/3) Vdc (Sa - (Sb + Sc)/2)``, ``u_b = (Vdc / sqrt 3) (Sb - Sc)``.
    """
    scale_a = (2.0 / 3.0) * vdc
    scale_b = vdc / math.sqrt(3.0)
    return [(scale_a * (sa - (sb + sc) * 0.5), scale_b * (sb - sc)) for sa, sb, sc in STATES]
