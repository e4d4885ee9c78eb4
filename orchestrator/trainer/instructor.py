"""The instructor's side of the trainer (docs/trainer.md, "Instructor"): who may in (a token printed at start),
what may be injected (decided by the plant FMU's model description), and the instructor's messages.

Casualty inputs: every input of the plant FMU that the controller does not feed (the default map couples
equal names: a plant input named like a controller output is the controller's). For today's pair that is
`command_speed`, the three jams, `flooding_rate` and `main_ballast_blow`, by their names. An injected
input is held at its value from the chosen simulated time on, over the orders (session.Session.inject).
The named casualties (drills.CASUALTIES: jam dive, jam rise, bow jam, loss of propulsion, flooding at a
rate, blow) are offered where the plant has their inputs (session.Session.inject_casualty).
"""

from __future__ import annotations

import math
import secrets
from pathlib import Path

from orchestrator.fmu_instance import read_fmu
from orchestrator.scenario import MAX_DURATION
from orchestrator.trainer import drills
from orchestrator.trainer.protocol import MAX_FRAME_BYTES, Message, Refused, json_type, quote


def new_token() -> str:
    """128 random bits, URL-safe: the instructor's page and socket want it as ?token=."""
    return secrets.token_urlsafe(16)


def authorised(token: str, given: str | None) -> bool:
    return given is not None and secrets.compare_digest(token.encode(), given.encode())


def casualty_inputs(plant_fmu: Path, controller_fmu: Path) -> list[dict]:
    """The plant's inputs the instructor may set: {name, type, unit, start, min, max, description}."""
    plant = read_fmu(plant_fmu, f"--plant {plant_fmu}")
    fed = {v.name for v in read_fmu(controller_fmu, f"--controller {controller_fmu}").modelVariables
           if v.causality == "output"}
    offered = []
    for v in plant.modelVariables:
        if v.causality != "input" or v.name in fed or v.type not in ("Real", "Integer", "Boolean"):
            continue
        offered.append({"name": v.name, "type": v.type, "unit": getattr(v, "unit", None) or "", "start": _start(v),
                        "min": _bound(v.min), "max": _bound(v.max), "description": v.description or ""})
    return offered


def _bound(x):
    return None if x is None else float(x)


def _start(v):
    if v.start is None:
        return None
    if v.type == "Boolean":
        return str(v.start).lower() in ("true", "1")
    return float(v.start)


def named_casualties(inputs: list[dict]) -> list[dict]:
    """The named casualties (drills.CASUALTIES) this plant can suffer: those whose inputs it offers."""
    offered = {i["name"] for i in inputs}
    return [{"name": c.name, "title": c.title, "rate": c.name == "flooding"}
            for c in drills.CASUALTIES.values() if set(c.needs()) <= offered | {c.order}]


def parse(text: str, sessions, inputs: list[dict]) -> Message:
    """A checked instructor message: inject {session, input, value, at_s?}, casualty {session, name, at_s?,
    rate_kg_s? (flooding)}, clear {session}, end {session}."""
    import json
    if not isinstance(text, str):
        raise Refused("binary frames are not accepted; send JSON text")
    if len(text.encode("utf-8", "surrogatepass")) > MAX_FRAME_BYTES:
        raise Refused(f"message too big (at most {MAX_FRAME_BYTES} bytes)")
    try:
        data = json.loads(text)
    except ValueError as exc:
        raise Refused(f"not JSON: {exc}") from None
    if not isinstance(data, dict) or data.get("type") not in ("inject", "casualty", "clear", "end"):
        raise Refused("type: must be inject, casualty, clear or end", "type")
    allowed = {"inject": {"type", "session", "input", "value", "at_s"},
               "casualty": {"type", "session", "name", "at_s", "rate_kg_s"}}.get(data["type"], {"type", "session"})
    for name in data:
        if name not in allowed:
            raise Refused(f"{str(name)[:24]}: not a field of a {data['type']!r} message", str(name)[:24])
    session = data.get("session")
    if not isinstance(session, str) or session not in sessions:
        raise Refused(f"session: {quote(session)} is not a live session", "session")
    fields = {"session": session}
    if data["type"] == "inject":
        by_name = {i["name"]: i for i in inputs}
        spec = by_name.get(data.get("input"))
        if spec is None:
            raise Refused(f"input: {quote(data.get('input'))} is not a casualty input of this plant "
                          f"(offered: {', '.join(by_name) or 'none'})", "input")
        fields["input"] = spec["name"]
        fields["value"] = _value(spec, data.get("value"))
        fields["at_s"] = _at(data.get("at_s"))
    elif data["type"] == "casualty":
        known = {c["name"]: c for c in named_casualties(inputs)}
        name = data.get("name")
        if not isinstance(name, str) or name not in known:
            raise Refused(f"name: {quote(name)} is not a casualty of this plant (known: {', '.join(known) or 'none'})",
                          "name")
        casualty = drills.CASUALTIES[name]
        if "rate_kg_s" in data:
            if name != "flooding":
                raise Refused(f"rate_kg_s: only the flooding casualty takes a rate, not {name}", "rate_kg_s")
            spec = next(i for i in inputs if i["name"] == "flooding_rate")
            try:
                rate = _value(dict(spec, name="the flooding rate"), data["rate_kg_s"])
            except Refused as exc:
                raise Refused(exc.message.replace("value: ", "rate_kg_s: ", 1), "rate_kg_s") from None
            casualty = drills.flooding(rate)
        fields["casualty"] = casualty
        fields["at_s"] = _at(data.get("at_s"))
    return Message(data["type"], fields)


def _at(at):
    if at is not None and (isinstance(at, bool) or not isinstance(at, (int, float))
                           or (isinstance(at, float) and not math.isfinite(at)) or not 0 <= at <= MAX_DURATION):
        raise Refused(f"at_s: {quote(at)} is not a simulated time in 0..{MAX_DURATION:g} s (or null: now)", "at_s")
    return None if at is None else float(at)


def _value(spec: dict, value):
    name = spec["name"]
    if spec["type"] == "Boolean":
        if not isinstance(value, bool):
            raise Refused(f"value: {name} is a Boolean; must be true or false, got {json_type(value)}", "value")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            (isinstance(value, float) and not math.isfinite(value)):
        raise Refused(f"value: {name} takes a finite number, got {json_type(value)}", "value")
    low = -math.inf if spec["min"] is None else spec["min"]
    high = math.inf if spec["max"] is None else spec["max"]
    if not low <= value <= high:
        raise Refused(f"value: {quote(value)} is outside {name}'s {low:g}..{high:g} {spec['unit']}", "value")
    if spec["type"] == "Integer":
        if value != int(value):
            raise Refused(f"value: {name} takes a whole number, got {quote(value)}", "value")
        return int(value)
    return float(value)
