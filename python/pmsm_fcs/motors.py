"""Motors in and out: files, datasheets, and the parameter names of other tools.

:class:`pmsm_fcs.MotorParams` is a compiled class; its :meth:`~pmsm_fcs.MotorParams.from_file`,
:meth:`~pmsm_fcs.MotorParams.to_file` and :meth:`~pmsm_fcs.MotorParams.from_datasheet` call
the functions here. Every quantity is SI (docs/conventions.md); the datasheet conversions
are derived in docs/motors.md.

Files
-----
TOML (``.toml``) or JSON (``.json``), flat, with the constructor's names and units::

    name = "paper"          # optional text fields: name, source
    rs = 1.3                # stator resistance per phase [ohm]
    ld = 0.0085             # d-axis inductance [H]
    lq = 0.0085             # q-axis inductance [H]
    psi_f = 0.175           # magnet flux linkage, peak per phase [Wb]
    p = 4                   # pole pairs
    j = 0.008               # inertia [kg m^2]
    b = 0.0                 # viscous friction [N m s] (optional, default 0)
    vdc = 311.0             # DC-link voltage [V] (optional, default 311)
    i_max = 10.0            # limit on |i_d| and |i_q| [A] (optional, default 10)

Unknown keys are refused (a misspelt ``i_max`` must not silently become 10 A), and so is a
key given twice (JSON would keep the last; TOML refuses it). Values outside what any motor
has (an inductance in H that was meant in mH) are taken, with an
:class:`~pmsm_fcs.plausibility.ImplausibleMotorWarning`. Files are read and written by the
rule of :mod:`pmsm_fcs.outputs` (regular files only, UTF-8; written whole or not at all).

Other tools
-----------
:func:`to_gem` / :func:`from_gem`: gym-electric-motor's ``motor_parameter`` names
(``r_s, l_d, l_q, psi_p, p, j_rotor``). :func:`to_motulator` / :func:`from_motulator`:
motulator's ``SynchronousMachinePars`` names (``n_p, R_s, L_d, L_q, psi_f``). Both tools use
the same amplitude-invariant space vectors as this project, so the numbers carry over
unchanged; only the names differ (and the inverter, inertia and limit live elsewhere in
them, so the ``from_*`` functions ask for those).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any, Optional

from . import _core, outputs
from .errors import ArgumentTypeError, ParameterError
from .plausibility import warn_if_implausible

#: Largest motor file read: a motor is a dozen lines.
_MAX_FILE_BYTES = 2**20

#: Field names of :class:`pmsm_fcs.MotorParams`, in the constructor's order.
FIELDS = ("rs", "ld", "lq", "psi_f", "p", "j", "b", "vdc", "i_max")
_REQUIRED = ("rs", "ld", "lq", "psi_f", "p", "j")
_TEXT = ("name", "source")
_UNITS = {
    "rs": "stator resistance per phase [ohm]",
    "ld": "d-axis inductance [H]",
    "lq": "q-axis inductance [H]",
    "psi_f": "magnet flux linkage, peak per phase [Wb]",
    "p": "pole pairs",
    "j": "inertia [kg m^2]",
    "b": "viscous friction [N m s]",
    "vdc": "DC-link voltage [V]",
    "i_max": "limit on |i_d| and |i_q| [A]",
}
#: Mechanical speed of 1000 rpm in rad/s, the "per krpm" of datasheets.
W_KRPM = 1000.0 * 2.0 * math.pi / 60.0
SQRT2, SQRT3 = math.sqrt(2.0), math.sqrt(3.0)


# -- files ----------------------------------------------------------------------------
def _format(path: Any) -> str:
    suffix = Path(path).suffix.lower()
    if suffix not in (".toml", ".json"):
        raise ParameterError(
            f"path = {str(path)!r} is not allowed: expected a file ending in .toml or .json"
        )
    return suffix[1:]


def _load_toml(text: str, path: str) -> dict[str, Any]:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - exercised on Python 3.9 and 3.10
        import tomli as tomllib
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ParameterError(f"{path} is not valid TOML: {e}") from None
    except RecursionError:
        raise ParameterError(f"{path}: nested too deep: expected a flat TOML table") from None


def from_dict(data: dict[str, Any], origin: str = "data") -> Any:
    """A :class:`pmsm_fcs.MotorParams` from a flat mapping of the field names.

    Text fields ``name`` and ``source`` are allowed and ignored; any other unknown key, a
    missing required field or a value of the wrong type raises :class:`ParameterError`.
    """
    if not isinstance(data, dict):
        raise ParameterError(f"{origin}: expected a table of motor parameters, got {data!r}")
    unknown = sorted(set(data) - set(FIELDS) - set(_TEXT))
    if unknown:
        raise ParameterError(
            f"{origin}: unknown key(s) {', '.join(unknown)} are not allowed: expected "
            f"{', '.join(FIELDS)} (and optionally {', '.join(_TEXT)})"
        )
    missing = [k for k in _REQUIRED if k not in data]
    if missing:
        raise ParameterError(f"{origin}: missing {', '.join(missing)} (required: {_REQUIRED})")
    values: dict[str, Any] = {}
    for key in FIELDS:
        if key not in data:
            continue
        v = data[key]
        ok = isinstance(v, int) if key == "p" else isinstance(v, (int, float))
        if isinstance(v, bool) or not ok:
            kind = "an integer" if key == "p" else "a number"
            raise ParameterError(
                f"{origin}: {key} = {v!r} is not allowed: expected {kind} ({_UNITS[key]})"
            )
        values[key] = v if key == "p" else float(v)
    try:
        motor = _core.MotorParams(**values)
    except ParameterError as exc:  # the constructor's check, said with the file's name
        raise type(exc)(f"{origin}: {exc}") from None
    return warn_if_implausible(motor, origin)


def _refuse_duplicates(text: str, path: str) -> Any:
    """``object_pairs_hook`` of :func:`json.loads`: a key given twice is an error (with the
    line of its second occurrence), not the last value silently winning."""

    def hook(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
        seen: dict[str, Any] = {}
        for key, value in pairs:
            if key in seen:
                quoted = json.dumps(key)
                first = text.find(quoted)
                second = text.find(quoted, first + 1)
                line = text.count("\n", 0, second) + 1 if second >= 0 else "?"
                raise ParameterError(
                    f"{path} line {line}: key {key!r} is given twice ({seen[key]!r}, then "
                    f"{value!r}): expected each key once"
                )
            seen[key] = value
        return seen

    return hook


def from_file(path: Any) -> Any:
    """Read a motor from a TOML or JSON file (format by extension; module docstring)."""
    fmt = _format(path)
    text = outputs.read_input("path", path, limit=_MAX_FILE_BYTES)
    if fmt == "toml":
        data = _load_toml(text, str(path))
    else:
        try:
            data = json.loads(text, object_pairs_hook=_refuse_duplicates(text, str(path)))
        except RecursionError:
            raise ParameterError(
                f"{path}: nested too deep: expected a flat JSON object of motor parameters"
            ) from None
        except json.JSONDecodeError as e:
            raise ParameterError(
                f"{path} line {e.lineno}: {e.msg} (column {e.colno}): expected a JSON object "
                "of motor parameters"
            ) from None
    return from_dict(data, origin=str(path))


def to_file(motor: Any, path: Any, name: Optional[str] = None) -> Path:
    """Write ``motor`` to a TOML or JSON file (format by extension); returns the path.

    The file reads back with :func:`from_file` to an equal motor (floats are written with
    ``repr``, which round-trips exactly).
    """
    fmt = _format(path)
    outputs.check_file("path", path)  # a directory, a device, /proc: refused before writing
    d = motor.to_dict()
    path = Path(path)
    if fmt == "json":
        data = ({"name": name} if name else {}) | {k: d[k] for k in FIELDS}
        outputs.write_text(path, json.dumps(data, indent=2) + "\n")  # whole or not at all
        return path
    lines = ["# pmsm-fcs motor parameters, SI units (docs/conventions.md)"]
    if name:
        lines.append(f"name = {json.dumps(name)}")  # a JSON string is a valid TOML string
    pairs = [f"{k} = {int(d[k]) if k == 'p' else float(d[k])!r}" for k in FIELDS]
    width = max(map(len, pairs))
    lines += [f"{pair:<{width}}  # {_UNITS[k]}" for pair, k in zip(pairs, FIELDS)]
    outputs.write_text(path, "\n".join(lines) + "\n")
    return path


# -- datasheets -----------------------------------------------------------------------
def _given(name: str, value: Any) -> Optional[float]:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ArgumentTypeError(f"{name} = {value!r} is not allowed: expected a number")
    if not (math.isfinite(value) and value > 0.0):
        raise ParameterError(f"{name} = {value!r} is not allowed: expected a finite number > 0")
    return float(value)


def _one_of(**kw: Optional[float]) -> tuple[Optional[str], Optional[float]]:
    given = {k: v for k, v in kw.items() if v is not None}
    if len(given) > 1:
        raise ParameterError(
            f"{' and '.join(f'{k} = {v!r}' for k, v in given.items())} were both given: "
            "pass one of them"
        )
    return next(iter(given.items()), (None, None))


def from_datasheet(
    *,
    r_ll: float,
    poles: int,
    j: float,
    vdc: float,
    i_max: float,
    ke_vpeak_per_krpm: Optional[float] = None,
    ke_vrms_per_krpm: Optional[float] = None,
    kt_nm_per_apeak: Optional[float] = None,
    kt_nm_per_arms: Optional[float] = None,
    l_ll: Optional[float] = None,
    l_ll_min: Optional[float] = None,
    l_ll_max: Optional[float] = None,
    b: float = 0.0,
    rtol: float = 0.1,
) -> Any:
    """A :class:`pmsm_fcs.MotorParams` from the quantities a datasheet gives (SI units).

    Every keyword names its convention, so nothing is guessed (docs/motors.md derives each
    line):

    - back-EMF constant, line-to-line, per 1000 rpm: ``ke_vpeak_per_krpm`` (peak volts) or
      ``ke_vrms_per_krpm`` (rms volts), giving ``psi_f = E_peak / (sqrt(3) p w_krpm)`` with
      ``w_krpm = 104.72 rad/s``;
    - or the torque constant per ampere of phase current: ``kt_nm_per_apeak`` (``T = 1.5 p
      psi_f i``) or ``kt_nm_per_arms`` (``T = 1.5 sqrt(2) p psi_f I_rms``). When a back-EMF
      constant and a torque constant are both given, the flux comes from the back-EMF
      constant and the two must agree within ``rtol`` (default 10 %), or the call fails
      with both fluxes named: a disagreement means a convention (rms against peak, or a
      brushless-DC torque constant, ``Kt = Ke / w``) differs from the one the keyword says;
    - ``r_ll``: resistance between two terminals [ohm], ``rs = r_ll / 2`` (star);
    - ``l_ll``: inductance between two terminals [H], ``ld = lq = l_ll / 2``; for a salient
      motor ``l_ll_min`` and ``l_ll_max`` over the rotor position, ``ld = l_ll_min / 2``,
      ``lq = l_ll_max / 2`` (``L_ll = 2 (Ld cos^2 + Lq sin^2)`` of the rotor angle);
    - ``poles``: the number of poles (even), ``p = poles / 2``;
    - ``j`` [kg m^2] (1 kg cm^2 = 1e-4 kg m^2), ``b`` [N m s];
    - ``vdc`` [V] and ``i_max`` [A] are the drive's, not the motor's: ``i_max`` limits the
      amplitude (peak) of the phase current, so a peak current given in A rms is multiplied
      by sqrt(2).

    Raises
    ------
    ParameterError
        A value that is not finite and positive, an odd pole count, two conventions of one
        quantity at once, neither a back-EMF nor a torque constant, or constants that
        disagree.
    """
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float)) or not 0.0 <= rtol < math.inf:
        # NaN among them: every comparison with it is false, which would pass any constants.
        raise ParameterError(f"rtol = {rtol!r} is not allowed: expected a finite number >= 0")
    if isinstance(poles, bool) or not isinstance(poles, int) or poles < 2 or poles % 2:
        raise ParameterError(f"poles = {poles!r} is not allowed: expected an even integer >= 2")
    p = poles // 2
    ke_name, ke = _one_of(
        ke_vpeak_per_krpm=_given("ke_vpeak_per_krpm", ke_vpeak_per_krpm),
        ke_vrms_per_krpm=_given("ke_vrms_per_krpm", ke_vrms_per_krpm),
    )
    kt_name, kt = _one_of(
        kt_nm_per_apeak=_given("kt_nm_per_apeak", kt_nm_per_apeak),
        kt_nm_per_arms=_given("kt_nm_per_arms", kt_nm_per_arms),
    )
    psi_ke = psi_kt = None
    if ke is not None:
        e_peak = ke * (SQRT2 if ke_name == "ke_vrms_per_krpm" else 1.0)
        psi_ke = e_peak / (SQRT3 * p * W_KRPM)
    if kt is not None:
        psi_kt = kt / (1.5 * p * (SQRT2 if kt_name == "kt_nm_per_arms" else 1.0))
    if psi_ke is None and psi_kt is None:
        raise ParameterError(
            "from_datasheet needs the magnet flux: give ke_vpeak_per_krpm or ke_vrms_per_krpm "
            "(line-to-line back-EMF per 1000 rpm), or kt_nm_per_apeak or kt_nm_per_arms"
        )
    if psi_ke is not None and psi_kt is not None:
        if abs(psi_kt / psi_ke - 1.0) > rtol:
            raise ParameterError(
                f"{ke_name} = {ke!r} gives psi_f = {psi_ke:.6g} Wb but {kt_name} = {kt!r} gives "
                f"{psi_kt:.6g} Wb (ratio {psi_kt / psi_ke:.4g}, allowed within rtol = {rtol}): "
                "check whether the datasheet's constants are rms or peak (a ratio near 1.414 "
                "or 0.707) or its torque constant is a brushless-DC one, Kt = Ke / w (near "
                "1.155 or 0.816); docs/motors.md"
            )
    psi_f = psi_ke if psi_ke is not None else psi_kt
    r = _given("r_ll", r_ll)
    if r is None:
        raise ParameterError("r_ll = None is not allowed: expected a finite number > 0")
    single = _given("l_ll", l_ll)
    low, high = _given("l_ll_min", l_ll_min), _given("l_ll_max", l_ll_max)
    if single is not None and (low is not None or high is not None):
        raise ParameterError("l_ll and l_ll_min/l_ll_max were both given: pass one form")
    if single is not None:
        ld = lq = single / 2.0
    elif low is not None and high is not None:
        if low > high:
            raise ParameterError(
                f"l_ll_min = {low!r} > l_ll_max = {high!r} is not allowed: expected min <= max"
            )
        ld, lq = low / 2.0, high / 2.0
    else:
        raise ParameterError(
            "from_datasheet needs the inductance: l_ll, or both l_ll_min and l_ll_max [H]"
        )
    motor = _core.MotorParams(
        rs=r / 2.0, ld=ld, lq=lq, psi_f=psi_f, p=p, j=j, b=b, vdc=vdc, i_max=i_max
    )
    return warn_if_implausible(motor, "from_datasheet")


def datasheet_constants(motor: Any) -> dict[str, float]:
    """The datasheet quantities of ``motor`` (the inverse of :func:`from_datasheet`).

    Keys: ``ke_vpeak_per_krpm``, ``ke_vrms_per_krpm``, ``kt_nm_per_apeak``,
    ``kt_nm_per_arms``, ``r_ll``, ``l_ll_min``, ``l_ll_max``, ``poles``.
    """
    e_peak = SQRT3 * motor.p * W_KRPM * motor.psi_f
    kt_peak = 1.5 * motor.p * motor.psi_f
    return {
        "ke_vpeak_per_krpm": e_peak,
        "ke_vrms_per_krpm": e_peak / SQRT2,
        "kt_nm_per_apeak": kt_peak,
        "kt_nm_per_arms": kt_peak * SQRT2,
        "r_ll": 2.0 * motor.rs,
        "l_ll_min": 2.0 * min(motor.ld, motor.lq),
        "l_ll_max": 2.0 * max(motor.ld, motor.lq),
        "poles": 2 * motor.p,
    }


# -- other tools' names ---------------------------------------------------------------
def to_gem(motor: Any) -> dict[str, float]:
    """gym-electric-motor's ``motor_parameter`` dict of its PMSM (same units, its names)."""
    return {
        "p": int(motor.p),
        "l_d": float(motor.ld),
        "l_q": float(motor.lq),
        "j_rotor": float(motor.j),
        "r_s": float(motor.rs),
        "psi_p": float(motor.psi_f),
    }


