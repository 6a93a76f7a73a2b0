"""motulator against this project's simulator, in an environment motulator supports.

motulator needs Python >= 3.12; this project's environment may be older (3.11 on CI). So
the tests run it in ``target/motulator-venv``, a venv of a Python >= 3.12 with motulator from
PyPI and this project's wheel, which scripts/motulator_venv.py makes (the documentation build
uses the same one). Without such a Python the tests fail and say so: they are never skipped.

The check: the same case (paper motor, 1000 rpm held, Ts = 30 us, i_q* stepped) closed
through motulator's continuous-time PMSM with switching states (``pwm=False, delay=1``)
and through ``pmsm_fcs.run`` with held speed gives the same switching sequence, period for
period, for single-step and IM.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import pmsm_fcs as pf

ROOT = Path(__file__).resolve().parent.parent
W_M = 1000.0 * 2.0 * np.pi / 60.0
TS = 30e-6
T_END = 0.03

pytestmark = pytest.mark.slow


def _load_motulator_venv():
    spec = importlib.util.spec_from_file_location(
        "motulator_venv", ROOT / "scripts" / "motulator_venv.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


motulator_venv = _load_motulator_venv()


def _run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900, **kw)
    assert proc.returncode == 0, f"{' '.join(cmd)}\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}"
    return proc


@pytest.fixture(scope="module")
def motulator_python() -> str:
    try:
        return str(motulator_venv.ensure())
    except motulator_venv.MotulatorVenvError as e:
        pytest.fail(str(e))


MOTULATOR_SIDE = """
import json, sys
import pmsm_fcs as pf
from pmsm_fcs.adapters import motulator as mt
assert "site-packages" in pf.__file__, pf.__file__
assert sys.version_info >= (3, 12)
w_m, ts, t_end = (float(x) for x in sys.argv[1:4])
out = {"python": sys.version.split()[0]}
motor = pf.MotorParams.paper()
for strategy in ("single", "im"):
    ctrl = pf.Controller(motor, ts=ts, strategy=strategy)
    run = mt.simulate(motor, ctrl, t_end=t_end, w_m=w_m,
                      i_q_ref=lambda t: 2.0 if t < 0.015 else 4.76)
    out[strategy] = {k: run[k].tolist() for k in ("state", "decision", "i_d", "i_q", "t")}
