"""The file-handling rule (pmsm_fcs.outputs; docs/user-guide.md, "Files: what is read and
what is written") tried as a hostile user would (issue 21): no output over an input or over
another output, a run's outputs published as a set, regular files only, every file error
with its file and line, a run too large for the memory refused with the figure, motor
files written atomically and read strictly, warnings for implausible motors and for
options the chosen strategy ignores."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

import pmsm_fcs as pf
from pmsm_fcs import cli, motors, outputs
from pmsm_fcs.cli import simulate_outputs
from pmsm_fcs.cli.simulate_inputs import read_series
from pmsm_fcs.errors import OutputPathError, ParameterError
from pmsm_fcs.plausibility import ImplausibleMotorWarning

OWN = ["simulate", "--t-end", "0.003", "--strategy", "single"]


@pytest.fixture
def no_run(monkeypatch):
    """Records a simulation instead of running it: a refusal must come before any work."""
    ran = []
    monkeypatch.setattr("pmsm_fcs.sweep.simulate", lambda *a: ran.append(a))
    return ran


def _refused(argv, capsys, *words):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert all(w in err for w in words), err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    return err


# -- 1, 2: no output over an input, no two outputs over each other ----------------------
@pytest.mark.parametrize("flag", ["--out", "--csv"])
def test_a_csv_sidecar_over_the_motor_file_is_refused(flag, tmp_path, capsys, no_run):
    motor = tmp_path / "drive.json"
    pf.MotorParams.paper().to_file(motor)
    before = motor.read_bytes()
    _refused([*OWN, "--motor", str(motor), flag, str(tmp_path / "drive.csv")], capsys,
             f"{flag} (its metadata)", "the input --motor")  # fmt: skip
    assert motor.read_bytes() == before and not no_run


def test_an_output_over_an_input_profile_is_refused_also_through_links(tmp_path, capsys, no_run):
    prof = tmp_path / "prof.csv"
    prof.write_text("0,300\n0.001,600\n")
    hard, soft = tmp_path / "hard.csv", tmp_path / "soft.npz"
    os.link(prof, hard)
    soft.symlink_to(prof)
    for out in (prof, hard, soft):
        _refused([*OWN, "--speed-csv", str(prof), "--out", str(out)], capsys,
                 "--out", "the input --speed-csv")  # fmt: skip
    # A relative path and an absolute one to the same file are the same file too.
    _refused([*OWN, "--load-csv", str(prof), "--csv", os.path.relpath(prof)], capsys,
             "the input --load-csv")  # fmt: skip
    assert prof.read_text() == "0,300\n0.001,600\n" and not no_run


def test_two_outputs_on_one_file_are_refused(tmp_path, capsys, no_run):
    a = tmp_path / "a.csv"
    _refused([*OWN, "--out", str(a), "--csv", str(a)], capsys, "--csv", "also the output --out")
    link = tmp_path / "b.csv"
    a.write_text("x")
    link.symlink_to(a)
    _refused([*OWN, "--out", str(a), "--csv", str(link)], capsys, "also the output --out")
    assert not no_run


# -- 4: a run's outputs as one set ----------------------------------------------------------
def test_outputs_are_published_as_a_set_and_stale_staging_is_removed(tmp_path, capsys):
    dead = tmp_path / ".pmsm-fcs-staging.999999999.0123456789ab"  # a killed run's
    dead.mkdir()
    (dead / "run.csv").write_text("half")
    part = tmp_path / ".pmsm-fcs-part.999999999.0123456789ab.run.npz"
    part.write_text("half")
    live = tmp_path / ".pmsm-fcs-staging.1.0123456789ab"  # pid 1 is alive: not touched
    live.mkdir()
    run, other = tmp_path / "run.csv", tmp_path / "other.csv"
    assert cli.main([*OWN, "--out", str(run), "--csv", str(other)]) == 0
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == [live.name, "other.csv", "other.json", "run.csv", "run.json"], names
    assert f"wrote {run}, {tmp_path / 'run.json'}, {other}, {tmp_path / 'other.json'}" in (
        capsys.readouterr().out
    )


def test_an_interrupted_publication_leaves_no_complete_looking_mixed_set(tmp_path, monkeypatch):
    # The previous run's set: a CSV and its sidecar.
    data, marker = tmp_path / "run.csv", tmp_path / "run.json"
    data.write_text("old")
    marker.write_text("old")
    real = os.replace
    calls = []

    def cut(src, dst):  # the process dies after the first rename
        calls.append(dst)
        if len(calls) == 2:
            raise OSError(errno.EIO, "power lost")
        return real(src, dst)

    monkeypatch.setattr(os, "replace", cut)
    with pytest.raises(OSError):
        with outputs.file_set([data, tmp_path / "b.npz"], [marker]) as staged:
            for p in staged.values():
                p.write_text("new")
    # The old sidecar went first: what is left is not marked complete.
    assert not marker.exists()
    assert [Path(c).name for c in calls] == ["run.csv", "b.npz"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv"]


def test_a_failure_while_writing_the_set_changes_nothing(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "sub" / "b.csv"
    a.write_text("old")
    with pytest.raises(OSError):
        with outputs.file_set([a, b]) as staged:
            staged[a].write_text("new")
            raise OSError(errno.ENOSPC, "No space left on device")
    assert a.read_text() == "old" and not b.exists()
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a.csv", "sub"]
    with pytest.raises(FileNotFoundError, match="not written"):  # a file left out
        with outputs.file_set([a, b]) as staged:
            staged[a].write_text("new")
    assert a.read_text() == "old"


def test_the_renames_of_a_set_hold_off_sigterm():
    got = []
    previous = signal.signal(signal.SIGTERM, lambda *a: got.append("TERM"))
    try:
        with outputs._signals_held():
            os.kill(os.getpid(), signal.SIGTERM)
            assert got == []  # held during the renames
        assert got == ["TERM"]  # delivered right after
    finally:
        signal.signal(signal.SIGTERM, previous)


# -- 3, 8, 9: inputs ------------------------------------------------------------------------
def test_a_byte_order_mark_is_not_a_header_and_the_run_says_which_it_took(tmp_path):
    prof = tmp_path / "prof.csv"
    prof.write_bytes("\ufeff0,300\r\n0.01,900\r\n".encode())
    said = []
    steps = read_series(prof, 1e5, "rpm", said.append)
    assert steps.initial == 300.0 and steps.changes == ((0.01, 900.0),)
    assert said == [f"{prof}: no header, 2 points read"]
    prof.write_bytes("\ufefft [s],speed [rpm]\n0,300\n".encode())
    said.clear()
    assert read_series(prof, 1e5, "rpm", said.append).initial == 300.0
    assert said == [f"{prof}: header 't [s],speed [rpm]' skipped, 1 point read"]
    # A first row with a number in it is data, and a wrong one is an error, not a header.
    prof.write_text("0,abc\n0.01,900\n")
    with pytest.raises(ParameterError, match="line 1 = '0,abc' is not allowed: expected two"):
        read_series(prof, 1e5, "rpm")


@pytest.mark.parametrize(
    "content,words",
    [
        (b"0,300\n0.1,9\xe9\n", ["line 2", "0xe9 is not UTF-8"]),
        (b"\x00\xff\xfe\x01binary", ["line 1", "not UTF-8"]),
        (b"0,300\n0.1\x00,5\n", ["line 2", "NUL"]),
        (b"0,300\n\n0.1,5,7\n", ["line 3 = '0.1,5,7'", "expected two numbers"]),
        (b"0,300\n0.1," + b"9" * 200_000 + b"\n", ["line 2", "field larger than field limit"]),
        (b"0,300\n0.0,5\n", ["line 2", "strictly increasing"]),
        (b"0,300\n0.1,nan\n", ["line 2", "value nan is not allowed"]),
        (b"t,v\n", ["no rows of numbers"]),
        (b"t;v\n0;300\n", ["line 2 = '0;300'", "separated by a comma, not ';'"]),
    ],
)
def test_every_profile_error_names_the_file_and_the_line(content, words, tmp_path, capsys, no_run):
    prof = tmp_path / "prof.csv"
    prof.write_bytes(content)
    _refused([*OWN, "--speed-csv", str(prof)], capsys, str(prof), *words)
    assert not no_run


def test_only_regular_files_are_read(tmp_path, capsys, no_run):
    fifo = tmp_path / "fifo.csv"
    os.mkfifo(fifo)
    missing = str(fifo.with_suffix(".toml"))
    for flag, path, kind in (("--speed-csv", "/dev/zero", "a character device"),
                             ("--load-csv", str(fifo), "a FIFO"),
                             ("--speed-csv", str(tmp_path), "a directory"),
                             ("--motor", missing, "no such file")):  # fmt: skip
        _refused([*OWN, flag, path], capsys, flag, kind)
    os.mkfifo(tmp_path / "m.json")
    with pytest.raises(ParameterError, match="a FIFO"):
        pf.MotorParams.from_file(tmp_path / "m.json")
    assert not no_run
    with pytest.raises(ParameterError, match="11 bytes, expected at most 4"):
        prof = tmp_path / "big.csv"
        prof.write_text("0,300\n0.1,5")
        outputs.read_input("--speed-csv", prof, limit=4)


def test_a_profile_from_standard_input_is_read_with_a_limit(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "pmsm_fcs.cli", *OWN, "--speed-csv", "-"],
        input="0,300\n0.001,600\n", capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "standard input: no header, 2 points read" in proc.stdout


# -- 10, 16: refused before the run ---------------------------------------------------------
def test_a_run_larger_than_the_memory_is_refused_with_the_figure(capsys, monkeypatch, tmp_path):
    monkeypatch.setattr(simulate_outputs, "_available_memory", lambda: 50 * 2**20)
    argv = ["simulate", "--t-end", "100", "--ts", "1e-6", "--csv", str(tmp_path / "r.csv")]
    err = _refused(argv, capsys, "100,000,001 periods", "GiB", "0.05 GiB is available")
    assert not list(tmp_path.iterdir()), err
    # What fits runs.
    assert cli.main([*OWN, "--out", str(tmp_path / "r.npz")]) == 0


def test_an_output_under_proc_is_refused_before_the_run(capsys, no_run):
    _refused([*OWN, "--out", "/proc/run.csv"], capsys, "--out", "virtual file system")
    _refused(["reproduce", "--quick", "--out", "/sys/kernel/pmsm"], capsys, "virtual file")
    assert not no_run


# -- 5, 6, 7, 13: motor files and datasheets --------------------------------------------------
def test_a_motor_file_is_written_whole_or_not_at_all(tmp_path, monkeypatch):
    for name in ("m.json", "m.toml"):
        path = tmp_path / name
        pf.MotorParams.paper().to_file(path)
        before = path.read_bytes()

        def half(self, text, *a, real=Path.write_text, **k):  # the disk fills up half way
            real(self, text[: len(text) // 2], *a, **k)
            raise OSError(errno.ENOSPC, "No space left on device")

        monkeypatch.setattr(Path, "write_text", half)
        with pytest.raises(OSError):
            pf.MotorParams(rs=2.0, ld=0.01, lq=0.01, psi_f=0.2, p=3, j=0.01).to_file(path)
        monkeypatch.undo()
        assert path.read_bytes() == before
        assert pf.MotorParams.from_file(path) == pf.MotorParams.paper()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.json", "m.toml"]


def test_a_json_key_given_twice_is_refused(tmp_path):
    path = tmp_path / "m.json"
    path.write_text('{\n "rs": 1.3,\n "ld": 0.0085, "lq": 0.0085, "psi_f": 0.175, "p": 4,\n'
                    ' "j": 0.008,\n "rs": 99.0\n}\n')  # fmt: skip
    with pytest.raises(ParameterError, match=r"line 5: key 'rs' is given twice \(1.3, then 99"):
        pf.MotorParams.from_file(path)
    path.write_bytes(b'{"rs": 1.3, "rs": 1.3')
    with pytest.raises(ParameterError, match="line 1: .*expected a JSON object"):
        pf.MotorParams.from_file(path)


@pytest.mark.parametrize("rtol", [float("nan"), -0.1, float("inf"), "0.1", True])
def test_from_datasheet_refuses_a_tolerance_that_checks_nothing(rtol):
    with pytest.raises(ParameterError, match="rtol = .* is not allowed: expected a finite"):
        motors.from_datasheet(r_ll=2.6, poles=8, j=0.008, vdc=311.0, i_max=10.0, l_ll=0.017,
                              ke_vpeak_per_krpm=31.7, kt_nm_per_apeak=99.0, rtol=rtol)  # fmt: skip


def test_an_implausible_motor_is_warned_about_not_refused(tmp_path, capsys):
    path = tmp_path / "slip.toml"
    pf.MotorParams.paper().replace(ld=8.5).to_file(path)
    with pytest.warns(ImplausibleMotorWarning) as caught:
        motor = pf.MotorParams.from_file(path)
    said = [str(w.message) for w in caught]
    assert any("ld / rs = 8.5 H / 1.3 ohm = 6.54 s" in m for m in said), said
    assert any("saliency lq / ld = 0.001" in m for m in said), said
    assert motor.ld == 8.5  # taken as given
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        motors.from_dict(pf.MotorParams.paper().to_dict())  # the paper's motor: no warning
    with pytest.warns(ImplausibleMotorWarning, match="saliency lq / ld = 100"):
        motors.from_gem({"p": 4, "l_d": 1e-4, "l_q": 1e-2, "j_rotor": 1e-3, "r_s": 1.0,
                         "psi_p": 0.1}, vdc=300.0, i_max=10.0)  # fmt: skip
    assert cli.main([*OWN, "--motor", str(path)]) == 0
    err = capsys.readouterr().err
    assert "warning: " in err and "6.54 s" in err and "Traceback" not in err, err


# -- 17: options the chosen strategy ignores ------------------------------------------------
@pytest.mark.parametrize(
    "extra,said",
    [
        (["--strategy", "single", "--node-budget", "5"],
         "--node-budget is ignored by --strategy single"),
        (["--strategy", "im", "--beam-width", "4"], "--beam-width is ignored by --strategy im"),
        (["--strategy", "bnb", "--relaxed-bound"],
         "--relaxed-bound is ignored by --strategy bnb"),
        (["--strategy", "full", "--im-cost", "accumulated"],
         "--im-cost is ignored by --strategy full"),
        (["--eso-gains", "bandwidth"], "--eso-gains is ignored by the pi speed loop"),
        (["--speed-loop", "none", "--iq", "0:1", "--alpha", "50"], "--alpha is ignored"),
        (["--iq", "0:1"], "--iq is ignored by the pi speed loop"),
        (["--quick"], "--quick is ignored without --scenario"),
    ],
)  # fmt: skip
def test_options_the_strategy_ignores_are_warned_about(extra, said, capsys):
    argv = [*OWN, *extra]
    if "--strategy" in extra:
        argv = argv[:3] + extra  # the extra's strategy replaces the default's
    assert cli.main(argv) == 0
    assert f"pmsm-fcs simulate: warning: {said}" in capsys.readouterr().err


def test_options_the_strategy_reads_are_not_warned_about(capsys):
    for extra in (["--strategy", "sphere", "--horizon", "2", "--node-budget", "100"],
                  ["--strategy", "im", "--im-cost", "accumulated"], ["--eso", "--eso-gains",
                  "bandwidth"]):  # fmt: skip
        assert cli.main([*OWN[:3], *extra]) == 0
        assert "warning" not in capsys.readouterr().err, extra


def test_check_distinct_names_both_options():
    with pytest.raises(OutputPathError, match=r"--b = './x' is not allowed: it is also the out"):
        outputs.check_distinct({"--a": "x", "--b": "./x"})
    outputs.check_distinct({"--a": "x", "--b": "y"}, {"--in": "-"})  # stdin is no file


def test_the_rule_is_documented_once():
    guide = (Path(__file__).parents[1] / "docs" / "user-guide.md").read_text()
    assert guide.count("## Files: what is read and what is written") == 1
    assert "file-handling rule" in outputs.__doc__  # and the module states the same rules


# -- what the hostile pass found besides ------------------------------------------------------
def test_motor_file_errors_name_the_file(tmp_path):
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)  # a RecursionError in json before
    with pytest.raises(ParameterError, match="deep.json: nested too deep"):
        pf.MotorParams.from_file(deep)
    nan = tmp_path / "nan.json"
    nan.write_text('{"rs": NaN, "ld": 0.0085, "lq": 0.0085, "psi_f": 0.175, "p": 4, "j": 0.008}')
    with pytest.raises(ParameterError, match=r"nan.json: rs = NaN is not allowed"):
        pf.MotorParams.from_file(nan)
    with pytest.raises(OutputPathError, match="virtual file system of the kernel"):
        pf.MotorParams.paper().to_file("/proc/motor.json")  # a raw FileNotFoundError before


def test_a_link_to_a_virtual_file_system_is_refused_before_the_run(tmp_path, capsys, no_run):
    link = tmp_path / "status.csv"
    link.symlink_to("/proc/self/status")
    _refused([*OWN, "--out", str(link)], capsys, "--out", "virtual file system")
    assert not no_run


def test_a_target_that_is_a_symbolic_link_keeps_the_link(tmp_path):
    real, link = tmp_path / "real.npz", tmp_path / "link.npz"
    real.write_text("old")
    link.symlink_to(real)
    assert cli.main([*OWN, "--out", str(link)]) == 0
    assert link.is_symlink() and real.stat().st_size > 3


def test_a_set_refuses_one_file_given_twice(tmp_path):
    a = tmp_path / "a.csv"
    with pytest.raises(OutputPathError, match="one file given twice"):
        with outputs.file_set([a, tmp_path / "." / "a.csv"]):
            pass
    assert not list(tmp_path.iterdir())
