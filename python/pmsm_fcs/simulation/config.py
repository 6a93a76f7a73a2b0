"""`SimConfig`: everything one closed-loop run depends on, composed of typed parts.

``SimConfig(motor, strategy="im", t_load=2.0, ...)`` takes the flat keywords of every part
(:mod:`pmsm_fcs.simulation.parts`) and routes each to the part that has a field of that
name; the parts are also attributes (``config.current_loop``, ``.speed``, ``.drive``,
``.sensors``, ``.profiles``) and may be passed whole. Every flat name reads through
(``config.strategy``). Nothing here lists the options by hand: the routing, ``to_dict()``,
``from_dict()`` and :data:`SHARED` are derived from the parts' fields.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from typing import Any

from .. import _core
from ..errors import ParameterError
from .parts import (
    ControllerSpec,
    PlantConfig,
    Profiles,
    SensorConfig,
    SpeedLoopConfig,
    motor_from_dict,
)
from .profiles import profile_from_dict, profile_to_dict

#: The parts of a SimConfig: attribute name and class, in construction order (the plant
#: first: the controller's motor defaults to the plant's).
PARTS: tuple[tuple[str, type], ...] = (
    ("drive", PlantConfig),
    ("current_loop", ControllerSpec),
    ("speed", SpeedLoopConfig),
    ("sensors", SensorConfig),
    ("profiles", Profiles),
)
#: Flat keyword -> the part that owns it.
ROUTE: dict[str, str] = {}
#: Flat keyword -> how to_dict/from_dict convert it ("motor", "profile"; absent: as is).
_DATA: dict[str, str] = {}
for _part, _cls in PARTS:
    for _f in fields(_cls):
        if _f.init:
            if _f.name in ROUTE:  # a name in two parts could not be routed
                raise TypeError(f"field {_f.name!r} is in two configuration parts")
            ROUTE[_f.name] = _part
            if "data" in _f.metadata:
                _DATA[_f.name] = _f.metadata["data"]

#: Configuration fields that every drive of one batch must share (one controller, one
#: plant kind): every controller option, and the fields marked shared in their part.
SHARED: tuple[str, ...] = tuple(
    f.name
    for part, cls in PARTS
    for f in fields(cls)
    if f.init and (cls is ControllerSpec or f.metadata.get("shared"))
)


@dataclass(frozen=True, init=False)
class SimConfig:
    """Everything one closed-loop run depends on (SI units; speeds are mechanical rad/s).

    Parameters
    ----------
    motor : MotorParams
        The simulated plant.
    label : str
        A name for reports (not part of equality).
    current_loop, speed, drive, sensors, profiles : parts, optional
        Whole parts (:class:`~pmsm_fcs.simulation.ControllerSpec`,
        :class:`~pmsm_fcs.simulation.SpeedLoopConfig`,
        :class:`~pmsm_fcs.simulation.PlantConfig`,
        :class:`~pmsm_fcs.simulation.SensorConfig`,
        :class:`~pmsm_fcs.simulation.Profiles`); the flat keywords of a part change it.
    **flat
        Any field of a part: ``controller_motor`` (default ``motor``), ``ts``,
        ``strategy``, ``horizon``, ``im_cost``, ``lambda_sw``, ``angle_offset``;
        ``speed_loop``, ``eso``, ``eso_w0``, ``alpha``, ``speed_divider``, ``i_d_ref``,
        ``i_q_limit``; ``held_speed``, ``substeps``, ``w_m0``, ``i_d0``, ``i_q0``,
        ``theta_e0``, ``dead_time``; ``current_noise_std``,
        ``speed_noise_std``, ``angle_noise_std``, ``current_offset``, ``seed``, ``adc_bits``,
        ``adc_full_scale``, ``encoder_counts`` (a bench: :class:`pmsm_fcs.RigModel`); ``w_ref``,
        ``t_load``, ``i_q_ref``, ``t_end``. See each part for its meaning and default.
    """

    drive: PlantConfig
    current_loop: ControllerSpec
    speed: SpeedLoopConfig
    sensors: SensorConfig
    profiles: Profiles
    label: str = field(default="", compare=False)

    def __init__(self, motor: Any = None, *, label: str = "", **kwargs: Any) -> None:
        if motor is not None:
            kwargs["motor"] = motor
        given_parts = {p: kwargs.pop(p) for p, _ in PARTS if p in kwargs}
        unknown = sorted(set(kwargs) - set(ROUTE))
        if unknown:
            raise TypeError(
                f"SimConfig got unexpected keyword {unknown[0]!r}: expected one of "
                f"{sorted(ROUTE)} or a part ({', '.join(p for p, _ in PARTS)})"
            )
        built: dict[str, Any] = {}
        for part, cls in PARTS:
            kw = {k: v for k, v in kwargs.items() if ROUTE[k] == part}
            if part == "current_loop" and kw.get("controller_motor") is None:
                kw.pop("controller_motor", None)
                if "current_loop" not in given_parts:
                    kw["controller_motor"] = built["drive"].motor
            if part == "drive" and "drive" not in given_parts and kw.get("motor") is None:
                raise ParameterError(
                    f"motor = {kw.get('motor')!r} is not allowed: expected a "
                    "pmsm_fcs.MotorParams (the simulated plant)"
                )
            if part in given_parts:
                value = given_parts[part]
                if not isinstance(value, cls):
                    raise ParameterError(
                        f"{part} = {value!r} is not allowed: expected a {cls.__name__}"
                    )
                built[part] = _replace_part(value, kw) if kw else value
            else:
                built[part] = cls(**kw)
            object.__setattr__(self, part, built[part])
        object.__setattr__(self, "label", label)
        self._check_across_parts()

    def _check_across_parts(self) -> None:
        ts, t_end = self.current_loop.ts, self.profiles.t_end
        if t_end < ts:
            raise ParameterError(
                f"t_end = {t_end!r} is not allowed: expected at least one period (ts = {ts!r})"
            )
        if not self.drive.dead_time < ts:
            raise ParameterError(
                f"dead_time = {self.drive.dead_time!r} is not allowed: expected below the "
                f"period ts = {ts!r}"
            )
        n = round(t_end / ts)
        if n > _core.MAX_PERIODS:
            raise ParameterError(
                f"t_end = {t_end!r} with ts = {ts!r} is not allowed: that is {n:.3g} periods, "
                f"expected at most {_core.MAX_PERIODS} (the logged arrays take about 100 bytes "
                "a period; a longer run would not fit in memory)"
            )

    @property
    def n_periods(self) -> int:
        """Number of control periods K simulated."""
        return max(1, int(round(self.t_end / self.ts)))

    @property
    def noisy(self) -> bool:
        """Whether the measurement differs from the plant state (noise or offsets)."""
        return self.sensors.noisy

    def replace(self, **changes: Any) -> SimConfig:
        """A copy with some fields (flat names, parts or ``label``) changed, validated."""
        label = changes.pop("label", self.label)
        return SimConfig(**{p: getattr(self, p) for p, _ in PARTS}, label=label, **changes)

    def controller(self) -> Any:
        """The current controller this configuration describes (built once, shared)."""
        return self.current_loop.controller()

    @property
    def i_q_limit_in_force(self) -> float:
        """The ``iq*`` limit [A] of the speed loop: ``i_q_limit``, or its default for the
        controller's motor and period when None."""
        return self.speed.limit(self.controller_motor, self.ts)

    def speed_controller(self) -> Any:
        """A fresh speed controller (PI, ESO or None) tuned from the controller's motor."""
        return self.speed.build(self.controller_motor, self.ts)

    def to_dict(self) -> dict[str, Any]:
        """The configuration as plain JSON-able flat data (the results' metadata)."""
        out: dict[str, Any] = {}
        for name in ROUTE:
            v = getattr(self, name)
            if _DATA.get(name) == "motor":
                v = v.to_dict()
            elif _DATA.get(name) == "profile":
                v = profile_to_dict(v)
            elif isinstance(v, tuple):
                v = list(v)
            out[name] = v
        out["label"] = self.label
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SimConfig:
        """The configuration :meth:`to_dict` wrote (also a run's ``metadata``; a
        ``"window"`` entry is ignored). Function profiles cannot be rebuilt."""
        kw: dict[str, Any] = {}
        for name, v in data.items():
            if name == "window":
                continue
            if _DATA.get(name) == "motor":
                v = motor_from_dict(name, v)
            elif _DATA.get(name) == "profile":
                v = profile_from_dict(v, name)
            elif isinstance(v, list):  # a tuple in the config, a list in JSON
                v = tuple(v)
            kw[name] = v
        return cls(**kw)


def _replace_part(part: Any, changes: dict[str, Any]) -> Any:
    if isinstance(part, ControllerSpec):
        return part.replace(**changes)
    return dataclasses.replace(part, **changes)


def _flat(name: str, part: str) -> property:
    def get(self: SimConfig) -> Any:
        return getattr(getattr(self, part), name)

    get.__doc__ = f"``{part}.{name}`` (see the part)."
    return property(get)


for _name, _part in ROUTE.items():
    setattr(SimConfig, _name, _flat(_name, _part))


def check_shared(configs: Sequence[SimConfig]) -> None:
    """Raise :class:`ParameterError` unless every config shares the :data:`SHARED` fields
    of the first (one controller and one plant kind serve a whole batch)."""
    first = configs[0]
    for i, c in enumerate(configs):
        for name in SHARED:
            if getattr(c, name) != getattr(first, name):
                raise ParameterError(
                    f"configs[{i}].{name} = {getattr(c, name)!r} is not allowed in this batch: "
                    f"every drive must share {name} = {getattr(first, name)!r}"
                )


__all__ = ["PARTS", "ROUTE", "SHARED", "SimConfig", "check_shared"]
