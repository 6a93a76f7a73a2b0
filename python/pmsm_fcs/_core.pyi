"""Type stubs of the compiled module ``pmsm_fcs._core`` (checked by mypy.stubtest)."""

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal, Optional, Union, final, overload

import numpy as np
import numpy.typing as npt

__version__: str
MAX_HORIZON: int
# The strategy table of the core (one definition): name -> (min, max, default horizon).
STRATEGIES: Mapping[str, tuple[int, int, int]]
COSTS: tuple[str, ...]
IM_COSTS: tuple[str, ...]
DEFAULT_STRATEGY: str
DEFAULT_COST: str
DEFAULT_IM_COST: str
DEFAULT_NODE_BUDGET: int
MAX_NODE_BUDGET: int
DEFAULT_BEAM_WIDTH: int
MAX_BEAM_WIDTH: int
__all__ = [
    "CurrentEnvs",
    "MODULATED_STRATEGIES",
    "MODULATORS",
    "VOLTAGE_LIMITS",
    "ModulatedController",
    "ModulatedStep",
    "modulate",
    "COSTS",
    "DEFAULT_COST",
    "DEFAULT_IM_COST",
    "DEFAULT_NODE_BUDGET",
    "MAX_NODE_BUDGET",
    "DEFAULT_BEAM_WIDTH",
    "MAX_BEAM_WIDTH",
    "DEFAULT_SPEED_DIVIDER",
    "DEFAULT_STRATEGY",
    "DEFAULT_SUBSTEPS",
    "ESO_PRESETS",
    "IM_COSTS",
    "MAX_HORIZON",
    "MAX_PERIODS",
    "MAX_SUBSTEPS",
    "SPEED_LOOPS",
    "STRATEGIES",
    "Controller",
    "Decision",
    "Eso",
    "MotorParams",
    "Plant",
    "SpeedPi",
    "__version__",
    "_build_info",
    "_null_decide",
    "_time_decisions",
    "default_i_q_limit",
    "fine_currents",
    "mtpa_i_d",
    "set_simd_level",
    "simd_level",
    "simd_levels",
    "simulate_closed_loop",
]

@final
class MotorParams:
    def __new__(
        cls,
        rs: float,
        ld: float,
        lq: float,
        psi_f: float,
        p: int,
        j: float,
        b: float = 0.0,
        vdc: float = 311.0,
        i_max: float = 10.0,
    ) -> MotorParams: ...
    @staticmethod
    def paper() -> MotorParams: ...
    def replace(self, **changes: float) -> MotorParams: ...
    def to_dict(self) -> dict[str, float]: ...
    @classmethod
    def from_file(cls, path: Union[str, os.PathLike[str]], /) -> MotorParams: ...
    def to_file(self, path: Union[str, os.PathLike[str]], /) -> Path: ...
    @classmethod
    def from_datasheet(
        cls,
        *,
        r_ll: float,
        poles: int,
        j: float,
        vdc: float,
        i_max: float,
        ke_vpeak_per_krpm: Optional[float] = None,
        ke_vrms_per_krpm: Optional[float] = None,
        kt_nm_per_apeak: Optional[float] = None,
        kt_nm_per_arms: Optional[float] = None,
        l_ll: Optional[float] = None,
        l_ll_min: Optional[float] = None,
        l_ll_max: Optional[float] = None,
        b: float = 0.0,
        rtol: float = 0.1,
    ) -> MotorParams: ...
    @property
    def k_inertia(self) -> float: ...
    @property
    def rs(self) -> float: ...
    @property
    def ld(self) -> float: ...
    @property
    def lq(self) -> float: ...
    @property
    def psi_f(self) -> float: ...
    @property
    def p(self) -> int: ...
    @property
    def j(self) -> float: ...
    @property
    def b(self) -> float: ...
    @property
    def vdc(self) -> float: ...
    @property
    def i_max(self) -> float: ...
    def __reduce__(self) -> tuple[Any, ...]: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __ne__(self, value: object, /) -> bool: ...

@final
class Decision:
    @property
    def state(self) -> int: ...
    @property
    def cost(self) -> float: ...
    @property
    def evaluations(self) -> tuple[int, ...]: ...
    @property
    def total_evaluations(self) -> int: ...
    @property
    def limited(self) -> bool: ...
    @property
    def fault(self) -> bool: ...
    @property
    def sequence(self) -> tuple[int, ...]: ...
    @property
    def budget_hit(self) -> bool: ...
    @property
    def lower_bound(self) -> float: ...
    @property
    def gap(self) -> float: ...
    @property
    def legs(self) -> tuple[int, int, int]: ...

_F64 = npt.NDArray[np.float64]

