"""The FOC current loop's step response at the regime map's lowest pulse number
(issue 19 item 1): the discrete-time design against a continuous-time PI tuned by
bandwidth (``kp = w_c L``, ``ki = w_c R``), on the exact average plant of
:mod:`pmsm_fcs.modulated`."""

from __future__ import annotations

from typing import Any

from ..._core import MotorParams
from ...modulated import continuous_gains, step_response
from ._common import _save, _subplots

#: The pulse number of the figure (the regime map's lowest) and the bandwidths shown, as
#: fractions of the carrier frequency (0.05: the map's; 0.2: a fast loop).
PULSE_NUMBER = 5.0
RATIOS = (0.05, 0.2)


def step_data(pulse_number: float = PULSE_NUMBER) -> list[dict[str, Any]]:
    """One response per (design, bandwidth ratio): label, ``f_c``, gains and the arrays."""
    motor = MotorParams.paper()
    out = []
    for ratio in RATIOS:
        disc = step_response(motor, pulse_number, bandwidth_ratio=ratio, periods=30)
        f_c = ratio / float(disc["ts"])
        kp, ki = continuous_gains(motor, f_c)
        cont = step_response(motor, pulse_number, bandwidth_ratio=ratio, periods=30, gains=(kp, ki))
        out.append({"design": "discrete", "ratio": ratio, "f_c": f_c, "r": disc})
        out.append({"design": "continuous", "ratio": ratio, "f_c": f_c, "r": cont,
                    "kp": kp, "ki": ki})  # fmt: skip
    return out


def step_figure(path: Any, pulse_number: float = PULSE_NUMBER) -> list[str]:
    """i_q and i_d after a 2 -> 4 A q-axis step at ``pulse_number``, both designs."""
    data = step_data(pulse_number)
    fig, (ax_q, ax_d) = _subplots((8, 6), 2, 1, sharex=True)
    for d in data:
        r = d["r"]
        name = (
            f"discrete design, f_c = {d['f_c']:.1f} Hz"
            if d["design"] == "discrete"
            else f"continuous PI kp = w_c L = {d['kp']:.2f}, ki = w_c R = {d['ki']:.0f}"
        )
        style = {"color": f"C{RATIOS.index(d['ratio'])}",
                 "ls": "-" if d["design"] == "discrete" else "--"}  # fmt: skip
        ax_q.step(r["k"], r["i_q"], where="post", label=name, **style)
        ax_d.step(r["k"], r["i_d"], where="post", **style)
    ax_q.step(data[0]["r"]["k"], data[0]["r"]["i_q_ref"], "k:", where="post", lw=0.8,
              label="i_q*")  # fmt: skip
    ax_q.set_ylabel("i_q at the samples [A]")
    ax_d.set_ylabel("i_d at the samples [A]")
    ax_d.set_xlabel("period k after the step")
    ts = float(data[0]["r"]["ts"])
    ax_q.set_title(
        f"FOC + SVPWM current loop at f_sw / f_1 = {pulse_number:g} (paper motor, 1000 rpm, "
        f"ts = {ts * 1e3:.2f} ms): discrete design (solid) against the continuous-time PI "
        "(dashed)",
        fontsize=9,
    )
    ax_q.legend(fontsize=7)
    return _save(fig, path)


def step_summary(pulse_number: float = PULSE_NUMBER) -> list[dict[str, Any]]:
    """Per response of the figure: design, bandwidth ratio, ``f_c_hz``, ``kp``, ``ki``
    (``None`` for the discrete design's own), ``overshoot_pct``, ``ts_s``, ``pulse_number``
    (``results.json``'s ``foc_step``)."""
    return [
        {
            "design": d["design"],
            "bandwidth_ratio": d["ratio"],
            "f_c_hz": d["f_c"],
            "kp": d.get("kp"),
            "ki": d.get("ki"),
            "overshoot_pct": overshoot(d["r"]),
            "ts_s": float(d["r"]["ts"]),
            "pulse_number": pulse_number,
        }
        for d in step_data(pulse_number)
    ]


def overshoot(r: dict[str, Any]) -> float:
    """The largest excess of ``i_q`` over the new reference after the step, in percent of
    the step."""
    step = float(r["i_q_ref"][-1] - r["i_q"][0])
    return 100.0 * float(max(0.0, (r["i_q"] - r["i_q_ref"][-1]).max())) / step


__all__ = ["PULSE_NUMBER", "RATIOS", "overshoot", "step_data", "step_figure", "step_summary"]