def from_gem(motor_parameter: dict[str, Any], *, vdc: float, i_max: float, b: float = 0.0) -> Any:
    """A :class:`pmsm_fcs.MotorParams` from gym-electric-motor's PMSM ``motor_parameter``.

    GEM keeps the DC link in its supply (``u_nominal``) and the current limit in its
    ``limit_values``, so ``vdc`` and ``i_max`` are asked for here.
    """
    names = {"p": "p", "l_d": "ld", "l_q": "lq", "j_rotor": "j", "r_s": "rs", "psi_p": "psi_f"}
    missing = [k for k in names if k not in motor_parameter]
    if missing:
        raise ParameterError(
            f"motor_parameter is missing {', '.join(missing)}: expected GEM's PMSM names "
            f"{', '.join(names)}"
        )
    values = {ours: motor_parameter[theirs] for theirs, ours in names.items()}
    return warn_if_implausible(_core.MotorParams(**values, b=b, vdc=vdc, i_max=i_max), "from_gem")


def to_motulator(motor: Any) -> dict[str, float]:
    """Keyword arguments of motulator's ``SynchronousMachinePars`` (same units, its names).

    The inertia and friction go to motulator's ``MechanicalSystem(J=motor.j, B_L=motor.b)``
    and the DC link to ``VoltageSourceConverter(u_dc=motor.vdc)``.
    """
    return {
        "n_p": int(motor.p),
        "R_s": float(motor.rs),
        "L_d": float(motor.ld),
        "L_q": float(motor.lq),
        "psi_f": float(motor.psi_f),
    }


