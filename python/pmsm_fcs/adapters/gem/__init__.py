"""gym-electric-motor (GEM) adapter: this project's controllers as GEM agents.

:func:`make_env` builds GEM's ``Finite-CC-PMSM-v0`` (finite-control-set current control of
a PMSM on a B6 bridge) from a :class:`pmsm_fcs.MotorParams`, with one period of computation
delay (GEM's ``DeadTimeProcessor``), the speed held by GEM's ``ConstantSpeedLoad`` and,
when given, constant current references. :class:`Agent` turns GEM observations into GEM
actions. What it translates (docs/conventions.md):

- **numbering**: GEM's action is the binary code ``4a + 2b + c`` of the leg states
  (:func:`pmsm_fcs.switching.to_binary`), not this project's state index;
- **normalisation**: GEM observes every state divided by its limit; the agent multiplies
  back (currents in A, angle in rad, speed in rad/s);
- **speed units**: GEM's ``omega`` is mechanical; the controller needs ``w_e = p omega``;
- **timing**: behind the ``DeadTimeProcessor`` the action chosen at k is applied during
  ``[k+1, k+2)``, which is what the controller compensates; without it GEM applies the
  action at once, and the agent switches its :class:`pmsm_fcs.CurrentLoop` to
  ``immediate=True`` (detected from the environment, or forced with ``immediate=``).

GEM holds the dq voltage of the applied state constant over each period (it converts the
bridge voltage to dq at the angle of the period start), which is exactly what the
controller's prediction assumes with ``angle_offset = 0``.

Packaging: ``gym_electric_motor`` itself imports fine; the ``gem_controllers`` package it
ships next to it imports ``control_block_diagram``, which it does not declare. This module
never imports ``gem_controllers``, so nothing needs patching.
"""

from __future__ import annotations

from ..limits import ReferenceLimitWarning
from .agent import Agent
from .cascade import (
    SPEED_ENV_ID,
    TORQUE_ENV_ID,
    SpeedAgent,
    TorqueAgent,
    current_for_torque,
    make_speed_env,
    make_torque_env,
)
from .env import CURRENT_LIMIT_FACTOR, ENV_ID, has_dead_time, make_env
from .observe import Layout
from .vector import VectorAgent, make_vec_env

_has_dead_time = has_dead_time  # the name of version 0.2

__all__ = [
    "CURRENT_LIMIT_FACTOR",
    "ENV_ID",
    "SPEED_ENV_ID",
    "TORQUE_ENV_ID",
    "Agent",
    "Layout",
    "ReferenceLimitWarning",
    "SpeedAgent",
    "TorqueAgent",
    "VectorAgent",
    "current_for_torque",
    "make_env",
    "make_speed_env",
    "make_torque_env",
    "make_vec_env",
]
