"""motulator adapter: this project's controllers driving motulator's PMSM model.

motulator (Aalto Electric Drives; Python >= 3.12) simulates the drive in continuous time
with ``scipy.integrate.solve_ivp``. With ``pwm=False`` its converter holds each leg at the
"duty ratio" it is given for the whole sampling period, so the legs ``(a, b, c)`` of a
switching state (:func:`pmsm_fcs.switching.legs`) are exactly a state held over the period,
in alpha-beta like this project's plant; ``delay=1`` applies the output of sample instant
``k`` during ``[k+1, k+2)``, the one period of computation delay the controller compensates
(``delay=0``: at once, and :class:`MpcControl` then decides with ``immediate=True``).

motulator's names (docs/conventions.md): ``w_M`` is the mechanical speed, ``w_m = n_p w_M``
the electrical one, ``theta_m`` the electrical rotor angle; its space vectors use the same
amplitude-invariant scaling as this project, so no factor appears anywhere.

Example (examples/motulator_drive.py runs it and plots the result)::

    import pmsm_fcs as pf
    from pmsm_fcs.adapters import motulator as mt

    motor = pf.MotorParams.paper()
    ctrl = pf.Controller(motor, ts=30e-6, strategy="single")
    run = mt.simulate(motor, ctrl, t_end=0.05, w_m=104.72, i_q_ref=4.76)
    run["state"]    # u(k), the state applied during [k, k+1), like pf.run's Results.state
"""

from __future__ import annotations

import math
from typing import Any, Callable, Union

import numpy as np

from ..current_loop import CurrentLoop
from ..errors import ParameterError
from ..motors import to_motulator
from ..switching import legs

try:
    # motulator's public modules only: its ``__init__`` exports, never ``_``-modules.
    from motulator.common.control import ControlSystem as _ControlSystem
    from motulator.common.model import SolverCfg
    from motulator.common.utils import abc2complex
    from motulator.drive import model as _model
except ImportError as e:  # pragma: no cover - only where motulator is missing
    raise ImportError(
        "pmsm_fcs.adapters.motulator needs motulator (Python >= 3.12): "
        "pip install 'pmsm-fcs[motulator]'"
    ) from e

#: The motulator versions this adapter is tested with: ``>= 0.18, < 0.19`` (the extra
#: ``pmsm-fcs[motulator]`` pins the same range; CI installs and tests it).
SUPPORTED = ((0, 18), (0, 19))


def _version() -> tuple[int, ...]:
    from importlib.metadata import version

    text = version("motulator")
    return tuple(int(x) for x in text.split(".")[:2] if x.isdigit())


_found = _version()
if not (SUPPORTED[0] <= _found < SUPPORTED[1]):  # pragma: no cover - pinned by the extra
    raise ImportError(
        f"motulator {'.'.join(map(str, _found))} is not supported by "
        "pmsm_fcs.adapters.motulator: expected >= 0.18 and < 0.19 "
        "(pip install 'pmsm-fcs[motulator]')"
    )

Reference = Union[float, Callable[[float], float]]


def make_drive(motor: Any, *, w_m: Any = None, pwm: bool = False, delay: int = 1) -> Any:
    """motulator's ``Drive`` for ``motor``: PMSM, two-level converter at ``motor.vdc``.

    Parameters
    ----------
    motor : pmsm_fcs.MotorParams
        Machine parameters (:func:`pmsm_fcs.motors.to_motulator`), inertia and friction.
    w_m : float or callable, optional
        Mechanical speed [rad/s] imposed by motulator's ``ExternalRotorSpeed`` (a number or
        a function of t). Default None: a ``MechanicalSystem`` with ``J = motor.j`` and
        ``B_L = motor.b``, free to turn.
    pwm : bool
        motulator's carrier comparison; keep False to apply switching states as they are.
    delay : int
        Sampling periods from a decision to its application: 1 (default, what the
        controller compensates) or 0.
    """
    if delay not in (0, 1) or isinstance(delay, bool):
        raise ParameterError(f"delay = {delay!r} is not allowed: expected 0 or 1")
    if pwm:
        raise ParameterError(
            "pwm = True is not allowed: a finite-control-set controller gives switching "
            "states, which motulator applies as they are only with pwm=False"
        )
    machine = _model.SynchronousMachine(_model.SynchronousMachinePars(**to_motulator(motor)))
    if w_m is None:
        mechanics: Any = _model.MechanicalSystem(J=float(motor.j), B_L=float(motor.b))
    else:
        mechanics = _model.ExternalRotorSpeed()
        mechanics.set_external_rotor_speed(w_m)
    converter = _model.VoltageSourceConverter(u_dc=float(motor.vdc))
    return _model.Drive(machine, mechanics, converter, pwm=False, delay=delay)


def _value(ref: Reference, t: float) -> float:
    return float(ref(t)) if callable(ref) else float(ref)


