"""Closed-loop simulation of an FCS-MPC drive: configuration in, results out
(units, frames, timing and the hold convention: docs/conventions.md).

:func:`run` simulates one drive described by a :class:`SimConfig`; :func:`run_batch`
simulates B drives at once (one :class:`pmsm_fcs.Controller`, in parallel threads) and
returns exactly what B separate calls of :func:`run` would return. Both are pure functions
of their configuration: the same configuration gives bit-identical results. The plant and
the loop are the Rust crate ``pmsm-fcs-sim``; this package holds the configuration, the
profiles, the results and the argument checks.

Modules, one job each:

- :mod:`~pmsm_fcs.simulation.parts`: the typed parts of a configuration (controller,
  speed loop, plant and drive, sensors, profiles), each validated where it is built;
- :mod:`~pmsm_fcs.simulation.config`: :class:`SimConfig`, composed of the parts, with the
  flat keywords and attributes of every part;
- :mod:`~pmsm_fcs.simulation.profiles`: :class:`Steps`, :func:`sample_profile`, units;
- :mod:`~pmsm_fcs.simulation.plant`: :class:`Plant` (the Rust plant stepped from Python),
  :func:`simulate_open_loop`;
- :mod:`~pmsm_fcs.simulation.loop`: :func:`run`, :func:`run_batch` and the loop's
  semantics (measure, speed loop, decide, log, integrate);
- :mod:`~pmsm_fcs.simulation.results`: :class:`Results` and their files.
"""

from __future__ import annotations

from .config import PARTS, SHARED, SimConfig, check_shared
from .loop import run, run_batch, run_rust, run_rust_batch
from .parts import (
    DEFAULT_ALPHA,
    DEFAULT_ESO_W0,
    ESO_PRESETS,
    SPEED_LOOPS,
    ControllerSpec,
    PlantConfig,
    Profiles,
    SensorConfig,
    SpeedLoopConfig,
    default_i_q_limit,
    mtpa_i_d,
)
from .plant import OpenLoopResult, Plant, PlantState, rhs, simulate_open_loop, voltage_ab
from .profiles import TWO_PI, Profile, Steps, rad_s_to_rpm, rpm_to_rad_s, sample_profile
from .results import RESULT_FIELDS, UNITS, Results
from .rig import RigModel

__all__ = [
    "DEFAULT_ALPHA",
    "DEFAULT_ESO_W0",
    "ESO_PRESETS",
    "PARTS",
    "RESULT_FIELDS",
    "SHARED",
    "SPEED_LOOPS",
    "TWO_PI",
    "UNITS",
    "ControllerSpec",
    "OpenLoopResult",
    "Plant",
    "PlantConfig",
    "PlantState",
    "Profile",
    "Profiles",
    "Results",
    "RigModel",
    "SensorConfig",
    "SimConfig",
    "SpeedLoopConfig",
    "Steps",
    "check_shared",
    "default_i_q_limit",
    "mtpa_i_d",
    "rad_s_to_rpm",
    "rhs",
    "rpm_to_rad_s",
    "run",
    "run_batch",
    "run_rust",
    "run_rust_batch",
    "sample_profile",
    "simulate_open_loop",
    "voltage_ab",
]
