"""The FMU (``pmsm-fcs export-fmu``; docs/spec.md, "FMU") through fmpy: it validates, and in a
closed loop on the project's plant, stepped once per period, it makes the decisions of
``pmsm_fcs.Controller`` bit for bit (state, cost bits, legs, limited, fault, budget_hit) for
every strategy; misuse gives fmi2Error with a logged message naming what was wrong."""

from __future__ import annotations

import ctypes
import math
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.validation import validate_fmu

import pmsm_fcs as pf
from pmsm_fcs.cli import main
from pmsm_fcs.fmu import export_fmu

ROOT = Path(__file__).resolve().parents[1]
PAPER = pf.MotorParams.paper()
TS = 30e-6
#: Every strategy, with the options that change the path through the C wrapper: sphere
#: decoding warm-started, with a node budget small enough to be hit, and with the l2 cost.
CONFIGS = {
    "single": dict(strategy="single", horizon=1, lambda_sw=0.05),
    "full-3": dict(strategy="full", horizon=3),
    "im-3": dict(strategy="im", horizon=3, cost="l2", im_cost="accumulated"),
    "bnb-4": dict(strategy="bnb", horizon=4, angle_offset=0.5),
    "sphere-6": dict(strategy="sphere", horizon=6, cost="l2", lambda_sw=0.02),
    "sphere-8-budget": dict(strategy="sphere", horizon=8, node_budget=200),
    "sphere-10-beam": dict(
        strategy="sphere", horizon=10, cost="l2", lambda_sw=0.146, node_budget=2500, beam_width=24
    ),
    "sphere-10-relaxed": dict(
        strategy="sphere",
        horizon=10,
        cost="l2",
        lambda_sw=0.146,
        node_budget=1500,
        relaxed_bound=True,
    ),
}


