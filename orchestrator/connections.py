"""Which output feeds which input, and where the scenario's commands and options go.

Two roles, `plant` and `controller`. The default map pairs equal names: every output of one role whose name
is an input of the other (for our FMUs: depth, pitch, speed to the controller; stern_plane_order,
bow_plane_order to the plant), and sends the scenario's commands and options to the variables named in
shared/CONVENTIONS.md. A map file (TOML) replaces any part of that, for an FMU with other names:

    [connections]            # "to" = "from"; if present, replaces the equal-name pairing entirely
    "controller.z_measured" = "plant.depth"
    "plant.stern_plane_order" = "controller.delta_s"
    [commands]               # scenario command = "role.variable", or "" to not deliver it
    ordered_depth = "controller.z_ordered"
    c1 = ""
    [options]                # scenario option = "role.parameter", or ""
    error_limiter = ""
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from fmu_common.errors import InputError

ROLES = ("plant", "controller")

DEFAULT_COMMANDS = {
    "command_speed": "plant.command_speed", "rudder": "plant.rudder_order",
    "ordered_depth": "controller.ordered_depth", "ordered_pitch": "controller.ordered_pitch",
    "c1": "controller.c1", "c2": "controller.c2", "iw1": "controller.iw1", "iw2": "controller.iw2",
}
DEFAULT_OPTIONS = {
    "error_limiter": "controller.error_limiter", "plane_limits": "plant.plane_limits",
    "initial_depth": "plant.initial_depth", "initial_speed": "plant.initial_speed",
    "sample_period": "controller.sample_period",   # the firmware's rate weights depend on it
}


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
    source: str = "default"


def default_map() -> ConnectionMap:
    return ConnectionMap(None, {k: parse_endpoint(v, "default") for k, v in DEFAULT_COMMANDS.items()},
                         {k: parse_endpoint(v, "default") for k, v in DEFAULT_OPTIONS.items()})


def load_map(path: str | Path) -> ConnectionMap:
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise MapError(f"map file {path}: cannot read: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise MapError(f"map file {path}: not valid TOML: {exc}") from None
    for key in data:
        if key not in ("connections", "commands", "options"):
            raise MapError(f"{path}: unknown section [{key}] (known: connections, commands, options)")
        if not isinstance(data[key], dict):
            raise MapError(f"{path}: {key}: must be a table, [{key}]")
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
    commands = dict(base.commands)
    for key, value in data.get("commands", {}).items():
        if key not in DEFAULT_COMMANDS:
            raise MapError(f"{path}: [commands] {key}: unknown command (known: {', '.join(DEFAULT_COMMANDS)})")
        commands[key] = parse_endpoint(value, f"{path}: [commands] {key}")
    options = dict(base.options)
    for key, value in data.get("options", {}).items():
        if key not in DEFAULT_OPTIONS:
            raise MapError(f"{path}: [options] {key}: unknown option (known: {', '.join(DEFAULT_OPTIONS)})")
        options[key] = parse_endpoint(value, f"{path}: [options] {key}")
    return ConnectionMap(connections, commands, options, str(path))


def resolve(cmap: ConnectionMap, variables: dict[str, dict]) -> tuple[tuple[Endpoint, Endpoint], ...]:
    """Check the map against the FMUs' variables ({role: {name: fmpy ScalarVariable}}) and return the
    connections (from, to). Raises MapError naming the variable and the problem."""
    def var(ep: Endpoint, what: str):
        v = variables[ep.role].get(ep.name)
        if v is None:
            raise MapError(f"{what}: the {ep.role} FMU has no variable {ep.name!r} (map: {cmap.source})")
        return v

    if cmap.connections is None:
        pairs = []
        for src, dst in (("plant", "controller"), ("controller", "plant")):
            for name, v in variables[src].items():
                w = variables[dst].get(name)
                if v.causality == "output" and w is not None and w.causality == "input":
                    pairs.append((Endpoint(src, name), Endpoint(dst, name)))
        connections = tuple(pairs)
        if not connections:
            raise MapError("no output of one FMU has the name of an input of the other; give a map file")
    else:
        connections = cmap.connections
    for frm, to in connections:
        a, b = var(frm, f"connection {frm} -> {to}"), var(to, f"connection {frm} -> {to}")
        if frm.role == to.role:
            raise MapError(f"connection {frm} -> {to}: both ends in the {frm.role}")
        if a.causality != "output":
            raise MapError(f"connection {frm} -> {to}: {frm} is an {a.causality}, not an output")
        if b.causality != "input":
            raise MapError(f"connection {frm} -> {to}: {to} is an {b.causality}, not an input")
        if a.type != b.type:
            raise MapError(f"connection {frm} -> {to}: {a.type} output to {b.type} input")
        if a.unit and b.unit and a.unit != b.unit:
            raise MapError(f"connection {frm} -> {to}: unit {a.unit!r} to {b.unit!r}")
    for what, table, causality in (("command", cmap.commands, "input"), ("option", cmap.options, "parameter")):
        for key, ep in table.items():
            if ep is None:
                continue
            v = variables[ep.role].get(ep.name)
            if v is None:
                raise MapError(f"scenario {what} {key!r} -> {ep}: the {ep.role} FMU has no variable "
                               f"{ep.name!r}; map it in [{what}s] of a map file, or drop it with {key} = \"\"")
            if v.causality != causality:
                raise MapError(f"scenario {what} {key!r} -> {ep}: is an {v.causality}, not an {causality}")
    return connections
