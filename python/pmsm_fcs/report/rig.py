"""The text of the rig section (:mod:`pmsm_fcs.experiments.rig`): the paper's experiment
claims under the stated rig model, each judged by the report's rule
(:mod:`pmsm_fcs.analysis.verdicts`), with the assumptions printed."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, Optional

from ..analysis import verdicts as _rule
from ..experiments.paper import PAPER, find_record
from .findings import _abs, _rel_text, compare, scalar_verdict
from .tables import _mci, _paper_rel, _stat
from .timings import section_timing

#: The claims: key, text, and the paper's relative change [%] (new against old).
CLAIMS = {
    "thd50": "THD at 50 Hz, IM MPCC against MPCC (Table 4)",
    "speed_offset": "Steady speed offset at 1000 rpm, IM MPCC against MPCC",
    "torque_offset": "Steady torque offset at 1000 rpm, IM MPCC against MPCC",
    "e_max": "Load step 0 -> 2 N m, speed dip, IM MPCC+DC against IM MPCC (Table 3)",
}


def verdicts(records: Sequence[dict]) -> dict[str, dict[str, Any]]:
    """The verdict of every claim of :data:`CLAIMS` on the rig section's records."""
    t_mp, t_im = (find_record(records, "thd50hz", k, "load") for k in ("mpcc", "im"))
    o_mp, o_im = (find_record(records, "experiment", k, "no_load") for k in ("mpcc", "im"))
    e_im, e_dc = (find_record(records, "experiment", k, "step_up") for k in ("im", "im_dc"))
    off = PAPER["offsets_exp"]
    out = {
        "thd50": compare(t_im, t_mp, "thd50", _paper_rel("thd_exp", "im", "mpcc"))["mean"],
        "speed_offset": scalar_verdict(
            o_im, o_mp, "speed_max_dev_rpm", 100.0 * (off["im"][0] / off["mpcc"][0] - 1.0)
        ),
        "torque_offset": scalar_verdict(
            o_im, o_mp, "torque_max_dev_nm", 100.0 * (off["im"][1] / off["mpcc"][1] - 1.0)
        ),
    }
    ls = PAPER["load_step_exp"]
    paper = 100.0 * (abs(ls["im_dc"][0]) / abs(ls["im"][0]) - 1.0)
    # |e_max|: the dips are negative; the claim is that DC makes the dip smaller.
    out["e_max"] = _rule.verdict(
        _abs(_stat(e_dc, "e_max_rpm")), _abs(_stat(e_im, "e_max_rpm")), paper
    )
    return {k: _jsonable(v) for k, v in out.items()}


def _jsonable(v: dict[str, Any]) -> dict[str, Any]:
    return {k: v[k] for k in ("verdict", "reason", "diff", "paper_rel")}


def _row(label: str, rec: Optional[dict], key: str, paper: Any, nd: int = 2) -> str:
    st = _stat(rec, key, "mean_abc") or _stat(rec, key)
    return f"| {label} | {_mci(st, nd)} | {paper} |"


