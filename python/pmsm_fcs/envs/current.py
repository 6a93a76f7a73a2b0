"""``pmsm_fcs/CurrentControl-v0``: one PMSM at held speed, current control by switching
states, as a ``gymnasium.Env`` (the vector form is :mod:`pmsm_fcs.envs.vector`).

Both step the same Rust environments (``pmsm_fcs._core.CurrentEnvs``), the plant of
``pmsm_fcs.run`` with ``held_speed=True``; this class is that with one drive.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from ..errors import ParameterError
from ..switching import _index
from .options import FIELDS, EnvOptions, drive_seeds, duty_array, gym


class CurrentControlEnv(gym.Env):  # type: ignore[misc]
    """Current control of one PMSM whose speed a dynamometer holds.

    Keyword options (all optional): ``motor`` (:class:`pmsm_fcs.MotorParams`, default the
    paper's), ``ts`` [s], ``w_m`` (mechanical rad/s, default 1000 rpm), ``i_d_ref``,
    ``i_q_ref`` [A] (None: drawn per episode, uniform within the speed loop's default
    limit), ``max_steps`` (truncation, default 1000), ``action`` (``"switching"``, the
    default, or ``"duty"``: three leg duty cycles in [0, 1], centre-aligned PWM),
    ``random_start``, ``cost`` and ``lambda_sw`` (the stage cost the reward is minus of),
    ``current_limit`` [A] (termination, default ``2 i_max``).

    Step k -> k+1: the plant runs the period with ``u(k)``, the state chosen one step
    earlier (``obs["applied"]``), and the action becomes ``u(k+1)``: one period of
    computation delay, which the controller's delay compensation expects. The reward is
    minus the stage cost (spec §4) of the current at k+1, plus ``lambda_sw`` times the leg
    transitions from ``u(k)`` to the action. A step after the episode's end starts the
    next episode (the vector environment's autoreset) and returns a reward of 0.

    With ``action="duty"`` the period runs the centre-aligned gates of ``u(k)``'s duties on
    the same plant, integrated piece by piece between the leg edges; the switching term is
    ``lambda_sw`` times the leg edges of that period, halved (a pulse has two edges).
    ``obs["applied_duty"]`` is ``u(k)`` as duties (a state's legs as 0 and 1 in switching
    mode); ``obs["applied"]`` is the state of the gates at the period's start.
    """

    metadata: dict[str, Any] = {"render_modes": []}
    #: The options' checker, and the fields the Rust environments return and those observed
    #: (:class:`pmsm_fcs.envs.SpeedControlEnv` sets its own).
    _Options: Any = EnvOptions
    _fields: tuple[str, ...] = FIELDS
    _observed: tuple[str, ...] = FIELDS

    def __init__(self, render_mode: Optional[str] = None, **options: Any) -> None:
        self.options = self._Options.check(**options)
        self.render_mode = render_mode
        self.observation_space = self.options.observation_space()
        self.action_space = self.options.action_space()
        self._envs = self.options.plants(1)

    def _obs(self, arrays: Any) -> dict[str, Any]:
        obs = {n: a[0] for n, a in zip(self._fields, arrays) if n in self._observed}
        obs["applied"] = int(obs["applied"])
        return obs

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """A new episode as ``pmsm_fcs.run`` starts one (zero currents, ``theta_e = 0``,
        ``u(0) = V0``) or, with ``random_start=True``, from a drawn angle and currents."""
        super().reset(seed=seed)
        if options:
            raise ParameterError(f"options = {options!r} is not allowed: expected None or {{}}")
        return self._obs(self._envs.reset(drive_seeds(self.np_random, 1))), {}

    def step(self, action: Any) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """Run one period; ``action`` (0..7, or three duties) is applied from the next one."""
        if self.options.action == "duty":
            out = self._envs.step(duty_array("action", action, (3,)).reshape(1, 3))
        else:
            a = _index("action", action, "a switching state in 0..7", 7)
            out = self._envs.step(np.array([a], dtype=np.uint8))
        n = len(self._fields)
        terminated, truncated = bool(out[n + 1][0]), bool(out[n + 2][0])
        return self._obs(out[:n]), float(out[n][0]), terminated, truncated, {}


__all__ = ["CurrentControlEnv"]