json.dump(out, sys.stdout)
"""


def test_motulator_switching_sequence_equals_ours(motulator_python, tmp_path):
    proc = _run([motulator_python, "-c", MOTULATOR_SIDE, str(W_M), str(TS), str(T_END)],
                cwd=tmp_path)  # fmt: skip
    theirs = json.loads(proc.stdout)
    assert tuple(int(x) for x in theirs["python"].split(".")[:2]) >= (3, 12)
    motor = pf.MotorParams.paper()
    for strategy in ("single", "im"):
        ours = pf.run(
            pf.SimConfig(
                motor=motor,
                ts=TS,
                strategy=strategy,
                speed_loop="none",
                speed_divider=1,
                i_q_ref=pf.Steps(2.0, ((0.015, 4.76),)),
                held_speed=True,
                w_m0=W_M,
                t_end=T_END,
            )  # fmt: skip
        )
        got = theirs[strategy]
        assert len(got["state"]) == len(ours.state) == 1000
        assert np.array_equal(np.array(got["state"]), ours.state), strategy
        assert len(set(got["state"])) == 8  # every state is used: a real comparison
        np.testing.assert_allclose(got["t"], ours.t, rtol=0, atol=1e-15)
        # Currents at the sample instants: solve_ivp at rtol = atol = 1e-10 against the
        # exact discretisation (measured difference about 1e-11 A).
        np.testing.assert_allclose(got["i_d"], ours.i_d, rtol=0, atol=1e-8)
        np.testing.assert_allclose(got["i_q"], ours.i_q, rtol=0, atol=1e-8)


def test_motulator_example_runs_and_saves_its_figure(motulator_python, tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg", "PMSM_FCS_EXAMPLE_OUT": str(tmp_path)}
    proc = _run([motulator_python, str(ROOT / "examples" / "motulator_drive.py")],
                cwd=tmp_path, env=env)  # fmt: skip
    assert "1333 of 1333 periods apply the same state" in proc.stdout
    assert (tmp_path / "motulator_drive.png").stat().st_size > 10_000


def test_immediate_delay_in_motulator_matches_an_immediate_loop(motulator_python, tmp_path):
    # delay=0: motulator applies each decision at once; MpcControl switches its loop to
    # immediate timing. The same loop around this project's plant, stepped by hand with
    # the decision applied in its own period, gives the same sequence.
    script = MOTULATOR_SIDE.replace('("single", "im")', '("single",)').replace(
        "w_m=w_m,", "w_m=w_m, delay=0,"
    )
    proc = _run([motulator_python, "-c", script, str(W_M), str(TS), "0.01"], cwd=tmp_path)
    got = json.loads(proc.stdout)["single"]
    motor = pf.MotorParams.paper()
    loop = pf.CurrentLoop(pf.Controller(motor, ts=TS, strategy="single"), immediate=True)
    plant = pf.Plant(motor, held_speed=True)
    plant.reset(w_m=W_M)
    states = []
    for k in range(len(got["state"])):
        x = plant.state
        i_q_ref = 2.0 if k * TS < 0.015 else 4.76
        d = loop.step(x.i_d[0], x.i_q[0], x.theta_e[0], w_m=W_M, i_d_ref=0.0, i_q_ref=i_q_ref)
        states.append(d.state)
        plant.step_state(d.state, TS)
    assert got["state"] == states


def test_the_user_guides_motulator_snippet_runs(motulator_python, tmp_path):
    import re

    guide = (ROOT / "docs" / "user-guide.md").read_text()
    blocks = [b for b in re.findall(r"```python\n(.*?)```", guide, flags=re.S)]
    (code,) = [b for b in blocks if b.startswith("# motulator:")]
    proc = _run([motulator_python, "-c", code], cwd=tmp_path)
    promised = [m.strip() for m in re.findall(r"print\(.*\)\s+#\s*(.*)", code)]
    assert proc.stdout.splitlines() == promised == ["True", "True"]


FREE_SPEED_SIDE = """
import json, sys
import pmsm_fcs as pf
from pmsm_fcs.adapters import motulator as mt
motor = pf.MotorParams.paper()
ctrl = pf.Controller(motor, ts=30e-6, strategy="im")
run = mt.simulate(motor, ctrl, t_end=0.02, i_q_ref=4.76)  # MechanicalSystem(J, B_L)
json.dump({k: run[k].tolist() for k in ("state", "w_m", "i_q")}, sys.stdout)
"""


def test_free_speed_motulator_matches_our_free_speed_plant(motulator_python, tmp_path):
    # No dynamometer: the motor accelerates from rest at T_e / J, in motulator's
    # MechanicalSystem and in this project's RK4 plant alike.
    got = json.loads(_run([motulator_python, "-c", FREE_SPEED_SIDE], cwd=tmp_path).stdout)
    ours = pf.run(
        pf.SimConfig(
            motor=pf.MotorParams.paper(),
            ts=TS,
            strategy="im",
            speed_loop="none",
            i_q_ref=4.76,
            t_end=0.02,
        )  # fmt: skip
    )
    assert np.array_equal(np.array(got["state"]), ours.state)
    assert got["w_m"][-1] > 10.0  # about 5 N m / 0.008 kg m^2 * 20 ms = 12.5 rad/s
    np.testing.assert_allclose(got["w_m"], ours.w_m, rtol=0, atol=1e-8)
    np.testing.assert_allclose(got["i_q"], ours.i_q, rtol=0, atol=1e-8)


SALIENT_REVERSE_SIDE = """
import json, sys
import pmsm_fcs as pf
from pmsm_fcs.adapters import motulator as mt
motor = pf.MotorParams.paper().replace(lq=14e-3)
ctrl = pf.Controller(motor, ts=30e-6, strategy="single")
run = mt.simulate(motor, ctrl, t_end=0.02, w_m=-104.71975511965977, i_d_ref=-1.0, i_q_ref=-3.0)
json.dump({k: run[k].tolist() for k in ("state", "i_d", "i_q")}, sys.stdout)
"""


def test_salient_motor_turning_backwards_matches(motulator_python, tmp_path):
    got = json.loads(_run([motulator_python, "-c", SALIENT_REVERSE_SIDE], cwd=tmp_path).stdout)
    motor = pf.MotorParams.paper().replace(lq=14e-3)
    # A loop of ours around this project's held-speed plant, with the same references.
    loop = pf.CurrentLoop(pf.Controller(motor, ts=TS, strategy="single"))
    plant = pf.Plant(motor, held_speed=True)
    plant.reset(w_m=-W_M)
    states = []
    for _ in range(len(got["state"])):
        x = plant.state
        states.append(loop.applied)
        loop.step(x.i_d[0], x.i_q[0], x.theta_e[0], w_m=-W_M, i_d_ref=-1.0, i_q_ref=-3.0)
        plant.step_state(states[-1], TS)
    assert got["state"] == states
    assert abs(np.mean(got["i_d"][200:]) + 1.0) < 0.1 and abs(np.mean(got["i_q"][200:]) + 3.0) < 0.1


VECTOR_SIDE = """
import json, math, sys
import numpy as np
import pmsm_fcs as pf
from pmsm_fcs.adapters import motulator as mt
from motulator.common.model import SolverCfg
from motulator.drive import model, utils
from motulator.drive.control import sm as control
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from importlib.metadata import version
w_m, ts, out = float(sys.argv[1]), float(sys.argv[2]), sys.argv[3]
motor = pf.MotorParams.paper()
ctrl = pf.Controller(motor, ts=ts, strategy="single")
# Torque mode at held speed: the vector controller inside motulator's control system.
system = control.VectorControlSystem(mt.FcsVectorController(ctrl))
system.set_torque_ref(lambda t: 1.75 if t < 0.015 else 5.0)
drive = mt.make_drive(motor, w_m=w_m)
sim = model.Simulation(drive, system, show_progress=False,
                       cfg=SolverCfg(rtol=1e-10, atol=1e-10))
