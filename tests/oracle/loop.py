"""The oracle closed loop: the loop of ``rust/sim/src/closed_loop.rs`` in plain Python over
the oracle plant, used only by the tests (``tests/test_engine.py`` holds the Rust loop to
it). The same order at every period: measure, speed loop every ``speed_divider``
periods (saturated at the reference limit, ``id*`` from the d-axis rule), decide with
``u(k)``, log, integrate with ``u(k)``'s voltage held (with dead time, the legs that
switch from ``u(k-1)`` against their current keep their old level for ``dead_time``: two
pieces, as the edges plant of ``rust/sim/src/inverter.rs`` integrates them); a state that
turns non-finite stops the run with the Rust loop's error message.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Callable, Optional

import numpy as np

from pmsm_fcs import _core
from pmsm_fcs.errors import ParameterError
from pmsm_fcs.simulation import Results, SimConfig, check_shared, sample_profile

from .plant import Diverged, Plant

_NOISE_CHUNK = 4096
_REPORT_EVERY = 2048
_QUANTITIES = ("i_d", "i_q", "w_m", "theta_e")


def rust_repr(x: float) -> str:
    """``x`` as Rust's ``{:?}`` prints an f64 (Python's repr but ``1e300``, ``NaN``)."""
    x = float(x)
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    r = repr(x)
    if "e" in r:
        mantissa, exponent = r.split("e")
        return f"{mantissa}e{int(exponent)}"
    return r


def _diverged_run(k: int, new: np.ndarray, before: Any, applied: np.ndarray, t_load: np.ndarray,
                  w_ref: np.ndarray, i_q_ref: np.ndarray) -> ParameterError:  # fmt: skip
    """The Rust loop's error for the first drive whose state turned non-finite in period k."""
    f = rust_repr
    n = new.shape[1]
    b = next(b for b in range(n) if not np.isfinite(new[:, b]).all())
    q = next(i for i in range(4) if not math.isfinite(new[i, b]))
    x = [getattr(before, name)[b] for name in _QUANTITIES]
    prefix = f"drive {b}: " if n > 1 else ""
    return ParameterError(
        f"{prefix}t_load[{k}] = {f(t_load[b])}, w_ref[{k}] = {f(w_ref[b])} and iq* = "
        f"{f(i_q_ref[b])} with state {int(applied[b])} applied, from i_d = {f(x[0])}, i_q = "
        f"{f(x[1])}, w_m = {f(x[2])}, theta_e = {f(x[3])}, are not allowed: in period {k} "
        f"they drive the plant state to {_QUANTITIES[q]} = {f(new[q, b])}, far outside any "
        "physical drive (check the load, the references and the initial state); the run "
        "stops there"
    )


def run(config: SimConfig, progress: Optional[Callable[[int], None]] = None) -> Results:
    """The oracle's one closed-loop run of ``config``."""
    return run_batch([config], progress)[0]


