"""The C functions of the modulated controller (rust/capi/src/modulated.rs), loaded from the
shared library by name as a PLECS or Simulink wrapper would: the same duty cycles and
voltages as the Python binding, bit for bit, and errors as status codes."""

from __future__ import annotations

import ctypes
import math
import sys
from pathlib import Path

import pmsm_fcs as pf
from pmsm_fcs.bench import cbuild

ROOT = Path(__file__).resolve().parent.parent


class Motor(ctypes.Structure):
    _fields_ = [("rs", ctypes.c_double), ("ld", ctypes.c_double), ("lq", ctypes.c_double),
                ("psi_f", ctypes.c_double), ("p", ctypes.c_uint32), ("j", ctypes.c_double),
                ("b", ctypes.c_double), ("vdc", ctypes.c_double),
                ("i_max", ctypes.c_double)]  # fmt: skip


class Config(ctypes.Structure):
    _fields_ = [(n, ctypes.c_uint32) for n in ("size", "strategy", "modulator", "voltage_limit")]
    _fields_ += [("ts", ctypes.c_double), ("current_bandwidth", ctypes.c_double),
                 ("gains_given", ctypes.c_uint32), ("kp", ctypes.c_double),
                 ("ki", ctypes.c_double)]  # fmt: skip


class Measurement(ctypes.Structure):
    _fields_ = [
        (n, ctypes.c_double) for n in ("i_d", "i_q", "theta_e", "w_e", "i_d_ref", "i_q_ref")
    ]
    _fields_ += [("applied", ctypes.c_uint32)]


class Step(ctypes.Structure):
    _fields_ = [("duty", ctypes.c_double * 3), ("u_dq", ctypes.c_double * 2),
                ("u_ab", ctypes.c_double * 2), ("limited", ctypes.c_uint32)]  # fmt: skip


class Error(ctypes.Structure):
    _fields_ = [("code", ctypes.c_int32), ("message", ctypes.c_char * 192)]


def test_c_steps_are_the_bindings_bit_for_bit():
    cbuild.build_library(ROOT)
    suffix = {"darwin": "dylib", "win32": "dll"}.get(sys.platform, "so")
    so = ctypes.CDLL(str(cbuild.target_dir(ROOT) / "release" / f"libpmsm_fcs_capi.{suffix}"))
    motor, config, out, err = Motor(), Config(), Step(), Error()
    ctrl = (ctypes.c_uint64 * 48)()
    assert so.pmsm_fcs_motor_paper(ctypes.byref(motor)) == 0
    for strategy, name in enumerate(pf._core.MODULATED_STRATEGIES):
        assert so.pmsm_fcs_modulated_config_default(ctypes.byref(config)) == 0
        assert config.size == ctypes.sizeof(Config)
        config.strategy, config.modulator, config.ts = strategy, 2, 1e-4  # dpwm1
        config.current_bandwidth = 800.0
        assert so.pmsm_fcs_modulated_init(ctrl, ctypes.byref(motor), ctypes.byref(config),
                                          ctypes.byref(err)) == 0, err.message  # fmt: skip
        py = pf.ModulatedController(pf.MotorParams.paper(), ts=1e-4, strategy=name,
                                    modulator="dpwm1", current_bandwidth=800.0)  # fmt: skip
        for k in range(30):
            s = (0.1 * math.sin(k), 3.0 + 0.2 * k, 0.04 * k, 420.0, 0.0, 4.76)
            m = Measurement(*s, 0)
            assert so.pmsm_fcs_modulated_step(ctrl, ctypes.byref(m), ctypes.byref(out), None) == 0
            want = py.step(*s)
            got = (tuple(out.duty), tuple(out.u_dq), tuple(out.u_ab), bool(out.limited))
            assert got == (want.duty, want.u_dq, want.u_ab, want.limited)
        assert so.pmsm_fcs_modulated_reset(ctrl) == 0
    bad = Measurement(0.0, math.nan, 0.0, 0.0, 0.0, 0.0, 0)
    rc = so.pmsm_fcs_modulated_step(ctrl, ctypes.byref(bad), ctypes.byref(out), ctypes.byref(err))
    assert rc == 4 and err.message.startswith(b"i_q = NaN is not allowed")
    config.modulator = 7
    rc = so.pmsm_fcs_modulated_init(ctrl, ctypes.byref(motor), ctypes.byref(config),
                                    ctypes.byref(err))  # fmt: skip
    assert rc == 4 and err.message.startswith(b"modulator = 7 is not allowed")
