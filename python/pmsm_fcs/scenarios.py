"""Stays because ``pmsm_fcs.scenarios`` is a 0.1.0 import path.

It is :mod:`pmsm_fcs.experiments.scenarios` itself (one module object)."""

import sys

from .experiments import scenarios as _moved

sys.modules[__name__] = _moved
