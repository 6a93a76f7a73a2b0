"""Gymnasium environments on this project's Rust plant (``pip install 'pmsm-fcs[envs]'``).

Importing this package registers ``pmsm_fcs/CurrentControl-v0``:

- ``gymnasium.make("pmsm_fcs/CurrentControl-v0", **options)``: one drive,
  :class:`CurrentControlEnv`;
- ``gymnasium.make_vec("pmsm_fcs/CurrentControl-v0", num_envs=N,
  vectorization_mode="vector_entry_point", **options)``: N drives stepped in one Rust call,
  :class:`CurrentControlVectorEnv`.

The options, observation, reward and timing are described in :class:`CurrentControlEnv`
and in the spec's section "Reinforcement-learning environments".
"""

from __future__ import annotations

from .current import CurrentControlEnv
from .options import ACTIONS, CURRENT_LIMIT_FACTOR, EnvOptions, gym
from .vector import CurrentControlVectorEnv

CURRENT_CONTROL = "pmsm_fcs/CurrentControl-v0"

if CURRENT_CONTROL not in gym.registry:
    gym.register(
        id=CURRENT_CONTROL,
        entry_point="pmsm_fcs.envs.current:CurrentControlEnv",
        vector_entry_point="pmsm_fcs.envs.vector:make_vec",
    )

__all__ = [
    "ACTIONS",
    "CURRENT_CONTROL",
    "CURRENT_LIMIT_FACTOR",
    "CurrentControlEnv",
    "CurrentControlVectorEnv",
    "EnvOptions",
]
