"""A model-mismatch study: the controller believes L, R, psi or J off from the plant's.

Run: python examples/mismatch.py
"""

import numpy as np

import pmsm_fcs as pf
from pmsm_fcs.simulation import Steps, rad_s_to_rpm, rpm_to_rad_s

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
