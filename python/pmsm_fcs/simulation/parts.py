"""The typed parts of a simulation's configuration, each validated where it is built.

- :class:`ControllerSpec`: the current controller, forwarded to :class:`pmsm_fcs.Controller`
  keyword for keyword (built once, here, and kept);
- :class:`SpeedLoopConfig`: the speed loop (kind, bandwidth, ESO gains, divider);
- :class:`PlantConfig`: the simulated motor and drive (integration, held speed, initial
  state);
- :class:`SensorConfig`: measurement noise, offsets and the noise seed;
- :class:`Profiles`: references, load and duration.

:class:`pmsm_fcs.simulation.SimConfig` composes them and routes its flat keywords to them
by these classes' field names. The Rust closed loop reads the last four by attribute
(``rust/python/src/sim.rs``), so a new option of a part is one field here and one field
there; a new controller option is one field of :class:`ControllerSpec` only.

Speed-loop tuning (spec §6). Both loops are tuned from one bandwidth ``alpha`` [rad/s] and
the controller's model of the motor (so a wrong J is a wrong tuning, as in a real drive):

- PI (:meth:`pmsm_fcs.SpeedPi.from_bandwidth`): ``kp = 2 alpha k``, ``ki = alpha^2 k`` with
  ``k = 2 J / (3 p psi_f)``, which puts both closed-loop poles of the speed loop (current
  loop taken as ideal) at ``-alpha``.
- ESO (:meth:`pmsm_fcs.Eso.paper` / :meth:`pmsm_fcs.Eso.from_bandwidth`): ``kp = k alpha``;
  with the disturbance compensated the loop is first order with its pole at ``-alpha``
  (paper eq. 24). Observer gains: the paper's ``b1 = 1200, b2 = 4000`` (preset ``"paper"``)
  or ``b1 = 2 w0, b2 = w0^2`` (preset ``"bandwidth"``). The observer starts at
  ``z1 = measured speed``, ``z2 = 0``.

The default ``alpha = 2 pi 20 Hz`` is an engineering choice, not fitted to the paper: it
is a common speed-loop bandwidth for a servo of this size, two decades below the current
loop (FCS-MPC tracks a current step within a few 30 us periods) and a factor of about 26
below the speed-loop sampling rate (10 x 30 us = 300 us, ``alpha T = 0.038``), so the
forward-Euler discretisation costs little phase.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any, Optional

import numpy as np

from .. import _core
from ..errors import ParameterError
from .checks import (  # noqa: F401 - re-exported: the parts' checks, importable from here
    MOTOR_FIELD,
    PROFILE_FIELD,
    SHARED_FIELD,
    check_finite,
    check_int,
    check_motor,
    check_positive,
    motor_from_dict,
)
from .current import ControllerSpec
from .profiles import TWO_PI, Profile, check_profile

#: Default speed-loop bandwidth [rad/s] for PI and ESO alike (see the module docstring).
DEFAULT_ALPHA = TWO_PI * 20.0
#: Default observer bandwidth of the ``"bandwidth"`` ESO preset [rad/s]: five times alpha,
#: the usual rule that the observer is several times faster than the loop it serves.
DEFAULT_ESO_W0 = 5.0 * DEFAULT_ALPHA
#: Speed-loop kinds and ESO presets, as the simulator names them.
SPEED_LOOPS = tuple(_core.SPEED_LOOPS)
ESO_PRESETS = tuple(_core.ESO_PRESETS)


def default_i_q_limit(motor: Any, ts: float) -> float:
    """The default limit of the speed loop's ``iq*`` [A] for the controller's ``motor``
    and control period ``ts`` [s]: ``i_max - 2 vdc ts / (3 sqrt(3) min(Ld, Lq))``, at
    least ``i_max / 2``: the one-period ripple bound (the candidate nearest a reference is
    within ``R / sqrt(3)`` of it, ``R = 2 vdc ts / (3 L)``) below the cost's limit
    (docs/conventions.md, "Reference limit")."""
    return float(_core.default_i_q_limit(motor, ts))


def mtpa_i_d(motor: Any, i_q: float) -> float:
    """The maximum-torque-per-ampere d-axis current [A] of ``motor`` at ``i_q`` [A]:
    ``(psi_f - sqrt(psi_f^2 + 4 (Lq - Ld)^2 i_q^2)) / (2 (Lq - Ld))`` (0 when Ld = Lq;
    Morimoto et al., IEEE Trans. Ind. Appl. 26(5), 1990; docs/conventions.md)."""
    return float(_core.mtpa_i_d(motor, i_q))


@dataclass(frozen=True)
class SpeedLoopConfig:
    """The speed loop of a drive (spec §6; tuning in the module docstring).

    Parameters
    ----------
    speed_loop : {"pi", "eso", "none"}
        Speed controller; ``"none"`` takes ``iq*`` from the ``i_q_ref`` profile.
    eso : {"paper", "bandwidth"}
        ESO gains: the paper's ``b1 = 1200, b2 = 4000`` or ``b1 = 2 w0, b2 = w0^2``.
    eso_w0 : float
        Observer bandwidth [rad/s] of the ``"bandwidth"`` preset.
    alpha : float
        Speed-loop bandwidth [rad/s] for PI and ESO.
    speed_divider : int
        The speed loop runs every ``speed_divider`` control periods (shared by a batch).
    i_d_ref : float or "mtpa"
        The d-axis reference [A]: a constant (default 0), or ``"mtpa"``, maximum torque per
        ampere of ``iq*`` on the controller's model (:func:`mtpa_i_d`; 0 for a surface
        motor), recomputed at every speed-loop instant (also without a speed loop).
    i_q_limit : float or None
        Where the speed loop (PI or ESO) saturates ``iq*`` [A], and its anti-windup with
        it. ``None`` (the default): :func:`default_i_q_limit` of the controller's motor
        and period, the one-period ripple bound below ``i_max``, so that the
        speed loop never asks for a current the cost's limit removes (docs/conventions.md,
        "Reference limit"). ``i_max`` itself is the paper's setting. An ``iq*`` profile
        (``speed_loop="none"``) is taken as given.
    """

    speed_loop: str = "pi"
    eso: str = "paper"
    eso_w0: float = DEFAULT_ESO_W0
    alpha: float = DEFAULT_ALPHA
    speed_divider: int = field(default=_core.DEFAULT_SPEED_DIVIDER, metadata=SHARED_FIELD)
    i_d_ref: Any = 0.0
    i_q_limit: Optional[float] = None

    def __post_init__(self) -> None:
        if self.speed_loop not in SPEED_LOOPS:
            raise ParameterError(
                f"speed_loop = {self.speed_loop!r} is not allowed: expected one of {SPEED_LOOPS}"
            )
        if self.eso not in ESO_PRESETS:
            raise ParameterError(
                f"eso = {self.eso!r} is not allowed: expected one of {ESO_PRESETS}"
            )
        object.__setattr__(self, "alpha", check_positive("alpha", self.alpha))
        object.__setattr__(self, "eso_w0", check_positive("eso_w0", self.eso_w0))
        check_int("speed_divider", self.speed_divider, 1)
        if self.i_d_ref != "mtpa":
            if isinstance(self.i_d_ref, str):
                raise ParameterError(
                    f"i_d_ref = {self.i_d_ref!r} is not allowed: expected a finite number [A] "
                    'or "mtpa"'
                )
            object.__setattr__(self, "i_d_ref", check_finite("i_d_ref", self.i_d_ref))
        if self.i_q_limit is not None:
            object.__setattr__(self, "i_q_limit", check_positive("i_q_limit", self.i_q_limit))

    def limit(self, motor: Any, ts: float) -> float:
        """The ``iq*`` limit [A] in force for the controller's ``motor`` and period ``ts``."""
        if self.i_q_limit is not None:
            return self.i_q_limit
        return default_i_q_limit(motor, ts)

    def i_d_for(self, motor: Any, i_q_ref: float) -> float:
        """The d-axis reference for ``iq*`` on the controller's ``motor``."""
        if self.i_d_ref == "mtpa":
            return mtpa_i_d(motor, i_q_ref)
        return float(self.i_d_ref)

    def build(self, motor: Any, ts: float) -> Any:
        """A fresh speed controller (SpeedPi, Eso or None) tuned from ``motor`` for the
        control period ``ts``, saturated at :meth:`limit`: the one the Rust loop builds
        from this part."""
        ts_speed = self.speed_divider * ts
        motor = motor.replace(i_max=self.limit(motor, ts))
        if self.speed_loop == "pi":
            return _core.SpeedPi.from_bandwidth(motor, ts_speed, self.alpha)
        if self.speed_loop == "eso":
            if self.eso == "paper":
                return _core.Eso.paper(motor, ts_speed, self.alpha)
            return _core.Eso.from_bandwidth(motor, ts_speed, self.eso_w0, self.alpha)
        return None


