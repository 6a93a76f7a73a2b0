"""The reproduction's rig section: the paper's experiment rows rerun under the rig model,
their settings carrying the rig, verdicts by the report's rule, the text citing them."""

from __future__ import annotations

import pytest

from pmsm_fcs.analysis import verdicts
from pmsm_fcs.experiments import ensemble, plan, rig
from pmsm_fcs.report.rig import CLAIMS, cite, rig_markdown


@pytest.fixture(scope="module")
def summary():
    section = [s for s in plan.SECTIONS if s.name == "rig"]
    assert len(section) == 1
    members = ensemble.members(ensemble.default_n(True))
    entries, timings = plan.execute(True, members, ensemble.DEFAULT_SEED, "rust", None, False,
                                    None, section)  # fmt: skip
    return rig.summarise(entries["rig"], True), timings["sections"]["rig"]


@pytest.mark.slow
def test_the_rows_run_under_the_rig_and_are_judged_by_the_rule(summary):
    s, timing = summary
    assert timing["ensembles"] == len(rig.ROWS) and timing["periods"] > 0
    for rec in s["records"]:
        cfg = rec["settings"]["config"]
        assert (cfg["adc_bits"], cfg["encoder_counts"], cfg["dead_time"]) == (12, 10_000, 2e-6)
        assert rec["n"] == rig.MAX_MEMBERS[0]
    assert set(s["verdicts"]) == set(CLAIMS)
    for v in s["verdicts"].values():
        assert v["verdict"] in verdicts.VERDICTS
        if v["diff"] is not None and v["verdict"] != verdicts.NOT_RESOLVED:
            lo, hi = v["diff"]["ci95"]
            assert not lo <= 0.0 <= hi
            assert (v["verdict"] == verdicts.REPRODUCES) == ((lo > 0) == (v["paper_rel"] > 0))
    text = "\n".join(rig_markdown(s, timing))
    assert "## Rig:" in text and "12 bits over +-20 A" in text and "10000 counts/rev" in text
    for key, claim in CLAIMS.items():
        assert f"{claim}: {s['verdicts'][key]['verdict']}" in text
    cited = cite({"rig": s}, ("thd50",))
    want = f'under the rig model of section "Rig": {s["verdicts"]["thd50"]["verdict"]}'
    assert cited and want in cited[0]
    assert cite({}, ("thd50",)) == []
