"""Plausibility of motor parameters: warnings, never refusals.

A value the constructor accepts may still be no motor at all: ``ld = 8.5`` (henry, a slip
for 8.5 mH) with ``rs = 1.3`` gives an electrical time constant of 6.5 s. The simulation
runs it (a user may model something odd on purpose), but the files, the datasheet
conversion and the other tools' names warn (:class:`ImplausibleMotorWarning`) with the
figure and the range real motors have.
"""

from __future__ import annotations

import warnings
from typing import Any

#: The electrical time constant L/R of each axis of real PMSMs: from some 10 us (coreless
#: micro motors of a few mm) to some 100 ms (large low-resistance machines); the range here
#: is ten times wider on either side.
TAU_E_RANGE = (1e-6, 1.0)
#: The saliency lq/ld of real PMSMs: about 0.5 (rare inverse saliency) to about 10
#: (interior magnets, PM-assisted reluctance); wider here on either side.
SALIENCY_RANGE = (0.1, 20.0)


class ImplausibleMotorWarning(UserWarning):
    """Motor parameters outside what any motor has (the message says which and why)."""


def implausible(motor: Any) -> list[str]:
    """What is implausible about ``motor`` (empty: nothing), one sentence each."""
    found = []
    lo, hi = TAU_E_RANGE
    for axis, inductance in (("d", motor.ld), ("q", motor.lq)):
        tau = inductance / motor.rs
        if not lo <= tau <= hi:
            found.append(
                f"the {axis}-axis electrical time constant l{axis} / rs = {inductance!r} H / "
                f"{motor.rs!r} ohm = {tau:.3g} s is outside {lo:g} to {hi:g} s, where every "
                "motor's is (an inductance in mH or uH given as H?)"
            )
    ratio = motor.lq / motor.ld
    lo, hi = SALIENCY_RANGE
    if not lo <= ratio <= hi:
        found.append(f"the saliency lq / ld = {ratio:.3g} is outside {lo:g} to {hi:g}")
    return found


def warn_if_implausible(motor: Any, origin: str = "motor", stacklevel: int = 3) -> Any:
    """Warn (:class:`ImplausibleMotorWarning`) about each implausible value; returns
    ``motor``."""
    for text in implausible(motor):
        warnings.warn(f"{origin}: {text}; simulated as given", ImplausibleMotorWarning, stacklevel)
    return motor


__all__ = ["SALIENCY_RANGE", "TAU_E_RANGE", "ImplausibleMotorWarning", "implausible",
           "warn_if_implausible"]  # fmt: skip
