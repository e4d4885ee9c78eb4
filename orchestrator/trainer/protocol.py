"""Every message from the page, validated before anything acts on it (docs/trainer.md, "Protocol").

parse(text) returns a Message (type and its checked fields) or raises Refused naming the field; the server
answers a Refused with an "error" frame, logs it and goes on. Checked: the frame's size, JSON syntax, that it
is an object with a known `type`, no field beyond that type's, each field's JSON type (true/false is no
number), finite numbers, ranges, and the names of actions, modes and exercises.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

from orchestrator.trainer import session as s
from orchestrator.trainer.alarms import DepthLimits
from orchestrator.trainer.gain_computer import GAIN_SOURCES
from orchestrator.trainer.limits import ActuatorLimits

MAX_FRAME_BYTES = 4096   # the largest valid message is under 200 bytes
QUOTE_CHARS = 24         # a refused value is quoted this long at most (a 401-digit integer is not echoed)


class Refused(ValueError):
    """A client message that is not acted on; `field` names the culprit (None: the frame as a whole)."""

    def __init__(self, message: str, field: str | None = None):
        super().__init__(message)
        self.message, self.field = message, field


@dataclass(frozen=True)
class Message:
    type: str
    fields: dict


def quote(value) -> str:
    """A refused value as the reply quotes it: its repr, cut to QUOTE_CHARS (an integer says its digits)."""
    text = repr(value)
    if len(text) <= QUOTE_CHARS:
        return text
    if isinstance(value, int):
        return f"a {len(text.lstrip('-'))}-digit integer"
    return text[:QUOTE_CHARS - 1] + "…"


def _number(low: float, high: float):
    def check(name, value):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise Refused(f"{name}: must be a number, got {json_type(value)}", name)
        # a JSON integer is a Python int of any size: compared as it is, never made a float before it
        # is known to be in range (float(10**400) raises OverflowError)
        if isinstance(value, float) and not math.isfinite(value):
            raise Refused(f"{name}: must be finite", name)
        if not low <= value <= high:
            raise Refused(f"{name}: {quote(value)} is outside {low:g}..{high:g}", name)
        return float(value)
    return check


def _integer(low: int, high: int):
    def check(name, value):
        whole = isinstance(value, int) or (isinstance(value, float) and value.is_integer())
        if isinstance(value, bool) or not whole:
            raise Refused(f"{name}: must be a whole number, got {json_type(value)} {quote(value)}", name)
        if not low <= value <= high:
            raise Refused(f"{name}: {quote(value)} is outside {low}..{high}", name)
        return int(value)
    return check


def _boolean(name, value):
    if not isinstance(value, bool):
        raise Refused(f"{name}: must be true or false, got {json_type(value)}", name)
    return value


def _one_of(*choices):
    def check(name, value):
        if not isinstance(value, str) or value not in choices:
            raise Refused(f"{name}: {quote(value)} is not one of {', '.join(choices)}", name)
        return value
    return check


TRAINEE_MAX_CHARS = 40


def _trainee(name, value):
    if not isinstance(value, str):
        raise Refused(f"{name}: must be a string, got {json_type(value)}", name)
    text = value.strip()
    if not 1 <= len(text) <= TRAINEE_MAX_CHARS or not text.isprintable():
        got = f"{len(text)} characters" if text.isprintable() else "a control character"
        raise Refused(f"{name}: 1 to {TRAINEE_MAX_CHARS} printable characters, got {got}", name)
    return text


def exercise_name(known):
    """The check of an exercise's name among `known` (the names this plant can run)."""
    def check(name, value):
        if value is None:
            return None
        if not isinstance(value, str) or value not in known:
            raise Refused(f"{name}: {quote(value)} is not an exercise (known: {', '.join(known)}; null leaves one)",
                          name)
        return value
    return check


def limits(actuators: ActuatorLimits, depths: DepthLimits) -> dict:
    """The hello's `limits`: what the page may send, the actuators' data it draws, the vehicle's depth
    limits (ft, null where the vehicle gives none)."""
    return {**actuators.hello(), "test_depth_ft": depths.test_depth_ft,
            "collapse_depth_ft": depths.collapse_depth_ft, "sail_height_ft": depths.sail_height_ft,
            "speed_factor_min": s.SPEED_FACTOR_MIN,
            "speed_factor_max": s.SPEED_FACTOR_MAX, "depth_max_ft": s.ORDERED_DEPTH_MAX_FT,
            "pitch_max_deg": s.ORDERED_PITCH_MAX_DEG, "speed_max_ftps": s.SPEED_MAX_FTPS,
            "iw_min": s.IW_MIN, "iw_max": s.IW_MAX, "c_min": s.C_MIN, "c_max": s.C_MAX}


