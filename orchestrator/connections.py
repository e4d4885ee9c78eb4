"""Which output feeds which input, where the scenario's commands and options go, and which signal is which.

Two roles, `plant` and `controller`. The default map pairs equal names: every output of one role whose name
is an input of the other (for our FMUs: depth and pitch, through the plant's sensors as below, and speed
to the controller; stern_plane_order, bow_plane_order to the plant), and sends the scenario's commands and
options to the variables named in docs/CONVENTIONS.md. A map file (TOML) replaces any part of that, for an
FMU with other names:

    [connections]            # "to" = "from"; if present, replaces the equal-name pairing entirely
    "controller.depth" = "plant.z"
    "plant.fin_stern_cmd" = "controller.stern_plane_order"
    [commands]               # scenario command = "role.variable", or "" to not deliver it
    command_speed = "plant.prop_speed_cmd"
    [options]                # scenario option = "role.parameter", or ""
    initial_depth = "plant.z_start"
    [signals]                # signal role = "role.output" the report reads, or "" = not provided
    bow_plane = "plant.fin_bow_angle"
    [units]                  # "role.variable" = unit, for an FMU that declares none
    "plant.z" = "m"
    [hold]                   # "role.input" = value (SI): an input deliberately left at this value
    "plant.rudder_cmd" = 0.0
    [limits]                 # the plant's plane deflection limit (rad), drawn on the plane plots, and the
    plane = 0.6283185307179586   # height (m) of the sail's top above the depth point (broaching)
    sail_height = 11.71956

Our plant's sensors: the default map feeds the controller's `depth` and `pitch` from the plant's
`measured_depth` and `measured_pitch` (SENSED; a plant without them: from `depth` and `pitch`).

Signal roles are our FMUs' names for what the summary, the CSV's role columns and the plots need
(SIGNAL_ROLES). Unless [signals] names one, a role is found from the connections (the output that feeds
the other FMU's input of that name, e.g. the plant output connected to our controller's `depth`; when that
is the plant's sensor output of SENSED and the plant has the true output too, the true one), else by
name (our plant's `depth`), else it is not provided and reported as "n/a".
"""

from __future__ import annotations

import difflib
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from fmu_common.errors import InputError
from fmu_common.files import parse_toml, read_text

ROLES = ("plant", "controller")
# The plant's sensors (plant_fmu.sensors): the default map feeds the controller's input of each key from the
# plant's measured output when the plant has one (else from the output of the key's name), while the signal
# role of the key (report, CSV role columns, plots) stays the plant's true value.
SENSED = {"depth": "measured_depth", "pitch": "measured_pitch"}

DEFAULT_COMMANDS = {
    "command_speed": "plant.command_speed", "rudder": "plant.rudder_order",
    "ordered_depth": "controller.ordered_depth", "ordered_pitch": "controller.ordered_pitch",
    "c1": "controller.c1", "c2": "controller.c2", "iw1": "controller.iw1", "iw2": "controller.iw2",
    # delivered only to an FMU that has them, unless the scenario uses them (OPTIONAL_COMMANDS)
    "ordered_heading": "controller.ordered_heading", "heading_autopilot": "controller.heading_autopilot",
    "trim_control": "controller.trim_control",
}
# Commands of the heading autopilot and the trim loop (issue 20): an FMU without the default map's variable
# is no error until a scenario switches the law on or orders a heading (master.Stepper says so).
OPTIONAL_COMMANDS = frozenset({"ordered_heading", "heading_autopilot", "trim_control"})
# Controller outputs the default map connects to the plant's input of the same name only while the scenario
# switch (a command key above) is on; off, that plant input keeps its scenario command (the open-loop rudder)
# or its start value (pumps stopped).
SWITCHED_OUTPUTS = {"rudder_order": "heading_autopilot", "trim_pump_order": "trim_control",
                    "ballast_pump_order": "trim_control"}
