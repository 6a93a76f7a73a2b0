"""The strategies ``pmsm-fcs bench`` measures: :class:`Spec` and its parser, and the default
list."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from .. import _core
from ..errors import ParameterError

#: The strategies measured by default, as ``name-horizon`` specs.
DEFAULT_STRATEGIES = (
    "single", "full-2", "full-3", "full-4", "im-2", "im-3",
    "bnb-2", "bnb-3", "bnb-4", "bnb-5", "bnb-6",
    "single-l2", "bnb-2-l2", "bnb-3-l2", "bnb-4-l2", "bnb-5-l2", "bnb-6-l2",
    "sphere-2-l2", "sphere-3-l2", "sphere-4-l2", "sphere-5-l2", "sphere-6-l2",
    "sphere-7-l2", "sphere-8-l2", "sphere-9-l2", "sphere-10-l2",
    "foc", "deadbeat",
)  # fmt: skip


@dataclass(frozen=True)
class Spec:
    """One strategy to measure: ``strategy``, ``horizon`` and ``cost`` as the controllers
    take them."""

    strategy: str
    horizon: int
    cost: str = _core.DEFAULT_COST

    @property
    def name(self) -> str:
        one = self.strategy == "single" or self.strategy in _core.MODULATED_STRATEGIES
        base = self.strategy if one else f"{self.strategy}-{self.horizon}"
        return base if self.cost == _core.DEFAULT_COST else f"{base}-{self.cost}"


def parse_spec(text: str, cost: Optional[str] = None) -> Spec:
    """``"single"``, ``"full-3"``, ``"im-2"`` (or ``"full"``, ``"im"``: the default horizon
    of ``_core.STRATEGIES``), optionally with a cost suffix from ``_core.COSTS``:
    ``"bnb-5-l2"``, ``"single-l2"``. Without a suffix the cost is ``cost`` (default l1)."""
    text = text.strip().lower()
    head, _, last = text.rpartition("-")
    if head and last in _core.COSTS:
        text, cost = head, last
    if cost is None:
        cost = _core.DEFAULT_COST
    if cost not in _core.COSTS:
        raise ParameterError(
            f"cost {cost!r} is not allowed: expected one of {', '.join(_core.COSTS)}"
        )
    spec = _parse_strategy(text)
    return Spec(spec.strategy, spec.horizon, cost)


def _parse_strategy(text: str) -> Spec:
    if text in _core.MODULATED_STRATEGIES:
        # A modulated controller (spec "Modulated current controllers"): no horizon.
        return Spec(text, 1)
    name, _, horizon = text.partition("-")
    table = _core.STRATEGIES  # the core's strategy table: name -> (min, max, default)
    if name not in table:
        allowed = ", ".join(
            k if lo == hi else f"{k}-N (N = {lo} to {hi})" for k, (lo, hi, _) in table.items()
        )
        raise ParameterError(f"strategy {text!r} is not allowed: expected one of {allowed}")
    lo, hi, default = table[name]
    if not horizon:
        return Spec(name, default)
    if not horizon.isdigit() or not lo <= int(horizon) <= hi:
        raise ParameterError(
            f"strategy {text!r} is not allowed: the horizon of {name!r} must be {lo} to {hi}"
        )
    return Spec(name, int(horizon))
