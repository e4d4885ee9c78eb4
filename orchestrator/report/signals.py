"""A run's signals found through its signal roles (orchestrator.connections.SIGNAL_ROLES), and what our
plant's vehicle file says where the FMUs do not: the plane limit, the sail's height."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fmu_common.units import THESIS_UNITS
from orchestrator.connections import Endpoint
from orchestrator.master import Result
from orchestrator.scenario import Scenario

# display factors (SI -> thesis unit) of the plots and role columns
_TO_FT, _TO_FTPS, _TO_DEG = THESIS_UNITS["m"][1], THESIS_UNITS["m/s"][1], THESIS_UNITS["rad"][1]
NA = "n/a"
_ABSENT = object()   # command_series: no default given
_VEHICLE_DIR = Path(__file__).resolve().parents[2] / "plant_fmu" / "vehicles"

# CSV role columns: role, column unit, factor from SI
ROLE_COLUMNS = (
    ("ordered_depth", "ft", _TO_FT), ("depth", "ft", _TO_FT), ("pitch", "deg", _TO_DEG),
    ("speed", "ft/s", _TO_FTPS),
    ("stern_plane", "deg", _TO_DEG), ("bow_plane", "deg", _TO_DEG), ("stern_plane_order", "deg", _TO_DEG),
    ("bow_plane_order", "deg", _TO_DEG), ("compute_time", "ms", 1000.0), ("overrun", "1", 1),
    ("cycles", "T-states", 1),
)


def signal(result: Result, role: str) -> np.ndarray | None:
    """The SI values of a signal role, or None when the FMUs do not provide it."""
    if role == "ordered_depth":
        return ordered_depth(result)
    column = result.roles.get(role)
    return None if column is None else result.signals[column]


def ordered_depth(result: Result) -> np.ndarray | None:
    """The ordered depth (m) at each communication point, as delivered; None if the map delivers none."""
    if result.cmap.commands.get("ordered_depth") is None:
        return None
    return command_series(result.scenario, "ordered_depth", result.time)


def command_series(scenario: Scenario, key: str, times: np.ndarray, default=_ABSENT) -> np.ndarray:
    """scenario.commands_at(t)[key] (or .get(key, default)) for every t of `times`, as float64: the same
    values, chosen by the same comparison, without a dict per sample (8,001 of them took 10 ms a call)."""
    times = np.asarray(times, dtype=np.float64)
    first = scenario.initial.get(key, default)
    if first is _ABSENT:   # commands_at(t)[key] fails until a change sets it: its own error, where it fails
        return np.array([scenario.commands_at(t)[key] for t in times], dtype=np.float64)
    values = np.full(len(times), first, dtype=np.float64)
    for change in scenario.changes:   # in their order: a later change overrides, as in commands_at
        if key in change.values:
            values[change.time <= times + 1e-9] = change.values[key]
    return values


def plane_limit(result: Result) -> float | None:
    """The plane deflection limit (rad) the plant applied, or None: limits off, the plant not told to
    apply them, or the limit unknown (a partner plant whose map gives no [limits] plane)."""
    sc, cmap = result.scenario, result.cmap
    target = cmap.options.get("plane_limits")
    if not sc.plane_limits or target is None:
        return None
    if cmap.plane_limit is not None:
        return cmap.plane_limit
    if target == Endpoint("plant", "plane_limits"):  # our plant: its parameter, else its vehicle file's
        from plant_fmu.vehicle import DEFAULT_VEHICLE, load_vehicle
        chosen = float(sc.plant_parameters.get("plane_limit", -1.0))
        if chosen >= 0:
            return chosen
        # the bundled vehicles from this source tree: plant_fmu may have been imported from an FMU's
        # unpacked copy, deleted since (docs/orchestrator.md, "Python FMUs in one process")
        vehicle = load_vehicle(sc.plant_parameters.get("vehicle", DEFAULT_VEHICLE), _VEHICLE_DIR)
        return vehicle.plane_limit
    return None


def sail_height(result: Result) -> float | None:
    """m: the top of the sail (or hull) above the point whose depth the plant reports: the map's [limits]
    sail_height, else our plant's vehicle file's (the scenario's [plant] vehicle), else None."""
    cmap, sc = result.cmap, result.scenario
    if cmap.sail_height is not None:
        return cmap.sail_height
    if result.roles.get("depth") == "plant.depth" and cmap.options.get("initial_depth") == \
            Endpoint("plant", "initial_depth"):   # our plant (a partner states it in the map)
        from plant_fmu.vehicle import DEFAULT_VEHICLE, load_vehicle
        return load_vehicle(sc.plant_parameters.get("vehicle", DEFAULT_VEHICLE), _VEHICLE_DIR).sail_height
    return None


def plane_or_order(result: Result, role: str, order_role: str | None) -> tuple[np.ndarray | None, bool]:
    """(values, is_order): a plane's actual angle, or the controller's order when the plant gives none."""
    values = signal(result, role)
    if values is None and order_role is not None:
        return signal(result, order_role), True
    return values, False
