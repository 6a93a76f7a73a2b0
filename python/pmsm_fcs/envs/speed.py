"""``pmsm_fcs/SpeedControl-v0``: one PMSM with its mechanical loop, speed control by
switching states, as a ``gymnasium.Env``.

The same Rust environments as the current-control one (``pmsm_fcs._core.CurrentEnvs``,
``task="speed"``): the free plant of ``pmsm_fcs.run`` (spec §7, paper eq. 1-3), started at
standstill, with a constant load torque; the agent chooses the switching states directly
(no speed loop), and the reward is minus the speed error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from .. import _core
from ..errors import ParameterError
from ..simulation.parts import check_finite, check_int, check_motor, check_positive
from .current import CurrentControlEnv
from .options import FIELDS, check_reward, current_bound, gym

#: The observation fields of the speed task, in the order the Rust environments return
#: them (the current task's, then the mechanical speed and its reference).
SPEED_FIELDS = (*FIELDS, "w_m", "w_ref")
#: The fields observed (the current references and duties are not the speed task's).
OBSERVED = ("i_dq", "theta_e", "w_e", "applied", "w_m", "w_ref")


@dataclass(frozen=True)
class SpeedOptions:
    """The checked keyword options of ``pmsm_fcs/SpeedControl-v0``."""

    motor: Any
    ts: float
    w_ref: Optional[float]
    w_ref_limit: float
    t_load: float
    max_steps: int
    cost: str
    lambda_sw: float
    current_limit: float
    #: The action mode: switching states only.
    action = "switching"

    @classmethod
    def check(
        cls,
        motor: Any = None,
        ts: float = 30e-6,
        w_ref: Optional[float] = None,
        w_ref_limit: float = 1000.0 * math.pi / 30.0,
        t_load: float = 0.0,
        max_steps: int = 2000,
        cost: str = "l1",
        lambda_sw: float = 0.0,
        current_limit: Optional[float] = None,
    ) -> SpeedOptions:
        motor = _core.MotorParams.paper() if motor is None else check_motor("motor", motor)
        w_ref_limit = check_positive("w_ref_limit", w_ref_limit)
        if w_ref is not None:
            w_ref = check_finite("w_ref", w_ref)
            if abs(w_ref) > w_ref_limit:
                raise ParameterError(
                    f"w_ref = {w_ref!r} is not allowed: expected |w_ref| <= w_ref_limit "
                    f"= {w_ref_limit!r}"
                )
        cost, lambda_sw, current_limit = check_reward(motor, cost, lambda_sw, current_limit)
        return cls(
            motor=motor,
            ts=check_positive("ts", ts),
            w_ref=w_ref,
            w_ref_limit=w_ref_limit,
            t_load=check_finite("t_load", t_load),
            max_steps=check_int("max_steps", max_steps, 1),
            cost=cost,
            lambda_sw=lambda_sw,
            current_limit=current_limit,
        )

    def plants(self, num_envs: int) -> Any:
        """The Rust environments of ``num_envs`` drives."""
        return _core.CurrentEnvs(
            self.motor, self.ts, 0.0, None, None, 1.0, False, self.max_steps, self.cost,
            self.lambda_sw, self.current_limit, check_int("num_envs", num_envs, 1),
            task="speed", w_ref=self.w_ref, w_ref_limit=self.w_ref_limit,
            t_load=self.t_load,
        )  # fmt: skip

    def action_space(self) -> Any:
        """One drive's action: the switching state applied from the next period."""
        return gym.spaces.Discrete(8)

    def observation_space(self) -> Any:
        """One drive's observation (SI units; ``w_m``, ``w_ref`` mechanical rad/s). The
        bounds: an episode ends once ``|i_d|``, ``|i_q|`` pass ``current_limit`` or
        ``|w_m|`` passes ``2 w_ref_limit``; the last observation may lie one period's
        change beyond (paper eq. 1-3 at those limits, bounded from above)."""
        m, f64 = self.motor, np.float64
        w = 2.0 * self.w_ref_limit
        i_bound = current_bound(m, self.ts, float(m.p) * w, self.current_limit)
        torque = 1.5 * m.p * (m.psi_f + abs(m.ld - m.lq) * i_bound) * i_bound
        w_bound = w + 2.0 * self.ts * (torque + abs(self.t_load) + m.b * w) / m.j
        return gym.spaces.Dict(
            {
                "i_dq": gym.spaces.Box(-i_bound, i_bound, (2,), f64),
                "theta_e": gym.spaces.Box(0.0, 2.0 * math.pi, (1,), f64),
                "w_e": gym.spaces.Box(-m.p * w_bound, m.p * w_bound, (1,), f64),
                "applied": gym.spaces.Discrete(8),
                "w_m": gym.spaces.Box(-w_bound, w_bound, (1,), f64),
                "w_ref": gym.spaces.Box(-self.w_ref_limit, self.w_ref_limit, (1,), f64),
            }
        )


class SpeedControlEnv(CurrentControlEnv):
    """Speed control of one PMSM with its mechanical loop, by switching states.

    Keyword options (all optional): ``motor`` (default the paper's), ``ts`` [s], ``w_ref``
    [mechanical rad/s] (None: drawn per episode, uniform in ``[-w_ref_limit,
    w_ref_limit]``), ``w_ref_limit`` (default 1000 rpm), ``t_load`` [N m] (constant, default
    0), ``max_steps`` (truncation, default 2000), ``cost`` and ``lambda_sw``,
    ``current_limit`` [A] (termination, default ``2 i_max``).

    The episode starts at standstill (zero currents, ``theta_e = 0``, ``u(0) = V0``, as
    ``pmsm_fcs.run`` starts). Step k -> k+1: the plant runs the period with ``u(k)`` and
    the load, and the action becomes ``u(k+1)`` (one period of computation delay). The
    reward is minus ``|w_ref - w_m(k+1)|`` (``cost="l2"``: its square) less ``lambda_sw``
    times the leg transitions; the episode terminates when ``|i_d|`` or ``|i_q|`` passes
    ``current_limit`` or ``|w_m|`` passes ``2 w_ref_limit``.
    """

    _Options = SpeedOptions
    _fields = SPEED_FIELDS
    _observed = OBSERVED


__all__ = ["SPEED_FIELDS", "SpeedControlEnv", "SpeedOptions"]
