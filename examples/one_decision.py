"""One decision of each controller, and what it counted.

Run: python examples/one_decision.py   (writes one_decision.png, the cost function
evaluations of each decision, into the current folder or into $PMSM_FCS_EXAMPLE_OUT)
"""

import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import pmsm_fcs as pf  # noqa: E402

motor = pf.MotorParams.paper()  # Table 1 of the paper, i_max = 10 A
w_e = motor.p * 1000.0 * 2.0 * math.pi / 60.0  # 1000 rpm, electrical rad/s

# At sample instant k the controller knows the measured currents, the angle and speed,
# the references, and u(k): the state it chose at k-1, applied during [k, k+1).
measurement = dict(i_d=0.1, i_q=2.3, theta_e=1.2, w_e=w_e, i_d_ref=0.0, i_q_ref=2.5, applied=4)

counted = {}
for strategy, horizon in [("single", 1), ("full", 2), ("full", 3), ("im", 2), ("im", 3)]:
    ctrl = pf.Controller(motor, ts=30e-6, strategy=strategy, horizon=horizon)
    d = ctrl.decide(**measurement)
    counted[f"{strategy}-{horizon}\nV{d.state}"] = d.total_evaluations
    print(
        f"{strategy:>6}-{horizon}: apply V{d.state} {pf.STATES[d.state]}  cost {d.cost:.4f}  "
        f"evaluations {d.evaluations} = {d.total_evaluations}"
    )

# The plain-Python reference makes the same decision, bit for bit.
ref = pf.reference.Controller(motor, ts=30e-6, strategy="im", horizon=2).decide(**measurement)
rust = pf.Controller(motor, ts=30e-6, strategy="im", horizon=2).decide(**measurement)
assert (ref.state, ref.cost) == (rust.state, rust.cost)
print("reference agrees:", ref.state == rust.state and ref.cost == rust.cost)

fig, ax = plt.subplots(figsize=(7, 3.5))
bars = ax.bar(list(counted), list(counted.values()), color="tab:blue")
ax.bar_label(bars)
ax.set_yscale("log")
ax.set_ylim(top=3 * max(counted.values()))  # room for the labels
ax.set_ylabel("cost evaluations (counted)")
ax.set_title("One decision per controller (strategy-horizon, state applied)", fontsize=10)
fig.tight_layout()
out = os.path.join(os.environ.get("PMSM_FCS_EXAMPLE_OUT", "."), "one_decision.png")
fig.savefig(out, dpi=110)
print("wrote", out)
