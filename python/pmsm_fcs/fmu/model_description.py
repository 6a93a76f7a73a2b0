"""modelDescription.xml of the FMU, from the variable table of its binary.

The binary (``c/variables.c``) is the one description of the variables: their names, value
references, types, causality and units are read from it through ``ctypes``
(``pmsm_fcs_fmu_variable``, ``pmsm_fcs_fmu_type``), so the XML cannot disagree with what
the binary accepts. The exporter adds the start values of the parameters.
"""

from __future__ import annotations

import ctypes
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

#: The FMU's model identifier: the binary is ``binaries/<platform>/<it>.so``.
MODEL_IDENTIFIER = "pmsm_fcs_fmu"
_TYPES = ("Real", "Integer", "Boolean", "Enumeration")


class _Variable(ctypes.Structure):
    _fields_ = [
        ("name", ctypes.c_char_p),
        ("type", ctypes.c_uint32),
        ("causality", ctypes.c_char_p),
        ("variability", ctypes.c_char_p),
        ("declared_type", ctypes.c_char_p),
        ("unit", ctypes.c_char_p),
        ("description", ctypes.c_char_p),
    ]


class _Type(ctypes.Structure):
    _fields_ = [
        ("name", ctypes.c_char_p),
        ("description", ctypes.c_char_p),
        ("n_items", ctypes.c_uint32),
        ("items", ctypes.POINTER(ctypes.c_char_p)),
    ]


@dataclass(frozen=True)
class Variable:
    """One scalar variable of the FMU; ``vr`` is its value reference."""

    vr: int
    name: str
    type: str
    causality: str
    variability: str
    declared_type: Optional[str]
    unit: Optional[str]
    description: str


@dataclass(frozen=True)
class Table:
    """The binary's variables (in value-reference order) and enumeration types."""

    variables: tuple[Variable, ...]
    enumerations: dict[str, tuple[str, ...]]
    enum_descriptions: dict[str, str]
    capi_version: str

    def by_name(self, name: str) -> Variable:
        return next(v for v in self.variables if v.name == name)


def _text(b: Optional[bytes]) -> Optional[str]:
    return None if b is None else b.decode("utf-8")


def read_table(binary: Path) -> Table:
    """The variable table of the FMU binary at ``binary`` (loaded with ``ctypes``)."""
    lib = ctypes.CDLL(str(binary))
    lib.pmsm_fcs_fmu_variable.restype = ctypes.POINTER(_Variable)
    lib.pmsm_fcs_fmu_variable.argtypes = [ctypes.c_uint32]
    lib.pmsm_fcs_fmu_type.restype = ctypes.POINTER(_Type)
    lib.pmsm_fcs_fmu_type.argtypes = [ctypes.c_uint32]
    lib.pmsm_fcs_fmu_capi_version.restype = ctypes.c_char_p
    variables = []
    while p := lib.pmsm_fcs_fmu_variable(len(variables)):
        v = p.contents
        variables.append(
            Variable(
                len(variables),
                _text(v.name),
                _TYPES[v.type],
                _text(v.causality),
                _text(v.variability),
                _text(v.declared_type),
                _text(v.unit),
                _text(v.description),
            )  # fmt: skip
        )
    enums, descriptions = {}, {}
    while p := lib.pmsm_fcs_fmu_type(len(enums)):
        t = p.contents
        enums[_text(t.name)] = tuple(_text(t.items[i]) for i in range(t.n_items))
        descriptions[_text(t.name)] = _text(t.description)
    return Table(tuple(variables), enums, descriptions, _text(lib.pmsm_fcs_fmu_capi_version()))


def _start(value: float, type_: str) -> str:
    if type_ == "Boolean":
        return "true" if value else "false"
    return repr(float(value)) if type_ == "Real" else str(int(value))


def model_description(table: Table, start: dict[str, float], *, guid: str, version: str,
                      ts: float, description: str) -> bytes:  # fmt: skip
    """The XML: co-simulation at a fixed step ``ts``, the parameters starting at ``start``
    (name to value; enumerations by their index), inputs at 0, outputs calculated."""
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": "pmsm_fcs", "guid": guid,
        "description": description, "generationTool": f"pmsm-fcs {version}",
        "version": version, "variableNamingConvention": "structured",
        "numberOfEventIndicators": "0",
    })  # fmt: skip
    ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": MODEL_IDENTIFIER, "canHandleVariableCommunicationStepSize": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false", "canGetAndSetFMUstate": "false",
        "canSerializeFMUstate": "false", "providesDirectionalDerivative": "false",
        "canInterpolateInputs": "false", "maxOutputDerivativeOrder": "0",
    })  # fmt: skip
    units = ET.SubElement(root, "UnitDefinitions")
    for unit in sorted({v.unit for v in table.variables if v.unit}):
        ET.SubElement(units, "Unit", {"name": unit})
    types = ET.SubElement(root, "TypeDefinitions")
    for name, items in table.enumerations.items():
        simple = ET.SubElement(types, "SimpleType", {
            "name": name, "description": table.enum_descriptions[name]})  # fmt: skip
        enum = ET.SubElement(simple, "Enumeration")
        for i, item in enumerate(items):
            ET.SubElement(enum, "Item", {"name": item, "value": str(i)})
    logs = ET.SubElement(root, "LogCategories")
    ET.SubElement(logs, "Category", {"name": "logEvents", "description": "debug messages"})
    ET.SubElement(logs, "Category", {"name": "logStatusError", "description": "errors"})
    ET.SubElement(root, "DefaultExperiment", {"startTime": "0", "stepSize": repr(ts)})
    variables = ET.SubElement(root, "ModelVariables")
    for v in table.variables:
        attrs = {"name": v.name, "valueReference": str(v.vr), "description": v.description,
                 "causality": v.causality, "variability": v.variability}  # fmt: skip
        sv = ET.SubElement(variables, "ScalarVariable", attrs)
        typed: dict[str, str] = {}
        if v.declared_type:
            typed["declaredType"] = v.declared_type
        if v.unit:
            typed["unit"] = v.unit
        if v.causality == "parameter":
            sv.set("initial", "exact")
            typed["start"] = _start(start[v.name], v.type)
        elif v.causality == "input":
            typed["start"] = _start(0.0, v.type)
        ET.SubElement(sv, v.type, typed)
    structure = ET.SubElement(root, "ModelStructure")
    outputs = ET.SubElement(structure, "Outputs")
    initial = ET.SubElement(structure, "InitialUnknowns")
    state0 = str(table.by_name("state0").vr + 1)
    for v in table.variables:
        if v.causality == "output":
            # The outputs change only in doStep: they depend on no input directly.
            ET.SubElement(outputs, "Unknown", {"index": str(v.vr + 1), "dependencies": ""})
            on_state0 = v.name in ("state", "s_a", "s_b", "s_c")
            ET.SubElement(initial, "Unknown", {
                "index": str(v.vr + 1), "dependencies": state0 if on_state0 else ""})  # fmt: skip
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


__all__ = ["MODEL_IDENTIFIER", "Table", "Variable", "model_description", "read_table"]
