"""Sweeps through an executor (pmsm_fcs.sweep): the same results in one process, in local
processes and on a Dask LocalCluster started here; results in task order; clear errors."""

from __future__ import annotations

import os
import sys

import pytest

import pmsm_fcs as pf
from pmsm_fcs import cli, scenarios, sweep
from pmsm_fcs.errors import ParameterError
from pmsm_fcs.simulation import SimConfig, Steps, rpm_to_rad_s

MOTOR = pf.MotorParams.paper()


def small_sweep(engine: str) -> list[sweep.Task]:
    """Five short closed-loop runs that differ in what a sweep varies: strategy, speed loop,
    noise (seeded), a mismatched controller model, the load."""
    w_ref = Steps(0.0, ((0.0, rpm_to_rad_s(600.0)),))
    base = SimConfig(MOTOR, w_ref=w_ref, t_end=0.03)
    configs = [
        base.replace(strategy="single", label="single"),
        base.replace(strategy="im", horizon=2, speed_loop="eso", label="im-eso"),
        base.replace(
            strategy="full", horizon=2, t_load=Steps(0.0, ((0.015, 2.0),)), label="full-load"
        ),
        base.replace(
            strategy="im", current_noise_std=0.05, speed_noise_std=0.1, seed=7, label="im-noise"
        ),
        base.replace(
            strategy="im",
            controller_motor=MOTOR.replace(ld=1.3 * MOTOR.ld, lq=1.3 * MOTOR.lq),
            label="im-mismatch",
        ),
    ]
    return [
        sweep.Task(sweep.simulate_summary, sweep.SimJob(c, engine), cost=float(i), label=c.label)
        for i, c in enumerate(configs)
    ]


@pytest.fixture(scope="module")
def serial_results():
    return sweep.run(small_sweep("auto"), sweep.SerialExecutor(), progress=False)


def test_serial_sweep_summarises_each_run(serial_results):
    labels = [r["label"] for r in serial_results]
    assert labels == ["single", "im-eso", "full-load", "im-noise", "im-mismatch"]
    for r in serial_results:
        assert r["periods"] == 1000 and r["f_sw_hz"] > 1000.0 and len(r["sha256"]) == 64
        assert r["w_m_final"] > 0.5 * rpm_to_rad_s(600.0)  # it accelerated
    # The runs really differ (so equal digests below mean equal runs, not equal inputs).
    assert len({r["sha256"] for r in serial_results}) == len(serial_results)


def test_local_processes_give_identical_results(serial_results):
    with sweep.ProcessExecutor(workers=2) as ex:
        assert ex.description == "2 local processes"
        local = sweep.run(small_sweep("auto"), ex, progress=False)
    assert local == serial_results


def test_dask_local_cluster_gives_identical_results(serial_results):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        with sweep.make_executor(scheduler=cluster.scheduler_address) as ex:
            assert isinstance(ex, sweep.DaskExecutor)
            dask_results = sweep.run(small_sweep("auto"), ex, progress=False)
    assert dask_results == serial_results


def test_explicit_rust_engine_sweep_matches_its_own_serial_run():
    # The engine name is part of the task (kept for compatibility: "rust" and "auto" are
    # the one closed loop), so a sweep is identical whichever executor runs it.
    tasks = small_sweep("rust")[:2]
    serial = sweep.run(tasks, progress=False)
    with sweep.ProcessExecutor(workers=2) as ex:
        assert sweep.run(tasks, ex, progress=False) == serial


def test_results_come_back_in_task_order_whatever_the_submission_order():
    # Dearest first: the submission order is the reverse of the task order here.
    names = ["steady", "load_step", "experiment", "thd50hz"]
    tasks = [sweep.Task(scenarios.get, n, cost=float(i)) for i, n in enumerate(names)]
    assert sweep._order(tasks) == [3, 2, 1, 0]
    with sweep.ProcessExecutor(workers=2) as ex:
        got = sweep.run(tasks, ex, progress=False)
    assert [s.name for s in got] == names


def test_progress_bar_counts_the_tasks(capsys):
    sweep.run([sweep.Task(scenarios.get, n) for n in ("steady", "thd50hz")], desc="demo")
    err = capsys.readouterr().err
    assert "demo" in err and "2/2" in err


def test_a_failing_task_names_itself():
    tasks = [sweep.Task(scenarios.get, "steady"), sweep.Task(scenarios.get, "nope", label="bad")]
    with pytest.raises(RuntimeError, match="'bad' failed.*'nope'"):
        with sweep.ProcessExecutor(workers=2) as ex:
            sweep.run(tasks, ex, progress=False)
    with pytest.raises(ParameterError, match="'nope'"):  # in-process: the error itself
        sweep.run(tasks, progress=False)