class Slave:
    """An instantiated FMU (fmpy's FMU2Slave) whose logged messages are kept."""

    def __init__(self, path, guid=None, unzipped=None):
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages: list[str] = []
        libc = ctypes.CDLL(None)
        libc.calloc.restype = ctypes.c_void_p
        libc.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
        libc.free.argtypes = [ctypes.c_void_p]

        def logger(env, name, status, category, message):
            self.messages.append(message.decode())

        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(libc.calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(libc.free)
        unzipped = unzipped or extract(str(path))
        self.fmu = FMU2Slave(guid=guid or self.md.guid, unzipDirectory=str(unzipped),
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName="ctrl")  # fmt: skip

    def instantiate(self):
        self.fmu.instantiate(callbacks=self.callbacks)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()

    def start(self):
        self.instantiate()
        self.fmu.exitInitializationMode()

    def last(self) -> str:
        return self.messages[-1] if self.messages else ""


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fmu")
    return {name: export_fmu(folder / f"{name}.fmu", PAPER, ts=TS, state0=4, **opts)
            for name, opts in CONFIGS.items()}  # fmt: skip


def test_fmpy_validates(fmus):
    for path in fmus.values():
        assert validate_fmu(str(path)) == []
    md = read_model_description(str(fmus["im-3"]))
    assert md.coSimulation.canHandleVariableCommunicationStepSize is False
    assert float(md.defaultExperiment.stepSize) == TS
    names = [v.name for v in md.modelVariables]
    assert names[:14] == ["i_d", "i_q", "theta_e", "w_e", "i_d_ref", "i_q_ref", "state", "s_a",
                          "s_b", "s_c", "cost", "limited", "fault", "budget_hit"]  # fmt: skip
    start = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    assert float(start["motor.ld"]) == PAPER.ld and start["controller.horizon"] == "3"
    assert start["state0"] == "4"


def _i_q_ref(k: int) -> float:
    """Steps, and a reference past the limit (12 A > i_max = 10 A)."""
    return 2.0 if k < 150 else (7.0 if k < 300 else (12.0 if k < 360 else -5.0))


def closed_loop(path, opts: dict, periods: int) -> list:
    """The FMU at ``path`` and ``pf.Controller(**opts)`` on the same measurements of a plant
    the FMU drives; asserts every decision equal; the (state, flags) of each period."""
    s = Slave(path)
    s.start()
    fmu, vr = s.fmu, s.vr
    ctrl = pf.Controller(PAPER, ts=TS, **opts)
    plant = pf.Plant(PAPER, held_speed=True)
    plant.reset(0.0, 0.0, 2 * math.pi * 1000 / 60, 0.0)
    outs_i = [vr[n] for n in ("state", "s_a", "s_b", "s_c")]
    outs_b = [vr[n] for n in ("limited", "fault", "budget_hit")]
    ins = [vr[n] for n in ("i_d", "i_q", "theta_e", "w_e", "i_d_ref", "i_q_ref")]
    assert fmu.getInteger(outs_i) == [4, 0, 1, 1]  # state0 = V4 (0, 1, 1) before a step
    previous, seen = None, []
    for k in range(periods):
        u_k = fmu.getInteger([vr["state"]])[0]  # applied during [t_k, t_k+1)
        if k == 380:  # a current past the limit (10 A), as after a fault: `limited`
            plant.reset(0.0, 13.0, float(plant.state.w_m[0]), float(plant.state.theta_e[0]))
        x = plant.state
        theta = float("nan") if k == 200 else float(x.theta_e[0])  # one bad measurement
        meas = (float(x.i_d[0]), float(x.i_q[0]), theta, PAPER.p * float(x.w_m[0]), 0.0,
                _i_q_ref(k))  # fmt: skip
        fmu.setReal(ins, list(meas))
        fmu.doStep(k * TS, TS)
        d = ctrl.decide(*meas, applied=u_k, previous=previous)
        previous = d.sequence
        state, *legs = fmu.getInteger(outs_i)
        cost = fmu.getReal([vr["cost"]])[0]
        flags = tuple(bool(b) for b in fmu.getBoolean(outs_b))
        assert (state, tuple(legs)) == (d.state, d.legs), k
        assert cost.hex() == d.cost.hex(), k
        assert flags == (d.limited, d.fault, d.budget_hit), k
        seen.append((state, flags))
        plant.step_state(np.array([u_k], dtype=np.uint8), TS)
    fmu.terminate()
    fmu.freeInstance()
    return seen


@pytest.mark.slow
@pytest.mark.parametrize("name", CONFIGS)
def test_closed_loop_matches_controller_bit_for_bit(fmus, name):
    seen = closed_loop(fmus[name], CONFIGS[name], 420)
    states = {s for s, _ in seen}
    assert len(states) >= 4, states  # the loop really switched
    assert any(f[0] for _, f in seen)  # 13 A at period 380: every candidate past the limit
    assert any(f[1] for _, f in seen)  # the bad measurement gave a fault decision
    if name in ("sphere-8-budget", "sphere-10-relaxed"):
        assert any(f[2] for _, f in seen)


@pytest.mark.slow
def test_the_relaxed_bound_reaches_the_controller_and_can_be_set(fmus):
    """controller.relaxed_bound is a Boolean parameter: its start value is the export's, and
    the FMU's decisions are those of the controller with the bound, not of the one without
    (the budget is hit, so the two searches stop at different places)."""
    start = {v.name: v.start for v in read_model_description(str(fmus["sphere-6"])).modelVariables}
    assert start["controller.relaxed_bound"] == "false"
    relaxed = fmus["sphere-10-relaxed"]
    assert read_model_description(str(relaxed)).modelVariables[-1].start == "true"
    opts = CONFIGS["sphere-10-relaxed"]
    with pytest.raises(AssertionError):
        closed_loop(relaxed, {**opts, "relaxed_bound": False}, 420)
    s = Slave(fmus["sphere-6"])
    s.instantiate()
    vr = s.vr["controller.relaxed_bound"]
    assert s.fmu.getBoolean([vr]) == [False]
    s.fmu.setBoolean([vr], [True])
    s.fmu.exitInitializationMode()
    assert s.fmu.getBoolean([vr]) == [True]
    assert "cannot be set in step mode" in _error(s, s.fmu.setBoolean, [vr], [False])
    s.fmu.reset()
    assert "limited is an output" in _error(s, s.fmu.setBoolean, [s.vr["limited"]], [True])


@pytest.mark.slow
def test_rebuilt_from_its_sources_it_decides_the_same(fmus, tmp_path):
    """What the FMU's documentation says a rebuild needs is enough: its sources/ and the C
    API's static library (built by scripts/build_fmu.sh before the install) give a binary
    that passes the closed loop."""
    lib = ROOT / "target" / "release" / "libpmsm_fcs_capi.a"
    assert lib.is_file(), "scripts/build_fmu.sh builds it"
    unzipped = tmp_path / "fmu"
    with zipfile.ZipFile(fmus["sphere-6"]) as z:
        z.extractall(unzipped)
    binary = unzipped / "binaries" / "linux64" / "pmsm_fcs_fmu.so"
    binary.unlink()
    build = subprocess.run(["sh", str(unzipped / "sources" / "build.sh"), str(lib), str(binary)],
                           capture_output=True, text=True)  # fmt: skip
    assert build.returncode == 0 and binary.is_file(), build.stderr
    rebuilt = tmp_path / "rebuilt.fmu"
    with zipfile.ZipFile(rebuilt, "w") as z:
        for f in sorted(unzipped.rglob("*")):
            if f.is_file():
                z.write(f, f.relative_to(unzipped).as_posix())
    assert validate_fmu(str(rebuilt)) == []
    assert len({s for s, _ in closed_loop(rebuilt, CONFIGS["sphere-6"], 160)}) >= 4


def _error(s: Slave, call, *args) -> str:
    with pytest.raises(FMICallException):
        call(*args)
    return s.last()


def test_misuse_gives_an_error_status_and_a_message(fmus):
    path = fmus["im-3"]
    s = Slave(path)
    s.start()
    msg = _error(s, s.fmu.doStep, 0.0, 2 * TS)
    assert "communicationStepSize = 6.0000000000000002e-05 s is not allowed" in msg, msg
    assert "controller.ts" in msg
    s.fmu.reset()
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    assert "value reference 999" in _error(s, s.fmu.setReal, [999], [1.0])
    s.fmu.reset()
    assert "state is an output" in _error(s, s.fmu.setInteger, [s.vr["state"]], [3])
    s.fmu.reset()
    assert "is an Integer" in _error(s, s.fmu.setReal, [s.vr["state0"]], [1.0])
    s.fmu.reset()
    assert "state0 = 9" in _error(s, s.fmu.setInteger, [s.vr["state0"]], [9])
    s.fmu.reset()
    msg = _error(s, s.fmu.setInteger, [s.vr["controller.strategy"]], [7])
    assert "controller.strategy = 7" in msg and "0 to 4" in msg
    s.fmu.reset()
    s.fmu.enterInitializationMode()
    s.fmu.setReal([s.vr["motor.ld"]], [-1.0])
    msg = _error(s, s.fmu.exitInitializationMode)
    assert "ld = -1" in msg, msg
    s.fmu.reset()
    s.fmu.enterInitializationMode()
    s.fmu.setInteger([s.vr["controller.horizon"]], [9])
    assert "horizon" in _error(s, s.fmu.exitInitializationMode)
    s.fmu.reset()
    s.fmu.enterInitializationMode()
    s.fmu.exitInitializationMode()
    msg = _error(s, s.fmu.setReal, [s.vr["motor.rs"]], [1.0])
    assert "motor.rs cannot be set in step mode" in msg
    s.fmu.reset()
    assert "not supported" in _error(s, s.fmu.getFMUstate)
    s.fmu.freeInstance()
    other = Slave(path, guid="{00000000-0000-0000-0000-000000000000}")
    with pytest.raises(Exception, match="instantiate"):
        other.fmu.instantiate(callbacks=other.callbacks)
    assert "fmuGUID" in other.last()


def test_edited_resources_are_refused_with_a_message(fmus, tmp_path):
    """resources/parameters.txt carries the export's values: a broken one is named."""
    with zipfile.ZipFile(fmus["im-3"]) as z:
        z.extractall(tmp_path)
    params = tmp_path / "resources" / "parameters.txt"
    text = params.read_text()
    params.write_text(text.replace("motor.p = 4", "motor.p = -3"))
    s = Slave(fmus["im-3"], unzipped=tmp_path)
    s.instantiate()
    assert "motor.p = -3 is not allowed" in _error(s, s.fmu.exitInitializationMode)
    s.fmu.freeInstance()
    params.write_text(text.replace("motor.ld = 0.0085\n", ""))
    s = Slave(fmus["im-3"], unzipped=tmp_path)
    with pytest.raises(Exception, match="instantiate"):
        s.fmu.instantiate(callbacks=s.callbacks)
    assert "names no value for parameter motor.ld" in s.last()


def test_binary_needs_no_python(fmus):
    with zipfile.ZipFile(fmus["single"]) as z:
        names = z.namelist()
    assert "binaries/linux64/pmsm_fcs_fmu.so" in names
    assert {"sources/fmi2.c", "sources/pmsm_fcs.h", "sources/build.sh",
            "sources/fmi2/fmi2Functions.h", "sources/fmi2/LICENSE.txt"} <= set(names)  # fmt: skip
    binary = pf.fmu.binary_path()
    dynamic = subprocess.run(["readelf", "-d", str(binary)], capture_output=True, text=True)
    needed = [w.strip("[]") for w in dynamic.stdout.split() if w.startswith("[lib")]
    assert needed and not [n for n in needed if "python" in n], needed


def test_cli_export(tmp_path, capsys):
    out = tmp_path / "servo.fmu"
    motor = str(ROOT / "examples" / "motors" / "servo_2p2nm.toml")
    rc = main(["export-fmu", str(out), "--strategy", "bnb", "--horizon", "3", "--ts", "50e-6",
               "--motor", motor, "--state0", "7", "--relaxed-bound"])  # fmt: skip
    assert rc == 0 and out.is_file(), capsys.readouterr().err
    md = read_model_description(str(out))
    start = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    servo = pf.MotorParams.from_file(motor)
    assert float(start["motor.psi_f"]) == servo.psi_f and float(start["controller.ts"]) == 50e-6
    assert start["controller.strategy"] == "3" and start["state0"] == "7"
    assert start["controller.relaxed_bound"] == "true"
    assert main(["export-fmu", str(tmp_path / "bad.fmu"), "--strategy", "im",
                 "--horizon", "9"]) == 2  # fmt: skip
    assert "horizon = 9 is not allowed" in capsys.readouterr().err
    assert not (tmp_path / "bad.fmu").exists()
