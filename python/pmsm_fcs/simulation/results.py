"""The logged arrays of a closed-loop run, their files (npz, csv with a JSON sidecar, mat),
a figure and a data frame."""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

import numpy as np

from ..errors import ParameterError

#: Logged arrays of a run, in the column order of :meth:`Results.save_csv`.
RESULT_FIELDS = (
    "t", "i_d", "i_q", "i_a", "i_b", "i_c", "w_m", "theta_e", "T_e", "T_L", "state",
    "i_d_ref", "i_q_ref", "w_ref", "evaluations", "limited", "fault", "u_alpha", "u_beta",
)  # fmt: skip
#: Logged arrays kept beside those (npz only; ``None`` when absent): see :class:`Results`.
EXTRA_FIELDS = ("duty", "edges")
#: The unit of each logged array (SI; speeds mechanical; "" for a count or a flag): the
#: CSV's column names are ``"name [unit]"`` (``"i_d [A]"``), or the name alone.
UNITS = {
    "t": "s", "i_d": "A", "i_q": "A", "i_a": "A", "i_b": "A", "i_c": "A", "w_m": "rad/s",
    "theta_e": "rad", "T_e": "N m", "T_L": "N m", "state": "", "i_d_ref": "A",
    "i_q_ref": "A", "w_ref": "rad/s", "evaluations": "", "limited": "", "fault": "",
    "u_alpha": "V", "u_beta": "V",
}  # fmt: skip


def column_name(name: str) -> str:
    """The CSV (and data frame) column of a logged array: ``"i_d [A]"``, ``"state"``."""
    return f"{name} [{UNITS[name]}]" if UNITS[name] else name


def sidecar_path(path: Any) -> Path:
    """Where :meth:`Results.save_csv` writes the metadata of ``path``: ``run.csv`` ->
    ``run.json``."""
    return Path(path).with_suffix(".json")


def _part(v: np.ndarray, keep: Any) -> np.ndarray:
    """``v[keep]``: a read-only view for a slice (a copy for a mask)."""
    out = v[keep]
    if isinstance(keep, slice):
        out.flags.writeable = False
    return out