def test_executor_choice_and_bad_options():
    assert isinstance(sweep.make_executor(workers=1), sweep.SerialExecutor)
    ex = sweep.make_executor(workers=2)
    assert isinstance(ex, sweep.ProcessExecutor) and ex.workers == min(2, os.cpu_count() or 1)
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(ParameterError, match="workers"):
            sweep.make_executor(workers=bad)
    with pytest.raises(ParameterError, match="workers.*scheduler"):
        sweep.make_executor(workers=2, scheduler="tcp://127.0.0.1:1")
    with pytest.raises(ParameterError, match="scheduler = 'localhost'"):
        sweep.make_executor(scheduler="localhost")
    with pytest.raises(ParameterError, match="tasks contains"):
        sweep.run([object()], progress=False)
    with pytest.raises(ParameterError, match="engine = 'c'"):
        sweep.engine_name("c")
    with pytest.raises(ParameterError, match="engine = 'python'.*one closed loop"):
        sweep.engine_name("python")  # the Python loop is gone (an oracle in tests/ only)
    assert sweep.engine_name("auto") == sweep.engine_name("rust") == "rust"


def test_a_failed_run_is_reported_by_name_and_the_others_are_kept():
    # One run of the sweep diverges (a load of 1e6 N m): with errors="collect" it comes
    # back as a Failed naming it and saying why; the other runs are whole.
    tasks = small_sweep("auto")[:2]
    bad = SimConfig(MOTOR, t_load=1e6, t_end=0.02, label="absurd-load")
    tasks.insert(1, sweep.Task(sweep.simulate_summary, sweep.SimJob(bad), label=bad.label))
    for executor in (sweep.SerialExecutor(), sweep.ProcessExecutor(workers=2)):
        with executor as ex:
            got = sweep.run(tasks, ex, progress=False, errors="collect")
        assert [type(r).__name__ for r in got] == ["dict", "Failed", "dict"]
        failed = got[1]
        assert failed.label == "absurd-load"
        assert failed.error.startswith("ParameterError: t_load[")
        assert "absurd-load" in str(failed) and "in period" in str(failed)
        assert [r["label"] for r in (got[0], got[2])] == ["single", "im-eso"]
    with pytest.raises(ParameterError, match=r"t_load\[\d+\] = 1000000.0"):
        sweep.run(tasks, progress=False)  # errors="raise": the run's own error
    with pytest.raises(ParameterError, match="errors = 'skip'"):
        sweep.run(tasks, progress=False, errors="skip")


def test_missing_dask_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import fails as if not installed
    with pytest.raises(ModuleNotFoundError, match=r"pip install 'pmsm-fcs\[dask\]'"):
        sweep.make_executor(scheduler="tcp://127.0.0.1:8786")


def test_unreachable_scheduler_is_a_clear_error():
    pytest.importorskip("distributed")
    with pytest.raises(ConnectionError, match=r"'tcp://127.0.0.1:9'.*1 s"):
        sweep.DaskExecutor("tcp://127.0.0.1:9", timeout=1.0)  # the discard port: nobody


def test_reproduce_refuses_bad_executor_options(tmp_path, capsys):
    out = str(tmp_path / "r")
    assert cli.main(["reproduce", "--quick", "--out", out, "--workers", "0"]) == 2
    assert "workers = 0" in capsys.readouterr().err
    assert cli.main(["reproduce", "--quick", "--out", out, "--scheduler", "nowhere"]) == 2
    assert "scheduler = 'nowhere'" in capsys.readouterr().err


def test_workers_are_capped_at_the_cpus_and_the_tasks():
    cpus = os.cpu_count() or 1
    ex = sweep.ProcessExecutor(1000)
    assert ex.workers == cpus and ex.capped
    assert f"asked for 1000: capped at the {cpus} CPUs" in ex.description
    assert not sweep.ProcessExecutor(1).capped
    with sweep.ProcessExecutor(cpus) as ex:  # one task: one process, not one per CPU
        assert list(ex.imap([sweep.Task(abs, -3)])) == [(0, 3)]
        assert len(ex._pool._processes) == 1


def test_workers_start_with_one_blas_thread_and_a_heap_that_keeps_its_blocks(monkeypatch):
    """The workers' environment (``executors._WORKER_ENV``): one thread per numeric library
    and glibc's thresholds that keep freed trace memory for the next task; a variable the
    user set is left as set."""
    monkeypatch.delenv("MALLOC_MMAP_THRESHOLD_", raising=False)
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "12345")
    names = ["OPENBLAS_NUM_THREADS", "MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_"]
    with sweep.ProcessExecutor(workers=1) as ex:
        got = sweep.run([sweep.Task(os.getenv, n) for n in names], ex, progress=False)
    assert got[:2] == ["1", str(32 << 20)] and got[2] == "12345"
    assert "MALLOC_MMAP_THRESHOLD_" not in os.environ  # set only while the workers start
