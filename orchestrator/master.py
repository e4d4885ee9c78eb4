"""The co-simulation master: two FMI 2.0 co-simulation FMUs stepped at the controller sample period.

Communication points are t_n = n * h (never t += h). Per step, with the connection map's pairs:

- Gauss-Seidel (default), controller first: the controller gets the plant's outputs at t_n and steps
  [t_n, t_n + h]; its new outputs (the orders computed from the sample at t_n) go to the plant, which then
  steps the same interval. The orders act from the sampling instant: a computation much shorter than the
  sample period, as the thesis assumes (about 24 ms of 8080 time against a sample period of 0.5 s).
- Jacobi: both FMUs get each other's outputs at t_n and step in parallel; the plant sees the orders
  computed from the previous sample (one sample of delay). libcosim steps this way, so it is the mode to
  compare against other masters.

Scenario commands are delivered at the first communication point at or after their time; the map's held
inputs ([hold]) at t = 0. Before anything steps, the map is checked against both model descriptions
(connections.resolve), every input must be connected, commanded or held (connections.check_inputs), and
the signal roles the report reads are found (connections.resolve_signals); Result.roles keeps them.

Stepper is that loop one step at a time: the trainer (orchestrator/trainer/session.py) paces one against the
wall clock. run_instances drives one to the end, through the same loop in C (orchestrator/coupling.py: the
same calls in the same order, segment by segment between the command deliveries) where it loads, else
through Stepper.step; both give the same bits, and Result.loop says which ran.
"""

from __future__ import annotations

import ctypes
import time as wallclock
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

import numpy as np

from fmu_common.errors import InputError, ProjectError

from orchestrator import coupling
from orchestrator.connections import (OPTIONAL_COMMANDS, OPTIONAL_OPTIONS, SIGNAL_ROLES, ConnectionMap, Endpoint, check_inputs,
                                      default_map, option_targets, resolve, resolve_signals, units_of)
from orchestrator.fmu_instance import FmuInstance
from orchestrator.scenario import OPTION_KEYS, Scenario, ScenarioError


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
    """Named signals on the communication grid: time (s) and 'role.variable' arrays, with units (as the
    FMUs declare them, as the map states them, or as a signal role implies), and which signal plays which
    role (connections.SIGNAL_ROLES: {"depth": "plant.z", ...}; a role the FMUs do not provide is absent)."""

    time: np.ndarray
    signals: dict[str, np.ndarray]
    units: dict[str, str]
    scenario: Scenario
    ordering: Ordering
    roles: dict[str, str]
    cmap: ConnectionMap
    wall_time: float = 0.0      # s, the whole run: loading, initialising, stepping
    loop_time: float = 0.0      # s, the stepping loop alone
    fmu_time: dict[str, float] = field(default_factory=dict)  # s inside each FMU's doStep
    io_time: float = 0.0        # s inside both FMUs' get/set in the loop and the copies between them
    loop: str = "python"        # which loop stepped: "c" (orchestrator/coupling.py) or "python" (Stepper.step)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]


_KINDS = ("Real", "Integer", "Boolean")


