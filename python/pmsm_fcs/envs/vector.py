"""The native vector form of ``pmsm_fcs/CurrentControl-v0``: N drives stepped in one Rust
call (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``).

No Python loop runs over the drives: the actions go to ``pmsm_fcs._core.CurrentEnvs`` as
one array, which steps every plant (the GIL released for large N) and returns the batched
observation arrays. A finished drive is reset by the next step (gymnasium's
``AutoresetMode.NEXT_STEP``, its default): that step ignores its action and returns its
first observation with a reward of 0.
"""

from __future__ import annotations

from typing import Any, Optional, Union

import numpy as np

from ..errors import ArrayShapeError, ParameterError
from .options import FIELDS, EnvOptions, drive_seeds, duty_array, gym
from .speed import OBSERVED, SPEED_FIELDS, SpeedOptions

try:
    from gymnasium.vector import AutoresetMode
    from gymnasium.vector.utils import batch_space

    _AUTORESET: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP}
except ImportError:  # pragma: no cover - gymnasium < 1.1 knows only next-step autoreset
    from gymnasium.vector.utils import batch_space

    _AUTORESET = {}


class CurrentControlVectorEnv(gym.vector.VectorEnv):  # type: ignore[misc]
    """``num_envs`` drives of :class:`pmsm_fcs.envs.CurrentControlEnv`, with its options.

    Observations are the single environment's, batched: ``i_dq (N, 2)``, ``theta_e (N,
    1)``, ``w_e (N, 1)``, ``ref_dq (N, 2)``, ``applied (N,)``, ``applied_duty (N, 3)``;
    actions an integer array of N switching states, or with ``action="duty"`` an array
    (N, 3) of leg duty cycles.
    """

    metadata: dict[str, Any] = {"render_modes": [], **_AUTORESET}
    #: The options' checker, and the fields the Rust environments return and those observed.
    _Options: Any = EnvOptions
    _fields: tuple[str, ...] = FIELDS
    _observed: tuple[str, ...] = FIELDS

    def __init__(self, num_envs: int = 1, render_mode: Optional[str] = None, **options: Any):
        self.options = self._Options.check(**options)
        self._envs = self.options.plants(num_envs)
        self.num_envs = int(self._envs.num_envs)
        self.render_mode = render_mode
        self.single_observation_space = self.options.observation_space()
        self.single_action_space = self.options.action_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    def _obs(self, arrays: Any) -> dict[str, np.ndarray]:
        return {n: a for n, a in zip(self._fields, arrays) if n in self._observed}

    def reset(
        self,
        *,
        seed: Optional[Union[int, list[Optional[int]]]] = None,
        options: Optional[dict[str, Any]] = None,
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """New episodes for every drive (or those of ``options["reset_mask"]``).

        ``seed``: an int seeds the environment's generator, from which every drive's
        generator is seeded; None continues it.
        """
        if isinstance(seed, (list, tuple)):
            raise ParameterError(
                f"seed = {seed!r} is not allowed: expected one int (or None), from which "
                "every drive's generator is seeded"
            )
        if seed is not None or getattr(self, "_np_random", None) is None:
            self._np_random, self._np_random_seed = gym.utils.seeding.np_random(seed)
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if options:
            raise ParameterError(
                f"options = {options!r} is not allowed: expected only 'reset_mask'"
            )
        if mask is not None:
            mask = np.asarray(mask)
            if mask.shape != (self.num_envs,) or mask.dtype != np.bool_:
                raise ArrayShapeError(
                    f"options['reset_mask'] has shape {mask.shape} and dtype {mask.dtype}, "
                    f"not allowed: expected {self.num_envs} bools (one per drive)"
                )
            mask = mask.tolist()
        seeds = drive_seeds(self.np_random, self.num_envs)
        return self._obs(self._envs.reset(seeds, mask)), {}

    def step(
        self, actions: Any
    ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One period of every drive; ``actions[b]`` is drive b's state from the next one."""
        if self.options.action == "duty":
            actions = duty_array("actions", actions, (self.num_envs, 3))
        out = self._envs.step(np.asarray(actions))
        n = len(self._fields)
        return self._obs(out[:n]), out[n], out[n + 1], out[n + 2], {}


class SpeedControlVectorEnv(CurrentControlVectorEnv):
    """``num_envs`` drives of :class:`pmsm_fcs.envs.SpeedControlEnv`, with its options:
    its observation batched (``w_m (N, 1)``, ``w_ref (N, 1)``, ...), actions an integer
    array of N switching states."""

    _Options = SpeedOptions
    _fields = SPEED_FIELDS
    _observed = OBSERVED


def make_vec(num_envs: int = 1, **options: Any) -> CurrentControlVectorEnv:
    """The vector entry point of ``pmsm_fcs/CurrentControl-v0`` registered with gymnasium."""
    return CurrentControlVectorEnv(num_envs=num_envs, **options)


def make_speed_vec(num_envs: int = 1, **options: Any) -> SpeedControlVectorEnv:
    """The vector entry point of ``pmsm_fcs/SpeedControl-v0`` registered with gymnasium."""
    return SpeedControlVectorEnv(num_envs=num_envs, **options)


__all__ = ["CurrentControlVectorEnv", "SpeedControlVectorEnv", "make_speed_vec", "make_vec"]
