"""The paper's test scenarios as named, declarative presets (spec §9).

A :class:`Scenario` is data: a speed-reference profile in rpm, a load-torque profile in
N m, a duration, the steady :class:`Window` s where steady-state metrics are taken and the
load :class:`Event` s where the dip ``e_max`` and recovery time ``t_c`` are measured.
:meth:`Scenario.config` turns it into a :class:`pmsm_fcs.simulation.SimConfig` for a
given controller and sample time (30 us by default); every other
:class:`~pmsm_fcs.simulation.SimConfig` field (noise, sensor offsets, a mismatched
controller motor, ...) passes through as an override.

Every run starts at rest (``w_m = 0``, zero currents) with the speed reference stepped to
its value at ``t = 0``; the drive accelerates at the current limit and the windows start
after the start-up. :data:`PRESETS` holds the full-length versions, :data:`QUICK_PRESETS`
shorter ones (same events, shorter settling and windows) for ``reproduce --quick``.

The load of ``thd50hz`` is 2 N m, the load step of the paper's experiment (Table 4 does not
state its load). ``overcurrent`` is not in the paper: its speed steps ask for far more
than ``i_max`` (robustness). ``robustness`` is not in the paper either: one load
step (its dip) followed by a steady window under load, the run of the model-mismatch and
sensor-fault studies (:mod:`pmsm_fcs.experiments.robustness`). Nor is ``pareto``: the
operating point of ``steady``'s load window from the start, settled, then that window
(:mod:`pmsm_fcs.experiments.pareto`).

Settling and windows, and what each length is for (full presets; ``reproduce`` reads the
times of every run from ``timings``): a start from rest reaches 1000 rpm at the current
limit in about 0.15 s, so each first window or step comes at 0.2 to 0.5 s. Steady windows
are 0.4 s wherever a THD50 is compared (THD50 depends on the window length, see the
report's section 1; ``steady``'s zero-load window is 0.2 s: no THD there, only ripple).
After a 5 N m step, ``steady`` and ``robustness`` wait 0.6 s before their window and the
load events are followed for 1.2 s (0.6 s in ``robustness``): the paper's ESO gains put an
observer pole at -3.3 1/s (a 0.3 s time constant), and the report shows whether that row
has settled within this span, so these spans are part of the findings and are kept.
``pareto`` (not from rest, no step) settles 0.06 s: :data:`PARETO_SETTLE_S`.

References
----------
Paper Sect. 4 (Fig. 4, 5, Table 2) and Sect. 5 (Fig. 8, Tables 3 and 4); spec §9.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional

from ..errors import ParameterError
from ..simulation import SimConfig, Steps, rpm_to_rad_s

#: Band [rpm] around the reference that the speed must stay inside to count as recovered
#: (the recovery time t_c). Well above the steady speed ripple at 30 us (about 0.5 rpm
#: peak to peak) and 0.2 % of 1000 rpm.
SPEED_BAND_RPM = 2.0
#: Band for the torque-command recovery time, as a fraction of the load step: wider than
#: the command's own ripple (the speed ripple times the PI's kp, about +-0.07 N m at 30 us).
TORQUE_BAND_FRACTION = 0.10


@dataclass(frozen=True)
class Window:
    """A steady interval ``[t0, t1)`` where steady-state metrics are taken."""

    name: str
    t0: float
    t1: float


@dataclass(frozen=True)
class Event:
    """A load step at ``t_step``, evaluated until ``t_end`` (dip ``e_max``, recovery ``t_c``)."""

    name: str
    t_step: float
    t_end: float


@dataclass(frozen=True)
class Scenario:
    """One test of the paper: references, load, duration, and where to measure.

    Parameters
    ----------
    name, description : str
    speed_rpm : Steps
        Mechanical speed reference [rpm].
    load_nm : Steps
        Load torque [N m].
    t_end : float
        Duration [s].
    windows : tuple of Window
        Steady windows (the load must be constant inside each).
    events : tuple of Event
        Load steps (each ``t_step`` must be a change time of ``load_nm``).
    """

    name: str
    description: str
    speed_rpm: Steps
    load_nm: Steps
    t_end: float
    windows: tuple[Window, ...] = ()
    events: tuple[Event, ...] = ()

    def __post_init__(self) -> None:
        where = f"scenario {self.name!r}"
        if not (math.isfinite(self.t_end) and self.t_end > 0.0):
            raise ParameterError(f"{where}: t_end = {self.t_end!r} is not allowed: expected > 0")
        for w in self.windows:
            if not 0.0 <= w.t0 < w.t1 <= self.t_end:
                raise ParameterError(
                    f"{where}: window {w.name!r} = [{w.t0}, {w.t1}) is not allowed: expected "
                    f"0 <= t0 < t1 <= t_end = {self.t_end}"
                )
            if any(w.t0 < t < w.t1 for t, _ in self.load_nm.changes + self.speed_rpm.changes):
                raise ParameterError(
                    f"{where}: window {w.name!r} = [{w.t0}, {w.t1}) is not allowed: the load "
                    "and the speed reference must be constant inside a steady window"
                )
        load_times = [t for t, _ in self.load_nm.changes]
        for e in self.events:
            if e.t_step not in load_times or not e.t_step < e.t_end <= self.t_end:
                raise ParameterError(
                    f"{where}: event {e.name!r} at {e.t_step} s is not allowed: expected a "
                    f"load change time (one of {load_times}) and t_step < t_end <= {self.t_end}"
                )
        names = [w.name for w in self.windows] + [e.name for e in self.events]
        if len(set(names)) != len(names):
            raise ParameterError(f"{where}: window and event names {names} must be unique")

    def load_at(self, t: float) -> float:
        """Load torque [N m] at time ``t``."""
        return self.load_nm.value_at(t)

    def speed_rpm_at(self, t: float) -> float:
        """Speed reference [rpm] at time ``t``."""
        return self.speed_rpm.value_at(t)

    def f1_hz(self, window: Window, pole_pairs: int) -> float:
        """Electrical fundamental frequency in a window [Hz]: ``p n / 60``."""
        return pole_pairs * abs(self.speed_rpm_at(window.t0)) / 60.0

    def config(
        self,
        motor: Any = None,
        strategy: str = "im",
        horizon: Optional[int] = None,
        speed_loop: str = "pi",
        ts: float = 30e-6,
        **overrides: Any,
    ) -> SimConfig:
        """The :class:`SimConfig` of this scenario for one controller (SI units inside).

        ``motor`` defaults to :meth:`pmsm_fcs.MotorParams.paper`; ``overrides`` are any
        other :class:`SimConfig` fields (``eso``, ``controller_motor``, noise, ...).
        """
        if motor is None:
            from .. import _core

            motor = _core.MotorParams.paper()
        w_ref = Steps(
            rpm_to_rad_s(self.speed_rpm.initial),
            tuple((t, rpm_to_rad_s(v)) for t, v in self.speed_rpm.changes),
        )
        return SimConfig(
            motor=motor,
            strategy=strategy,
            horizon=horizon,
            speed_loop=speed_loop,
            ts=ts,
            w_ref=w_ref,
            t_load=self.load_nm,
            t_end=self.t_end,
            # The paper's speed loop saturates iq* at i_max itself (the simulator's default
            # limit is below it, docs/conventions.md): stated, so the numbers stay the paper's.
            **{
                "label": self.name,
                "i_q_limit": (overrides.get("controller_motor") or motor).i_max,
                **overrides,
            },
        )

    def to_dict(self) -> dict[str, Any]:
        """The scenario as JSON-able data."""
        return {
            "name": self.name,
            "description": self.description,
            "speed_rpm": self.speed_rpm.to_dict(),
            "load_nm": self.load_nm.to_dict(),
            "t_end": self.t_end,
            "windows": [[w.name, w.t0, w.t1] for w in self.windows],
            "events": [[e.name, e.t_step, e.t_end] for e in self.events],
        }


def _steady(t_load: float, t_end: float, w0: float, w1: float) -> Scenario:
    return Scenario(
        name="steady",
        description="1000 rpm; windows at zero load and at 5 N m (paper Fig. 4, Table 2)",
        speed_rpm=Steps(1000.0),
        load_nm=Steps(0.0, ((t_load, 5.0),)),
        t_end=t_end,
        windows=(Window("no_load", w0, t_load), Window("load", t_end - w1, t_end)),
    )


def _load_step(t_on: float, t_off: float, t_end: float) -> Scenario:
    return Scenario(
        name="load_step",
        description="1000 rpm; load 0 -> 5 -> 0 N m (paper Fig. 5)",
        speed_rpm=Steps(1000.0),
        load_nm=Steps(0.0, ((t_on, 5.0), (t_off, 0.0))),
        t_end=t_end,
        events=(Event("step_up", t_on, t_off), Event("step_down", t_off, t_end)),
    )


def _experiment(t_on: float, t_end: float, w0: float) -> Scenario:
    return Scenario(
        name="experiment",
        description="1000 rpm; load 0 -> 2 N m (paper Fig. 7-8, Table 3)",
        speed_rpm=Steps(1000.0),
        load_nm=Steps(0.0, ((t_on, 2.0),)),
        t_end=t_end,
        windows=(Window("no_load", w0, t_on),),
        events=(Event("step_up", t_on, t_end),),
    )


def _thd50hz(t_end: float, w: float) -> Scenario:
    return Scenario(
        name="thd50hz",
        description="750 rpm (50 Hz with p = 4) at 2 N m (paper Table 4)",
        speed_rpm=Steps(750.0),
        load_nm=Steps(2.0),
        t_end=t_end,
        windows=(Window("load", t_end - w, t_end),),
    )


def _robustness(t_on: float, t_event: float, t_end: float) -> Scenario:
    return Scenario(
        name="robustness",
        description="1000 rpm; load 0 -> 5 N m: the step's dip, then steady metrics under load "
        "(model mismatch and sensor faults, not in the paper)",
        speed_rpm=Steps(1000.0),
        load_nm=Steps(0.0, ((t_on, 5.0),)),
        t_end=t_end,
        windows=(Window("load", t_event, t_end),),
        events=(Event("step_up", t_on, t_event),),
    )


def _pareto(settle: float, window: float) -> Scenario:
    return Scenario(
        name="pareto",
        description="1000 rpm at 5 N m from the start, started at that operating point: the "
        "steady window of the THD-against-switching-frequency study (not in the paper)",
        speed_rpm=Steps(1000.0),
        load_nm=Steps(5.0),
        t_end=settle + window,
        windows=(Window("load", settle, settle + window),),
    )


def _overcurrent(t_end: float) -> Scenario:
    return Scenario(
        name="overcurrent",
        description="0 -> 1500 -> -1500 rpm at 5 N m: the speed loop asks for more than i_max",
        speed_rpm=Steps(1500.0, ((0.5 * t_end, -1500.0),)),
        load_nm=Steps(5.0),
        t_end=t_end,
    )


#: Settling before the window of ``pareto`` [s]. Its runs start at the operating point
#: (speed and q current of 5 N m; the speed loop's integrator from zero), so what settles
#: is the integrator taking up the load. Measured (every curve of the study at Ts = 10 and
#: 80 us, c = 0 and 0.8, 4 members): back within the 2 rpm hold band after at most 0.041 s,
#: and within 0.5 rpm after 0.051 s at 10 us (at longer Ts the ripple itself is wider);
#: 0.06 s covers both. The window keeps the length of ``steady``'s (0.4 s; quick 0.15 s):
#: THD50 depends on it (the broadband ripple leaks into the harmonic bins; halving the
#: window raised THD50 by 7 to 11 % in a test), so the study stays comparable with the
#: report's section 1.
PARETO_SETTLE_S = 0.06
#: The full-length scenarios (``reproduce``).
PRESETS: dict[str, Scenario] = {
    s.name: s
    for s in (
        _steady(t_load=0.5, t_end=1.5, w0=0.3, w1=0.4),
        _load_step(t_on=0.4, t_off=1.6, t_end=2.8),
        _experiment(t_on=0.4, t_end=1.6, w0=0.2),
        _thd50hz(t_end=1.0, w=0.4),
        _overcurrent(t_end=0.8),
        _robustness(t_on=0.4, t_event=1.0, t_end=1.4),
        _pareto(settle=PARETO_SETTLE_S, window=0.4),
    )
}
#: Shorter versions (``reproduce --quick``, tests): same events, less settling.
QUICK_PRESETS: dict[str, Scenario] = {
    s.name: s
    for s in (
        _steady(t_load=0.3, t_end=0.6, w0=0.2, w1=0.15),
        _load_step(t_on=0.25, t_off=0.65, t_end=1.05),
        _experiment(t_on=0.25, t_end=0.65, w0=0.15),
        _thd50hz(t_end=0.45, w=0.2),
        _overcurrent(t_end=0.5),
        _robustness(t_on=0.25, t_event=0.5, t_end=0.65),
        _pareto(settle=PARETO_SETTLE_S, window=0.15),
    )
}


def names() -> tuple[str, ...]:
    """The names of the presets."""
    return tuple(PRESETS)


def get(name: str, quick: bool = False) -> Scenario:
    """The preset called ``name`` (its quick variant with ``quick=True``)."""
    table = QUICK_PRESETS if quick else PRESETS
    if name not in table:
        raise ParameterError(
            f"scenario = {name!r} is not allowed: expected one of {', '.join(table)}"
        )
    return table[name]


__all__ = ["PRESETS", "QUICK_PRESETS", "Event", "Scenario", "Window", "get", "names"]
