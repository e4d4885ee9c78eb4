"""Scenarios: what a run commands and when, read from TOML or from the thesis's own card deck (Figure 6).

Scenario files and cards keep the thesis's units (ft, ft/s, deg, s); conversion to SI happens here, once.

TOML (see orchestrator/scenarios/*.toml):

    [scenario]  name, description, duration_s, sample_period_s, error_limiter, plane_limits, thesis_figure
                (the thesis's figure group of the run: 10 for Figs. 10.1-10.5)
    [initial]   depth_ft, speed_ftps, and the command values at t = 0: command_speed_ftps, ordered_depth_ft,
                ordered_pitch_deg, rudder_deg, c1, c2, iw1, iw2
    [[change]]  time_s and any of the command keys: the new value from that time on
    cards = '''...'''  or  cards_file = "deck.cards"   (instead of [[change]]: Figure-6 cards)
    [plant] / [controller]  extra FMU parameters by name (SI values), e.g. vehicle = "healey-lienard-sdv"

Cards (Figure 6 of the thesis), one per command change, fixed columns:
TT 1-10, UC 11-20, ZORD 21-30, PORD 31-40, DRORD 41-50, C1 51-60, C2 61-70 (F10.4), IW1 71-75, IW2 76-80
(I5); units s, ft/s, ft, deg, deg. Fortran rules: a blank field reads as 0, an F10.4 field without a
decimal point has 4 implied decimals. A card sets every command; a card whose TT lies outside
[0, duration] means no change. Our extensions: blank lines and lines starting with '#' are skipped.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

from fmu_common import thesis
from fmu_common.errors import InputError
from fmu_common.units import DEG, FT
SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"

# command name -> (TOML key, factor to SI, kind)
COMMANDS: dict[str, tuple[str, float, type]] = {
    "command_speed": ("command_speed_ftps", FT, float),
    "ordered_depth": ("ordered_depth_ft", FT, float),
    "ordered_pitch": ("ordered_pitch_deg", DEG, float),
    "rudder": ("rudder_deg", DEG, float),
    "c1": ("c1", 1.0, float),
    "c2": ("c2", 1.0, float),
    "iw1": ("iw1", 1, int),
    "iw2": ("iw2", 1, int),
}

# Figure 6 columns: (field, first column, last column (1-based, inclusive), command or "time", kind)
CARD_FIELDS = (
    ("TT", 1, 10, "time", float), ("UC", 11, 20, "command_speed", float),
    ("ZORD", 21, 30, "ordered_depth", float), ("PORD", 31, 40, "ordered_pitch", float),
    ("DRORD", 41, 50, "rudder", float), ("C1", 51, 60, "c1", float), ("C2", 61, 70, "c2", float),
    ("IW1", 71, 75, "iw1", int), ("IW2", 76, 80, "iw2", int),
)
CARD_FACTORS = {"time": 1.0, **{name: f for name, (_, f, _) in COMMANDS.items()}}


MAX_DURATION = 86400.0   # s: a day of simulated time (the thesis's runs: thesis.RUN_DURATION)
MAX_STEPS = 200_000      # communication points a run records (a day at the thesis's sample period)
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9._+-]{0,99}")


class ScenarioError(InputError):
    """A scenario file or card deck is unusable; the message names the file, line, column and field."""


def check_duration(duration, sample_period: float, where: str) -> float:
    """`duration` (s) as a float if a run can have it; else ScenarioError naming `where`."""
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not math.isfinite(duration) \
            or not 0 < duration <= MAX_DURATION:
        raise ScenarioError(f"{where}: {duration!r}: the duration must be a number of seconds in "
                            f"(0, {MAX_DURATION:.0f}] s")
    steps = duration / sample_period
    if abs(steps - round(steps)) > 1e-9 * steps:
        raise ScenarioError(f"{where}: {duration!r} s is not a whole number of sample periods "
                            f"({sample_period} s)")
    if round(steps) > MAX_STEPS:
        raise ScenarioError(f"{where}: {duration!r} s is {round(steps)} sample periods of {sample_period} s; "
                            f"a run records at most {MAX_STEPS}")
    return float(duration)


def check_name(name, where: str) -> str:
    """A scenario name names its output files (<name>.csv ...): it must be a plain file stem."""
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise ScenarioError(f"{where}: {name!r} is not a plain file name (letters, digits and . _ + -, "
                            f"not starting with . + -, at most 100 characters); it names the output files")
    return name


def _boolean(where: str, key: str, value) -> bool:
    if not isinstance(value, bool):
        raise ScenarioError(f"{where} {key} = {value!r}: must be true or false (a TOML boolean, no quotes)")
    return value


@dataclass(frozen=True)
class Change:
    """New command values (SI) from `time` (s) on; absent commands keep their value."""

    time: float
    values: dict[str, float | int]


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    duration: float            # s
    sample_period: float       # s
    initial_depth: float       # m
    initial_speed: float       # m/s
    initial: dict[str, float | int]  # command values at t = 0 (SI)
    changes: tuple[Change, ...]
    error_limiter: bool = True
    plane_limits: bool = True
    plant_parameters: dict = field(default_factory=dict)
    controller_parameters: dict = field(default_factory=dict)
    source: str = ""
    thesis_figure: int | None = None   # the thesis's figures k.1-k.5 show this run (plots say k.n)

    def options(self) -> dict[str, float | bool]:
        """The values a master sets as FMU parameters before initialisation (SI), by option name
        (orchestrator.connections.DEFAULT_OPTIONS says where each goes)."""
        return {"error_limiter": self.error_limiter, "plane_limits": self.plane_limits,
                "initial_depth": self.initial_depth, "initial_speed": self.initial_speed,
                "sample_period": self.sample_period}

    def commands_at(self, t: float) -> dict[str, float | int]:
        """Every command's value at time t (s)."""
        values = dict(self.initial)
        for change in self.changes:
            if change.time <= t + 1e-9:
                values.update(change.values)
        return values