# Controller inputs only its switched law reads: with the law off they may stay unconnected (a plant without
# a heading output, such as a heave-pitch model, runs as before); on, they must be fed.
SWITCHED_INPUTS = {"heading": "heading_autopilot"}
DEFAULT_OPTIONS = {
    "error_limiter": "controller.error_limiter", "plane_limits": "plant.plane_limits",
    "initial_depth": "plant.initial_depth", "initial_speed": "plant.initial_speed",
    "sample_period": "controller.sample_period",   # the firmware's rate weights depend on it
    # delivered only when a scenario uses them (OPTIONAL_OPTIONS)
    "sea_state": "plant.sea_state", "wave_seed": "plant.wave_seed", "wave_direction": "plant.wave_direction",
    "depth_noise": "plant.depth_noise", "pitch_noise": "plant.pitch_noise", "depth_bias": "plant.depth_bias",
    "pitch_bias": "plant.pitch_bias", "noise_seed": "plant.noise_seed",
    "rate_estimator": "controller.rate_estimator", "initial_heading": "plant.initial_heading",
    "initial_excess_weight": "plant.initial_excess_weight", "initial_excess_moment": "plant.initial_excess_moment",
}
# Options a scenario sets only when it uses them (the sea, sensor noise, the rate estimator, the out-of-trim
# condition): an FMU
# without the default map's variable is no error until a scenario gives the option a value
# (option_targets); a map file that names a variable for one is checked like any other.
OPTIONAL_OPTIONS = frozenset({"sea_state", "wave_seed", "wave_direction", "depth_noise", "pitch_noise",
                              "depth_bias", "pitch_bias", "noise_seed", "rate_estimator", "initial_heading",
                              "initial_excess_weight", "initial_excess_moment"})


@dataclass(frozen=True)
class SignalRole:
    """A signal the report needs: the FMU whose output it is, and its name and unit on our FMUs."""

    home: str                   # "plant" or "controller"
    unit: str | None            # SI unit the report expects (None: Integer or Boolean)
    kinds: tuple[str, ...]      # FMI types accepted
    what: str


# role name = the variable's name on our FMU (docs/CONVENTIONS.md)
SIGNAL_ROLES: dict[str, SignalRole] = {
    "depth": SignalRole("plant", "m", ("Real",), "depth, positive down"),
    "pitch": SignalRole("plant", "rad", ("Real",), "pitch angle, positive bow up"),
    "speed": SignalRole("plant", "m/s", ("Real",), "actual surge speed u_a"),
    "stern_plane": SignalRole("plant", "rad", ("Real",), "actual stern-plane angle"),
    "bow_plane": SignalRole("plant", "rad", ("Real",), "actual bow-plane angle"),
    "stern_plane_order": SignalRole("controller", "rad", ("Real",), "stern-plane order"),
    "bow_plane_order": SignalRole("controller", "rad", ("Real",), "bow-plane order"),
    "compute_time": SignalRole("controller", "s", ("Real",), "duration of the last control pass"),
    "overrun": SignalRole("controller", None, ("Boolean", "Integer"), "the last pass overran the period"),
    "cycles": SignalRole("controller", None, ("Integer", "Real"), "T-states of the last control pass"),
    "wave_elevation": SignalRole("plant", "m", ("Real",), "sea surface elevation at the boat, positive up"),
    "heading": SignalRole("plant", "rad", ("Real",), "heading, positive bow to starboard"),
    "rudder": SignalRole("plant", "rad", ("Real",), "actual rudder angle"),
}
REQUIRED_ROLES = ("depth",)   # the summary is about a depth change
# Our plant's inputs whose start value means "nothing happens" (pumps stopped, no flooding, no blow, no jam,
# plant_fmu/variables.py): left unconnected they keep it, as every run before they existed did, and
# check_inputs does not ask for them.
RESTING_PLANT_INPUTS = frozenset({"trim_pump_order", "ballast_pump_order", "flooding_rate", "main_ballast_blow",
                                  "stern_plane_jammed", "bow_plane_jammed", "rudder_jammed"})


class MapError(InputError):
    """A connection map refers to something that does not exist or does not fit."""


@dataclass(frozen=True)
class Endpoint:
    role: str
    name: str

    def __str__(self) -> str:
        return f"{self.role}.{self.name}"


def parse_endpoint(text: str, where: str) -> Endpoint | None:
    if not isinstance(text, str):  # TOML gives booleans and numbers as such: never read them as names
        raise MapError(f"{where}: {text!r} is not a string; write \"plant.<variable>\", "
                       f"\"controller.<variable>\" or \"\"")
    if text == "":
        return None
    role, dot, name = text.partition(".")
    if not dot or role not in ROLES or not name:
        raise MapError(f"{where}: {text!r} is not 'plant.<variable>' or 'controller.<variable>'")
    return Endpoint(role, name)


