"""Sphere decoding's optimality in the bench: the certificate of every decision on the
recorded states (:func:`optimality`, in each sphere row of the JSON), and the honest table
(:func:`table`, ``pmsm-fcs bench --sphere-table``): how often the budgeted search is not
optimal, how far from the optimum it says it may be, and what it costs; with the budget's
frontier at N = 10 (:func:`frontier`), the beam's (:func:`beams`, rows with
``beam_width``) and Geyer and Quevedo's bound at N = 8 to 10 (:func:`relaxed`, rows with
``relaxed_bound``).

For each horizon N and switching weight of the reproduction's grid (``lambda_sw = c di_1``,
:data:`pmsm_fcs.experiments.pareto.C_GRID` at ``ts = 30 us``), sphere decoding with the l2
cost runs warm-started as a drive runs it (each decision gets the previous decision's
sequence) over two windows of consecutive closed-loop states from the bench's recorded run
(:func:`pmsm_fcs.bench.record_states`): the start-up with the current at its limit and the
steady state under the 5 N m load. Each decision is compared with the exact search on the
same measurement and warm start (``node_budget = MAX_NODE_BUDGET``, which must finish:
``exact_unfinished`` counts the decisions where it did not). Reported per cell:

- ``evaluations`` and ``time_ns`` (in-core, timed inside Rust by the bench's
  :func:`~pmsm_fcs.bench.timing.time_core` over ``passes`` passes through the windows, the
  clock's median overhead subtracted): mean, p99, p99.9, max; ``time_state_min_ns`` the same
  of each state's fastest pass (the machine's interruptions removed, the bench's "st");
- ``budget_hit``: the share of decisions stopped by the budget;
- ``suboptimal``: the share whose cost exceeds the exact optimum's, and ``unflagged``, the
  number of those with ``gap == 0`` (must be 0: a gap of 0 is a proof of optimality);
- ``gap``: the mean, p99 and worst relative gap, and the share with ``gap > 0``;
- ``excess``: the mean and worst ``(cost - optimum) / optimum`` of those not optimal.
"""

from __future__ import annotations

from typing import Any, Callable, Optional

import numpy as np

from .. import _core
from .spec import Spec
from .states import STATE_FIELDS
from .timing import time_core

#: The windows of consecutive recorded periods [s]: start-up at the limit, steady under load.
WINDOWS = {"start-up": 0.010, "steady": 0.280}


def windows(states: dict[str, np.ndarray], length: int, ts: float = 30e-6) -> dict[str, slice]:
    """The two windows of ``length`` consecutive periods (:data:`WINDOWS`)."""
    out = {}
    for name, t0 in WINDOWS.items():
        k0 = min(int(round(t0 / ts)), len(states["i_d"]) - length)
        out[name] = slice(k0, k0 + length)
    return out


def _stats(x: np.ndarray, prefix: str = "") -> dict[str, float]:
    x = np.asarray(x, dtype=np.float64)
    p99, p999 = np.percentile(x, [99.0, 99.9])
    return {
        f"{prefix}mean": float(x.mean()),
        f"{prefix}p99": float(p99),
        f"{prefix}p99_9": float(p999),
        f"{prefix}max": float(x.max()),
    }


def gap_stats(gaps: np.ndarray) -> dict[str, float]:
    """Mean, p99 and worst of the relative gaps, and the share above 0 (``inf`` gaps, no
    feasible sequence found within the budget, count as worst)."""
    g = np.asarray(gaps, dtype=np.float64)
    return {
        "mean": float(g.mean()) if len(g) else 0.0,
        # An element, not an interpolation (which an inf gap would turn into NaN).
        "p99": float(np.percentile(g, 99.0, method="higher")) if len(g) else 0.0,
        "worst": float(g.max()) if len(g) else 0.0,
        "share_positive": float(np.mean(g > 0.0)) if len(g) else 0.0,
    }


def excess(costs: list[tuple[float, float]]) -> dict[str, float]:
    """The relative excess ``(cost - optimum) / optimum`` of the decisions that are not
    optimal: mean and worst (0 when there are none)."""
    x = [(c - o) / o for c, o in costs if c > o and o > 0.0]
    return {"mean": float(np.mean(x)) if x else 0.0, "worst": float(max(x)) if x else 0.0}