@final
class Controller:
    def __new__(
        cls,
        motor: Any,
        ts: float = 30e-6,
        strategy: str = "im",
        horizon: Optional[int] = None,
        lambda_sw: float = 0.0,
        im_cost: str = "terminal",
        angle_offset: float = 0.0,
        cost: str = "l1",
        node_budget: Optional[int] = None,
        beam_width: Optional[int] = None,
        relaxed_bound: bool = False,
    ) -> Controller: ...
    def decide(
        self,
        i_d: float,
        i_q: float,
        theta_e: float,
        w_e: float,
        i_d_ref: float,
        i_q_ref: float,
        applied: int,
        previous: Optional[Sequence[int]] = None,
    ) -> Decision: ...
    @overload
    def decide_batch(
        self,
        i_d: _F64,
        i_q: _F64,
        theta_e: _F64,
        w_e: _F64,
        i_d_ref: _F64,
        i_q_ref: _F64,
        applied: npt.NDArray[np.integer[Any]],
        details: Literal[False] = False,
        previous: Optional[npt.NDArray[np.uint8]] = None,
    ) -> npt.NDArray[np.uint8]: ...
    @overload
    def decide_batch(
        self,
        i_d: _F64,
        i_q: _F64,
        theta_e: _F64,
        w_e: _F64,
        i_d_ref: _F64,
        i_q_ref: _F64,
        applied: npt.NDArray[np.integer[Any]],
        details: Literal[True],
        previous: Optional[npt.NDArray[np.uint8]] = None,
    ) -> dict[str, np.ndarray]: ...
    @property
    def motor(self) -> MotorParams: ...
    @property
    def ts(self) -> float: ...
    @property
    def strategy(self) -> str: ...
    @property
    def horizon(self) -> int: ...
    @property
    def lambda_sw(self) -> float: ...
    @property
    def im_cost(self) -> str: ...
    @property
    def angle_offset(self) -> float: ...
    @property
    def cost(self) -> str: ...
    @property
    def node_budget(self) -> int: ...
    @property
    def beam_width(self) -> int: ...
    @property
    def relaxed_bound(self) -> bool: ...
    @property
    def simd_level(self) -> str: ...
    @property
    def simd_levels(self) -> list[str]: ...

@final
class SpeedPi:
    def __new__(cls, kp: float, ki: float, ts: float, i_max: float) -> SpeedPi: ...
    @staticmethod
    def from_bandwidth(motor: Any, ts: float, alpha: float) -> SpeedPi: ...
    def output(self, w_ref: float, w_m: float) -> float: ...
    def update(self, w_ref: float, w_m: float, i_q_ref: float) -> None: ...
    @property
    def kp(self) -> float: ...
    @property
    def ki(self) -> float: ...
    @property
    def ts(self) -> float: ...
    @property
    def i_max(self) -> float: ...
    @property
    def integral(self) -> float: ...
    @integral.setter
    def integral(self, value: float) -> None: ...

@final
class Eso:
    def __new__(cls, k: float, kp: float, b1: float, b2: float, ts: float, i_max: float) -> Eso: ...
    @staticmethod
    def paper(motor: Any, ts: float, alpha: float) -> Eso: ...
    @staticmethod
    def from_bandwidth(motor: Any, ts: float, w0: float, alpha: float) -> Eso: ...
    def output(self, w_ref: float) -> float: ...
    def update(self, w_m: float, i_q_ref: float) -> None: ...
    def reset(self, z1: float = 0.0, z2: float = 0.0) -> None: ...
    @property
    def k(self) -> float: ...
    @property
    def kp(self) -> float: ...
    @property
    def b1(self) -> float: ...
    @property
    def b2(self) -> float: ...
    @property
    def ts(self) -> float: ...
    @property
    def i_max(self) -> float: ...
    @property
    def z1(self) -> float: ...
    @property
    def z2(self) -> float: ...

# The simulator's names and defaults (rust/sim), for pmsm_fcs.simulation.
SPEED_LOOPS: list[str]
ESO_PRESETS: list[str]
DEFAULT_SPEED_DIVIDER: int
DEFAULT_SUBSTEPS: int
MAX_SUBSTEPS: int
MAX_PERIODS: int

# The plant of rust/sim (pmsm_fcs.simulation.Plant wraps it).
@final
class Plant:
    def __new__(
        cls, motors: Sequence[Any], substeps: Optional[int] = None, held_speed: bool = False
    ) -> Plant: ...
    @property
    def x(self) -> npt.NDArray[np.float64]: ...
    @property
    def batch(self) -> int: ...
    @property
    def substeps(self) -> int: ...
    @property
    def held_speed(self) -> bool: ...
    def reset(self, i_d: _F64, i_q: _F64, w_m: _F64, theta_e: _F64) -> None: ...
    def step(self, u_ab: _F64, ts: float, t_l: _F64) -> None: ...
    def step_state(self, states: npt.NDArray[np.uint8], ts: float, t_l: _F64) -> None: ...
    def run_states(self, states: npt.NDArray[np.uint8], ts: float) -> npt.NDArray[np.float64]: ...
    def torque(self) -> npt.NDArray[np.float64]: ...
    def derivative(self, x: _F64, u_ab: _F64, t_l: _F64) -> npt.NDArray[np.float64]: ...
    @staticmethod
    def voltages(vdc: float) -> list[tuple[float, float]]: ...