class MpcControl(_ControlSystem):  # type: ignore[misc]
    """A motulator control system that runs a :class:`pmsm_fcs.CurrentLoop` each period.

    At each sampling instant it measures the phase currents (Clarke, then Park with the
    electrical angle ``n_p theta_M`` of motulator's position sensor), the mechanical speed,
    decides, and returns the decision's legs as the converter's duty ratios.

    Parameters
    ----------
    controller : pmsm_fcs.Controller
        Its ``ts`` is motulator's sampling period.
    i_d_ref, i_q_ref : float or callable
        Current references [A], numbers or functions of t.
    delay : int
        The ``delay`` of the drive model (1 or 0); 0 selects ``CurrentLoop(immediate=True)``.
    """

    def __init__(
        self, controller: Any, *, i_d_ref: Reference = 0.0, i_q_ref: Reference = 0.0, delay: int = 1
    ) -> None:
        super().__init__()
        if delay not in (0, 1) or isinstance(delay, bool):
            raise ParameterError(f"delay = {delay!r} is not allowed: expected 0 or 1")
        self.loop = CurrentLoop(controller, applied=0, immediate=delay == 0)
        self.ts = float(controller.ts)
        self.p = int(controller.motor.p)
        self.i_d_ref, self.i_q_ref = i_d_ref, i_q_ref
        self._log: dict[str, list[float]] = {
            k: [] for k in ("t", "i_d", "i_q", "theta_e", "w_m", "i_d_ref", "i_q_ref")
        }
        self._log_int: dict[str, list[int]] = {"state": [], "decision": []}

    def run_control_loop(self, mdl: Any) -> tuple[float, list[float]]:
        """One period: measure, decide, log, and hand motulator the legs."""
        t = self.t
        i_ab = abc2complex(mdl.machine.meas_currents())
        theta_e = self.p * mdl.mechanics.meas_position()
        w_m = float(mdl.mechanics.meas_speed())
        rot = i_ab * complex(math.cos(theta_e), -math.sin(theta_e))  # Park (spec §1)
        i_d_ref, i_q_ref = _value(self.i_d_ref, t), _value(self.i_q_ref, t)
        held = self.loop.applied
        d = self.loop.step(rot.real, rot.imag, theta_e, w_m=w_m, i_d_ref=i_d_ref, i_q_ref=i_q_ref)
        for key, v in zip(self._log, (t, rot.real, rot.imag, theta_e, w_m, i_d_ref, i_q_ref)):
            self._log[key].append(float(v))
        # u(k): with delay 1 motulator applies during [k, k+1) the decision of k-1.
        self._log_int["state"].append(held if not self.loop.immediate else d.state)
        self._log_int["decision"].append(d.state)
        self.t = t + self.ts
        return self.ts, [float(x) for x in legs(d.state)]

    def get_enable(self) -> bool:
        """The gates are always enabled."""
        return True

    def post_process(self) -> dict[str, np.ndarray]:  # type: ignore[override]
        """The per-period log as arrays: ``t, i_d, i_q, theta_e, w_m, i_d_ref, i_q_ref``
        (at the sample instants), ``state`` (u(k), applied during [k, k+1)) and
        ``decision`` (the state chosen at k)."""
        out = {k: np.array(v) for k, v in self._log.items()}
        out.update({k: np.array(v, dtype=np.int64) for k, v in self._log_int.items()})
        return out


def simulate(
    motor: Any,
    controller: Any,
    *,
    t_end: float,
    w_m: Any = None,
    i_d_ref: Reference = 0.0,
    i_q_ref: Reference = 0.0,
    delay: int = 1,
    rtol: float = 1e-10,
    atol: float = 1e-10,
) -> dict[str, np.ndarray]:
    """Close ``controller`` around motulator's model of ``motor`` for ``t_end`` seconds.

    Returns :meth:`MpcControl.post_process`'s arrays, one entry per period, from t = 0.
    ``rtol``/``atol`` are solve_ivp's (motulator's defaults, 1e-3/1e-6, move the currents by
    about 1e-4 A; the tight defaults here keep them within about 1e-9 A of an exact
    solution, enough to compare switching sequences period for period).
    """
    drive = make_drive(motor, w_m=w_m, delay=delay)
    ctrl = MpcControl(controller, i_d_ref=i_d_ref, i_q_ref=i_q_ref, delay=delay)
    sim = _model.Simulation(drive, ctrl, show_progress=False, cfg=SolverCfg(rtol=rtol, atol=atol))
    n = int(round(t_end / ctrl.ts))
    sim.simulate(t_stop=(n - 0.5) * ctrl.ts)
    res = ctrl.post_process()
    return {k: v[:n] for k, v in res.items()}


from .motulator_control import FcsFeedback, FcsReferences, FcsVectorController  # noqa: E402

__all__ = [
    "SUPPORTED",
    "FcsFeedback",
    "FcsReferences",
    "FcsVectorController",
    "MpcControl",
    "make_drive",
    "simulate",
]
