"""Output files are checked before the work and written whole or not at all: bad paths get
one line and exit status 2 before any simulation, a full disk leaves the previous results
as they were, and the path written is the path given."""

from __future__ import annotations

import contextlib
import errno
import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pmsm_fcs import cli, outputs
from pmsm_fcs.errors import OutputPathError, ParameterError

SIM = ["simulate", "--scenario", "steady", "--quick", "--t-end", "0.003", "--strategy", "single"]


@contextlib.contextmanager
def _tmpfs(path: Path, options: str):
    """A real small tmpfs at ``path`` (root can mount one here and in CI), or None."""
    path.mkdir()
    proc = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)], capture_output=True
    )
    try:
        yield proc.returncode == 0
    finally:
        if proc.returncode == 0:
            subprocess.run(["umount", str(path)], check=True)


# -- checked before the work -----------------------------------------------------------
@pytest.mark.parametrize(
    "target,why",
    [
        ("", "expected a file path"),
        ("/dev/full", "not a regular file"),
        (".", "it is a directory"),
        ("x.txt", "expected a file ending in .npz, .csv"),
        ("/etc/passwd/x.npz", "is not a directory"),
    ],
)
def test_bad_simulate_outputs_are_refused_before_the_run(target, why, capsys, monkeypatch):
    ran = []
    monkeypatch.setattr("pmsm_fcs.sweep.simulate", lambda *a: ran.append(a))
    assert cli.main([*SIM, "--out", target]) == 2
    err = capsys.readouterr().err
    assert why in err and "--out" in err, err
    assert len(err.strip().splitlines()) == 1
    assert not ran  # refused before anything was simulated


def test_bad_reproduce_outputs_are_refused_before_the_run(tmp_path, capsys, monkeypatch):
    ran = []
    monkeypatch.setattr("pmsm_fcs.experiments.reproduce.execute", lambda *a: ran.append(a))
    a_file = tmp_path / "results"
    a_file.write_text("not a directory")
    for target, why in ((a_file, "it is a file"), ("", "expected a directory path")):
        assert cli.main(["reproduce", "--quick", "--out", str(target)]) == 2
        err = capsys.readouterr().err
        assert why in err and "--out" in err, err
    assert not ran


def test_read_only_places_are_refused(tmp_path, monkeypatch):
    ro = tmp_path / "ro"
    with _tmpfs(ro, "ro,size=64k") as mounted:
        if not mounted:  # no mount here: make the check see a read-only directory instead
            ro.mkdir(exist_ok=True)
            real = os.access
            monkeypatch.setattr(os, "access", lambda p, m: real(p, m) and Path(p) != ro)
        with pytest.raises(OutputPathError, match="is not writable"):
            outputs.check_file("--out", ro / "run.npz")
        with pytest.raises(OutputPathError, match="is not writable"):
            outputs.check_dir("--out", ro / "new" / "dir")
    assert issubclass(OutputPathError, ParameterError)


def test_a_missing_directory_is_created(tmp_path, capsys):
    target = tmp_path / "new" / "deeper" / "run.npz"
    assert cli.main([*SIM, "--out", str(target)]) == 0
    assert target.is_file()
    assert f"wrote {target}" in capsys.readouterr().out


# -- the path written is the path given ------------------------------------------------
def test_the_path_written_is_the_path_given(tmp_path):
    npz, csv = tmp_path / "run.npz", tmp_path / "run.csv"
    assert cli.main([*SIM, "--out", str(npz), "--csv", str(csv)]) == 0
    # A CSV's metadata is in its sidecar run.json.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv", "run.json", "run.npz"]
    with np.load(npz) as data:
        assert len(data["t"]) == 100
    assert csv.read_text().count("\n") > 100


def test_metrics_are_printed_without_out(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli.main(SIM) == 0
    assert "periods" in capsys.readouterr().out
    assert list(tmp_path.iterdir()) == []


# -- nothing half-written --------------------------------------------------------------
def test_a_failed_write_keeps_the_previous_file(tmp_path):
    target = tmp_path / "results.json"
    target.write_text('{"previous": true}')
    with pytest.raises(OSError):
        with outputs.atomic_file(target) as tmp:
            tmp.write_text('{"half')
            raise OSError(errno.ENOSPC, "No space left on device")
    assert json.loads(target.read_text()) == {"previous": True}
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]


@pytest.mark.slow
def test_reproduce_on_a_full_disk_keeps_the_previous_results(
    tmp_path, monkeypatch, quick_reproduction
):
    # The runs come from the session's quick reproduction through its --cache (the cache
    # lies outside the full disk): what fails here is the writing, after the whole report.
    cache = str(quick_reproduction[3])
    disk = tmp_path / "disk"
    previous = {"results.json": '{"previous": true}', "report.md": "# previous\n"}
    with _tmpfs(disk, "size=400k") as mounted:
        if not mounted:  # no mount here: inject the failure at the last file written
            disk.mkdir(exist_ok=True)
            real = Path.write_text

            def full(self, text, *a, **k):
                if self.name == "report.md":
                    raise OSError(errno.ENOSPC, "No space left on device")
                return real(self, text, *a, **k)

            monkeypatch.setattr(Path, "write_text", full)
        out = disk / "reproduce"
        out.mkdir()
        for name, text in previous.items():
            (out / name).write_text(text)
        proc = subprocess.run(
            [sys.executable, "-m", "pmsm_fcs.cli", "reproduce", "--quick", "--workers", "1",
             "--no-progress", "--out", str(out), "--cache", cache],
            capture_output=True, text=True, timeout=300,
        ) if mounted else None  # fmt: skip
        if proc is None:
            code = cli.main(["reproduce", "--quick", "--workers", "1", "--no-progress",
                             "--out", str(out), "--cache", cache])  # fmt: skip
        else:
            code = proc.returncode
            assert "No space left on device" in proc.stderr, proc.stderr
            assert "Traceback" not in proc.stderr
        assert code == 1
        assert {p.name: p.read_text() for p in out.iterdir()} == previous


def test_written_files_get_the_mode_a_plain_open_gives(tmp_path):
    old = os.umask(0o027)
    try:
        new = tmp_path / "new.json"
        outputs.write_text(new, "{}")
        assert stat.S_IMODE(new.stat().st_mode) == 0o640  # 0o666 less the umask
        kept = tmp_path / "kept.csv"
        kept.write_text("a")
        os.chmod(kept, 0o604)
        outputs.write_text(kept, "b")
        assert kept.read_text() == "b"
        assert stat.S_IMODE(kept.stat().st_mode) == 0o604  # the replaced file's mode
    finally:
        os.umask(old)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["kept.csv", "new.json"]
