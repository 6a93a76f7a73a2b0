"""The grid of the THD-against-switching-frequency study (:mod:`pmsm_fcs.experiments.pareto`):
the curves (strategies), the sample times and switching weights, the target frequencies of
the equal-``f_sw`` tables, and ``lambda_sw`` of a weight.

References
----------
spec §4 (``lambda_sw``), §8 (THD, ``f_sw``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

from .scenarios import SPEED_BAND_RPM

#: A point counts when its mean speed in the window is this close to the reference [rpm]:
#: the recovery band of the load steps, so the window is steady (a drifting speed smears the
#: fundamental, and THD50 of a smeared window is lower than of a steady one).
HOLD_RPM = SPEED_BAND_RPM
#: Sample times [s] and switching weights c (lambda_sw = c di_1) of the full and quick grids.
TS_GRID = (10e-6, 15e-6, 20e-6, 30e-6, 40e-6, 60e-6, 80e-6)
C_GRID = (0.0, 0.1, 0.2, 0.3, 0.5, 0.8)
TS_GRID_QUICK = (15e-6, 30e-6, 60e-6)
C_GRID_QUICK = (0.0, 0.2, 0.5)
#: Candidate switching frequencies [Hz] of the equal-f_sw table.
TARGETS_HZ = (1e3, 1.5e3, 2e3, 3e3, 4e3, 5e3, 6e3, 8e3, 10e3, 12e3, 15e3, 20e3, 25e3)
MEASURES = ("thd50", "td")


@dataclass(frozen=True)
class Curve:
    """One strategy of the comparison (current controller + speed loop)."""

    key: str
    label: str
    strategy: str
    horizon: int
    speed_loop: str = "pi"
    eso: str = "paper"
    #: Rough evaluations per decision, to start the dearest runs first.
    cost: float = 8.0
    #: The controller's cost: ``"l1"`` (the paper's) or ``"l2"`` (squared error).
    norm: str = "l1"
    #: The quick run's sample times for this curve, when fewer than the quick grid's.
    quick_ts: Optional[tuple[float, ...]] = None


CURVES = (
    Curve("single", "MPCC (single step)", "single", 1, cost=8),
    Curve("im2", "IM-2 (paper)", "im", 2, cost=24),
    Curve("im2_dc", "IM-2 + ESO (w0 = 5 alpha)", "im", 2, "eso", "bandwidth", cost=24),
    Curve("full2", "full-2", "full", 2, cost=72),
    Curve("full3", "full-3", "full", 3, cost=584),
    Curve("bnb5", "bnb-5 (exact)", "bnb", 5, cost=700),
    Curve("single_l2", "single step (l2)", "single", 1, cost=8, norm="l2"),
    Curve("sphere5_l2", "sphere-5 (l2)", "sphere", 5, cost=300, norm="l2"),
    # At N = 10 a decision costs up to the node budget (about 25 us): the quick run keeps
    # the two longer sample times only (the full run has the whole grid).
    Curve(
        "sphere10_l2",
        "sphere-10 (l2)",
        "sphere",
        10,
        cost=4000,
        norm="l2",
        quick_ts=(30e-6, 60e-6),
    ),  # fmt: skip
)
#: The curves of the paper's cost (the equal-f_sw table) and of the squared cost.
L1_KEYS = tuple(c.key for c in CURVES if c.norm == "l1")
L2_KEYS = tuple(c.key for c in CURVES if c.norm == "l2")
#: The single-step curve the long l2 horizons are compared with.
L2_BASE = "single_l2"


def lambda_sw(motor: Any, ts: float, c: float) -> float:
    """``c di_1``, with ``di_1 = (2/3) Vdc ts / min(Ld, Lq)`` (module docstring) [A]."""
    return c * (2.0 / 3.0) * motor.vdc * ts / min(motor.ld, motor.lq)


__all__ = [
    "CURVES",
    "C_GRID",
    "C_GRID_QUICK",
    "HOLD_RPM",
    "L1_KEYS",
    "L2_BASE",
    "L2_KEYS",
    "MEASURES",
    "TARGETS_HZ",
    "TS_GRID",
    "TS_GRID_QUICK",
    "Curve",
    "lambda_sw",
]
