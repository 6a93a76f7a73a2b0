"""``pmsm-fcs bench``: how long one decision takes, measured, against the control period.

Example::

    pmsm-fcs bench                        # all strategies, a table
    pmsm-fcs bench --strategies im-2 full-3 --budget-us 50 --json bench.json
    pmsm-fcs bench --quick                # seconds, fewer decisions

For each strategy (``single``, ``full-2``, ``full-3``, ``full-4``, ``im-2``, ``im-3`` by
default) it measures, on the same recorded measurements:

- **in-core**: ``Controller::decide`` of the Rust core, timed inside Rust over at least
  1,000,000 decisions after a warm-up (``pmsm_fcs._core._time_decisions``). Each decision
  sits between two reads of the monotonic clock (``std::time::Instant``); the clock's own
  cost (the median of 200,000 back-to-back pairs) is measured, reported and subtracted from
  every latency (the raw figures are in the JSON). The batch mean is the time of the same
  number of decisions back to back divided by their number, with no per-call clock.
- **Python call**: ``ctrl.decide(...)`` from Python, each call between two
  ``time.perf_counter_ns()`` reads (their overhead measured and subtracted the same way),
  and a batch mean; ``+call`` is the Python batch mean minus the in-core batch mean. A
  call that converts the same seven arguments and does nothing (``_null_decide``) is timed
  alongside: the floor of any call into the module.
- **reference**: the pure-Python :class:`pmsm_fcs.reference.Controller` (fewer calls, capped
  in time), and the speed-up of the core and of the Python call against it.
- **evaluations** per level, summed from the ``evaluations`` of the timed decisions, and
  for the searches that prune (``bnb``, ``sphere``) the mean, p99.9 and maximum of the
  nodes visited (stage-cost evaluations) per decision.
- **sphere decoding** is warm-started as a drive runs it: each decision gets the previous
  decision's ``sequence`` (the recorded periods are consecutive); ``budget`` counts the
  decisions that stopped at the node budget (``_core.DEFAULT_NODE_BUDGET``).
- **costs**: a spec ``name-N`` uses ``--cost`` (default l1); ``name-N-l2`` (or ``-l1``)
  sets it per strategy. The default list has the l1 strategies, then the l2 ones.
- **margin** ``budget / p99.9`` of the in-core latency, and a verdict: ``fits`` when the
  margin is at least 2 (the current loop is not alone in a period: sampling, the speed loop,
  PWM update and communication need the rest), ``tight`` from 1 to 2, ``too slow`` below 1.

The measurements come from one closed-loop run (:func:`record_states`): the paper's drive
with the IM-2 controller and the PI speed loop, started from rest to 1000 rpm (the current
at its limit for about 90 ms), a 5 N m load step at 0.2 s and its removal at 0.3 s. Every
strategy sees these same ``(i_d, i_q, theta_e, w_e, i_d*, i_q*, u(k))``, cycled.

The numbers are this machine's, under its present load: the table's header names the CPU,
the cores, the build profile and SIMD features of the loaded module, the version and the
commit. Nothing here asserts a speed; targets belong to the benchmarks' readers.

The package, imported in one direction (each module from those above it in this list only):
:mod:`~pmsm_fcs.bench.spec` (what to measure), :mod:`~pmsm_fcs.bench.states` (the recorded
inputs), :mod:`~pmsm_fcs.bench.timing` (clocks and statistics),
:mod:`~pmsm_fcs.bench.families` (what each strategy family builds and adds to its rows),
:mod:`~pmsm_fcs.bench.measure` (one strategy's row), :mod:`~pmsm_fcs.bench.machine` (the
header), :mod:`~pmsm_fcs.bench.simd` (``--simd-compare``), :mod:`~pmsm_fcs.bench.run` (the
document), :mod:`~pmsm_fcs.bench.table` (its tables), :mod:`~pmsm_fcs.bench.cbuild`,
:mod:`~pmsm_fcs.bench.naive` and :mod:`~pmsm_fcs.bench.capi` (``--capi``: the C API and the
naive C baseline), :mod:`~pmsm_fcs.bench.command` (the subcommand). This file only gathers
their public names, so that ``pmsm_fcs.bench.X`` keeps working.
"""

from __future__ import annotations

from .command import format_report, main, register
from .families import FAMILIES, FCS, TS, Family, family
from .machine import cpu_model, git_commit, header
from .measure import FITS_MARGIN, TIGHT_MARGIN, measure, verdict
from .run import (
    BYTES_PER_DECISION,
    DECISIONS,
    MAX_DECISIONS,
    PYTHON_CALLS,
    QUICK_DECISIONS,
    QUICK_PYTHON_CALLS,
    QUICK_REFERENCE_CALLS,
    QUICK_REFERENCE_SECONDS,
    REFERENCE_CALLS,
    REFERENCE_SECONDS,
    run_bench,
)
from .spec import DEFAULT_STRATEGIES, Spec, parse_spec
from .states import STATE_FIELDS, record_states
from .table import format_table
from .timing import (
    PY_CLOCK_SAMPLES,
    python_clock_overhead,
    state_minima,
    stats,
    time_calls,
    time_core,
)

__all__ = [
    "BYTES_PER_DECISION",
    "DECISIONS",
    "DEFAULT_STRATEGIES",
    "FAMILIES",
    "FCS",
    "FITS_MARGIN",
    "MAX_DECISIONS",
    "PYTHON_CALLS",
    "PY_CLOCK_SAMPLES",
    "QUICK_DECISIONS",
    "QUICK_PYTHON_CALLS",
    "QUICK_REFERENCE_CALLS",
    "QUICK_REFERENCE_SECONDS",
    "REFERENCE_CALLS",
    "REFERENCE_SECONDS",
    "STATE_FIELDS",
    "TIGHT_MARGIN",
    "TS",
    "Family",
    "Spec",
    "cpu_model",
    "family",
    "format_report",
    "format_table",
    "git_commit",
    "header",
    "main",
    "measure",
    "parse_spec",
    "python_clock_overhead",
    "record_states",
    "register",
    "run_bench",
    "state_minima",
    "stats",
    "time_calls",
    "time_core",
    "verdict",
]
