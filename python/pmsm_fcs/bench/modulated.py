"""What the bench's modulated family (``families.MODULATED``: ``foc``, ``deadbeat``,
``modulation_limit``) builds: the compiled :class:`~pmsm_fcs.ModulatedController`, timed on
the same recorded states as the FCS strategies, one ``step`` a period (``applied`` is not an
input: the controller keeps its own voltage), beside the pure-Python reference. A modulated
step evaluates no candidates: its rows count 0 evaluations."""

from __future__ import annotations

from typing import Any

from .. import _core, reference
from .spec import Spec


def controller(spec: Spec, ts: float) -> Any:
    """The compiled modulated controller on the paper's motor (SVPWM, default bandwidth)."""
    return _core.ModulatedController(_core.MotorParams.paper(), ts=ts, strategy=spec.strategy)


def reference_controller(spec: Spec, ts: float) -> Any:
    """Its bit-exact pure-Python reference."""
    return reference.ModulatedController(
        reference.MotorParams.paper(), ts=ts, strategy=spec.strategy
    )


def call(ctrl: Any):
    """``step`` with ``decide``'s seven arguments (the last, ``applied``, dropped)."""
    step = ctrl.step
    return lambda i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref, _applied: step(
        i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref
    )