def chain(ctrl: Any, states: dict[str, np.ndarray], sl: slice, exact: Any = None):
    """The decisions of ``ctrl`` over the window, warm-started as a drive (and, with
    ``exact``, the exact decision on the same measurement and warm start)."""
    rows = list(zip(*(states[k][sl].tolist() for k in STATE_FIELDS)))
    previous: Optional[tuple[int, ...]] = None
    out = []
    for m in rows:
        d = ctrl.decide(*m[:6], int(m[6]), previous=previous)
        e = exact.decide(*m[:6], int(m[6]), previous=previous) if exact is not None else None
        out.append((d, e))
        previous = d.sequence
    return out


def optimality(spec: Spec, ctrl: Any, states: dict[str, np.ndarray]) -> dict[str, Any]:
    """The bench's sphere rows: over every recorded state, warm-started as a drive, the
    gap of each decision (:func:`gap_stats`), and the share not optimal against the exact
    search (``MAX_NODE_BUDGET``) on the same measurement and warm start."""
    if spec.strategy != "sphere":
        return {}
    kw = dict(ts=ctrl.ts, horizon=ctrl.horizon, cost=ctrl.cost, lambda_sw=ctrl.lambda_sw)
    exact = _core.Controller(_core.MotorParams.paper(), strategy="sphere",
                             node_budget=_core.MAX_NODE_BUDGET, **kw)  # fmt: skip
    pairs = chain(ctrl, states, slice(0, len(states["i_d"])), exact)
    gaps = np.array([d.gap for d, _ in pairs])
    sub = np.array([d.cost > e.cost for d, e in pairs])
    return {
        "gap": gap_stats(gaps),
        "suboptimal": float(sub.mean()),
        "unflagged": int(np.sum(sub & (gaps == 0.0))),
    }


def cell(motor: Any, horizon: int, lambda_sw: float, budget: int,
         states: dict[str, np.ndarray], wins: dict[str, slice], passes: int = 20,
         timed: bool = True, beam_width: Optional[int] = None,
         relaxed_bound: bool = False) -> dict[str, Any]:  # fmt: skip
    """One row of the table (module docstring); ``beam_width`` and ``relaxed_bound`` of the
    budgeted search (default ``_core.DEFAULT_BEAM_WIDTH`` and off; the exact search has
    neither)."""
    kw = dict(strategy="sphere", horizon=horizon, lambda_sw=lambda_sw, cost="l2")
    width = _core.DEFAULT_BEAM_WIDTH if beam_width is None else beam_width
    ctrl = _core.Controller(motor, node_budget=budget, beam_width=width,
                            relaxed_bound=relaxed_bound, **kw)  # fmt: skip
    exact = _core.Controller(motor, node_budget=_core.MAX_NODE_BUDGET, beam_width=0, **kw)
    pairs = [p for sl in wins.values() for p in chain(ctrl, states, sl, exact)]
    evals = np.array([d.total_evaluations for d, _ in pairs], dtype=np.float64)
    hit = np.array([d.budget_hit for d, _ in pairs])
    gaps = np.array([d.gap for d, _ in pairs])
    sub = np.array([d.cost > e.cost for d, e in pairs])
    row: dict[str, Any] = {
        "horizon": horizon,
        "lambda_sw": lambda_sw,
        "node_budget": budget,
        "beam_width": width,
        "relaxed_bound": relaxed_bound,
        "decisions": len(pairs),
        "evaluations": _stats(evals),
        "budget_hit": float(hit.mean()),
        "suboptimal": float(sub.mean()),
        "unflagged": int(np.sum(sub & (gaps == 0.0))),
        "exact_unfinished": int(sum(e.budget_hit for _, e in pairs)),
        "gap": gap_stats(gaps),
        "excess": excess([(d.cost, e.cost) for d, e in pairs]),
    }
    if timed:
        # Both windows back to back (one junction, like the wrap-around of the passes).
        both = {k: np.concatenate([states[k][sl] for sl in wins.values()]) for k in STATE_FIELDS}
        t = time_core(ctrl, both, passes * len(both["i_d"]))
        keys = ("mean_ns", "p99_ns", "p99_9_ns", "max_ns")
        row["time_ns"] = {k[:-3]: t[k] for k in keys}
        st = t["state_min"]
        row["time_state_min_ns"] = {k[:-3]: st[k] for k in keys} if st else None
    return row


