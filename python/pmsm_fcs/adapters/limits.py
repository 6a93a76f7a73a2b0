"""References beyond the controller's current limit: warned about, then saturated.

The controller's cost rejects every candidate whose predicted ``|i_d|`` or ``|i_q|``
passes ``i_max`` (spec §4), so a reference beyond it cannot be tracked: the drive
settles at the limit, or falls back to the smallest current, without a word. The adapters
say so once per reference and agent, and hand the controller the saturated reference.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np


class ReferenceLimitWarning(UserWarning):
    """A current reference beyond the controller's limit ``i_max`` (saturated to it)."""


class ReferenceLimit:
    """Saturates current references at the controller's ``motor.i_max``, warning once per
    name the first time one exceeds it."""

    def __init__(self, motor: Any) -> None:
        self.i_max = float(motor.i_max)
        self._warned: set[str] = set()

    def __call__(self, name: str, value: Any) -> Any:
        """``value`` (a float or an array) clipped to ``[-i_max, i_max]``."""
        a = np.asarray(value, dtype=float)
        beyond = np.abs(a) > self.i_max
        if not np.any(beyond):
            return value
        if name not in self._warned:
            self._warned.add(name)
            worst = float(a.flat[int(np.argmax(np.abs(a)))])
            warnings.warn(
                f"{name} = {worst!r} A exceeds the current limit i_max = {self.i_max!r} A of "
                "the controller: saturated to the limit (the cost rejects every current "
                "beyond it, spec §4); this warning is shown once per reference",
                ReferenceLimitWarning,
                stacklevel=3,
            )
        clipped = np.clip(a, -self.i_max, self.i_max)
        return float(clipped) if clipped.ndim == 0 else clipped


__all__ = ["ReferenceLimit", "ReferenceLimitWarning"]
