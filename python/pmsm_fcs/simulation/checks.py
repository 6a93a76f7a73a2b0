"""Argument checks and field metadata shared by the configuration parts
(:mod:`pmsm_fcs.simulation.parts`, :mod:`pmsm_fcs.simulation.current`): each names the
argument, its value and what is allowed."""

from __future__ import annotations

import math
from typing import Any, Optional

import numpy as np

from .. import _core
from ..errors import ParameterError

#: Field metadata of the options every drive of one batch must share (see ``SHARED``).
SHARED_FIELD = {"shared": True}
#: Field metadata of a motor (stored by ``to_dict()``) and of a profile (number, Steps or
#: function), so that ``SimConfig.to_dict``/``from_dict`` convert them.
MOTOR_FIELD = {"data": "motor"}
PROFILE_FIELD = {"data": "profile"}
_MOTOR_FIELDS = ("rs", "ld", "lq", "psi_f", "p", "j", "b", "vdc", "i_max")


def check_positive(name: str, value: Any) -> float:
    """``value`` as a float if it is a finite number > 0, else a ParameterError."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not (ok and math.isfinite(value) and value > 0.0):
        raise ParameterError(f"{name} = {value!r} is not allowed: expected a finite number > 0")
    return float(value)


def check_int(name: str, value: Any, low: int, high: Optional[int] = None) -> int:
    """``value`` if it is an integer (not a bool) in ``low..=high``, else a ParameterError."""
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not ok or value < low or (high is not None and value > high):
        allowed = f"an integer >= {low}" if high is None else f"an integer from {low} to {high}"
        raise ParameterError(f"{name} = {value!r} is not allowed: expected {allowed}")
    return int(value)


def check_finite(name: str, value: Any) -> float:
    """``value`` as a float if it is a finite number, else a ParameterError."""
    ok = isinstance(value, (int, float, np.floating)) and not isinstance(value, bool)
    if not (ok and math.isfinite(value)):
        raise ParameterError(f"{name} = {value!r} is not allowed: expected a finite number")
    return float(value)


def check_motor(name: str, motor: Any) -> Any:
    """``motor`` if it carries the nine parameters (like :class:`pmsm_fcs.MotorParams`)."""
    if isinstance(motor, _core.MotorParams):
        return motor
    missing = [f for f in _MOTOR_FIELDS if not hasattr(motor, f)]
    if missing or not hasattr(motor, "to_dict"):
        raise ParameterError(
            f"{name} = {motor!r} is not allowed: expected a pmsm_fcs.MotorParams (or an "
            f"object with its parameters and to_dict; missing {missing or ['to_dict']})"
        )
    return motor


def motor_from_dict(name: str, data: Any) -> Any:
    """The :class:`pmsm_fcs.MotorParams` of ``MotorParams.to_dict()`` data."""
    if not isinstance(data, dict):
        raise ParameterError(f"{name} = {data!r} is not allowed: expected a dict of parameters")
    return _core.MotorParams(**data)
