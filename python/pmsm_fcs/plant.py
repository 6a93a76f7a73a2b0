"""Stays because ``from pmsm_fcs.plant import Plant, ...`` is a 0.1.0 import path.

The simulated motor (spec §7) is :mod:`pmsm_fcs.simulation.plant`, where :class:`Plant` (the
Rust plant of ``rust/sim`` stepped from Python) is documented."""

from __future__ import annotations

from .simulation.plant import (
    OpenLoopResult,
    Plant,
    PlantState,
    rhs,
    simulate_open_loop,
    voltage_ab,
)

__all__ = ["OpenLoopResult", "Plant", "PlantState", "rhs", "simulate_open_loop", "voltage_ab"]
