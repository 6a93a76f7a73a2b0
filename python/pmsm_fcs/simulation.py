"""Closed-loop simulation of an FCS-MPC drive: configuration in, results out.

:func:`run` simulates one drive described by a :class:`SimConfig`; :func:`run_batch`
simulates B drives at once (one :class:`pmsm_fcs.Controller` through ``decide_batch``, one
:class:`pmsm_fcs.plant.Plant` with ``batch=B``) and returns exactly what B separate calls of
:func:`run` would return. Both are pure functions of their configuration: the same
configuration gives bit-identical results.

The loop, at every sample instant ``t_k = k ts`` (k = 0 .. K-1), in this order:

1. **Measure** the plant's ``i_d, i_q, w_m, theta_e`` at ``t_k``. Without noise or offsets
   the measurement is the plant state itself. With them, the phase currents are formed from
   the true dq currents (inverse Park/Clarke, true angle), each phase gets its sensor
   offset and seeded Gaussian noise, and the measured angle (true angle plus noise) takes
   them back to dq; the speed gets its own noise.
2. **Speed loop**, when ``k % speed_divider == 0``: ``iq* = loop.output(...)`` then
   ``loop.update(...)`` with that (saturated) ``iq*``; ``id* = 0``. Both references are held
   until the next speed-loop instant. The speed loop runs on the measured speed at
   ``t_k`` with the reference ``w*(t_k)``.
3. **Decide**: ``ctrl.decide(i_d, i_q, theta_e, p w_m, id*, iq*, u(k))`` where ``u(k)`` is
   the state the inverter holds during ``[t_k, t_{k+1})``: the decision made at ``k-1``
   (``u(0)`` is V0). The new decision becomes ``u(k+1)``: one period of computation delay.
4. **Log** the true state at ``t_k``, ``u(k)``, the references and the decision's
   evaluation count and flags.
5. **Integrate** the plant over ``[t_k, t_{k+1})`` with the alpha-beta voltage of ``u(k)``
   held and the load ``T_L(t_k)`` held.

So ``state[k]`` in the results is the state applied during ``[t_k, t_{k+1})`` and equals
the decision made at ``k-1``; ``evaluations[k]``, ``limited[k]`` and ``fault[k]`` describe
the decision made at ``k`` (applied from ``k+1``).

Speed-loop tuning (SPEC 6). Both loops are tuned from one bandwidth ``alpha`` [rad/s] and
the controller's model of the motor (so a wrong J is a wrong tuning, as in a real drive):

- PI (:meth:`pmsm_fcs.SpeedPi.from_bandwidth`): ``kp = 2 alpha k``, ``ki = alpha^2 k`` with
  ``k = 2 J / (3 p psi_f)``, which puts both closed-loop poles of the speed loop (current
  loop taken as ideal) at ``-alpha``.
- ESO (:meth:`pmsm_fcs.Eso.paper` / :meth:`pmsm_fcs.Eso.from_bandwidth`): ``kp = k alpha``;
  with the disturbance compensated the loop is first order with its pole at ``-alpha``
  (paper eq. 24). Observer gains: the paper's ``b1 = 1200, b2 = 4000`` (preset ``"paper"``)
  or ``b1 = 2 w0, b2 = w0^2`` (preset ``"bandwidth"``). The observer starts at
  ``z1 = measured speed``, ``z2 = 0``.

The default ``alpha = 2 pi 20 Hz`` is an engineering choice, not fitted to the paper: it
is a common speed-loop bandwidth for a servo of this size, two decades below the current
loop (FCS-MPC tracks a current step within a few 30 us periods) and a factor of about 26
below the speed-loop sampling rate (10 x 30 us = 300 us, ``alpha T = 0.038``), so the
forward-Euler discretisation costs little phase.

References
----------
Paper eq. 1-3 (plant), 4-7 (prediction and delay compensation), 22-24 (ESO); SPEC 3, 6, 7.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any, Callable, Optional, Union

import numpy as np

from . import _core
from .errors import ParameterError

TWO_PI = 2.0 * math.pi
#: Default speed-loop bandwidth [rad/s] for PI and ESO alike (see the module docstring).
DEFAULT_ALPHA = TWO_PI * 20.0
#: Default observer bandwidth of the ``"bandwidth"`` ESO preset [rad/s]: five times alpha,
#: the usual rule that the observer is several times faster than the loop it serves.
DEFAULT_ESO_W0 = 5.0 * DEFAULT_ALPHA
SPEED_LOOPS = ("pi", "eso", "none")
ESO_PRESETS = ("paper", "bandwidth")


def rpm_to_rad_s(rpm: float) -> float:
    """Mechanical speed in rpm to rad/s."""
    return rpm * TWO_PI / 60.0


def rad_s_to_rpm(w: Any) -> Any:
    """Mechanical speed in rad/s to rpm (scalars or arrays)."""
    return w * (60.0 / TWO_PI)


@dataclass(frozen=True)
class Steps:
    """A piecewise-constant profile: ``initial``, then ``value`` from each change time on.

    Parameters
    ----------
    initial : float
        Value before the first change.
    changes : sequence of (t, value)
        Change times [s] (strictly increasing, >= 0) and the value from that time on.
    """

    initial: float = 0.0
    changes: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        changes = tuple((float(t), float(v)) for t, v in self.changes)
        object.__setattr__(self, "changes", changes)
        if not math.isfinite(self.initial):
            raise ParameterError(f"initial = {self.initial!r} is not allowed: expected finite")
        last = -math.inf
        for t, v in changes:
            if not (math.isfinite(t) and t >= 0.0 and t > last and math.isfinite(v)):
                raise ParameterError(
                    f"changes = {changes!r} is not allowed: expected (t, value) pairs with "
                    "finite values and strictly increasing times t >= 0"
                )
            last = t

    def __call__(self, t: Any) -> np.ndarray:
        """The profile at time(s) ``t``: the last change with ``t_change <= t`` wins."""
        values = np.array([self.initial] + [v for _, v in self.changes])
        times = np.array([c for c, _ in self.changes])
        return values[np.searchsorted(times, np.asarray(t, dtype=float), side="right")]

    def value_at(self, t: float) -> float:
        """The profile at one time ``t`` as a float."""
        return float(self(t))

    def to_dict(self) -> dict[str, Any]:
        """The profile as JSON-able data."""
        return {
            "kind": "steps",
            "initial": self.initial,
            "changes": [list(c) for c in self.changes],
        }


Profile = Union[Steps, Callable[[Any], Any], float]


def sample_profile(profile: Profile, t: np.ndarray, name: str) -> np.ndarray:
    """Evaluate a profile (Steps, constant, or function of t) at the sample instants ``t``."""
    if isinstance(profile, (int, float)):
        out = np.full(t.shape, float(profile))
    elif isinstance(profile, Steps):
        out = profile(t)
    elif callable(profile):
        try:
            out = np.broadcast_to(np.asarray(profile(t), dtype=float), t.shape).copy()
        except (TypeError, ValueError):
            # A scalar function (e.g. with an ``if`` on t): evaluate instant by instant.
            out = np.array([float(profile(float(x))) for x in t])
    else:
        raise ParameterError(
            f"{name} = {profile!r} is not allowed: expected a number, a Steps profile or a "
            "function of time"
        )
    if not np.all(np.isfinite(out)):
        raise ParameterError(f"{name} gives non-finite values: expected finite everywhere")
    return out


def _profile_dict(profile: Profile) -> Any:
    if isinstance(profile, Steps):
        return profile.to_dict()
    if isinstance(profile, (int, float)):
        return float(profile)
    return {"kind": "function", "repr": repr(profile)}


@dataclass(frozen=True)
class SimConfig:
    """Everything one closed-loop run depends on (SI units; speeds are mechanical rad/s).

    Parameters
    ----------
    motor : MotorParams
        The simulated plant.
    controller_motor : MotorParams, optional
        The controllers' (current and speed loop) model of the motor; default ``motor``.
        Set it to study parameter mismatch.
    ts : float
        Control period [s].
    strategy, horizon, im_cost, lambda_sw, angle_offset
        Passed to :class:`pmsm_fcs.Controller`.
    speed_loop : {"pi", "eso", "none"}
        Speed controller; ``"none"`` takes ``iq*`` from ``i_q_ref`` (e.g. with held speed).
    eso : {"paper", "bandwidth"}
        ESO gains: the paper's ``b1 = 1200, b2 = 4000`` or ``b1 = 2 w0, b2 = w0^2``.
    eso_w0 : float
        Observer bandwidth [rad/s] of the ``"bandwidth"`` preset.
    alpha : float
        Speed-loop bandwidth [rad/s] for PI and ESO (module docstring).
    speed_divider : int
        The speed loop runs every ``speed_divider`` control periods.
    w_ref, t_load, i_q_ref
        Speed reference [rad/s], load torque [N m] and (for ``speed_loop="none"``) q-current
        reference [A]: a number, a :class:`Steps` profile or a function of t.
    t_end : float
        Simulated time [s]; ``K = round(t_end / ts)`` periods.
    current_noise_std, speed_noise_std, angle_noise_std : float
        Standard deviation of Gaussian measurement noise on each phase current [A], the
        speed [rad/s] and the electrical angle [rad].
    current_offset : (float, float, float)
        Offset of the phase-a, b, c current sensors [A].
    seed : int
        Seed of the measurement noise (a run's noise depends on nothing else).
    held_speed : bool
        Impose the speed (dynamometer): the plant keeps ``w_m0``.
    w_m0, i_d0, i_q0, theta_e0 : float
        Initial plant state.
    substeps : int
        Integration substeps per period of the free-speed plant.
    """

    motor: Any
    controller_motor: Any = None
    ts: float = 30e-6
    strategy: str = "im"
    horizon: Optional[int] = None
    im_cost: str = "terminal"
    lambda_sw: float = 0.0
    angle_offset: float = 0.0
    speed_loop: str = "pi"
    eso: str = "paper"
    eso_w0: float = DEFAULT_ESO_W0
    alpha: float = DEFAULT_ALPHA
    speed_divider: int = 10
    w_ref: Profile = 0.0
    t_load: Profile = 0.0
    i_q_ref: Profile = 0.0
    t_end: float = 0.1
    current_noise_std: float = 0.0
    speed_noise_std: float = 0.0
    angle_noise_std: float = 0.0
    current_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    seed: int = 0
    held_speed: bool = False
    w_m0: float = 0.0
    i_d0: float = 0.0
    i_q0: float = 0.0
    theta_e0: float = 0.0
    substeps: int = 4
    label: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        if self.controller_motor is None:
            object.__setattr__(self, "controller_motor", self.motor)
        object.__setattr__(self, "current_offset", tuple(float(x) for x in self.current_offset))
        _check_positive("ts", self.ts)
        _check_positive("t_end", self.t_end)
        if self.t_end < self.ts:
            raise ParameterError(
                f"t_end = {self.t_end!r} is not allowed: expected at least one period "
                f"(ts = {self.ts!r})"
            )
        if self.speed_loop not in SPEED_LOOPS:
            raise ParameterError(
                f"speed_loop = {self.speed_loop!r} is not allowed: expected one of {SPEED_LOOPS}"
            )
        if self.eso not in ESO_PRESETS:
            raise ParameterError(
                f"eso = {self.eso!r} is not allowed: expected one of {ESO_PRESETS}"
            )
        _check_positive("alpha", self.alpha)
        _check_positive("eso_w0", self.eso_w0)
        for name in ("speed_divider", "substeps", "seed"):
            value = getattr(self, name)
            low = 0 if name == "seed" else 1
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ParameterError(
                    f"{name} = {value!r} is not allowed: expected an integer >= {low}"
                )
        for name in ("current_noise_std", "speed_noise_std", "angle_noise_std"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(f"{name} = {value!r} is not allowed: expected finite >= 0")
        if len(self.current_offset) != 3 or not all(map(math.isfinite, self.current_offset)):
            raise ParameterError(
                f"current_offset = {self.current_offset!r} is not allowed: expected three "
                "finite numbers (phases a, b, c)"
            )
        for name in ("w_m0", "i_d0", "i_q0", "theta_e0"):
            if not math.isfinite(getattr(self, name)):
                raise ParameterError(
                    f"{name} = {getattr(self, name)!r} is not allowed: expected finite"
                )
        # The controller validates strategy, horizon, im_cost, lambda_sw and angle_offset.
        self.controller()

    @property
    def n_periods(self) -> int:
        """Number of control periods K simulated."""
        return max(1, int(round(self.t_end / self.ts)))

    @property
    def noisy(self) -> bool:
        """Whether the measurement differs from the plant state (noise or offsets)."""
        return (
            self.current_noise_std > 0.0
            or self.speed_noise_std > 0.0
            or self.angle_noise_std > 0.0
            or any(x != 0.0 for x in self.current_offset)
        )

    def replace(self, **changes: Any) -> SimConfig:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def controller(self) -> Any:
        """The current controller this configuration describes."""
        return _core.Controller(
            self.controller_motor,
            ts=self.ts,
            strategy=self.strategy,
            horizon=self.horizon,
            lambda_sw=self.lambda_sw,
            im_cost=self.im_cost,
            angle_offset=self.angle_offset,
        )

    def speed_controller(self) -> Any:
        """A fresh speed controller (PI or ESO) tuned from the controller's motor model."""
        ts_speed = self.speed_divider * self.ts
        m = self.controller_motor
        if self.speed_loop == "pi":
            return _core.SpeedPi.from_bandwidth(m, ts_speed, self.alpha)
        if self.speed_loop == "eso":
            if self.eso == "paper":
                return _core.Eso.paper(m, ts_speed, self.alpha)
            return _core.Eso.from_bandwidth(m, ts_speed, self.eso_w0, self.alpha)
        return None

    def to_dict(self) -> dict[str, Any]:
        """The configuration as plain JSON-able data (the results' metadata)."""
        out: dict[str, Any] = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in ("motor", "controller_motor"):
                v = v.to_dict()
            elif f.name in ("w_ref", "t_load", "i_q_ref"):
                v = _profile_dict(v)
            elif isinstance(v, tuple):
                v = list(v)
            out[f.name] = v
        out["horizon"] = self.controller().horizon
        return out


def _check_positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise ParameterError(f"{name} = {value!r} is not allowed: expected a finite number > 0")


#: Logged arrays of a run, in the column order of :meth:`Results.save_csv`.
RESULT_FIELDS = (
    "t", "i_d", "i_q", "i_a", "i_b", "i_c", "w_m", "theta_e", "T_e", "T_L", "state",
    "i_d_ref", "i_q_ref", "w_ref", "evaluations", "limited", "fault",
)  # fmt: skip


@dataclass
class Results:
    """One closed-loop run: numpy arrays of length K, sampled at ``t_k = k ts``.

    ``i_*``, ``w_m`` [rad/s], ``theta_e``, ``T_e`` are the true plant quantities at ``t_k``
    (phase currents by inverse Park/Clarke); ``T_L`` is the load held over the period;
    ``state`` the switching state applied during ``[t_k, t_{k+1})`` (the decision of
    ``k-1``); ``i_d_ref``, ``i_q_ref``, ``w_ref`` the references in force at ``t_k``;
    ``evaluations`` (total over the levels), ``limited`` and ``fault`` belong to the
    decision made at ``t_k``. ``metadata`` is the configuration (:meth:`SimConfig.to_dict`).
    """

    t: np.ndarray
    i_d: np.ndarray
    i_q: np.ndarray
    i_a: np.ndarray
    i_b: np.ndarray
    i_c: np.ndarray
    w_m: np.ndarray
    theta_e: np.ndarray
    T_e: np.ndarray
    T_L: np.ndarray
    state: np.ndarray
    i_d_ref: np.ndarray
    i_q_ref: np.ndarray
    w_ref: np.ndarray
    evaluations: np.ndarray
    limited: np.ndarray
    fault: np.ndarray
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def ts(self) -> float:
        """The control period of the run [s]."""
        return float(self.metadata["ts"])

    def __len__(self) -> int:
        return len(self.t)

    def arrays(self) -> dict[str, np.ndarray]:
        """The logged arrays by name, in :data:`RESULT_FIELDS` order."""
        return {name: getattr(self, name) for name in RESULT_FIELDS}

    def window(self, t0: float, t1: float) -> Results:
        """The samples with ``t0 <= t < t1`` (metadata gains ``"window": [t0, t1]``)."""
        if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
            raise ParameterError(f"window ({t0!r}, {t1!r}) is not allowed: expected finite t0 < t1")
        keep = (self.t >= t0 - 1e-12) & (self.t < t1 - 1e-12)
        if not keep.any():
            raise ParameterError(
                f"window ({t0!r}, {t1!r}) is not allowed: no samples there (the run covers "
                f"{self.t[0]!r} to {self.t[-1]!r} s)"
            )
        meta = dict(self.metadata, window=[t0, t1])
        return Results(**{k: v[keep] for k, v in self.arrays().items()}, metadata=meta)

    def save_npz(self, path: Any) -> None:
        """Write the arrays and the metadata (as a JSON string ``metadata``) to ``path``."""
        data: dict[str, Any] = dict(self.arrays(), metadata=np.array(json.dumps(self.metadata)))
        np.savez(path, **data)

    @classmethod
    def load_npz(cls, path: Any) -> Results:
        """Read what :meth:`save_npz` wrote."""
        with np.load(path) as data:
            arrays = {name: data[name] for name in RESULT_FIELDS}
            meta = json.loads(str(data["metadata"]))
        return cls(**arrays, metadata=meta)

    def save_csv(self, path: Any) -> None:
        """Write one row per sample; the first line is ``# metadata: {json}``."""
        arrays = self.arrays()
        with open(path, "w", newline="") as fh:
            fh.write("# metadata: " + json.dumps(self.metadata) + "\n")
            writer = csv.writer(fh)
            writer.writerow(RESULT_FIELDS)
            columns = [
                a.astype(int).tolist() if a.dtype.kind in "bui" else [repr(x) for x in a.tolist()]
                for a in arrays.values()
            ]
            writer.writerows(zip(*columns))


def run(config: SimConfig, progress: Optional[Callable[[int], None]] = None) -> Results:
    """Simulate one closed-loop run (see the module docstring for the loop).

    Parameters
    ----------
    config : SimConfig
    progress : callable, optional
        Called now and then with the number of periods simulated since the last call.
    """
    return run_batch([config], progress)[0]


#: Configuration fields that every drive of one batch must share (one controller, one plant).
SHARED = (
    "controller_motor", "ts", "strategy", "horizon", "im_cost", "lambda_sw",
    "angle_offset", "speed_divider", "held_speed", "substeps",
)  # fmt: skip
_NOISE_CHUNK = 4096


def check_shared(configs: Sequence[SimConfig]) -> None:
    """Raise :class:`ParameterError` unless every config shares the :data:`SHARED` fields
    of the first (one controller and one plant kind serve a whole batch)."""
    first = configs[0]
    for i, c in enumerate(configs):
        for name in SHARED:
            if getattr(c, name) != getattr(first, name):
                raise ParameterError(
                    f"configs[{i}].{name} = {getattr(c, name)!r} is not allowed in this batch: "
                    f"every drive must share {name} = {getattr(first, name)!r}"
                )


_REPORT_EVERY = 2048


def run_batch(
    configs: Sequence[SimConfig], progress: Optional[Callable[[int], None]] = None
) -> list[Results]:
    """Simulate B drives at once; element b equals ``run(configs[b])``.

    Bit for bit, as long as numpy's sin/cos round like the math module's (the plant's
    one-drive path uses plain floats); they do on the machines tested, see
    ``tests/test_simulation.py::test_batch_equals_single_runs_bit_for_bit``.

    The drives must share the fields in :data:`SHARED` (one controller, one integrator);
    everything else (plant parameters, speed loop and its tuning, references, load, noise,
    initial state, ``t_end``) may differ. Runs go to the longest ``t_end``; shorter ones are cut.
    """
    from .plant import Plant

    configs = list(configs)
    if not configs or not all(isinstance(c, SimConfig) for c in configs):
        raise ParameterError(
            f"configs = {configs!r} is not allowed: expected a non-empty sequence of SimConfig"
        )
    first = configs[0]
    check_shared(configs)
    n_drives = len(configs)
    n_max = max(c.n_periods for c in configs)
    ts, div = first.ts, first.speed_divider
    ctrl = first.controller()
    p_ctrl = float(first.controller_motor.p)
    t = np.arange(n_max) * ts
    w_ref = np.stack([sample_profile(c.w_ref, t, "w_ref") for c in configs], axis=1)
    t_load = np.stack([sample_profile(c.t_load, t, "t_load") for c in configs], axis=1)
    iq_prof = np.stack([sample_profile(c.i_q_ref, t, "i_q_ref") for c in configs], axis=1)
    loops = [c.speed_controller() for c in configs]
    sensors = _Sensors(configs, n_max)

    motors = [c.motor for c in configs]
    plant = Plant(motors, batch=n_drives, substeps=first.substeps, held_speed=first.held_speed)
    plant.reset(
        i_d=np.array([c.i_d0 for c in configs]),
        i_q=np.array([c.i_q0 for c in configs]),
        w_m=np.array([c.w_m0 for c in configs]),
        theta_e=np.array([c.theta_e0 for c in configs]),
    )

    log = _Log(n_max, n_drives, ctrl.horizon)
    applied = np.zeros(n_drives, dtype=np.uint8)  # u(0) = V0
    i_d_ref = np.zeros(n_drives)
    i_q_ref = np.zeros(n_drives)
    reported = 0
    for k in range(n_max):
        x = plant.state
        # 1. Measure at t_k.
        m_id, m_iq, m_th, m_wm = sensors.measure(k, x.i_d, x.i_q, x.theta_e, x.w_m)
        # 2. Speed loop every `div` periods; references held in between.
        if k % div == 0:
            for b, loop in enumerate(loops):
                i_q_ref[b] = _speed_step(
                    loop, k, float(w_ref[k, b]), float(m_wm[b]), float(iq_prof[k, b])
                )
        # 3. Decide with u(k), the state the inverter holds during [t_k, t_{k+1}).
        d = ctrl.decide_batch(
            m_id, m_iq, m_th, p_ctrl * m_wm, i_d_ref, i_q_ref, applied, details=True
        )
        # 4. Log the true state at t_k.
        log.record(k, x, applied, i_q_ref, d)
        # 5. Integrate over the period with u(k) held; the decision becomes u(k+1).
        if n_drives == 1:  # the plant's plain-float path
            plant.step_state(int(applied[0]), ts, float(t_load[k, 0]))
        else:
            plant.step_state(applied, ts, t_load[k])
        applied = d["state"]
        if progress is not None and (k + 1 - reported >= _REPORT_EVERY or k + 1 == n_max):
            progress(k + 1 - reported)
            reported = k + 1
    return [log.results(b, c, t, w_ref[:, b], t_load[:, b]) for b, c in enumerate(configs)]


def _speed_step(loop: Any, k: int, w_ref: float, w_m: float, iq_profile: float) -> float:
    """One speed-loop instant: output with the current state, then update with it."""
    if loop is None:
        return iq_profile
    if isinstance(loop, _core.SpeedPi):
        i_q_ref = loop.output(w_ref, w_m)
        loop.update(w_ref, w_m, i_q_ref)
        return i_q_ref
    if k == 0:
        loop.reset(w_m, 0.0)
    i_q_ref = loop.output(w_ref)
    loop.update(w_m, i_q_ref)
    return i_q_ref


class _Sensors:
    """Measurement noise and offsets, one seeded generator per drive.

    Each drive draws five standard normals per period (phase a, b, c currents, speed,
    angle) from ``numpy.random.default_rng(seed)``, in chunks, so its noise depends on its
    own seed only, not on the batch it runs in.
    """

    def __init__(self, configs: Sequence[SimConfig], n_periods: int) -> None:
        self.noisy = np.array([c.noisy for c in configs])
        self.any = bool(self.noisy.any())
        if not self.any:
            return
        self.rngs = [np.random.default_rng(c.seed) for c in configs]
        self.std = np.array(
            [[c.current_noise_std] * 3 + [c.speed_noise_std, c.angle_noise_std] for c in configs]
        )
        self.offset = np.array([c.current_offset for c in configs])
        self.n_periods = n_periods
        self.chunk = np.zeros((0, len(configs), 5))
        self.start = 0

    def measure(self, k: int, i_d: Any, i_q: Any, theta_e: Any, w_m: Any) -> tuple[Any, ...]:
        if not self.any:
            return i_d, i_q, theta_e, w_m
        from .transforms import ab_to_dq, abc_to_ab, dq_to_abc

        if k - self.start >= len(self.chunk):
            n = min(_NOISE_CHUNK, self.n_periods - k)
            self.chunk = np.stack([g.standard_normal((n, 5)) for g in self.rngs], axis=1)
            self.start = k
        z = self.chunk[k - self.start] * self.std
        th = theta_e + z[:, 4]
        i_a, i_b, i_c = dq_to_abc(i_d, i_q, theta_e)
        i_al, i_be = abc_to_ab(
            i_a + self.offset[:, 0] + z[:, 0],
            i_b + self.offset[:, 1] + z[:, 1],
            i_c + self.offset[:, 2] + z[:, 2],
        )
        m_id, m_iq = ab_to_dq(i_al, i_be, th)
        keep = self.noisy
        return (
            np.ascontiguousarray(np.where(keep, m_id, i_d)),
            np.ascontiguousarray(np.where(keep, m_iq, i_q)),
            np.ascontiguousarray(np.where(keep, th, theta_e)),
            np.ascontiguousarray(np.where(keep, w_m + z[:, 3], w_m)),
        )


class _Log:
    """The per-period arrays of a batch run, shape (K, B); cut into Results per drive."""

    def __init__(self, n_periods: int, n_drives: int, horizon: int) -> None:
        shape = (n_periods, n_drives)
        self.i_d, self.i_q, self.w_m, self.theta_e, self.i_q_ref = (
            np.empty(shape) for _ in "12345"
        )
        self.state = np.empty(shape, dtype=np.uint8)
        self.evaluations = np.empty(shape + (horizon,), dtype=np.int64)  # per level
        self.limited = np.empty(shape, dtype=bool)
        self.fault = np.empty(shape, dtype=bool)

    def record(self, k: int, x: Any, applied: np.ndarray, i_q_ref: np.ndarray, d: dict) -> None:
        self.i_d[k], self.i_q[k], self.w_m[k], self.theta_e[k] = x.i_d, x.i_q, x.w_m, x.theta_e
        self.state[k], self.i_q_ref[k] = applied, i_q_ref
        self.evaluations[k], self.limited[k], self.fault[k] = (
            d["evaluations"],
            d["limited"],
            d["fault"],
        )

    def results(self, b: int, c: SimConfig, t: np.ndarray, w_ref: np.ndarray,
                t_load: np.ndarray) -> Results:  # fmt: skip
        from .transforms import dq_to_abc

        n = c.n_periods
        names = ("i_d", "i_q", "w_m", "theta_e", "i_q_ref", "state", "limited", "fault")
        col = {k: np.ascontiguousarray(getattr(self, k)[:n, b]) for k in names}
        i_a, i_b, i_c = dq_to_abc(col["i_d"], col["i_q"], col["theta_e"])
        m = c.motor  # eq. 3, from the logged currents
        t_e = 1.5 * m.p * (m.psi_f * col["i_q"] + (m.ld - m.lq) * col["i_d"] * col["i_q"])
        return Results(
            t=t[:n].copy(),
            i_a=np.asarray(i_a),
            i_b=np.asarray(i_b),
            i_c=np.asarray(i_c),
            T_e=t_e,
            T_L=t_load[:n].copy(),
            i_d_ref=np.zeros(n),
            w_ref=w_ref[:n].copy(),
            evaluations=self.evaluations[:n, b].sum(axis=1),
            metadata=c.to_dict(),
            **col,
        )
