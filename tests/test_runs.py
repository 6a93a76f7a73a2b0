"""The reproduction's execution (``pmsm_fcs.experiments.runs``, ``plan``, ``cache``): runs
shared across sections are made once and give the same numbers, the members of an ensemble
run in batch calls, the cache reuses exactly what did not change, the progress estimate
follows the work, and a killed worker names its task and signal and keeps what finished."""

from __future__ import annotations

import os
import signal
import time

import numpy as np
import pytest

from pmsm_fcs import _core, sweep
from pmsm_fcs import simulation as sim
from pmsm_fcs.experiments import cache as cache_mod
from pmsm_fcs.experiments import ensemble, plan, runs, scenarios
from pmsm_fcs.progress import Remaining

MEASURED: list[str] = []  # which needs were measured in this process (SerialExecutor)


def _config(ts: float = 30e-6, t_end: float = 0.004, strategy: str = "single") -> sim.SimConfig:
    return sim.SimConfig(
        _core.MotorParams.paper(),
        strategy=strategy,
        ts=ts,
        w_ref=sim.Steps(50.0),
        t_end=t_end,
        label="tiny",
    )


def measure(arg, index, r):
    MEASURED.append(f"{arg} {index}")
    return {"i_q": r.i_q.copy(), "periods": len(r)}


def combine(arg, per):
    return {"arg": arg, "i_q_mean": [float(np.mean(p["i_q"])) for p in per], "n": len(per)}


def _need(section, arg, configs):
    return runs.Need(section, str(arg), tuple(configs), measure, combine, arg)


def test_a_run_two_needs_share_is_made_once_and_measured_by_each():
    members = ensemble.members(3, 0)
    a = [m.apply(_config()) for m in members]
    b = [m.apply(_config()) for m in members]  # equal, other objects
    other = [m.apply(_config(ts=20e-6)) for m in members]
    needs = [_need("s1", "a", a), _need("s2", "b", b[:1]), _need("s1", "c", other)]
    units = runs.units(needs)
    assert len(units) == 2
    assert [len(u.configs) for u in units] == [3, 3]
    assert [(n.arg, pos) for n, pos in units[0].uses] == [("a", (0, 1, 2)), ("b", (0,))]
    res = runs.run_unit(units[0])
    assert res["periods"] == sum(c.n_periods for c in a)  # three runs, not four
    # The shared run gives what a run of its own gives, bit for bit.
    alone = sim.run(b[0])
    assert res["outputs"][1]["i_q_mean"] == [float(np.mean(alone.i_q))]
    assert res["outputs"][0]["i_q_mean"][0] == res["outputs"][1]["i_q_mean"][0]


def test_members_are_batched_in_chunks_that_bound_the_memory(monkeypatch):
    configs = [m.apply(_config()) for m in ensemble.members(5, 0)]
    n = configs[0].n_periods
    monkeypatch.setattr(runs, "MAX_BATCH_PERIODS", 2 * n)
    assert runs._chunks(configs) == [[0, 1], [2, 3], [4]]
    calls = []
    real = sim.run_batch
    monkeypatch.setattr(sim, "run_batch", lambda cs, **kw: calls.append(len(cs)) or real(cs, **kw))
    out = runs.run_unit(runs.units([_need("s", "x", configs)])[0])["outputs"][0]
    assert calls == [2, 2, 1]
    assert out["i_q_mean"] == [float(np.mean(sim.run(c).i_q)) for c in configs]


def test_keys_follow_every_setting_and_the_build():
    c = _config()
    assert runs.run_key(c) == runs.run_key(_config())
    assert runs.run_key(c) != runs.run_key(c.replace(theta_e0=1e-9))
    n = _need("s", "x", [c])
    assert runs.need_key(n, "v1") == runs.need_key(_need("s", "x", [_config()]), "v1")
    assert runs.need_key(n, "v1") != runs.need_key(n, "v2")  # version or core build
    assert runs.need_key(n, "v1") != runs.need_key(_need("s", "y", [c]), "v1")  # its argument
    assert "core" in cache_mod.identity() and "pmsm-fcs" in cache_mod.identity()


def _sections(ts_b: float):
    members = ensemble.members(2, 0)

    def needs_a(quick, engine, ms, seed):
        return [_need("A", f"a{i}", [m.apply(_config(t_end=0.002 * (i + 1))) for m in ms])
                for i in range(2)]  # fmt: skip

    def needs_b(quick, engine, ms, seed):
        return [_need("B", "b", [m.apply(_config(ts=ts_b)) for m in ms])]

    def summarise(entries, quick):
        return entries

    return members, (plan.Section("A", needs_a, summarise), plan.Section("B", needs_b, summarise))


