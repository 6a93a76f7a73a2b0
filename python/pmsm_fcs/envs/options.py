"""The options of the current-control environments, checked once for the single and the
vector environment, and their observation space (spec, "Reinforcement-learning
environments")."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from .. import _core
from ..errors import ArrayShapeError, ArrayTypeError, ParameterError
from ..simulation.parts import (
    check_finite,
    check_int,
    check_motor,
    check_positive,
    default_i_q_limit,
)

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover - the envs and test extras install it
    raise ImportError("pmsm_fcs.envs needs gymnasium: pip install 'pmsm-fcs[envs]'") from e

#: An episode terminates when ``|i_d|`` or ``|i_q|`` passes this multiple of ``i_max``
#: (the controller keeps the predicted currents under ``i_max``; the measured ones ripple
#: past it by up to one period's step).
CURRENT_LIMIT_FACTOR = 2.0
#: The action modes: the switching state applied from the next period, or leg duties.
ACTIONS = ("switching", "duty")


@dataclass(frozen=True)
class EnvOptions:
    """The checked keyword options of ``pmsm_fcs/CurrentControl-v0``."""

    motor: Any
    ts: float
    w_m: float
    i_d_ref: Optional[float]
    i_q_ref: Optional[float]
    max_steps: int
    action: str
    random_start: bool
    cost: str
    lambda_sw: float
    current_limit: float

    @classmethod
    def check(
        cls,
        motor: Any = None,
        ts: float = 30e-6,
        w_m: float = 1000.0 * math.pi / 30.0,
        i_d_ref: Optional[float] = None,
        i_q_ref: Optional[float] = None,
        max_steps: int = 1000,
        action: str = "switching",
        random_start: bool = False,
        cost: str = "l1",
        lambda_sw: float = 0.0,
        current_limit: Optional[float] = None,
    ) -> EnvOptions:
        motor = _core.MotorParams.paper() if motor is None else check_motor("motor", motor)
        if action not in ACTIONS:
            raise ParameterError(f"action = {action!r} is not allowed: expected one of {ACTIONS}")
        if not isinstance(random_start, (bool, np.bool_)):
            raise ParameterError(
                f"random_start = {random_start!r} is not allowed: expected True or False"
            )
        cost, lambda_sw, current_limit = check_reward(motor, cost, lambda_sw, current_limit)
        return cls(
            motor=motor,
            ts=check_positive("ts", ts),
            w_m=check_finite("w_m", w_m),
            i_d_ref=None if i_d_ref is None else check_finite("i_d_ref", i_d_ref),
            i_q_ref=None if i_q_ref is None else check_finite("i_q_ref", i_q_ref),
            max_steps=check_int("max_steps", max_steps, 1),
            action=action,
            random_start=bool(random_start),
            cost=cost,
            lambda_sw=lambda_sw,
            current_limit=current_limit,
        )

    @property
    def ref_limit(self) -> float:
        """Bound of the drawn references and start currents [A]: the speed loop's default
        ``iq*`` limit, ``i_max`` less the one-period ripple bound."""
        return default_i_q_limit(self.motor, self.ts)

    def plants(self, num_envs: int) -> Any:
        """The Rust environments of ``num_envs`` drives."""
        n = check_int("num_envs", num_envs, 1)
        return _core.CurrentEnvs(
            self.motor, self.ts, self.w_m, self.i_d_ref, self.i_q_ref, self.ref_limit,
            self.random_start, self.max_steps, self.cost, self.lambda_sw,
            self.current_limit, n, self.action,
        )  # fmt: skip

    def current_bound(self) -> float:
        """Bound of the observed ``|i_d|``, ``|i_q|`` [A]: ``current_limit`` plus twice the
        largest change in one period that paper eq. 1-2 allow from a current at the limit
        (the largest voltage, the back-EMF, the resistive and the coupling terms), so an
        episode's last observation, just past the limit, stays inside the space."""
        return current_bound(self.motor, self.ts, self.w_e, self.current_limit)

    @property
    def w_e(self) -> float:
        """The electrical speed [rad/s] of the held mechanical speed."""
        return float(self.motor.p) * self.w_m

    def observation_space(self) -> Any:
        """One drive's observation: SI units, electrical angle and speed."""
        f64 = np.float64
        i = self.current_bound()
        w = max(abs(self.w_e), 1.0)
        given = [abs(v) for v in (self.i_d_ref, self.i_q_ref) if v is not None]
        r = max([self.ref_limit, *given])
        return spaces.Dict(
            {
                "i_dq": spaces.Box(-i, i, (2,), f64),
                "theta_e": spaces.Box(0.0, 2.0 * math.pi, (1,), f64),
                "w_e": spaces.Box(-w, w, (1,), f64),
                "ref_dq": spaces.Box(-r, r, (2,), f64),
                "applied": spaces.Discrete(8),
                "applied_duty": spaces.Box(0.0, 1.0, (3,), f64),
            }
        )

    def action_space(self) -> Any:
        """One drive's action for the next period: the switching state (spec §2 order), or
        with ``action="duty"`` the duty cycles of legs a, b, c."""
        if self.action == "duty":
            return spaces.Box(0.0, 1.0, (3,), np.float64)
        return spaces.Discrete(8)


