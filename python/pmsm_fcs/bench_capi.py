"""Stays because tests and users import ``pmsm_fcs.bench_capi``: it is :mod:`pmsm_fcs.bench.capi`
itself (one module object, so setting an attribute here sets it there)."""

import sys

from .bench import capi

sys.modules[__name__] = capi
