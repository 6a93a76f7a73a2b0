"""The text of ``report.md``: the paper's tables beside our numbers, the verdicts and the
findings, each sentence computed from the numbers; and the layout of ``results.json``
(:data:`JSON_DOC`, also printed in the report and in ``docs/results-json.md``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Optional

from .. import simulation as sim
from ..analysis import statistics, verdicts
from ..experiments import scenarios
from ..experiments.paper import (
    DYNAMIC,
    PAPER,
    SAMPLE_TIMES,
    STEADY,
    THD50HZ,
    VARIANTS,
    find_record,
    plan,
    steady_check,
    sweep_rows,
)
from ..experiments.scenarios import SPEED_BAND_RPM, TORQUE_BAND_FRACTION
from . import agreement, pareto, robustness
from . import rig as rig_report
from .findings import findings
from .rig import cite as _rig_cite
from .rig import rig_markdown
from .sensitivity import sensitivity_findings, sensitivity_markdown
from .step import step_markdown as _step_text
from .tables import (
    EVENT1_HEADER,
    EVENT2_HEADER,
    NOISELESS,
    NOT_STEADY,
    OFFSET_HEADER,
    STEADY_HEADER,
    SWEEP_HEADER,
    _abc,
    _event_rows,
    _f,
    _khz,
    _mci,
    _n,
    _stat,
    _steady_rows,
    _table,
    _window_note,
)
from .timings import timings_markdown
from .yardstick import regime_markdown, yardstick_markdown

#: The studies beyond the paper, in report order: (name, the module that writes its text).
STUDIES = (
    ("pareto", pareto),
    ("agreement", agreement),
    ("robustness", robustness),
    ("sensitivity", None),
    ("rig", rig_report),
)

JSON_DOC = """\
`results.json` is one object. `runs` is a list; each entry is one steady window or one load
event of one ensemble of simulated runs, with the keys
- `scenario` (a name in `pmsm_fcs.scenarios`), `window` (the steady window or load event),
  `variant` and `label` (the controller row), `strategy` (`single`, `im` or `full`),
  `horizon`, `im_cost` (`terminal` or `accumulated`), `speed_loop` (`pi` or `eso`), `eso`
  (`paper` or `bandwidth`; meaningful with `eso` only), `ts` [s], `load_nm` (the load in the
  window, or after the step), `t0`, `t1` [s] (the window, or the event's evaluation span);
- `metrics`, each number the mean over the ensemble's members (`null` if a member has none;
  booleans: true for every member): `thd50` and `td`, each `{a, b, c}` in percent (a phase
  is `null` where its fundamental is too small for a THD, see `thd_valid`; the whole entry
  is `null` for load events), `f_sw_hz` (average device switching frequency),
  `speed_ripple_pp_rpm`, `torque_ripple_std_nm`, `e_max_rpm` and `t_c_s` (load events only,
  else `null`); extra keys: `f1_hz` (the fundamental used), `thd_valid`, `thd_reason`,
  `fundamental_a` (amplitude [A] per phase), `thd_periods`, `thd_window_s`, `thd50_spread`
  and `td_spread` (of one run, member 0, per phase: `values`, `periods`, `window_s`, `min`,
  `max`, `mean`, `std` over disjoint sub-windows, std with ddof = 1), `speed_max_dev_rpm`,
  `speed_mean_dev_rpm`, `torque_max_dev_nm`, `torque_ripple_pp_nm`, `i_d_rms_error_a`,
  `i_q_rms_error_a`, `evaluations_mean`, `limited_fraction`; for load events also
  `speed_band_rpm`, `speed_settled`, `t_c_torque_s` (recovery of the torque command
  `1.5 p psi_f iq*` into a band of `torque_band_fraction` of the step) and `load_before_nm`;
- which current each distortion figure reads (spec, "Distortion of the real current"):
  `thd50`, `td` (and `thd50_spread`, `td_spread`, `thd_valid`, `fundamental_a`) are those
  of the samples at the period starts `t_k`, the figures reported since version 0.1
  (`Results.metrics` calls them `thd50_sampled`, `td_sampled`); `thd50_continuous` and
  `td_continuous`, each `{a, b, c}` in percent (`null` for load events), are those of the
  plant's current between the samples (modulated runs and runs with dead time replayed at
  64 points a period; FCS runs as the exact fit of the lines between the samples, within
  0.04 % of the replay: spec, "Distortion of the real current"), the ones
  to compare an FCS drive with a modulated one by;
