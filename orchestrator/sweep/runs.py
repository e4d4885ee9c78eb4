"""A sweep's runs: their stable ids, the expansion of a spec, each run's scenario, its metrics."""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
from dataclasses import replace

import numpy as np

from fmu_common.errors import InputError
from fmu_common.units import DEG, FT, KNOT
from orchestrator.report import summarize, signal
from orchestrator.scenario import OUT_OF_TRIM_KEYS, SEA_AND_SENSOR_KEYS, Scenario, with_sea_and_sensors
from orchestrator.scenario.files import out_of_trim_fields
from orchestrator.sweep.spec import Spec


def run_id(values: dict) -> str:
    """A stable id of a parameter set: the same values give the same id, whatever the expansion order."""
    canonical = json.dumps(sorted(values.items()), separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()[:12]


def expand(spec: Spec) -> list[tuple[str, dict]]:
    """(run id, field values) of every run, in a fixed order: the grid in the spec's order (last field
    fastest), each grid point with the same `count` random samples; a repeated parameter set runs once."""
    points = [dict(zip(spec.grid, combo)) for combo in itertools.product(*spec.grid.values())]
    samples = [{}]
    if spec.random:
        rng = np.random.default_rng(spec.seed)
        samples = []
        for _ in range(spec.count):
            sample = {}
            for key, (low, high) in spec.random.items():
                if isinstance(low, int) and isinstance(high, int):
                    sample[key] = int(rng.integers(low, high, endpoint=True))
                else:
                    sample[key] = float(rng.uniform(low, high))
            samples.append(sample)
    runs, seen = [], set()
    for point in points:
        for sample in samples:
            values = {**point, **sample}
            rid = run_id(values)
            if rid not in seen:
                seen.add(rid)
                runs.append((rid, values))
    return runs


def scenario_for(base: Scenario, values: dict, rid: str) -> Scenario:
    """The base scenario with the run's field values; ScenarioError-like InputError if one is unusable."""
    initial = dict(base.initial)
    changes = list(base.changes)
    plant, controller = dict(base.plant_parameters), dict(base.controller_parameters)
    speed = depth = heading = None
    sea = {key: value for key, value in values.items() if key in SEA_AND_SENSOR_KEYS}
    if sea:
        base = with_sea_and_sensors(base, sea, "sweep field")
    for key, value in values.items():
        if key in SEA_AND_SENSOR_KEYS:
            continue
        if key in ("iw1", "iw2"):
            if not 1 <= value <= 5:
                raise InputError(f"{key} = {value}: weight selector outside 1..5")
        if key in ("iw1", "iw2", "c1", "c2"):
            initial[key] = value
            changes = [replace(c, values={k: v for k, v in c.values.items() if k != key}) for c in changes]
        elif key in ("speed_ftps", "speed_kn"):
            if speed is not None:
                raise InputError("speed_ftps and speed_kn both given")
            speed = value * (FT if key == "speed_ftps" else KNOT)
            if not speed > 0:
                raise InputError(f"{key} = {value}: the speed must be positive")
        elif key == "depth_step_ft":
            depth = base.initial_depth + value * FT
        elif key in OUT_OF_TRIM_KEYS:
            continue
        elif key in ("heading_autopilot", "trim_control"):
            initial[key] = bool(value)
        elif key == "heading_step_deg":
            heading = (base.initial_heading or 0.0) + value * DEG
        else:
            role, _, name = key.partition(".")
            (plant if role == "plant" else controller)[name] = value
    # out_of_trim_fields raises ScenarioError (an InputError) naming the sweep field
    trim = out_of_trim_fields("sweep field", {k: v for k, v in values.items() if k in OUT_OF_TRIM_KEYS})
    if speed is not None:
        initial["command_speed"] = speed
    if depth is not None:
        if not any("ordered_depth" in c.values for c in changes):
            raise InputError(f"depth_step_ft: the scenario {base.name} has no ordered depth change")
        changes = [replace(c, values={**c.values, "ordered_depth": depth}) if "ordered_depth" in c.values
                   else c for c in changes]
    if heading is not None:
        if not any("ordered_heading" in c.values for c in changes):
            raise InputError(f"heading_step_deg: the scenario {base.name} has no ordered heading change")
        changes = [replace(c, values={**c.values, "ordered_heading": heading}) if "ordered_heading" in c.values
                   else c for c in changes]
    return replace(base, name=f"{base.name}-{rid}", initial=initial, changes=tuple(changes),
                   initial_speed=base.initial_speed if speed is None else speed,
                   plant_parameters=plant, controller_parameters=controller, **trim)


def metrics(result) -> dict:
    """Every summary metric of a run (thesis units), and the planes' total travel."""
    out = dataclasses.asdict(summarize(result))
    for name, role in (("stern_travel_deg", "stern_plane"), ("bow_travel_deg", "bow_plane")):
        values = signal(result, role)
        if values is None:
            values = signal(result, f"{role}_order")
        out[name] = None if values is None else float(np.sum(np.abs(np.diff(values)))) / DEG
    return out
