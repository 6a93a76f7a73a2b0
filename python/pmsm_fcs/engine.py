"""Stays because ``pmsm_fcs.engine.run_rust``/``run_rust_batch`` are 0.1.0 import paths.

They are :func:`pmsm_fcs.simulation.run` and :func:`pmsm_fcs.simulation.run_batch` by their
older names (there is one closed loop, ``rust/sim``)."""

from __future__ import annotations

from .simulation.loop import run_rust, run_rust_batch

__all__ = ["run_rust", "run_rust_batch"]
