""":class:`VectorAgent`: one :class:`pmsm_fcs.Controller` acting on a gymnasium vector env
of GEM drives, all drives decided in one ``decide_batch`` call."""

from __future__ import annotations

import functools
from typing import Any, Optional

import numpy as np

from ...errors import ArrayShapeError, ParameterError
from ...switching import to_binary
from ..limits import ReferenceLimit
from .env import make_env
from .observe import Layout

try:
    import gymnasium as gym
except ImportError as e:  # pragma: no cover - GEM depends on gymnasium
    raise ImportError("pmsm_fcs.adapters.gem needs gymnasium (GEM installs it)") from e

#: GEM's binary action code of each of this project's states (spec §2 order).
BINARY = np.array([to_binary(s) for s in range(8)], dtype=np.int64)


def make_vec_env(motor: Any, ts: float = 30e-6, num_envs: int = 1, **options: Any) -> Any:
    """``num_envs`` of :func:`make_env`'s environments in a ``gymnasium.vector.SyncVectorEnv``
    (``options`` go to :func:`make_env`). GEM steps them one after another in Python."""
    if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
        raise ParameterError(f"num_envs = {num_envs!r} is not allowed: expected an integer >= 1")
    build = functools.partial(make_env, motor, ts, **options)
    return gym.vector.SyncVectorEnv([build] * num_envs)


def _per_drive(name: str, value: Any, n: int) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        return np.full(n, float(a))
    if a.shape != (n,):
        raise ArrayShapeError(
            f"{name} has shape {a.shape}, not allowed: expected a number or {n} (one per drive)"
        )
    return np.ascontiguousarray(a)


class VectorAgent:
    """One controller for every drive of a gymnasium vector env of GEM drives.

    Each :meth:`act` translates the batched observation (SI units, ``w_e = p omega``) and
    decides every drive in one :meth:`pmsm_fcs.Controller.decide_batch` call, with each
    drive's applied state. The drives must apply each action one period later (GEM's
    ``DeadTimeProcessor(steps=1)``, as :func:`make_vec_env` builds them), the timing the
    controller compensates.

    Parameters
    ----------
    controller : pmsm_fcs.Controller
    venv : gymnasium.vector.VectorEnv
        Of GEM PMSM environments with the states ``i_sd, i_sq, epsilon, omega``.

    Attributes
    ----------
    applied : numpy.ndarray of uint8
        Each drive's state during the coming period, in this project's numbering.
    """

    def __init__(self, controller: Any, venv: Any) -> None:
        if not hasattr(venv, "num_envs") or not hasattr(venv, "get_attr"):
            raise ParameterError(
                f"venv = {venv!r:.80} is not allowed: expected a gymnasium vector env of GEM "
                "drives (e.g. pmsm_fcs.adapters.gem.make_vec_env)"
            )
        self.n = int(venv.num_envs)
        system = venv.get_attr("physical_system")[0]
        generator = venv.get_attr("reference_generator")[0]
        self.layout = Layout(controller, system, generator)
        if not self.layout.delayed:
            raise ParameterError(
                "venv without GEM's DeadTimeProcessor(steps=1) is not allowed: VectorAgent "
                "decides for the next period (use make_vec_env, or Agent(immediate=True) per "
                "drive)"
            )
        mode = venv.metadata.get("autoreset_mode")
        self._same_step = getattr(mode, "value", mode) == "SameStep"
        self.venv = venv
        self.controller = controller
        self.limit = ReferenceLimit(controller.motor)
        self._p = float(controller.motor.p)
        self.applied = np.zeros(self.n, dtype=np.uint8)
        self._restart = np.zeros(self.n, dtype=bool)

    def reset(self, mask: Optional[Any] = None) -> None:
        """Forget the applied states (of the drives in ``mask``, default all): V0."""
        if mask is None:
            self.applied[:] = 0
        else:
            self.applied[np.asarray(mask, dtype=bool)] = 0
        self._restart[:] = False

    def act(
        self,
        obs: Any,
        done: Optional[Any] = None,
        *,
        i_d_ref: Optional[Any] = None,
        i_q_ref: Optional[Any] = None,
    ) -> np.ndarray:
        """GEM's actions (``4a + 2b + c``, one per drive) for the batched ``obs``.

        Parameters
        ----------
        obs : tuple (states, references)
            What the vector env's ``reset`` or ``step`` returned: arrays of shape
            ``(N, n_states)`` and ``(N, n_refs)``.
        done : array of N bools, optional
            ``terminated | truncated`` of the step that returned ``obs``: those drives
            restart from V0 (at once with ``SAME_STEP`` autoreset, after the next step with
            gymnasium's default ``NEXT_STEP``, which ignores that step's action).
        i_d_ref, i_q_ref : float or array of N, optional
            References [A]; default GEM's in ``obs`` (``i_d* = 0`` when it has none).
        """
        n = self.n
        state, ref = self.layout.split(obs, batch=n)
        if done is not None:
            done = np.asarray(done, dtype=bool)
            if done.shape != (n,):
                raise ArrayShapeError(
                    f"done has shape {done.shape}, not allowed: expected ({n},) bools"
                )
        self.applied[self._restart] = 0
        self._restart[:] = False
        if done is not None:
            if self._same_step:
                self.applied[done] = 0
            else:
                self._restart = done.copy()
        m = self.layout.measured(state)
        refs = []
        for name, given in (("i_sd", i_d_ref), ("i_sq", i_q_ref)):
            if given is None:
                given = self.layout.reference(name, ref)
            if given is None and name == "i_sq":
                raise ParameterError(
                    "i_q_ref = None is not allowed here: the observation carries no i_sq "
                    "reference, so pass i_q_ref [A]"
                )
            value = _per_drive(f"{name[0]}_{name[-1]}_ref", 0.0 if given is None else given, n)
            refs.append(self.limit(f"{name[0]}_{name[-1]}_ref", value))
        col = [np.ascontiguousarray(m[:, j]) for j in range(4)]
        states = self.controller.decide_batch(
            col[0], col[1], col[2], self._p * col[3], refs[0], refs[1], self.applied
        )
        self.applied = np.asarray(states, dtype=np.uint8)
        return BINARY[self.applied]


__all__ = ["BINARY", "VectorAgent", "make_vec_env"]
