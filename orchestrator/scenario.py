"""Scenarios: what a run commands and when, read from TOML or from the thesis's own card deck (Figure 6).

Scenario files and cards keep the thesis's units (ft, ft/s, deg, s); conversion to SI happens here, once.

TOML (see orchestrator/scenarios/*.toml):

    [scenario]  name, description, duration_s, sample_period_s, error_limiter, plane_limits, thesis_figure
                (the thesis's figure group of the run: 10 for Figs. 10.1-10.5); the sea, the sensors and the
                rate estimator: sea_state (0, 2-8), wave_seed, sea_heading, sensor_noise, rate_estimator (see
                SEA_HEADINGS, DEFAULT_SENSOR_NOISE); settling_allowance_s (the summary's measuring window);
                extends = "base" (a bundled name or a .toml file beside this one: its keys, this file's win)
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
from dataclasses import dataclass, field, replace
from pathlib import Path

from controller_fmu.channels import RateEstimator
from fmu_common import thesis
from fmu_common.errors import InputError
from fmu_common.files import parse_toml as _parse_toml, read_text
from fmu_common.units import DEG, FT
from plant_fmu.seaway import SEA_STATES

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
MAX_EXTENDS = 32         # files in one chain of extends (the bundled chains: at most 3)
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


# sea_heading names -> where the waves come FROM, off the bow, clockwise (deg): relative to the boat's
# initial heading, so a head sea stays a head sea whatever the scenario's [plant] initial_heading
SEA_HEADINGS = {"head": 0.0, "bow": 45.0, "beam": 90.0, "quartering": 135.0, "following": 180.0}
DEFAULT_WAVE_SEED = 1    # the plant's own default (plant_fmu/variables.py wave_seed)
DEFAULT_SETTLING_ALLOWANCE = 150.0   # s: the 60 ft depth change settles in 116 s (docs/orchestrator.md)


@dataclass(frozen=True)
class SensorNoise:
    """White noise (standard deviations) and constant biases on the plant's measured depth and pitch (SI)."""

    depth: float = 0.0        # m
    pitch: float = 0.0        # rad
    depth_bias: float = 0.0   # m
    pitch_bias: float = 0.0   # rad
    seed: int = 1


# sensor_noise = true: our choice, not a measured sensor. Depth 0.1 ft (1.2 in, about one LSB of the
# thesis's 1-inch depth A/D): the accuracy class of a quartz pressure depth gauge, 0.01 % of a 1000 ft
# range. Pitch 0.05 deg: the accuracy class of a ship's gyro / inertial attitude reference. No biases: a
# bias is a calibration error a scenario states on purpose.
DEFAULT_SENSOR_NOISE = SensorNoise(depth=0.1 * FT, pitch=0.05 * DEG)
# sensor_noise table key -> (SensorNoise field, factor to SI)
_NOISE_KEYS = {"depth_ft": ("depth", FT), "pitch_deg": ("pitch", DEG), "depth_bias_ft": ("depth_bias", FT),
               "pitch_bias_deg": ("pitch_bias", DEG), "seed": ("seed", 1)}
