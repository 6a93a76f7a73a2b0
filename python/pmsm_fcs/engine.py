"""The closed loop in Rust: :func:`pmsm_fcs.simulation.run` at compiled speed.

:func:`run_rust` takes the same :class:`~pmsm_fcs.simulation.SimConfig` as
:func:`~pmsm_fcs.simulation.run` and returns the same
:class:`~pmsm_fcs.simulation.Results`; :func:`run_rust_batch` is the twin of
:func:`~pmsm_fcs.simulation.run_batch` (the drives share the fields in
:data:`~pmsm_fcs.simulation.SHARED`) and runs the drives in parallel threads. The loop
itself (measure, speed loop every ``speed_divider`` periods, decide with ``u(k)``, log,
integrate with ``u(k)`` held, ``u(0) = V0``) is ``pmsm-fcs-sim`` (``rust/sim``), which calls
the Rust controller, PI and ESO directly and integrates the plant with the schemes of
:mod:`pmsm_fcs.plant` in the same operation order.

What stays in Python, so that both engines see the same numbers: the per-period
references and load (:func:`~pmsm_fcs.simulation.sample_profile`), the measurement noise
(drawn here from ``numpy.random.default_rng(seed)``, five standard normals per period in
the order phase a, b, c, speed, angle, as :mod:`pmsm_fcs.simulation` draws them), the
controller and speed-loop objects (``SimConfig.controller()`` and
``SimConfig.speed_controller()``). The phase currents are formed in Rust with the operations
of :func:`pmsm_fcs.transforms.dq_to_abc`, reusing the rotor angle's sin and cos of the period.

How close the engines are is measured in ``tests/test_engine.py``: the same switching
sequence over the whole test runs and currents, speed and angle equal to rounding (the
arithmetic is the same IEEE operations in the same order; sin and cos are the platform's
libm on both sides).

References
----------
Paper eq. 1-3 (plant), 4-9 (controller), 22-24 (ESO); SPEC 3, 6 and 7.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any, Callable, Optional

import numpy as np

from . import _core
from .errors import ParameterError
from .simulation import Results, SimConfig, check_shared, sample_profile

#: SimConfig fields the Rust engine reproduces. A field added to SimConfig later (a feature
#: not ported yet) is refused with a ParameterError unless it keeps its default.
PORTED = frozenset(
    {
        "motor", "controller_motor", "ts", "strategy", "horizon", "im_cost", "lambda_sw",
        "angle_offset", "speed_loop", "eso", "eso_w0", "alpha", "speed_divider", "w_ref",
        "t_load", "i_q_ref", "t_end", "current_noise_std", "speed_noise_std",
        "angle_noise_std", "current_offset", "seed", "held_speed", "w_m0", "i_d0", "i_q0",
        "theta_e0", "substeps", "label",
    }
)  # fmt: skip


def _check_ported(config: Any, index: Optional[int] = None) -> None:
    if not isinstance(config, SimConfig):
        where = "config" if index is None else f"configs[{index}]"
        raise ParameterError(f"{where} = {config!r} is not allowed: expected a SimConfig")
    for f in dataclasses.fields(config):
        if f.name in PORTED:
            continue
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:
            default = dataclasses.MISSING
        value = getattr(config, f.name)
        if default is dataclasses.MISSING or value != default:
            raise ParameterError(
                f"{f.name} = {value!r} is not allowed in the Rust engine: the feature is "
                f"not ported (expected the default {default!r}); use "
                "pmsm_fcs.simulation.run"
            )


def _noise(config: SimConfig, n_periods: int) -> np.ndarray:
    """Scaled measurement noise of one drive, shape (n_periods, 5): a, b, c, speed, angle.

    One ``standard_normal((n, 5))`` draw: the same stream that the Python loop draws in
    chunks, since numpy's generator fills arrays value by value.
    """
    std = np.array(
        [config.current_noise_std] * 3 + [config.speed_noise_std, config.angle_noise_std]
    )
    return np.random.default_rng(config.seed).standard_normal((n_periods, 5)) * std


def _results(config: SimConfig, t: np.ndarray, out: dict[str, np.ndarray], w_ref: np.ndarray,
             t_load: np.ndarray) -> Results:  # fmt: skip
    """Results of one drive from its rows of ``out``, cut to its own number of periods."""
    n = config.n_periods
    col = {name: np.ascontiguousarray(a[:n]) for name, a in out.items()}
    col["evaluations"] = col["evaluations"].astype(np.int64)
    return Results(
        t=t[:n].copy(),
        T_L=np.ascontiguousarray(t_load[:n]),
        w_ref=np.ascontiguousarray(w_ref[:n]),
        metadata=config.to_dict(),
        **col,
    )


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


def run_rust(config: SimConfig, progress: Optional[Callable[[int], None]] = None) -> Results:
    """Simulate one closed-loop run in Rust; the twin of :func:`pmsm_fcs.simulation.run`.

    Parameters
    ----------
    config : SimConfig
    progress : callable, optional
        Called once, at the end, with the number of periods simulated.

    Returns
    -------
    Results
        As :func:`pmsm_fcs.simulation.run` returns (the same fields, dtypes and metadata).

    Raises
    ------
    ParameterError
        For a configuration field the Rust engine does not reproduce (see :data:`PORTED`).
    """
    _check_ported(config)
    n = config.n_periods
    t = np.arange(n) * config.ts
    w_ref = sample_profile(config.w_ref, t, "w_ref")
    t_load = sample_profile(config.t_load, t, "t_load")
    i_q_ref = sample_profile(config.i_q_ref, t, "i_q_ref")
    out = _core.simulate_closed_loop(
        config.controller(),
        config.motor,
        config.speed_controller(),
        w_ref,
        t_load,
        i_q_ref,
        ts=config.ts,
        speed_divider=config.speed_divider,
        substeps=config.substeps,
        held_speed=config.held_speed,
        x0=(config.i_d0, config.i_q0, config.w_m0, config.theta_e0),
        noise=_noise(config, n) if config.noisy else None,
        current_offset=config.current_offset,
    )
    if progress is not None:
        progress(n)
    return _results(config, t, out, w_ref, t_load)


def run_rust_batch(
    configs: Sequence[SimConfig],
    progress: Optional[Callable[[int], None]] = None,
    threads: Optional[int] = None,
) -> list[Results]:
    """Simulate B drives in Rust, in parallel; the twin of :func:`~pmsm_fcs.simulation.run_batch`.

    Element b equals ``run_rust(configs[b])`` bit for bit, whatever ``threads``. The drives
    must share the fields in :data:`pmsm_fcs.simulation.SHARED`; runs go to the longest
    ``t_end`` and shorter ones are cut.

    Parameters
    ----------
    configs : sequence of SimConfig
    progress : callable, optional
        Called once, at the end, with the number of periods of the longest run.
    threads : int, optional
        Worker threads (default: the number of CPUs).

    Returns
    -------
    list of Results
    """
    configs = list(configs)
    if not configs:
        raise ParameterError("configs = [] is not allowed: expected a non-empty sequence")
    for i, c in enumerate(configs):
        _check_ported(c, i)
    first = configs[0]
    check_shared(configs)
    n_max = max(c.n_periods for c in configs)
    t = np.arange(n_max) * first.ts
    w_ref, t_load, i_q_ref = (
        _sample_rows(configs, name, t) for name in ("w_ref", "t_load", "i_q_ref")
    )
    noisy = np.array([c.noisy for c in configs])
    noise = None
    if noisy.any():
        noise = np.zeros((len(configs), n_max, 5))
        for b, c in enumerate(configs):
            if c.noisy:
                noise[b] = _noise(c, n_max)
    out = _core.simulate_closed_loop_batch(
        first.controller(),
        [c.motor for c in configs],
        [c.speed_controller() for c in configs],
        w_ref,
        t_load,
        i_q_ref,
        ts=first.ts,
        speed_divider=first.speed_divider,
        substeps=first.substeps,
        held_speed=first.held_speed,
        x0=np.array([[c.i_d0, c.i_q0, c.w_m0, c.theta_e0] for c in configs]),
        noise=noise,
        noisy=noisy,
        current_offset=np.array([c.current_offset for c in configs]),
        threads=threads,
    )
    if progress is not None:
        progress(n_max)
    return [
        _results(c, t, {name: a[b] for name, a in out.items()}, w_ref[b], t_load[b])
        for b, c in enumerate(configs)
    ]


__all__ = ["PORTED", "run_rust", "run_rust_batch"]