def run_batch(
    configs: Sequence[SimConfig], progress: Optional[Callable[[int], None]] = None
) -> list[Results]:
    """The oracle's B drives at once; element b equals ``run(configs[b])`` as long as
    numpy's sin/cos round like the math module's (one drive steps in plain floats)."""

    configs = list(configs)
    if not configs or not all(isinstance(c, SimConfig) for c in configs):
        raise ParameterError(
            f"configs = {configs!r} is not allowed: expected a non-empty sequence of SimConfig"
        )
    first = configs[0]
    check_shared(configs)
    if len(configs) > 1 and any(c.dead_time > 0.0 for c in configs):
        # Drives with dead time step in pieces of their own: one at a time.
        return [run(c, progress) for c in configs]
    n_drives = len(configs)
    n_max = max(c.n_periods for c in configs)
    ts, div = first.ts, first.speed_divider
    ctrl = first.controller()
    p_ctrl = float(first.controller_motor.p)
    t = np.arange(n_max) * ts
    w_ref = np.stack([sample_profile(c.w_ref, t, "w_ref") for c in configs], axis=1)
    t_load = np.stack([sample_profile(c.t_load, t, "t_load") for c in configs], axis=1)
    iq_prof = np.stack([sample_profile(c.i_q_ref, t, "i_q_ref") for c in configs], axis=1)
    loops = [c.speed_controller() for c in configs]  # saturated at the reference limit
    ctrl_motor = first.controller_motor
    d_rules = [c.speed.i_d_ref for c in configs]
    dead = [c.dead_time / c.ts for c in configs]  # the dead time as a fraction of ts
    sensors = _Sensors(configs, n_max)

    motors = [c.motor for c in configs]
    plant = Plant(motors, batch=n_drives, substeps=first.substeps, held_speed=first.held_speed)
    plant.reset(
        i_d=np.array([c.i_d0 for c in configs]),
        i_q=np.array([c.i_q0 for c in configs]),
        w_m=np.array([c.w_m0 for c in configs]),
        theta_e=np.array([c.theta_e0 for c in configs]),
    )

    log = _Log(n_max, n_drives, ctrl.horizon)
    applied = np.zeros(n_drives, dtype=np.uint8)  # u(0) = V0
    previous = np.zeros(n_drives, dtype=np.uint8)  # u(-1) = V0
    table = plant._vdc_ab  # the oracle plant's voltages of the eight states, (B, 8, 2)
    i_d_ref = np.zeros(n_drives)
    i_q_ref = np.zeros(n_drives)
    reported = 0
    for k in range(n_max):
        x = plant.state
        # 1. Measure at t_k.
        m_id, m_iq, m_th, m_wm = sensors.measure(k, x.i_d, x.i_q, x.theta_e, x.w_m)
        # 2. Speed loop every `div` periods; references held in between.
        if k % div == 0:
            for b, loop in enumerate(loops):
                i_q_ref[b] = _speed_step(
                    loop, k, float(w_ref[k, b]), float(m_wm[b]), float(iq_prof[k, b])
                )
                i_d_ref[b] = _d_axis(d_rules[b], ctrl_motor, float(i_q_ref[b]))
        # 3. Decide with u(k), the state the inverter holds during [t_k, t_{k+1}).
        d = ctrl.decide_batch(
            m_id, m_iq, m_th, p_ctrl * m_wm, i_d_ref, i_q_ref, applied, details=True
        )
        # 4. Log the true state at t_k and the voltage applied over the period.
        pieces = [
            _pieces(
                table[b],
                int(applied[b]),
                int(previous[b]),
                dead[b] * ts,
                ts,
                x.i_d[b],
                x.i_q[b],
                x.theta_e[b],
            )  # fmt: skip
            for b in range(n_drives)
        ]
        u_ab = np.array([_average(p, ts) for p in pieces])
        log.record(k, x, applied, i_d_ref, i_q_ref, u_ab, d)
        # 5. Integrate over the period with that voltage held; the decision becomes u(k+1).
        before = plant.state.copy()
        try:
            if n_drives == 1 and len(pieces[0]) > 1:
                _step_pieces(plant, pieces[0], ts, float(t_load[k, 0]))
            elif n_drives == 1:  # the plant's plain-float path
                plant.step((float(u_ab[0, 0]), float(u_ab[0, 1])), ts, float(t_load[k, 0]))
            else:
                plant.step(u_ab, ts, t_load[k])
        except Diverged as exc:
            raise _diverged_run(k, exc.new, before, applied, t_load[k], w_ref[k], i_q_ref) from None
        previous = applied
        applied = d["state"]
        if progress is not None and (k + 1 - reported >= _REPORT_EVERY or k + 1 == n_max):
            progress(k + 1 - reported)
            reported = k + 1
    return [log.results(b, c, t, w_ref[:, b], t_load[:, b]) for b, c in enumerate(configs)]


def _d_axis(rule: Any, motor: Any, i_q: float) -> float:
    """``id*``: the constant, or MTPA on the controller's model, as the Rust loop computes
    it (``-2 a iq^2 / (psi_f + sqrt(psi_f^2 + 4 a^2 iq^2))``, ``a = Lq - Ld``)."""
    if rule != "mtpa":
        return float(rule)
    a = motor.lq - motor.ld
    psi = motor.psi_f
    return -2.0 * a * i_q * i_q / (psi + math.sqrt(psi * psi + 4.0 * a * a * i_q * i_q))