DEFAULT_INITIAL = {
    "command_speed": thesis.TRIM_SPEED, "ordered_depth": thesis.TRIM_DEPTH, "ordered_pitch": 0.0, "rudder": 0.0,
    "c1": thesis.NOMINAL_CONTROL_WEIGHT, "c2": thesis.NOMINAL_CONTROL_WEIGHT,
    "iw1": thesis.NOMINAL_WEIGHT_SELECTOR, "iw2": thesis.NOMINAL_WEIGHT_SELECTOR,
}


def bundled_scenarios() -> dict[str, Path]:
    return {p.stem: p for p in sorted(SCENARIO_DIR.glob("*.toml"))}


def trim_scenario(sample_period: float = thesis.SAMPLE_PERIOD, duration: float = 300.0) -> Scenario:
    """The default system as it stands: trimmed (fmu_common.thesis), the thesis's default orders
    (DEFAULT_INITIAL), nothing changing. What system descriptions bind the unconnected inputs to."""
    return Scenario(name="trim", description=f"trimmed at {thesis.TRIM_DEPTH_FT:g} ft, "
                    f"{thesis.TRIM_SPEED_FTPS} ft/s, no order changes",
                    duration=duration, sample_period=sample_period, initial_depth=thesis.TRIM_DEPTH,
                    initial_speed=thesis.TRIM_SPEED, initial=dict(DEFAULT_INITIAL), changes=())


def load_scenario(spec: str | Path, duration: float | None = None, duration_from: str = "duration") -> Scenario:
    """A bundled scenario name, a .toml scenario file or a .cards deck (default initial state).

    `duration` (s) replaces the scenario's; an unusable one raises ScenarioError naming `duration_from`."""
    text = str(spec)
    bundled = bundled_scenarios()
    if text in bundled:
        path = bundled[text]
    else:
        path = Path(text)
        if not path.is_file():
            raise ScenarioError(f"scenario {text!r}: no bundled scenario of that name and no such file; "
                                f"bundled: {', '.join(bundled)}")
    if path.suffix == ".cards":
        deck = _read(path)
        total = (check_duration(duration, thesis.SAMPLE_PERIOD, duration_from) if duration is not None
                 else thesis.RUN_DURATION)
        changes = parse_cards(deck, str(path), total)
        name = check_name(path.stem, f"{path}: the scenario's name (the file name)")
        scenario = Scenario(name=name, description=f"card deck {path.name}", duration=total,
                            sample_period=thesis.SAMPLE_PERIOD, initial_depth=thesis.TRIM_DEPTH,
                            initial_speed=thesis.TRIM_SPEED,
                            initial=dict(DEFAULT_INITIAL), changes=changes, source=str(path))
    else:
        scenario = parse_toml(_read(path), str(path))
        if duration is not None:
            scenario = replace(scenario, duration=check_duration(duration, scenario.sample_period,
                                                                 duration_from))
    return scenario


