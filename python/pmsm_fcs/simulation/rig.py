"""The rig model: one named, stated model of a drive test bench, as simulation keywords.

The paper (Section 5) names its bench: a dSPACE 1103 board, a 3 kW FSBB30CH60C Smart
Power Module inverter (10 A rated), LEM LAH 25-NP current sensors, a 300 V DC supply, a
30 us control period. It states neither its encoder, its ADC range, its dead time nor its
sensor noise, so :class:`RigModel` takes them from the classes of parts it names (below)
and says so. Every field is a keyword of :class:`pmsm_fcs.SimConfig`
(:meth:`RigModel.keywords`), read by the one measurement model in ``rust/sim``
(``rig.rs``, ``sensors.rs``; spec, "The rig model").

What the simulation already models, and what the rig adds (``RigModel.describe``):

- **computation delay**: every run has the one-period delay (the decision made at ``t_k``
  from the samples at ``t_k`` is applied over ``[t_{k+1}, t_{k+2})``; paper Section 3),
  which is the dSPACE's sample-compute-update cycle with the sampling at the start of the
  period. The rig adds no fractional delay (sampling synchronous with the period start);
- **dead time**: :attr:`dead_time` on the edges plant (exists; spec, "The edges plant");
- **current sensors**: Gaussian noise per phase (exists) and now a 12-bit ADC;
- **encoder**: the angle in counts and the speed from counts, now.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Optional

from ..errors import ParameterError
from .checks import check_finite, check_int
from .parts import SensorConfig

#: Where each default comes from (printed with the rig section's assumptions).
SOURCES: dict[str, str] = {
    "current_noise_std": (
        "assumption: 0.1 % of the LAH 25-NP's 25 A nominal current as random noise per "
        "sample (its datasheet's +-0.3 % overall accuracy at 25 A lumps offset, gain and "
        "linearity; a third of it is taken as the sample-to-sample part)"
    ),
    "adc_bits": (
        "the issue's 12-bit class (the DS1103 board has 12-bit parallel ADC channels beside "
        "16-bit multiplexed ones; which the paper used is not stated)"
    ),
    "adc_full_scale": (
        "twice the simulated motor's i_max (10 A for the paper's motor: its inverter's rating)"
    ),
    "encoder_lines": (
        "2500 lines (x4 quadrature: 10,000 counts/rev), the common servo-motor encoder "
        "class; the paper does not state its encoder"
    ),
    "dead_time": (
        "2.0 us: the minimum blanking time for preventing arm-short of the Motion SPM "
        "FSBB series datasheets (e.g. FSBB20CH60B, FSBB15CH60: t_dead >= 2.0 us)"
    ),
}


@dataclass(frozen=True)
class RigModel:
    """A drive test bench's measurement chain and inverter (module docstring).

    Parameters
    ----------
    current_noise_std : float
        Gaussian noise on each phase-current sample [A] (before the ADC).
    adc_bits : int
        Current ADC resolution [bits]: mid-tread rounding, saturation at full scale.
    adc_full_scale : float or None
        The ADC's range ``+-adc_full_scale`` [A]; ``None``: ``2 i_max`` of the simulated
        motor (20 A for the paper's motor).
    encoder_lines : int
        Encoder lines per revolution; x4 quadrature decoding gives ``4 encoder_lines``
        counts per mechanical revolution. The speed is the count difference over the
        speed-loop period (M-method; resolution ``2 pi / (4 lines T_speed)``, 20.9 rpm at
        10,000 counts and 300 us).
    dead_time : float
        Inverter dead time [s] (the edges plant's).

    Examples
    --------
    >>> import pmsm_fcs as pf
    >>> rig = pf.RigModel()
    >>> cfg = pf.SimConfig(pf.MotorParams.paper(), **rig.keywords())
    >>> (cfg.adc_bits, cfg.encoder_counts, cfg.dead_time)
    (12, 10000, 2e-06)
    """

    current_noise_std: float = 0.025
    adc_bits: int = 12
    adc_full_scale: Optional[float] = None
    encoder_lines: int = 2500
    dead_time: float = 2e-6

    def __post_init__(self) -> None:
        # The sensor part checks its own fields (one set of checks); the rig keeps them as
        # normalised there.
        check_int("encoder_lines", self.encoder_lines, 1, 2**29)
        part = SensorConfig(current_noise_std=self.current_noise_std, adc_bits=self.adc_bits,
                            adc_full_scale=self.adc_full_scale,
                            encoder_counts=4 * self.encoder_lines)  # fmt: skip
        object.__setattr__(self, "current_noise_std", float(part.current_noise_std))
        object.__setattr__(self, "adc_full_scale", part.adc_full_scale)
        dead = check_finite("dead_time", self.dead_time)
        if dead < 0.0:
            raise ParameterError(f"dead_time = {dead!r} is not allowed: expected >= 0 [s]")
        object.__setattr__(self, "dead_time", dead)

    @property
    def encoder_counts(self) -> int:
        """Counts per mechanical revolution (x4 quadrature)."""
        return 4 * self.encoder_lines

    def keywords(self) -> dict[str, Any]:
        """The :class:`pmsm_fcs.SimConfig` keywords of this rig (sensor and plant parts)."""
        return {
            "current_noise_std": self.current_noise_std,
            "adc_bits": self.adc_bits,
            "adc_full_scale": self.adc_full_scale,
            "encoder_counts": self.encoder_counts,
            "dead_time": self.dead_time,
        }

    def describe(self, motor: Any, ts: float, speed_divider: int) -> list[str]:
        """The assumptions as lines of text for ``motor``, period ``ts`` and the speed
        loop's divider: each value, what it means here, and its source."""
        fs = self.adc_full_scale if self.adc_full_scale is not None else 2.0 * motor.i_max
        lsb = 2.0 * fs / 2**self.adc_bits
        t_w = speed_divider * ts
        w_res = math.tau / (self.encoder_counts * t_w)
        return [
            f"current noise {self.current_noise_std:g} A per phase sample "
            f"({SOURCES['current_noise_std']})",
            f"ADC {self.adc_bits} bits over +-{fs:g} A: LSB {lsb * 1e3:.3f} mA, mid-tread "
            f"rounding, saturation at the top and bottom codes ({SOURCES['adc_bits']}; "
            f"range {SOURCES['adc_full_scale']})",
            f"encoder {self.encoder_lines} lines x 4 = {self.encoder_counts} counts/rev; "
            f"angle = the count's lower edge; speed = count difference over the speed-loop "
            f"period {t_w * 1e6:g} us, resolution {w_res * 60 / math.tau:.1f} rpm "
            f"({SOURCES['encoder_lines']})",
            f"dead time {self.dead_time * 1e6:g} us per leg edge ({SOURCES['dead_time']})",
            "computation delay: the simulation's one period (decision at t_k applied over "
            "the next period), the dSPACE's sample-compute-update cycle; no fractional "
            "delay added (sampling at the period start)",
        ]

    def to_dict(self) -> dict[str, Any]:
        """The fields, for ``results.json``."""
        return asdict(self)


__all__ = ["SOURCES", "RigModel"]