def rig_markdown(
    summary: Mapping[str, Any], timing: Optional[Mapping[str, Any]] = None
) -> list[str]:
    """The section: assumptions, the rows' numbers with intervals, the verdicts."""
    recs = summary["records"]
    v = summary["verdicts"]
    t = {k: find_record(recs, "thd50hz", k, "load") for k in ("mpcc", "im")}
    o = {k: find_record(recs, "experiment", k, "no_load") for k in ("mpcc", "im")}
    e = {k: find_record(recs, "experiment", k, "step_up") for k in ("im", "im_dc")}
    n = next((r.get("n") for r in recs), None)
    thd, off, ls = PAPER["thd_exp"], PAPER["offsets_exp"], PAPER["load_step_exp"]
    md = [
        "## Rig: the paper's experiment rows under a stated rig model\n",
        "The paper's Section 5 rows (section 1 marks them not comparable with a noiseless "
        "simulation), rerun with the same scenarios and rows and the measurement chain and "
        'inverter of `pmsm_fcs.RigModel` (spec, "The rig model"). The assumptions:\n',
        *[f"- {line}" for line in summary["assumptions"]],
        "",
        f"Ensembles of {n} members, 95 % intervals of the mean.\n",
        "| row | under the rig | the paper's experiment |",
        "|---|---|---|",
        _row("THD50 MPCC [%] (mean of phases)", t["mpcc"], "thd50", f"{_mean(thd['mpcc'])}"),
        _row("THD50 IM MPCC [%]", t["im"], "thd50", f"{_mean(thd['im'])}"),
        _row("max speed offset MPCC [rpm]", o["mpcc"], "speed_max_dev_rpm", off["mpcc"][0]),
        _row("max speed offset IM MPCC [rpm]", o["im"], "speed_max_dev_rpm", off["im"][0]),
        _row("max torque offset MPCC [N m]", o["mpcc"], "torque_max_dev_nm", off["mpcc"][1]),
        _row("max torque offset IM MPCC [N m]", o["im"], "torque_max_dev_nm", off["im"][1]),
        _row("e_max IM MPCC [rpm]", e["im"], "e_max_rpm", ls["im"][0]),
        _row("e_max IM MPCC+DC [rpm]", e["im_dc"], "e_max_rpm", ls["im_dc"][0]),
        _row("t_c IM MPCC [s]", e["im"], "t_c_s", ls["im"][1], 3),
        _row("t_c IM MPCC+DC [s]", e["im_dc"], "t_c_s", ls["im_dc"][1], 3),
        "",
        "Verdicts (the report's rule: the interval of the difference against the paper's "
        "direction):\n",
    ]
    for key, text in CLAIMS.items():
        c = v[key]
        md.append(
            f"- **{text}: {c['verdict']}** (under the rig model: {_rel_text(c)}; the paper: "
            f"{c['paper_rel']:+.1f} %{'; ' + c['reason'] if c['reason'] else ''})."
        )
    md += _quantum(recs, summary)
    md.append(
        "\nThe sizes are not compared, only the directions: the rig's own noise, its "
        "encoder's filtering and its speed-loop gains are not given by the paper, and each "
        "moves the absolute THD and offsets." + section_timing(timing) + "\n"
    )
    return md


def _quantum(recs: Sequence[dict], summary: Mapping[str, Any]) -> list[str]:
    """What one count of the encoder's speed estimate does to the PI speed loop's iq*."""
    rec = find_record(recs, "experiment", "mpcc", "no_load")
    if rec is None:
        return []
    sl = rec["settings"]["speed_loop"]
    counts = 4 * summary["rig"]["encoder_lines"]
    dw = 2.0 * math.pi / (counts * sl["ts_s"])
    return [
        f"\nOne count of the speed estimate is {dw:.2f} rad/s ({dw * 60 / (2 * math.pi):.1f} "
        f"rpm); through the PI speed loop's kp = {sl['kp']:.2f} A s/rad it moves iq* by "
        f"{sl['kp'] * dw:.1f} A at every speed-loop instant where the count difference "
        "changes: steps of that size in the torque command, the size of the torque "
        "offsets above."
    ]


def _mean(xs: Sequence[float]) -> str:
    return f"{sum(xs) / len(xs):.2f}"


def findings(summary: Mapping[str, Any]) -> list[str]:
    """The rig section's verdicts, one line each, for the report's findings."""
    return [
        f'**Under the rig model (section "Rig"), {CLAIMS[k]}: {c["verdict"]}** '
        f"({_rel_text(c)}; the paper: {c['paper_rel']:+.1f} %)."
        for k, c in summary["verdicts"].items()
    ]


def verdict_text(summary: Optional[Mapping[str, Any]], key: str) -> Optional[str]:
    """``under the rig model of section "Rig": <verdict>`` for the paper table, or None
    without the section."""
    if not summary:
        return None
    return f'under the rig model of section "Rig": {summary["verdicts"][key]["verdict"]}'


def cite(studies: dict[str, Any], keys: Sequence[str]) -> list[str]:
    """The rig section's verdicts on these claims, for the tables that mark the paper's
    rig rows not comparable with the noiseless simulation (nothing without the section)."""
    texts = [verdict_text(studies.get("rig"), k) for k in keys]
    if not all(texts):
        return []
    return [" ".join(f"{CLAIMS[k]}: {t}." for k, t in zip(keys, texts)) + "\n"]


__all__ = ["CLAIMS", "cite", "findings", "rig_markdown", "verdict_text", "verdicts"]
