"""Reading GEM observations: which state is where, the limits that normalise them, and
checks that turn a malformed observation into the project's error naming ``obs``."""

from __future__ import annotations

import math
from typing import Any, Optional

import numpy as np

from ...errors import ArrayShapeError, ArrayTypeError, ParameterError
from .env import has_dead_time

#: The states every PMSM agent reads: currents, electrical angle, mechanical speed.
MEASURED = ("i_sd", "i_sq", "epsilon", "omega")


class Layout:
    """Where the measured states and the references sit in a GEM environment's
    observation, and the limits that undo its normalisation.

    Built from one environment (a GEM env, or the first of a vector env's GEM envs) for
    a controller whose period and pole pairs must match it.
    """

    def __init__(self, controller: Any, system: Any, reference_generator: Any) -> None:
        names = list(system.state_names)
        for name in MEASURED:
            if name not in names:
                raise ParameterError(
                    f"env has no state {name!r} (its states: {names}): expected a GEM PMSM "
                    "environment such as Finite-CC-PMSM-v0"
                )
        tau = float(system.tau)
        if not math.isclose(tau, float(controller.ts), rel_tol=1e-9):
            raise ParameterError(
                f"controller.ts = {controller.ts!r} is not allowed with env tau = {tau!r}: "
                "expected the same control period"
            )
        p_env = int(system.electrical_motor.motor_parameter["p"])
        if p_env != int(controller.motor.p):
            raise ParameterError(
                f"controller.motor.p = {controller.motor.p} is not allowed with GEM's p = "
                f"{p_env}: the electrical speed w_e = p omega would be wrong"
            )
        self.names = names
        self.limits = np.asarray(system.limits, dtype=float)
        self.index = [names.index(n) for n in MEASURED]
        self.scale = self.limits[self.index]
        # The reference vector lists the referenced states in state order (its boolean
        # mask), each divided by that state's limit. The mask, not ``reference_names``:
        # GEM spells the names of constant sub-generators out letter by letter.
        mask = np.asarray(reference_generator.referenced_states, dtype=bool)
        self.refs = {
            names[j]: (k, float(self.limits[j])) for k, j in enumerate(np.flatnonzero(mask))
        }
        self.n_refs = int(mask.sum())
        self.delayed = has_dead_time(system)

    def split(
        self, obs: Any, batch: Optional[int] = None
    ) -> tuple[np.ndarray, Optional[np.ndarray]]:
        """``(state, reference)`` arrays of ``obs`` (the reference None when absent), each
        row of shape ``(n_states,)`` and ``(n_refs,)``, with ``batch`` rows if given."""
        if isinstance(obs, (tuple, list)) and len(obs) == 2:
            state, ref = obs
        elif isinstance(obs, (tuple, list)):
            raise ParameterError(
                f"obs = a {type(obs).__name__} of {len(obs)} items is not allowed: expected "
                "GEM's (state, reference) pair or the state array alone"
            )
        else:
            state, ref = obs, None
        lead = () if batch is None else (batch,)
        state = _floats("obs state", state, (*lead, len(self.names)))
        if ref is not None:
            ref = _floats("obs reference", ref, (*lead, self.n_refs))
        return state, ref

    def measured(self, state: np.ndarray) -> np.ndarray:
        """``i_d, i_q, theta_e, w_m`` [A, A, rad, rad/s] (the last axis) of normalised
        states."""
        return state[..., self.index] * self.scale

    def reference(self, name: str, ref: Optional[np.ndarray]) -> Optional[np.ndarray]:
        """The reference of state ``name`` in SI units, or None when ``obs`` has none."""
        if ref is None or name not in self.refs:
            return None
        k, scale = self.refs[name]
        return ref[..., k] * scale


def _floats(name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as a float array of ``shape``, or the project's error."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise ArrayTypeError(
            f"{name} = {value!r:.80} is not allowed: expected numbers ({e})"
        ) from None
    if a.shape != shape:
        raise ArrayShapeError(
            f"{name} has shape {a.shape}, not allowed: expected {shape} (the "
            "environment's states and references)"
        )
    # Non-finite values pass: the controller answers them with a fault decision (spec §5).
    return a


__all__ = ["MEASURED", "Layout"]
