"""Run a scenario with libcosim (libcosimpy) from our OSP system structure: the outside master we compare with.

libcosim steps its FMUs in Jacobi fashion (fixed-step algorithm), so compare it with our Jacobi mode. The
loop is loaded from OspSystemStructure.xml (written by orchestrator.system_description); the scenario's
options go in as initial values, and its command changes are delivered with libcosim's override
manipulator at the same communication points our master uses.
"""

from __future__ import annotations

import shutil
import tempfile
import time as wallclock
from pathlib import Path

import numpy as np
from fmpy import read_model_description

from fmu_common.errors import ProjectError
from orchestrator.connections import ConnectionMap, Endpoint, default_map
from orchestrator.master import command_schedule, drop_absent_optional_commands
from orchestrator.scenario import Scenario
from orchestrator.system_description import write_osp


class LibcosimError(ProjectError):
    """libcosim refused the system or a call."""


def _name(v) -> str:
    return v.decode() if isinstance(v, bytes) else v


def run_libcosim(scenario: Scenario, plant_fmu: Path, controller_fmu: Path, record: dict[str, list[str]],
                 cmap: ConnectionMap | None = None, read_every_step: bool = True):
    """Run with libcosim; returns (time (s), {"role.name": array}, wall seconds).

    `record` = {role: [output names]} read after every step (read_every_step) or only at the end.
    """
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    cmap = cmap or default_map()
    h = scenario.sample_period
    n_steps = int(round(scenario.duration / h))
    schedule = command_schedule(scenario, cmap, h, n_steps)
    variables = {role: {v.name: v for v in read_model_description(str(path)).modelVariables}
                 for role, path in (("plant", plant_fmu), ("controller", controller_fmu))}
    drop_absent_optional_commands(schedule, scenario, cmap, variables,
                                  {"plant": Path(plant_fmu).name, "controller": Path(controller_fmu).name})
    options = scenario.options()
    initial: dict[Endpoint, object] = {cmap.options[k]: v for k, v in options.items() if cmap.options[k]}
    initial.update({Endpoint(role, name): v for (role, name), v in schedule.pop(0).items()})
    initial.update({Endpoint("plant", k): v for k, v in scenario.plant_parameters.items()})
    initial.update({Endpoint("controller", k): v for k, v in scenario.controller_parameters.items()})

    work = Path(tempfile.mkdtemp(prefix="libcosim-"))
    try:
        plant = Path(shutil.copy(plant_fmu, work))
        ctrl = Path(shutil.copy(controller_fmu, work))
        write_osp(plant, ctrl, h, work, initial, cmap)
        start = wallclock.perf_counter()
        ex = CosimExecution.from_osp_config_file(str(work))
        if ex is None or ex.num_slaves() != 2:
            raise LibcosimError(f"libcosim could not load {work / 'OspSystemStructure.xml'}")
        index = {"plant": ex.slave_index_from_instance_name("plant"),
                 "controller": ex.slave_index_from_instance_name("controller")}
        refs = {role: {_name(v.name): v for v in ex.slave_variables(i)} for role, i in index.items()}
        observer = CosimObserver.create_last_value()
        ex.add_observer(observer)
        override = CosimManipulator.create_override()
        ex.add_manipulator(override)

        def deliver(values: dict):
            for (role, name), value in values.items():
                v = refs[role][name]
                i = index[role]
                if v.type == CosimVariableType.REAL.value or v.type == CosimVariableType.REAL:
                    override.slave_real_values(i, [v.reference], [float(value)])
                else:
                    override.slave_integer_values(i, [v.reference], [int(value)])

        columns = [(role, name) for role, names in record.items() for name in names]
        data = np.full((n_steps + 1, len(columns)), np.nan)
        n = 0
        while n < n_steps:
            if n in schedule:
                deliver(schedule[n])
            if read_every_step:
                upto = n + 1
            else:
                later = [k for k in schedule if k > n]
                upto = min(later) if later else n_steps
            if not ex.step(upto - n):  # an FMU refused: its message is in libcosim's log (stderr)
                raise LibcosimError(f"libcosim: a step from t = {n * h:g} s failed (the FMU's message is "
                                    f"above)")
            n = upto
            if read_every_step or n == n_steps:
                for j, (role, name) in enumerate(columns):
                    data[n, j] = observer.last_real_values(index[role], [refs[role][name].reference])[0]
        wall = wallclock.perf_counter() - start
        del ex
    finally:
        shutil.rmtree(work, ignore_errors=True)
    signals = {f"{role}.{name}": data[:, j] for j, (role, name) in enumerate(columns)}
    return np.arange(n_steps + 1) * h, signals, wall
