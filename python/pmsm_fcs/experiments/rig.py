"""The paper's experiment rows under the rig model (issue 19, item 6).

The paper's Section 5 measures on a bench: Table 4 (THD at 50 Hz, MPCC 10.55 % against IM
MPCC 8.01 %), the steady offsets at 1000 rpm (4.35 / 2.31 rpm, 0.28 / 0.19 N m) and Table 3
(the load step with and without the ESO's compensation). The report's section 1 marks them
"not comparable: noiseless simulation". This section reruns the same scenarios and rows
(:mod:`pmsm_fcs.experiments.paper`: ``thd50hz`` with MPCC and IM, ``experiment`` with MPCC,
IM and IM+DC) with :class:`pmsm_fcs.RigModel`'s measurement chain and dead time added,
ensembles and intervals as elsewhere, and judges each claim by the report's rule.

``summarise`` gives ``runs`` (the rows), ``records`` (as the paper section's, one per
window and event), ``rig`` (the model's fields), ``assumptions`` (its text) and
``verdicts``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from .. import simulation as sim
from . import paper, runs, scenarios
from . import settings as _settings
from .ensemble import Member

#: The rig of this section (the defaults of :class:`pmsm_fcs.RigModel`).
RIG = sim.RigModel()
#: (scenario, variant) of the paper's experiment rows rerun here.
ROWS = (
    ("thd50hz", "mpcc"),
    ("thd50hz", "im"),
    ("experiment", "mpcc"),
    ("experiment", "im"),
    ("experiment", "im_dc"),
)
#: At most this many of the reproduction's members per row (quick, full): the section's
#: share of the full run's 300 s budget. Measured on this machine (2 cores shared): 8
#: members took 27.0 s of worker CPU in full mode (most of it the records' continuous THD
#: of the dead-time runs), 4 members 5.3 s in quick mode.
MAX_MEMBERS = (2, 6)


@dataclass(frozen=True)
class RigJob:
    """One row under the rig: the paper's job and the rig it adds."""

    job: paper.Job
    rig: sim.RigModel = RIG


def config(job: RigJob) -> sim.SimConfig:
    """The paper's configuration of the row with the rig's keywords."""
    sc = scenarios.get(job.job.scenario, job.job.quick)
    base = paper.config(sc, paper.VARIANTS[job.job.variant], job.job.ts)
    return base.replace(**job.rig.keywords())


def need(job: RigJob) -> runs.Need:
    """The row's ensemble under the rig."""
    base = config(job)
    configs = tuple(m.apply(base) for m in job.job.members)
    label = f"rig {job.job.scenario} {job.job.variant}"
    measured = runs.measured_fraction(scenarios.get(job.job.scenario, job.job.quick))
    return runs.Need("rig", label, configs, measure, combine, job, measured)


def measure(job: RigJob, index: int, r: sim.Results) -> dict[str, Any]:
    """Member ``index``'s records (as the paper section's)."""
    return paper.measure(job.job, index, r)


def combine(job: RigJob, per: list[dict[str, Any]]) -> dict[str, Any]:
    """The ensemble's records, with the settings of the rig configuration."""
    st = _settings.settings(config(job), job.job.members, job.job.seed)
    return {
        "records": paper.ensemble_records([p["records"] for p in per], st),
        "periods": sum(p["periods"] for p in per),
    }


def needs(quick: bool, engine: str, members: tuple[Member, ...], seed: int) -> list[runs.Need]:
    """The rows of :data:`ROWS` at the paper's main period, as ensembles of the first
    :data:`MAX_MEMBERS` members (quick, full)."""
    members = members[: MAX_MEMBERS[0 if quick else 1]]
    return [
        need(RigJob(paper.Job(sc, v, paper.TS_MAIN, quick, engine, False, members, seed)))
        for sc, v in ROWS
    ]


def summarise(outputs: Sequence[dict[str, Any]], quick: bool = False) -> dict[str, Any]:
    """The records of every row, the rig, its assumptions and the verdicts."""
    from ..report.rig import verdicts  # the report's rule and texts

    records = [rec for res in outputs for rec in res["records"]]
    motor = paper_motor()
    return {
        "runs": [{"scenario": sc, "variant": v} for sc, v in ROWS],
        "records": records,
        "periods": sum(res["periods"] for res in outputs),
        "rig": RIG.to_dict(),
        "assumptions": RIG.describe(motor, paper.TS_MAIN, paper_divider()),
        "verdicts": verdicts(records),
    }


def findings(summary: dict[str, Any]) -> list[str]:
    """The section's lines for the report's findings (:func:`pmsm_fcs.report.rig.findings`)."""
    from ..report.rig import findings as _findings

    return _findings(summary)


def paper_motor() -> Any:
    """The simulated motor of the paper's scenarios."""
    return config(RigJob(paper.Job("thd50hz", "mpcc", paper.TS_MAIN, True, "rust"))).drive.motor


def paper_divider() -> int:
    """The speed loop's divider of the paper's scenarios."""
    return config(RigJob(paper.Job("thd50hz", "mpcc", paper.TS_MAIN, True, "rust"))).speed_divider


__all__ = [
    "MAX_MEMBERS",
    "RIG",
    "ROWS",
    "RigJob",
    "combine",
    "config",
    "findings",
    "measure",
    "need",
    "needs",
    "summarise",
]
