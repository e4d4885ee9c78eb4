"""The closed loop as one container FMU, made by fmu-manipulation-toolbox: a second outside master.

The container embeds the plant and the controller and links them as the connection map says. Its inputs
take the scenario's commands (ordered depth, ..., command speed, rudder order), each named as the embedded
input it feeds; its outputs are every plant output. It steps both FMUs at the sample period (the
container's default schedule is parallel, i.e. Jacobi). `fmpy simulate` runs it like any FMU.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from fmpy import read_model_description

from fmu_common.errors import ProjectError
from fmu_common.files import atomic_write
from orchestrator.connections import ConnectionMap, default_map, resolve


class ContainerError(ProjectError):
    """fmu-manipulation-toolbox could not build the container."""


def make_container(plant_fmu: Path, controller_fmu: Path, out: Path, sample_period: float,
                   cmap: ConnectionMap | None = None, start_values: dict[tuple[str, str], object] | None = None
                   ) -> Path:
    """Build out (a .fmu). Container inputs carry the names of the embedded inputs they feed."""
    from fmu_manipulation_toolbox.assembly import AssemblyNode

    cmap = cmap or default_map()
    plant_fmu, controller_fmu, out = Path(plant_fmu), Path(controller_fmu), Path(out)
    variables = {"plant": {v.name: v for v in read_model_description(str(plant_fmu)).modelVariables},
                 "controller": {v.name: v for v in read_model_description(str(controller_fmu)).modelVariables}}
    connections = resolve(cmap, variables)
    with tempfile.TemporaryDirectory(prefix="container-") as tmp:
        work = Path(tmp)
        names = {"plant": "plant.fmu", "controller": "controller.fmu"}
        shutil.copy(plant_fmu, work / names["plant"])
        shutil.copy(controller_fmu, work / names["controller"])
        node = AssemblyNode(out.name, step_size=sample_period, auto_link=False, auto_input=False,
                            auto_output=False)
        node.add_fmu(names["controller"])
        node.add_fmu(names["plant"])
        for frm, to in connections:
            node.add_link(names[frm.role], frm.name, names[to.role], to.name)
        for ep in cmap.commands.values():
            if ep is not None and ep.name in variables[ep.role]:   # an FMU without an OPTIONAL_COMMANDS input
                node.add_input(ep.name, names[ep.role], ep.name)
        for name, v in variables["plant"].items():
            if v.causality == "output":
                node.add_output(names["plant"], name, name)
        for (role, name), value in (start_values or {}).items():
            text = ("1" if value else "0") if isinstance(value, bool) else str(value)
            node.add_start_value(names[role], name, text)
        try:
            node.make_fmu(work)
        except Exception as exc:  # the toolbox raises its own and built-in exceptions alike
            raise ContainerError(f"fmu-manipulation-toolbox: {type(exc).__name__}: {exc}") from None
        built = work / out.name
        if not built.is_file():
            raise ContainerError(f"fmu-manipulation-toolbox wrote no {out.name}")
        atomic_write(out, lambda tmp: shutil.copyfile(built, tmp))  # /tmp may be another file system
    return out
