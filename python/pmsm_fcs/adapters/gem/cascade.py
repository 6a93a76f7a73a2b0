"""GEM beyond current control: its cascaded speed and torque environments
(``Finite-SC-PMSM-v0``, ``Finite-TC-PMSM-v0``) with this project's controller inside.

- :func:`make_speed_env` / :class:`SpeedAgent`: the speed reference from GEM's reference
  generator (or a constant), this project's speed loop (:class:`pmsm_fcs.SpeedPi` by
  default, or :class:`pmsm_fcs.Eso`) every ``speed_divider`` periods giving ``i_q*``, the
  current controller every period.
- :func:`make_torque_env` / :class:`TorqueAgent`: the torque reference from GEM (or a
  constant) becomes ``i_q*`` (with MTPA ``i_d*`` for a salient motor) by eq. 3.

A current reference beyond the controller's ``i_max`` is warned about and saturated
(:class:`ReferenceLimitWarning`), never silently cut.
"""

from __future__ import annotations

import math
from typing import Any, Optional

from ..._core import Eso, SpeedPi
from ...errors import ParameterError
from ...simulation.parts import DEFAULT_ALPHA, default_i_q_limit, mtpa_i_d
from ..torque import current_for_torque
from .agent import Agent
from .env import _gem, common_kwargs, constant_references

SPEED_ENV_ID = "Finite-SC-PMSM-v0"
TORQUE_ENV_ID = "Finite-TC-PMSM-v0"


def make_speed_env(
    motor: Any,
    ts: float = 30e-6,
    *,
    w_ref: Optional[float] = None,
    w_max: float = 1000.0 * math.pi / 30.0,
    dead_time: bool = False,
    **options: Any,
) -> Any:
    """GEM's ``Finite-SC-PMSM-v0`` (free speed, GEM's default load) for ``motor``.

    ``w_ref`` [rad/s, mechanical]: a constant speed reference; None keeps GEM's random
    (Wiener-process) one. ``w_max`` sets the speed scale (GEM's limit is twice it or more);
    ``options`` go to ``gym_electric_motor.make`` and replace the arguments built here.

    ``dead_time`` defaults to False here: in gym-electric-motor 3.0.3 this environment
    wrapped in ``DeadTimeProcessor`` does not integrate (its currents stay at zero whatever
    the actions; measured), so GEM applies each action at once and :class:`SpeedAgent`
    decides with ``immediate=True`` (detected).
    """
    kwargs, limits = common_kwargs(motor, ts, w_max, dead_time)
    if w_ref is not None:
        kwargs["reference_generator"] = constant_references([("omega", float(w_ref))], limits)
    kwargs.update(options)
    return _gem.make(SPEED_ENV_ID, **kwargs)


def torque_limit(motor: Any, i_limit: float) -> float:
    """A bound of ``|T_e|`` (eq. 3) for currents up to ``i_limit`` on each axis."""
    return 1.5 * motor.p * (motor.psi_f + abs(motor.ld - motor.lq) * i_limit) * i_limit


def make_torque_env(
    motor: Any,
    ts: float = 30e-6,
    *,
    w_m: float = 1000.0 * math.pi / 30.0,
    torque_ref: Optional[float] = None,
    dead_time: bool = True,
    **options: Any,
) -> Any:
    """GEM's ``Finite-TC-PMSM-v0`` at the held speed ``w_m`` [rad/s] for ``motor``;
    ``torque_ref`` [N m] a constant reference (None: GEM's random one)."""
    kwargs, limits = common_kwargs(motor, ts, w_m, dead_time)
    limits["torque"] = torque_limit(motor, limits["i"])
    kwargs["motor"]["limit_values"] = limits
    kwargs["load"] = dict(omega_fixed=float(w_m))
    if torque_ref is not None:
        kwargs["reference_generator"] = constant_references([("torque", float(torque_ref))], limits)
    kwargs.update(options)
    return _gem.make(TORQUE_ENV_ID, **kwargs)


