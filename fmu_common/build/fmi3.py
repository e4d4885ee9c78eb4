"""What the FMI 3.0 builds of the native FMUs share (fmus/fmi3/): the model description written from the same
variable table as the FMI 2.0 one, the generated type table of the FMI 3.0 glue (fmu_common/native/
fmi3_glue.h), the FMI 3.0 platform folder and the sources the glue needs.

FMI 3.0 where it says more than 2.0: Float64 for every Real, the integer widths a row declares (`Var.fmi3_type`:
the 8080's A/D and D/A words UInt16, its cycle counts UInt64, ...), Int32 for the other Integers; the
controller's sample period as `fixedInternalStepSize`; ModelStructure by value reference.
"""

from __future__ import annotations

import platform
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from fmu_common.build.model_description import fixed_guid
from fmu_common.build.native import FMI_HEADERS, NativeSkipped, c_double, c_string, fmi_headers
from fmu_common.units import SI_UNITS
from fmu_common.variables import Causality, Kind, Var

LICENSE_NOTE = (b"sources/fmi3*.h: FMI 3.0 headers, Modelica Association Project FMI, 2-Clause BSD License (in "
                b"each header), as shipped with fmpy.\n")
FMI3_HEADERS = ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")
# The glue's sources in an FMI 3.0 FMU: fmi2_glue.h is the model interface both glues serve, fmi2_uri.c
# gives glue_strdup; fmi3_types.c is generated (types_source).
GLUE_SOURCES = ("fmi2_glue.h", "fmi3_glue.h", "fmi3_glue.c", "fmi2_uri.c")
GLUE_COMPILED = ("fmi3_glue.c", "fmi2_uri.c", "fmi3_types.c")

_DEFAULT_TYPE = {Kind.REAL: "Float64", Kind.INTEGER: "Int32", Kind.BOOLEAN: "Boolean", Kind.STRING: "String"}
_INTEGER_TYPES = {"Int32": (-2**31, 2**31 - 1), "UInt8": (0, 255), "UInt16": (0, 65535), "UInt64": (0, 2**64 - 1)}

# The <CoSimulation> capabilities the FMI 3.0 glue gives every native FMU.
CO_SIMULATION = {
    "needsExecutionTool": "false", "canBeInstantiatedOnlyOncePerProcess": "false",
    "canGetAndSetFMUState": "true", "canSerializeFMUState": "true",
    "providesDirectionalDerivatives": "false", "providesAdjointDerivatives": "false",
    "canHandleVariableCommunicationStepSize": "true", "maxOutputDerivativeOrder": "0",
    "providesIntermediateUpdate": "false", "mightReturnEarlyFromDoStep": "false",
    "canReturnEarlyAfterIntermediateUpdate": "false", "hasEventMode": "false",
    "providesEvaluateDiscreteStates": "false",
}


@dataclass(frozen=True)
class Fmi3Array:
    """An FMI 3.0 array parameter (Float64, fixed) of a unit, after its variable table (fmi3_glue.h
    glue3_array): settable before the end of initialisation; `apply` is the model's C function that takes a
    table the host set."""

    name: str
    description: str
    dimensions: tuple[int, ...]
    start: tuple[float, ...]      # row-major
    apply: str

    def __post_init__(self):
        size = 1
        for n in self.dimensions:
            size *= n
        if len(self.start) != size:
            raise ValueError(f"array {self.name!r}: {len(self.start)} start values for dimensions {self.dimensions}")


def fmi3_type(var: Var) -> str:
    """The variable's FMI 3.0 type."""
    if var.fmi3_type is None:
        return _DEFAULT_TYPE[var.kind]
    if var.kind is not Kind.INTEGER or var.fmi3_type not in _INTEGER_TYPES:
        raise ValueError(f"variable {var.name!r}: fmi3_type {var.fmi3_type!r} needs an Integer row and one of "
                         f"{', '.join(_INTEGER_TYPES)}")
    return var.fmi3_type


def instantiation_token(fmi2_token: str, version: str) -> str:
    """The FMI 3.0 build's token, from its FMI 2.0 twin's GUID: another binary, so another token."""
    return fixed_guid(f"fmi3:{fmi2_token}", version)