@dataclass
class Results:
    """One closed-loop run: numpy arrays of length K, sampled at ``t_k = k ts``.

    ``i_*``, ``w_m`` [rad/s], ``theta_e``, ``T_e`` are the true plant quantities at ``t_k``
    (phase currents by inverse Park/Clarke); ``T_L`` is the load held over the period;
    ``state`` the switching state applied during ``[t_k, t_{k+1})`` (the decision of
    ``k-1``); ``i_d_ref``, ``i_q_ref``, ``w_ref`` the references in force at ``t_k``;
    ``evaluations`` (total over the levels), ``limited`` and ``fault`` belong to the
    decision made at ``t_k``; ``u_alpha``, ``u_beta`` [V] the alpha-beta voltage the
    inverter applies over ``[t_k, t_{k+1})`` (period average: ``state``'s, with the
    dead-time error when the plant has one). ``metadata`` is the configuration
    (:meth:`SimConfig.to_dict`; :meth:`SimConfig.from_dict` rebuilds it). Units:
    :data:`UNITS`; conventions: docs/conventions.md.

    Two arrays of the closed loop are not among :data:`RESULT_FIELDS` (the CSV's columns)
    and are ``None`` for results that lack them (a CSV file, an older npz): ``duty``,
    shape (K, 3), the duty cycles of legs a, b, c commanded for ``[t_k, t_{k+1})`` (an FCS
    state's legs, 0 or 1), and ``edges``, shape (K,), the pole edges (leg transitions) the
    plant made in that period, dead time included. :meth:`metrics` reads both.
    """

    t: np.ndarray
    i_d: np.ndarray
    i_q: np.ndarray
    i_a: np.ndarray
    i_b: np.ndarray
    i_c: np.ndarray
    w_m: np.ndarray
    theta_e: np.ndarray
    T_e: np.ndarray
    T_L: np.ndarray
    state: np.ndarray
    i_d_ref: np.ndarray
    i_q_ref: np.ndarray
    w_ref: np.ndarray
    evaluations: np.ndarray
    limited: np.ndarray
    fault: np.ndarray
    u_alpha: np.ndarray
    u_beta: np.ndarray
    metadata: dict[str, Any] = field(default_factory=dict)
    duty: Optional[np.ndarray] = field(default=None, repr=False)
    edges: Optional[np.ndarray] = field(default=None, repr=False)

    @property
    def ts(self) -> float:
        """The control period of the run [s]."""
        return float(self.metadata["ts"])

    def __len__(self) -> int:
        return len(self.t)

    def arrays(self) -> dict[str, np.ndarray]:
        """The logged arrays by name, in :data:`RESULT_FIELDS` order."""
        return {name: getattr(self, name) for name in RESULT_FIELDS}

    def window(self, t0: float, t1: float) -> Results:
        """The samples with ``t0 <= t < t1`` (metadata gains ``"window": [t0, t1]``).

        Where ``t`` increases (every run does), the window's arrays are read-only views of
        this run's, not copies: the measures of an ensemble take windows of every member,
        and copying the arrays cost as much as the distortion figures. Change a copy
        (``np.array(w.i_a)``), not them."""
        if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
            raise ParameterError(f"window ({t0!r}, {t1!r}) is not allowed: expected finite t0 < t1")
        lo, hi = t0 - 1e-12, t1 - 1e-12
        t = self.t
        if len(t) < 2 or bool(np.all(t[1:] >= t[:-1])):
            keep: Any = slice(*np.searchsorted(t, [lo, hi], side="left"))
            empty = keep.start >= keep.stop
        else:
            keep = (t >= lo) & (t < hi)
            empty = not keep.any()
        if empty:
            raise ParameterError(
                f"window ({t0!r}, {t1!r}) is not allowed: no samples there (the run covers "
                f"{self.t[0]!r} to {self.t[-1]!r} s)"
            )
        meta = dict(self.metadata, window=[t0, t1])
        arrays = {k: _part(v, keep) for k, v in self.arrays().items()}
        extra = {k: _part(v, keep) for k, v in self.extras().items()}
        return Results(**arrays, metadata=meta, **extra)

    def extras(self) -> dict[str, np.ndarray]:
        """The arrays beyond :data:`RESULT_FIELDS` that this run has (``duty``,
        ``edges``)."""
        return {k: getattr(self, k) for k in EXTRA_FIELDS if getattr(self, k) is not None}

    def metrics(self, t0: float, t1: float, **kw: Any) -> dict[str, Any]:
        """Distortion and switching frequency over ``t0 <= t < t1``: ``thd50`` and ``td``
        of the plant's current between the samples (the run replayed at ``points``
        instants a period), ``f_sw`` (leg edges / 6 T), and ``thd50_sampled``,
        ``td_sampled`` of the samples at ``t_k`` (the figures the project reported
        before); :func:`pmsm_fcs.analysis.continuous.run_metrics` (spec, "Distortion of
        the real current") for the keywords and the other entries."""
        from ..analysis.continuous import run_metrics

        return run_metrics(self, t0, t1, **kw)

    def save_npz(self, path: Any) -> None:
        """Write the arrays and the metadata (as a JSON string ``metadata``) to ``path``."""
        data: dict[str, Any] = dict(self.arrays(), metadata=np.array(json.dumps(self.metadata)))
        np.savez(path, **data, **self.extras())

    @classmethod
    def load_npz(cls, path: Any) -> Results:
        """Read what :meth:`save_npz` wrote (a file from before the voltages were logged
        gets ``u_alpha``, ``u_beta`` of NaN)."""
        with np.load(path) as data:
            n = len(data["t"])
            arrays = {
                name: data[name] if name in data else np.full(n, np.nan) for name in RESULT_FIELDS
            }
            meta = json.loads(str(data["metadata"]))
            extra = {k: data[k] for k in EXTRA_FIELDS if k in data}
        return cls(**arrays, metadata=meta, **extra)

    def save_csv(self, path: Any, metadata_path: Any = None) -> None:
        """Write one row per sample to ``path``, the columns named with their units
        (``t [s]``, ``i_d [A]``, ..., ``u_beta [V]``; :func:`column_name`), nothing else, so
        that a plain ``pandas.read_csv(path)`` reads it; and the metadata as JSON to
        ``metadata_path`` (default :func:`sidecar_path`: ``run.csv`` -> ``run.json``).
        Floats are written as Python's ``repr``, so they read back exactly."""
        arrays = self.arrays()
        with open(path, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow([column_name(n) for n in arrays])
            columns = [
                a.astype(int).tolist() if a.dtype.kind in "bui" else [repr(x) for x in a.tolist()]
                for a in arrays.values()
            ]
            writer.writerows(zip(*columns))
        meta = sidecar_path(path) if metadata_path is None else metadata_path
        Path(meta).write_text(json.dumps(self.metadata, indent=1) + "\n")

    @classmethod
    def load_csv(cls, path: Any, metadata_path: Any = None) -> Results:
        """Read what :meth:`save_csv` wrote (the sidecar's metadata, if it exists)."""
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
        header, body = rows[0], rows[1:]
        want = [column_name(n) for n in RESULT_FIELDS]
        if header != want:
            raise ParameterError(
                f"path = {str(path)!r} is not allowed: its columns {header} are not those "
                f"Results.save_csv writes ({want})"
            )
        cols = list(zip(*body)) if body else [()] * len(want)
        arrays: dict[str, np.ndarray] = {}
        for name, col in zip(RESULT_FIELDS, cols):
            if name == "state":
                arrays[name] = np.array(col, dtype=np.uint8)
            elif name == "evaluations":
                arrays[name] = np.array(col, dtype=np.int64)
            elif name in ("limited", "fault"):
                arrays[name] = np.array([int(x) for x in col], dtype=bool)
            else:
                arrays[name] = np.array(col, dtype=float)
        meta_file = sidecar_path(path) if metadata_path is None else Path(metadata_path)
        meta = json.loads(meta_file.read_text()) if meta_file.exists() else {}
        return cls(**arrays, metadata=meta)

    def save_mat(self, path: Any) -> None:
        """Write the arrays as column vectors and the metadata as a JSON string
        ``metadata`` to a MATLAB ``.mat`` file (``load('run.mat')`` in MATLAB; needs
        scipy: ``pip install scipy``)."""
        try:
            from scipy.io import savemat
        except ImportError:
            raise ImportError("writing .mat files needs scipy: pip install scipy") from None
        data: dict[str, Any] = {
            n: (a.astype(np.uint8) if a.dtype == bool else a) for n, a in self.arrays().items()
        }
        data["metadata"] = json.dumps(self.metadata)
        savemat(path, data, oned_as="column")

    def to_dataframe(self) -> Any:
        """The arrays as a :class:`pandas.DataFrame` with the CSV's columns (names with
        units, :func:`column_name`); needs pandas (``pip install pandas``)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Results.to_dataframe needs pandas: pip install pandas") from None
        return pd.DataFrame({column_name(n): a for n, a in self.arrays().items()})

    def plot(self, title: str = "") -> Any:
        """A :class:`matplotlib.figure.Figure` of the run: speed and its reference [rpm],
        dq currents and references [A], phase currents [A], torque and load [N m] over
        time [ms] (needs matplotlib; no pyplot, the backend is left alone). Save it with
        ``fig.savefig("run.svg")`` (png, svg, pdf by extension)."""
        try:
            from matplotlib.figure import Figure
        except ImportError:
            raise ImportError("Results.plot needs matplotlib: pip install matplotlib") from None
        rpm = 60.0 / (2.0 * math.pi)
        t = self.t * 1e3
        fig = Figure(figsize=(8.0, 8.0), layout="constrained")
        ax = fig.subplots(4, 1, sharex=True)
        ax[0].plot(t, self.w_m * rpm, label="speed")
        ax[0].plot(t, self.w_ref * rpm, "--", label="reference")
        ax[0].set_ylabel("speed [rpm]")
        ax[1].plot(t, self.i_d, label="$i_d$")
        ax[1].plot(t, self.i_q, label="$i_q$")
        ax[1].plot(t, self.i_d_ref, "--", label="$i_d^*$")
        ax[1].plot(t, self.i_q_ref, "--", label="$i_q^*$")
        ax[1].set_ylabel("dq current [A]")
        for name in ("i_a", "i_b", "i_c"):
            ax[2].plot(t, getattr(self, name), lw=0.8, label=f"$i_{name[-1]}$")
        ax[2].set_ylabel("phase current [A]")
        ax[3].plot(t, self.T_e, lw=0.8, label="$T_e$")
        ax[3].plot(t, self.T_L, "--", label="$T_L$")
        ax[3].set_ylabel("torque [N m]")
        ax[3].set_xlabel("time [ms]")
        for a in ax:
            a.grid(True, alpha=0.3)
            a.legend(loc="upper right", fontsize="small", ncols=4)
        label = title or self.metadata.get("label") or ""
        strategy = self.metadata.get("strategy")
        if strategy:
            label = f"{label}  ({strategy}, N = {self.metadata.get('horizon')})".strip()
        if label:
            fig.suptitle(label)
        return fig


__all__ = ["EXTRA_FIELDS", "RESULT_FIELDS", "UNITS", "Results", "column_name", "sidecar_path"]
