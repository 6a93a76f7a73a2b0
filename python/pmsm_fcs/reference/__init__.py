"""The controllers in plain Python: the oracle for the tests and a reading of the paper.

Same names and signatures as the compiled API (:class:`Controller`, :class:`SpeedPi`,
:class:`Eso`, :class:`MotorParams`), no numpy, and no Rust in any computation: the only
thing read from the compiled module is the strategy table (names, horizon ranges, default
horizons, cost options), defined once in the core. Every arithmetic operation is
done in the order the Rust core does it, so that decisions and costs agree bit for bit;
that includes the sine and cosine, which both compute with :func:`sin_cos` (fdlibm's
algorithm written out, ``rust/core/src/math.rs``) rather than with the platform's libm.

References
----------
Paper eq. 4-9 (model, delay compensation, cost), 10-13 (N-step enumeration), 14-21 (IM
search), 22-24 (ESO and disturbance compensation); spec §2-6.
"""

from __future__ import annotations

from .controller import Controller
from .modulated import ModulatedController, ModulatedStep, modulate
from .params import COSTS, DEFAULT_HORIZON, HORIZONS, IM_COSTS, Decision, MotorParams
from .search import _precedes
from .sincos import sin_cos
from .speed import Eso, SpeedPi

#: Kept importable from here (the tests read the table and the tie rule; the sine and cosine).
_EXTRAS = (COSTS, DEFAULT_HORIZON, HORIZONS, IM_COSTS, _precedes, sin_cos)

__all__ = [
    "Controller",
    "Decision",
    "Eso",
    "ModulatedController",
    "ModulatedStep",
    "MotorParams",
    "SpeedPi",
    "modulate",
]