@dataclass(frozen=True)
class PlantConfig:
    """The simulated motor and drive (spec §7).

    Parameters
    ----------
    motor : MotorParams
        The simulated plant (what the drive really is, not what the controller believes).
    held_speed : bool
        Impose the speed (a dynamometer): the plant keeps ``w_m0``, the load is ignored.
    substeps : int
        RK4 steps per period of the free-speed plant (1 to ``_core.MAX_SUBSTEPS``).
    w_m0, i_d0, i_q0, theta_e0 : float
        Initial plant state [rad/s, A, A, rad].
    dead_time : float
        Inverter dead time [s] per leg transition, ``0 <= dead_time < ts`` (default 0: an
        ideal inverter). A gate edge against the leg's current (rising with ``i_x > 0``,
        falling with ``i_x < 0``) completes ``dead_time`` late, the others at once; the
        plant integrates the pieces between the edges (docs/conventions.md, "Dead time";
        spec, "The edges plant"). The controller does not know it.
    """

    motor: Any = field(metadata=MOTOR_FIELD)
    held_speed: bool = field(default=False, metadata=SHARED_FIELD)
    substeps: int = field(default=_core.DEFAULT_SUBSTEPS, metadata=SHARED_FIELD)
    w_m0: float = 0.0
    i_d0: float = 0.0
    i_q0: float = 0.0
    theta_e0: float = 0.0
    dead_time: float = 0.0

    def __post_init__(self) -> None:
        check_motor("motor", self.motor)
        ok = isinstance(self.dead_time, (int, float)) and not isinstance(self.dead_time, bool)
        if not (ok and math.isfinite(self.dead_time) and self.dead_time >= 0.0):
            raise ParameterError(
                f"dead_time = {self.dead_time!r} is not allowed: expected a finite number "
                ">= 0 [s], below the period ts"
            )
        object.__setattr__(self, "dead_time", float(self.dead_time))
        if not isinstance(self.held_speed, (bool, np.bool_)):
            raise ParameterError(
                f"held_speed = {self.held_speed!r} is not allowed: expected True or False"
            )
        object.__setattr__(self, "held_speed", bool(self.held_speed))
        check_int("substeps", self.substeps, 1, _core.MAX_SUBSTEPS)
        for name in ("w_m0", "i_d0", "i_q0", "theta_e0"):
            object.__setattr__(self, name, check_finite(name, getattr(self, name)))