@dataclass(frozen=True)
class ConnectionMap:
    connections: tuple[tuple[Endpoint, Endpoint], ...] | None  # (from, to); None = pair equal names
    commands: dict[str, Endpoint | None]
    options: dict[str, Endpoint | None]
    source: str = "default map"
    signals: dict[str, Endpoint | None] = field(default_factory=dict)  # explicit roles only
    units: dict[Endpoint, str] = field(default_factory=dict)           # units the map states
    hold: dict[Endpoint, bool | int | float] = field(default_factory=dict)  # SI values
    plane_limit: float | None = None   # rad; None: our plant's vehicle file says (report.plane_limit)
    stated_options: frozenset[str] = frozenset()   # the [options] keys the map file names
    sail_height: float | None = None   # m above the depth point; None: our plant's vehicle file says


def default_map() -> ConnectionMap:
    return ConnectionMap(None, {k: parse_endpoint(v, "default") for k, v in DEFAULT_COMMANDS.items()},
                         {k: parse_endpoint(v, "default") for k, v in DEFAULT_OPTIONS.items()})


_SECTIONS = ("connections", "commands", "options", "signals", "units", "hold", "limits")


def load_map(path: str | Path) -> ConnectionMap:
    path = Path(path)
    data = parse_toml(read_text(path, f"map file {path}", MapError), f"map file {path}", MapError)
    for key, value in data.items():
        if key not in _SECTIONS:
            raise MapError(f"{path}: unknown section [{key}] (known: {', '.join(_SECTIONS)})")
        if not isinstance(value, dict):
            raise MapError(f"{path}: {key} must be a [{key}] section (a table)")
    base = default_map()
    connections = None
    if "connections" in data:
        connections = []
        for to, frm in data["connections"].items():
            a = parse_endpoint(frm, f"{path}: [connections] {to}")
            b = parse_endpoint(to, f"{path}: [connections] {to}")
            if a is None or b is None:
                raise MapError(f"{path}: [connections] {to}: both sides must name a variable")
            connections.append((a, b))
        connections = tuple(connections)
    commands = _named_table(path, data, "commands", DEFAULT_COMMANDS, base.commands)
    options = _named_table(path, data, "options", DEFAULT_OPTIONS, base.options)
    signals = _named_table(path, data, "signals", SIGNAL_ROLES, {})
    units = {}
    for key, unit in data.get("units", {}).items():
        ep = parse_endpoint(key, f"{path}: [units] {key}")
        if ep is None or not isinstance(unit, str) or not unit.strip():
            raise MapError(f"{path}: [units] {key!r} = {unit!r}: give \"role.variable\" = \"unit\", e.g. "
                           f"\"plant.z\" = \"m\"")
        units[ep] = unit.strip()
    hold = {}
    for key, value in data.get("hold", {}).items():
        ep = parse_endpoint(key, f"{path}: [hold] {key}")
        if ep is None or not isinstance(value, (bool, int, float)) or \
                (isinstance(value, float) and not math.isfinite(value)):
            raise MapError(f"{path}: [hold] {key!r} = {value!r}: give \"role.input\" = a finite number or "
                           f"true/false (SI), e.g. \"plant.rudder_order\" = 0.0")
        hold[ep] = value
    limits = data.get("limits", {})
    for key in limits:
        if key not in ("plane", "sail_height"):
            raise MapError(f"{path}: [limits] {key}: unknown key (known: plane, in rad; sail_height, in m)")
    sail = limits.get("sail_height")
    if sail is not None and (isinstance(sail, bool) or not isinstance(sail, (int, float)) or not 0 < sail < 1e3):
        raise MapError(f"{path}: [limits] sail_height = {sail!r}: give the height of the sail's (or hull's) top "
                       f"above the point whose depth the plant reports, in m (0 < sail_height < 1000)")
    plane_limit = limits.get("plane")
    if plane_limit is not None and (isinstance(plane_limit, bool) or not isinstance(plane_limit, (int, float))
                                    or not 0 < plane_limit < math.pi):
        raise MapError(f"{path}: [limits] plane = {plane_limit!r}: give the deflection limit in rad "
                       f"(0 < plane < pi), e.g. 0.6283185307179586 for 36 deg")
    return ConnectionMap(connections, commands, options, str(path), signals, units, hold,
                         None if plane_limit is None else float(plane_limit), frozenset(data.get("options", {})),
                         None if sail is None else float(sail))


