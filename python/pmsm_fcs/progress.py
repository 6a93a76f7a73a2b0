"""The remaining time of a sweep, from work done rather than tasks done.

A bar that counts tasks mispredicts when tasks differ in cost: a reproduction starts its
dearest runs first, so after three minutes 13 of 484 tasks were done and the bar predicted
85 more minutes for a job that ended eight minutes later. Here each task carries its
predicted work (control periods times the strategy's cost per period, measured once at the
start: :func:`pmsm_fcs.experiments.runs.calibrate`), and the remaining time is the
remaining work at the rate measured so far::

    remaining = elapsed * (total - done) / done

The rate absorbs what the prediction gets wrong uniformly (a loaded machine, the number
of workers); only the errors that differ between strategies remain.
"""

from __future__ import annotations

import math
from typing import Optional

from .errors import ParameterError


class Remaining:
    """Estimates the time left from the work done and the time elapsed.

    Parameters
    ----------
    total : float
        The predicted work of the whole sweep (any unit, > 0 unless there is nothing to do).
    """

    def __init__(self, total: float) -> None:
        if not (math.isfinite(total) and total >= 0.0):
            raise ParameterError(f"total = {total!r} is not allowed: expected a finite work >= 0")
        self.total = float(total)
        self.done = 0.0

    def update(self, work: float, elapsed: float) -> Optional[float]:
        """Add ``work`` (of a finished task) at ``elapsed`` seconds since the start; the
        seconds left, or None while nothing is done yet."""
        if not (math.isfinite(work) and work >= 0.0):
            raise ParameterError(f"work = {work!r} is not allowed: expected a finite work >= 0")
        self.done = min(self.total, self.done + work)
        return self.left(elapsed)

    def left(self, elapsed: float) -> Optional[float]:
        """The seconds left at ``elapsed`` (None before any work is done)."""
        if self.done <= 0.0 or elapsed <= 0.0:
            return None
        return elapsed * (self.total - self.done) / self.done


__all__ = ["Remaining"]
