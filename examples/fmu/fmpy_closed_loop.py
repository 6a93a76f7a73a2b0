"""
The controller as an FMU, stepped by fmpy
=========================================

Exports the current controller as an FMI 2.0 co-simulation FMU (``pmsm-fcs export-fmu``
does the same from the command line), then runs it against the project's plant with
fmpy as the master: at every communication point the plant gets the FMU's ``state``
output for the coming period, the FMU gets the currents measured at that point, and one
``doStep`` of ``ts`` is one control period.

Run: python examples/fmu/fmpy_closed_loop.py
"""

import math
import os
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

import pmsm_fcs as pf
from pmsm_fcs.fmu import export_fmu

motor = pf.MotorParams.paper()
ts = 30e-6
out = Path(os.environ.get("PMSM_FCS_EXAMPLE_OUT", tempfile.mkdtemp()))
path = export_fmu(out / "controller.fmu", motor, ts=ts, strategy="im", horizon=2)

md = read_model_description(str(path))
vr = {v.name: v.valueReference for v in md.modelVariables}
fmu = FMU2Slave(
    guid=md.guid,
    unzipDirectory=extract(str(path)),
    modelIdentifier=md.coSimulation.modelIdentifier,
    instanceName="ctrl",
)
fmu.instantiate()
fmu.setupExperiment(startTime=0.0)
fmu.enterInitializationMode()
fmu.exitInitializationMode()

plant = pf.Plant(motor, held_speed=True)  # a dynamometer holds 1000 rpm
plant.reset(0.0, 0.0, 2 * math.pi * 1000 / 60, 0.0)
inputs = [vr[n] for n in ("i_d", "i_q", "theta_e", "w_e", "i_d_ref", "i_q_ref")]
n = 400
i_dq, ref = np.zeros((n, 2)), np.where(np.arange(n) < n // 2, 2.0, 6.0)
for k in range(n):
    u_k = fmu.getInteger([vr["state"]])[0]  # decided last period: apply it now
    x = plant.state
    fmu.setReal(inputs, [x.i_d[0], x.i_q[0], x.theta_e[0], motor.p * x.w_m[0], 0.0, ref[k]])
    fmu.doStep(k * ts, ts)
    plant.step_state(np.array([u_k], dtype=np.uint8), ts)
    i_dq[k] = plant.state.i_d[0], plant.state.i_q[0]
fmu.terminate()
fmu.freeInstance()

t_ms = np.arange(1, n + 1) * ts * 1e3
fig, ax = plt.subplots(figsize=(6, 3))
ax.plot(t_ms, i_dq[:, 1], label="$i_q$ (FMU in the loop)")
ax.plot(t_ms, i_dq[:, 0], label="$i_d$")
ax.step(t_ms, ref, "k--", where="post", label="$i_q^*$")
ax.set_xlabel("t [ms]")
ax.set_ylabel("current [A]")
ax.legend()
fig.tight_layout()
fig.savefig(out / "fmu_closed_loop.png")
err = np.abs(i_dq[-50:, 1] - ref[-1]).mean()
print(f"FMU {path.name}: {n} periods, mean |i_q* - i_q| over the last 50 = {err:.3f} A")
