"""Scenario files: the bundled ones, TOML (with extends) and card decks, read and checked once."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from fmu_common import thesis
from fmu_common.files import parse_toml as _parse_toml, read_text
from fmu_common.units import DEG, FT
from orchestrator.scenario.cards import parse_cards
from orchestrator.scenario.checks import ScenarioError, _boolean, _number, check_duration, check_name
from orchestrator.scenario.model import COMMANDS, DEFAULT_INITIAL, OUT_OF_TRIM_KEYS, SWITCHES, Change, Scenario
from orchestrator.scenario.sea import _sea_and_sensors

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "scenarios"
MAX_EXTENDS = 32         # files in one chain of extends (the bundled chains: at most 3)


def bundled_scenarios() -> dict[str, Path]:
    return {p.stem: p for p in sorted(SCENARIO_DIR.glob("*.toml"))}


def load_scenario(spec: str | Path, duration: float | None = None, duration_from: str = "duration") -> Scenario:
    """A bundled scenario name, a .toml scenario file or a .cards deck (default initial state).

    `duration` (s) replaces the scenario's; an unusable one raises ScenarioError naming `duration_from`."""
    text = str(spec)
    bundled = bundled_scenarios()
    if text in bundled:
        path = bundled[text]
    else:
        path = Path(text)
        if not path.exists():   # anything else there (a folder, a FIFO, a device) _read refuses, naming it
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
    return read_text(path, str(path), ScenarioError)


_SCENARIO_KEYS = {"name", "description", "duration_s", "sample_period_s", "error_limiter", "plane_limits",
                  "thesis_figure", "extends", "sea_state", "wave_seed", "sea_heading", "sensor_noise",
                  "rate_estimator", "settling_allowance_s", *SWITCHES}
# [scenario] keys a scenario does not take from the one it extends: its own identity
_NOT_INHERITED = {"name", "thesis_figure", "extends"}
_CHANGE_KEYS = ("change", "cards", "cards_file")
_INITIAL_KEYS = {"depth_ft", "speed_ftps", "heading_deg", *(k for k, _, _ in COMMANDS.values()), *OUT_OF_TRIM_KEYS}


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


def _toml(text: str, where: str) -> dict:
    return _parse_toml(text, where, ScenarioError)


def _extended(data: dict, where: str, chain: tuple[Path, ...]) -> dict:
    """`data` with what its [scenario] extends = "base" brings in: the base's tables key by key under this
    file's (except name and thesis_figure), its command changes unless this file gives its own. `chain`:
    the files on the way here, to refuse a cycle."""
    head = data.get("scenario")
    if not isinstance(head, dict) or "extends" not in head:
        return data
    base_name = head["extends"]
    here = f"{where}: [scenario] extends = {base_name!r}"
    if not isinstance(base_name, str) or not base_name:
        raise ScenarioError(f"{here}: must be a bundled scenario name or a .toml file")
    bundled = bundled_scenarios()
    path = bundled.get(base_name) or (Path(where).parent / base_name)
    if not path.exists() or path.suffix != ".toml":   # not a regular file: _read names what it is
        raise ScenarioError(f"{here}: no bundled scenario of that name and no .toml file of that name beside "
                            f"{Path(where).name}; bundled: {', '.join(bundled)}")
    if path.resolve() in chain:
        names = " -> ".join(p.name for p in (*chain, path.resolve()))
        raise ScenarioError(f"{here}: a cycle: {names}")
    if len(chain) >= MAX_EXTENDS:   # each level is a recursion: a chain of thousands would overflow the stack
        raise ScenarioError(f"{here}: more than {MAX_EXTENDS} files extend one another")
    base = _extended(_toml(_read(path), str(path)), str(path), (*chain, path.resolve()))
    _scenario(base, str(path))   # a mistake in the base is reported against the base's file
    if "cards_file" in base:   # relative to the file that names it
        base["cards_file"] = str(path.parent / base["cards_file"])
    merged = {k: v for k, v in base.items() if not (k in _CHANGE_KEYS and any(c in data for c in _CHANGE_KEYS))}
    for key, value in data.items():
        below = merged.get(key)
        merged[key] = {**below, **value} if isinstance(value, dict) and isinstance(below, dict) else value
    inherited = {k: v for k, v in base.get("scenario", {}).items() if k not in _NOT_INHERITED} \
        if isinstance(base.get("scenario"), dict) else {}
    merged["scenario"] = {**inherited, **{k: v for k, v in head.items() if k != "extends"}}
    return merged


