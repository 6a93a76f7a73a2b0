"""The modulated controllers and the modulators in plain Python, operation by operation as
``rust/core/src/modulated/`` and ``rust/core/src/modulator.rs`` compute them, so that the
duty cycles, voltages and integrators agree bit for bit (the sine and cosine are
:func:`sin_cos`, the exponential is the platform's ``exp`` on both sides).

References
----------
spec "Modulated current controllers" (the exact discrete model, ``foc``, ``deadbeat``,
``modulation_limit``) and "Modulators"; docs/conventions.md "Duty cycles and legs".
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple, Optional

from .. import _core
from ..errors import ParameterError
from .params import _non_negative, _one_of, _positive
from .sincos import sin_cos

MODULATED_STRATEGIES = tuple(_core.MODULATED_STRATEGIES)
MODULATORS = tuple(_core.MODULATORS)
VOLTAGE_LIMITS = tuple(_core.VOLTAGE_LIMITS)
DEFAULT_BANDWIDTH_RATIO = 0.05
_SQRT3_2 = 0.8660254037844386  # sqrt(3) / 2, correctly rounded


# -- complex numbers as (re, im), the core's written-out operations ----------------------
def _mul(a, b):
    return (a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0])


def _div(a, b):
    n = b[0] * b[0] + b[1] * b[1]
    return ((a[0] * b[0] + a[1] * b[1]) / n, (a[1] * b[0] - a[0] * b[1]) / n)


def _turn(x: float):
    s, c = sin_cos(x)
    return (c, s)


# -- modulators -------------------------------------------------------------------------
def _max3(u):
    m = u[0] if u[0] > u[1] else u[1]
    return m if m > u[2] else u[2]


def _min3(u):
    m = u[0] if u[0] < u[1] else u[1]
    return m if m < u[2] else u[2]


def phase_voltages(u_alpha: float, u_beta: float) -> tuple[float, float, float]:
    """Inverse Clarke transform (docs/conventions.md)."""
    half_a = 0.5 * u_alpha
    b = _SQRT3_2 * u_beta
    return (u_alpha, b - half_a, -half_a - b)


def _clamp01(d: float) -> float:
    return 0.0 if d < 0.0 else (1.0 if d > 1.0 else d)


def modulate(
    u_alpha: float, u_beta: float, vdc: float, modulator: str = "svpwm"
) -> tuple[float, float, float]:
    """Duty cycles ``(d_a, d_b, d_c)`` in [0, 1]; see the compiled ``modulate``."""
    u = phase_voltages(u_alpha, u_beta)
    if modulator == "svpwm":
        u_0 = -0.5 * (_max3(u) + _min3(u))
    elif modulator == "spwm":
        u_0 = 0.0
    else:
        hi, lo = _max3(u), _min3(u)
        u_0 = 0.5 * vdc - hi if abs(hi) >= abs(lo) else -0.5 * vdc - lo
    a, b, c = (_clamp01(0.5 + (x + u_0) / vdc) for x in u)
    return (a, b, c)


def limit_scale(u_ab, vdc: float, modulator: str, circle: bool) -> float:
    """The factor in (0, 1] that brings ``u_ab`` into the modulator's linear range."""
    if circle:
        radius = 0.5 * vdc if modulator == "spwm" else vdc / (2.0 * _SQRT3_2)
        reach = math.sqrt(u_ab[0] * u_ab[0] + u_ab[1] * u_ab[1]) / radius
    else:
        u = phase_voltages(u_ab[0], u_ab[1])
        if modulator == "spwm":
            reach = _max3(tuple(abs(x) for x in u)) / (0.5 * vdc)
        else:
            reach = (_max3(u) - _min3(u)) / vdc
    return 1.0 / reach if reach > 1.0 else 1.0


def edges(duty, ts: float):
    """Centre-aligned ``(on, off)`` instants of each leg within a period."""
    return tuple((0.5 * ts * (1.0 - d), 0.5 * ts * (1.0 + d)) for d in duty)


# -- the controller -----------------------------------------------------------------------
class ModulatedStep(NamedTuple):
    """What one step decides; see the compiled ``ModulatedStep``."""

    duty: tuple[float, float, float]
    u_dq: tuple[float, float]
    u_ab: tuple[float, float]
    limited: bool


def _option(name: str, value: Any, names) -> str:
    if not isinstance(value, str) or value not in names:
        raise ParameterError(f"{name} = {value!r} is not allowed: expected {_one_of(names)}")
    return value


