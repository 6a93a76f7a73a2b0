"""Session-wide fixtures: expensive runs that several test modules read, made once for the
whole session, also when pytest-xdist spreads the tests over worker processes
(``scripts/test.sh`` runs ``pytest -n auto``). The first worker that needs one takes a file
lock in the directory all workers share, makes it there and marks it done; the others wait
on the lock and read the same files (the pattern of the pytest-xdist documentation,
"Making session-scoped fixtures execute only once")."""

from __future__ import annotations

import contextlib
import json
from pathlib import Path
from typing import Callable

import pytest

from pmsm_fcs import cli

try:
    from filelock import FileLock
except ImportError:  # the test extra has it; without it, POSIX's advisory lock
    import fcntl

    @contextlib.contextmanager
    def FileLock(path: str):
        with open(path, "w") as fh:
            fcntl.flock(fh, fcntl.LOCK_EX)
            yield


def _once(request, tmp_path_factory, name: str, make: Callable[[Path], None]) -> Path:
    """The directory ``name`` made by ``make(directory)`` once for all workers."""
    base = tmp_path_factory.getbasetemp()
    # An xdist worker's base is popen-gwN inside the session's: the parent is shared.
    root = base.parent if hasattr(request.config, "workerinput") else base
    out = root / name
    done = root / f"{name}.done"
    with FileLock(str(root / f"{name}.lock")):
        if not done.exists():
            out.mkdir(exist_ok=True)
            make(out)
            done.touch()
    return out


def _reproduce(*extra: str) -> Callable[[Path], None]:
    """``reproduce --quick`` with ``extra`` options into ``out``/out (``{cache}`` in
    ``extra``: the directory ``out``/cache)."""

    def make(out: Path) -> None:
        more = [str(out / "cache") if a == "{cache}" else a for a in extra]
        argv = ["reproduce", "--quick", *more, "--out", str(out / "out"), "--no-progress"]
        assert cli.main(argv) == 0

    return make


@pytest.fixture(scope="session")
def quick_reproduction(request, tmp_path_factory):
    """``reproduce --quick`` with its default ensembles: (out dir, results.json, report.md,
    the --cache directory its ensembles were kept in)."""
    root = _once(request, tmp_path_factory, "reproduce-quick", _reproduce("--cache", "{cache}"))
    out = root / "out"
    doc = json.loads((out / "results.json").read_text())
    return out, doc, (out / "report.md").read_text(), root / "cache"


@pytest.fixture(scope="session")
def quick_reproduction1(request, tmp_path_factory):
    """``reproduce --quick --ensemble 1``: one run per row, member 0 (theta_e0 = 0):
    (out dir, results.json)."""
    root = _once(request, tmp_path_factory, "reproduce-quick1", _reproduce("--ensemble", "1"))
    out = root / "out"
    return out, json.loads((out / "results.json").read_text())


def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist with ``--dist loadgroup`` (scripts/test.sh), the tests of a module
    that uses a module-scoped fixture (a C build, a venv, a bench run) go to one worker, so
    the fixture is made once and no two workers build into the same place; every other test
    goes to whichever worker is free."""
    for item in items:
        info = getattr(item, "_fixtureinfo", None)
        defs = info.name2fixturedefs.values() if info is not None else ()
        if any(d.scope == "module" for chain in defs for d in chain):
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))