# the scenario options a run delivers only when the scenario uses them -> the [scenario] key that sets
# them (orchestrator.connections.OPTIONAL_OPTIONS routes them; an error names the key)
OPTION_KEYS = {"sea_state": "sea_state", "wave_seed": "wave_seed", "wave_direction": "sea_heading",
               "depth_noise": "sensor_noise", "pitch_noise": "sensor_noise", "depth_bias": "sensor_noise",
               "pitch_bias": "sensor_noise", "noise_seed": "sensor_noise", "rate_estimator": "rate_estimator"}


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
    sea_state: int = 0                  # 0 calm, 2-8 (plant_fmu.seaway.SEA_STATES)
    wave_seed: int = DEFAULT_WAVE_SEED
    sea_heading: float = 0.0            # rad: waves come from this far off the bow, clockwise (0 head)
    sensor_noise: SensorNoise | None = None
    rate_estimator: str = RateEstimator.LSQ5.value
    settling_allowance: float = DEFAULT_SETTLING_ALLOWANCE   # s after the last order: the summary's window

    def options(self) -> dict[str, float | bool | int | str]:
        """The values a master sets as FMU parameters before initialisation (SI), by option name
        (orchestrator.connections.DEFAULT_OPTIONS says where each goes). The sea, the sensor noise and the
        rate estimator only when the scenario uses them (OPTION_KEYS): a run in calm water with exact
        sensors needs no FMU to have those parameters."""
        options = {"error_limiter": self.error_limiter, "plane_limits": self.plane_limits,
                   "initial_depth": self.initial_depth, "initial_speed": self.initial_speed,
                   "sample_period": self.sample_period}
        if self.sea_state:
            heading = self.plant_parameters.get("initial_heading", 0.0)
            heading = heading if isinstance(heading, (int, float)) else 0.0   # check_parameters refuses it
            options.update(sea_state=self.sea_state, wave_seed=self.wave_seed,
                           wave_direction=(heading + self.sea_heading) % (2 * math.pi))
        if self.sensor_noise is not None:
            n = self.sensor_noise
            options.update(depth_noise=n.depth, pitch_noise=n.pitch, depth_bias=n.depth_bias,
                           pitch_bias=n.pitch_bias, noise_seed=n.seed)
        if self.rate_estimator != RateEstimator.LSQ5.value:
            options["rate_estimator"] = self.rate_estimator
        return options

    def measuring_window_start(self) -> float:
        """s: where the summary's RMS errors and plane activity start: the last depth or pitch order
        change (0 without one) plus the settling allowance."""
        last = max((c.time for c in self.changes if {"ordered_depth", "ordered_pitch"} & set(c.values)),
                   default=0.0)
        return last + self.settling_allowance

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
    for _name, first, last, target, kind in CARD_FIELDS[1:]:
        width = last - first + 1
        v = values[target]
        out += f"{int(v):{width}d}" if kind is int else f"{v / CARD_FACTORS[target]:{width}.4f}"
    return out


# ---------------------------------------------------------------- TOML
_SCENARIO_KEYS = {"name", "description", "duration_s", "sample_period_s", "error_limiter", "plane_limits",
                  "thesis_figure", "extends", "sea_state", "wave_seed", "sea_heading", "sensor_noise",
                  "rate_estimator", "settling_allowance_s"}
# [scenario] keys a scenario does not take from the one it extends: its own identity
_NOT_INHERITED = {"name", "thesis_figure", "extends"}
_CHANGE_KEYS = ("change", "cards", "cards_file")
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


def _sea_heading(where: str, value) -> float:
    """rad from a sea_heading name or a number of degrees off the bow (where the waves come from)."""
    if isinstance(value, str) and value in SEA_HEADINGS:
        return SEA_HEADINGS[value] * DEG
    if isinstance(value, (int, float)) and not isinstance(value, bool) and -360.0 <= value <= 360.0:
        return float(value) * DEG
    raise ScenarioError(f"{where} sea_heading = {value!r}: give one of {', '.join(map(repr, SEA_HEADINGS))} "
                        f"or the degrees off the bow, clockwise, the waves come from (-360 to 360)")


def _sensor_noise(where: str, value) -> SensorNoise | None:
    key = f"{where} sensor_noise"
    if isinstance(value, bool):
        return DEFAULT_SENSOR_NOISE if value else None
    if not isinstance(value, dict):
        raise ScenarioError(f"{key} = {value!r}: give true, false or a table with "
                            f"{', '.join(_NOISE_KEYS)}")
    fields = {}
    for name, raw in value.items():
        if name not in _NOISE_KEYS:
            raise ScenarioError(f"{key}: unknown key {name!r} (known: {', '.join(_NOISE_KEYS)})")
        target, factor = _NOISE_KEYS[name]
        if target == "seed":
            if isinstance(raw, bool) or not isinstance(raw, int) or not 0 <= raw <= 2**31 - 1:
                raise ScenarioError(f"{key}.seed = {raw!r}: must be an integer in 0..2147483647")
            fields[target] = raw
            continue
        number = _number(key, name, raw)
        if target in ("depth", "pitch") and number < 0:
            raise ScenarioError(f"{key}.{name} = {raw!r}: a standard deviation must not be negative")
        fields[target] = number * factor
    noise = SensorNoise(**fields)
    if not (noise.depth or noise.pitch or noise.depth_bias or noise.pitch_bias):
        raise ScenarioError(f"{key}: every level is 0; give depth_ft, pitch_deg, depth_bias_ft or "
                            f"pitch_bias_deg, or write sensor_noise = false")
    return noise


