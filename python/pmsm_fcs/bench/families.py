"""What the bench builds for each strategy family, and what a family adds to its rows.

A strategy family is a ``strategy`` name of :class:`~pmsm_fcs.bench.spec.Spec`. For each
one the bench needs the compiled controller it times (in Rust and through one Python call),
the pure-Python reference it times beside it (or none), and any measurements of the family's
own (for example sphere decoding's optimality gap), which go into the family's rows of the
JSON under their own keys. Every strategy of the core's table (``_core.STRATEGIES``) is
:data:`FCS`; a family that needs something else gets its entry in :data:`FAMILIES`, written
in a module of its own, so that adding a family's rows adds one module and one entry here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Optional

import numpy as np

from .. import _core, reference
from . import modulated
from .spec import Spec

#: The control period the bench's controllers are built for [s] (the paper's).
TS = 30e-6

#: A family's own measurement: ``(spec, compiled controller, recorded states)`` -> keys
#: added to the strategy's row of the JSON.
Extra = Callable[[Spec, Any, dict[str, np.ndarray]], dict[str, Any]]


@dataclass(frozen=True)
class Family:
    """How the bench measures one strategy family.

    ``controller(spec, ts)``: the compiled controller (what ``_core._time_decisions`` and
    ``decide`` take); ``reference(spec, ts)``: the pure-Python one timed beside it, or
    ``None`` when the family has none (its rows then say ``"reference": null``);
    ``extras``: the family's own measurements (:data:`Extra`), in order; ``call(ctrl)``:
    the callable timed from Python with ``decide``'s seven arguments (default ``decide``).
    """

    controller: Callable[[Spec, float], Any]
    reference: Optional[Callable[[Spec, float], Any]] = None
    extras: tuple[Extra, ...] = ()
    call: Callable[[Any], Callable[..., Any]] = lambda ctrl: ctrl.decide


def fcs_controller(spec: Spec, ts: float) -> Any:
    """The core's FCS controller for ``spec`` on the paper's motor."""
    return _core.Controller(_core.MotorParams.paper(), ts=ts, strategy=spec.strategy,
                            horizon=spec.horizon, cost=spec.cost)  # fmt: skip


def fcs_reference(spec: Spec, ts: float) -> Any:
    """The bit-exact pure-Python reference of :func:`fcs_controller`."""
    return reference.Controller(reference.MotorParams.paper(), ts=ts, strategy=spec.strategy,
                                horizon=spec.horizon, cost=spec.cost)  # fmt: skip


#: The strategies of the core's table: single, full, im, bnb, sphere.
FCS = Family(controller=fcs_controller, reference=fcs_reference)

#: Families measured otherwise than :data:`FCS`: strategy name -> :class:`Family`.
FAMILIES: dict[str, Family] = {}

#: The modulated controllers (foc, deadbeat, modulation_limit): :mod:`.modulated`.
MODULATED = Family(
    controller=modulated.controller,
    reference=modulated.reference_controller,
    call=modulated.call,
)
FAMILIES.update(dict.fromkeys(_core.MODULATED_STRATEGIES, MODULATED))


def family(spec: Spec) -> Family:
    """The family that measures ``spec``."""
    return FAMILIES.get(spec.strategy, FCS)
