"""Where ``pmsm-fcs simulate`` writes: the formats, the checks of every path before the run
(the rule of :mod:`pmsm_fcs.outputs`: no output over an input or over another output), the
memory a run needs, and the publication of a run's files as one set."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Optional

from .. import outputs
from ..errors import ParameterError

#: File formats of ``--out`` and ``--plot``, by extension.
OUT_FORMATS = (".npz", ".csv", ".mat")
PLOT_FORMATS = (".png", ".svg", ".pdf")
#: Memory of one value of a trace while :meth:`~pmsm_fcs.simulation.Results.save_csv` turns
#: it into text: a Python string of ``repr(float)`` (about 70 bytes) and its list slot (8).
_CSV_BYTES_PER_VALUE = 80


def targets(args: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    """The files the run writes, ``{option: path}``: the data files and, apart, the markers
    (a CSV's metadata sidecar, written last)."""
    from ..simulation.results import sidecar_path

    files: dict[str, Any] = {}
    markers: dict[str, Any] = {}
    for option, path in (("--out", args.out), ("--csv", args.csv)):
        if path is not None:
            files[option] = path
            if Path(path).suffix.lower() == ".csv":
                markers[f"{option} (its metadata)"] = sidecar_path(path)
    if args.plot is not None:
        files["--plot"] = args.plot
    return files, markers


def inputs(args: Any) -> dict[str, Any]:
    """The files the run reads, ``{option: path}``."""
    given = {"--motor": args.motor, "--speed-csv": args.speed_csv, "--load-csv": args.load_csv}
    return {k: v for k, v in given.items() if v is not None}


def check_outputs(args: Any) -> list[str]:
    """Every path to write, checked before the run (with a CSV's sidecar, and scipy for a
    .mat; none over an input, none twice); the paths of ``--out`` and ``--csv``."""
    files, markers = targets(args)
    paths = []
    if args.out is not None:
        out = outputs.check_file("--out", args.out, OUT_FORMATS)
        paths.append(args.out)
        if out.suffix.lower() == ".mat":
            try:
                import scipy.io  # noqa: F401
            except ImportError:
                raise ParameterError(
                    f"--out = {args.out!r} is not allowed here: writing .mat needs scipy "
                    "(pip install scipy)"
                ) from None
    if args.csv is not None:
        outputs.check_file("--csv", args.csv, (".csv",))
        paths.append(args.csv)
    for option, path in markers.items():
        outputs.check_file(option, path)
    if args.plot is not None:
        outputs.check_file("--plot", args.plot, PLOT_FORMATS)
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            raise ParameterError(
                f"--plot = {args.plot!r} is not allowed here: drawing needs matplotlib "
                "(pip install matplotlib)"
            ) from None
    outputs.check_distinct({**files, **markers}, inputs(args))
    return paths


def _available_memory() -> Optional[int]:
    """Bytes the system can give without swapping (Linux's MemAvailable), or None."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, AttributeError):
        return None


def check_memory(args: Any, cfg: Any, available: Optional[int] = None) -> int:
    """Refuse, before the run, a run whose traces (and their text, for a CSV) do not fit in
    the memory available, with the figures; returns the estimate in bytes.

    The bytes per period are measured on a 10-period run of the same configuration (the
    arrays the simulator returns), times two (the simulator's buffers and the arrays handed
    to Python exist together for a moment); a CSV adds its text, a figure a copy per line.
    """
    import dataclasses

    from ..sweep import simulate

    periods = int(cfg.t_end / cfg.ts) + 1
    probe = simulate(dataclasses.replace(cfg, t_end=10 * cfg.ts), args.engine)
    arrays = probe.arrays()
    per_period = 2 * sum(a.nbytes for a in arrays.values()) / len(probe)
    if (args.out is not None and Path(args.out).suffix.lower() == ".csv") or args.csv:
        per_period += _CSV_BYTES_PER_VALUE * len(arrays)
    if args.plot is not None:
        per_period += 8 * 12  # the plotted lines, as float64 copies
    need = int(periods * per_period)
    have = _available_memory() if available is None else available
    if have is not None and need > have:
        raise ParameterError(
            f"--t-end = {cfg.t_end:g} s at ts = {cfg.ts:g} s is {periods:,} periods, whose "
            f"traces and outputs need about {need / 2**30:.2f} GiB ({per_period:.0f} bytes "
            f"per period), and {have / 2**30:.2f} GiB is available: expected a shorter "
            "--t-end, a longer --ts, or fewer outputs (no --csv)"
        )
    return need


def publish(r: Any, args: Any, figure: Any = None) -> list[str]:
    """Write every output of the run as one set (:func:`pmsm_fcs.outputs.file_set`: all
    staged, then renamed, the CSV sidecars last); returns the paths written, in the order
    of the command line, each CSV followed by its sidecar."""
    files, markers = targets(args)
    if not files:
        return []
    sidecars = {option.split(" ")[0]: path for option, path in markers.items()}
    with outputs.file_set(list(files.values()), list(markers.values())) as staged:
        for option, path in files.items():
            tmp = staged[Path(path)]
            suffix = Path(path).suffix.lower()
            if option == "--plot":
                figure.savefig(tmp, format=suffix.lstrip("."))
            elif suffix == ".csv":
                r.save_csv(tmp, metadata_path=staged[Path(sidecars[option])])
            elif suffix == ".mat":
                r.save_mat(tmp)
            else:
                r.save_npz(tmp)  # tmp keeps the extension: savez adds none
    written = []
    for option, path in files.items():
        written.append(str(path))
        if option in sidecars:
            written.append(str(sidecars[option]))
    return written


def save(r: Any, path: Any) -> None:
    """Write ``r`` to ``path`` in the format its extension names, whole or not at all (a
    CSV with its sidecar ``<name>.json``, as one set)."""
    from types import SimpleNamespace

    publish(r, SimpleNamespace(out=path, csv=None, plot=None))
