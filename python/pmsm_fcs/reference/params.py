"""The reference's motor parameters, decision record, strategy table (read from the core:
the one thing the reference takes from it) and argument checks."""

from __future__ import annotations

import math
import sys
from dataclasses import asdict, dataclass, replace
from typing import Any

from .. import _core
from ..errors import ParameterError, StateIndexError

INF = math.inf
#: The largest finite double: a feasible cost that overflows saturates here (spec §4), so
#: that ``inf`` keeps meaning "beyond the current limit" only.
MAX = sys.float_info.max
#: The core's strategy table: name -> (min horizon, max horizon), and the default horizons.
HORIZONS = {name: (lo, hi) for name, (lo, hi, _) in _core.STRATEGIES.items()}
DEFAULT_HORIZON = {name: default for name, (_, _, default) in _core.STRATEGIES.items()}
IM_COSTS = tuple(_core.IM_COSTS)
COSTS = tuple(_core.COSTS)


def _one_of(names) -> str:
    """``'a', 'b' or 'c'``, as the compiled binding words it."""
    quoted = [f"'{n}'" for n in names]
    return quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " or " + quoted[-1]


PAPER_B1 = 1200.0
PAPER_B2 = 4000.0


def _check_state(name: str, value: Any) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 7:
        raise StateIndexError(
            f"{name} = {value!r} is not a switching state: expected an integer in 0..=7"
        )


def _positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0.0):
        raise ParameterError(f"{name} = {value!r} is not allowed: expected a finite number > 0")


def _non_negative(name: str, value: float) -> None:
    if not (math.isfinite(value) and value >= 0.0):
        raise ParameterError(f"{name} = {value!r} is not allowed: expected a finite number >= 0")


def _saturate(x: float, limit: float) -> float:
    if x > limit:
        return limit
    if x < -limit:
        return -limit
    return x


@dataclass(frozen=True)
class MotorParams:
    """Motor and inverter parameters, SI units (paper Table 1); see the compiled class."""

    rs: float
    ld: float
    lq: float
    psi_f: float
    p: int
    j: float
    b: float = 0.0
    vdc: float = 311.0
    i_max: float = 10.0

    def __post_init__(self) -> None:
        for name in ("rs", "ld", "lq", "psi_f"):
            _positive(name, getattr(self, name))
        if isinstance(self.p, bool) or not isinstance(self.p, int) or not 1 <= self.p <= 10_000:
            raise ParameterError(
                f"p = {self.p!r} is not allowed: expected an integer from 1 to 10000"
            )
        _positive("j", self.j)
        _non_negative("b", self.b)
        _positive("vdc", self.vdc)
        _positive("i_max", self.i_max)

    @staticmethod
    def paper() -> MotorParams:
        """The paper's motor (Table 1) with ``b = 0`` and ``i_max = 10 A``."""
        return MotorParams(rs=1.3, ld=8.5e-3, lq=8.5e-3, psi_f=0.175, p=4, j=0.008)

    def replace(self, **changes: Any) -> MotorParams:
        return replace(self, **changes)

    def to_dict(self) -> dict[str, float]:
        return asdict(self)

    @property
    def k_inertia(self) -> float:
        """``k = 2 J / (3 p psi_f)``: current per unit mechanical acceleration."""
        return 2.0 * self.j / (3.0 * self.p * self.psi_f)


@dataclass(frozen=True)
class Decision:
    """The outcome of one decision; the fields of the compiled ``Decision``."""

    state: int
    cost: float
    evaluations: tuple[int, ...]
    limited: bool
    fault: bool = False
    sequence: tuple[int, ...] = ()
    budget_hit: bool = False
    #: ``lower_bound <= optimum <= cost``; ``cost`` when the search finished.
    lower_bound: float = math.nan
    #: ``(cost - lower_bound) / cost``: 0 when proven optimal.
    gap: float = 0.0

    @property
    def total_evaluations(self) -> int:
        return sum(self.evaluations)


__all__ = ["Decision", "MotorParams"]
