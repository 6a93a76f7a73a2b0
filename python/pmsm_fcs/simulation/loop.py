"""The closed loop: :func:`run` one drive, :func:`run_batch` B drives, in Rust.

The loop is ``pmsm-fcs-sim`` (``rust/sim``), called through
``pmsm_fcs._core.simulate_closed_loop`` with the configuration's typed parts. At every
sample instant ``t_k = k ts`` (k = 0 .. K-1), in this order:

1. **Measure** the plant's ``i_d, i_q, w_m, theta_e`` at ``t_k``. Without noise or offsets
   the measurement is the plant state itself. With them, the phase currents are formed from
   the true dq currents (inverse Park/Clarke, true angle), each phase gets its sensor
   offset and seeded Gaussian noise, and the measured angle (true angle plus noise) takes
   them back to dq; the speed gets its own noise.
2. **Speed loop**, when ``k % speed_divider == 0``: ``iq* = loop.output(...)`` then
   ``loop.update(...)`` with that ``iq*``, saturated at the reference limit ``i_q_limit``
   (by default the one-period ripple bound below ``i_max``); ``id*`` from ``i_d_ref`` (a
   constant, or MTPA of ``iq*`` on the controller's model). Both references are held
   until the next speed-loop instant. The speed loop runs on the measured speed at
   ``t_k`` with the reference ``w*(t_k)``.
3. **Decide**: ``ctrl.decide(i_d, i_q, theta_e, p w_m, id*, iq*, u(k))`` where ``u(k)`` is
   the state the inverter holds during ``[t_k, t_{k+1})``: the decision made at ``k-1``
   (``u(0)`` is V0). The new decision becomes ``u(k+1)``: one period of computation delay.
4. **Log** the true state at ``t_k``, ``u(k)``, the references and the decision's
   evaluation count and flags.
5. **Integrate** the plant over ``[t_k, t_{k+1})`` with the gates of ``u(k)`` and the
   load ``T_L(t_k)`` held: the pole voltages piece by piece between the leg edges, dead
   time delaying the edges of the legs that switch against their current (when
   ``dead_time > 0``; spec, "The edges plant"), and log the alpha-beta voltage averaged
   over the period (``u(k)``'s plus the dead-time error) and its leg edges. A state that
   is no longer finite stops the run with a :class:`~pmsm_fcs.ParameterError` naming the
   period, the quantity and the inputs.

The d-axis reference, the limit and the dead time: docs/conventions.md, "The simulated
drive".

So ``state[k]`` in the results is the state applied during ``[t_k, t_{k+1})`` and equals
the decision made at ``k-1``; ``evaluations[k]``, ``limited[k]`` and ``fault[k]`` describe
the decision made at ``k`` (applied from ``k+1``).

What stays in Python: the per-period references and load (:func:`sample_profile`, since a
profile may be any function of time) and the seeded measurement noise
(:meth:`SensorConfig.noise`). Both are pure functions of the configuration, so the same
configuration gives bit-identical results.

References
----------
Paper eq. 1-3 (plant), 4-9 (controller), 22-24 (ESO); spec §3, §6 and §7.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Callable, Optional

import numpy as np

from .. import _core
from ..errors import ParameterError
from .config import SimConfig, check_shared
from .profiles import sample_profile
from .results import Results


def _sample_rows(configs: list[SimConfig], name: str, t: np.ndarray) -> np.ndarray:
    """Profile ``name`` of every config at ``t``, shape (B, K); a profile object shared by
    several configs (the usual sweep) is sampled once."""
    seen: dict[int, np.ndarray] = {}
    rows = []
    for c in configs:
        profile = getattr(c, name)
        if id(profile) not in seen:
            seen[id(profile)] = sample_profile(profile, t, name)
        rows.append(seen[id(profile)])
    return np.stack(rows)


def _results(config: SimConfig, t: np.ndarray, out: dict[str, np.ndarray], w_ref: np.ndarray,
             t_load: np.ndarray) -> Results:  # fmt: skip
    """Results of one drive from its rows of ``out``, cut to its own number of periods."""
    n = config.n_periods
    col = {name: np.ascontiguousarray(a[:n]) for name, a in out.items()}
    col["evaluations"] = col["evaluations"].astype(np.int64)
    if "d_a" in col:
        col["duty"] = np.stack([col.pop(f"d_{x}") for x in "abc"], axis=1)
    return Results(
        t=t[:n].copy(),
        T_L=np.ascontiguousarray(t_load[:n]),
        w_ref=np.ascontiguousarray(w_ref[:n]),
        metadata=config.to_dict(),
        **col,
    )


def run(config: SimConfig, progress: Optional[Callable[[int], None]] = None) -> Results:
    """Simulate one closed-loop run (see the module docstring for the loop).

    Parameters
    ----------
    config : SimConfig
    progress : callable, optional
        Called now and then with the number of periods simulated since the last call.

    Raises
    ------
    ParameterError
        For a configuration that cannot be simulated, and when the drive diverges.
    """
    if not isinstance(config, SimConfig):
        raise ParameterError(f"config = {config!r} is not allowed: expected a SimConfig")
    return run_batch([config], progress)[0]


def run_batch(
    configs: Sequence[SimConfig],
    progress: Optional[Callable[[int], None]] = None,
    threads: Optional[int] = None,
) -> list[Results]:
    """Simulate B drives at once, in parallel threads; element b equals ``run(configs[b])``
    bit for bit, whatever ``threads``.

    The drives must share the fields in :data:`SHARED` (one controller, one integrator
    kind); everything else (plant parameters, speed loop and its tuning, references, load,
    noise, initial state, ``t_end``) may differ. Runs go to the longest ``t_end``; shorter
    ones are cut.

    Parameters
    ----------
    configs : sequence of SimConfig
    progress : callable, optional
        Called now and then with the number of periods (of the longest run) simulated
        since the last call.
    threads : int, optional
        Worker threads (default: the number of CPUs).
    """
    configs = list(configs)
    if not configs:
        raise ParameterError("configs = [] is not allowed: expected a non-empty sequence")
    for i, c in enumerate(configs):
        if not isinstance(c, SimConfig):
            raise ParameterError(f"configs[{i}] = {c!r} is not allowed: expected a SimConfig")
    first = configs[0]
    check_shared(configs)
    n_max = max(c.n_periods for c in configs)
    t = np.arange(n_max) * first.ts
    w_ref, t_load, i_q_ref = (
        _sample_rows(configs, name, t) for name in ("w_ref", "t_load", "i_q_ref")
    )
    noise = None
    if any(c.noisy for c in configs):
        noise = np.zeros((len(configs), n_max, 5))
        for b, c in enumerate(configs):
            if c.noisy:
                noise[b] = c.sensors.noise(n_max)
    out = _core.simulate_closed_loop(
        first.controller(),
        [c.drive for c in configs],
        [c.speed for c in configs],
        [c.sensors for c in configs],
        w_ref,
        t_load,
        i_q_ref,
        noise=noise,
        progress=progress,
        threads=threads,
    )
    return [
        _results(c, t, {name: a[b] for name, a in out.items()}, w_ref[b], t_load[b])
        for b, c in enumerate(configs)
    ]


#: The names of the time when the closed loop existed twice; the same functions.
run_rust = run
run_rust_batch = run_batch

__all__ = ["run", "run_batch", "run_rust", "run_rust_batch"]