def _read(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: cannot read: {exc}") from None


# ---------------------------------------------------------------- cards
_FORTRAN_REAL = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([EeDd][+-]?\d+)?$")


def _card_real(text: str) -> float:
    s = text.strip()
    if not s:
        return 0.0  # Fortran: a blank field reads as zero
    if not _FORTRAN_REAL.match(s):
        raise ValueError(f"{s!r} is not a number")
    mantissa, _, exponent = s.upper().replace("D", "E").partition("E")
    value = float(mantissa) if "." in mantissa else int(mantissa) / 10 ** 4  # F10.4: implied decimals
    return value * 10 ** int(exponent) if exponent else value


def _card_int(text: str) -> int:
    s = text.strip()
    if not s:
        return 0
    if not re.match(r"^[+-]?\d+$", s):
        raise ValueError(f"{s!r} is not an integer")
    return int(s)


def parse_cards(deck: str, where: str, duration: float) -> tuple[Change, ...]:
    """Figure-6 cards -> changes (SI). Errors name file:line:columns and the field."""
    changes = []
    for number, raw in enumerate(deck.splitlines(), start=1):
        line = raw.rstrip("\n\r")
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        if "\t" in line:
            raise ScenarioError(f"{where}:{number}: a tab in a fixed-column card; use spaces")
        if len(line) > 80:
            raise ScenarioError(f"{where}:{number}:81: card longer than 80 columns ({len(line)})")
        line = line.ljust(80)
        values = {}
        for name, first, last, target, kind in CARD_FIELDS:
            text = line[first - 1:last]
            try:
                value = _card_real(text) if kind is float else _card_int(text)
            except ValueError as exc:
                raise ScenarioError(f"{where}:{number}:{first}-{last}: field {name}: {exc}") from None
            values[target] = value
        for name, first, last, target, _ in CARD_FIELDS:
            if target in ("iw1", "iw2") and not 1 <= values[target] <= 5:
                raise ScenarioError(f"{where}:{number}:{first}-{last}: field {name}: weight selector "
                                    f"{values[target]} outside 1..5")
        t = values.pop("time")
        if not 0.0 <= t <= duration:
            continue  # thesis: a TT outside [0, FINTIME] means no change
        changes.append(Change(t, {k: v * CARD_FACTORS[k] if isinstance(v, float) else v
                                  for k, v in values.items()}))
    return tuple(sorted(changes, key=lambda c: c.time))


def format_card(time_s: float, values: dict[str, float | int]) -> str:
    """One Figure-6 card from SI command values (used to write the bundled decks and in tests)."""
    out = f"{time_s:10.4f}"
    for name, first, last, target, kind in CARD_FIELDS[1:]:
        width = last - first + 1
        v = values[target]
        out += f"{int(v):{width}d}" if kind is int else f"{v / CARD_FACTORS[target]:{width}.4f}"
    return out


# ---------------------------------------------------------------- TOML
_SCENARIO_KEYS = {"name", "description", "duration_s", "sample_period_s", "error_limiter", "plane_limits",
                  "thesis_figure"}
_INITIAL_KEYS = {"depth_ft", "speed_ftps", *(k for k, _, _ in COMMANDS.values())}


def _number(where: str, key: str, value, kind=float):
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(f"{where}: {key}: must be an integer, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError(f"{where}: {key}: must be a finite number, got {value!r}")
    return float(value)


def _commands(where: str, table: dict, allowed_extra: set[str]) -> dict:
    by_key = {key: (name, factor, kind) for name, (key, factor, kind) in COMMANDS.items()}
    out = {}
    for key, value in table.items():
        if key in allowed_extra:
            continue
        if key not in by_key:
            raise ScenarioError(f"{where}: unknown key {key!r} (known: {', '.join(sorted(by_key))})")
        name, factor, kind = by_key[key]
        number = _number(where, key, value, kind)
        if name in ("iw1", "iw2") and not 1 <= number <= 5:
            raise ScenarioError(f"{where}: {key}: weight selector {number} outside 1..5")
        out[name] = number * factor if kind is float else number
    return out


def parse_toml(text: str, where: str) -> Scenario:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{where}: not valid TOML: {exc}") from None
    known = {"scenario", "initial", "change", "cards", "cards_file", "plant", "controller"}
    for key in data:
        if key not in known:
            raise ScenarioError(f"{where}: unknown section {key!r} (known: {', '.join(sorted(known))})")
    head = data.get("scenario")
    if not isinstance(head, dict):
        raise ScenarioError(f"{where}: [scenario] section missing")
    for key in head:
        if key not in _SCENARIO_KEYS:
            raise ScenarioError(f"{where}: [scenario] {key}: unknown key")
    for key in ("duration_s", "sample_period_s"):
        if key not in head:
            raise ScenarioError(f"{where}: [scenario] {key}: missing")
    duration = _number(f"{where}: [scenario]", "duration_s", head["duration_s"])
    period = _number(f"{where}: [scenario]", "sample_period_s", head["sample_period_s"])
    if duration <= 0 or period <= 0 or period > duration:
        raise ScenarioError(f"{where}: [scenario]: need 0 < sample_period_s <= duration_s")
    check_duration(duration, period, f"{where}: [scenario] duration_s")
    name = check_name(head.get("name", Path(where).stem),
                      f"{where}: [scenario] name" if "name" in head else f"{where}: the scenario's name "
                      f"(the file name; give [scenario] name)")
    if not isinstance(head.get("description", ""), str):
        raise ScenarioError(f"{where}: [scenario] description: must be a string")
    initial_table = data.get("initial", {})
    if not isinstance(initial_table, dict):
        raise ScenarioError(f"{where}: [initial] must be a table")
    for key in initial_table:
        if key not in _INITIAL_KEYS:
            raise ScenarioError(f"{where}: [initial] {key}: unknown key")
    initial = dict(DEFAULT_INITIAL)
    initial.update(_commands(f"{where}: [initial]", initial_table, {"depth_ft", "speed_ftps"}))
    depth = _number(f"{where}: [initial]", "depth_ft", initial_table.get("depth_ft", thesis.TRIM_DEPTH_FT)) * FT
    speed = _number(f"{where}: [initial]", "speed_ftps", initial_table.get("speed_ftps", thesis.TRIM_SPEED_FTPS)) * FT
    if "ordered_depth_ft" not in initial_table:
        initial["ordered_depth"] = depth
    if "command_speed_ftps" not in initial_table:
        initial["command_speed"] = speed

    if sum(k in data for k in ("change", "cards", "cards_file")) > 1:
        raise ScenarioError(f"{where}: give command changes as [[change]], cards or cards_file, not several")
    for key in ("cards", "cards_file"):
        if key in data and not isinstance(data[key], str):
            raise ScenarioError(f"{where}: {key}: must be a string")
    if not isinstance(data.get("change", []), list):
        raise ScenarioError(f"{where}: change: write each change as a [[change]] table")
    changes: list[Change] = []
    for i, entry in enumerate(data.get("change", []), start=1):
        here = f"{where}: [[change]] #{i}"
        if not isinstance(entry, dict) or "time_s" not in entry:
            raise ScenarioError(f"{here}: needs time_s")
        t = _number(here, "time_s", entry["time_s"])
        if not 0.0 <= t <= duration:
            raise ScenarioError(f"{here}: time_s = {t} s outside [0, duration_s]")
        changes.append(Change(t, _commands(here, entry, {"time_s"})))
    if "cards" in data:
        changes = list(parse_cards(data["cards"], f"{where} (cards)", duration))
    if "cards_file" in data:
        deck_path = Path(where).parent / data["cards_file"]
        try:
            deck = _read(deck_path)
        except ScenarioError as exc:
            raise ScenarioError(f"{where}: cards_file = {data['cards_file']!r}: {exc}") from None
        changes = list(parse_cards(deck, str(deck_path), duration))
    figure = head.get("thesis_figure")
    if figure is not None:
        figure = _number(f"{where}: [scenario]", "thesis_figure", figure, int)
    for section in ("plant", "controller"):
        if section in data and not isinstance(data[section], dict):
            raise ScenarioError(f"{where}: [{section}] must be a table of FMU parameters")
    return Scenario(
        name=name, description=head.get("description", ""),
        duration=duration, sample_period=period, initial_depth=depth, initial_speed=speed,
        initial=initial, changes=tuple(sorted(changes, key=lambda c: c.time)),
        error_limiter=_boolean(f"{where}: [scenario]", "error_limiter", head.get("error_limiter", True)),
        plane_limits=_boolean(f"{where}: [scenario]", "plane_limits", head.get("plane_limits", True)),
        plant_parameters=dict(data.get("plant", {})), controller_parameters=dict(data.get("controller", {})),
        source=where, thesis_figure=figure)


_FMU_TYPES = {"Real": "a number", "Integer": "an integer", "Enumeration": "an integer",
              "Boolean": "true or false (a TOML boolean, no quotes)", "String": "a string"}


def check_parameters(scenario: Scenario, role: str, variables: dict) -> None:
    """The scenario's [plant] or [controller] table against that FMU's variables ({name: fmpy
    ScalarVariable}): each key a parameter of the FMU, each value of its type; else ScenarioError."""
    table = scenario.plant_parameters if role == "plant" else scenario.controller_parameters
    parameters = sorted(n for n, v in variables.items() if v.causality == "parameter")
    for key, value in table.items():
        where = f"{scenario.source or scenario.name}: [{role}] {key}"
        v = variables.get(key)
        if v is None or v.causality != "parameter":
            what = f"has no parameter {key!r}" if v is None else f"has {key!r} as an {v.causality}"
            raise ScenarioError(f"{where}: the {role} FMU {what} (its parameters: {', '.join(parameters)})")
        ok = {"Real": isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value),
              "Integer": isinstance(value, int) and not isinstance(value, bool),
              "Enumeration": isinstance(value, int) and not isinstance(value, bool),
              "Boolean": isinstance(value, bool), "String": isinstance(value, str)}.get(v.type, False)
        if not ok:
            raise ScenarioError(f"{where} = {value!r}: must be {_FMU_TYPES.get(v.type, v.type)}: "
                                f"a {v.type} parameter of the {role} FMU")
