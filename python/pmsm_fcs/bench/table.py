"""The readable report of a ``pmsm-fcs bench`` document (:func:`pmsm_fcs.bench.run.run_bench`):
the in-core table, the Python and reference table, the budget margins. It reads the
document only (no other module of the bench)."""

from __future__ import annotations

from typing import Any


def _n(x: float) -> str:
    """A latency [ns] for the table: integers, thousands separated."""
    return f"{x:,.0f}"


def _counts(ev: dict[str, Any]) -> str:
    """Evaluations per level when they are fixed (``8+64+512``); else the mean and the
    worst case of the total (branch and bound prunes more or less on each state)."""
    lo, hi = ev["per_level_min"], ev["per_level_max"]
    if lo == hi:
        return "+".join(str(v) for v in hi)
    return f"{ev['total_mean']:,.0f} / {ev['total_p99_9']:,.0f} / {ev['total_max']:,}"


def format_table(doc: dict[str, Any]) -> str:
    """The readable report of a :func:`run_bench` document."""
    h, s, st = doc["header"], doc["settings"], doc["states"]
    feats = ",".join(h["target_features"]) or "none"
    commit = h["commit"] or "not a git checkout"
    rows = doc["strategies"]
    clock = rows[0]["core"]["clock_overhead_ns"] if rows else float("nan")
    py_clock = doc["null_call"]["clock_overhead_ns"]
    lines = [
        f"pmsm-fcs {h['version']} ({commit}), {h['build_profile']} build [{feats}], "
        f"{h['cpu']}, {h['cores']} cores, Python {h['python']}",
        f"vector level of single, full-N and im-N: up to {h['simd_level']} (this CPU: "
        f"{', '.join(h['simd_levels'])})",
        f"states: {st['count']:,} measurements from one closed-loop run ({st['scenario']}); "
        f"{100 * st['saturated_fraction']:.0f}% with i_q* at the limit",
        f"clock overhead subtracted from every latency: Rust {clock:.0f} ns, Python "
        f"{py_clock:.0f} ns per pair of reads; budget {s['budget_us']:g} us",
        "",
        f"in-core, timed inside Rust [ns] ({s['decisions']:,} decisions each; evaluations "
        "per level when fixed, else mean / p99.9 / max of the total; budget: sphere "
        "decisions stopped at the node budget)",
        "(st p99.9: the p99.9 over the states of each state's fastest pass, without the "
        "machine's interruptions; '-' with fewer than two passes)",
        f"{'strategy':<13}{'evaluations':>24}{'batch':>9}{'mean':>9}{'p50':>9}{'p99':>9}"
        f"{'p99.9':>9}{'max':>11}{'st p99.9':>10}{'budget':>8}",
    ]
    for r in rows:
        c = r["core"]
        st_min = c.get("state_min")
        lines.append(
            f"{r['name']:<13}{_counts(c['evaluations']):>24}{_n(c['batch_mean_ns']):>9}"
            f"{_n(c['mean_ns']):>9}"
            f"{_n(c['p50_ns']):>9}{_n(c['p99_ns']):>9}{_n(c['p99_9_ns']):>9}"
            f"{_n(c['max_ns']):>11}"
            f"{(_n(st_min['p99_9_ns']) if st_min else '-'):>10}"
            + (f"{c['evaluations']['budget_hits']:>8,}" if r["strategy"] == "sphere" else "")
        )
    null = doc["null_call"]
    lines += [
        "",
        f"one call from Python [ns] ({s['python_calls']:,} calls each; a call that does "
        f"nothing: mean {_n(null['mean_ns'])}, batch {_n(null['batch_mean_ns'])}) and the "
        "pure-Python reference [us]",
        f"{'strategy':<13}{'batch':>9}{'mean':>9}{'p99':>9}{'p99.9':>9}{'+call':>8}"
        f"{'ref mean':>11}{'calls':>7}{'x core':>9}{'x call':>8}",
    ]
    for r in rows:
        p, ref, sp = r["python"], r["reference"], r["speedup"]
        # A family without a pure-Python reference (``reference: null``) shows "-".
        versus = (f"{ref['mean_ns'] / 1e3:>11,.1f}{ref['calls']:>7,}"
                  f"{sp['core_vs_reference']:>9,.0f}{sp['python_vs_reference']:>8,.0f}"
                  if ref else f"{'-':>11}{'-':>7}{'-':>9}{'-':>8}")  # fmt: skip
        lines.append(
            f"{r['name']:<13}{_n(p['batch_mean_ns']):>9}{_n(p['mean_ns']):>9}"
            f"{_n(p['p99_ns']):>9}{_n(p['p99_9_ns']):>9}{_n(p['added_ns']):>8}" + versus
        )
    lines += [
        "",
        f"budget {s['budget_us']:g} us: margin = budget / in-core p99.9 ({s['verdict']}); "
        "st: the same against st p99.9",
        f"{'strategy':<13}{'margin':>9}  {'verdict':<10}{'st margin':>10}  st verdict",
    ]
    for r in rows:
        b = r["budget"]
        note = "  (max above the budget: preemption)" if b["max_exceeds_budget"] else ""
        st_m = b.get("margin_state")
        st = f"{st_m:>10,.1f}  {b['verdict_state']}" if st_m is not None else f"{'-':>10}  -"
        lines.append(f"{r['name']:<13}{b['margin']:>9,.1f}  {b['verdict']:<10}{st}{note}")
    return "\n".join(lines)


__all__ = ["format_table"]
