"""Stays because ``pmsm_fcs.metrics`` is a 0.1.0 import path.

It is :mod:`pmsm_fcs.analysis.metrics` itself (one module object)."""

import sys

from .analysis import metrics as _moved

sys.modules[__name__] = _moved