def lambdas(motor: Any, ts: float = 30e-6) -> list[float]:
    """The reproduction's switching weights at ``ts`` (``c di_1`` for c in C_GRID)."""
    from ..experiments.pareto import C_GRID, lambda_sw

    return [lambda_sw(motor, ts, c) for c in C_GRID]


def table(states: dict[str, np.ndarray], horizons=range(1, 11), length: int = 200,
          budget: Optional[int] = None, passes: int = 20,
          say: Callable[[str], None] = lambda s: None) -> list[dict[str, Any]]:  # fmt: skip
    """Every cell of the table (N x lambda), at the default budget unless ``budget``."""
    motor = _core.MotorParams.paper()
    wins = windows(states, length)
    budget = _core.DEFAULT_NODE_BUDGET if budget is None else budget
    rows = []
    for h in horizons:
        for lam in lambdas(motor):
            say(f"sphere table: N = {h}, lambda_sw = {lam:.3f}")
            rows.append(cell(motor, h, lam, budget, states, wins, passes))
    return rows


def frontier(states: dict[str, np.ndarray], budgets=(500, 1000, 2000, 4000, 8000, 16000),
             horizon: int = 10, length: int = 200, passes: int = 20,
             say: Callable[[str], None] = lambda s: None) -> list[dict[str, Any]]:  # fmt: skip
    """How the budget trades time against optimality at one horizon: the cell at each
    budget (the default beam width) and each lambda of the grid."""
    return beams(states, [(b, None) for b in budgets], horizon, length, passes, say)


#: The beam settings measured at N = 10 (``node_budget``, ``beam_width``): at the default
#: budget, and below it for about the time of the search alone.
BEAMS = ((4000, 16), (4000, 24), (4000, 32), (3000, 24), (2500, 24))


def beams(states: dict[str, np.ndarray], settings=BEAMS, horizon: int = 10,
          length: int = 200, passes: int = 20,
          say: Callable[[str], None] = lambda s: None) -> list[dict[str, Any]]:  # fmt: skip
    """The beam at one horizon: the cell at each (budget, beam width; None: the default)
    and each lambda of the grid."""
    motor = _core.MotorParams.paper()
    wins = windows(states, length)
    rows = []
    for b, k in settings:
        for lam in lambdas(motor):
            say(f"sphere at N = {horizon}: budget {b}, beam_width {k}, lambda_sw = {lam:.3f}")
            rows.append(cell(motor, horizon, lam, b, states, wins, passes, beam_width=k))
    return rows


def relaxed(states: dict[str, np.ndarray], horizons=(8, 9, 10), length: int = 200,
            passes: int = 20,
            say: Callable[[str], None] = lambda s: None) -> list[dict[str, Any]]:  # fmt: skip
    """Geyer and Quevedo's bound (``relaxed_bound=True``) at the default budget: the cell
    at each horizon and each lambda of the grid, to set beside the same cells of
    :func:`table` (measured in docs/sphere-decoding.md)."""
    motor = _core.MotorParams.paper()
    wins = windows(states, length)
    rows = []
    for h in horizons:
        for lam in lambdas(motor):
            say(f"sphere with the relaxed bound: N = {h}, lambda_sw = {lam:.3f}")
            rows.append(cell(motor, h, lam, _core.DEFAULT_NODE_BUDGET, states, wins, passes,
                             relaxed_bound=True))  # fmt: skip
    return rows


def _budget(r: dict[str, Any]) -> str:
    k = r.get("beam_width", 0)
    text = f"{r['node_budget']}" if not k else f"{r['node_budget']}, K = {k}"
    return text + (", relaxed" if r.get("relaxed_bound") else "")


