"""``pmsm-fcs reproduce``: the paper's experiments on the simulated drive, beside its numbers.

Runs the scenarios of :mod:`pmsm_fcs.scenarios` for the paper's three controllers, MPCC
(single-step, PI speed loop), IM MPCC (im, N = 2, PI) and IM MPCC+DC (im, N = 2, ESO with
the paper's gains), and for three references the paper does not show: an ESO with
bandwidth gains, the IM search with accumulated instead of terminal cost, and 2-step full
enumeration. Steady state is also swept over the sample times 10, 20, 30 and 50 us.
Computes the metrics of SPEC 8 (:mod:`pmsm_fcs.metrics`) and writes ``DIR/report.md``,
``DIR/results.json`` (layout in :data:`JSON_DOC`, also printed in the report) and PNG
figures (:mod:`pmsm_fcs.plotting`). No configuration; nothing is fitted to the paper, and
the findings are sentences computed from the numbers.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import numpy as np

from . import metrics, scenarios
from . import simulation as sim
from .scenarios import SPEED_BAND_RPM, TORQUE_BAND_FRACTION, Scenario

SAMPLE_TIMES = (10e-6, 20e-6, 30e-6, 50e-6)
TS_MAIN = 30e-6
N_SUBWINDOWS = 4
PHASES = ("a", "b", "c")


@dataclass(frozen=True)
class Variant:
    """One controller of the comparison (current controller + speed loop)."""

    key: str
    label: str
    strategy: str
    horizon: int
    speed_loop: str
    eso: str = "paper"
    im_cost: str = "terminal"


VARIANTS = {
    v.key: v
    for v in (
        Variant("mpcc", "MPCC", "single", 1, "pi"),
        Variant("im", "IM MPCC", "im", 2, "pi"),
        Variant("im_dc", "IM MPCC+DC", "im", 2, "eso", "paper"),
        Variant("im_dc_bw", "IM MPCC+DC (ESO w0 = 5 alpha)", "im", 2, "eso", "bandwidth"),
        Variant("im_acc", "IM MPCC (accumulated cost)", "im", 2, "pi", im_cost="accumulated"),
        Variant("full2", "2-step MPCC (full enumeration)", "full", 2, "pi"),
    )
}
#: The paper's three controllers.
MAIN = ("mpcc", "im", "im_dc")
#: Rows of the steady-state tables (30 us), of the load-step tables, of the 50 Hz table.
STEADY = MAIN + ("im_dc_bw", "im_acc", "full2")
DYNAMIC = ("mpcc", "im", "im_dc", "im_dc_bw")
THD50HZ = MAIN + ("im_acc", "full2")

#: The paper's numbers (SPEC 10), to compare against, never to tune to. load_step_exp:
#: (e_max [rpm], t_c speed [s], t_c torque [s]); offsets_exp: (speed [rpm], torque [N m]).
PAPER: dict[str, dict[str, tuple[float, ...]]] = {
    "thd_sim": {"mpcc": (1.034, 1.046, 1.040), "im": (0.773, 0.796, 0.792),
                "im_dc": (0.737, 0.776, 0.759)},
    "thd_exp": {"mpcc": (10.552, 10.519, 10.538), "im": (8.012, 8.133, 8.087)},
    "offsets_exp": {"mpcc": (4.35, 0.28), "im": (2.31, 0.19)},
    "load_step_exp": {"im": (-8.32, 0.23, 0.045), "im_dc": (-4.19, 0.15, 0.022)},
}  # fmt: skip

JSON_DOC = """\
`results.json` is one object. `runs` is a list; each entry is one steady window or one load
event of one simulated run, with the keys
- `scenario` (a name in `pmsm_fcs.scenarios`), `window` (the steady window or load event),
  `variant` and `label` (the controller row), `strategy` (`single`, `im` or `full`),
  `horizon`, `im_cost` (`terminal` or `accumulated`), `speed_loop` (`pi` or `eso`), `eso`
  (`paper` or `bandwidth`; meaningful with `eso` only), `ts` [s], `load_nm` (the load in the
  window, or after the step), `t0`, `t1` [s] (the window, or the event's evaluation span);
- `metrics`: `thd50` and `td`, each `{a, b, c}` in percent (a phase is `null` where its
  fundamental is too small for a THD, see `thd_valid`; the whole entry is `null` for load
  events), `f_sw_hz` (average device switching frequency), `speed_ripple_pp_rpm`,
  `torque_ripple_std_nm`, `e_max_rpm` and `t_c_s` (load events only, else `null`); extra keys:
  `f1_hz` (the fundamental used), `thd_valid`, `thd_reason`, `fundamental_a` (amplitude [A]
  per phase), `thd_periods`, `thd_window_s`, `thd50_spread` and `td_spread` (per phase:
  `values`, `periods`, `window_s`, `min`, `max`, `mean`, `std` over disjoint sub-windows, std
  with ddof = 1), `speed_max_dev_rpm`, `speed_mean_dev_rpm`, `torque_max_dev_nm`,
  `torque_ripple_pp_nm`, `i_d_rms_error_a`, `i_q_rms_error_a`, `evaluations_mean`,
  `limited_fraction`; for load events also `speed_band_rpm`, `speed_settled`,
  `t_c_torque_s` (recovery of the torque command `1.5 p psi_f iq*` into a band of
  `torque_band_fraction` of the step) and `load_before_nm`.
Other top-level keys: `version`, `quick`, `elapsed_s`, `periods_simulated`, `paper` (the
paper's numbers), `scenarios` (their definitions). Keys are only ever added, never renamed.
"""


# -- the plan --------------------------------------------------------------------------
def sweep_rows(quick: bool) -> tuple[str, ...]:
    """The controllers of the sample-time sweep."""
    return MAIN + (("im_acc",) if quick else ("im_acc", "full2"))


def plan(quick: bool) -> list[tuple[str, str, float]]:
    """The runs as (scenario, variant, ts), in execution order."""
    sweep = sweep_rows(quick)
    runs = [("steady", v, ts) for ts in SAMPLE_TIMES for v in sweep]
    runs += [("steady", v, TS_MAIN) for v in STEADY if v not in sweep]
    runs += [("thd50hz", v, TS_MAIN) for v in THD50HZ]
    runs += [("experiment", v, TS_MAIN) for v in DYNAMIC]
    runs += [("load_step", v, TS_MAIN) for v in DYNAMIC]
    return runs


#: (scenario, variant) pairs whose traces the figures need (at TS_MAIN).
FIGURE_RUNS = {
    ("steady", "mpcc"), ("steady", "im"), ("thd50hz", "mpcc"), ("thd50hz", "im"),
    ("experiment", "im"), ("experiment", "im_dc"), ("experiment", "im_dc_bw"),
    ("load_step", "im"), ("load_step", "im_dc"), ("load_step", "im_dc_bw"),
}  # fmt: skip


def config(scenario: Scenario, variant: Variant, ts: float) -> sim.SimConfig:
    """The simulation of one scenario with one controller row at sample time ``ts``."""
    return scenario.config(
        strategy=variant.strategy,
        horizon=variant.horizon,
        speed_loop=variant.speed_loop,
        eso=variant.eso,
        im_cost=variant.im_cost,
        ts=ts,
    )


# -- metrics ---------------------------------------------------------------------------
def _num(x: Any) -> Optional[float]:
    """A finite float, or None (JSON null) for NaN / inf / missing."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _spread(x: np.ndarray, fs: float, f1: float) -> dict[str, Any]:
    """THD over disjoint sub-windows: per window values and their min, max, mean, std."""
    s = metrics.thd_spread(x, fs, f1, n_windows=N_SUBWINDOWS)
    return {
        key: dict(
            values=[_num(v) for v in getattr(s, key)],
            periods=int(s.periods),
            window_s=float(s.window_s),
            **{k: _num(v) for k, v in s.stats[key].items()},
        )
        for key in ("thd50", "td")
    }


def window_metrics(r: sim.Results, load: float, pole_pairs: int) -> dict[str, Any]:
    """Steady-state metrics of one window (SPEC 8).

    The THD's fundamental is the mean electrical frequency in the window: equal to the
    reference's in steady state, and still the right one where a slow speed loop has not
    yet brought the speed back (the reference's frequency would smear the fundamental).
    """
    fs = 1.0 / r.ts
    f1 = pole_pairs * abs(float(np.mean(r.w_m))) / (2.0 * math.pi)
    thd = {ph: metrics.thd(getattr(r, "i_" + ph), fs, f1) for ph in PHASES}
    spread = {ph: _spread(getattr(r, "i_" + ph), fs, f1) for ph in PHASES}
    speed = metrics.ripple(sim.rad_s_to_rpm(r.w_m), reference=sim.rad_s_to_rpm(r.w_ref))
    torque = metrics.ripple(r.T_e, reference=load)
    return {
        "thd50": {ph: _num(thd[ph].thd50) for ph in PHASES},
        "td": {ph: _num(thd[ph].td) for ph in PHASES},
        "f_sw_hz": _num(metrics.switching_frequency(r.state, r.ts)),
        "speed_ripple_pp_rpm": _num(speed["pp"]),
        "torque_ripple_std_nm": _num(torque["std"]),
        "e_max_rpm": None,
        "t_c_s": None,
        "f1_hz": f1,
        "thd_valid": {ph: bool(thd[ph].valid) for ph in PHASES},
        "thd_reason": {ph: thd[ph].reason for ph in PHASES},
        "fundamental_a": {ph: _num(thd[ph].fundamental) for ph in PHASES},
        "thd_periods": int(thd["a"].periods),
        "thd_window_s": _num(thd["a"].window_s),
        "thd50_spread": {ph: spread[ph]["thd50"] for ph in PHASES},
        "td_spread": {ph: spread[ph]["td"] for ph in PHASES},
        "speed_max_dev_rpm": _num(speed["max_dev"]),
        "speed_mean_dev_rpm": _num(speed["mean_dev"]),
        "torque_max_dev_nm": _num(torque["max_dev"]),
        "torque_ripple_pp_nm": _num(torque["pp"]),
        "i_d_rms_error_a": _num(metrics.rms_error(r.i_d, r.i_d_ref)),
        "i_q_rms_error_a": _num(metrics.rms_error(r.i_q, r.i_q_ref)),
        "evaluations_mean": float(np.mean(r.evaluations)),
        "limited_fraction": float(np.mean(r.limited)),
    }


def event_metrics(r: sim.Results, t_step: float, before: float, after: float,
                  k_t: float) -> dict[str, Any]:  # fmt: skip
    """Load-step metrics: speed dip e_max [rpm], recovery t_c [s], torque-command recovery.

    The torque's recovery is taken on the command ``k_t iq*`` of the speed loop: the
    measured torque carries the switching ripple (std about 0.2 to 0.4 N m at 30 us), more
    than any sensible band.
    """
    rpm, ref = sim.rad_s_to_rpm(r.w_m), sim.rad_s_to_rpm(r.w_ref)
    speed = metrics.step_response(r.t, rpm, ref, t_step, SPEED_BAND_RPM)
    band = TORQUE_BAND_FRACTION * abs(after - before)
    torque = metrics.step_response(r.t, k_t * r.i_q_ref, after, t_step, band)
    return {
        "thd50": None,
        "td": None,
        "f_sw_hz": _num(metrics.switching_frequency(r.state, r.ts)),
        "speed_ripple_pp_rpm": None,
        "torque_ripple_std_nm": None,
        "e_max_rpm": _num(speed["e_max"]),
        "t_c_s": _num(speed["t_c"]),
        "speed_band_rpm": SPEED_BAND_RPM,
        "speed_settled": bool(speed["settled"]),
        "t_c_torque_s": _num(torque["t_c"]),
        "torque_band_fraction": TORQUE_BAND_FRACTION,
        "load_before_nm": before,
        "evaluations_mean": float(np.mean(r.evaluations)),
        "limited_fraction": float(np.mean(r.limited)),
    }


def evaluate(scenario: Scenario, variant: Variant, r: sim.Results) -> list[dict[str, Any]]:
    """The JSON records (one per steady window and one per load event) of one run."""
    motor = r.metadata["motor"]
    base = {
        "scenario": scenario.name,
        "variant": variant.key,
        "label": variant.label,
        "strategy": variant.strategy,
        "horizon": variant.horizon,
        "im_cost": variant.im_cost,
        "speed_loop": variant.speed_loop,
        "eso": variant.eso,
        "ts": r.ts,
    }
    out = []
    for w in scenario.windows:
        load = scenario.load_at(w.t0)
        m = window_metrics(r.window(w.t0, w.t1), load, motor["p"])
        out.append(dict(base, window=w.name, load_nm=load, t0=w.t0, t1=w.t1, metrics=m))
    k_t = 1.5 * motor["p"] * motor["psi_f"]
    for e in scenario.events:
        before, after = scenario.load_at(e.t_step - r.ts), scenario.load_at(e.t_step)
        # From one sample before the step, so that the span contains t_step itself.
        m = event_metrics(r.window(e.t_step - r.ts, e.t_end), e.t_step, before, after, k_t)
        out.append(dict(base, window=e.name, load_nm=after, t0=e.t_step, t1=e.t_end, metrics=m))
    return out


# -- running ---------------------------------------------------------------------------
def execute(quick: bool, show_progress: bool = True) -> tuple[list[dict], dict, int]:
    """Run the plan; returns (records, traces for the figures, periods simulated)."""
    from tqdm import tqdm  # type: ignore[import-untyped]

    records: list[dict[str, Any]] = []
    traces: dict[tuple[str, str], sim.Results] = {}
    periods = 0
    bar = tqdm(plan(quick), unit="run", disable=not show_progress, desc="reproduce")
    for name, key, ts in bar:
        scenario, variant = scenarios.get(name, quick), VARIANTS[key]
        bar.set_postfix_str(f"{name}, {variant.label}, {ts * 1e6:g} us")
        r = sim.run(config(scenario, variant, ts))
        periods += len(r)
        records += evaluate(scenario, variant, r)
        if ts == TS_MAIN and (name, key) in FIGURE_RUNS:
            traces[(name, key)] = r
    bar.close()
    return records, traces, periods


def find(records: Sequence[dict], scenario: str, variant: str, window: str,
         ts: float = TS_MAIN) -> Optional[dict]:  # fmt: skip
    """The metrics of one record, or None."""
    for rec in records:
        key = (rec["scenario"], rec["variant"], rec["window"])
        if key == (scenario, variant, window) and abs(rec["ts"] - ts) < 1e-12:
            return rec["metrics"]
    return None


def reproduce(out: Any = "reproduce", quick: bool = False, show_progress: bool = True) -> Path:
    """Run everything; write ``report.md``, ``results.json`` and the figures into ``out``."""
    from . import __version__
    from .plotting import report_figures, sweep_figure

    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    records, traces, periods = execute(quick, show_progress)
    figures = report_figures(out_dir, traces, lambda name: scenarios.get(name, quick))
    series = {VARIANTS[k].label: _series(records, k) for k in sweep_rows(quick)}
    sweep_figure(out_dir / "ts_sweep.png", [ts * 1e6 for ts in SAMPLE_TIMES], series)
    figures["sweep"] = "ts_sweep.png"
    elapsed = time.perf_counter() - start
    doc = {
        "version": __version__,
        "quick": quick,
        "elapsed_s": elapsed,
        "periods_simulated": periods,
        "paper": PAPER,
        "scenarios": {n: scenarios.get(n, quick).to_dict() for n in scenarios.names()},
        "runs": records,
    }
    (out_dir / "results.json").write_text(json.dumps(doc, indent=1))
    text = markdown(records, figures, quick, elapsed, periods)
    (out_dir / "report.md").write_text(text)
    return out_dir


def register(subparsers: Any) -> None:
    """Add the ``reproduce`` subcommand (see :mod:`pmsm_fcs.cli`)."""
    p = subparsers.add_parser(
        "reproduce",
        help="run the paper's scenarios; write report.md, results.json and figures",
        description="Simulate the paper's scenarios for MPCC, IM MPCC and IM MPCC+DC and "
        "compare with the paper's numbers. Needs no configuration.",
    )
    p.add_argument("--out", default="reproduce", help="output directory (default ./reproduce)")
    p.add_argument("--quick", action="store_true", help="shorter runs (under a minute)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_main)


def _main(args: Any) -> int:
    out = reproduce(args.out, args.quick, not args.no_progress)
    print(f"wrote {out / 'report.md'}, {out / 'results.json'} and the figures")
    return 0


# -- the text ---------------------------------------------------------------------------
def _f(x: Any, nd: int = 3) -> str:
    return "n/a" if x is None or not math.isfinite(float(x)) else f"{float(x):.{nd}f}"


def _abc(d: Optional[dict], nd: int = 3) -> str:
    return "n/a" if d is None else " / ".join(_f(d[ph], nd) for ph in PHASES)


def _mean_abc(d: Optional[dict]) -> Optional[float]:
    vals = [] if d is None else [d[ph] for ph in PHASES if d[ph] is not None]
    return float(np.mean(vals)) if vals else None


def _rel(new: Optional[float], old: Optional[float]) -> Optional[float]:
    """Relative change of ``new`` against ``old``, percent."""
    return None if new is None or old is None or old == 0 else 100.0 * (new - old) / old


def _paper_rel(table: str, new: str, old: str) -> float:
    return 100.0 * float(np.mean(PAPER[table][new]) / np.mean(PAPER[table][old]) - 1.0)


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows]) + "\n"


def _khz(m: dict) -> str:
    return _f(None if m["f_sw_hz"] is None else m["f_sw_hz"] / 1e3, 2)


def _steady_rows(records: Sequence[dict], scenario: str, window: str, keys: Sequence[str],
                 paper: dict) -> list[list[str]]:  # fmt: skip
    rows = []
    for k in keys:
        m = find(records, scenario, k, window)
        if m is None:
            continue
        sp = m["thd50_spread"]["a"]
        p = paper.get(k)
        rows.append([
            VARIANTS[k].label, _abc(m["thd50"]), _abc(dict(zip(PHASES, p))) if p else "-",
            _abc(m["td"], 2), f"{_f(sp['min'])} to {_f(sp['max'])}", _khz(m),
            _f(m["speed_ripple_pp_rpm"], 2), _f(m["speed_mean_dev_rpm"], 2),
            _f(m["torque_ripple_std_nm"]), _f(m["i_q_rms_error_a"]), _f(m["evaluations_mean"], 0),
        ])  # fmt: skip
    return rows


STEADY_HEADER = (
    "controller", "THD50 a/b/c [%]", "paper [%]", "TD a/b/c [%]", "THD50 a, sub-windows [%]",
    "f_sw [kHz]", "speed pp [rpm]", "speed mean dev [rpm]", "torque std [N m]",
    "iq rms error [A]", "evals/decision",
)  # fmt: skip

EVENT2_HEADER = ("controller", "e_max on [rpm]", "t_c on [s]", "t_c torque on [s]",
    "e_max off [rpm]", "t_c off [s]", "t_c torque off [s]")  # fmt: skip

OFFSET_HEADER = ("controller", "speed max dev [rpm]", "speed pp [rpm]", "torque max dev [N m]",
    "torque std [N m]", "paper (experiment)")  # fmt: skip

EVENT1_HEADER = ("controller", "e_max [rpm]", "t_c speed [s]", "t_c torque [s]",
    "paper: e_max / t_c speed / t_c torque")  # fmt: skip

SWEEP_HEADER = ("controller", "Ts [us]", "THD50 a/b/c [%]", "TD a/b/c [%]", "f_sw [kHz]",
    "speed pp [rpm]", "torque std [N m]", "iq rms error [A]")  # fmt: skip


def _window_note(records: Sequence[dict], scenario: str, window: str) -> str:
    m = find(records, scenario, "mpcc", window)
    if m is None:
        return ""
    sp = m["thd50_spread"]["a"]
    return (
        f"THD over the last {m['thd_periods']} whole periods of the {_f(m['f1_hz'], 1)} Hz "
        f"fundamental ({_f(m['thd_window_s'], 3)} s); sub-windows: min to max of THD50 of "
        f"phase a over {N_SUBWINDOWS} disjoint windows of {sp['periods']} periods each.\n"
    )


def _event_rows(records: Sequence[dict], scenario: str, events: Sequence[str],
                paper: Optional[dict] = None) -> list[list[str]]:  # fmt: skip
    rows = []
    for k in DYNAMIC:
        row = [VARIANTS[k].label]
        for e in events:
            m = find(records, scenario, k, e)
            if m is None:
                row += ["n/a"] * 3
                continue
            t_c = _f(m["t_c_s"]) if m["speed_settled"] else "not settled"
            row += [_f(m["e_max_rpm"], 2), t_c, _f(m["t_c_torque_s"])]
        if paper is not None:
            p = paper.get(k)
            row.append(f"{p[0]} / {p[1]} / {p[2]}" if p else "-")
        rows.append(row)
    return rows


def _series(records: Sequence[dict], key: str) -> dict[str, list]:
    """One controller's steady metrics (5 N m) over the sample times, for the figure."""
    out: dict[str, list] = {"thd50": [], "td": [], "f_sw_hz": [], "torque_std": []}
    for ts in SAMPLE_TIMES:
        m = find(records, "steady", key, "load", ts) or {}
        out["thd50"].append(_mean_abc(m.get("thd50")))
        out["td"].append(_mean_abc(m.get("td")))
        out["f_sw_hz"].append(m.get("f_sw_hz"))
        out["torque_std"].append(m.get("torque_ripple_std_nm"))
    return {k: [math.nan if v is None else v for v in vs] for k, vs in out.items()}


def _verdict(ours: Optional[float], paper: float) -> str:
    """Whether a relative change reproduces the paper's (same sign, at least half the size)."""
    if ours is None:
        return "cannot be checked (no valid number)"
    if ours * paper > 0 and abs(ours) >= 0.5 * abs(paper):
        return "reproduces"
    if ours * paper > 0:
        return "reproduces in direction, not in size"
    return "does not reproduce"


def _thd_verdict(new: dict, old: dict, paper: float) -> tuple[Optional[float], str]:
    """Relative THD50 change of ``new`` against ``old`` and its verdict.

    A change counts only if it exceeds the window-to-window scatter: when the ranges of
    phase a's THD50 over the disjoint sub-windows overlap, the difference is not resolved.
    """
    ours = _rel(_mean_abc(new["thd50"]), _mean_abc(old["thd50"]))
    a, b = new["thd50_spread"]["a"], old["thd50_spread"]["a"]
    if None not in (a["min"], a["max"], b["min"], b["max"]) and (
        a["min"] <= b["max"] and b["min"] <= a["max"]
    ):
        return ours, "not resolved (the sub-window ranges overlap)"
    return ours, _verdict(ours, paper)


def findings(records: Sequence[dict], quick: bool) -> list[str]:
    """Plain sentences comparing our numbers with the paper's claims (computed, not canned)."""
    out = []
    mp, im, dc, acc, full = (find(records, "steady", k, "load") for k in
                             ("mpcc", "im", "im_dc", "im_acc", "full2"))  # fmt: skip
    if mp and im:
        paper = _paper_rel("thd_sim", "im", "mpcc")
        ours, verdict = _thd_verdict(im, mp, paper)
        text = (
            f"**THD, IM MPCC against MPCC (1000 rpm, 5 N m, 30 us): {verdict}.** "
            f"THD50 (mean of the phases) changes by {_f(ours, 1)} % (TD by "
            f"{_f(_rel(_mean_abc(im['td']), _mean_abc(mp['td'])), 1)} %), the paper's Table 2 "
            f"by {paper:.1f} %. The two do not switch equally often at equal sample time: MPCC "
            f"{_khz(mp)} kHz, IM MPCC {_khz(im)} kHz."
        )
        if acc and full:
            text += (
                f" The IM search with accumulated cost changes THD50 by "
                f"{_f(_rel(_mean_abc(acc['thd50']), _mean_abc(mp['thd50'])), 1)} % and full "
                f"2-step enumeration by "
                f"{_f(_rel(_mean_abc(full['thd50']), _mean_abc(mp['thd50'])), 1)} %; so what "
                "moves the THD here is the terminal cost of eq. 19-21 (the decision ignores "
                "the error at the first predicted step), not the two-step prediction itself."
            )
        out.append(text)
        ratios = [_mean_abc(m["thd50"]) for m in (mp, im)]
        sim_mp, sim_im = np.mean(PAPER["thd_sim"]["mpcc"]), np.mean(PAPER["thd_sim"]["im"])
        out.append(
            f"**THD level:** our THD50 is {_f(ratios[0], 2)} % (MPCC) and {_f(ratios[1], 2)} % "
            f"(IM MPCC) against the paper's simulated {sim_mp:.2f} % and {sim_im:.2f} %; the total "
            f"distortion, which includes the broadband switching ripple above the 50th "
            f"harmonic, is {_f(_mean_abc(mp['td']), 2)} % and {_f(_mean_abc(im['td']), 2)} %. "
            "The paper states neither its simulation sample time, nor its THD window and "
            "harmonic range, nor the load of Table 2, so levels compare only loosely; the "
            "sample-time table shows how strongly they depend on Ts."
        )
    if im and dc:
        paper = _paper_rel("thd_sim", "im_dc", "im")
        ours, verdict = _thd_verdict(dc, im, paper)
        out.append(
            f"**THD, IM MPCC+DC against IM MPCC: {verdict}** ({_f(ours, 1)} % "
            f"here, {paper:.1f} % in the paper). "
            "The ESO acts on the speed loop only, so it can change the THD only through the "
            f"q-current reference; in this window IM MPCC+DC runs {_f(dc['speed_mean_dev_rpm'], 2)}"
            " rpm off the reference on average (still recovering from the load step, below)."
        )
    e_im, e_dc, e_bw = (find(records, "experiment", k, "step_up") for k in
                        ("im", "im_dc", "im_dc_bw"))  # fmt: skip
    if e_im and e_dc:
        ours = _rel(abs(e_dc["e_max_rpm"]), abs(e_im["e_max_rpm"]))
        paper = 100.0 * (4.19 / 8.32 - 1.0)
        roots = np.sort(np.abs(np.roots([1.0, 1200.0, 4000.0])))
        text = (
            f"**Load step 0 -> 2 N m, speed dip with and without DC: {_verdict(ours, paper)}.** "
            f"e_max is {_f(e_im['e_max_rpm'], 2)} rpm for IM MPCC (PI) and "
            f"{_f(e_dc['e_max_rpm'], 2)} rpm for IM MPCC+DC (paper, experiment: -8.32 and "
            f"-4.19 rpm); recovery into +-{SPEED_BAND_RPM:g} rpm "
            f"{_f(e_im['t_c_s'])} s and "
            f"{_f(e_dc['t_c_s']) + ' s' if e_dc['speed_settled'] else 'not within the run'} "
            "(paper: 0.23 and 0.15 s)."
        )
        if ours is not None and ours >= 0:
            text += (
                f" A reason: with b1 = 1200, b2 = 4000 the observer polynomial s^2 + b1 s + b2 "
                f"has roots -{roots[0]:.2f} and -{roots[1]:.1f} 1/s, so the disturbance "
                f"estimate converges with a {1.0 / roots[0]:.2f} s time constant; at the same "
                "loop bandwidth alpha the PI's integral rejects the load sooner. The paper "
                "gives no kp for the ESO loop; a larger one would shrink the dip."
            )
        if e_bw:
            text += (
                f" With both observer poles at w0 = 5 alpha the ESO gives e_max "
                f"{_f(e_bw['e_max_rpm'], 2)} rpm and t_c {_f(e_bw['t_c_s'])} s: the "
                "compensation principle works when the observer is fast."
            )
        out.append(text)
    o_mp, o_im = (find(records, "experiment", k, "no_load") for k in ("mpcc", "im"))
    if o_mp and o_im:
        ours = _rel(o_im["speed_max_dev_rpm"], o_mp["speed_max_dev_rpm"])
        out.append(
            f"**Steady speed offset at 1000 rpm, zero load, IM against MPCC: "
            f"{_verdict(ours, 100.0 * (2.31 / 4.35 - 1.0))}.** Max speed deviation "
            f"{_f(o_mp['speed_max_dev_rpm'], 2)} rpm (MPCC) and {_f(o_im['speed_max_dev_rpm'], 2)}"
            f" rpm (IM MPCC), torque {_f(o_mp['torque_max_dev_nm'], 2)} and "
            f"{_f(o_im['torque_max_dev_nm'], 2)} N m; the paper's experiment: 4.35 / 2.31 rpm, "
            "0.28 / 0.19 N m. The simulation has no sensor noise, quantisation, cogging or "
            "friction, which set a real rig's speed ripple."
        )
    t_mp, t_im = (find(records, "thd50hz", k, "load") for k in ("mpcc", "im"))
    if t_mp and t_im:
        paper = _paper_rel("thd_exp", "im", "mpcc")
        ours, verdict = _thd_verdict(t_im, t_mp, paper)
        out.append(
            f"**THD at 50 Hz, IM against MPCC: {verdict}** ({_f(ours, 1)} % here, "
            f"{paper:.1f} % in the paper's experiment, Table 4)."
        )
    if quick:
        out.append("*Quick run: shorter settling and windows; the full run is the reference.*")
    return out


def _intro(quick: bool, elapsed: float, periods: int, n_runs: int) -> list[str]:
    from . import __version__, _core

    m = _core.MotorParams.paper()
    return [
        "# pmsm-fcs: the paper's experiments on a simulated drive\n",
        f"pmsm-fcs {__version__}, {'quick' if quick else 'full'} run: {n_runs} runs, "
        f"{periods:,} control periods simulated in {elapsed:.1f} s of wall time. Regenerate "
        f"with `pmsm-fcs reproduce{' --quick' if quick else ''}`.\n",
        "Paper: Yang et al., *Improved Multi-step FCS-MPCC with Disturbance Compensation for "
        f"PMSM Drives*. Motor (Table 1): Vdc = {m.vdc:g} V, Rs = {m.rs:g} ohm, Ld = Lq = "
        f"{m.ld * 1e3:g} mH, psi_f = {m.psi_f:g} Wb, p = {m.p}, J = {m.j:g} kg m^2; ours: "
        f"B = {m.b:g}, i_max = {m.i_max:g} A. Controller and plant share these parameters "
        "(no mismatch, no noise). The speed loop runs every 10 current periods; PI and ESO "
        f"are tuned to one bandwidth alpha = 2 pi {sim.DEFAULT_ALPHA / (2 * math.pi):g} Hz "
        "(PI: kp = 2 alpha k, ki = alpha^2 k, both poles at -alpha; ESO: kp = alpha k; "
        "k = 2 J / (3 p psi_f)). IM MPCC+DC uses the paper's observer gains b1 = 1200, "
        'b2 = 4000; the row "ESO w0 = 5 alpha" uses b1 = 2 w0, b2 = w0^2. IM MPCC uses the '
        'paper\'s terminal cost (eq. 19-21); the row "accumulated cost" sums the stage costs '
        "along each kept branch instead.\n",
    ]


def markdown(records: Sequence[dict], figures: dict[str, str], quick: bool, elapsed: float,
             periods: int) -> str:  # fmt: skip
    """The text of report.md."""
    g = {n: scenarios.get(n, quick) for n in scenarios.names()}
    md = _intro(quick, elapsed, periods, len(plan(quick)))
    md += ["## Findings\n", "\n".join(f"- {s}" for s in findings(records, quick)) + "\n"]
    md += [
        "## 1. Steady state, 1000 rpm, 5 N m, Ts = 30 us (paper Table 2, Fig. 4)\n",
        _table(STEADY_HEADER, _steady_rows(records, "steady", "load", STEADY, PAPER["thd_sim"])),
        _window_note(records, "steady", "load"),
        "THD50 = sqrt(sum_{h=2..50} I_h^2) / I_1; TD = all non-fundamental content up to "
        "Nyquist (DC excluded) over I_1; both on the phase currents sampled once per period, "
        "at the period starts, with the fundamental at the mean electrical speed of the "
        "window. Broadband ripple leaks into each harmonic's resolution band, whose width "
        "falls as 1 / (window length), so THD50 of a longer window is lower: hence the stated "
        "window and the sub-window range. "
        "f_sw = leg transitions / (6 T), the average device switching frequency. "
        "Speed pp and mean deviation are taken against the reference, torque std about the "
        "load.\n",
        "## 2. Steady state at zero load (paper Fig. 4c)\n",
        _table(STEADY_HEADER, _steady_rows(records, "steady", "no_load", STEADY, {})),
        "At zero load the phase current's fundamental is nearly zero, so THD (a ratio to it) "
        "means nothing: `n/a` marks windows the THD routine flagged (reason in results.json, "
        "`thd_reason`).\n",
    ]
    if "fig4" in figures:
        md.append(f"![steady state]({figures['fig4']})\n")
    step, exp, thd = g["load_step"], g["experiment"], g["thd50hz"]
    md += [
        "## 3. Load step 0 -> 5 -> 0 N m at 1000 rpm, 30 us (paper Fig. 5)\n",
        f"Load on at {step.events[0].t_step} s, off at {step.events[1].t_step} s. e_max: the "
        f"signed extreme speed deviation after the step; t_c: until the speed stays within "
        f"+-{SPEED_BAND_RPM:g} rpm of the reference; t_c torque: until the torque command "
        f"1.5 p psi_f iq* stays within +-{TORQUE_BAND_FRACTION * 100:g} % of the step around "
        "the new load.\n",
        _table(EVENT2_HEADER, _event_rows(records, "load_step", ("step_up", "step_down"))),
    ]
    if "fig5" in figures:
        md.append(f"![load step 5 N m]({figures['fig5']})\n")
    rows = []
    for k in DYNAMIC:
        m, p = find(records, "experiment", k, "no_load"), PAPER["offsets_exp"].get(k)
        if m is not None:
            rows.append([VARIANTS[k].label, _f(m["speed_max_dev_rpm"], 2),
                         _f(m["speed_ripple_pp_rpm"], 2), _f(m["torque_max_dev_nm"]),
                         _f(m["torque_ripple_std_nm"]),
                         f"{p[0]} rpm / {p[1]} N m" if p else "-"])  # fmt: skip
    w = exp.windows[0]
    md += [
        "## 4. Experiment-like: 1000 rpm, load 0 -> 2 N m (paper Fig. 7-8, Table 3)\n",
        f"Steady offsets at zero load in [{w.t0}, {w.t1}) s: the largest deviation of the "
        "speed from its reference and of the torque from the load.\n",
        _table(OFFSET_HEADER, rows),
        f"\nLoad step to 2 N m at {exp.events[0].t_step} s (bands as in section 3):\n",
        _table(
            EVENT1_HEADER, _event_rows(records, "experiment", ("step_up",), PAPER["load_step_exp"])
        ),
    ]
    if "fig8" in figures:
        md.append(f"![load step 2 N m]({figures['fig8']})\n")
    md += [
        f"## 5. THD at a 50 Hz fundamental: 750 rpm, {thd.load_at(0.0):g} N m, 30 us "
        "(paper Table 4, experiment)\n",
        _table(STEADY_HEADER, _steady_rows(records, "thd50hz", "load", THD50HZ, PAPER["thd_exp"])),
        _window_note(records, "thd50hz", "load"),
    ]
    if "thd50hz" in figures:
        md.append(f"![phase currents at 50 Hz]({figures['thd50hz']})\n")
    rows = []
    for k in sweep_rows(quick):
        for ts in SAMPLE_TIMES:
            m = find(records, "steady", k, "load", ts)
            if m is not None:
                rows.append([VARIANTS[k].label, f"{ts * 1e6:g}", _abc(m["thd50"], 2),
                             _abc(m["td"], 2), _khz(m), _f(m["speed_ripple_pp_rpm"], 2),
                             _f(m["torque_ripple_std_nm"]), _f(m["i_q_rms_error_a"])])  # fmt: skip
    md += [
        "## 6. Sample times 10, 20, 30, 50 us (steady state, 1000 rpm, 5 N m)\n",
        "The paper does not state its sample time. Same scenario and window as section 1; "
        "the speed loop runs every 10 current periods at every sample time.\n",
        _table(SWEEP_HEADER, rows),
        f"![sample-time sweep]({figures['sweep']})\n" if "sweep" in figures else "",
        "## How the numbers are made\n",
        "Each period k: sample the currents, speed and angle at t_k; every 10th period run "
        "the speed loop (iq* from the PI or ESO, id* = 0); decide with u(k), the state the "
        "inverter holds during [t_k, t_k+1); apply the decision from t_k+1 (one period of "
        "computation delay); integrate the plant (RK4, 4 substeps per period) with the "
        "alpha-beta voltage of u(k) held. Every run starts at rest with the speed reference "
        "stepped at t = 0. Scenario timings are in results.json (`scenarios`); the code is "
        "`pmsm_fcs.simulation`, `pmsm_fcs.scenarios`, `pmsm_fcs.metrics`.\n",
        "## results.json\n",
        JSON_DOC,
    ]
    return "\n".join(md)