def _named_table(path: Path, data: dict, section: str, known, base: dict) -> dict:
    """[section] key = "role.variable" or "", keys from `known`."""
    table = dict(base)
    for key, value in data.get(section, {}).items():
        if key not in known:
            raise MapError(f"{path}: [{section}] {key}: unknown name{_did_you_mean(key, known)} "
                           f"(known: {', '.join(known)})")
        table[key] = parse_endpoint(value, f"{path}: [{section}] {key}")
    return table


def _did_you_mean(name: str, candidates) -> str:
    close = difflib.get_close_matches(name, list(candidates), n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def _is_output(v) -> bool:
    return v is not None and v.causality == "output"


def _is_input(v) -> bool:
    return v is not None and v.causality == "input"


def _a(word: str) -> str:
    """'an input', 'an output', 'a parameter', 'an Integer'."""
    return f"{'an' if word[:1].lower() in 'aeiou' else 'a'} {word}"


def _stderr_warning(message: str) -> None:
    print(f"orchestrator: warning: {message}", file=sys.stderr)


def units_of(cmap: ConnectionMap, variables: dict[str, dict]) -> dict[Endpoint, str | None]:
    """The unit of every variable: as the FMU declares it, else as the map states it (MapError if both say
    something and they differ, or the map names a variable that does not exist or is not a Real)."""
    out: dict[Endpoint, str | None] = {}
    for role, vs in variables.items():
        for name, v in vs.items():
            out[Endpoint(role, name)] = v.unit or None
    for ep, unit in cmap.units.items():
        v = _variable(cmap, variables, ep, f"[units] {ep}")
        if v.type != "Real":
            raise MapError(f"{cmap.source}: [units] {ep} = {unit!r}: {ep} is {_a(v.type)}; only Real "
                           f"variables have units")
        if v.unit and v.unit != unit:
            raise MapError(f"{cmap.source}: [units] {ep} = {unit!r}, but the {ep.role} FMU declares "
                           f"{ep} in {v.unit!r}")
        out[ep] = unit
    return out


def _variable(cmap: ConnectionMap, variables: dict[str, dict], ep: Endpoint, what: str):
    v = variables[ep.role].get(ep.name)
    if v is None:
        raise MapError(f"{cmap.source}: {what}: the {ep.role} FMU has no variable {ep.name!r}"
                       f"{_did_you_mean(ep.name, variables[ep.role])}")
    return v


def resolve(cmap: ConnectionMap, variables: dict[str, dict],
            warn: Callable[[str], None] = _stderr_warning,
            switches: frozenset[str] = frozenset()) -> tuple[tuple[Endpoint, Endpoint], ...]:
    """Check the map against the FMUs' variables ({role: {name: fmpy ScalarVariable}}) and return the
    connections (from, to). `switches`: the SWITCHED_OUTPUTS laws the scenario switches on (their outputs
    then feed the plant). Raises MapError naming the variable and the problem; `warn`s (one line each)
    about a connection with a unit on one side only."""
    if cmap.connections is None:
        for name, switch in SWITCHED_OUTPUTS.items():
            if switch in switches and not (_is_output(variables["controller"].get(name))
                                           and _is_input(variables["plant"].get(name))):
                raise MapError(f"{cmap.source}: the scenario switches {switch} on, but the controller has no "
                               f"output {name!r} or the plant no input {name!r} to connect it to")
        pairs = []
        measured = {m: n for n, m in SENSED.items() if _is_output(variables["plant"].get(m))}
        for src, dst in (("plant", "controller"), ("controller", "plant")):
            for name, v in variables[src].items():
                if src == "plant" and name in SENSED.keys() and SENSED[name] in measured:
                    continue   # its sensor's output feeds the controller instead
                target = measured.get(name, name) if src == "plant" else name
                if src == "controller" and SWITCHED_OUTPUTS.get(name, "") not in switches | {""}:
                    continue   # its law is switched off: the plant input keeps its command
                w = variables[dst].get(target)
                if v.causality == "output" and w is not None and w.causality == "input":
                    pairs.append((Endpoint(src, name), Endpoint(dst, target)))
        connections = tuple(pairs)
        if not connections:
            raise MapError("no output of one FMU has the name of an input of the other; give a map file")
    else:
        connections = cmap.connections
    units = units_of(cmap, variables)
    fed: dict[Endpoint, Endpoint] = {}
    for frm, to in connections:
        what = f"connection {frm} -> {to}"
        a, b = _variable(cmap, variables, frm, what), _variable(cmap, variables, to, what)
        if frm.role == to.role:
            raise MapError(f"{cmap.source}: {what}: both ends in the {frm.role}")
        if a.causality != "output":
            raise MapError(f"{cmap.source}: {what}: {frm} is {_a(a.causality)}, not an output")
        if b.causality != "input":
            raise MapError(f"{cmap.source}: {what}: {to} is {_a(b.causality)}, not an input")
        if to in fed:
            raise MapError(f"{cmap.source}: {to} is fed twice, from {fed[to]} and from {frm}")
        fed[to] = frm
        if a.type != b.type:
            raise MapError(f"{cmap.source}: {what}: {a.type} output to {b.type} input")
        ua, ub = units[frm], units[to]
        if ua and ub and ua != ub:
            raise MapError(f"{cmap.source}: {what}: unit mismatch, {frm} is in {ua!r} but {to} is in {ub!r}")
        if a.type == "Real" and bool(ua) != bool(ub):
            known, unknown, unit = (frm, to, ua) if ua else (to, frm, ub)
            warn(f"{what}: {unknown} declares no unit, {known} is in {unit!r}; unchecked (state it in "
                 f"[units] of the map: \"{unknown}\" = \"{unit}\")")
    for what, table, causality in (("command", cmap.commands, "input"), ("option", cmap.options, "parameter")):
        for key, ep in table.items():
            if ep is None or (what == "option" and _optional_absent(cmap, variables, key)) or \
                    (what == "command" and key in OPTIONAL_COMMANDS and ep.name not in variables[ep.role]):
                continue
            v = variables[ep.role].get(ep.name)
            if v is None:
                raise MapError(f"{cmap.source}: scenario {what} {key!r} -> {ep}: the {ep.role} FMU has no "
                               f"variable {ep.name!r}{_did_you_mean(ep.name, variables[ep.role])}; map it in "
                               f"[{what}s] of a map file, or drop it with {key} = \"\"")
            if v.causality != causality:
                raise MapError(f"{cmap.source}: scenario {what} {key!r} -> {ep}: is {_a(v.causality)}, "
                               f"not {_a(causality)}")
    commanded = {ep for ep in cmap.commands.values() if ep is not None}
    for ep, value in cmap.hold.items():
        v = _variable(cmap, variables, ep, f"[hold] {ep}")
        if v.causality != "input":
            raise MapError(f"{cmap.source}: [hold] {ep}: is {_a(v.causality)}, not an input (parameters keep "
                           f"their start value without a hold)")
        if ep in fed:
            raise MapError(f"{cmap.source}: [hold] {ep}: is connected (from {fed[ep]}); hold it or connect it")
        if ep in commanded:
            raise MapError(f"{cmap.source}: [hold] {ep}: a scenario command sets it; hold it or command it")
        expected = {"Real": (int, float), "Integer": (int,), "Boolean": (bool,)}.get(v.type, ())
        if not isinstance(value, expected) or (v.type != "Boolean" and isinstance(value, bool)):
            raise MapError(f"{cmap.source}: [hold] {ep} = {value!r}: {ep} is {_a(v.type)}")
    return connections


def _optional_absent(cmap: ConnectionMap, variables: dict[str, dict], key: str) -> bool:
    """An optional option the map file does not name, whose default variable the FMU lacks."""
    ep = cmap.options[key]
    return key in OPTIONAL_OPTIONS and key not in cmap.stated_options and ep is not None \
        and ep.name not in variables[ep.role]


def option_targets(cmap: ConnectionMap, variables: dict[str, dict]) -> dict[str, Endpoint | str]:
    """{option: the parameter it goes to, or why it goes nowhere (a sentence)} (after resolve)."""
    out: dict[str, Endpoint | str] = {}
    for key, ep in cmap.options.items():
        if ep is None:
            out[key] = f"the map {cmap.source} drops it ([options] {key} = \"\")"
        elif _optional_absent(cmap, variables, key):
            out[key] = f"the {ep.role} FMU has no parameter {ep.name!r} (route it in [options] {key} of a map)"
        else:
            out[key] = ep
    return out


def check_inputs(cmap: ConnectionMap, variables: dict[str, dict],
                 connections: tuple[tuple[Endpoint, Endpoint], ...], set_by_scenario: set[Endpoint],
                 switches: frozenset[str] = frozenset()) -> None:
    """Refuse a loop in which an input is neither connected, nor set by a scenario command or by the
    scenario's [plant]/[controller] tables, nor held by the map: it would silently keep its start value.
    A controller input of SWITCHED_INPUTS whose law is off, and a RESTING_PLANT_INPUTS input, keeps its start
    value on purpose."""
    covered = {to for _, to in connections} | set(cmap.hold) | set(set_by_scenario)
    # a SWITCHED_OUTPUTS plant input whose law is off is covered otherwise: the rudder by the scenario's rudder
    # command, the pumps as RESTING_PLANT_INPUTS
    # in any map: a map written before the heading autopilot existed need not connect its heading input
    covered |= {Endpoint("controller", name) for name, switch in SWITCHED_INPUTS.items() if switch not in switches}
    covered |= {ep for ep in cmap.commands.values() if ep is not None}
    covered |= {Endpoint("plant", name) for name in RESTING_PLANT_INPUTS}
    missing = [Endpoint(role, name) for role in ROLES for name, v in variables[role].items()
               if v.causality == "input" and Endpoint(role, name) not in covered]
    if missing:
        units = units_of(cmap, variables)
        listed = ", ".join(f"{ep} ({units[ep]})" if units[ep] else str(ep) for ep in missing)
        example = {"Boolean": "false", "Integer": "0"}.get(variables[missing[0].role][missing[0].name].type, "0.0")
        inputs = "input" if len(missing) == 1 else f"{len(missing)} inputs"
        raise MapError(f"{cmap.source}: {inputs} connected to nothing, set by no scenario command and not "
                       f"held: {listed}. Connect each in [connections], send a command to it in [commands], "
                       f"or keep it at a value in [hold] (SI), e.g. \"{missing[0]}\" = {example}")


def resolve_signals(cmap: ConnectionMap, variables: dict[str, dict],
                    connections: tuple[tuple[Endpoint, Endpoint], ...],
                    warn: Callable[[str], None] = _stderr_warning) -> dict[str, Endpoint]:
    """{signal role: the output that carries it} for the roles the FMUs provide (see module docstring);
    MapError if a named output does not exist or does not fit, or no depth is found. An unconnected role
    signal without a unit is taken as SI, with a warning (connected ones were warned about by resolve)."""
    units = units_of(cmap, variables)
    roles: dict[str, Endpoint] = {}
    for role, spec in SIGNAL_ROLES.items():
        other = "controller" if spec.home == "plant" else "plant"
        if role in cmap.signals:
            ep = cmap.signals[role]
            if ep is None:
                continue   # the map says this pair does not provide it
            v = _variable(cmap, variables, ep, f"[signals] {role}")
            if v.causality != "output":
                raise MapError(f"{cmap.source}: [signals] {role} = {ep}: is {_a(v.causality)}; the report "
                               f"reads outputs")
        else:
            # the output feeding the other FMU's input of our name, else our name on its home FMU
            ep = next((frm for frm, to in connections if to == Endpoint(other, role) and frm.role == spec.home),
                      None)
            v = variables[spec.home].get(role)
            if ep is not None and ep.name == SENSED.get(role) and _is_output(v):
                ep = Endpoint(spec.home, role)   # the sensor's input: the role is the true value
            if ep is None and v is not None and v.causality == "output":
                ep = Endpoint(spec.home, role)
            if ep is None:
                continue
            v = variables[ep.role][ep.name]
        if v.type not in spec.kinds:
            raise MapError(f"{cmap.source}: signal {role} = {ep}: is {_a(v.type)}, the report needs "
                           f"{' or '.join(spec.kinds)} ({spec.what})")
        if spec.unit and units[ep] and units[ep] != spec.unit:
            raise MapError(f"{cmap.source}: signal {role} = {ep}: its unit is {units[ep]!r}, the report "
                           f"needs {spec.unit!r} ({spec.what}; FMU interfaces are SI)")
        if spec.unit and not units[ep] and all(ep not in pair for pair in connections):
            warn(f"signal {role} = {ep}: {ep} declares no unit; taken as {spec.unit!r} (SI; state it in "
                 f"[units] of the map: \"{ep}\" = \"{spec.unit}\")")
        roles[role] = ep
    for role in REQUIRED_ROLES:
        if role not in roles:
            raise MapError(f"{cmap.source}: no output is known to be the {SIGNAL_ROLES[role].what}: connect it "
                           f"to the controller's {role!r} input or name it in [signals] {role} = "
                           f"\"plant.<output>\"")
    return roles
