"""The measurements every strategy of the bench decides on: the controller inputs of one
closed-loop run (:func:`record_states`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import _core

#: The seven inputs of ``decide``, in its order: the columns of the recorded states.
STATE_FIELDS = ("i_d", "i_q", "theta_e", "w_e", "i_d_ref", "i_q_ref", "applied")


def record_states() -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The controller inputs of every period of one closed-loop run, and its description.

    Returns the seven arrays ``decide`` takes (``applied`` is ``u(k)``, the state the
    inverter holds during the period: the decision of ``k - 1``) and a JSON-able summary.
    """
    from ..simulation import SimConfig, Steps, rpm_to_rad_s, run

    motor = _core.MotorParams.paper()
    config = SimConfig(
        motor=motor,
        strategy="im",
        horizon=2,
        speed_loop="pi",
        w_ref=rpm_to_rad_s(1000.0),
        t_load=Steps(0.0, ((0.2, 5.0), (0.3, 0.0))),
        t_end=0.4,
        # The recorded states include decisions with iq* at the protection limit (the
        # hardest case for the limit test), as the benchmark has always timed them.
        i_q_limit=motor.i_max,
    )
    r = run(config)
    # Without measurement noise the controller saw the true state: these are its inputs.
    states = {
        "i_d": r.i_d,
        "i_q": r.i_q,
        "theta_e": r.theta_e,
        "w_e": motor.p * r.w_m,
        "i_d_ref": r.i_d_ref,
        "i_q_ref": r.i_q_ref,
    }
    states = {k: np.ascontiguousarray(v, dtype=np.float64) for k, v in states.items()}
    states["applied"] = np.ascontiguousarray(r.state, dtype=np.uint8)
    saturated = float(np.mean(np.abs(r.i_q_ref) >= motor.i_max))
    about = {
        "source": "pmsm_fcs.simulation.run",
        "scenario": "paper motor, IM-2 + PI speed loop, 0 -> 1000 rpm from rest, load "
        "0 -> 5 N m at 0.2 s -> 0 at 0.3 s, 0.4 s at ts = 30 us",
        "count": int(len(r.t)),
        "saturated_fraction": saturated,
    }
    return states, about