_LEGS = ((0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 1, 1), (0, 0, 1), (1, 0, 1), (1, 1, 1))
_H = math.sqrt(3.0) / 2.0


Pieces = list[tuple[tuple[float, float], float]]


def _pieces(table: np.ndarray, state: int, previous: int, t_d: float, ts: float,
            i_d: float, i_q: float, theta_e: float) -> Pieces:  # fmt: skip
    """The period's pieces ``(u_ab, tau)``: ``state``'s voltage for the whole period, or,
    when a leg rises with its current > 0 or falls with it < 0, the old level of those legs
    for ``t_d`` and then ``state``'s."""
    now = _LEGS[state]
    if t_d == 0.0:
        return [((float(table[state, 0]), float(table[state, 1])), ts)]
    c, s = math.cos(theta_e), math.sin(theta_e)
    i_al, i_be = i_d * c - i_q * s, i_d * s + i_q * c
    phases = (i_al, -0.5 * i_al + _H * i_be, -0.5 * i_al - _H * i_be)
    held = list(now)
    for x in range(3):
        before = _LEGS[previous][x]
        if (now[x] > before and phases[x] > 0.0) or (now[x] < before and phases[x] < 0.0):
            held[x] = before
    u = (float(table[state, 0]), float(table[state, 1]))
    if tuple(held) == now:
        return [(u, ts)]
    first = _LEGS.index(tuple(held))
    return [((float(table[first, 0]), float(table[first, 1])), t_d), (u, ts - t_d)]


def _average(pieces: Pieces, ts: float) -> tuple[float, float]:
    """The period-average alpha-beta voltage of the pieces (a single piece's own)."""
    if len(pieces) == 1:
        return pieces[0][0]
    s = [0.0, 0.0]
    for u, tau in pieces:
        s = [s[0] + u[0] * tau, s[1] + u[1] * tau]
    return (s[0] / ts, s[1] / ts)


def _step_pieces(plant: Plant, pieces: Pieces, ts: float, t_l: float) -> None:
    """The pieces one after another, each by RK4 in ``ceil(substeps tau / ts)`` steps (at
    least 1, at most ``substeps``) or exactly at held speed."""
    substeps = plant.substeps
    try:
        for u, tau in pieces:
            plant.substeps = min(substeps, max(1, math.ceil(substeps * tau / ts)))
            plant.step(u, tau, t_l)
    finally:
        plant.substeps = substeps


def _speed_step(loop: Any, k: int, w_ref: float, w_m: float, iq_profile: float) -> float:
    """One speed-loop instant: output with the current state, then update with it."""
    if loop is None:
        return iq_profile
    if isinstance(loop, _core.SpeedPi):
        i_q_ref = loop.output(w_ref, w_m)
        loop.update(w_ref, w_m, i_q_ref)
        return i_q_ref
    if k == 0:
        loop.reset(w_m, 0.0)
    i_q_ref = loop.output(w_ref)
    loop.update(w_m, i_q_ref)
    return i_q_ref


