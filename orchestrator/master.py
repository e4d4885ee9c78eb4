"""The co-simulation master: two FMI 2.0 co-simulation FMUs stepped at the controller sample period.

Communication points are t_n = n * h (never t += h). Per step, with the connection map's pairs:

- Gauss-Seidel (default), controller first: the controller gets the plant's outputs at t_n and steps
  [t_n, t_n + h]; its new outputs (the orders computed from the sample at t_n) go to the plant, which then
  steps the same interval. The orders act from the sampling instant: a computation much shorter than the
  sample period, as the thesis assumes (about 24 ms of 8080 time against a sample period of 0.5 s).
- Jacobi: both FMUs get each other's outputs at t_n and step in parallel; the plant sees the orders
  computed from the previous sample (one sample of delay). libcosim steps this way, so it is the mode to
  compare against other masters.

Scenario commands are delivered at the first communication point at or after their time.
"""

from __future__ import annotations

import time as wallclock
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

import numpy as np

from fmu_common.errors import InputError
from orchestrator.connections import ConnectionMap, Endpoint, default_map, resolve
from orchestrator.fmu_instance import FmuInstance
from orchestrator.scenario import Scenario


class Ordering(Enum):
    GAUSS_SEIDEL = "gauss-seidel"
    JACOBI = "jacobi"

    @classmethod
    def parse(cls, text: str | "Ordering") -> "Ordering":
        if isinstance(text, Ordering):
            return text
        for o in cls:
            if o.value == text:
                return o
        raise InputError(f"ordering {text!r}: use one of {', '.join(o.value for o in cls)}")


@dataclass
class Result:
    """Named signals on the communication grid: time (s) and 'role.variable' arrays, with units."""

    time: np.ndarray
    signals: dict[str, np.ndarray]
    units: dict[str, str]
    scenario: Scenario
    ordering: Ordering
    wall_time: float = 0.0
    fmu_time: dict[str, float] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]


class _Side:
    """One FMU in the loop, with the value references it reads each step grouped by type."""

    def __init__(self, role: str, instance: FmuInstance):
        self.role = role
        self.fmu = instance
        self.recorded = [v for v in instance.description.modelVariables
                         if v.causality == "output" and v.type in ("Real", "Integer", "Boolean")]
        self.real_vrs = [v.valueReference for v in self.recorded if v.type == "Real"]
        self.int_vrs = [v.valueReference for v in self.recorded if v.type == "Integer"]
        self.bool_vrs = [v.valueReference for v in self.recorded if v.type == "Boolean"]
        self.names = ([v.name for v in self.recorded if v.type == "Real"]
                      + [v.name for v in self.recorded if v.type == "Integer"]
                      + [v.name for v in self.recorded if v.type == "Boolean"])
        self.busy = 0.0

    def read(self) -> list:
        f = self.fmu._fmu
        values = list(f.getReal(self.real_vrs)) if self.real_vrs else []
        if self.int_vrs:
            values += list(f.getInteger(self.int_vrs))
        if self.bool_vrs:
            values += [float(b) for b in f.getBoolean(self.bool_vrs)]
        return values


