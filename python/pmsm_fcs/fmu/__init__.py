"""An FMI 2.0 co-simulation FMU of the current controller (docs/spec.md, "FMU").

:func:`export_fmu` writes ``OUT.fmu``: the binary for this platform
(``binaries/linux64/pmsm_fcs_fmu.so``, the C wrapper ``c/`` linked with the C API of
``rust/capi``; built with the wheel, so exporting needs no compiler and running needs no
Python), the C sources and the recipe to rebuild it for another platform (``sources/``,
``documentation/index.html``), and the chosen motor and options as the parameters' start
values. One ``fmi2DoStep`` of ``ts`` is one control period.

Examples
--------
>>> import pmsm_fcs as pf
>>> from pmsm_fcs.fmu import export_fmu
>>> path = export_fmu("controller.fmu", pf.MotorParams.paper(), strategy="im", horizon=2)
... # doctest: +SKIP
"""

from __future__ import annotations

import os
import sys
import uuid
import zipfile
from pathlib import Path
from typing import Any, Optional, Union

from .. import outputs
from ..errors import ParameterError
from .model_description import MODEL_IDENTIFIER, model_description, read_table

_HERE = Path(__file__).resolve().parent
#: The C sources packed into ``sources/`` (and ``build.sh``, the rebuild recipe).
SOURCES = ("fmi2.c", "lifecycle.c", "variables.c", "resources.c", "pmsm_fcs_fmu.h",
           "fmu_instance.h", "build.sh")  # fmt: skip
FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h", "LICENSE.txt")


def platform() -> str:
    """The FMI 2.0 name of this platform's binaries folder (``linux64``, ...)."""
    bits = "64" if sys.maxsize > 2**32 else "32"
    if sys.platform.startswith("linux"):
        return "linux" + bits
    if sys.platform == "win32":
        return "win" + bits
    if sys.platform == "darwin":
        return "darwin" + bits
    return sys.platform + bits


def binary_path() -> Path:
    """The FMU binary for this platform, as installed with the package.

    Raises
    ------
    ParameterError
        When this installation has none (a source install that did not run
        ``scripts/build_fmu.sh``, or a platform no wheel was built for).
    """
    ext = {"win": ".dll", "dar": ".dylib"}.get(platform()[:3], ".so")
    path = _HERE / "_built" / platform() / (MODEL_IDENTIFIER + ext)
    if not path.is_file():
        raise ParameterError(
            f"this installation of pmsm-fcs has no FMU binary for {platform()} ({path} is "
            "missing): install a wheel, or run scripts/build_fmu.sh in the source checkout"
        )
    return path


def _parameters(table: Any, ctrl: Any, state0: int) -> dict[str, float]:
    """The start value of each parameter, enumerations as their index."""
    names = table.enumerations
    values: dict[str, float] = {f"motor.{k}": v for k, v in ctrl.motor.to_dict().items()}
    values.update({
        "controller.strategy": names["Strategy"].index(ctrl.strategy),
        "controller.horizon": ctrl.horizon,
        "controller.cost": names["Cost"].index(ctrl.cost),
        "controller.im_cost": names["ImCost"].index(ctrl.im_cost),
        "controller.lambda_sw": ctrl.lambda_sw,
        "controller.node_budget": ctrl.node_budget,
        "controller.beam_width": ctrl.beam_width,
        "controller.relaxed_bound": int(ctrl.relaxed_bound),
        "controller.ts": ctrl.ts,
        "controller.angle_offset": ctrl.angle_offset,
        "state0": state0,
    })  # fmt: skip
    expected = {v.name for v in table.variables if v.causality == "parameter"}
    assert set(values) == expected, sorted(set(values) ^ expected)
    return values


def export_fmu(
    path: Union[str, os.PathLike],
    motor: Any = None,
    *,
    ts: float = 30e-6,
    strategy: str = "im",
    horizon: Optional[int] = None,
    cost: str = "l1",
    lambda_sw: float = 0.0,
    node_budget: Optional[int] = None,
    im_cost: str = "terminal",
    angle_offset: float = 0.0,
    state0: int = 0,
    beam_width: Optional[int] = None,
    relaxed_bound: bool = False,
) -> Path:
    """Write the FMU of ``pmsm_fcs.Controller(motor, ts, strategy, ...)`` to ``path``.

    Parameters
    ----------
    path
        The ``.fmu`` file to write (whole or not at all).
    motor
        :class:`pmsm_fcs.MotorParams` (default: the paper's, ``MotorParams.paper()``).
    ts, strategy, horizon, cost, lambda_sw, node_budget, im_cost, angle_offset, beam_width
        As :class:`pmsm_fcs.Controller` takes them (checked by it); they become the start
        values of the FMU's parameters ``controller.*``, the motor's ``motor.*``.
    relaxed_bound
        As :class:`pmsm_fcs.Controller` takes it (a bool); the start value of the FMU's
        Boolean parameter ``controller.relaxed_bound``.
    state0
        The switching state (0-7) applied before the first step: the FMU's ``state``
        output until the first ``doStep``, and ``u(0)`` of its first decision.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    from .. import Controller, MotorParams

    if not (isinstance(state0, int) and 0 <= state0 <= 7):
        raise ParameterError(f"state0 = {state0!r} is not allowed: expected a state 0 to 7")
    out = outputs.check_file("path", path, (".fmu",))
    ctrl = Controller(motor if motor is not None else MotorParams.paper(), ts=ts,
                      strategy=strategy, horizon=horizon, lambda_sw=lambda_sw,
                      im_cost=im_cost, angle_offset=angle_offset, cost=cost,
                      node_budget=node_budget, beam_width=beam_width,
                      relaxed_bound=relaxed_bound)  # fmt: skip
    binary = binary_path()
    table = read_table(binary)
    values = _parameters(table, ctrl, state0)
    guid = "{" + str(uuid.uuid4()) + "}"
    from .. import __version__

    xml = model_description(
        table, values, guid=guid, version=__version__, ts=ctrl.ts,
        description=f"pmsm-fcs FCS-MPC current controller ({ctrl.strategy}, horizon "
        f"{ctrl.horizon}, ts {ctrl.ts:g} s); one doStep of ts is one control period",
    )  # fmt: skip
    lines = [f"# written by pmsm-fcs {__version__} export-fmu", f"guid = {guid}"]
    lines += [f"{name} = {value!r}" for name, value in values.items()]
    members = {
        "modelDescription.xml": xml,
        f"binaries/{platform()}/{binary.name}": binary.read_bytes(),
        "resources/parameters.txt": ("\n".join(lines) + "\n").encode(),
        "documentation/index.html": (_HERE / "index.html").read_bytes(),
        "documentation/licenses/fmi2-headers.txt": (_HERE / "c/fmi2/LICENSE.txt").read_bytes(),
        "sources/pmsm_fcs.h": (_HERE / "_built/pmsm_fcs.h").read_bytes(),
    }
    members.update({f"sources/{n}": (_HERE / "c" / n).read_bytes() for n in SOURCES})
    members.update({f"sources/fmi2/{n}": (_HERE / "c/fmi2" / n).read_bytes()
                    for n in FMI_HEADERS})  # fmt: skip

    with outputs.atomic_file(out) as tmp, zipfile.ZipFile(tmp, "w") as z:
        for name, data in members.items():
            info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
            # Unix mode: the binary and build.sh executable, the rest readable.
            executable = name.endswith((".so", ".sh", ".dylib"))
            info.external_attr = (0o755 if executable else 0o644) << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, data)
    return out


__all__ = ["SOURCES", "binary_path", "export_fmu", "platform"]
