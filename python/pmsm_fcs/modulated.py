"""The modulated current loop on the exact average model: a step response for the figure
of spec §12 ("Modulated current controllers"), at any pulse number.

The plant here is the surface PMSM solved in closed form over each period under the
period's alpha-beta voltage (the duty cycles' average; the PWM ripple is not modelled, the
multi-edge plant of :mod:`pmsm_fcs.simulation` does that), written in the stationary frame,
independently of the controller's dq model:
``i_s(t) = e^{-st} i_s0 + (1 - e^{-st}) u_s / R - j w psi_f / L e^{j th0} (e^{jwt} - e^{-st})
/ (s + jw)``, ``s = R / L``.
"""

from __future__ import annotations

import cmath
import math
from typing import Any, Optional

import numpy as np

from ._core import ModulatedController, MotorParams


def _period(motor: Any, i_dq: complex, theta: float, w: float, u_ab: complex, ts: float):
    s = motor.rs / motor.ld
    d = math.exp(-s * ts)
    rot = cmath.exp(1j * theta)
    emf = -1j * w * motor.psi_f / motor.ld * rot * (cmath.exp(1j * w * ts) - d) / (s + 1j * w)
    i_s = d * i_dq * rot + (1.0 - d) / motor.rs * u_ab + emf
    return i_s * cmath.exp(-1j * (theta + w * ts))


def step_response(
    motor: Optional[Any] = None,
    pulse_number: float = 5.0,
    rpm: float = 1000.0,
    bandwidth_ratio: float = 0.05,
    i_q_steps: tuple[float, float] = (2.0, 4.0),
    periods: int = 40,
    strategy: str = "foc",
    gains: Optional[tuple[float, float]] = None,
) -> dict[str, np.ndarray]:
    """A q-axis reference step of the modulated loop at ``f_sw / f_1 = pulse_number``.

    ``gains``: ``(kp, ki)`` given to the FOC controller in place of its discrete design's
    (e.g. :func:`continuous_gains`, the continuous-time PI tuned by bandwidth).

    The carrier period is ``ts = 1 / (pulse_number f_1)``; the loop settles at
    ``i_q_steps[0]`` for 200 periods, then the reference steps to ``i_q_steps[1]`` at
    ``k = 0``. Returns ``k``, ``i_d``, ``i_q`` (at the samples), ``i_q_ref``, ``u_d``,
    ``u_q`` (the applied mid-period voltage), ``limited``, ``ts`` and, for ``"foc"``, the
    design's ``expected`` response ``i* + p^(k-1) (i(1) - i*)`` from ``k = 1``.
    """
    motor = MotorParams.paper() if motor is None else motor
    w = rpm * 2.0 * math.pi / 60.0 * motor.p
    ts = 2.0 * math.pi / w / pulse_number
    f_c = bandwidth_ratio / ts
    kw = {} if gains is None else {"kp": gains[0], "ki": gains[1]}
    ctrl = ModulatedController(motor, ts=ts, strategy=strategy, current_bandwidth=f_c, **kw)
    i, theta, u_ab = 0j, 0.0, 0j
    rows = []
    for k in range(-200, periods):
        ref = i_q_steps[0] if k < 0 else i_q_steps[1]
        out = ctrl.step(i.real, i.imag, theta, w, 0.0, ref)
        rows.append((k, i.real, i.imag, ref, *out.u_dq, out.limited))
        i = _period(motor, i, theta, w, u_ab, ts)
        theta += w * ts
        u_ab = complex(*out.u_ab)
    a = np.array(rows[200:], dtype=np.float64)
    res = {
        "k": a[:, 0].astype(int),
        "i_d": a[:, 1],
        "i_q": a[:, 2],
        "i_q_ref": a[:, 3],
        "u_d": a[:, 4],
        "u_q": a[:, 5],
        "limited": a[:, 6].astype(bool),
        "ts": np.float64(ts),
    }
    if strategy == "foc" and gains is None:
        p = math.exp(-2.0 * math.pi * f_c * ts)
        n = np.maximum(res["k"] - 1, 0)
        target = i_q_steps[1]
        res["expected"] = np.where(
            res["k"] >= 1, target + p**n * (res["i_q"][1] - target), res["i_q"]
        )
    return res


def continuous_gains(motor: Any, f_c: float) -> tuple[float, float]:
    """``(kp, ki)`` of the continuous-time PI tuned by bandwidth: ``kp = w_c L``, ``ki =
    w_c R``, ``w_c = 2 pi f_c`` (the textbook rule the discrete design replaces)."""
    w_c = 2.0 * math.pi * f_c
    return w_c * motor.ld, w_c * motor.rs


def plot_step_response(path: str, pulse_number: float = 5.0) -> None:
    """The figure: ``i_q`` and ``i_d`` after the step for three bandwidths, deadbeat beside."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_q, ax_d) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for ratio in (0.05, 0.1, 0.2):
        r = step_response(pulse_number=pulse_number, bandwidth_ratio=ratio)
        f_c = ratio / float(r["ts"])
        ax_q.step(r["k"], r["i_q"], where="post", label=f"foc, f_c = {f_c:.1f} Hz")
        ax_q.plot(r["k"], r["expected"], "k:", lw=0.8)
        ax_d.step(r["k"], r["i_d"], where="post")
    r = step_response(pulse_number=pulse_number, strategy="deadbeat")
    ax_q.step(r["k"], r["i_q"], where="post", label="deadbeat")
    ax_d.step(r["k"], r["i_d"], where="post")
    ax_q.step(r["k"], r["i_q_ref"], "k--", where="post", lw=0.8, label="i_q*")
    ax_q.set_ylabel("i_q at the samples [A]")
    ax_d.set_ylabel("i_d [A] (rounding only)")
    ax_d.set_xlabel("period k after the step")
    ax_q.set_title(
        f"Modulated current loop at f_sw / f_1 = {pulse_number:g}: paper motor, 1000 rpm, "
        f"ts = {float(r['ts']) * 1e3:.2f} ms\nexact average plant; dotted: the design's "
        "first-order response",
        fontsize=9,
    )
    ax_q.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
