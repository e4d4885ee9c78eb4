"""The actuator limits the page draws and the protocol holds manual orders to, and the depth limits the
alarms judge by, from the plant FMU served.

The plant declares them as parameters (plane_limit, plane_rate, rudder_rate, dead_zone; docs/plant.md); a
negative start value means "the vehicle file's value", and the vehicle file is the one the FMU carries in its
resources (`vehicles/<vehicle>.toml`, vehicle = the FMU's `vehicle` start value) or, for a path, that file.
A plant that declares no such parameter (a partner's) gets the project's default vehicle's value.
The depth limits (test and collapse depth, [limits]) and the sail's height ([body]) are the vehicle file's.
"""

from __future__ import annotations

import logging
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from fmu_common.units import DEG, FT
from orchestrator.fmu_instance import read_fmu
from orchestrator.trainer.alarms import DepthLimits

log = logging.getLogger("orchestrator.trainer")

# the plant's parameter -> the vehicle file's field it defaults to
LIMIT_PARAMETERS = {"plane_limit": "plane_limit", "plane_rate": "stern_plane_rate",
                    "rudder_rate": "rudder_rate", "dead_zone": "dead_zone"}


@dataclass(frozen=True)
class ActuatorLimits:
    plane_limit: float   # rad, planes and rudder
    plane_rate: float    # rad/s, stern (and bow) planes
    rudder_rate: float   # rad/s
    dead_zone: float     # rad

    def hello(self) -> dict[str, float]:
        """The hello's actuator fields (the page's units)."""
        return {"plane_limit_deg": self.plane_limit / DEG, "plane_rate_deg_s": self.plane_rate / DEG,
                "rudder_rate_deg_s": self.rudder_rate / DEG, "dead_zone_deg": self.dead_zone / DEG}


def served_limits(plant_fmu: str | Path) -> ActuatorLimits:
    """The limits `plant_fmu` runs with by default (its start values, else its vehicle file's)."""
    description = read_fmu(plant_fmu, f"--plant {plant_fmu}")
    starts = {v.name: v.start for v in description.modelVariables}
    values = {name: float(starts[name]) for name in LIMIT_PARAMETERS if starts.get(name) is not None}
    if any(value < 0 for value in values.values()) or len(values) < len(LIMIT_PARAMETERS):
        vehicle = _served_vehicle(Path(plant_fmu), starts.get("vehicle"))
        for name, field_name in LIMIT_PARAMETERS.items():
            if values.get(name, -1.0) < 0:
                values[name] = getattr(vehicle, field_name)
    return ActuatorLimits(**values)


def served_depth_limits(plant_fmu: str | Path) -> DepthLimits:
    """The test and collapse depths and the sail height (ft) of the vehicle `plant_fmu` runs by default."""
    description = read_fmu(plant_fmu, f"--plant {plant_fmu}")
    starts = {v.name: v.start for v in description.modelVariables}
    vehicle = _served_vehicle(Path(plant_fmu), starts.get("vehicle"))
    feet = [None if x is None else x / FT for x in (vehicle.test_depth, vehicle.collapse_depth, vehicle.sail_height)]
    return DepthLimits(*feet)


def _served_vehicle(plant_fmu: Path, vehicle: str | None):
    """The vehicle file the FMU reads for `vehicle`: from its resources, or the file a path names."""
    from plant_fmu.vehicle import DEFAULT_VEHICLE, MAX_VEHICLE_FILE, load_vehicle
    if vehicle is None:
        log.warning("%s declares no vehicle: the page shows the limits of %s", plant_fmu, DEFAULT_VEHICLE)
        return load_vehicle(DEFAULT_VEHICLE)
    with tempfile.TemporaryDirectory(prefix="trainer-vehicles-") as folder, zipfile.ZipFile(plant_fmu) as z:
        for entry in z.infolist():
            name = PurePosixPath(entry.filename)
            if name.parts[:1] == ("resources",) and name.parent.name == "vehicles" and name.suffix == ".toml" \
                    and entry.file_size <= MAX_VEHICLE_FILE:
                (Path(folder) / name.name).write_bytes(z.read(entry))
        return load_vehicle(vehicle, Path(folder))