- `n` (members in the ensemble) and `stats`: for every number of `metrics` (same nesting;
  for `thd50` and `td` also `mean_abc`, the mean of the phases formed per member) its
  `mean`, `std` (ddof = 1, `null` for one member), `ci95` (`[lo, hi]`, the 95 % Student
  t-interval of the mean, `null` for one member), `n` (members with a number), `missing`
  and `values` (per member, in member order);
- `settings`: `config` (`SimConfig.to_dict()` of member 0, complete: motor, controller
  motor, controller, speed loop, references, load, noise, plant, initial state),
  `speed_loop` (`kind`, `alpha_rad_s`, `alpha_hz`, `divider`, `ts_s`, the gains as built:
  `kp`, `ki` for the PI; `preset`, `kp`, `k`, `b1`, `b2`, `w0_rad_s` for the ESO; `i_max`,
  `rule`, the rule that produced them), `plant` (`integrator`, `substeps`, `load`),
  `initial_state` (`i_d0`, `i_q0`, `w_m0`, `theta_e0` per member), `window` (`[t0, t1]`),
  `ensemble` (`n`, `seed`, `theta_e0` and `noise_seeds` per member, `noisy`, `rule`):
  member i is `config` with `theta_e0` and `seed` replaced by entry i
  (`pmsm_fcs.experiments.settings.member_config`), which reruns it bit for bit.