def test_the_cache_recomputes_only_the_section_whose_setting_changed(tmp_path):
    store = cache_mod.Cache(tmp_path / "cache")
    members, sections = _sections(30e-6)
    MEASURED.clear()
    first, t1 = plan.execute(True, members, 0, "rust", None, False, store, sections)
    assert len(MEASURED) == 6 and [t1["sections"][s]["reused"] for s in "AB"] == [0, 0]
    MEASURED.clear()
    again, t2 = plan.execute(True, members, 0, "rust", None, False, store, sections)
    assert MEASURED == [] and again == first
    assert [t2["sections"][s]["reused"] for s in "AB"] == [2, 1]
    assert t2["sections"]["A"]["periods"] == 0
    _, changed = _sections(20e-6)  # one setting of section B
    MEASURED.clear()
    third, t3 = plan.execute(True, members, 0, "rust", None, False, store, changed)
    assert sorted(MEASURED) == ["b 0", "b 1"]
    assert third["A"] == first["A"] and third["B"] != first["B"]
    assert [t3["sections"][s]["reused"] for s in "AB"] == [2, 0]
    assert t3["sections"]["B"]["periods"] == 2 * _config(ts=20e-6).n_periods


def test_an_unreadable_cache_entry_is_recomputed(tmp_path):
    store = cache_mod.Cache(tmp_path)
    store.put("ab" + "0" * 62, {"x": 1})
    assert store.get("ab" + "0" * 62) == {"x": 1}
    (tmp_path / "ab" / ("ab" + "0" * 62 + ".pkl")).write_bytes(b"not a pickle")
    assert store.get("ab" + "0" * 62) is None
    assert store.get("cd" + "0" * 62) is None


def test_calibrated_work_is_periods_times_the_cost_of_the_controller():
    cheap, dear = _config(), _config(strategy="full")
    cost = runs.calibrate([cheap, dear, cheap.replace(theta_e0=0.5)])
    assert set(cost) == {runs.controller_of(cheap), runs.controller_of(dear), "measure"}
    assert all(v > 0 for v in cost.values())
    configs = (cheap, cheap.replace(theta_e0=0.5))
    need = runs.Need("s", "x", configs, measure, combine, "x", measured=0.25)
    unit = runs.units([need])[0]
    per, m = cost[runs.controller_of(cheap)], cost["measure"]
    assert runs.work(unit, cost) == pytest.approx((per + 0.25 * m) * 2 * cheap.n_periods)
    s = pareto_scenario()
    assert runs.measured_fraction(s) == pytest.approx(0.4 / (0.4 + scenarios.PARETO_SETTLE_S))


def pareto_scenario():
    return scenarios.get("pareto")


def test_the_remaining_time_follows_the_work_not_the_tasks():
    """Tasks of very different cost, dearest first (as the reproduction runs them): counted
    by tasks the estimate after the first task would be off by a factor 20; by work it is
    exact when each unit of work takes the same time, and within the spread of the cost
    prediction otherwise."""
    costs = [100.0, 80.0, 60.0] + [1.0] * 60
    total = sum(costs)
    est, t = Remaining(total), 0.0
    assert est.left(0.0) is None
    for c in costs:
        t += 0.5 * c  # 0.5 s per unit of work
        assert est.update(c, t) == pytest.approx(0.5 * (total - est.done))
    # Predictions off by -25 % to +25 % per task: the estimate stays within 30 %.
    rng = np.random.default_rng(1)
    est, t, true_left = Remaining(total), 0.0, None
    actual = [c * rng.uniform(0.75, 1.25) for c in costs]
    for k, c in enumerate(costs):
        t += actual[k]
        left = est.update(c, t)
        true_left = sum(actual[k + 1 :])
        if true_left > 0.1 * sum(actual):
            assert abs(left - true_left) <= 0.3 * true_left
    with pytest.raises(Exception, match="work"):
        est.update(float("nan"), 1.0)


def _quick_task(flag):
    open(flag, "w").close()  # tell the other task that this one is done
    return 42


def _killed_task(flag):
    deadline = time.monotonic() + 120
    while not os.path.exists(flag) and time.monotonic() < deadline:
        time.sleep(0.05)  # let the other worker finish first, however loaded the machine
    time.sleep(2.0)  # and hand its result back
    os.kill(os.getpid(), signal.SIGKILL)


def test_a_killed_worker_names_its_task_and_signal_and_keeps_what_finished(tmp_path):
    flag = str(tmp_path / "fine-done")
    tasks = [sweep.Task(_quick_task, flag, cost=2.0, label="fine"),
             sweep.Task(_killed_task, flag, cost=1.0, label="doomed run")]  # fmt: skip
    with sweep.ProcessExecutor(2) as ex:
        with pytest.raises(sweep.WorkerDied) as info:
            sweep.run(tasks, ex, progress=False)
    err = info.value
    assert [r[0] for r in err.running] == ["doomed run"]
    assert "SIGKILL" in err.running[0][2] and "SIGKILL (9)" in str(err)
    assert "fine" not in str(err).split("had finished")[0]  # the innocent task is not blamed
    assert err.finished == {0: 42} and err.total == 2