class _Sensors:
    """Measurement noise and offsets, one seeded generator per drive.

    Each drive draws five standard normals per period (phase a, b, c currents, speed,
    angle) from ``numpy.random.default_rng(seed)``, in chunks, so its noise depends on its
    own seed only, not on the batch it runs in.
    """

    def __init__(self, configs: Sequence[SimConfig], n_periods: int) -> None:
        self.noisy = np.array([c.noisy for c in configs])
        self.any = bool(self.noisy.any())
        if not self.any:
            return
        self.rngs = [np.random.default_rng(c.seed) for c in configs]
        self.std = np.array(
            [[c.current_noise_std] * 3 + [c.speed_noise_std, c.angle_noise_std] for c in configs]
        )
        self.offset = np.array([c.current_offset for c in configs])
        self.n_periods = n_periods
        self.chunk = np.zeros((0, len(configs), 5))
        self.start = 0

    def measure(self, k: int, i_d: Any, i_q: Any, theta_e: Any, w_m: Any) -> tuple[Any, ...]:
        if not self.any:
            return i_d, i_q, theta_e, w_m
        from pmsm_fcs.transforms import ab_to_dq, abc_to_ab, dq_to_abc

        if k - self.start >= len(self.chunk):
            n = min(_NOISE_CHUNK, self.n_periods - k)
            self.chunk = np.stack([g.standard_normal((n, 5)) for g in self.rngs], axis=1)
            self.start = k
        z = self.chunk[k - self.start] * self.std
        th = theta_e + z[:, 4]
        i_a, i_b, i_c = dq_to_abc(i_d, i_q, theta_e)
        i_al, i_be = abc_to_ab(
            i_a + self.offset[:, 0] + z[:, 0],
            i_b + self.offset[:, 1] + z[:, 1],
            i_c + self.offset[:, 2] + z[:, 2],
        )
        m_id, m_iq = ab_to_dq(i_al, i_be, th)
        keep = self.noisy
        return (
            np.ascontiguousarray(np.where(keep, m_id, i_d)),
            np.ascontiguousarray(np.where(keep, m_iq, i_q)),
            np.ascontiguousarray(np.where(keep, th, theta_e)),
            np.ascontiguousarray(np.where(keep, w_m + z[:, 3], w_m)),
        )


class _Log:
    """The per-period arrays of a batch run, shape (K, B); cut into Results per drive."""

    def __init__(self, n_periods: int, n_drives: int, horizon: int) -> None:
        shape = (n_periods, n_drives)
        self.i_d, self.i_q, self.w_m, self.theta_e, self.i_d_ref, self.i_q_ref = (
            np.empty(shape) for _ in "123456"
        )
        self.u_alpha, self.u_beta = np.empty(shape), np.empty(shape)
        self.state = np.empty(shape, dtype=np.uint8)
        self.evaluations = np.empty(shape + (horizon,), dtype=np.int64)  # per level
        self.limited = np.empty(shape, dtype=bool)
        self.fault = np.empty(shape, dtype=bool)

    def record(self, k: int, x: Any, applied: np.ndarray, i_d_ref: np.ndarray,
               i_q_ref: np.ndarray, u_ab: np.ndarray, d: dict) -> None:  # fmt: skip
        self.i_d[k], self.i_q[k], self.w_m[k], self.theta_e[k] = x.i_d, x.i_q, x.w_m, x.theta_e
        self.state[k], self.i_d_ref[k], self.i_q_ref[k] = applied, i_d_ref, i_q_ref
        self.u_alpha[k], self.u_beta[k] = u_ab[:, 0], u_ab[:, 1]
        self.evaluations[k], self.limited[k], self.fault[k] = (
            d["evaluations"],
            d["limited"],
            d["fault"],
        )

    def results(self, b: int, c: SimConfig, t: np.ndarray, w_ref: np.ndarray,
                t_load: np.ndarray) -> Results:  # fmt: skip
        from pmsm_fcs.transforms import dq_to_abc

        n = c.n_periods
        names = ("i_d", "i_q", "w_m", "theta_e", "i_d_ref", "i_q_ref", "state", "limited",
                 "fault", "u_alpha", "u_beta")  # fmt: skip
        col = {k: np.ascontiguousarray(getattr(self, k)[:n, b]) for k in names}
        i_a, i_b, i_c = dq_to_abc(col["i_d"], col["i_q"], col["theta_e"])
        m = c.motor  # eq. 3, from the logged currents
        t_e = 1.5 * m.p * (m.psi_f * col["i_q"] + (m.ld - m.lq) * col["i_d"] * col["i_q"])
        return Results(
            t=t[:n].copy(),
            i_a=np.asarray(i_a),
            i_b=np.asarray(i_b),
            i_c=np.asarray(i_c),
            T_e=t_e,
            T_L=t_load[:n].copy(),
            w_ref=w_ref[:n].copy(),
            evaluations=self.evaluations[:n, b].sum(axis=1),
            metadata=c.to_dict(),
            **col,
        )


__all__ = ["rust_repr", "run", "run_batch"]
