"""A model-mismatch study: the controller believes L, R, psi or J off from the plant's.

Run: python examples/mismatch.py   (writes mismatch.png, the speed through the load
step for each model, into the current folder or into $PMSM_FCS_EXAMPLE_OUT)
"""

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import pmsm_fcs as pf  # noqa: E402
from pmsm_fcs.simulation import Steps, rad_s_to_rpm, rpm_to_rad_s  # noqa: E402

plant = pf.MotorParams.paper()
cases = {
    "exact model": {},
    "L +30 %": {"ld": plant.ld * 1.3, "lq": plant.lq * 1.3},
    "L -30 %": {"ld": plant.ld * 0.7, "lq": plant.lq * 0.7},
    "R +50 %": {"rs": plant.rs * 1.5},
    "psi -20 %": {"psi_f": plant.psi_f * 0.8},
    "J x2": {"j": plant.j * 2.0},
}
configs = [
    pf.SimConfig(
        motor=plant,
        controller_motor=plant.replace(**change),  # what the controllers believe
        strategy="im",
        horizon=2,
        w_ref=rpm_to_rad_s(1000.0),
        t_load=Steps(0.0, ((0.15, 5.0),)),
        t_end=0.3,
    )
    for change in cases.values()
]
# One controller model per run (a batch shares its controller, so run them one by one;
# pmsm_fcs.sweep spreads such runs over processes or a Dask cluster).
results = [pf.run_rust(c) for c in configs]
print(f"{'IM MPCC, controller model':27s} {'iq rms err [A]':>15} {'speed dip [rpm]':>16}")
for name, r in zip(cases, results):
    steady = r.window(0.25, 0.30)
    iq_err = float(np.sqrt(np.mean((steady.i_q - steady.i_q_ref) ** 2)))
    dip = float(np.min(rad_s_to_rpm(r.window(0.15, 0.3).w_m - r.window(0.15, 0.3).w_ref)))
    print(f"{name:27s} {iq_err:15.3f} {dip:16.2f}")

fig, ax = plt.subplots(figsize=(8, 4))
for name, r in zip(cases, results):
    w = r.window(0.14, 0.3)
    ax.plot(w.t, rad_s_to_rpm(w.w_m), label=name, lw=0.8)
ax.set_xlabel("t [s]")
ax.set_ylabel("speed [rpm]")
ax.set_title("IM MPCC through a 5 N m load step at 0.15 s, by controller model", fontsize=10)
ax.grid(alpha=0.3)
ax.legend(fontsize=8, ncol=2)
fig.tight_layout()
out = os.path.join(os.environ.get("PMSM_FCS_EXAMPLE_OUT", "."), "mismatch.png")
fig.savefig(out, dpi=110)
print("wrote", out)