def platform_tuple() -> str:
    """This machine's FMI 3.0 binaries/ folder (architecture-system)."""
    machine = {"amd64": "x86_64", "arm64": "aarch64"}.get(platform.machine().lower(), platform.machine().lower())
    system = {"Linux": "linux", "Darwin": "darwin", "Windows": "windows"}.get(platform.system())
    if system is None or machine not in ("x86_64", "aarch64", "x86"):
        raise NativeSkipped(f"no FMI 3.0 platform tuple for {platform.system()} {platform.machine()}")
    return f"{machine}-{system}"


# What each FMI 3.0 target is built with: (extension of the binary, extra link flags). One target today; a
# cross-compiled one adds its row and its compilers.
TARGETS = {"x86_64-linux": (".so", ())}


def target_of(target: str | None) -> tuple[str, str, tuple[str, ...]]:
    """(platform tuple, binary extension, extra link flags) of `target` (None: this machine)."""
    target = target or platform_tuple()
    if target not in TARGETS:
        raise NativeSkipped(f"no FMI 3.0 build for {target} on this machine (targets: {', '.join(TARGETS)})")
    return (target, *TARGETS[target])


def types_source(table: tuple[Var, ...], arrays: tuple[Fmi3Array, ...] = ()) -> str:
    """fmi3_types.c: the FMI 3.0 type of every variable and the array parameters, for the glue (fmi3_glue.h)."""
    rows = ", ".join(f"GLUE3_{fmi3_type(v).upper()}" for v in table)
    lines = ["/* Generated by fmu_common/build/fmi3.py from the FMU's variable table - do not edit. */",
             '#include "fmi3_glue.h"', "",
             f"const glue3_type glue_fmi3_types[] = {{{rows}}};",
             f"const size_t glue_fmi3_n_types = {len(table)};", ""]
    for k, array in enumerate(arrays):
        lines.append(f"fmi2Status {array.apply}(glue_instance *inst, const double *values);")
        lines.append(f"static const double START_{k}[{len(array.start)}] = {{")
        lines += ["    " + ", ".join(c_double(x) for x in array.start[i:i + 4]) + ","
                  for i in range(0, len(array.start), 4)]
        lines.append("};")
    rows = [f"    {{{c_string(a.name)}, {len(a.start)}, START_{k}, {a.apply}}}," for k, a in enumerate(arrays)]
    lines += ["const glue3_array glue_fmi3_arrays[] = {", *(rows or ["    {NULL, 0, NULL, NULL},  /* none */"]),
              "};", f"const size_t glue_fmi3_n_arrays = {len(arrays)};"]
    return "\n".join(lines) + "\n"


def glue_files() -> dict[str, bytes]:
    """The glue sources and the FMI 2.0 and 3.0 headers an FMI 3.0 build compiles (name -> bytes)."""
    root = Path(__file__).resolve().parents[1] / "native"
    files = {name: (root / name).read_bytes() for name in GLUE_SOURCES}
    headers = fmi_headers()
    for name in FMI_HEADERS + FMI3_HEADERS:
        if not (headers / name).is_file():
            raise NativeSkipped(f"fmpy has no {name} in {headers}")
        files[name] = (headers / name).read_bytes()
    return files


def _number(var: Var, x: float) -> str:
    return repr(float(x)) if var.kind is Kind.REAL else str(int(x))


def _start(var: Var) -> str:
    if var.kind is Kind.REAL:
        return repr(float(var.start))
    if var.kind is Kind.BOOLEAN:
        return "true" if var.start else "false"
    return str(int(var.start))


