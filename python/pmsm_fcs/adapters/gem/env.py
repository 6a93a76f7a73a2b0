"""Building GEM environments for this project's controllers: current control
(``Finite-CC-PMSM-v0``), the cascaded speed and torque environments
(``Finite-SC-PMSM-v0``, ``Finite-TC-PMSM-v0``) and vector environments of them."""

from __future__ import annotations

import math
from typing import Any, Optional

from ...errors import ParameterError
from ...motors import to_gem

try:
    import gym_electric_motor as _gem
    from gym_electric_motor.physical_system_wrappers import DeadTimeProcessor
    from gym_electric_motor.reference_generators import (
        ConstReferenceGenerator,
        MultipleReferenceGenerator,
    )
except ImportError as e:  # pragma: no cover - the test extras install it
    raise ImportError(
        "pmsm_fcs.adapters.gem needs gym-electric-motor: pip install 'pmsm-fcs[gem]'"
    ) from e

ENV_ID = "Finite-CC-PMSM-v0"
#: GEM's current limit relative to ``motor.i_max``: its episode ends when
#: ``i_d^2 + i_q^2`` passes the limit, and the controller keeps each of ``|i_d|``, ``|i_q|``
#: under ``i_max``, so up to ``sqrt(2) i_max`` (plus one period of ripple) is legitimate.
CURRENT_LIMIT_FACTOR = 2.0


def _rad_s(rpm: float) -> float:
    return rpm * 2.0 * math.pi / 60.0


def make_env(
    motor: Any,
    ts: float = 30e-6,
    *,
    w_m: float = _rad_s(1000.0),
    i_d_ref: Optional[float] = None,
    i_q_ref: Optional[float] = None,
    dead_time: bool = True,
    **options: Any,
) -> Any:
    """GEM's ``Finite-CC-PMSM-v0`` for ``motor``, at control period ``ts``.

    Parameters
    ----------
    motor : pmsm_fcs.MotorParams
        The simulated motor: GEM gets its ``r_s, l_d, l_q, psi_p, p, j_rotor``, a supply of
        ``u_nominal = motor.vdc`` and a current limit of ``2 * motor.i_max``
        (:data:`CURRENT_LIMIT_FACTOR`).
    ts : float
        Control period [s] (GEM's ``tau``).
    w_m : float
        Mechanical speed [rad/s] held by GEM's ``ConstantSpeedLoad`` (default 1000 rpm).
    i_d_ref, i_q_ref : float, optional
        Constant current references [A]; when both are None, GEM's default random
        (Wiener-process) references are kept.
    dead_time : bool
        Wrap the physical system in GEM's ``DeadTimeProcessor(steps=1)`` (default): the
        action chosen at k acts during ``[k+1, k+2)``, the timing the controller compensates.
    **options
        Passed to ``gym_electric_motor.make``; they replace the arguments built here (for
        example ``ode_solver=EulerSolver()`` or ``visualization=...``).

    Returns
    -------
    gymnasium.Env
    """
    kwargs, limits = common_kwargs(motor, ts, w_m, dead_time)
    kwargs["load"] = dict(omega_fixed=float(w_m))
    if i_d_ref is not None or i_q_ref is not None:
        refs = (("i_sd", 0.0 if i_d_ref is None else i_d_ref), ("i_sq", i_q_ref or 0.0))
        kwargs["reference_generator"] = constant_references(refs, limits)
    kwargs.update(options)
    return _gem.make(ENV_ID, **kwargs)


def common_kwargs(
    motor: Any, ts: float, w_m: float, dead_time: bool
) -> tuple[dict[str, Any], dict[str, float]]:
    """GEM's arguments for ``motor`` at period ``ts`` (motor, limits, supply, tau, the
    dead-time wrapper) and the limits: currents ``2 i_max``, voltage ``vdc``, speed twice
    ``|w_m|`` or twice the speed whose back-EMF is ``vdc / sqrt 3``."""
    if not (isinstance(ts, (int, float)) and math.isfinite(ts) and ts > 0):
        raise ParameterError(f"ts = {ts!r} is not allowed: expected a finite number > 0")
    if not (isinstance(w_m, (int, float)) and math.isfinite(w_m)):
        raise ParameterError(f"w_m = {w_m!r} is not allowed: expected a finite speed [rad/s]")
    i_limit = CURRENT_LIMIT_FACTOR * float(motor.i_max)
    w_e_base = motor.vdc / (math.sqrt(3.0) * max(motor.psi_f, 1e-12))  # back-EMF = Vdc/sqrt 3
    omega_limit = max(2.0 * abs(w_m), 2.0 * w_e_base / motor.p, 1.0)
    limits = dict(i=i_limit, u=float(motor.vdc), omega=omega_limit)
    kwargs: dict[str, Any] = dict(
        motor=dict(
            motor_parameter=to_gem(motor),
            limit_values=limits,
            nominal_values=dict(limits, i=float(motor.i_max)),
        ),
        supply=dict(u_nominal=float(motor.vdc)),
        tau=float(ts),
    )
    if dead_time:
        kwargs["physical_system_wrappers"] = (DeadTimeProcessor(steps=1),)
    return kwargs, limits


def constant_references(refs: Any, limits: dict[str, float]) -> Any:
    """GEM's generator of the constant references ``(state, SI value)``, each normalised by
    its state's limit (``i`` for currents, ``omega``, or ``torque`` when given)."""
    scale = {"i_sd": limits["i"], "i_sq": limits["i"]}
    scale.update({k: v for k, v in limits.items() if k in ("omega", "torque")})
    return MultipleReferenceGenerator(
        sub_generators=[
            ConstReferenceGenerator(reference_state=name, reference_value=value / scale[name])
            for name, value in refs
        ]
    )


def has_dead_time(system: Any) -> bool:
    """Whether a ``DeadTimeProcessor`` delaying one step wraps GEM's physical system."""
    while system is not None:
        if isinstance(system, DeadTimeProcessor):
            if system.dead_time != 1:
                raise ParameterError(
                    f"DeadTimeProcessor(steps={system.dead_time}) is not allowed: the "
                    "controller compensates one period of delay (steps=1) or none"
                )
            return True
        system = getattr(system, "_physical_system", None)
    return False
