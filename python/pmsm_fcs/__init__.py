"""pmsm-fcs: finite-control-set model predictive current control for PMSM drives.

The controllers of Yang et al., "Improved Multi-step FCS-MPCC with Disturbance
Compensation for PMSM Drives": single-step MPCC, conventional N-step enumeration, the
paper's improved multi-step (IM) search, and the ESO speed loop with disturbance
compensation. Decisions are made in Rust (:mod:`pmsm_fcs._core`); :mod:`pmsm_fcs.reference`
holds the same controllers in plain Python as the oracle for the tests.

Examples
--------
>>> import pmsm_fcs as pf
>>> ctrl = pf.Controller(pf.MotorParams.paper(), ts=30e-6, strategy="full", horizon=3)
>>> ctrl.decide(0.0, 0.0, 0.0, 0.0, 0.0, 5.0, 0).evaluations
(8, 64, 512)
"""

from __future__ import annotations

from . import engine, errors, modulated, motors, plant, reference, simulation, switching, transforms
from ._core import (
    MAX_HORIZON,
    Controller,
    Decision,
    Eso,
    ModulatedController,
    ModulatedStep,
    MotorParams,
    SpeedPi,
    modulate,
    set_simd_level,
    simd_level,
    simd_levels,
)
from ._core import __version__ as __version__
from .analysis import metrics
from .current_loop import CurrentLoop
from .engine import run_rust, run_rust_batch
from .errors import (
    ArgumentTypeError,
    ArrayShapeError,
    ArrayTypeError,
    OutputPathError,
    ParameterError,
    PmsmFcsError,
    StateIndexError,
)
from .experiments import scenarios
from .plant import OpenLoopResult, Plant, PlantState, simulate_open_loop, voltage_ab
from .simulation import Results, RigModel, SimConfig, Steps, run, run_batch
from .switching import STATES, transitions, voltages_ab

__all__ = [
    "MAX_HORIZON",
    "STATES",
    "ArgumentTypeError",
    "ArrayShapeError",
    "ArrayTypeError",
    "Controller",
    "CurrentLoop",
    "Decision",
    "Eso",
    "ModulatedController",
    "ModulatedStep",
    "MotorParams",
    "OutputPathError",
    "OpenLoopResult",
    "ParameterError",
    "Plant",
    "PlantState",
    "PmsmFcsError",
    "Results",
    "RigModel",
    "SimConfig",
    "SpeedPi",
    "StateIndexError",
    "Steps",
    "engine",
    "errors",
    "metrics",
    "modulate",
    "modulated",
    "motors",
    "plant",
    "reference",
    "run",
    "run_batch",
    "run_rust",
    "run_rust_batch",
    "scenarios",
    "set_simd_level",
    "simd_level",
    "simd_levels",
    "simulate_open_loop",
    "simulation",
    "switching",
    "transforms",
    "transitions",
    "voltage_ab",
    "voltages_ab",
]
