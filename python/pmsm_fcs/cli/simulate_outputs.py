"""Where ``pmsm-fcs simulate`` writes: the formats, the check of every path before the run,
and the writing of the traces."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .. import outputs
from ..errors import ParameterError

#: File formats of ``--out`` and ``--plot``, by extension.
OUT_FORMATS = (".npz", ".csv", ".mat")
PLOT_FORMATS = (".png", ".svg", ".pdf")


def save(r: Any, path: Any) -> None:
    """Write ``r`` to ``path`` in the format its extension names, whole or not at all (a
    CSV's metadata to its sidecar ``<name>.json``, also whole or not at all)."""
    from ..simulation.results import sidecar_path

    suffix = Path(path).suffix.lower()
    with outputs.atomic_file(path) as tmp:  # tmp keeps the extension: savez adds none
        if suffix == ".csv":
            meta = tmp.with_name(tmp.name + ".json")
            try:
                r.save_csv(tmp, metadata_path=meta)
                outputs.write_text(sidecar_path(path), meta.read_text())
            finally:
                meta.unlink(missing_ok=True)
        elif suffix == ".mat":
            r.save_mat(tmp)
        else:
            r.save_npz(tmp)


def check_outputs(args: Any) -> list[str]:
    """Every path to write, checked before the run (with a CSV's sidecar, and scipy for a
    .mat); the paths in the order they will be reported."""
    from ..simulation.results import sidecar_path

    paths = []
    if args.out is not None:
        out = outputs.check_file("--out", args.out, OUT_FORMATS)
        paths.append(args.out)
        if out.suffix.lower() == ".csv":
            outputs.check_file("--out (its metadata)", sidecar_path(out))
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
        outputs.check_file("--csv (its metadata)", sidecar_path(args.csv))
        paths.append(args.csv)
    if args.plot is not None:
        outputs.check_file("--plot", args.plot, PLOT_FORMATS)
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            raise ParameterError(
                f"--plot = {args.plot!r} is not allowed here: drawing needs matplotlib "
                "(pip install matplotlib)"
            ) from None
    return paths


def written_files(args: Any, written: list[str]) -> list[str]:
    """Every file the run wrote, in the order of the command line, each CSV followed by its
    sidecar."""
    files = list(written) + ([args.plot] if args.plot is not None else [])
    for path in written:
        if Path(path).suffix.lower() == ".csv":
            from ..simulation.results import sidecar_path

            files.insert(files.index(path) + 1, str(sidecar_path(path)))
    return files