Other top-level keys: `version`, `quick`, `elapsed_s`, `periods_simulated` (the control
periods of the distinct runs behind the results, each counted once, whether simulated now or
reused from a cache), `paper` (the paper's numbers), `scenarios` (their definitions),
`executor` (what ran the sweep), `engine` (`rust` or `python`: the closed loop that
simulated), `timings` (`sections`: per section of the plan (`paper`, `pareto`, `agreement`,
`robustness`, `sensitivity`) its `ensembles`, how many were `reused` from the cache and how
many `shared` their runs with an earlier section, the `periods` simulated for it in this
invocation, `wall_s` and `cpu_s` (seconds of worker time its simulations and measures took;
several workers overlap in time) and `predicted_s` (the progress bar's predicted work of its
runs, seconds of one core); `calibration_s` (the progress bar's calibration runs),
`runs_distinct`, `periods_distinct`, `cache` (its directory, or `null`), `elapsed_s` and
`figures_s` (of it, the seconds spent drawing the figures after the runs)),
`ensemble` (`n`, `seed`, `rule`,
`interval`, `theta_e0` and `noise_seeds` of the members; a noise seed `null` keeps the
scenario's own), `files` (the figures written, PNG and SVG), and the studies beyond the
paper:
- `pareto`: `points` (one per ensemble: `curve`, `ts`, `c`, `lambda_sw`, `f_sw_hz`, `thd50`
  and `td` (mean of the phases, percent; `null` unless `holds`), `holds` (every member
  holds), `reason`, `speed_mean_dev_rpm`, `evaluations_mean`, `scatter` (member 0), `n`,
  `stats`, `settings`; sphere curves also `budget_hit_fraction`, the share of the window's
  decisions at the node budget), `fronts` (per measure and curve, the Pareto front of the
  ensemble means as `[f_sw_hz, value]` pairs), `equal_fsw` (the curves of the l1 cost: per
  measure, rows of `f_sw_hz`, `values`
  per curve, `best`, `margin`, `tied`, `tie_rule` (`welch`: the 95 % Welch interval of the
  difference to the lowest contains 0; `resolution`: one run, within the sub-window
  scatter), with ensembles `ci95` per curve), `resolution`, `grid`, `curves` (l1, then l2),
  `bnb_available`, `hold_rpm`, `l2` (the curves of the squared cost against l2 single step:
  `base`, `curves`, `equal_fsw` (per measure, rows of `f_sw_hz`, `values` and `ci95` per
  curve, `vs_base` per long horizon: `rel` and `rel_ci95` (percent against the base; the
  Welch interval, `null` with one member) and `verdict` (`lower`, `higher`, `not
  resolved`)), `resolution` (the one-run tie rule's, of the l2 points),
  `budget_hit_fraction` (per sphere curve, the largest over its points that hold),
  `quick_ts` (a curve's fewer sample times in a quick run));
- `agreement`: `rows` (per `horizon` and `im_cost`: `agree` and `periods` per class,
  `replayed`) and `runs` (the counts of each run; single runs, member 0);
- `robustness`: `runs` (per `controller` and `fault`, ensemble means: `thd50`, `td`,
  `thd50_range_a` (member 0), `i_rms_error_a`, `speed_ripple_pp_rpm`, `speed_mean_dev_rpm`,
  `speed_max_dev_rpm`, `torque_ripple_std_nm`, `f_sw_hz`, `e_max_rpm`, `e_max_abs_rpm`,
  `t_c_s` (`null` when not `settled`), `settled`, `limited_fraction`, `n`, `stats`,
  `settings`) and `changes` (per `fault/controller` and metric: `worse_by`, the relative
  worsening, `null` where not comparable or where the run does not recover and the clean
  one does, and `degrades`), `degrade_fraction`;
- `sensitivity`: `points` (per speed loop `loop` (`pi`, `eso_paper`, `eso_bw`) and
  bandwidth `alpha_hz`: `e_max_rpm`, `t_c_s` (`null` unless `settled`), `t_c_torque_s`,
  `settled`, `speed_dev_before_rpm`, `steady_before`, `label`, `alpha_rad_s`, `n`, `stats`,
  `settings`), `alpha_hz`, `loops`, `rules`, `w0_per_alpha`, `scenario`, `strategy`,
  `horizon`, `speed_band_rpm`, `before_s`;
- `yardstick` (against FOC + SVPWM, 1000 rpm, 5 N m): `foc` (one per carrier: `curve`
  (`foc_svpwm`), `carrier_hz`, `f_sw_hz` (the plant's leg edges / 6 T), `thd50` and `td`
  (the current between the samples, mean of the phases, percent), `thd50_sampled`,
  `td_sampled` (the samples alone), `holds`, `reason`, `speed_mean_dev_rpm`, `n`, `stats`),
  `points` (per FCS curve, the Pareto study's points with their continuous `thd50`, `td`
  and `stats`), `fronts` (per measure and curve, `[f_sw_hz, value]`), `equal_fsw` (one row
  per carrier: `carrier_hz`, `f_sw_hz` (FOC's) and per measure `values` (per curve `mean`,
  `ci95`, `n`; per FCS curve also `verdict` by the report's rule on `claim`, `reason`,
  `diff` and `diff_ci95`, the Welch interval of FCS - FOC), `best`, `second`, `margin`
  and `margin_ci95` (second - best)), `claim`, `carriers_hz`, `curves`, `labels`,
  `operating_point`, `settings`; the Pareto study's points also carry `thd50_continuous`
  and `td_continuous`;
- `regime` (the regime map over the pulse number f_sw / f_1, held speed): `points` (one
  per ensemble: `curve`, `speed_rpm`, `ts`, `c`, `f_sw` [Hz], `f_sw_hz` and
  `pulse_number` (both f_sw / f_1), `thd50`, `td`, `thd50_sampled`, `td_sampled`,
  `holds`, `n`, `stats`), `speeds` (per `speed_rpm`: `f1_hz`, `rows` (per target pulse
  number: `target`, `pulse_number` (FOC's measured) and per measure the comparison of
  `yardstick`'s `equal_fsw`), `long_wins_up_to_pulse_number` (the largest target up to
  which, at every target, a long horizon has the lower TD with its interval excluding 0;
  `null` if not at the lowest)), `claim`, `long`, `pulses`, `speeds_rpm`, `grid`,
  `window_periods`, `settle_periods`, `labels`;
- `rig` (the paper's experiment rows under the rig model, spec "The rig model"): `runs`
  (the rows: `scenario`, `variant`), `records` (as `runs`' entries, their `settings.config`
  with the rig's keywords: `adc_bits`, `adc_full_scale`, `encoder_counts`,
  `current_noise_std`, `dead_time`), `periods`, `rig` (`pf.RigModel`'s fields:
  `current_noise_std`, `adc_bits`, `adc_full_scale` (`null`: 2 i_max), `encoder_lines`,
  `dead_time`), `assumptions` (the text lines the report prints) and `verdicts` (per claim
  `thd50`, `speed_offset`, `torque_offset`, `e_max`: `verdict`, `reason`, `diff` (the
  Welch difference, new - old), `paper_rel` [%]);
- `foc_step` (FOC's step response at the regime map's lowest pulse number, spec §12): one
  entry per response of the figure `foc_step.png`: `design` (`discrete`, the controller's
  own gains, or `continuous`, `kp = w_c L`, `ki = w_c R` given), `bandwidth_ratio`
  (`f_c ts`), `f_c_hz`, `kp`, `ki` (`null` for the discrete design), `overshoot_pct` (of
  the 2 -> 4 A step), `ts_s`, `pulse_number`;
- in `runs` and every study, `f_sw_hz` of a modulated row (`foc`, `deadbeat`,
  `modulation_limit`) is the plant's leg edges over 6 T, as `Results.metrics()["f_sw"]`;
  of an FCS row, the state transitions over 6 T.
Keys are only ever added, never renamed.
"""


# -- the text ---------------------------------------------------------------------------


def _intro(
    quick: bool, elapsed: float, periods: int, n_runs: int, ens: Optional[dict] = None
) -> list[str]:
    from .. import __version__, _core

    m = _core.MotorParams.paper()
    n = 1 if ens is None else ens["n"]
    seed = 0 if ens is None else ens["seed"]
    flags = (" --quick" if quick else "") + (f" --ensemble {n}" if ens else "")
    flags += f" --seed {seed}" if seed else ""
    return [
        "# pmsm-fcs: the paper's experiments on a simulated drive\n",
        f"pmsm-fcs {__version__}, {'quick' if quick else 'full'} run: {n_runs} ensembles of "
        f"{n} runs, {periods:,} control periods simulated in {elapsed:.1f} s of wall time. "
        f"Regenerate with `pmsm-fcs reproduce{flags}`.\n",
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
        "along each kept branch instead. Every run's complete settings (gains as used, plant "
        "integrator, initial state, window, ensemble) are in results.json (`settings`).\n",
        f"**Ensembles.** Every number below is the mean over an ensemble of n = {n} runs "
        f"(ensemble seed {seed}{'; fewer members than the full run' if quick else ''}) that "
        "differ in the initial electrical rotor angle, uniform over one period, and, where a "
        "scenario has sensor noise, in the noise seed; member i is the same for every "
        "controller. Without noise the switching pattern locks into a cycle that depends on "
        "the start, so one run is one draw. Brackets are 95 % confidence intervals of the "
        f"mean: the {statistics.METHOD} (Student t, ddof = 1); intervals of differences are "
        "Welch intervals. The sub-window spread of one run (member 0) is a different "
        "quantity and is shown separately (figure `thd_spread`).\n",
        verdicts.RULE + "\n",
    ]


def markdown(
    records: Sequence[dict],
    figures: dict[str, str],
    quick: bool,
    elapsed: float,
    periods: int,
    studies: Optional[dict[str, Any]] = None,
    run_info: Optional[dict[str, Any]] = None,
) -> str:
    """The text of report.md (``studies``: the summaries of :data:`STUDIES`, if run, and
    ``ensemble``)."""
    g = {n: scenarios.get(n, quick) for n in scenarios.names()}
    studies = studies or {}
    n_runs = len(plan(quick)) + sum(
        len(studies[name]["points" if name in ("pareto", "sensitivity") else "runs"])
        for name, _ in STUDIES
        if name in studies
    )
    md = _intro(quick, elapsed, periods, n_runs, studies.get("ensemble"))
    if run_info:
        md.append(
            f"Runs executed by: {run_info['executor']}; closed loop: the "
            f"{run_info['engine']} engine.\n"
        )
        if run_info.get("timings"):
            md.append(timings_markdown(run_info["timings"]))
    found = findings(records, quick)
    for name, mod in STUDIES:
        if name in studies:  # the per-fault list of robustness is in its section
            if mod is None:
                found += sensitivity_findings(studies[name])
                continue
            brief = mod.headline if mod is robustness else mod.findings
            found += brief(studies[name])
    md += ["## Findings\n", "\n".join(f"- {s}" for s in found) + "\n"]
    md += [
        "## 1. Steady state, 1000 rpm, 5 N m, Ts = 30 us (paper Table 2, Fig. 4)\n",
        _table(STEADY_HEADER, _steady_rows(records, "steady", "load", STEADY, PAPER["thd_sim"])),
        _window_note(records, "steady", "load"),
        "THD50 = sqrt(sum_{h=2..50} I_h^2) / I_1; TD = all non-fundamental content up to "
        "Nyquist (DC excluded) over I_1; both on the phase currents sampled once per period, "
        "at the period starts, with the fundamental at the mean electrical speed of the "
        "window. Broadband ripple leaks into each harmonic's resolution band, whose width "
        "falls as 1 / (window length), so THD50 of a longer window is lower: hence the stated "
        "window. f_sw = leg transitions / (6 T), the average device switching frequency. "
        "Speed pp and mean deviation are taken against the reference, torque std about the "
        "load.\n",
    ]
    if "subwindows" in figures:
        md.append(
            f"![THD50 spread: ensemble against one run's sub-windows]({figures['subwindows']})\n"
        )
    if "spectrum" in figures:
        md.append(f"![harmonic spectra at 1000 rpm, 5 N m]({figures['spectrum']})\n")
    md += [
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
        f"+-{SPEED_BAND_RPM:g} rpm of the reference (`not settled`: some member does not "
        f"within the run); t_c torque: until the torque command 1.5 p psi_f iq* stays within "
        f"+-{TORQUE_BAND_FRACTION * 100:g} % of the step around the new load.\n",
        _table(EVENT2_HEADER, _event_rows(records, "load_step", ("step_up", "step_down"))),
    ]
    if "fig5" in figures:
        md.append(f"![load step 5 N m]({figures['fig5']})\n")
    rows = []
    for k in DYNAMIC:
        rec, p = find_record(records, "experiment", k, "no_load"), PAPER["offsets_exp"].get(k)
        if rec is not None:
            m = rec["metrics"]
            rows.append(
                [
                    VARIANTS[k].label,
                    _mci(_stat(rec, "speed_max_dev_rpm"), 2),
                    _f(m["speed_ripple_pp_rpm"], 2),
                    _f(m["torque_max_dev_nm"]),
                    _f(m["torque_ripple_std_nm"]),
                    f"{p[0]} rpm / {p[1]} N m ({NOISELESS})" if p else "-",
                    _n(rec),
                ]
            )
    w = exp.windows[0]
    md += [
        "## 4. Experiment-like: 1000 rpm, load 0 -> 2 N m (paper Fig. 7-8, Table 3)\n",
        f"Steady offsets at zero load in [{w.t0}, {w.t1}) s: the largest deviation of the "
        "speed from its reference and of the torque from the load. The paper's numbers are "
        "from its rig; our simulation has no sensor model (noise, quantisation, encoder "
        f"resolution), so they are {NOISELESS}.\n",
        _table(OFFSET_HEADER, rows),
        *_rig_cite(studies, ("speed_offset", "torque_offset")),
        f"\nLoad step to 2 N m at {exp.events[0].t_step} s (bands as in section 3):\n",
        _table(
            EVENT1_HEADER, _event_rows(records, "experiment", ("step_up",), PAPER["load_step_exp"])
        ),
    ]
    if "fig8" in figures:
        md.append(f"![load step 2 N m]({figures['fig8']})\n")
    md += _rig_cite(studies, ("e_max",))
    md += [
        f"## 5. THD at a 50 Hz fundamental: 750 rpm, {thd.load_at(0.0):g} N m, 30 us "
        "(paper Table 4, experiment)\n",
        f"The paper's column is its rig's ({NOISELESS}).\n",
        *_rig_cite(studies, ("thd50",)),
        _table(
            STEADY_HEADER,
            _steady_rows(records, "thd50hz", "load", THD50HZ, PAPER["thd_exp"], " (rig)"),
        ),
        _window_note(records, "thd50hz", "load"),
    ]
    if "thd50hz" in figures:
        md.append(f"![phase currents at 50 Hz]({figures['thd50hz']})\n")
    if "spectrum50" in figures:
        md.append(f"![harmonic spectra at 50 Hz]({figures['spectrum50']})\n")
    rows = []
    for k in sweep_rows(quick):
        for ts in SAMPLE_TIMES:
            rec = find_record(records, "steady", k, "load", ts)
            if rec is not None:
                m = rec["metrics"]
                ok, _ = steady_check(rec)
                cells = [
                    _abc(m["thd50"], 2),
                    _mci(_stat(rec, "thd50", "mean_abc"), 2),
                    _abc(m["td"], 2),
                    _khz(m),
                    _f(m["speed_ripple_pp_rpm"], 2),
                    _f(m["torque_ripple_std_nm"]),
                    _f(m["i_q_rms_error_a"]),
                ]
                if not ok:
                    cells = [NOT_STEADY] * len(cells)
                rows.append([VARIANTS[k].label, f"{ts * 1e6:g}", *cells, _n(rec)])
    md += [
        "## 6. Sample times 10, 20, 30, 50 us (steady state, 1000 rpm, 5 N m)\n",
        "The paper does not state its sample time. Same scenario and window as section 1; "
        "the speed loop runs every 10 current periods at every sample time.\n",
        _table(SWEEP_HEADER, rows),
        f"![sample-time sweep]({figures['sweep']})\n" if "sweep" in figures else "",
    ]
    if "pareto" in studies:
        md += pareto.markdown(studies["pareto"], figures.get("pareto"))
    if "agreement" in studies:
        md += agreement.markdown(studies["agreement"])
    if "robustness" in studies:
        md += robustness.markdown(studies["robustness"], figures.get("robustness"))
    if "sensitivity" in studies:
        md += sensitivity_markdown(studies["sensitivity"], figures.get("sensitivity"))
    spent = ((run_info or {}).get("timings") or {}).get("sections", {})
    if "yardstick" in studies:
        md += yardstick_markdown(
            studies["yardstick"], figures.get("yardstick"), spent.get("yardstick")
        )
    if "regime" in studies:
        md += regime_markdown(studies["regime"], figures.get("regime"), spent.get("regime"))
        md += _step_text(studies.get("foc_step"), figures.get("foc_step"))
    if "rig" in studies:
        md += rig_markdown(studies["rig"], spent.get("rig"))
    md += [
        "## How the numbers are made\n",
        "Each period k: sample the currents, speed and angle at t_k; every 10th period run "
        "the speed loop (iq* from the PI or ESO, id* = 0); decide with u(k), the state the "
        "inverter holds during [t_k, t_k+1); apply the decision from t_k+1 (one period of "
        "computation delay); integrate the plant (RK4, 4 substeps per period) with the "
        "alpha-beta voltage of u(k) held. Every run starts at rest with the speed reference "
        "stepped at t = 0. Scenario timings are in results.json (`scenarios`); the code is "
        "`pmsm_fcs.simulation` (configuration and results; the plant and the closed loop "
        "are the Rust crate in `rust/sim`), `pmsm_fcs.experiments.scenarios`, "
        "`pmsm_fcs.analysis.metrics`, `pmsm_fcs.experiments.records`; ensembles and their "
        "statistics `pmsm_fcs.experiments.ensemble`, `pmsm_fcs.analysis.statistics`, the "
        "verdicts `pmsm_fcs.analysis.verdicts`; the studies beyond the paper are "
        "`pmsm_fcs.experiments.pareto`, `.agreement`, `.robustness` and `.sensitivity`, every "
        "ensemble one task of `pmsm_fcs.sweep`. Every figure is also written as SVG beside "
        "its PNG.\n",
        "## results.json\n",
        JSON_DOC,
    ]
    return "\n".join(md)
