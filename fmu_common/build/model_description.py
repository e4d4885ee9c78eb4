"""Patch the `modelDescription.xml` that pythonfmu 0.7 writes, so the FMU is complete and valid.

pythonfmu 0.7 writes no units, no ModelStructure/InitialUnknowns (fmpy validate then fails) and a random
GUID at every build. From the FMU's variable table this module adds `UnitDefinitions` with display units,
a `unit` (and `displayUnit`) on every Real, `min`/`max` where declared, `InitialUnknowns` for every output,
a GUID fixed per model name and version, and the version string. The archive is rewritten atomically.
"""

from __future__ import annotations

import uuid
import zipfile
import xml.etree.ElementTree as ET
from pathlib import Path

from fmu_common.build.zips import write_zip
from fmu_common.files import atomic_write
from fmu_common.units import SI_UNITS
from fmu_common.variables import Causality, Kind, Var

# Order of the top-level elements in an FMI 2.0 model description (schema sequence).
_ORDER = ["CoSimulation", "ModelExchange", "UnitDefinitions", "TypeDefinitions", "LogCategories",
          "DefaultExperiment", "VendorAnnotations", "ModelVariables", "ModelStructure"]


def fixed_guid(model_name: str, version: str) -> str:
    """A GUID that depends only on the model name and version: rebuilding the same version gives the same."""
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"urn:submarine-autopilot:{model_name}:{version}")) + "}"


def unit_definitions(units) -> ET.Element:
    """The <UnitDefinitions> of a model description (FMI 2.0 and 3.0 alike): each unit's SI base exponents and
    its display units, from fmu_common.units.SI_UNITS, in the order given."""
    unit_defs = ET.Element("UnitDefinitions")
    for unit in units:
        base, displays = SI_UNITS[unit]
        el = ET.SubElement(unit_defs, "Unit", name=unit)
        ET.SubElement(el, "BaseUnit", {k: str(v) for k, v in base.items()})
        for name, factor in displays.items():
            ET.SubElement(el, "DisplayUnit", name=name, factor=repr(factor))
    return unit_defs


def patch_model_description(xml_text: str, table: tuple[Var, ...], version: str) -> str:
    """Return the patched XML text (see module docstring)."""
    root = ET.fromstring(xml_text)
    model_name = root.get("modelName")
    root.set("guid", fixed_guid(model_name, version))
    root.set("version", version)
    # pythonfmu stamps the build time; a reproducible build does not.
    root.attrib.pop("generationDateAndTime", None)

    rows = {v.name: v for v in table}
    used_units = []
    variables = root.find("ModelVariables")
    index_of = {}
    for index, sv in enumerate(variables.findall("ScalarVariable"), start=1):
        name = sv.get("name")
        index_of[name] = index
        var = rows.get(name)
        if var is None:
            raise ValueError(f"modelDescription variable {name!r} is not in the FMU's variable table")
        typed = sv.find(var.kind.value)
        if typed is None:
            raise ValueError(f"variable {name!r}: expected a <{var.kind.value}> element")
        if var.kind is Kind.REAL and var.unit:
            if var.unit not in SI_UNITS:
                raise ValueError(f"variable {name!r}: unit {var.unit!r} is not in fmu_common.units.SI_UNITS")
            typed.set("unit", var.unit)
            if var.display:
                if var.display not in SI_UNITS[var.unit][1]:
                    raise ValueError(f"variable {name!r}: {var.display!r} is no display unit of {var.unit!r}")
                typed.set("displayUnit", var.display)
            if var.unit not in used_units:
                used_units.append(var.unit)
        if var.kind in (Kind.REAL, Kind.INTEGER):
            if var.minimum is not None:
                typed.set("min", repr(var.minimum) if var.kind is Kind.REAL else str(int(var.minimum)))
            if var.maximum is not None:
                typed.set("max", repr(var.maximum) if var.kind is Kind.REAL else str(int(var.maximum)))
    missing = set(rows) - set(index_of)
    if missing:
        raise ValueError(f"variables in the table but not registered: {sorted(missing)}")

    for old in root.findall("UnitDefinitions"):
        root.remove(old)
    if used_units:
        root.append(unit_definitions(used_units))

    structure = root.find("ModelStructure")
    if structure is None:
        structure = ET.SubElement(root, "ModelStructure")
    for child in list(structure):
        structure.remove(child)
    outputs = [index_of[v.name] for v in table if v.causality is Causality.OUTPUT]
    if outputs:
        out_el = ET.SubElement(structure, "Outputs")
        init_el = ET.Element("InitialUnknowns")
        for i in sorted(outputs):
            ET.SubElement(out_el, "Unknown", index=str(i))
            ET.SubElement(init_el, "Unknown", index=str(i))
        structure.append(init_el)

    children = list(root)
    for child in children:
        root.remove(child)
    children.sort(key=lambda el: _ORDER.index(el.tag) if el.tag in _ORDER else len(_ORDER))
    root.extend(children)
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def patch_fmu(fmu_path: Path, table: tuple[Var, ...], version: str,
              extra_files: dict[str, bytes] | None = None, omit: tuple[str, ...] = ()) -> None:
    """Rewrite the FMU archive with a patched model description, extra files (archive path -> bytes) added
    or replaced, and the entries named in `omit` left out; reproducibly (fmu_common.build.zips)."""
    fmu_path = Path(fmu_path)
    with zipfile.ZipFile(fmu_path) as src:
        entries = [(info, src.read(info)) for info in src.infolist()]

    files = {}
    for info, data in entries:
        if info.filename == "modelDescription.xml":
            data = patch_model_description(data.decode("utf-8"), table, version).encode("utf-8")
        if info.filename not in omit and not info.is_dir():
            files[info.filename] = data
    files.update(extra_files or {})
    atomic_write(fmu_path, lambda tmp: write_zip(tmp, files))


