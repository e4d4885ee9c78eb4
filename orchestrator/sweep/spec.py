"""A sweep spec (TOML): its sections and fields, checked once; the format is in the package docstring."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, replace
from pathlib import Path

from fmu_common.errors import InputError
from fmu_common.files import parse_toml, read_text
from orchestrator.report import Summary
from orchestrator.scenario import Scenario, bundled_scenarios, check_duration, load_scenario


class SpecError(InputError):
    """A sweep spec is unusable; the message names the file and the field."""


# field -> (kind, unit in the CSV); plant.* / controller.* take the FMU parameter's own type
SWEEP_FIELDS: dict[str, tuple[type, str]] = {
    "iw1": (int, "1"), "iw2": (int, "1"), "c1": (float, "1"), "c2": (float, "1"),
    "speed_ftps": (float, "ft/s"), "speed_kn": (float, "kn"), "depth_step_ft": (float, "ft"),
    # the scenario file's [scenario] keys, checked per run as a scenario file's are (scenario.py)
    "sea_state": (int, "1"), "wave_seed": (int, "1"), "sea_heading": (object, "deg"),
    "sensor_noise": (bool, "1"), "rate_estimator": (str, "1"),
    # the heading autopilot and the trim loop (issue 20): the [scenario] switches, the heading order change
    "heading_autopilot": (bool, "1"), "trim_control": (bool, "1"), "heading_step_deg": (float, "deg"),
    # the out-of-trim condition, the [initial] keys in their units (checked as in a scenario file)
    "excess_weight_lb": (float, "lb"), "excess_moment_ftlb": (float, "ft lb"),
}
_SECTIONS = {"sweep", "grid", "random", "cost"}
_SWEEP_KEYS = {"scenario", "duration_s", "description", "plots"}
MAX_RUNS = 1_000_000

# metrics beyond report.Summary: plane activity, the total travel of each plane (deg)
EXTRA_METRICS = (("stern_travel_deg", "deg"), ("bow_travel_deg", "deg"))


def _metric_unit(name: str) -> str:
    for suffix, unit in (("_ftps", "ft/s"), ("_degps", "deg/s"), ("_per_min", "1/min"), ("_ft", "ft"),
                         ("_deg", "deg"), ("_kg", "kg"), ("_s", "s")):
        if name.endswith(suffix):
            return unit
    return "T-states" if name == "max_cycles" else "1"


METRICS: tuple[tuple[str, str], ...] = tuple((f.name, _metric_unit(f.name))
                                              for f in dataclasses.fields(Summary)) + EXTRA_METRICS


@dataclass(frozen=True)
class Spec:
    path: Path
    text: str
    base: Scenario
    grid: dict[str, list]
    random: dict[str, tuple]        # field -> (low, high)
    count: int
    seed: int
    cost: dict[str, float]          # metric -> weight
    plots: tuple[str, ...] = ()     # metrics drawn as heatmaps over (iw1, iw2)

    @property
    def fields(self) -> list[str]:
        return list(self.grid) + [f for f in self.random if f not in self.grid]


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _check_field(where: str, name: str) -> None:
    role, dot, parameter = name.partition(".")
    if name in SWEEP_FIELDS or (dot and role in ("plant", "controller") and parameter):
        return
    raise SpecError(f"{where}: unknown field {name!r} (known: {', '.join(SWEEP_FIELDS)}, plant.NAME, "
                    f"controller.NAME)")


def _check_value(where: str, name: str, value) -> None:
    kind = SWEEP_FIELDS.get(name, (None, ""))[0]
    if kind is int and (isinstance(value, bool) or not isinstance(value, int)):
        raise SpecError(f"{where}: {value!r}: {name} takes integers")
    if kind is float and not _is_number(value):
        raise SpecError(f"{where}: {value!r}: {name} takes finite numbers")
    if kind is bool and not isinstance(value, bool):
        raise SpecError(f"{where}: {value!r}: {name} takes true or false")
    if kind is str and not isinstance(value, str):
        raise SpecError(f"{where}: {value!r}: {name} takes a string")
    if kind is object and not (isinstance(value, str) or _is_number(value)):
        raise SpecError(f"{where}: {value!r}: {name} takes a name or a number of degrees")
    if kind is None and not isinstance(value, (bool, int, float, str)):
        raise SpecError(f"{where}: {value!r}: an FMU parameter takes a number, boolean or string")


SWEEP_DIR = Path(__file__).resolve().parent.parent / "sweeps"


def load_spec(path: str | Path) -> Spec:
    """The spec at `path` or a bundled one by name (orchestrator/sweeps/), checked: SpecError (one line
    naming the file and field) if unusable."""
    path = Path(path)
    if not path.exists() and (SWEEP_DIR / f"{path}.toml").is_file():
        path = SWEEP_DIR / f"{path}.toml"
    text = read_text(path, str(path), SpecError)
    data = parse_toml(text, str(path), SpecError)
    for key in data:
        if key not in _SECTIONS:
            raise SpecError(f"{path}: unknown section [{key}] (known: {', '.join(sorted(_SECTIONS))})")
    for key in _SECTIONS:
        if key in data and not isinstance(data[key], dict):
            raise SpecError(f"{path}: [{key}] must be a table")
    head = data.get("sweep", {})
    for key in head:
        if key not in _SWEEP_KEYS:
            raise SpecError(f"{path}: [sweep] {key}: unknown key (known: {', '.join(sorted(_SWEEP_KEYS))})")
    base = _base_scenario(path, head)
    grid = _grid(path, data.get("grid", {}))
    ranges, count, seed = _random(path, dict(data.get("random", {})), grid)
    if not grid and not ranges:
        raise SpecError(f"{path}: nothing to vary: give [grid] lists or [random] ranges")
    cost = _cost(path, data.get("cost", {}))
    plots = _plots(path, head.get("plots", []), grid)
    spec = Spec(path, text, base, grid, ranges, count, seed, cost, plots)
    n = math.prod(len(v) for v in grid.values()) * (spec.count if ranges else 1)
    if n > MAX_RUNS:
        raise SpecError(f"{path}: {n} runs; at most {MAX_RUNS} per sweep")
    return spec


def _base_scenario(path: Path, head: dict) -> Scenario:
    """[sweep] scenario (relative to the spec's folder unless bundled), with [sweep] duration_s."""
    name = head.get("scenario")
    if not isinstance(name, str):
        raise SpecError(f"{path}: [sweep] scenario: missing; give a bundled name or a scenario file")
    if name not in bundled_scenarios() and not Path(name).is_absolute():
        name = str(path.parent / name)
    base = load_scenario(name)
    if "duration_s" in head:
        base = replace(base, duration=check_duration(head["duration_s"], base.sample_period,
                                                     f"{path}: [sweep] duration_s"))
    return base


def _grid(path: Path, table: dict) -> dict[str, list]:
    grid = {}
    for key, values in table.items():
        where = f"{path}: [grid] {key}"
        _check_field(f"{path}: [grid]", key)
        if not isinstance(values, list) or not values:
            raise SpecError(f"{where}: must be a non-empty list of values")
        for v in values:
            _check_value(where, key, v)
        grid[key] = values
    return grid


def _random(path: Path, table: dict, grid: dict) -> tuple[dict[str, tuple], int, int]:
    """[random]: (field ranges, count (0 without ranges), seed)."""
    count, seed = table.pop("count", None), table.pop("seed", 0)
    ranges = {}
    for key, bounds in table.items():
        where = f"{path}: [random] {key}"
        _check_field(f"{path}: [random]", key)
        if key in grid:
            raise SpecError(f"{where}: also in [grid]; vary a field one way")
        if not (isinstance(bounds, list) and len(bounds) == 2 and all(_is_number(b) for b in bounds)) \
                or not bounds[0] <= bounds[1]:
            raise SpecError(f"{where}: {bounds!r}: must be a range [low, high] of two numbers, low <= high")
        if SWEEP_FIELDS.get(key, (float,))[0] in (bool, str):
            raise SpecError(f"{where}: {key} is not a number: list its values in [grid]")
        if SWEEP_FIELDS.get(key, (float,))[0] is int and not all(isinstance(b, int) for b in bounds):
            raise SpecError(f"{where}: {bounds!r}: {key} takes integers")
        ranges[key] = tuple(bounds)
    if ranges or count is not None:
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise SpecError(f"{path}: [random] count: {count!r}: must be a positive integer")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise SpecError(f"{path}: [random] seed: {seed!r}: must be a non-negative integer")
        if not ranges:
            raise SpecError(f"{path}: [random]: count without any field range")
    return ranges, count or 0, seed


_METRIC_NAMES = {m for m, _ in METRICS}


def _cost(path: Path, table: dict) -> dict[str, float]:
    cost = {}
    for key, weight in table.items():
        if key not in _METRIC_NAMES:
            raise SpecError(f"{path}: [cost] {key}: unknown metric (known: {', '.join(sorted(_METRIC_NAMES))})")
        if not _is_number(weight):
            raise SpecError(f"{path}: [cost] {key}: {weight!r}: the weight must be a finite number")
        cost[key] = float(weight)
    return cost


def _plots(path: Path, plots, grid: dict) -> tuple[str, ...]:
    if not isinstance(plots, list) or not all(isinstance(m, str) and m in _METRIC_NAMES for m in plots):
        raise SpecError(f"{path}: [sweep] plots: {plots!r}: must be a list of metric names "
                        f"(known: {', '.join(sorted(_METRIC_NAMES))})")
    if plots and not {"iw1", "iw2"} <= set(grid):
        raise SpecError(f"{path}: [sweep] plots: heatmaps are over (iw1, iw2): give both in [grid]")
    return tuple(plots)
