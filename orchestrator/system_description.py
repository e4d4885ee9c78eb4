"""System descriptions another master can load: an OSP system structure file (libcosim) and an SSP file.

Both describe the same closed loop as our default connection map (equal names between the plant's
outputs and the controller's inputs and back), the sample period, and a value for every input nothing is
connected to and for every scenario option (start_values): by default the thesis's trimmed run
(scenario.trim_scenario: fmu_common.thesis's trim, no order changes), so another master runs the default
system as it stands. Scenario commands
that change during a run are not part of a system structure; a master delivers them itself (our tests use
libcosim's override manipulator).

In the SSP file the unconnected inputs are parameter bindings, not connectors: fmpy's SSP runner
(fmpy.ssp.simulation) sets every declared input connector before every step, to 0.0 or, when no connection
ends there, to the source of the connection found for the connector before it; left undeclared they keep
their values. libcosim applies the bindings by variable name.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

from fmpy import read_model_description

from fmu_common.build.zips import write_zip
from fmu_common.files import atomic_write
from orchestrator.connections import ConnectionMap, Endpoint, default_map, resolve
from orchestrator.master import option_parameters
from orchestrator.scenario import Scenario, trim_scenario

OSP_NS = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"


def _loop(plant_fmu: Path, controller_fmu: Path, cmap: ConnectionMap):
    variables = {"plant": {v.name: v for v in read_model_description(str(plant_fmu)).modelVariables},
                 "controller": {v.name: v for v in read_model_description(str(controller_fmu)).modelVariables}}
    return variables, resolve(cmap, variables)


def _start(var):
    """The FMU's own start value of `var` as a Python value, or None."""
    if var.start is None:
        return None
    if var.type == "Real":
        return float(var.start)
    if var.type in ("Integer", "Enumeration"):
        return int(var.start)
    if var.type == "Boolean":
        return str(var.start).lower() in ("true", "1")
    return str(var.start)


def start_values(variables: dict, connections, cmap: ConnectionMap,
                 scenario: Scenario | None = None) -> dict[Endpoint, object]:
    """A value for every input no connection ends at and for every scenario option the map sends to a
    parameter: the scenario's (default: trim_scenario()) where the map has one, else the FMU's start."""
    scenario = scenario or trim_scenario()
    connected = {to for _, to in connections}
    values: dict[Endpoint, object] = {}
    for role, table in variables.items():
        for name, v in table.items():
            ep = Endpoint(role, name)
            if v.causality == "input" and ep not in connected and _start(v) is not None:
                values[ep] = _start(v)
    values.update(option_parameters(scenario, cmap, variables))
    for key, value in scenario.initial.items():
        ep = cmap.commands.get(key)
        if ep is not None and ep not in connected and ep.name in variables[ep.role]:   # OPTIONAL_COMMANDS
            values[ep] = value
    return values


def _typed_value(var, value) -> tuple[str, str]:
    if var.type == "Real":
        return "Real", repr(float(value))
    if var.type == "Integer":
        return "Integer", str(int(value))
    if var.type == "Boolean":
        return "Boolean", "true" if value else "false"
    return "String", str(value)


def osp_system_structure(plant_fmu: Path, controller_fmu: Path, sample_period: float,
                         initial_values: dict[Endpoint, object] | None = None,
                         cmap: ConnectionMap | None = None, relative_to: Path | None = None) -> str:
    """OspSystemStructure.xml text; FMU paths relative to `relative_to` (the file's folder) if given.

    Initial values: start_values() of the trimmed run, replaced by `initial_values` where given."""
    cmap = cmap or default_map()
    variables, connections = _loop(plant_fmu, controller_fmu, cmap)
    initial_values = {**start_values(variables, connections, cmap, trim_scenario(sample_period)),
                      **(initial_values or {})}
    ET.register_namespace("", OSP_NS)
    root = ET.Element(f"{{{OSP_NS}}}OspSystemStructure", version="0.1")
    ET.SubElement(root, f"{{{OSP_NS}}}StartTime").text = "0.0"
    ET.SubElement(root, f"{{{OSP_NS}}}BaseStepSize").text = repr(float(sample_period))
    ET.SubElement(root, f"{{{OSP_NS}}}Algorithm").text = "fixedStep"
    sims = ET.SubElement(root, f"{{{OSP_NS}}}Simulators")
    for role, fmu in (("plant", plant_fmu), ("controller", controller_fmu)):
        source = os.path.relpath(fmu, relative_to) if relative_to else str(fmu)
        sim = ET.SubElement(sims, f"{{{OSP_NS}}}Simulator", name=role, source=source,
                            stepSize=repr(float(sample_period)))
        values = [(ep, v) for ep, v in initial_values.items() if ep.role == role]
        if values:
            iv = ET.SubElement(sim, f"{{{OSP_NS}}}InitialValues")
            for ep, value in values:
                kind, text = _typed_value(variables[role][ep.name], value)
                el = ET.SubElement(iv, f"{{{OSP_NS}}}InitialValue", variable=ep.name)
                ET.SubElement(el, f"{{{OSP_NS}}}{kind}", value=text)
    conns = ET.SubElement(root, f"{{{OSP_NS}}}Connections")
    for frm, to in connections:
        vc = ET.SubElement(conns, f"{{{OSP_NS}}}VariableConnection")
        ET.SubElement(vc, f"{{{OSP_NS}}}Variable", simulator=frm.role, name=frm.name)
        ET.SubElement(vc, f"{{{OSP_NS}}}Variable", simulator=to.role, name=to.name)
    ET.indent(root)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP_SSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"


