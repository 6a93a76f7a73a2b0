""":class:`Agent`: a :class:`pmsm_fcs.Controller` acting in one GEM PMSM environment."""

from __future__ import annotations

from typing import Any, Optional

from ...current_loop import CurrentLoop
from ...errors import ParameterError
from ...switching import to_binary
from ..limits import ReferenceLimit
from .observe import Layout


def _reference(given: Optional[float], from_obs: Any, name: str, layout: Layout) -> float:
    """A current reference [A]: given, else GEM's in the observation, else 0 for i_d."""
    if given is not None:
        return float(given)
    if from_obs is not None:
        return float(from_obs)
    if name == "i_sd":
        return 0.0  # a q-only reference generator: i_d* = 0
    raise ParameterError(
        "i_q_ref = None is not allowed here: the observation carries no i_sq reference "
        f"(its references: {sorted(layout.refs) or 'none'}), so pass i_q_ref [A]"
    )


class Agent:
    """A :class:`pmsm_fcs.Controller` acting in a GEM finite-control-set PMSM environment.

    Parameters
    ----------
    controller : pmsm_fcs.Controller
        Its ``ts`` should equal the environment's ``tau`` (checked) and its motor's pole
        pairs GEM's ``p`` (checked: the speed conversion depends on it).
    env : gymnasium.Env
        A GEM environment with the states ``i_sd, i_sq, epsilon, omega`` and ``Discrete(8)``
        B6-bridge actions, e.g. from :func:`make_env`.
    immediate : bool, optional
        Force the timing: True when GEM applies actions at once. Default: detected (a
        one-step ``DeadTimeProcessor`` means delayed, none means immediate).

    Attributes
    ----------
    loop : pmsm_fcs.CurrentLoop
        The current loop; ``loop.applied`` is the last decision in this project's numbering.
    last_decision : Decision or None
        The last decision made by :meth:`act`.
    """

    def __init__(self, controller: Any, env: Any, *, immediate: Optional[bool] = None) -> None:
        base = env.unwrapped
        self.layout = Layout(controller, base.physical_system, base.reference_generator)
        if immediate is None:
            immediate = not self.layout.delayed
        self.env = env
        self.controller = controller
        self.loop = CurrentLoop(controller, applied=0, immediate=immediate)
        self.limit = ReferenceLimit(controller.motor)
        self.last_decision: Any = None

    @property
    def immediate(self) -> bool:
        """Whether the environment applies each action at once (no computation delay)."""
        return self.loop.immediate

    def reset(self) -> None:
        """Forget the applied state: V0, which GEM's bridge and dead-time wrapper start in."""
        self.loop.reset(0)
        self.last_decision = None

    def act(
        self, obs: Any, i_d_ref: Optional[float] = None, i_q_ref: Optional[float] = None
    ) -> int:
        """GEM's action (``4a + 2b + c``) for observation ``obs`` at sample instant k.

        Parameters
        ----------
        obs : tuple (state, reference) or array
            What GEM's ``reset`` or ``step`` returned (normalised by the limits).
        i_d_ref, i_q_ref : float, optional
            References [A]; each defaults to GEM's reference in ``obs``.

        Raises
        ------
        ArrayShapeError, ArrayTypeError, ParameterError
            ``obs`` is not GEM's ``(state, reference)`` of this environment's sizes, holds
            something other than numbers, or carries no ``i_sq`` reference when
            ``i_q_ref`` is None.

        Warns
        -----
        ReferenceLimitWarning
            Once per reference, when it exceeds the controller's ``i_max`` (it is
            saturated there).
        """
        state, ref = self.layout.split(obs)
        i_d, i_q, theta_e, w_m = self.layout.measured(state).tolist()
        i_d_ref = _reference(i_d_ref, self.layout.reference("i_sd", ref), "i_sd", self.layout)
        i_q_ref = _reference(i_q_ref, self.layout.reference("i_sq", ref), "i_sq", self.layout)
        i_d_ref, i_q_ref = self.limit("i_d_ref", i_d_ref), self.limit("i_q_ref", i_q_ref)
        d = self.loop.step(i_d, i_q, theta_e, w_m=w_m, i_d_ref=i_d_ref, i_q_ref=i_q_ref)
        self.last_decision = d
        return to_binary(d.state)


__all__ = ["Agent"]