def parse_toml(text: str, where: str) -> Scenario:
    return _scenario(_extended(_toml(text, where), where, (Path(where).resolve(),)), where)


def _scenario(data: dict, where: str) -> Scenario:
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
    initial, depth, speed, heading = _initial(where, data)
    out_of_trim = out_of_trim_fields(f"{where}: [initial]", data.get("initial", {}))
    changes = _changes(where, data, duration)
    for key in SWITCHES:
        initial[key] = _boolean(f"{where}: [scenario]", key, head.get(key, False))
    if initial["heading_autopilot"] and any("rudder" in c.values for c in changes):
        raise ScenarioError(f"{where}: [[change]] rudder_deg: with [scenario] heading_autopilot = true the "
                            "autopilot steers the rudder; order a heading (ordered_heading_deg) instead")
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
        source=where, thesis_figure=figure, initial_heading=heading, **out_of_trim,
        **_sea_and_sensors(f"{where}: [scenario]", head))


def _initial(where: str, data: dict) -> tuple[dict, float, float, float | None]:
    """[initial]: (the commands at t = 0 in SI, the initial depth (m), the initial speed (m/s), the initial
    heading (rad) or None)."""
    initial_table = data.get("initial", {})
    if not isinstance(initial_table, dict):
        raise ScenarioError(f"{where}: [initial] must be a table")
    for key in initial_table:
        if key not in _INITIAL_KEYS:
            raise ScenarioError(f"{where}: [initial] {key}: unknown key")
    initial = dict(DEFAULT_INITIAL)
    initial.update(_commands(f"{where}: [initial]", initial_table, {"depth_ft", "speed_ftps", "heading_deg",
                                                                     *OUT_OF_TRIM_KEYS}))
    heading = None
    if "heading_deg" in initial_table:
        heading = _number(f"{where}: [initial]", "heading_deg", initial_table["heading_deg"])
        if not -360.0 <= heading <= 360.0:
            raise ScenarioError(f"{where}: [initial] heading_deg = {heading:g}: outside -360..360 deg")
        heading *= DEG
        if "ordered_heading_deg" not in initial_table:
            initial["ordered_heading"] = heading
    depth = _number(f"{where}: [initial]", "depth_ft", initial_table.get("depth_ft", thesis.TRIM_DEPTH_FT)) * FT
    speed = _number(f"{where}: [initial]", "speed_ftps", initial_table.get("speed_ftps", thesis.TRIM_SPEED_FTPS)) * FT
    if "ordered_depth_ft" not in initial_table:
        initial["ordered_depth"] = depth
    if "command_speed_ftps" not in initial_table:
        initial["command_speed"] = speed
    return initial, depth, speed, heading


def out_of_trim_fields(where: str, table: dict) -> dict:
    """The Scenario fields (SI) of [initial] excess_weight_lb (positive heavy) and excess_moment_ftlb
    (positive bow heavy), each a finite number within the plant's bound."""
    out = {}
    for key, (name, factor, unit, largest) in OUT_OF_TRIM_KEYS.items():
        if key in table:
            value = _number(where, key, table[key])
            if abs(value * factor) > largest:
                raise ScenarioError(f"{where}: {key} = {value!r}: outside +-{largest / factor:.6g} (the plant's "
                                    f"bound, +-{largest:g} {unit})")
            out[name] = value * factor
    return out


def _changes(where: str, data: dict, duration: float) -> list[Change]:
    """The command changes: [[change]] tables, cards or a cards_file (one of them)."""
    if sum(k in data for k in ("change", "cards", "cards_file")) > 1:
        raise ScenarioError(f"{where}: give command changes as [[change]], cards or cards_file, not several")
    for key in ("cards", "cards_file"):
        if key in data and not isinstance(data[key], str):
            raise ScenarioError(f"{where}: {key}: must be a string")
    if not isinstance(data.get("change", []), list):
        raise ScenarioError(f"{where}: change: write each change as a [[change]] table")
    changes = []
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
        deck_path = Path(where).parent / data["cards_file"]   # an absolute path (from a base) stays
        try:
            deck = _read(deck_path)
        except ScenarioError as exc:
            raise ScenarioError(f"{where}: cards_file = {data['cards_file']!r}: {exc}") from None
        changes = list(parse_cards(deck, str(deck_path), duration))
    return changes
