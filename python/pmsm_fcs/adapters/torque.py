"""The current references of a torque reference (paper eq. 3), shared by the adapters."""

from __future__ import annotations

from typing import Any

from ..simulation.parts import mtpa_i_d


def current_for_torque(motor: Any, torque: float) -> tuple[float, float]:
    """``(i_d*, i_q*)`` giving ``torque`` by eq. 3 on ``motor``, with ``i_d*`` at MTPA of
    ``i_q*`` (0 for a non-salient motor): a fixed-point iteration on
    ``i_q = T / (1.5 p (psi_f + (Ld - Lq) i_d))``, a contraction for the currents a drive
    carries (it converges to rounding in a few steps; 50 bound it)."""
    k = 1.5 * motor.p
    i_q = torque / (k * motor.psi_f)
    i_d = 0.0
    for _ in range(50):
        i_d = mtpa_i_d(motor, i_q)
        nxt = torque / (k * (motor.psi_f + (motor.ld - motor.lq) * i_d))
        if nxt == i_q:
            break
        i_q = nxt
    return i_d, i_q


__all__ = ["current_for_torque"]
