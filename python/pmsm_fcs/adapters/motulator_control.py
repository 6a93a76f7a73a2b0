"""This project's current controller as a motulator *vector controller*: the inner
controller that motulator's ``VectorControlSystem`` runs, as its examples run
``CurrentVectorController``, so motulator's speed controller, references, simulation and
plotting (``motulator.drive.utils.plot``) all work on it.

Each sampling period motulator's control system measures (``theta_M``, ``w_M``, the phase
currents), asks :meth:`FcsVectorController.get_feedback` for the feedback and
:meth:`FcsVectorController.compute_output` for the references, and modulates the voltage
reference ``u_s``. Here ``u_s`` is the voltage of the chosen switching state in rotor
coordinates, and the angle advance is 0 (``k_comp = 0``: the controller compensates the
delay itself), so motulator's space-vector PWM turns it back into the state's legs
(duty ratios 0 or 1; 1/2 on every leg for a zero vector, the same voltage), which the
drive model with ``pwm=False, delay=1`` (:func:`pmsm_fcs.adapters.motulator.make_drive`)
holds during the next period.

Only motulator's public API is used (its ``__init__`` exports); its feedback and
reference records are duck-typed by the dataclasses below, which carry the fields its
control system sets and its plots read.
"""

from __future__ import annotations

import cmath
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Optional

from ..current_loop import CurrentLoop
from ..switching import legs
from .limits import ReferenceLimit
from .torque import current_for_torque

try:
    from motulator.common.utils import abc2complex
except ImportError as e:  # pragma: no cover - only where motulator is missing
    raise ImportError("pmsm_fcs.adapters.motulator_control needs motulator") from e


@dataclass
class FcsFeedback:
    """Feedback of one sampling instant, in rotor (dq) coordinates."""

    i_s: complex = 0j  # measured current, i_d + j i_q [A]
    u_s: complex = 0j  # realized voltage for the control laws (set by motulator) [V]
    u_s_zoh: complex = 0j  # realized voltage of the ongoing period [V]
    u_dc: float = 0.0  # DC-bus voltage (set by motulator) [V]
    w_M: float = 0.0  # measured mechanical speed [rad/s]
    w_c: float = 0.0  # speed of the coordinates: electrical, n_p w_M [rad/s]
    theta_c: float = 0.0  # angle of the coordinates: electrical, n_p theta_M [rad]
    tau_M: float = 0.0  # torque of the measured current (eq. 3, controller's model) [N m]


@dataclass
class FcsReferences:
    """References of one sampling instant (motulator's field names) and the decision."""

    T_s: float = 0.0  # sampling period [s]
    tau_M: float = 0.0  # torque reference [N m]
    psi_s: float = 0.0  # not used
    i_s: complex = 0j  # current reference, i_d* + j i_q* [A]
    u_s: complex = 0j  # the chosen state's voltage in rotor coordinates [V]
    u_s_lim: complex = 0j  # set by motulator
    w_M: Optional[float] = None  # speed reference (set by motulator)
    d_abc: Sequence[float] = (0.0, 0.0, 0.0)  # duty ratios (set by motulator)
    enabled: bool = True  # set by motulator
    state: int = 0  # the decision, applied during the next period (spec §2 numbering)


class FcsVectorController:
    """A :class:`pmsm_fcs.Controller` as the vector controller of motulator's
    ``VectorControlSystem``: torque reference in, switching state out.

    Parameters
    ----------
    controller : pmsm_fcs.Controller
        Its ``ts`` is the sampling period.
    i_d_ref : float, optional
        A constant d-axis reference [A]; default MTPA of the torque reference on the
        controller's model (0 for a non-salient motor), ``i_q*`` from eq. 3.

    The current references are saturated at the controller's ``i_max`` with a
    :class:`pmsm_fcs.adapters.limits.ReferenceLimitWarning`.
    """

    #: motulator's protocol: a sensored controller, no angle advance by the modulator.
    sensorless = False
    k_comp = 0.0

    def __init__(self, controller: Any, *, i_d_ref: Optional[float] = None) -> None:
        self.controller = controller
        self.loop = CurrentLoop(controller)
        self.motor = controller.motor
        self.T_s = float(controller.ts)
        self.n_p = int(self.motor.p)
        self.i_d_ref = i_d_ref
        self.limit = ReferenceLimit(self.motor)

    def get_feedback(
        self,
        u_s_ab: Optional[complex],
        i_s_ab: complex,
        w_M_meas: Optional[float],
        theta_M_meas: Optional[float],
    ) -> FcsFeedback:
        """The feedback in rotor coordinates from motulator's measurements."""
        theta_c = self.n_p * float(theta_M_meas or 0.0)
        w_M = float(w_M_meas or 0.0)
        rot = cmath.exp(-1j * theta_c)  # Park (spec §1)
        i_s = i_s_ab * rot
        m = self.motor
        tau = 1.5 * m.p * (m.psi_f * i_s.imag + (m.ld - m.lq) * i_s.real * i_s.imag)
        return FcsFeedback(
            i_s=i_s,
            u_s_zoh=0j if u_s_ab is None else u_s_ab * rot,
            w_M=w_M,
            w_c=self.n_p * w_M,
            theta_c=theta_c,
            tau_M=tau,
        )

    def compute_output(self, tau_M_ref: float, fbk: FcsFeedback) -> FcsReferences:
        """Decide the state for the next period from the torque reference."""
        i_d, i_q = current_for_torque(self.motor, float(tau_M_ref))
        if self.i_d_ref is not None:
            i_d = float(self.i_d_ref)
        i_d, i_q = self.limit("i_d_ref", i_d), self.limit("i_q_ref", i_q)
        i = fbk.i_s
        d = self.loop.step(i.real, i.imag, fbk.theta_c, w_e=fbk.w_c, i_d_ref=i_d, i_q_ref=i_q)
        u_ab = abc2complex(legs(d.state)) * fbk.u_dc
        return FcsReferences(
            T_s=self.T_s,
            tau_M=float(tau_M_ref),
            i_s=complex(i_d, i_q),
            u_s=u_ab * cmath.exp(-1j * fbk.theta_c),
            state=int(d.state),
        )

    def update(self, ref: FcsReferences, fbk: FcsFeedback) -> None:
        """Nothing to update: the current loop already holds the decision."""

    def post_process(self, ts: Any) -> None:
        """Nothing to post-process: the records are in rotor coordinates already."""


__all__ = ["FcsFeedback", "FcsReferences", "FcsVectorController"]