def format_rows(rows: list[dict[str, Any]]) -> str:
    """The table as Markdown."""
    head = (
        "| N | lambda_sw | budget | evaluations mean / p99 / p99.9 / max | "
        "st time [us] mean / p99 / p99.9 / max | budget hit | not optimal | gap mean / worst |"
    )
    lines = [head, "|" + "---|" * 8]
    for r in rows:
        e, g = r["evaluations"], r["gap"]
        t = r.get("time_state_min_ns") or r.get("time_ns")
        tt = " / ".join(f"{t[k] / 1e3:.1f}" for k in ("mean", "p99", "p99_9", "max")) if t else "-"
        lines.append(
            f"| {r['horizon']} | {r['lambda_sw']:.3f} | {_budget(r)} | "
            f"{e['mean']:.0f} / {e['p99']:.0f} / {e['p99_9']:.0f} / {e['max']:.0f} | {tt} | "
            f"{100 * r['budget_hit']:.1f} % | {100 * r['suboptimal']:.1f} % | "
            f"{100 * g['mean']:.2f} % / {100 * g['worst']:.1f} % |"
        )
    return "\n".join(lines)


def run(quick: bool = False, say: Callable[[str], None] = lambda s: None) -> dict[str, Any]:
    """The document's ``sphere_table``: the table at the default budget for N = 1..10, the
    frontier of budgets and the beam at N = 10 and the relaxed bound at N = 8 to 10, on the
    bench's recorded states (``quick``: windows of 60 periods, 3 timed passes; else 200
    periods, 20 passes)."""
    from .states import record_states

    length, passes = (60, 3) if quick else (200, 20)
    states, about = record_states()
    return {
        "windows": {name: [sl.start, sl.stop] for name, sl in windows(states, length).items()},
        "states": about,
        "cost": "l2",
        "passes": passes,
        "rows": table(states, length=length, passes=passes, say=say),
        "frontier": frontier(states, length=length, passes=passes, say=say),
        "beam": beams(states, length=length, passes=passes, say=say),
        "relaxed": relaxed(states, length=length, passes=passes, say=say),
    }


def format_section(doc: dict[str, Any]) -> str:
    """The text of the document's ``sphere_table``."""
    t = doc["sphere_table"]
    return (
        "\n\nsphere decoding, l2, warm-started, default budget "
        f"({_core.DEFAULT_NODE_BUDGET}), against the exact search:\n"
        + format_rows(t["rows"])
        + "\n\nthe budget at N = 10:\n"
        + format_rows(t["frontier"])
        + (
            "\n\nthe beam at N = 10 (budget, K = beam_width):\n" + format_rows(t["beam"])
            if "beam" in t
            else ""
        )
        + (
            "\n\nGeyer and Quevedo's bound (relaxed_bound), default budget:\n"
            + format_rows(t["relaxed"])
            if "relaxed" in t
            else ""
        )
    )


def plot_frontier(doc: dict[str, Any], path: str) -> None:
    """The figure of the budget against the p99.9 time and the share not optimal at
    N = 10, one line per lambda_sw (needs matplotlib)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = doc["sphere_table"]["frontier"]
    fig, (ax_t, ax_s) = plt.subplots(1, 2, figsize=(10, 4))
    for lam in sorted({r["lambda_sw"] for r in rows}):
        rr = sorted((r for r in rows if r["lambda_sw"] == lam), key=lambda r: r["node_budget"])
        b = [r["node_budget"] for r in rr]
        t = [(r["time_state_min_ns"] or r["time_ns"])["p99_9"] / 1e3 for r in rr]
        ax_t.plot(b, t, "o-", label=f"{lam:.3f}")
        ax_s.plot(b, [100 * r["suboptimal"] for r in rr], "o-", label=f"{lam:.3f}")
    ax_t.axhline(30.0, color="k", lw=0.8, ls="--")
    ax_s.axhline(1.0, color="k", lw=0.8, ls="--")
    for ax, label in ((ax_t, "st p99.9 decision time [us]"), (ax_s, "decisions not optimal [%]")):
        ax.set_xscale("log")
        ax.set_xlabel("node budget [evaluations]")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    ax_s.legend(title="lambda_sw")
    fig.suptitle("sphere decoding at N = 10, l2, closed-loop states")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