def from_motulator(par: Any, *, j: float, vdc: float, i_max: float, b: float = 0.0) -> Any:
    """A :class:`pmsm_fcs.MotorParams` from motulator's ``SynchronousMachinePars`` (or a
    dict of its names ``n_p, R_s, L_d, L_q, psi_f``); inertia, DC link and limit are asked
    for, since motulator keeps them in other objects."""
    names = {"n_p": "p", "R_s": "rs", "L_d": "ld", "L_q": "lq", "psi_f": "psi_f"}

    def get(key: str) -> Any:
        if isinstance(par, dict):
            if key not in par:
                raise ParameterError(
                    f"par is missing {key}: expected motulator's names {', '.join(names)}"
                )
            return par[key]
        if not hasattr(par, key):
            raise ParameterError(
                f"par = {par!r} has no attribute {key}: expected motulator's "
                "SynchronousMachinePars or a dict of its names"
            )
        return getattr(par, key)

    values = {ours: get(theirs) for theirs, ours in names.items()}
    motor = _core.MotorParams(**values, j=j, b=b, vdc=vdc, i_max=i_max)
    return warn_if_implausible(motor, "from_motulator")


__all__ = [
    "FIELDS",
    "W_KRPM",
    "datasheet_constants",
    "from_datasheet",
    "from_dict",
    "from_file",
    "from_gem",
    "from_motulator",
    "to_file",
    "to_gem",
    "to_motulator",
]