class _Outputs:
    """Both FMUs' output buffers in one block of memory, so that recording a step is one copy of the block
    (`view`, bytes), whatever the number of FMI types; each buffer at an 8-byte boundary."""

    _MOST_BUFFERS = 11   # per FMU: one per FMI type (FMI 3.0 has 11 numeric and Boolean ones)

    def __init__(self, instances: list[FmuInstance]):
        outputs = sum(1 for f in instances for v in f.description.modelVariables if v.causality == "output")
        # 8 bytes per value at most, and less than 8 of padding per buffer
        self.block = ctypes.create_string_buffer(8 * (outputs + self._MOST_BUFFERS * len(instances)))
        self.used = 0

    def allocate(self, ctype: type, names: list[str]) -> ctypes.Array:
        size = ctypes.sizeof(ctype) * len(names)
        if self.used + size > len(self.block):
            raise ProjectError(f"the master's output block ({len(self.block)} bytes) is too small")
        array = (ctype * len(names)).from_address(ctypes.addressof(self.block) + self.used)
        array.block = self.block   # the memory lives as long as any buffer in it (from_buffer: 50x slower)
        self.used += -(-size // 8) * 8
        return array

    def view(self) -> np.ndarray:
        """The used part of the block as bytes (numpy, no copy)."""
        return np.frombuffer(self.block, np.uint8, self.used)

    def column(self, records: np.ndarray, buf: ctypes.Array, index: int) -> np.ndarray:
        """Element `index` of output buffer `buf` in every recorded row of `records` (rows of view()),
        as float64."""
        dtype = np.dtype(type(buf)._type_)
        offset = ctypes.addressof(buf) - ctypes.addressof(self.block) + index * dtype.itemsize
        return np.ndarray((len(records),), dtype, records, offset, (records.strides[0],)).astype(np.float64)


class _Side:
    """One FMU in the loop: its recorded outputs and connected inputs, each moved by one Transfer
    (FmuInstance.transfer: one C call per FMI type into ctypes buffers made once), so a step makes no Python
    list or dict. The outputs that feed the other FMU come first in their buffer, in the order of the
    connections, so that the other FMU's set of those inputs reads them where they were read (no copy);
    inputs that do not line up so (another type, an output feeding two inputs) are copied element by
    element. Either way the values passed on are the ones recorded. Driven by the connection list alone:
    a new variable or connection needs nothing here."""

    def __init__(self, role: str, instance: FmuInstance, outputs: "_Outputs", feeding: list[str]):
        """feeding: this FMU's outputs connected to the other's inputs, in the connections' order."""
        self.role = role
        self.fmu = instance
        self.recorded = [v for k in _KINDS for v in instance.description.modelVariables
                         if v.causality == "output" and v.type == k]
        self.names = [v.name for v in self.recorded]
        first = list(dict.fromkeys(n for n in feeding if n in self.names))
        order = first + [n for n in self.names if n not in first]
        self.outputs = instance.transfer(order, "Get", outputs.allocate)
        slot = dict(zip(order, self.outputs.slots))
        self.slots = [slot[n] for n in self.names]   # (buffer, index) of each recorded output
        self._inputs = None
        self._copies: tuple = ()
        self.busy = 0.0   # s inside doStep

    def slot(self, name: str) -> tuple:
        return self.slots[self.names.index(name)]

    @property
    def inputs(self):
        """The Transfer that sets the connected inputs (None without any)."""
        return self._inputs

    @property
    def copies(self) -> tuple:
        """(to buffer, index, from buffer, index) of each input copied element by element before its set."""
        return self._copies

    def connect_inputs(self, links: list[tuple["_Side", str, str]]) -> None:
        """links: (source side, source output name, this FMU's input name)."""
        if not links:
            return
        source = {in_name: side.slot(out_name) for side, out_name, in_name in links}
        shared = set()

        def allocate(ctype: type, names: list[str]) -> ctypes.Array:
            """The source's output buffer itself where these inputs' values lie at its start, in order."""
            buf = source[names[0]][0]
            if type(buf)._type_ is ctype and [source[n] for n in names] == [(buf, i) for i in range(len(names))]:
                array = buf if len(buf) == len(names) else (ctype * len(names)).from_buffer(buf)
                shared.add(id(array))
                return array
            return (ctype * len(names))()

        names = [in_name for _, _, in_name in links]
        self._inputs = self.fmu.transfer(names, "Set", allocate)
        self._copies = tuple((to, j, *source[name]) for name, (to, j) in zip(names, self._inputs.slots)
                             if id(to) not in shared)

    def write_inputs(self) -> None:
        """The connected inputs from the sources' last read."""
        if self._inputs is not None:
            for to, j, frm, i in self._copies:
                to[j] = frm[i]
            self._inputs()


class Stopped(ProjectError):
    """`should_stop` asked the run to stop; `time` (s) is the communication point it stopped at."""

    def __init__(self, scenario: Scenario, time: float):
        super().__init__(f"{scenario.name}: stopped at t = {time:.10g} s of {scenario.duration:.10g} s")
        self.scenario, self.time = scenario, time


def run(scenario: Scenario, plant_fmu: str | Path, controller_fmu: str | Path,
        cmap: ConnectionMap | None = None, ordering: Ordering | str = Ordering.GAUSS_SEIDEL,
        should_stop=None, progress=None, loop: str = "auto") -> Result:
    """Run `scenario` with the two FMUs; FmuCallError names the FMU, the call and the time on failure.

    `should_stop()` (e.g. a signal flag) is asked between steps (the C loop's segments: within
    coupling.SEGMENT_BUDGET of wall time); when true the FMUs are terminated and freed and Stopped is
    raised (a signal handler must not raise: it would fire inside an FMU's Python). `progress(t)`
    (orchestrator.progress.Progress.update) is told the simulated time after each step (segment). `loop`:
    "auto" the C loop where it loads (unless $ORCHESTRATOR_LOOP=python), "c" or "python" (coupling.choose);
    both give the same bits."""
    ordering = Ordering.parse(ordering)
    cmap = cmap or default_map()
    h = scenario.sample_period
    n_steps = int(round(scenario.duration / h))
    if abs(n_steps * h - scenario.duration) > 1e-9 * scenario.duration:
        raise InputError(f"scenario {scenario.name}: duration {scenario.duration} s is not a whole number "
                         f"of sample periods ({h} s)")
    start_wall = wallclock.perf_counter()
    with FmuInstance(plant_fmu, "plant") as plant, FmuInstance(controller_fmu, "controller") as ctrl:
        return run_instances(scenario, plant, ctrl, cmap, ordering, should_stop, start_wall, progress, loop)


def run_instances(scenario: Scenario, plant: FmuInstance, ctrl: FmuInstance,
                  cmap: ConnectionMap | None = None, ordering: Ordering | str = Ordering.GAUSS_SEIDEL,
                  should_stop=None, start_wall: float | None = None, progress=None, loop: str = "auto") -> Result:
    """run() with two instantiated FMUs, fresh or reset (FmuInstance.reset), which stay open: a sweep
    worker reuses them for many runs. Errors, `should_stop`, `progress` and `loop` as in run()."""
    start_wall = wallclock.perf_counter() if start_wall is None else start_wall
    coupling.choose(loop)   # a bad `loop` refused before the FMUs initialise
    stepper = Stepper(scenario, plant, ctrl, cmap, ordering)
    h = scenario.sample_period
    n_steps = int(round(scenario.duration / h))
    deliveries = stepper.schedule
    # every output of both FMUs is in one block: a step's record is one copy of it
    view = stepper.outputs.view()
    records = np.empty((n_steps + 1, len(view)), np.uint8)
    records[0] = view
    times = np.arange(n_steps + 1) * h
    step, deliver = stepper.step, stepper.deliver
    segments = coupling.loop_for(stepper, records, loop)
    loop = "python" if segments is None else "c"
    loop_start = wallclock.perf_counter()
    if segments is not None:   # the same steps in segments: deliveries, should_stop and progress between them
        ends = sorted(n for n in deliveries if 0 < n < n_steps) + [n_steps]
        n = 0
        while n < n_steps:
            if should_stop is not None and should_stop():
                raise Stopped(scenario, n * h)
            commands = deliveries.get(n)
            if commands:
                deliver(commands)
            n = segments.run(n, next(end for end in ends if end > n))
            if progress is not None:
                progress(n * h)
    else:
        for n in range(n_steps):
            if should_stop is not None and should_stop():
                raise Stopped(scenario, n * h)
            commands = deliveries.get(n)
            if commands:
                deliver(commands)
            step()
            records[n + 1] = view
            if progress is not None:
                progress((n + 1) * h)
    loop_time = wallclock.perf_counter() - loop_start
    signals = {column: stepper.outputs.column(records, buf, i)
               for column, (buf, i) in zip(stepper.columns, stepper.slots)}
    return Result(times, signals, stepper.units(), scenario,
                  stepper.ordering, {role: str(ep) for role, ep in stepper.roles.items()}, stepper.cmap,
                  wallclock.perf_counter() - start_wall, loop_time, stepper.fmu_time(), stepper.io_time, loop)


class Stepper:
    """The master's stepping loop, one communication step at a time (run_instances and the trainer use it).

    Made with two instantiated FMUs (fresh or reset): checks the map, sets the parameters and the commands
    of t = 0, initialises both. Then step() advances [t_n, t_n + h]; row() is the latest recorded outputs
    ('role.variable' in `columns` order); deliver() sets commands as command_schedule gives them ({(role,
    variable): SI value}; `schedule` holds the scenario's from step 1 on) and command() one by scenario key
    (ordered_depth, rudder, ...), both before the next step; override() replaces connected plant inputs by
    fixed values (the trainer's manual planes: the controller still steps, its orders are not passed on)."""

    def __init__(self, scenario: Scenario, plant: FmuInstance, ctrl: FmuInstance,
                 cmap: ConnectionMap | None = None, ordering: Ordering | str = Ordering.GAUSS_SEIDEL):
        self.scenario = scenario
        self.ordering = Ordering.parse(ordering)
        self.cmap = cmap = cmap or default_map()
        self.h = h = scenario.sample_period
        self.n = 0   # communication points stepped: t = n * h
        self.fmus = fmus = {"plant": plant, "controller": ctrl}
        self.variables = variables = {role: f.variables for role, f in fmus.items()}
        switches = scenario.switches()
        connections = resolve(cmap, variables, switches=switches)
        # the scenario's [plant]/[controller] tables may set an input by name before initialisation
        preset = {Endpoint(role, name) for role, table in (("plant", scenario.plant_parameters),
                                                           ("controller", scenario.controller_parameters))
                  for name in table}
        for ep in sorted(preset, key=str):
            if ep.name not in variables[ep.role]:
                raise InputError(f"scenario {scenario.source or scenario.name}: [{ep.role}] {ep.name}: the "
                                 f"{ep.role} FMU ({fmus[ep.role].path.name}) has no variable {ep.name!r}; "
                                 f"the scenario's [{ep.role}] table is written for another {ep.role} FMU")
        check_inputs(cmap, variables, connections, preset, switches)
        self.roles = resolve_signals(cmap, variables, connections)
        self.outputs = outputs = _Outputs([plant, ctrl])
        self.sides = sides = {role: _Side(role, fmus[role], outputs, [frm.name for frm, _ in connections
                                                                      if frm.role == role])
                              for role in ("plant", "controller")}

        # parameters: scenario options, then the scenario's own FMU parameter tables
        parameters = {"plant": {}, "controller": {}}
        for ep, value in option_parameters(scenario, cmap, variables).items():
            parameters[ep.role][ep.name] = value
        parameters["plant"].update(scenario.plant_parameters)
        parameters["controller"].update(scenario.controller_parameters)

        self.schedule = command_schedule(scenario, cmap, h, int(round(scenario.duration / h)))
        drop_absent_optional_commands(self.schedule, scenario, cmap, variables,
                                      {role: f.path.name for role, f in fmus.items()})
        at_zero = self.schedule.pop(0, {})
        for (role, name), value in at_zero.items():
            fmus[role].set(name, value)
        for role, f in fmus.items():
            f.initialize(0.0, scenario.duration, parameters[role])
        self._plant, self._ctrl = sides["plant"], sides["controller"]
        for side in (self._plant, self._ctrl):
            side.connect_inputs([(sides[frm.role], frm.name, to.name)
                                 for frm, to in connections if to.role == side.role])
        self.columns = [f"{role}.{n}" for role in ("plant", "controller") for n in sides[role].names]
        self.slots = [slot for role in ("plant", "controller") for slot in sides[role].slots]
        self._plant.outputs()
        self._ctrl.outputs()
        self._override = None
        self.io_time = 0.0   # s inside both FMUs' get/set in the loop (and the copies between them)

    @property
    def time(self) -> float:
        """s, the current communication point."""
        return self.n * self.h

    def row(self) -> list:
        """The latest recorded outputs, plant then controller, in `columns` order."""
        return [buf[i] for buf, i in self.slots]

    def deliver(self, commands: dict | None) -> None:
        """{(role, variable): SI value} as command_schedule gives them, set before the next step."""
        if commands:
            for (role, name), value in commands.items():
                self.fmus[role].set(name, value)

    def command(self, key: str, value) -> None:
        """One scenario command by key (connections.DEFAULT_COMMANDS: ordered_depth, rudder, c1...), SI;
        a command the map does not deliver is ignored, as in a scenario."""
        ep = self.cmap.commands.get(key)
        if ep is not None:
            self.deliver({(ep.role, ep.name): value})

    def override(self, plant_inputs: dict[str, float] | None) -> None:
        """Plant inputs set to these values (SI) after the connected ones at every step; None: connected."""
        self._override = dict(plant_inputs) if plant_inputs else None

    def step(self) -> None:
        """One communication step [t_n, t_n + h] in the chosen ordering; the time inside each doStep and
        inside the gets and sets counted from the clock between them."""
        t, h = self.n * self.h, self.h
        ctrl_side, plant_side = self._ctrl, self._plant
        ctrl, plant = ctrl_side.fmu, plant_side.fmu
        clock = wallclock.perf_counter
        if self.ordering is Ordering.GAUSS_SEIDEL:
            t0 = clock()
            ctrl_side.write_inputs()     # the plant's outputs at t
            t1 = clock()
            ctrl.do_step(t, h)
            t2 = clock()
            ctrl_side.outputs()
            plant_side.write_inputs()    # the orders computed from the sample at t
            if self._override is not None:
                self._apply_override()
            t3 = clock()
            plant.do_step(t, h)
            t4 = clock()
            plant_side.outputs()
            t5 = clock()
            ctrl_side.busy += t2 - t1
            plant_side.busy += t4 - t3
            self.io_time += (t1 - t0) + (t3 - t2) + (t5 - t4)
        else:
            t0 = clock()
            ctrl_side.write_inputs()     # both from the values at t
            plant_side.write_inputs()
            if self._override is not None:
                self._apply_override()
            t1 = clock()
            ctrl.do_step(t, h)
            t2 = clock()
            plant.do_step(t, h)
            t3 = clock()
            ctrl_side.outputs()
            plant_side.outputs()
            t4 = clock()
            ctrl_side.busy += t2 - t1
            plant_side.busy += t3 - t2
            self.io_time += (t1 - t0) + (t4 - t3)
        self.n += 1

    def _apply_override(self) -> None:
        plant = self.fmus["plant"]
        for name, value in self._override.items():
            plant.set(name, value)

    def units(self) -> dict[str, str]:
        """'role.variable' -> unit: as declared, as the map states, or as a signal role implies."""
        stated = units_of(self.cmap, self.variables)
        for role_name, ep in self.roles.items():   # interfaces are SI: a role without a unit is in its SI unit
            stated[ep] = stated[ep] or SIGNAL_ROLES[role_name].unit
        units = {}
        for role, side in self.sides.items():
            for v in side.recorded:
                units[f"{role}.{v.name}"] = stated[Endpoint(role, v.name)] or ("1" if v.type != "Real" else "")
        return units

    def fmu_time(self) -> dict[str, float]:
        """s inside each FMU's doStep so far."""
        return {role: side.busy for role, side in self.sides.items()}


def drop_absent_optional_commands(schedule: dict, scenario: Scenario, cmap: ConnectionMap,
                                  variables: dict[str, dict], files: dict[str, str]) -> None:
    """Take the OPTIONAL_COMMANDS an FMU lacks out of `schedule` (command_schedule's); InputError if the
    scenario uses one (switches a law on, orders a heading other than the initial one). `files`: each role's
    FMU file name, for the message."""
    for key in OPTIONAL_COMMANDS:
        ep = cmap.commands.get(key)
        if ep is None or ep.name in variables[ep.role]:
            continue
        if scenario.uses(key):
            raise InputError(f"scenario {scenario.source or scenario.name} uses {key!r}, but the {ep.role} FMU "
                             f"({files[ep.role]}) has no variable {ep.name!r} to receive it")
        for step in schedule.values():
            step.pop((ep.role, ep.name), None)


def option_parameters(scenario: Scenario, cmap: ConnectionMap, variables: dict[str, dict]) -> dict[Endpoint, object]:
    """{FMU parameter: value} of the scenario's options (Scenario.options) through the map. ScenarioError
    when a sea, sensor-noise or rate-estimator setting reaches no FMU, or its parameter is also set in the
    scenario's [plant]/[controller] table (which of the two would count is not obvious)."""
    targets = option_targets(cmap, variables)
    tables = {"plant": scenario.plant_parameters, "controller": scenario.controller_parameters}
    out = {}
    for key, value in scenario.options().items():
        ep = targets[key]
        if key in OPTIONAL_OPTIONS:
            where = f"scenario {scenario.source or scenario.name}: {OPTION_KEYS[key]}"
            if not isinstance(ep, Endpoint):
                raise ScenarioError(f"{where}: no FMU receives option {key!r}: {ep}")
            if ep.name in tables[ep.role]:
                raise ScenarioError(f"{where} sets {ep}, and so does [{ep.role}] {ep.name}; give it once")
        if isinstance(ep, Endpoint):
            out[ep] = value
    return out


def command_schedule(scenario: Scenario, cmap: ConnectionMap, h: float, n_steps: int):
    """{step index: {(role, variable): value}}: each change at the first communication point >= its time;
    the map's held inputs at step 0."""
    schedule: dict[int, dict] = {0: {(ep.role, ep.name): value for ep, value in cmap.hold.items()}}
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