class TorqueAgent(Agent):
    """:class:`Agent` for GEM's torque environment: ``T*`` -> ``(i_d*, i_q*)`` each
    period (:func:`current_for_torque` on the controller's model), then the current
    controller. ``torque_ref`` [N m] overrides GEM's reference."""

    def __init__(self, controller: Any, env: Any, *, torque_ref: Optional[float] = None):
        super().__init__(controller, env)
        if torque_ref is None and "torque" not in self.layout.refs:
            raise ParameterError(
                "torque_ref = None is not allowed: the environment gives no torque "
                f"reference (its references: {sorted(self.layout.refs)})"
            )
        self.torque_ref = torque_ref

    def act(self, obs: Any, i_d_ref: Optional[float] = None, i_q_ref: Optional[float] = None):
        """GEM's action for ``obs``; the current references follow from the torque one."""
        _, ref = self.layout.split(obs)
        t_ref = self.torque_ref
        if t_ref is None:
            t_ref = float(self.layout.reference("torque", ref))  # type: ignore[arg-type]
        i_d, i_q = current_for_torque(self.controller.motor, t_ref)
        return super().act(
            obs, i_d if i_d_ref is None else i_d_ref, i_q if i_q_ref is None else i_q_ref
        )


class SpeedAgent(Agent):
    """:class:`Agent` for GEM's speed environment with this project's speed loop.

    Parameters
    ----------
    controller, env
        As :class:`Agent` (``env`` from :func:`make_speed_env`).
    speed_loop : pmsm_fcs.SpeedPi or pmsm_fcs.Eso, optional
        Run every ``speed_divider`` periods on the measured speed; its output is ``i_q*``
        (``i_d* = 0``, or MTPA for a salient motor). Default: ``SpeedPi.from_bandwidth``
        with poles at ``-DEFAULT_ALPHA`` and the limit ``default_i_q_limit``, as
        ``pmsm_fcs.run`` tunes it.
    speed_divider : int
        Current periods per speed-loop period (default 10).
    w_ref : float, optional
        Speed reference [rad/s, mechanical]; default GEM's ``omega`` reference in ``obs``.
    """

    def __init__(
        self,
        controller: Any,
        env: Any,
        *,
        speed_loop: Any = None,
        speed_divider: int = 10,
        w_ref: Optional[float] = None,
    ) -> None:
        super().__init__(controller, env)
        if (
            isinstance(speed_divider, bool)
            or not isinstance(speed_divider, int)
            or speed_divider < 1
        ):
            raise ParameterError(
                f"speed_divider = {speed_divider!r} is not allowed: expected an integer >= 1"
            )
        if w_ref is None and "omega" not in self.layout.refs:
            raise ParameterError(
                "w_ref = None is not allowed: the environment gives no omega reference "
                f"(its references: {sorted(self.layout.refs)})"
            )
        motor, ts = controller.motor, float(controller.ts)
        if speed_loop is None:
            tuning = motor.replace(i_max=default_i_q_limit(motor, ts))
            speed_loop = SpeedPi.from_bandwidth(tuning, speed_divider * ts, DEFAULT_ALPHA)
        if not isinstance(speed_loop, (SpeedPi, Eso)):
            raise ParameterError(
                f"speed_loop = {speed_loop!r} is not allowed: expected a pmsm_fcs.SpeedPi "
                "or pmsm_fcs.Eso"
            )
        self.speed_loop = speed_loop
        self.speed_divider = speed_divider
        self.w_ref = w_ref
        self.i_q_ref = 0.0
        self._k = 0

    def reset(self) -> None:
        """Forget the applied state and restart the speed-loop count (not its state)."""
        super().reset()
        self._k = 0

    def act(self, obs: Any, i_d_ref: Optional[float] = None, i_q_ref: Optional[float] = None):
        """GEM's action for ``obs``; every ``speed_divider`` periods the speed loop first."""
        state, ref = self.layout.split(obs)
        if self._k % self.speed_divider == 0:
            w_m = float(self.layout.measured(state)[3])
            w_ref = self.w_ref
            if w_ref is None:
                w_ref = float(self.layout.reference("omega", ref))  # type: ignore[arg-type]
            loop = self.speed_loop
            if isinstance(loop, Eso):
                self.i_q_ref = loop.output(w_ref)
                loop.update(w_m, self.i_q_ref)
            else:
                self.i_q_ref = loop.output(w_ref, w_m)
                loop.update(w_ref, w_m, self.i_q_ref)
        self._k += 1
        i_d = mtpa_i_d(self.controller.motor, self.i_q_ref)
        return super().act(
            obs, i_d if i_d_ref is None else i_d_ref, self.i_q_ref if i_q_ref is None else i_q_ref
        )


__all__ = [
    "SPEED_ENV_ID",
    "TORQUE_ENV_ID",
    "SpeedAgent",
    "TorqueAgent",
    "current_for_torque",
    "make_speed_env",
    "make_torque_env",
    "torque_limit",
]
