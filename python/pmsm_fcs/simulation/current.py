"""The current-controller part of a simulation's configuration: :class:`ControllerSpec`,
an FCS :class:`pmsm_fcs.Controller` or a :class:`pmsm_fcs.ModulatedController` by the
strategy (the other parts: :mod:`pmsm_fcs.simulation.parts`)."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, Optional

from .. import _core
from ..errors import ParameterError
from .checks import MOTOR_FIELD, check_motor, check_positive

#: The modulated strategies and the options only they take.
MODULATED_STRATEGIES = tuple(_core.MODULATED_STRATEGIES)
_MODULATED_OPTIONS = ("modulator", "current_bandwidth", "voltage_limit")


def _build(motor: Any, given: dict[str, Any]) -> Any:
    """The controller of ``given`` keywords: modulated or FCS by the strategy."""
    if given.get("strategy") in MODULATED_STRATEGIES:
        fcs = sorted(set(given) - {"ts", "strategy", *_MODULATED_OPTIONS})
        if fcs:
            raise ParameterError(
                f"{fcs[0]} = {given[fcs[0]]!r} is not allowed with strategy = "
                f"{given['strategy']!r}: a modulated controller takes only ts, "
                f"{', '.join(_MODULATED_OPTIONS)}"
            )
        return _core.ModulatedController(motor, **given)
    mod = [n for n in _MODULATED_OPTIONS if n in given]
    if mod:
        raise ParameterError(
            f"{mod[0]} = {given[mod[0]]!r} is not allowed with strategy = "
            f"{given.get('strategy', 'im')!r}: only the modulated strategies "
            f"{MODULATED_STRATEGIES} take it"
        )
    return _core.Controller(motor, **given)


@dataclass(frozen=True)
class ControllerSpec:
    """The current controller of a simulation: :class:`pmsm_fcs.Controller` arguments.

    Every field but ``controller_motor`` is a keyword of :class:`pmsm_fcs.Controller`,
    forwarded as is when given and left to the Controller's own default when ``None``; after
    construction each field holds the value the built controller reports (so ``horizon``
    is the strategy's default horizon when none was given). The controller is built once,
    here (that is the validation), and shared: it is immutable.

    **To add a controller option**, add a field here named like the Controller keyword, with
    default ``None``: :class:`~pmsm_fcs.simulation.SimConfig` then accepts it as a flat
    keyword, stores it in ``to_dict()``, shares it across a batch (``SHARED``) and hands it
    to the Controller; the Rust closed loop uses the built Controller and needs no change.

    A modulated strategy (``"foc"``, ``"deadbeat"``, ``"modulation_limit"``:
    ``_core.MODULATED_STRATEGIES``) builds a :class:`pmsm_fcs.ModulatedController` from
    ``ts``, ``strategy``, ``modulator``, ``current_bandwidth`` and ``voltage_limit``
    instead; the FCS options must then stay None, and those three with an FCS strategy.
    The closed loop runs a fresh copy of it in every drive, its carrier period ``ts``.

    Parameters
    ----------
    controller_motor : MotorParams
        The controller's (and the speed loop's) model of the motor.
    ts, strategy, horizon, im_cost, lambda_sw, angle_offset, cost, node_budget, beam_width,
    relaxed_bound
        As :class:`pmsm_fcs.Controller` takes them; ``ts`` is the control period [s].
    modulator, current_bandwidth, voltage_limit
        As :class:`pmsm_fcs.ModulatedController` takes them (modulated strategies).
    """

    controller_motor: Any = field(metadata=MOTOR_FIELD)
    ts: Optional[float] = None
    strategy: Optional[str] = None
    horizon: Optional[int] = None
    im_cost: Optional[str] = None
    lambda_sw: Optional[float] = None
    angle_offset: Optional[float] = None
    cost: Optional[str] = None
    node_budget: Optional[int] = None
    beam_width: Optional[int] = None
    relaxed_bound: Optional[bool] = None
    modulator: Optional[str] = None
    current_bandwidth: Optional[float] = None
    voltage_limit: Optional[str] = None
    #: The keywords given (not None), so that :meth:`replace` re-resolves the others.
    given: tuple[str, ...] = field(default=(), init=False, repr=False, compare=False)
    _controller: Any = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        check_motor("controller_motor", self.controller_motor)
        given = {n: getattr(self, n) for n in self.options() if getattr(self, n) is not None}
        if "ts" in given:
            check_positive("ts", given["ts"])
        ctrl = _build(self.controller_motor, given)
        for name in self.options():
            object.__setattr__(self, name, getattr(ctrl, name, given.get(name)))
        object.__setattr__(self, "given", tuple(given))
        object.__setattr__(self, "_controller", ctrl)

    @classmethod
    def options(cls) -> tuple[str, ...]:
        """The Controller keywords this part forwards (its fields but the motor)."""
        return tuple(f.name for f in fields(cls) if f.init and f.name != "controller_motor")

    def controller(self) -> Any:
        """The :class:`pmsm_fcs.Controller` (built once, shared: it holds no state)."""
        return self._controller

    def replace(self, **changes: Any) -> ControllerSpec:
        """A copy with some keywords changed; the ones never given are resolved afresh
        (``strategy="single"`` on a default-horizon IM spec gives horizon 1)."""
        kept = {n: getattr(self, n) for n in self.given}
        return ControllerSpec(**{"controller_motor": self.controller_motor, **kept, **changes})

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        del state["_controller"]  # rebuilt on unpickling: a Controller does not pickle
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        kw = {n: state[n] for n in self.options() if state.get(n) is not None}
        object.__setattr__(self, "_controller", _build(self.controller_motor, kw))

    @property
    def modulated(self) -> bool:
        """Whether the strategy is a modulated one (a voltage a period, PWM)."""
        return self.strategy in MODULATED_STRATEGIES


__all__ = ["MODULATED_STRATEGIES", "ControllerSpec"]