def run(scenario: Scenario, plant_fmu: str | Path, controller_fmu: str | Path,
        cmap: ConnectionMap | None = None, ordering: Ordering | str = Ordering.GAUSS_SEIDEL) -> Result:
    """Run `scenario` with the two FMUs; FmuCallError names the FMU, the call and the time on failure."""
    ordering = Ordering.parse(ordering)
    cmap = cmap or default_map()
    h = scenario.sample_period
    n_steps = int(round(scenario.duration / h))
    if abs(n_steps * h - scenario.duration) > 1e-9 * scenario.duration:
        raise InputError(f"scenario {scenario.name}: duration {scenario.duration} s is not a whole number "
                         f"of sample periods ({h} s)")
    start_wall = wallclock.perf_counter()
    with FmuInstance(plant_fmu, "plant") as plant, FmuInstance(controller_fmu, "controller") as ctrl:
        fmus = {"plant": plant, "controller": ctrl}
        connections = resolve(cmap, {role: f.variables for role, f in fmus.items()})
        sides = {"plant": _Side("plant", plant), "controller": _Side("controller", ctrl)}

        # parameters: scenario options, then the scenario's own FMU parameter tables
        parameters = {"plant": {}, "controller": {}}
        options = {"error_limiter": scenario.error_limiter, "plane_limits": scenario.plane_limits,
                   "initial_depth": scenario.initial_depth, "initial_speed": scenario.initial_speed}
        for key, ep in cmap.options.items():
            if ep is not None:
                parameters[ep.role][ep.name] = options[key]
        parameters["plant"].update(scenario.plant_parameters)
        parameters["controller"].update(scenario.controller_parameters)

        deliveries = _command_schedule(scenario, cmap, h, n_steps)
        for (role, name), value in deliveries.pop(0, {}).items():
            fmus[role].set(name, value)
        for role, f in fmus.items():
            f.initialize(0.0, scenario.duration, parameters[role])

        # connections grouped for one get/set per type and direction
        links = _links(connections, fmus)
        columns = [f"{role}.{n}" for role in ("plant", "controller") for n in sides[role].names]
        data = np.empty((n_steps + 1, len(columns)))
        data[0] = sides["plant"].read() + sides["controller"].read()
        times = np.arange(n_steps + 1) * h
        for n in range(n_steps):
            t = n * h
            for (role, name), value in deliveries.get(n, {}).items():
                fmus[role].set(name, value)
            if ordering is Ordering.GAUSS_SEIDEL:
                _transfer(links, "plant", "controller")
                _step(sides["controller"], t, h)
                _transfer(links, "controller", "plant")
                _step(sides["plant"], t, h)
            else:
                _transfer(links, "plant", "controller")
                _transfer(links, "controller", "plant")
                _step(sides["controller"], t, h)
                _step(sides["plant"], t, h)
            data[n + 1] = sides["plant"].read() + sides["controller"].read()
        units = {}
        for role, side in sides.items():
            for v in side.recorded:
                units[f"{role}.{v.name}"] = v.unit or ("1" if v.type != "Real" else "")
        fmu_time = {role: side.busy for role, side in sides.items()}
    return Result(times, {c: data[:, i] for i, c in enumerate(columns)}, units, scenario, ordering,
                  wallclock.perf_counter() - start_wall, fmu_time)


def _step(side: _Side, t: float, h: float) -> None:
    start = wallclock.perf_counter()
    side.fmu.do_step(t, h)
    side.busy += wallclock.perf_counter() - start


def _command_schedule(scenario: Scenario, cmap: ConnectionMap, h: float, n_steps: int):
    """{step index: {(role, variable): value}}: each change at the first communication point >= its time."""
    schedule: dict[int, dict] = {0: {}}
    for key, value in scenario.initial.items():
        ep = cmap.commands.get(key)
        if ep is not None:
            schedule[0][(ep.role, ep.name)] = value
    for change in scenario.changes:
        n = min(n_steps, int(np.ceil(change.time / h - 1e-9)))
        for key, value in change.values.items():
            ep = cmap.commands.get(key)
            if ep is not None:
                schedule.setdefault(n, {})[(ep.role, ep.name)] = value
    return schedule


def _links(connections: tuple[tuple[Endpoint, Endpoint], ...], fmus: dict[str, FmuInstance]):
    """{(from role, to role): {type: ([from vrs], [to vrs])}}"""
    links: dict[tuple[str, str], dict[str, tuple[list, list]]] = {}
    for frm, to in connections:
        kind = fmus[frm.role].variables[frm.name].type
        group = links.setdefault((frm.role, to.role), {}).setdefault(kind, ([], []))
        group[0].append(fmus[frm.role].vr(frm.name))
        group[1].append(fmus[to.role].vr(to.name))
    return {"fmus": fmus, "groups": links}


def _transfer(links, src: str, dst: str) -> None:
    groups = links["groups"].get((src, dst))
    if not groups:
        return
    a, b = links["fmus"][src], links["fmus"][dst]
    for kind, (from_vrs, to_vrs) in groups.items():
        if kind == "Real":
            values = a._call("getReal", lambda: a._fmu.getReal(from_vrs))
            b._call("setReal", lambda: b._fmu.setReal(to_vrs, values))
        elif kind == "Integer":
            values = a._call("getInteger", lambda: a._fmu.getInteger(from_vrs))
            b._call("setInteger", lambda: b._fmu.setInteger(to_vrs, values))
        elif kind == "Boolean":
            values = a._call("getBoolean", lambda: a._fmu.getBoolean(from_vrs))
            b._call("setBoolean", lambda: b._fmu.setBoolean(to_vrs, values))