class ModulatedController:
    """Modulated current controller in plain Python; see the compiled one."""

    def __init__(
        self,
        motor: Any,
        ts: float = 30e-6,
        strategy: str = "foc",
        modulator: str = "svpwm",
        current_bandwidth: Optional[float] = None,
        kp: Optional[float] = None,
        ki: Optional[float] = None,
        voltage_limit: str = "hexagon",
    ) -> None:
        self.strategy = _option("strategy", strategy, MODULATED_STRATEGIES)
        self.modulator = _option("modulator", modulator, MODULATORS)
        self.voltage_limit = _option("voltage_limit", voltage_limit, VOLTAGE_LIMITS)
        _positive("ts", ts)
        f_c = DEFAULT_BANDWIDTH_RATIO / ts if current_bandwidth is None else current_bandwidth
        _positive("current_bandwidth", f_c)
        if (kp is None) != (ki is None):
            missing = "ki" if ki is None else "kp"
            raise ParameterError(
                f"{missing} = None is not allowed: expected a number when "
                f"{'kp' if missing == 'ki' else 'ki'} is given"
            )
        self.motor, self.ts, self.current_bandwidth = motor, ts, f_c
        # The exact discrete model (rust/core/src/modulated/model.rs).
        self._l = 0.5 * (motor.ld + motor.lq)
        self._decay = math.exp(-(motor.rs * ts / self._l))
        self._g = (1.0 - self._decay) / motor.rs
        if kp is None:
            p = math.exp(-(2.0 * math.pi * f_c * ts))
            kp = motor.rs * (1.0 - p) / (1.0 - self._decay)
            ki = motor.rs * (1.0 - p) / ts
        else:
            _non_negative("kp", kp)
            _non_negative("ki", ki)
        self.gains = (kp, ki)
        self.reset()

    def reset(self) -> None:
        self.integral = (0.0, 0.0)
        self._applied_ab = (0.0, 0.0)
        self._predicted = None

    def _period(self, w_e: float):
        m = self.motor
        wt = w_e * self.ts
        r = _turn(-wt)
        phi = (self._decay * r[0], self._decay * r[1])
        h = _turn(-(0.5 * wt))
        gamma = (self._g * h[0], self._g * h[1])
        emf = _mul((0.0, -(w_e * m.psi_f)), (1.0 - phi[0], -phi[1]))
        return phi, gamma, _div(emf, (m.rs, w_e * self._l))

    @staticmethod
    def _voltage_for(period, i, target):
        phi, gamma, e = period
        a = _mul(phi, i)
        return _div((target[0] - a[0] - e[0], target[1] - a[1] - e[1]), gamma)

    def step(self, i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref) -> ModulatedStep:
        values = dict(i_d=i_d, i_q=i_q, theta_e=theta_e, w_e=w_e, i_d_ref=i_d_ref, i_q_ref=i_q_ref)
        for name, value in values.items():
            if not math.isfinite(value):
                raise ParameterError(f"{name} = {value!r} is not allowed: expected a finite number")
        period = self._period(w_e)
        phi, gamma, e = period
        wt = w_e * self.ts
        i_ref = (i_d_ref, i_q_ref)
        u_prev = _mul(self._applied_ab, _turn(-(theta_e + 0.5 * wt)))
        a, b = _mul(phi, (i_d, i_q)), _mul(gamma, u_prev)
        i_model = (a[0] + b[0] + e[0], a[1] + b[1] + e[1])
        # The last prediction's error, added to this one (the model's bias, e.g. PWM).
        last = (i_d, i_q) if self._predicted is None else self._predicted
        i_next = (i_model[0] + (i_d - last[0]), i_model[1] + (i_q - last[1]))
        error = (0.0, 0.0)
        if self.strategy == "foc":
            kp, integral = self.gains[0], self.integral
            error = (i_ref[0] - i_next[0], i_ref[1] - i_next[1])
            v = (kp * error[0] + integral[0], kp * error[1] + integral[1])
            target = (
                self._decay * i_next[0] + self._g * v[0],
                self._decay * i_next[1] + self._g * v[1],
            )
            u_c = self._voltage_for(period, i_next, target)
        elif self.strategy == "deadbeat":
            u_c = self._voltage_for(period, i_next, i_ref)
        else:
            u_c = self._voltage_for(period, i_ref, i_ref)
        u_ab = _mul(u_c, _turn(theta_e + 1.5 * wt))
        vdc = self.motor.vdc
        finite = all(math.isfinite(x) for x in (*u_ab, *u_c))
        circle = self.voltage_limit == "circle"
        scale = limit_scale(u_ab, vdc, self.modulator, circle) if finite else 0.0
        limited = scale < 1.0
        u_dq = u_c
        if not finite:
            u_ab, u_dq = (0.0, 0.0), (0.0, 0.0)
        elif limited:
            u_ab = (scale * u_ab[0], scale * u_ab[1])
            u_dq = (scale * u_c[0], scale * u_c[1])
        if self.strategy == "foc" and not limited:
            k = self.gains[1] * self.ts
            self.integral = (self.integral[0] + k * error[0], self.integral[1] + k * error[1])
        self._applied_ab = u_ab
        self._predicted = i_model
        duty = modulate(u_ab[0], u_ab[1], vdc, self.modulator)
        return ModulatedStep(duty, u_dq, u_ab, limited)