@dataclass(frozen=True)
class SensorConfig:
    """What the controller measures: the plant state through noisy, offset sensors.

    Parameters
    ----------
    current_noise_std, speed_noise_std, angle_noise_std : float
        Standard deviation of Gaussian noise on each phase current [A], the speed [rad/s]
        and the electrical angle [rad].
    current_offset : (float, float, float)
        Offset of the phase-a, b, c current sensors [A].
    seed : int
        Seed of the noise (a run's noise depends on nothing else).
    adc_bits : int
        Resolution of the current ADC [bits] (0, the default: no ADC). Each phase current,
        with its offset and noise, is rounded to the nearest code (mid-tread) and saturated
        at the codes ``-2^(bits-1) .. 2^(bits-1) - 1`` (spec, "The rig model").
    adc_full_scale : float or None
        The ADC's range ``+-adc_full_scale`` [A]; ``None``: twice the simulated motor's
        ``i_max``.
    encoder_counts : int
        Counts per mechanical revolution of an incremental encoder (0, the default: the
        angle and speed are read exactly, up to their noise); a multiple of the motor's
        pole pairs. The measured angle is the count's lower edge, the speed the count
        difference over the speed-loop period (:class:`pmsm_fcs.RigModel` for a bench).
    """

    current_noise_std: float = 0.0
    speed_noise_std: float = 0.0
    angle_noise_std: float = 0.0
    current_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    seed: int = 0
    adc_bits: int = 0
    adc_full_scale: Optional[float] = None
    encoder_counts: int = 0

    def __post_init__(self) -> None:
        for name in ("current_noise_std", "speed_noise_std", "angle_noise_std"):
            value = getattr(self, name)
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            if not (ok and math.isfinite(value) and value >= 0.0):
                raise ParameterError(f"{name} = {value!r} is not allowed: expected finite >= 0")
        try:
            offset = tuple(float(x) for x in self.current_offset)
        except (TypeError, ValueError):
            offset = ()
        if len(offset) != 3 or not all(map(math.isfinite, offset)):
            raise ParameterError(
                f"current_offset = {self.current_offset!r} is not allowed: expected three "
                "finite numbers (phases a, b, c)"
            )
        object.__setattr__(self, "current_offset", offset)
        check_int("seed", self.seed, 0)
        check_int("adc_bits", self.adc_bits, 0, 24)
        check_int("encoder_counts", self.encoder_counts, 0, 2**31)
        if self.adc_full_scale is not None:
            object.__setattr__(
                self, "adc_full_scale", check_positive("adc_full_scale", self.adc_full_scale)
            )

    @property
    def rig(self) -> bool:
        """Whether a rig measurement chain (ADC or encoder) is configured."""
        return self.adc_bits > 0 or self.encoder_counts > 0

    @property
    def noisy(self) -> bool:
        """Whether the measurement differs from the plant state (noise, offsets or a rig
        measurement chain)."""
        return (
            self.rig
            or self.current_noise_std > 0.0
            or self.speed_noise_std > 0.0
            or self.angle_noise_std > 0.0
            or any(x != 0.0 for x in self.current_offset)
        )

    def noise(self, n_periods: int) -> np.ndarray:
        """Scaled noise of ``n_periods`` periods, shape (n, 5): phase a, b, c, speed, angle.

        Five standard normals per period from ``numpy.random.default_rng(seed)``, in that
        order (the generator fills the array value by value, so a shorter run's noise is the
        start of a longer one's).
        """
        std = np.array([self.current_noise_std] * 3 + [self.speed_noise_std, self.angle_noise_std])
        z = np.random.default_rng(self.seed).standard_normal((n_periods, 5))
        with np.errstate(over="ignore", invalid="ignore"):
            out = z * std
        if not np.isfinite(out).all():
            col = int(np.flatnonzero(~np.isfinite(out).all(axis=0))[0])
            name = ("current_noise_std",) * 3 + ("speed_noise_std", "angle_noise_std")
            raise ParameterError(
                f"{name[col]} = {float(std[col])!r} is not allowed: the noise it scales "
                "overflows to infinity; expected a standard deviation a float can carry "
                "(well below 1e307)"
            )
        return out


@dataclass(frozen=True)
class Profiles:
    """References, load and duration of a run.

    Parameters
    ----------
    w_ref, t_load, i_q_ref
        Speed reference [rad/s], load torque [N m] and (for ``speed_loop="none"``) q-current
        reference [A]: a number, a :class:`~pmsm_fcs.simulation.Steps` or a function of t.
    t_end : float
        Simulated time [s]; ``K = round(t_end / ts)`` periods.
    """

    w_ref: Profile = field(default=0.0, metadata=PROFILE_FIELD)
    t_load: Profile = field(default=0.0, metadata=PROFILE_FIELD)
    i_q_ref: Profile = field(default=0.0, metadata=PROFILE_FIELD)
    t_end: float = 0.1

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.metadata.get("data") == "profile":
                check_profile(getattr(self, f.name), f.name)
        check_positive("t_end", self.t_end)


__all__ = [
    "DEFAULT_ALPHA",
    "DEFAULT_ESO_W0",
    "ESO_PRESETS",
    "SPEED_LOOPS",
    "ControllerSpec",
    "PlantConfig",
    "Profiles",
    "SensorConfig",
    "SpeedLoopConfig",
    "default_i_q_limit",
    "mtpa_i_d",
]
