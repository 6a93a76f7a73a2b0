"""Closing this project's controllers around other simulators.

- :mod:`pmsm_fcs.adapters.gem`: gym-electric-motor's finite-control-set PMSM current,
  speed and torque environments, one drive (``Agent``, ``SpeedAgent``, ``TorqueAgent``)
  or a vector env of them (``VectorAgent``) (``pip install 'pmsm-fcs[gem]'``).
- :mod:`pmsm_fcs.adapters.motulator`: motulator's PMSM drive model fed with switching
  states (``pwm=False, delay=1``), by a control system of its own (``MpcControl``) or as
  the inner controller of motulator's ``VectorControlSystem`` (``FcsVectorController``);
  motulator needs Python >= 3.12 (``pip install 'pmsm-fcs[motulator]'``).
- :mod:`pmsm_fcs.adapters.limits`, :mod:`pmsm_fcs.adapters.torque`: what they share
  (references beyond the current limit are warned about; torque to current, eq. 3).

Neither package is imported until its adapter is, so ``import pmsm_fcs`` never needs them.
The conventions each adapter translates (numbering, normalisation, timing, speed units) are
in docs/conventions.md.
"""