def current_bound(motor: Any, ts: float, w_e: float, limit: float) -> float:
    """``limit`` plus twice the largest change of ``i_d`` or ``i_q`` in one period of
    ``ts`` that paper eq. 1-2 allow at ``|w_e|`` from a current at ``limit`` [A]."""
    m, w = motor, abs(w_e)
    slope = 2.0 / 3.0 * m.vdc + w * m.psi_f + (m.rs + w * max(m.ld, m.lq)) * limit
    return limit + 2.0 * ts * slope / min(m.ld, m.lq)


def check_reward(
    motor: Any, cost: str, lambda_sw: float, current_limit: Optional[float]
) -> tuple[str, float, float]:
    """The checked ``cost``, ``lambda_sw`` and ``current_limit`` (None: ``2 i_max``) that
    every environment's reward and termination share."""
    if cost not in ("l1", "l2"):
        raise ParameterError(f"cost = {cost!r} is not allowed: expected 'l1' or 'l2'")
    lambda_sw = check_finite("lambda_sw", lambda_sw)
    if lambda_sw < 0.0:
        raise ParameterError(
            f"lambda_sw = {lambda_sw!r} is not allowed: expected a finite number >= 0"
        )
    if current_limit is None:
        current_limit = CURRENT_LIMIT_FACTOR * float(motor.i_max)
    return cost, lambda_sw, check_positive("current_limit", current_limit)


#: The fields of the observation, in the order the Rust environments return them.
FIELDS = ("i_dq", "theta_e", "w_e", "ref_dq", "applied", "applied_duty")


def duty_array(name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    """Duty actions as the contiguous float64 array of ``shape`` the Rust side reads (it
    checks the range, ``[0, 1]``)."""
    try:
        a = np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ArrayTypeError(
            f"{name} = {value!r} is not allowed: expected duty cycles, numbers in [0, 1]"
        ) from None
    if a.shape != shape:
        raise ArrayShapeError(
            f"{name} has shape {a.shape}, not allowed: expected {shape} (three leg duty "
            "cycles per drive)"
        )
    return a


def drive_seeds(rng: np.random.Generator, n: int) -> list[int]:
    """Seeds of the drives' generators, drawn from the environment's seeded generator."""
    return [int(s) for s in rng.integers(0, 2**63, size=n, dtype=np.int64)]


__all__ = [
    "ACTIONS",
    "CURRENT_LIMIT_FACTOR",
    "FIELDS",
    "EnvOptions",
    "check_reward",
    "current_bound",
    "drive_seeds",
    "duty_array",
    "gym",
]
