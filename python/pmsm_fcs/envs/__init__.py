"""Gymnasium environments on this project's Rust plant (``pip install 'pmsm-fcs[envs]'``).

Importing this package registers ``pmsm_fcs/CurrentControl-v0`` and
``pmsm_fcs/SpeedControl-v0`` (:class:`SpeedControlEnv`, the mechanical loop too, and
:class:`SpeedControlVectorEnv` through ``make_vec`` as below):

- ``gymnasium.make("pmsm_fcs/CurrentControl-v0", **options)``: one drive,
  :class:`CurrentControlEnv`;
- ``gymnasium.make_vec("pmsm_fcs/CurrentControl-v0", num_envs=N,
  vectorization_mode="vector_entrypoint", **options)``: N drives stepped in one Rust call,
  :class:`CurrentControlVectorEnv`. gymnasium's own spelling, ``"vector_entry_point"``,
  works as well (and so does leaving the mode out); the issue's spelling is accepted
  through :func:`pmsm_fcs.envs.modes.accept_entrypoint_alias`.

The options, observation, reward and timing are described in :class:`CurrentControlEnv`
and in the spec's section "Reinforcement-learning environments".
"""

from __future__ import annotations

from .current import CurrentControlEnv
from .modes import accept_entrypoint_alias
from .options import ACTIONS, CURRENT_LIMIT_FACTOR, EnvOptions, gym
from .speed import SpeedControlEnv, SpeedOptions
from .vector import CurrentControlVectorEnv, SpeedControlVectorEnv

CURRENT_CONTROL = "pmsm_fcs/CurrentControl-v0"
SPEED_CONTROL = "pmsm_fcs/SpeedControl-v0"

accept_entrypoint_alias()

if CURRENT_CONTROL not in gym.registry:
    gym.register(
        id=CURRENT_CONTROL,
        entry_point="pmsm_fcs.envs.current:CurrentControlEnv",
        vector_entry_point="pmsm_fcs.envs.vector:make_vec",
    )
if SPEED_CONTROL not in gym.registry:
    gym.register(
        id=SPEED_CONTROL,
        entry_point="pmsm_fcs.envs.speed:SpeedControlEnv",
        vector_entry_point="pmsm_fcs.envs.vector:make_speed_vec",
    )

__all__ = [
    "ACTIONS",
    "CURRENT_CONTROL",
    "CURRENT_LIMIT_FACTOR",
    "CurrentControlEnv",
    "CurrentControlVectorEnv",
    "EnvOptions",
    "SPEED_CONTROL",
    "SpeedControlEnv",
    "SpeedControlVectorEnv",
    "SpeedOptions",
]