def model_description(model_name: str, table: tuple[Var, ...], *, token: str, version: str, description: str,
                      author: str, generation_tool: str, default_experiment: tuple[float, float, float],
                      fixed_internal_step: float | None = None, arrays: tuple[Fmi3Array, ...] = ()) -> str:
    """The FMI 3.0 model description of an FMU with the variable table `table` (value reference = row), then
    "time", then the array parameters."""
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": model_name, "instantiationToken": token, "description": description,
        "author": author, "version": version, "generationTool": generation_tool,
        "variableNamingConvention": "structured"})
    cs = dict(CO_SIMULATION, modelIdentifier=model_name)
    if fixed_internal_step is not None:
        cs["fixedInternalStepSize"] = repr(float(fixed_internal_step))
    ET.SubElement(root, "CoSimulation", cs)
    units = []
    for var in table:
        if var.kind is Kind.REAL and var.unit and var.unit not in units:
            if var.unit not in SI_UNITS:
                raise ValueError(f"variable {var.name!r}: unit {var.unit!r} is not in fmu_common.units.SI_UNITS")
            units.append(var.unit)
    if units:
        unit_defs = ET.SubElement(root, "UnitDefinitions")
        for unit in units:
            base, displays = SI_UNITS[unit]
            el = ET.SubElement(unit_defs, "Unit", name=unit)
            ET.SubElement(el, "BaseUnit", {k: str(v) for k, v in base.items()})
            for name, factor in displays.items():
                ET.SubElement(el, "DisplayUnit", name=name, factor=repr(factor))
    categories = ET.SubElement(root, "LogCategories")
    for name, text in (("logStatusWarning", "Log messages with fmi3Warning status."),
                       ("logStatusError", "Log messages with fmi3Error status."),
                       ("logAll", "Log all messages.")):
        ET.SubElement(categories, "Category", name=name, description=text)
    start, stop, step = default_experiment
    ET.SubElement(root, "DefaultExperiment", startTime=repr(float(start)), stopTime=repr(float(stop)),
                  stepSize=repr(float(step)))
    variables = ET.SubElement(root, "ModelVariables")
    for vr, var in enumerate(table):
        variability = var.variability.name   # fixed / tunable / continuous / discrete, as in 2.0
        el = ET.SubElement(variables, fmi3_type(var), {
            "name": var.name, "valueReference": str(vr), "description": var.description,
            "causality": var.causality.value, "variability": variability})
        if var.kind is Kind.REAL and var.unit:
            el.set("unit", var.unit)
            if var.display:
                if var.display not in SI_UNITS[var.unit][1]:
                    raise ValueError(f"variable {var.name!r}: {var.display!r} is no display unit of {var.unit!r}")
                el.set("displayUnit", var.display)
        if var.kind in (Kind.REAL, Kind.INTEGER):
            if var.minimum is not None:
                el.set("min", _number(var, var.minimum))
            if var.maximum is not None:
                el.set("max", _number(var, var.maximum))
        if var.causality is not Causality.OUTPUT:  # outputs: initial calculated, no start
            if var.kind is Kind.STRING:
                ET.SubElement(el, "Start", value=str(var.start))
            else:
                el.set("start", _start(var))
    # FMI 3.0 declares the independent variable; its value reference follows the table's (fmi3_glue.c)
    ET.SubElement(variables, "Float64", name="time", valueReference=str(len(table)), causality="independent",
                  variability="continuous", description="simulation time")
    for k, array in enumerate(arrays):
        el = ET.SubElement(variables, "Float64", {
            "name": array.name, "valueReference": str(len(table) + 1 + k), "description": array.description,
            "causality": "parameter", "variability": "fixed", "start": " ".join(repr(float(x)) for x in array.start)})
        for n in array.dimensions:
            ET.SubElement(el, "Dimension", start=str(n))
    structure = ET.SubElement(root, "ModelStructure")
    outputs = [vr for vr, var in enumerate(table) if var.causality is Causality.OUTPUT]
    for vr in outputs:
        ET.SubElement(structure, "Output", valueReference=str(vr))
    for vr in outputs:
        ET.SubElement(structure, "InitialUnknown", valueReference=str(vr))
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def build_description(model_name: str, source_sets: dict[str, tuple[str, ...]]) -> str:
    """sources/buildDescription.xml: FMI 3.0's list of the sources to compile (2.0 had <SourceFiles>), one
    set per language ("C99", "C++17")."""
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    config = ET.SubElement(root, "BuildConfiguration", modelIdentifier=model_name)
    for language, names in source_sets.items():
        source_set = ET.SubElement(config, "SourceFileSet", language=language)
        for name in names:
            ET.SubElement(source_set, "SourceFile", name=name)
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