res = sim.simulate(t_stop=(1000 - 0.5) * ts)
base = utils.BaseValues.from_nominal(
    utils.NominalValues(U=220.0, I=7.07, f=66.7, P=1500.0, tau=10.0), n_p=motor.p)
utils.plot(res, base)  # motulator's own plotting
plt.savefig(out)
# Speed mode, free mechanics: motulator's speed controller gives the torque reference.
speed = control.VectorControlSystem(mt.FcsVectorController(ctrl),
                                    control.SpeedController(J=motor.j, alpha_s=2 * math.pi * 20,
                                                            tau_M_max=9.0))
speed.set_speed_ref(50.0)
free = model.Simulation(mt.make_drive(motor), speed, show_progress=False)
res2 = free.simulate(t_stop=0.1)
json.dump({
    "version": version("motulator"), "supported": list(map(list, mt.SUPPORTED)),
    "state": res.ctrl.ref.state.tolist(), "i_q_ref": res.ctrl.ref.i_s.imag.tolist(),
    "i_q": res.ctrl.fbk.i_s.imag.tolist(), "w_M_end": float(res2.mdl.machine.w_M[-1]),
    "tau_ref_max": float(np.max(res2.ctrl.ref.tau_M)),
}, sys.stdout)
"""


def test_vector_controller_in_motulators_control_system_equals_ours(motulator_python, tmp_path):
    fig = tmp_path / "motulator_plot.png"
    proc = _run([motulator_python, "-c", VECTOR_SIDE, str(W_M), str(TS), str(fig)],
                cwd=tmp_path)  # fmt: skip
    got = json.loads(proc.stdout)
    # The pinned range is the installed one, and the adapter states the same range.
    version = tuple(int(x) for x in got["version"].split(".")[:2])
    assert got["supported"] == [[0, 18], [0, 19]] and (0, 18) <= version < (0, 19)
    assert fig.stat().st_size > 10_000  # motulator's plot of the adapter run
    # The references motulator's control system handed down: i_q* = T* / (1.5 p psi_f).
    i_q_ref = np.array(got["i_q_ref"])
    assert i_q_ref[0] == pytest.approx(1.75 / 1.05) and i_q_ref[-1] == pytest.approx(5 / 1.05)
    motor = pf.MotorParams.paper()
    step = float(np.flatnonzero(i_q_ref != i_q_ref[0])[0]) * TS
    ours = pf.run(
        pf.SimConfig(motor=motor, ts=TS, strategy="single", speed_loop="none",
                     speed_divider=1, held_speed=True, w_m0=W_M, t_end=1000 * TS,
                     i_q_ref=pf.Steps(i_q_ref[0], ((step - TS / 2, i_q_ref[-1]),)))
    )  # fmt: skip
    # ref.state[k] is the decision of k, applied during [k+1, k+2): u(k+1).
    applied = np.concatenate([[0], got["state"][:-1]])
    assert np.array_equal(applied, ours.state)
    assert len(set(got["state"])) >= 6
    np.testing.assert_allclose(got["i_q"], ours.i_q, rtol=0, atol=1e-8)
    # Speed mode: motulator's speed controller brings the free motor to 50 rad/s.
    assert abs(got["w_M_end"] - 50.0) < 1.0 and got["tau_ref_max"] > 1.0


def test_the_adapters_import_no_private_motulator_module():
    import ast

    for path in sorted((ROOT / "python" / "pmsm_fcs" / "adapters").glob("motulator*.py")):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            for name in names:
                if name.startswith("motulator"):
                    parts = name.split(".")
                    assert not any(p.startswith("_") for p in parts), (path.name, name)