# --- model descriptions written without pythonfmu (native FMUs) ------------------------------------------

def _start_text(var: Var) -> str:
    """A start value spelled as pythonfmu 0.7 spells it, so both FMUs' descriptions compare equal."""
    if var.kind is Kind.REAL:
        return f"{float(var.start):.16g}"
    if var.kind is Kind.BOOLEAN:
        return str(bool(var.start)).lower()
    return str(int(var.start)) if var.kind is Kind.INTEGER else str(var.start)


def base_model_description(model_name: str, table: tuple[Var, ...], *, description: str, author: str,
                           generation_tool: str, co_simulation: dict[str, str],
                           default_experiment: tuple[float, float, float],
                           source_files: tuple[str, ...] = ()) -> str:
    """The unpatched model description of an FMU that has the variable table `table` (value reference =
    row), in pythonfmu's form; patch_model_description adds units, bounds, structure, GUID and version."""
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": model_name, "guid": "{00000000-0000-0000-0000-000000000000}",
        "generationTool": generation_tool, "variableNamingConvention": "structured",
        "description": description, "author": author})
    cs = ET.SubElement(root, "CoSimulation", dict(co_simulation, modelIdentifier=model_name))
    if source_files:
        files = ET.SubElement(cs, "SourceFiles")
        for name in source_files:
            ET.SubElement(files, "File", name=name)
    categories = ET.SubElement(root, "LogCategories")
    for name, text in (("logStatusWarning", "Log messages with fmi2Warning status."),
                       ("logStatusError", "Log messages with fmi2Error status."),
                       ("logAll", "Log all messages.")):
        ET.SubElement(categories, "Category", name=name, description=text)
    start, stop, step = default_experiment
    ET.SubElement(root, "DefaultExperiment", startTime=str(start), stopTime=str(stop), stepSize=str(step))
    variables = ET.SubElement(root, "ModelVariables")
    for vr, var in enumerate(table):
        sv = ET.SubElement(variables, "ScalarVariable", {
            "name": var.name, "valueReference": str(vr), "description": var.description,
            "causality": var.causality.value, "variability": var.variability.name})
        typed = ET.SubElement(sv, var.kind.value)
        if var.causality is not Causality.OUTPUT:  # pythonfmu writes no start on outputs (initial calculated)
            typed.set("start", _start_text(var))
    ET.SubElement(root, "ModelStructure")
    return ET.tostring(root, encoding="unicode")


# What may differ between two builds of the same interface: identity of the build and how it is implemented.
_IMPLEMENTATION_ROOT = {"guid", "generationTool", "generationDateAndTime"}
_IMPLEMENTATION_CS = {"needsExecutionTool", "canBeInstantiatedOnlyOncePerProcess",
                      "canNotUseMemoryManagementFunctions"}
_IMPLEMENTATION_ELEMENTS = {"LogCategories", "VendorAnnotations"}


def interface_differences(a_xml: str, b_xml: str) -> list[str]:
    """Where two model descriptions declare different interfaces (variables, units, structure, model
    attributes, experiment, capabilities); GUID, generation tool and implementation details are ignored."""
    a, b = ET.fromstring(a_xml), ET.fromstring(b_xml)
    problems = []

    def attrs(el, ignore=frozenset()):
        return {k: v for k, v in el.attrib.items() if k not in ignore}

    if attrs(a, _IMPLEMENTATION_ROOT) != attrs(b, _IMPLEMENTATION_ROOT):
        problems.append(f"model attributes: {attrs(a, _IMPLEMENTATION_ROOT)} != {attrs(b, _IMPLEMENTATION_ROOT)}")
    ca, cb = a.find("CoSimulation"), b.find("CoSimulation")
    if attrs(ca, _IMPLEMENTATION_CS) != attrs(cb, _IMPLEMENTATION_CS):
        problems.append(f"CoSimulation: {attrs(ca, _IMPLEMENTATION_CS)} != {attrs(cb, _IMPLEMENTATION_CS)}")

    def canonical(el):  # an element and its subtree as comparable text (SourceFiles are implementation)
        if el is None:
            return ""
        parts = [el.tag + repr(sorted(el.attrib.items()))]
        parts += [canonical(child) for child in el if child.tag != "SourceFiles"]
        return "(" + " ".join(parts) + ")"

    tags = [el.tag for el in a if el.tag not in _IMPLEMENTATION_ELEMENTS | {"CoSimulation", "ModelVariables"}]
    tags += [el.tag for el in b if el.tag not in _IMPLEMENTATION_ELEMENTS | {"CoSimulation", "ModelVariables"}
             and el.tag not in tags]
    for tag in tags:
        if canonical(a.find(tag)) != canonical(b.find(tag)):
            problems.append(f"<{tag}> differs")
    va = a.find("ModelVariables").findall("ScalarVariable")
    vb = b.find("ModelVariables").findall("ScalarVariable")
    if [v.get("name") for v in va] != [v.get("name") for v in vb]:
        problems.append(f"variables: {[v.get('name') for v in va]} != {[v.get('name') for v in vb]}")
    for x, y in zip(va, vb):
        if canonical(x) != canonical(y):
            problems.append(f"variable {x.get('name')!r}: {canonical(x)} != {canonical(y)}")
    return problems
