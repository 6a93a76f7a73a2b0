"""Output files: checked before the work starts, written whole or not at all.

Every file the command line writes (``results.json``, ``report.md``, figures, ``.npz``,
``.csv``, ``.mat``, the bench's JSON) goes through this module:

- :func:`check_file` and :func:`check_dir` refuse a target that cannot be written *before*
  a long run starts (an empty path, a directory where a file is meant, a missing parent that
  cannot be created, a read-only place, a device such as ``/dev/full``), with an
  :class:`OutputPathError` that names the option and the path.
- :func:`atomic_file` yields a temporary path in the target's own directory; the target is
  replaced by it (``os.replace``, atomic on POSIX) only when the writer finished without an
  error, so a full disk or an interruption leaves the previous file as it was.
- :func:`staged_dir` does the same for a set of files (the reproduction's report, JSON and
  figures): they are written into a staging folder beside the target and moved into place
  only when all of them were written.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from .errors import OutputPathError


def _nearest_existing(path: Path) -> Path:
    p = path
    while not p.exists():
        if p.parent == p:
            break
        p = p.parent
    return p


def _check_writable_place(option: str, path: Path) -> None:
    """The nearest existing ancestor must be a writable directory (so the rest can be made)."""
    base = _nearest_existing(path)
    if not base.is_dir():
        raise OutputPathError(
            f"{option} = {str(path)!r} is not allowed: {str(base)!r} is not a directory"
        )
    if not os.access(base, os.W_OK | os.X_OK):
        raise OutputPathError(
            f"{option} = {str(path)!r} is not allowed: {str(base)!r} is not writable"
        )


def check_file(option: str, path: Any, suffixes: tuple[str, ...] = ()) -> Path:
    """A file target that can be written, or an :class:`OutputPathError`.

    ``suffixes`` (like ``(".npz", ".csv")``), when given, are the allowed extensions.
    """
    text = os.fspath(path) if path is not None else ""
    if not text:
        raise OutputPathError(f"{option} = {text!r} is not allowed: expected a file path")
    p = Path(text)
    if p.exists():
        mode = p.stat().st_mode
        if stat.S_ISDIR(mode):
            raise OutputPathError(
                f"{option} = {text!r} is not allowed: it is a directory, expected a file"
            )
        if not stat.S_ISREG(mode):
            raise OutputPathError(
                f"{option} = {text!r} is not allowed: not a regular file (a device or a pipe)"
            )
    if suffixes and p.suffix.lower() not in suffixes:
        raise OutputPathError(
            f"{option} = {text!r} is not allowed: expected a file ending in {', '.join(suffixes)}"
        )
    _check_writable_place(option, p.parent)
    return p


def check_dir(option: str, path: Any) -> Path:
    """A directory target that exists or can be created, and is writable."""
    text = os.fspath(path) if path is not None else ""
    if not text:
        raise OutputPathError(f"{option} = {text!r} is not allowed: expected a directory path")
    p = Path(text)
    if p.exists() and not p.is_dir():
        raise OutputPathError(
            f"{option} = {text!r} is not allowed: it is a file, expected a directory"
        )
    _check_writable_place(option, p)
    return p


@contextlib.contextmanager
def atomic_file(path: Any) -> Iterator[Path]:
    """A temporary path beside ``path`` (same extension); renamed onto ``path`` on success.

    The file gets the mode a plain ``open(path, "w")`` would give it: the mode of the file it
    replaces, else ``0o666`` less the umask (not ``tempfile.mkstemp``'s private ``0o600``).
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp_path = _new_file(target.parent, f".{target.name}.", f".part{target.suffix}")
    try:
        yield tmp_path
        with contextlib.suppress(FileNotFoundError):
            os.chmod(tmp_path, stat.S_IMODE(target.stat().st_mode))
        os.replace(tmp_path, target)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()


def _new_file(folder: Path, prefix: str, suffix: str) -> Path:
    """A new empty file in ``folder`` with a unique name, created with mode ``0o666`` less
    the umask (``O_EXCL``: never an existing file)."""
    for _ in range(100):
        p = folder / f"{prefix}{secrets.token_hex(6)}{suffix}"
        try:
            os.close(os.open(p, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
        except FileExistsError:
            continue
        return p
    raise FileExistsError(f"no unused temporary name in {folder}")


def write_text(path: Any, text: str) -> None:
    """Write ``text`` to ``path`` whole or not at all."""
    with atomic_file(path) as tmp:
        tmp.write_text(text)


@contextlib.contextmanager
def staged_dir(path: Any) -> Iterator[Path]:
    """A staging folder beside ``path``; its files move into ``path`` when the block ends well.

    On an exception (a full disk, an interruption) the staging folder is removed and ``path``
    keeps what it had.
    """
    target = Path(path)
    target.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=".pmsm-fcs-staging.", dir=target))
    try:
        yield stage
        for item in sorted(stage.iterdir()):
            os.replace(item, target / item.name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


__all__ = ["atomic_file", "check_dir", "check_file", "staged_dir", "write_text"]