def _sea_and_sensors(where: str, head: dict) -> dict:
    """The Scenario fields of [scenario] sea_state, wave_seed, sea_heading, sensor_noise, rate_estimator,
    settling_allowance_s, checked."""
    out = {}
    if "sea_state" in head:
        code = _number(where, "sea_state", head["sea_state"], int)
        if code != 0 and code not in SEA_STATES:
            raise ScenarioError(f"{where} sea_state = {code}: use 0 (calm) or {min(SEA_STATES)}-"
                                f"{max(SEA_STATES)} (Bales 1983; code 1 has no period in the table: give "
                                f"[plant] significant_wave_height and peak_period)")
        out["sea_state"] = code
    for key in ("wave_seed", "sea_heading"):
        if key in head and not out.get("sea_state"):
            raise ScenarioError(f"{where} {key}: means nothing in calm water; give sea_state (2-8) too")
    if "wave_seed" in head:
        seed = _number(where, "wave_seed", head["wave_seed"], int)
        if not 0 <= seed <= 2**31 - 1:
            raise ScenarioError(f"{where} wave_seed = {seed}: must be in 0..2147483647")
        out["wave_seed"] = seed
    if "sea_heading" in head:
        out["sea_heading"] = _sea_heading(where, head["sea_heading"])
    if "sensor_noise" in head:
        out["sensor_noise"] = _sensor_noise(where, head["sensor_noise"])
    if "rate_estimator" in head:
        known = [e.value for e in RateEstimator]
        if head["rate_estimator"] not in known:
            raise ScenarioError(f"{where} rate_estimator = {head['rate_estimator']!r}: use one of "
                                f"{', '.join(map(repr, known))}")
        out["rate_estimator"] = head["rate_estimator"]
    if "settling_allowance_s" in head:
        allowance = _number(where, "settling_allowance_s", head["settling_allowance_s"])
        if allowance < 0:
            raise ScenarioError(f"{where} settling_allowance_s = {allowance}: must not be negative")
        out["settling_allowance"] = allowance
    return out


SEA_AND_SENSOR_KEYS = ("sea_state", "wave_seed", "sea_heading", "sensor_noise", "rate_estimator")


def with_sea_and_sensors(base: Scenario, fields: dict, where: str) -> Scenario:
    """`base` with [scenario]-style sea, sensor and estimator keys (SEA_AND_SENSOR_KEYS) replaced, checked
    as in a scenario file (a sweep varies them); the base's sea state stands unless `fields` gives one."""
    head = dict(fields)
    if "sea_state" not in head and base.sea_state:
        head["sea_state"] = base.sea_state
    return replace(base, **_sea_and_sensors(where, head))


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
        deck_path = Path(where).parent / data["cards_file"]   # an absolute path (from a base) stays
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
        source=where, thesis_figure=figure, **_sea_and_sensors(f"{where}: [scenario]", head))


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
        check_range(where, role, v, value)


def check_range(where: str, role: str, variable, value) -> None:
    """A number against the minimum and maximum the FMU declares for `variable` (an fmpy ScalarVariable);
    ScenarioError naming `where` outside them. The FMU would refuse it too, but only once it runs."""
    if variable.type not in ("Real", "Integer") or isinstance(value, bool) or not isinstance(value, (int, float)):
        return
    unit = f" {variable.unit}" if variable.unit not in (None, "", "1") else ""
    for bound, beyond, side in ((variable.min, lambda b: value < b, "below"),
                                (variable.max, lambda b: value > b, "above")):
        if bound is not None and beyond(float(bound)):
            raise ScenarioError(f"{where} = {value!r}{unit}: {side} the {role} FMU's "
                                f"{'minimum' if side == 'below' else 'maximum'}, {float(bound):g}{unit}")