# The closed loop of rust/sim (pmsm_fcs.simulation.run_batch calls it with the parts).
def simulate_closed_loop(
    controller: Controller | ModulatedController,
    plants: Sequence[Any],
    speed_loops: Sequence[Any],
    sensors: Sequence[Any],
    w_ref: _F64,
    t_load: _F64,
    i_q_ref: _F64,
    *,
    noise: Optional[_F64] = None,
    progress: Optional[Any] = None,
    threads: Optional[int] = None,
) -> dict[str, np.ndarray]: ...
def default_i_q_limit(motor: MotorParams, ts: float) -> float: ...
def mtpa_i_d(motor: MotorParams, i_q: float) -> float: ...
def fine_currents(
    plant: Any,
    ts: float,
    i_d: _F64,
    i_q: _F64,
    w_m: _F64,
    theta_e: _F64,
    t_load: _F64,
    d_a: _F64,
    d_b: _F64,
    d_c: _F64,
    points: int,
    before: Optional[tuple[float, float, float, float, float, float, float, float]] = None,
) -> np.ndarray: ...

# Benchmark helpers (pmsm_fcs.bench): private, but exported by the module.
def _time_decisions(
    ctrl: Union[Controller, ModulatedController],
    i_d: npt.NDArray[np.float64],
    i_q: npt.NDArray[np.float64],
    theta_e: npt.NDArray[np.float64],
    w_e: npt.NDArray[np.float64],
    i_d_ref: npt.NDArray[np.float64],
    i_q_ref: npt.NDArray[np.float64],
    applied: npt.NDArray[np.integer[Any]],
    decisions: int,
    warmup: int,
) -> dict[str, Any]: ...
def _null_decide(
    i_d: float,
    i_q: float,
    theta_e: float,
    w_e: float,
    i_d_ref: float,
    i_q_ref: float,
    applied: int,
) -> None: ...
def _build_info() -> dict[str, Any]: ...

# Vector instructions of single, full and IM (the same results at every level).
def simd_levels() -> list[str]: ...
def simd_level() -> str: ...
def set_simd_level(level: str) -> str: ...

# The environments of pmsm_fcs.envs, N drives stepped in one call.
@final
class CurrentEnvs:
    def __new__(
        cls,
        motor: Any,
        ts: float,
        w_m: float,
        i_d_ref: Optional[float],
        i_q_ref: Optional[float],
        ref_limit: float,
        random_start: bool,
        max_steps: int,
        cost: str,
        lambda_sw: float,
        current_limit: float,
        num_envs: int,
        action: str = "switching",
        task: str = "current",
        w_ref: Optional[float] = None,
        w_ref_limit: float = 1.0,
        t_load: float = 0.0,
    ) -> CurrentEnvs: ...
    @property
    def num_envs(self) -> int: ...
    def reset(
        self, seeds: Optional[Sequence[int]] = None, mask: Optional[Sequence[bool]] = None
    ) -> tuple[npt.NDArray[Any], ...]: ...
    def step(
        self, actions: Union[npt.NDArray[np.integer[Any]], npt.NDArray[np.float64]]
    ) -> tuple[npt.NDArray[Any], ...]: ...

# Modulated current control (spec "Modulated current controllers", "Modulators").
MODULATED_STRATEGIES: tuple[str, ...]
MODULATORS: tuple[str, ...]
VOLTAGE_LIMITS: tuple[str, ...]

@final
class ModulatedStep:
    @property
    def duty(self) -> tuple[float, float, float]: ...
    @property
    def u_dq(self) -> tuple[float, float]: ...
    @property
    def u_ab(self) -> tuple[float, float]: ...
    @property
    def limited(self) -> bool: ...

@final
class ModulatedController:
    def __new__(
        cls,
        motor: Any,
        ts: float = 30e-6,
        strategy: str = "foc",
        modulator: str = "svpwm",
        current_bandwidth: Optional[float] = None,
        kp: Optional[float] = None,
        ki: Optional[float] = None,
        voltage_limit: str = "hexagon",
    ) -> ModulatedController: ...
    def step(
        self,
        i_d: float,
        i_q: float,
        theta_e: float,
        w_e: float,
        i_d_ref: float,
        i_q_ref: float,
    ) -> ModulatedStep: ...
    def reset(self) -> None: ...
    @property
    def motor(self) -> MotorParams: ...
    @property
    def ts(self) -> float: ...
    @property
    def strategy(self) -> str: ...
    @property
    def modulator(self) -> str: ...
    @property
    def voltage_limit(self) -> str: ...
    @property
    def current_bandwidth(self) -> float: ...
    @property
    def gains(self) -> tuple[float, float]: ...
    @property
    def integral(self) -> tuple[float, float]: ...

def modulate(
    u_alpha: float, u_beta: float, vdc: float, modulator: str = "svpwm"
) -> tuple[float, float, float]: ...
