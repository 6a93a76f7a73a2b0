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

The file-handling rule (docs/user-guide.md, "Files: what is read and what is written"),
here once for every command and for the motor files:

1. Inputs are regular files (or ``-``, standard input, where a command says so), read
   whole up to a size limit: a FIFO, a device (``/dev/zero``), a directory is refused with
   what it is (:func:`read_input`). Text is UTF-8; a byte-order mark is dropped; a byte that
   is not UTF-8 is reported with its file and line.
2. No output is written over an input, and no two outputs over each other: paths are
   compared resolved, and an existing file by device and inode, so a symbolic or hard link
   is the same file (:func:`check_distinct`). Outputs under a virtual file system of the
   kernel (``/proc``, ``/sys``) are refused before the work (:func:`check_file`).
3. A run's files are published as a set (:func:`file_set`): all are written into a staging
   folder beside their targets, then renamed into place with SIGINT/SIGTERM held off, the
   markers (a CSV's metadata sidecar) removed first and renamed last, so that a marker next
   to a file says the set is complete. A staging folder or temporary file left by a killed
   run is removed by the next run that writes there.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import signal
import stat
import sys
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from .errors import OutputPathError, ParameterError

#: Prefix of every temporary name this module makes (then the owner's pid, a random token).
_TMP_PREFIXES = (".pmsm-fcs-part.", ".pmsm-fcs-staging.")
#: File systems that hold no files of their own (the kernel's views): outputs are refused.
_VIRTUAL_FS = {
    "proc", "sysfs", "devtmpfs", "devpts", "cgroup", "cgroup2", "debugfs", "tracefs",
    "securityfs", "configfs", "bpf", "pstore", "efivarfs", "fusectl", "mqueue",
    "binfmt_misc", "autofs", "nsfs", "hugetlbfs", "rpc_pipefs",
}  # fmt: skip


def _nearest_existing(path: Path) -> Path:
    p = path
    while not p.exists():
        if p.parent == p:
            break
        p = p.parent
    return p


def _file_system(path: Path) -> str:
    """The type of the file system holding ``path`` (Linux's mount table), or ""."""
    real, best, kind = os.path.realpath(path), "", ""
    with contextlib.suppress(OSError):
        with open("/proc/self/mounts", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                fields = line.split()
                if len(fields) < 3:
                    continue
                point = fields[1].replace("\\040", " ")
                inside = real == point or real.startswith(point.rstrip("/") + "/")
                if inside and len(point) >= len(best):
                    best, kind = point, fields[2]
    if not kind and real.split("/")[1:2] in (["proc"], ["sys"]):
        kind = real.split("/")[1]  # no mount table readable: the usual places
    return kind


def _check_writable_place(option: str, path: Path, shown: Any = None) -> None:
    """The nearest existing ancestor of the folder ``path`` must be a writable directory (so
    the rest can be made) on a file system that holds files; ``shown`` is the path the
    message names (default ``path``)."""
    base = _nearest_existing(path)
    text = str(path if shown is None else shown)
    kind = _file_system(base)
    if kind in _VIRTUAL_FS:
        raise OutputPathError(
            f"{option} = {text!r} is not allowed: {str(base)!r} is on a virtual file system "
            f"of the kernel ({kind}), which holds no files: expected a place on a disk or a "
            "tmpfs"
        )
    if not base.is_dir():
        raise OutputPathError(
            f"{option} = {text!r} is not allowed: {str(base)!r} is not a directory"
        )
    if not os.access(base, os.W_OK | os.X_OK):
        raise OutputPathError(f"{option} = {text!r} is not allowed: {str(base)!r} is not writable")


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
    _check_writable_place(option, p.parent, text)
    real = Path(os.path.realpath(p))
    if real.parent != p.parent:  # a symbolic link: where the file will really be written
        _check_writable_place(option, real.parent, text)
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
    target = Path(os.path.realpath(path))  # through a symbolic link: the link stays
    target.parent.mkdir(parents=True, exist_ok=True)
    sweep_stale(target.parent)
    tmp_path = _new_file(target.parent, _TMP_PREFIXES[0], f".{target.name}")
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
        p = folder / f"{prefix}{os.getpid()}.{secrets.token_hex(6)}{suffix}"
        try:
            os.close(os.open(p, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
        except FileExistsError:
            continue
        return p
    raise FileExistsError(f"no unused temporary name in {folder}")


def write_text(path: Any, text: str) -> None:
    """Write ``text`` to ``path`` (UTF-8) whole or not at all."""
    with atomic_file(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


@contextlib.contextmanager
def staged_dir(path: Any) -> Iterator[Path]:
    """A staging folder beside ``path``; its files move into ``path`` when the block ends well.

    On an exception (a full disk, an interruption) the staging folder is removed and ``path``
    keeps what it had.
    """
    target = Path(path)
    target.mkdir(parents=True, exist_ok=True)
    sweep_stale(target)
    stage = _new_dir(target)
    try:
        yield stage
        with _signals_held():
            for item in sorted(stage.iterdir()):
                os.replace(item, target / item.name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def _new_dir(folder: Path) -> Path:
    """A new staging folder in ``folder``, named with this process's pid."""
    for _ in range(100):
        p = folder / f"{_TMP_PREFIXES[1]}{os.getpid()}.{secrets.token_hex(6)}"
        try:
            p.mkdir()
        except FileExistsError:
            continue
        return p
    raise FileExistsError(f"no unused staging name in {folder}")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def sweep_stale(folder: Any) -> list[Path]:
    """Remove the staging folders and temporary files a killed run left in ``folder`` (those
    whose owner process is gone; names without a pid, from older versions, after a day);
    returns what was removed."""
    removed = []
    with contextlib.suppress(OSError):
        for entry in os.scandir(folder):
            prefix = next((x for x in _TMP_PREFIXES if entry.name.startswith(x)), None)
            if prefix is None and not entry.name.startswith(".pmsm-fcs-staging"):
                continue
            pid_text = entry.name[len(prefix) :].split(".", 1)[0] if prefix else ""
            if pid_text.isdigit():
                stale = int(pid_text) != os.getpid() and not _alive(int(pid_text))
            else:
                stale = time.time() - entry.stat(follow_symlinks=False).st_mtime > 86400
            if stale:
                if entry.is_dir(follow_symlinks=False):
                    shutil.rmtree(entry.path, ignore_errors=True)
                else:
                    with contextlib.suppress(FileNotFoundError):
                        os.unlink(entry.path)
                removed.append(Path(entry.path))
    return removed


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """SIGINT, SIGTERM and SIGHUP wait until the block ends (main thread only): the renames
    that publish a set are not cut in the middle by Ctrl-C or a polite kill. Python runs its
    handlers in the main thread whichever thread the kernel picked, so the handlers are
    swapped for a recorder (a signal mask would not hold against numpy's or BLAS's threads);
    a signal that came is raised again, to the handler in force before, after the block."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held = [getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n)]
    pending: list[int] = []
    previous = {s: signal.signal(s, lambda signum, frame: pending.append(signum)) for s in held}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        for s in pending:
            signal.raise_signal(s)


@contextlib.contextmanager
def file_set(targets: Sequence[Any], markers: Sequence[Any] = ()) -> Iterator[dict[Path, Path]]:
    """Write a run's files as one set: yields ``{target: staging path}`` for every path of
    ``targets`` and ``markers``; when the block ends well, every file is moved into place.

    The staging folder is beside each target (same file system: a rename, never a copy). The
    old markers are removed first, the other files renamed, the markers last: a marker
    present says every file of its set is this run's. An exception in the block, or an
    unwritten staging file, leaves every target as it was. The renames run with SIGINT and
    SIGTERM held (:func:`_signals_held`). A target that is a symbolic link keeps the link;
    its file is replaced. Modes are those a plain ``open(path, "w")`` gives.
    """
    real = {Path(t): Path(os.path.realpath(t)) for t in [*targets, *markers]}
    if len(set(real.values())) < len([*targets, *markers]):
        raise OutputPathError(f"one file given twice among {[str(t) for t in real]}")
    marker_set = {Path(m) for m in markers}
    stages: dict[Path, Path] = {}
    staged: dict[Path, Path] = {}
    try:
        for given, target in real.items():
            folder = target.parent
            if folder not in stages:
                folder.mkdir(parents=True, exist_ok=True)
                sweep_stale(folder)
                stages[folder] = _new_dir(folder)
            staged[given] = stages[folder] / target.name
        yield dict(staged)
        missing = [str(g) for g, s in staged.items() if not s.is_file()]
        if missing:
            raise FileNotFoundError(f"not written: {', '.join(missing)}")
        umask = os.umask(0)
        os.umask(umask)
        for given, s in staged.items():
            try:
                mode = stat.S_IMODE(real[given].stat().st_mode)
            except FileNotFoundError:
                mode = 0o666 & ~umask
            os.chmod(s, mode)
            with open(s, "rb") as fh:  # on the disk before the rename makes it visible
                os.fsync(fh.fileno())
        order = [g for g in staged if g not in marker_set] + [g for g in staged if g in marker_set]
        with _signals_held():
            for given in marker_set:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(real[given])
            for given in order:
                os.replace(staged[given], real[given])
    finally:
        for stage in stages.values():
            shutil.rmtree(stage, ignore_errors=True)


# -- inputs and the files a command both reads and writes ------------------------------
#: Largest input read whole: a profile of a million rows is some 30 MB.
MAX_INPUT_BYTES = 256 * 2**20


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):  # fmt: skip
        if test(mode):
            return name
    return "not a regular file"


def read_input(option: str, path: Any, limit: int = MAX_INPUT_BYTES) -> str:
    """The text of the input file ``path`` (``option`` names it in errors), or a
    :class:`ParameterError` naming the file and what was expected.

    Only a regular file is read (opened without blocking, so a FIFO cannot hang the command),
    or standard input for ``-``; at most ``limit`` bytes. UTF-8, a leading byte-order mark
    dropped; a byte that is not UTF-8 is reported with its line.
    """
    text = os.fspath(path) if path is not None else ""
    if not text:
        raise ParameterError(f"{option} = {text!r} is not allowed: expected a file path")
    if text == "-":
        data = sys.stdin.buffer.read(limit + 1)
        where = "standard input"
    else:
        where = text
        try:
            fd = os.open(text, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        except FileNotFoundError:
            raise ParameterError(f"{option} = {text!r} is not allowed: no such file") from None
        except OSError as exc:
            raise ParameterError(
                f"{option} = {text!r} cannot be read: {exc.strerror or exc}"
            ) from None
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            os.close(fd)
            raise ParameterError(
                f"{option} = {text!r} is not allowed: it is {_kind(st.st_mode)}, expected a "
                "regular file"
            )
        with os.fdopen(fd, "rb") as fh:
            if st.st_size > limit:
                raise ParameterError(
                    f"{option} = {text!r} is not allowed: {st.st_size:,} bytes, expected at "
                    f"most {limit:,}"
                )
            try:
                data = fh.read(limit + 1)
            except OSError as exc:
                raise ParameterError(f"{text} cannot be read: {exc.strerror or exc}") from None
    if len(data) > limit:
        raise ParameterError(f"{option}: {where} has more than {limit:,} bytes: expected less")
    try:
        decoded = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise ParameterError(
            f"{where} line {line}: byte {data[exc.start]:#04x} is not UTF-8 text: expected a "
            'text file in UTF-8 (a spreadsheet\'s "CSV UTF-8")'
        ) from None
    if "\0" in decoded:
        line = decoded[: decoded.index("\0")].count("\n") + 1
        raise ParameterError(f"{where} line {line}: a NUL byte: expected text, not binary data")
    return decoded


def _identity(path: Any) -> tuple[str, Any]:
    real = os.path.realpath(os.fspath(path))
    try:
        st = os.stat(real)
    except OSError:
        return real, None
    return real, (st.st_dev, st.st_ino)


def check_distinct(outputs: Mapping[str, Any], inputs: Mapping[str, Any] = {}) -> None:
    """No output over an input, no two outputs over each other (``{option: path}`` each; an
    option may name a sidecar, like ``"--out (its metadata)"``). Paths are compared resolved
    and existing files by device and inode: a symbolic or a hard link is the same file."""
    seen: list[tuple[str, Any, tuple[str, Any]]] = [
        ("input", option, _identity(p)) for option, p in inputs.items() if p not in (None, "-")
    ]
    for option, p in outputs.items():
        if p is None:
            continue
        ident = _identity(p)
        for role, other, (real, inode) in seen:
            if ident[0] == real or (inode is not None and ident[1] == inode):
                what = "the input" if role == "input" else "also the output"
                raise OutputPathError(
                    f"{option} = {os.fspath(p)!r} is not allowed: it is {what} {other} "
                    f"({real}): expected a file of its own"
                )
        seen.append(("output", option, ident))


__all__ = [
    "MAX_INPUT_BYTES",
    "atomic_file",
    "check_dir",
    "check_distinct",
    "check_file",
    "file_set",
    "read_input",
    "staged_dir",
    "sweep_stale",
    "write_text",
]
