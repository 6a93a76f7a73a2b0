"""pytest-benchmark suite: one decision per strategy, from Python.

Not part of the default test run (``testpaths`` is ``tests/``, and ``--benchmark-disable``
is in the default options). Run::

    pytest benches/test_bench_decide.py --benchmark-enable --benchmark-group-by=group

Three groups, on the measurements that ``pmsm-fcs bench`` uses (one closed-loop run,
:func:`pmsm_fcs.bench.record_states`):

- ``decide``: one ``Controller.decide`` call from Python (cycling through the states);
- ``decide_batch``: ``Controller.decide_batch`` over all the recorded states in one call;
  pytest-benchmark reports the time of the whole batch (divide by ``BATCH`` for one
  decision, about the in-core figure);
- ``reference``: the pure-Python reference's ``decide``, for the speed-up.

The in-core latency distribution (p99.9 against the control period) is ``pmsm-fcs bench``'s
job; ``cargo bench -p pmsm-fcs-core`` has the Criterion view of the core alone.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import pmsm_fcs as pf
from pmsm_fcs import reference
from pmsm_fcs.bench import STATE_FIELDS, record_states

SPECS = [("single", 1), ("full", 2), ("full", 3), ("full", 4), ("im", 2), ("im", 3)]
IDS = ["single" if s == "single" else f"{s}-{h}" for s, h in SPECS]
#: The reference at full-4 takes milliseconds per call: benchmarked up to full-3.
REFERENCE_SPECS = [spec for spec in SPECS if spec != ("full", 4)]


@pytest.fixture(scope="module")
def states() -> dict[str, np.ndarray]:
    return record_states()[0]


@pytest.fixture(scope="module")
def args(states) -> list[tuple]:
    return list(zip(*(states[k].tolist() for k in STATE_FIELDS)))


@pytest.mark.benchmark(group="decide")
@pytest.mark.parametrize(("strategy", "horizon"), SPECS, ids=IDS)
def test_decide(benchmark, args, strategy, horizon):
    ctrl = pf.Controller(pf.MotorParams.paper(), strategy=strategy, horizon=horizon)
    cycle = itertools.cycle(args)
    decide = ctrl.decide
    d = benchmark(lambda: decide(*next(cycle)))
    assert len(d.evaluations) == horizon


@pytest.mark.benchmark(group="decide_batch")
@pytest.mark.parametrize(("strategy", "horizon"), SPECS, ids=IDS)
def test_decide_batch(benchmark, states, strategy, horizon):
    ctrl = pf.Controller(pf.MotorParams.paper(), strategy=strategy, horizon=horizon)
    cols = [states[k] for k in STATE_FIELDS]
    out = benchmark(ctrl.decide_batch, *cols)
    assert out.shape == states["i_d"].shape


@pytest.mark.benchmark(group="reference")
@pytest.mark.parametrize(("strategy", "horizon"), REFERENCE_SPECS, ids=IDS[:3] + IDS[4:])
def test_reference_decide(benchmark, args, strategy, horizon):
    ctrl = reference.Controller(reference.MotorParams.paper(), strategy=strategy, horizon=horizon)
    cycle = itertools.cycle(args)
    d = benchmark(lambda: ctrl.decide(*next(cycle)))
    assert len(d.evaluations) == horizon
