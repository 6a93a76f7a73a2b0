"""Checks of the metrics' arguments: each returns the value it accepts or raises the
project's error naming the argument, its value and what is allowed."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import ArrayShapeError, ArrayTypeError, ParameterError


def finite_positive(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {value!r} is not allowed: expected a number > 0") from None
    if not (math.isfinite(v) and v > 0.0):
        raise ParameterError(f"{name} = {value!r} is not allowed: expected a finite number > 0")
    return v


def signal(name: str, x: Any, min_len: int = 1) -> np.ndarray:
    """``x`` as a finite 1-D float array of at least ``min_len`` samples."""
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ArrayTypeError(f"{name} is not allowed: expected a 1-D array of floats") from None
    if arr.ndim != 1 or arr.shape[0] < min_len:
        raise ArrayShapeError(
            f"{name} has shape {arr.shape}, not allowed: expected a 1-D array of at least "
            f"{min_len} samples"
        )
    if not np.isfinite(arr).all():
        raise ParameterError(f"{name} contains non-finite values, not allowed")
    return arr


def positive_int(name: str, value: Any, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ParameterError(f"{name} = {value!r} is not allowed: expected an integer >= {minimum}")
    return int(value)


__all__ = ["finite_positive", "positive_int", "signal"]