def schema(plane_limit_deg: float, exercises=None) -> dict[str, dict[str, tuple]]:
    """type -> {field: (checker, required)}; `exercises`: the names offered (default: every exercise)."""
    from orchestrator.trainer.exercises import EXERCISES
    plane = _number(-plane_limit_deg, plane_limit_deg)
    return {
        "control": {"action": (_one_of("play", "pause", "step", "reset"), True)},
        "speed": {"factor": (_number(s.SPEED_FACTOR_MIN, s.SPEED_FACTOR_MAX), True)},
        "mode": {"mode": (_one_of(*s.MODES), True)},
        "manual": {"stern_plane_deg": (plane, False), "bow_plane_deg": (plane, False),
                   "rudder_deg": (plane, False),
                   "command_speed_ftps": (_number(0.0, s.SPEED_MAX_FTPS), False)},
        "orders": {"ordered_depth_ft": (_number(0.0, s.ORDERED_DEPTH_MAX_FT), False),
                   "ordered_pitch_deg": (_number(-s.ORDERED_PITCH_MAX_DEG, s.ORDERED_PITCH_MAX_DEG), False)},
        "weights": {"iw1": (_integer(s.IW_MIN, s.IW_MAX), False), "iw2": (_integer(s.IW_MIN, s.IW_MAX), False),
                    "c1": (_number(s.C_MIN, s.C_MAX), False), "c2": (_number(s.C_MIN, s.C_MAX), False),
                    "error_limiter": (_boolean, False)},
        "exercise": {"name": (exercise_name(tuple(EXERCISES) if exercises is None else tuple(exercises)), True)},
        "trainee": {"name": (_trainee, True)},
        "laws": {"heading_autopilot": (_boolean, False), "trim_control": (_boolean, False),
                 "ordered_heading_deg": (_number(-360.0, 360.0), False)},
        "blow": {"on": (_boolean, True)},
        "gains": {"gain_source": (_one_of(*GAIN_SOURCES), True)},
    }


def parse(text: str | bytes, types: dict[str, dict[str, tuple]]) -> Message:
    """A checked Message from one WebSocket frame; Refused otherwise."""
    if isinstance(text, bytes):
        raise Refused("binary frames are not accepted; send JSON text")
    size = len(text.encode("utf-8", "surrogatepass"))
    if size > MAX_FRAME_BYTES:
        raise Refused(f"message too big ({size} bytes of UTF-8; at most {MAX_FRAME_BYTES} bytes)")
    try:
        data = json.loads(text, parse_constant=_no_constant)
    except (ValueError, RecursionError) as exc:
        raise Refused(f"not JSON: {exc}") from None
    if not isinstance(data, dict):
        raise Refused(f"a message must be a JSON object, got {json_type(data)}")
    kind = data.get("type")
    if not isinstance(kind, str) or kind not in types:
        raise Refused(f"type: {quote(kind)} is not a message type (known: {', '.join(types)})", "type")
    spec = types[kind]
    fields = {}
    for name, value in data.items():
        if name == "type":
            continue
        if name not in spec:
            shown = name if len(name) <= QUOTE_CHARS else name[:QUOTE_CHARS - 1] + "…"
            raise Refused(f"{shown}: not a field of a {kind!r} message (fields: {', '.join(spec) or 'none'})",
                          shown)
        fields[name] = spec[name][0](name, value)
    for name, (_, required) in spec.items():
        if required and name not in data:
            raise Refused(f"{name}: missing (a {kind!r} message needs it)", name)
    if not fields and not any(required for _, required in spec.values()):
        raise Refused(f"a {kind!r} message needs at least one of {', '.join(spec)}")
    return Message(kind, fields)


def _no_constant(name):
    raise ValueError(f"{name} is not a JSON number")


def json_type(value) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "an array"
    return "an object"
