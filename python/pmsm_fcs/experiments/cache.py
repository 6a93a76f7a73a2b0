"""``reproduce --cache DIR``: the sections' entries kept between runs, keyed by their
complete settings.

The key of an entry (:func:`pmsm_fcs.experiments.runs.need_key`) is a digest of every
member's complete configuration, the functions that measure and combine them with their
arguments, the package version and the core's build identity (:func:`identity`: a digest
of the compiled extension itself, so a rebuilt core never reuses old numbers). A rerun
after changing one section's setting therefore recomputes that section's entries only.

Each entry is one pickle file, written to a temporary name and renamed into place, so an
interrupted run leaves whole entries or none; a file that cannot be read is recomputed.
The cache is trusted like any pickle: point ``--cache`` only at directories you wrote.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import tempfile
from functools import lru_cache
from pathlib import Path
from typing import Any, Optional

from ..errors import ParameterError

#: Bumped when the layout of the stored entries changes.
FORMAT = 1


@lru_cache(maxsize=1)
def identity() -> str:
    """The package version, the core's build options and a digest of the compiled core."""
    from .. import __version__, _core

    try:
        core = hashlib.sha256(Path(_core.__file__).read_bytes()).hexdigest()
    except (OSError, TypeError, AttributeError):
        core = "unknown"
    return f"pmsm-fcs {__version__}; core {core}; {sorted(_core._build_info().items())}; {FORMAT}"


class Cache:
    """Entries under ``directory`` (created when missing)."""

    def __init__(self, directory: Any) -> None:
        self.dir = Path(directory)
        if self.dir.exists() and not self.dir.is_dir():
            raise ParameterError(
                f"cache = {str(directory)!r} is not allowed: it is not a directory"
            )
        try:
            self.dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ParameterError(
                f"cache = {str(directory)!r} is not allowed: cannot create it ({exc})"
            ) from None
        if not os.access(self.dir, os.W_OK):
            raise ParameterError(f"cache = {str(directory)!r} is not allowed: not writable")

    def _path(self, key: str) -> Path:
        return self.dir / key[:2] / f"{key}.pkl"

    def get(self, key: str) -> Optional[Any]:
        """The stored entry of ``key``, or None (missing or unreadable)."""
        path = self._path(key)
        try:
            with path.open("rb") as f:
                return pickle.load(f)
        except FileNotFoundError:
            return None
        except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError):
            return None

    def put(self, key: str, value: Any) -> None:
        """Store ``value`` under ``key`` (whole or not at all)."""
        path = self._path(key)
        path.parent.mkdir(exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-")
        try:
            with os.fdopen(fd, "wb") as f:
                pickle.dump(value, f, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise


__all__ = ["FORMAT", "Cache", "identity"]