def ssp_archive(plant_fmu: Path, controller_fmu: Path, sample_period: float, out: Path,
                cmap: ConnectionMap | None = None, values: dict[Endpoint, object] | None = None) -> Path:
    """An SSP 1.0 archive (SystemStructure.ssd + both FMUs under resources/), written atomically.

    Parameter bindings: start_values() of the trimmed run, replaced by `values` where given."""
    cmap = cmap or default_map()
    variables, connections = _loop(plant_fmu, controller_fmu, cmap)
    values = {**start_values(variables, connections, cmap, trim_scenario(sample_period)), **(values or {})}
    connected = {ep for link in connections for ep in link}
    ET.register_namespace("ssd", SSD_NS)
    ET.register_namespace("ssc", SSC_NS)
    ET.register_namespace("ssv", SSV_NS)
    ET.register_namespace("osp", OSP_SSP_NS)
    root = ET.Element(f"{{{SSD_NS}}}SystemStructureDescription", version="1.0", name="submarine-autopilot")
    system = ET.SubElement(root, f"{{{SSD_NS}}}System", name="closed-loop")
    elements = ET.SubElement(system, f"{{{SSD_NS}}}Elements")
    for role, fmu in (("plant", plant_fmu), ("controller", controller_fmu)):
        comp = ET.SubElement(elements, f"{{{SSD_NS}}}Component", name=role,
                             type="application/x-fmu-sharedlibrary", source=f"resources/{Path(fmu).name}")
        conns = ET.SubElement(comp, f"{{{SSD_NS}}}Connectors")
        for name, v in variables[role].items():
            # an unconnected input is bound below, not declared (fmpy would overwrite it; module docstring)
            if v.causality == "output" or Endpoint(role, name) in connected:
                c = ET.SubElement(conns, f"{{{SSD_NS}}}Connector", name=name, kind=v.causality)
                ET.SubElement(c, f"{{{SSC_NS}}}{v.type}")
        bound = [(ep, value) for ep, value in values.items() if ep.role == role]
        if bound:
            binding = ET.SubElement(ET.SubElement(comp, f"{{{SSD_NS}}}ParameterBindings"),
                                    f"{{{SSD_NS}}}ParameterBinding")
            pset = ET.SubElement(ET.SubElement(binding, f"{{{SSD_NS}}}ParameterValues"),
                                 f"{{{SSV_NS}}}ParameterSet", version="1.0", name="trim")
            params = ET.SubElement(pset, f"{{{SSV_NS}}}Parameters")
            for ep, value in bound:
                kind, text = _typed_value(variables[role][ep.name], value)
                p = ET.SubElement(params, f"{{{SSV_NS}}}Parameter", name=ep.name)
                ET.SubElement(p, f"{{{SSV_NS}}}{kind}", value=text)
    links = ET.SubElement(system, f"{{{SSD_NS}}}Connections")
    for frm, to in connections:
        ET.SubElement(links, f"{{{SSD_NS}}}Connection", startElement=frm.role, startConnector=frm.name,
                      endElement=to.role, endConnector=to.name)
    # libcosim reads the co-simulation algorithm from an OSP annotation of the default experiment
    de = ET.SubElement(root, f"{{{SSD_NS}}}DefaultExperiment", startTime="0.0")
    annotations = ET.SubElement(de, f"{{{SSD_NS}}}Annotations")
    annotation = ET.SubElement(annotations, f"{{{SSC_NS}}}Annotation", type="com.opensimulationplatform")
    algorithm = ET.SubElement(annotation, f"{{{OSP_SSP_NS}}}Algorithm")
    ET.SubElement(algorithm, f"{{{OSP_SSP_NS}}}FixedStepAlgorithm", baseStepSize=repr(float(sample_period)))
    ET.indent(root)
    ssd = '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"

    files = {"SystemStructure.ssd": ssd.encode("utf-8"),
             **{f"resources/{Path(fmu).name}": Path(fmu).read_bytes() for fmu in (plant_fmu, controller_fmu)}}
    return atomic_write(Path(out), lambda tmp: write_zip(tmp, files))   # no mtimes: reproducible bytes


def write_osp(plant_fmu: Path, controller_fmu: Path, sample_period: float, out_dir: Path,
              initial_values: dict[Endpoint, object] | None = None, cmap: ConnectionMap | None = None) -> Path:
    """out_dir/OspSystemStructure.xml, written atomically, FMU paths relative to out_dir."""
    out_dir = Path(out_dir)
    text = osp_system_structure(Path(plant_fmu).resolve(), Path(controller_fmu).resolve(), sample_period,
                                initial_values, cmap, relative_to=out_dir.resolve())
    return atomic_write(out_dir / "OspSystemStructure.xml", text)
