"""A closed-loop run: 0 -> 1000 rpm, a 5 N m load step, MPCC against IM MPCC, with a plot.

Run: python examples/closed_loop.py   (writes closed_loop.png into the current folder,
or into $PMSM_FCS_EXAMPLE_OUT)
"""

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import pmsm_fcs as pf  # noqa: E402
from pmsm_fcs.simulation import Steps, rad_s_to_rpm, rpm_to_rad_s  # noqa: E402

motor = pf.MotorParams.paper()
base = pf.SimConfig(
    motor=motor,
    ts=30e-6,
    w_ref=rpm_to_rad_s(1000.0),  # speed reference, mechanical rad/s
    t_load=Steps(0.0, ((0.15, 5.0),)),  # 5 N m from t = 0.15 s
    t_end=0.25,
    speed_loop="pi",
)
runs = {
    "MPCC": pf.run_rust(base.replace(strategy="single")),
    "IM MPCC": pf.run_rust(base.replace(strategy="im", horizon=2)),
}

fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=False)
for name, r in runs.items():
    steady = r.window(0.20, 0.25)
    f_sw = pf.metrics.switching_frequency(steady.state, base.ts)
    err = rad_s_to_rpm(np.mean(steady.w_m - steady.w_ref))
    print(
        f"{name:8s}: speed error {err:+.3f} rpm, f_sw {f_sw / 1e3:.2f} kHz, "
        f"max |i_q| {np.max(np.abs(r.i_q)):.2f} A"
    )
    ax[0].plot(r.t, rad_s_to_rpm(r.w_m), label=name, lw=0.8)
    ax[1].plot(r.t, r.T_e, label=name, lw=0.5)
    ax[2].plot(steady.t, steady.i_a, label=name, lw=0.6)
ax[0].set_ylabel("speed [rpm]")
ax[1].set_ylabel("T_e [N m]")
ax[2].set_ylabel("i_a [A]")
ax[2].set_xlabel("t [s]")
for a in ax:
    a.grid(alpha=0.3)
    a.legend(loc="lower right", fontsize=8)
out = os.path.join(os.environ.get("PMSM_FCS_EXAMPLE_OUT", "."), "closed_loop.png")
fig.tight_layout()
fig.savefig(out, dpi=110)
print("wrote", out)
