"""How long one decision takes, from Python and inside Rust, against a 30 us period.

Run: python examples/latency.py   (the full benchmark is `pmsm-fcs bench`; writes
latency.png into the current folder or into $PMSM_FCS_EXAMPLE_OUT)
"""

import os
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import pmsm_fcs as pf  # noqa: E402

motor = pf.MotorParams.paper()
rng = np.random.default_rng(0)
n = 20_000
# Measurements near 1000 rpm with currents around a 5 N m operating point.
i_d = rng.normal(0.0, 0.3, n)
i_q = rng.normal(4.8, 0.3, n)
theta_e = rng.uniform(0.0, 2 * np.pi, n)
w_e = np.full(n, motor.p * 1000.0 * 2 * np.pi / 60)
i_d_ref = np.zeros(n)
i_q_ref = np.full(n, 4.76)
applied = rng.integers(0, 8, n)

timed = {}
for strategy, horizon in [("single", 1), ("im", 2), ("full", 2), ("full", 3), ("bnb", 5)]:
    ctrl = pf.Controller(motor, ts=30e-6, strategy=strategy, horizon=horizon)
    t0 = time.perf_counter()
    ctrl.decide_batch(i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref, applied)
    batch_ns = (time.perf_counter() - t0) / n * 1e9
    calls = [(i_d[k], i_q[k], theta_e[k], w_e[k], 0.0, 4.76, int(applied[k])) for k in range(2000)]
    t0 = time.perf_counter()
    for c in calls:
        ctrl.decide(*c)
    call_ns = (time.perf_counter() - t0) / len(calls) * 1e9
    timed[f"{strategy}-{horizon}"] = (batch_ns, call_ns)
    print(
        f"{strategy:>6}-{horizon}: {batch_ns:8.0f} ns per decision in a batch, "
        f"{call_ns:8.0f} ns per call from Python; {30e3 / call_ns:6.0f} calls fit in 30 us"
    )

fig, ax = plt.subplots(figsize=(7, 3.5))
x = np.arange(len(timed))
ax.bar(x - 0.2, [b for b, _ in timed.values()], 0.4, label="in a batch (decide_batch)")
ax.bar(x + 0.2, [c for _, c in timed.values()], 0.4, label="one call from Python")
ax.axhline(30e3, color="k", lw=0.8, ls="--", label="the 30 us period")
ax.set_xticks(x, list(timed))
ax.set_yscale("log")
ax.set_ylabel("ns per decision")
ax.set_title("Time of one decision on this machine (as measured in this run)", fontsize=10)
ax.legend(fontsize=8)
fig.tight_layout()
out = os.path.join(os.environ.get("PMSM_FCS_EXAMPLE_OUT", "."), "latency.png")
fig.savefig(out, dpi=110)
print("wrote", out)
