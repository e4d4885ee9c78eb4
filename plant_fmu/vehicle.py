"""Vehicle files: every coefficient of a submarine, with its unit and its source, read and checked.

A vehicle file is TOML (one file per vehicle, see ``plant_fmu/vehicles/``). Dimensional quantities are
written as ``{ value = ..., unit = "...", source = "..." }`` and converted to SI here, once. Hydrodynamic
coefficients are Gertler-Hagen "prime" (nondimensional) numbers; :data:`COEFFICIENTS` says which product of
velocities and deflections each multiplies and by which power of the length it is made dimensional, so a
file cannot misspell a name or give a coefficient the equations do not use.

Reference point: the body origin is the centre of gravity (CG), as in the thesis; the centre of buoyancy is
given relative to it. Everything a file leaves out of ``[hydrodynamics]`` is zero.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fmu_common.errors import InputError
from fmu_common.files import parse_toml, read_text
from fmu_common.units import FILE_UNITS

VEHICLE_DIR = Path(__file__).resolve().parent / "vehicles"
DEFAULT_VEHICLE = "hypothetical-sub"
# bytes: the longest vehicle file read (the bundled ones are 12 KB); as fmu_common.files.MAX_TEXT_INPUT
MAX_VEHICLE_FILE = 1 << 20

# name: (equation, power k of the length in rho/2 * L**k, what the coefficient multiplies)
# Added-mass terms multiply accelerations and go into the mass matrix; "n" terms are also multiplied by
# the propeller-loading measure (n' - 1) * loading_factor, n' = u_c / u.
COEFFICIENTS: dict[str, tuple[str, int, str]] = {
    # surge
    "Xudot": ("X", 3, "udot"),
    "Xpp": ("X", 4, "p^2"), "Xqq": ("X", 4, "q^2"), "Xrr": ("X", 4, "r^2"), "Xpr": ("X", 4, "p r"),
    "Xwq": ("X", 3, "w q"), "Xvp": ("X", 3, "v p"), "Xvr": ("X", 3, "v r"),
    "Xqds": ("X", 3, "u q ds"), "Xqdb": ("X", 3, "u q db"), "Xrdr": ("X", 3, "u r dr"),
    "Xuu": ("X", 2, "u^2 (resistance)"), "Xvv": ("X", 2, "v^2"), "Xww": ("X", 2, "w^2"),
    "Xvdr": ("X", 2, "u v dr"), "Xwds": ("X", 2, "u w ds"), "Xwdb": ("X", 2, "u w db"),
    "Xdsds": ("X", 2, "u^2 ds^2"), "Xdbdb": ("X", 2, "u^2 db^2"), "Xdrdr": ("X", 2, "u^2 dr^2"),
    "Xqdsn": ("X", 3, "u q ds (n'-1)"), "Xwdsn": ("X", 2, "u w ds (n'-1)"),
    "Xdsdsn": ("X", 2, "u^2 ds^2 (n'-1)"), "Xvvn": ("X", 2, "v^2 (n'-1)"), "Xwwn": ("X", 2, "w^2 (n'-1)"),
    # sway
    "Yvdot": ("Y", 3, "vdot"), "Ypdot": ("Y", 4, "pdot"), "Yrdot": ("Y", 4, "rdot"),
    "Ypq": ("Y", 4, "p q"), "Yqr": ("Y", 4, "q r"), "Ypabsp": ("Y", 4, "p |p|"),
    "Yp": ("Y", 3, "u p"), "Yr": ("Y", 3, "u r"), "Yvq": ("Y", 3, "v q"), "Ywp": ("Y", 3, "w p"),
    "Ywr": ("Y", 3, "w r"), "Ystar": ("Y", 2, "u^2"), "Yv": ("Y", 2, "u v"), "Yvw": ("Y", 2, "v w"),
    "Yvabsv": ("Y", 2, "v sqrt(v^2+w^2)"), "Ydr": ("Y", 2, "u^2 dr"),
    "Yrn": ("Y", 3, "u r (n'-1)"), "Yvn": ("Y", 2, "u v (n'-1)"), "Ydrn": ("Y", 2, "u^2 dr (n'-1)"),
    # heave
    "Zwdot": ("Z", 3, "wdot"), "Zqdot": ("Z", 4, "qdot"),
    "Zpp": ("Z", 4, "p^2"), "Zpr": ("Z", 4, "p r"), "Zrr": ("Z", 4, "r^2"),
    "Zq": ("Z", 3, "u q"), "Zvp": ("Z", 3, "v p"), "Zvr": ("Z", 3, "v r"),
    "Zstar": ("Z", 2, "u^2"), "Zw": ("Z", 2, "u w"), "Zabsw": ("Z", 2, "u |w|"),
    "Zwabsw": ("Z", 2, "w sqrt(v^2+w^2)"), "Zvv": ("Z", 2, "v^2"),
    "Zds": ("Z", 2, "u^2 ds"), "Zdb": ("Z", 2, "u^2 db"),
    "Zqn": ("Z", 3, "u q (n'-1)"), "Zwn": ("Z", 2, "u w (n'-1)"), "Zdsn": ("Z", 2, "u^2 ds (n'-1)"),
    # roll
    "Kpdot": ("K", 5, "pdot"), "Krdot": ("K", 5, "rdot"), "Kvdot": ("K", 4, "vdot"),
    "Kpq": ("K", 5, "p q"), "Kqr": ("K", 5, "q r"), "Kpabsp": ("K", 5, "p |p|"),
    "Kp": ("K", 4, "u p"), "Kr": ("K", 4, "u r"), "Kvq": ("K", 4, "v q"), "Kwp": ("K", 4, "w p"),
    "Kwr": ("K", 4, "w r"), "Kstar": ("K", 3, "u^2"), "Kv": ("K", 3, "u v"), "Kvw": ("K", 3, "v w"),
    "Kdb": ("K", 3, "u^2 db"), "Kdr": ("K", 3, "u^2 dr"), "Kpn": ("K", 4, "u p (n'-1)"),
    # pitch
    "Mwdot": ("M", 4, "wdot"), "Mqdot": ("M", 5, "qdot"),
    "Mpp": ("M", 5, "p^2"), "Mpr": ("M", 5, "p r"), "Mrr": ("M", 5, "r^2"),
    "Mq": ("M", 4, "u q"), "Mvp": ("M", 4, "v p"), "Mvr": ("M", 4, "v r"),
    "Mstar": ("M", 3, "u^2"), "Mw": ("M", 3, "u w"), "Mabsw": ("M", 3, "u |w|"),
    "Mwabsw": ("M", 3, "w sqrt(v^2+w^2)"), "Mvv": ("M", 3, "v^2"),
    "Mds": ("M", 3, "u^2 ds"), "Mdb": ("M", 3, "u^2 db"),
    "Mqn": ("M", 4, "u q (n'-1)"), "Mwn": ("M", 3, "u w (n'-1)"), "Mdsn": ("M", 3, "u^2 ds (n'-1)"),
    # yaw
    "Nvdot": ("N", 4, "vdot"), "Npdot": ("N", 5, "pdot"), "Nrdot": ("N", 5, "rdot"),
    "Npq": ("N", 5, "p q"), "Nqr": ("N", 5, "q r"),
    "Np": ("N", 4, "u p"), "Nr": ("N", 4, "u r"), "Nvq": ("N", 4, "v q"), "Nwp": ("N", 4, "w p"),
    "Nwr": ("N", 4, "w r"), "Nstar": ("N", 3, "u^2"), "Nv": ("N", 3, "u v"), "Nvw": ("N", 3, "v w"),
    "Nvabsv": ("N", 3, "v sqrt(v^2+w^2)"), "Ndr": ("N", 3, "u^2 dr"),
    "Nrn": ("N", 4, "u r (n'-1)"), "Nvn": ("N", 3, "u v (n'-1)"), "Ndrn": ("N", 3, "u^2 dr (n'-1)"),
}

# section -> {key: (SI unit it must convert to, required?)}
_SCHEMA: dict[str, dict[str, tuple[str, bool]]] = {
    "environment": {"rho": ("kg/m^3", True), "g": ("m/s^2", True)},
    "body": {
        "length": ("m", True), "mass": ("kg", True), "buoyancy": ("N", True),
        "Ix": ("kg*m^2", True), "Iy": ("kg*m^2", True), "Iz": ("kg*m^2", True),
        "Ixy": ("kg*m^2", False), "Ixz": ("kg*m^2", False), "Iyz": ("kg*m^2", False),
        "xB": ("m", False), "yB": ("m", False), "zB": ("m", True),
        "sail_height": ("m", False),
    },
    "actuators": {
        "stern_plane_rate": ("rad/s", True), "bow_plane_rate": ("rad/s", True),
        "rudder_rate": ("rad/s", True), "plane_limit": ("rad", True), "dead_zone": ("rad", True),
    },
    "propulsion": {"a1": ("1", True), "a2": ("1", True), "a3": ("1", True),
                   "loading_factor": ("1", False)},
    "cross_flow": {"Cdy": ("1", True), "Cdz": ("1", True)},
    # variable weight (plant_fmu/ballast.py): the pumps, the blow and the air banks; the tanks are sub-tables
    "ballast": {"trim_pump_rate": ("kg/s", True), "auxiliary_pump_rate": ("kg/s", True),
                "blow_rate": ("kg/s", True), "air_bank_volume": ("m^3", True),
                "air_bank_pressure": ("Pa", True), "air_temperature": ("K", True)},
    "limits": {"test_depth": ("m", True), "collapse_depth": ("m", True)},
}
# [ballast.<tank>] sub-tables, in plant_fmu.ballast.WATER_NAMES's order, and the keys of each
BALLAST_TANKS = ("forward_trim", "after_trim", "auxiliary", "flooding", "main_ballast")
_TANK_SCHEMA: dict[str, tuple[str, bool]] = {
    "x": ("m", True), "y": ("m", False), "z": ("m", True), "capacity": ("kg", True), "trimmed": ("kg", False)}
# SI unit -> the units a file may write it in
_SI_OF = {si: {u for u, (to, _) in FILE_UNITS.items() if to == si} for si, _ in FILE_UNITS.values()}


class VehicleError(InputError):
    """A vehicle file is missing or malformed; the message names the file, the key and the problem."""


@dataclass(frozen=True)
class CrossFlow:
    """Strip-theory cross-flow drag: stations along x (m, from the CG) with breadth and height (m)."""

    Cdy: float
    Cdz: float
    x: tuple[float, ...]
    breadth: tuple[float, ...]
    height: tuple[float, ...]

    def trapezoid_weights(self) -> tuple[float, ...]:
        """Weights w_i so that sum(w_i f(x_i)) is the trapezoidal integral of f over the stations."""
        x = self.x
        w = [0.0] * len(x)
        for i in range(len(x) - 1):
            half = 0.5 * (x[i + 1] - x[i])
            w[i] += half
            w[i + 1] += half
        return tuple(w)


@dataclass(frozen=True)
class TankData:
    """One tank or compartment of variable weight: its water's centre (m, body axes from the CG), its
    capacity (kg of sea water) and the content the vehicle's mass includes (kg: the trimmed level)."""

    x: float
    y: float
    z: float
    capacity: float
    trimmed: float


@dataclass(frozen=True)
class BallastData:
    """The [ballast] section: tanks in BALLAST_TANKS's order, pump and blow rates (kg/s of water), the
    high-pressure air banks' volume (m^3), charging pressure (Pa) and temperature (K)."""

    tanks: tuple[TankData, ...]
    trim_pump_rate: float
    auxiliary_pump_rate: float
    blow_rate: float
    air_bank_volume: float
    air_bank_pressure: float
    air_temperature: float


@dataclass(frozen=True)
class Vehicle:
    """One submarine: SI rigid-body data, actuator data, and prime hydrodynamic coefficients."""

    name: str
    path: Path
    description: str
    rho: float          # kg/m^3
    g: float            # m/s^2
    length: float       # m
    mass: float         # kg
    buoyancy: float     # N
    inertia: np.ndarray  # 3x3 kg m^2 about the CG, body axes
    r_b: tuple[float, float, float]  # centre of buoyancy relative to the CG, m
    stern_plane_rate: float  # rad/s
    bow_plane_rate: float    # rad/s
    rudder_rate: float       # rad/s
    plane_limit: float       # rad
    dead_zone: float         # rad
    a1: float
    a2: float
    a3: float
    loading_factor: float
    cross_flow: CrossFlow | None
    coef: dict[str, float] = field(default_factory=dict)  # prime coefficients, absent = 0
    sail_height: float | None = None   # m: the top of the sail (or hull) above the CG; None: not given
    ballast: BallastData | None = None  # the [ballast] section; None: no tanks (the boat's weight is fixed)
    test_depth: float | None = None      # m: deepest depth of normal operation ([limits]); None: not given
    collapse_depth: float | None = None  # m: the hull is lost below this ([limits]); None: not given

    @property
    def weight(self) -> float:
        """Weight in N."""
        return self.mass * self.g

    def prime(self, name: str) -> float:
        """The prime coefficient `name` (0 when the file leaves it out)."""
        if name not in COEFFICIENTS:
            raise KeyError(f"unknown coefficient {name!r}")
        return self.coef.get(name, 0.0)

    def dimensional(self, name: str) -> float:
        """rho/2 * L**k * prime coefficient: the SI factor that multiplies the coefficient's product."""
        k = COEFFICIENTS[name][1]
        return 0.5 * self.rho * self.length ** k * self.prime(name)

    @property
    def m_prime(self) -> float:
        """Nondimensional mass m' = m / (rho/2 L^3)."""
        return self.mass / (0.5 * self.rho * self.length ** 3)

    @property
    def iy_prime(self) -> float:
        """Nondimensional pitch inertia I'y = Iy / (rho/2 L^5) about the CG."""
        return float(self.inertia[1, 1]) / (0.5 * self.rho * self.length ** 5)

    def mass_matrix(self) -> np.ndarray:
        """The 6x6 matrix A of A * [udot vdot wdot pdot qdot rdot] = Z: rigid body plus added mass (SI)."""
        a = np.zeros((6, 6))
        a[0, 0] = a[1, 1] = a[2, 2] = self.mass
        a[3:, 3:] = self.inertia
        rows = {"X": 0, "Y": 1, "Z": 2, "K": 3, "M": 4, "N": 5}
        cols = {"udot": 0, "vdot": 1, "wdot": 2, "pdot": 3, "qdot": 4, "rdot": 5}
        for name, (eq, _k, mult) in COEFFICIENTS.items():
            if mult in cols:
                a[rows[eq], cols[mult]] -= self.dimensional(name)
        return a


def bundled_vehicles(vehicle_dir: Path = VEHICLE_DIR) -> list[str]:
    """Names of the vehicle files shipped with the plant."""
    return sorted(p.stem for p in Path(vehicle_dir).glob("*.toml"))


def resolve_vehicle_path(spec: str | Path, vehicle_dir: Path = VEHICLE_DIR) -> Path:
    """A bundled vehicle name or a path to a vehicle file -> an existing file, or a VehicleError.

    `vehicle_dir` is where the bundled files are: an FMU passes its own resources folder, because the
    module may have been imported from another (possibly deleted) unpacked copy in the same process.
    """
    text = str(spec).strip()
    if not text:
        text = DEFAULT_VEHICLE
    bundled = Path(vehicle_dir) / f"{text}.toml"
    if bundled.is_file():
        return bundled
    path = Path(text).expanduser()
    if path.is_file():
        return path.resolve()
    if path.exists():
        raise VehicleError(f"vehicle {text!r}: not a regular file (a folder, FIFO or device); give a vehicle "
                           f"TOML file")
    raise VehicleError(
        f"vehicle {text!r}: no bundled vehicle of that name and no such file; "
        f"bundled vehicles: {', '.join(bundled_vehicles(vehicle_dir))}")


def load_vehicle(spec: str | Path = DEFAULT_VEHICLE, vehicle_dir: Path = VEHICLE_DIR) -> Vehicle:
    """Read and check a vehicle file (bundled name or path). Raises VehicleError naming file and key."""
    path = resolve_vehicle_path(spec, vehicle_dir)
    # bounded: a FIFO in the file's place would block the FMU's host forever, /dev/zero fill its memory
    text = read_text(path, f"{path}", VehicleError, limit=MAX_VEHICLE_FILE)
    return _parse(path, parse_toml(text, f"{path}", VehicleError))


def _fail(path: Path, where: str, problem: str) -> VehicleError:
    return VehicleError(f"{path}: {where}: {problem}")


def _quantity(path: Path, section: str, key: str, raw, si_unit: str) -> float:
    where = f"[{section}] {key}"
    if isinstance(raw, dict):
        if "value" not in raw:
            raise _fail(path, where, "needs a 'value'")
        value, unit = raw["value"], raw.get("unit", "1")
    else:
        value, unit = raw, "1"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(path, where, f"value must be a number, got {value!r}")
    if not isinstance(unit, str):
        raise _fail(path, where, f"unit must be a string, got {unit!r}")
    if unit not in _SI_OF[si_unit]:
        allowed = ", ".join(sorted(_SI_OF[si_unit]))
        raise _fail(path, where, f"unit {unit!r} is not a unit of {si_unit} (use one of: {allowed})")
    value = float(value) * FILE_UNITS[unit][1]
    if not math.isfinite(value):
        raise _fail(path, where, f"value must be finite, got {value!r}")
    return value


def _section(path: Path, data: dict, section: str, required: bool = True) -> dict:
    sec = data.get(section)
    if sec is None:
        if required:
            raise _fail(path, f"[{section}]", "section missing")
        return {}
    if not isinstance(sec, dict):
        raise _fail(path, f"[{section}]", "must be a table")
    return sec


def _quantities(path: Path, data: dict, section: str) -> dict[str, float]:
    sec = _section(path, data, section)
    schema = _SCHEMA[section]
    for key in sec:
        if key not in schema and not (section == "cross_flow" and key in ("x", "breadth", "height")) and not (
                section == "ballast" and key in BALLAST_TANKS):
            raise _fail(path, f"[{section}] {key}", f"unknown key{_suggest(key, schema)}")
    out = {}
    for key, (si_unit, required) in schema.items():
        if key in sec:
            out[key] = _quantity(path, section, key, sec[key], si_unit)
        elif required:
            raise _fail(path, f"[{section}] {key}", "missing")
    return out


def _suggest(key: str, known) -> str:
    close = difflib.get_close_matches(key, list(known), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _length_list(path: Path, sec: dict, key: str) -> tuple[float, ...]:
    where = f"[cross_flow] {key}"
    raw = sec.get(key)
    if raw is None:
        raise _fail(path, where, "missing")
    if isinstance(raw, dict):
        values, unit = raw.get("value"), raw.get("unit", "m")
    else:
        values, unit = raw, "m"
    if not isinstance(values, list) or len(values) < 2:
        raise _fail(path, where, "must be a list of at least two numbers")
    if not isinstance(unit, str) or unit not in _SI_OF["m"]:
        raise _fail(path, where, f"unit {unit!r} is not a length")
    out = []
    for i, v in enumerate(values):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise _fail(path, f"{where}[{i}]", f"must be a finite number, got {v!r}")
        out.append(float(v) * FILE_UNITS[unit][1])
    return tuple(out)


def _parse(path: Path, data: dict) -> Vehicle:
    head = _section(path, data, "vehicle")
    name = head.get("name", path.stem)
    for key in ("name", "description"):  # TOML may give a number or boolean; never str() it into a name
        if not isinstance(head.get(key, ""), str):
            raise _fail(path, f"[vehicle] {key}", f"must be a string, got {head[key]!r}")
    env = _quantities(path, data, "environment")
    body = _quantities(path, data, "body")
    act = _quantities(path, data, "actuators")
    prop = _quantities(path, data, "propulsion")

    for key in ("rho", "g"):
        if env[key] <= 0:
            raise _fail(path, f"[environment] {key}", "must be positive")
    for key in ("length", "mass", "buoyancy", "Ix", "Iy", "Iz", "sail_height"):
        if key in body and body[key] <= 0:
            raise _fail(path, f"[body] {key}", "must be positive")
    for key in ("stern_plane_rate", "bow_plane_rate", "rudder_rate", "plane_limit"):
        if act[key] <= 0:
            raise _fail(path, f"[actuators] {key}", "must be positive")
    if act["dead_zone"] < 0:
        raise _fail(path, "[actuators] dead_zone", "must not be negative")

    limits = _quantities(path, data, "limits") if "limits" in data else {}
    if limits and not 0 < limits["test_depth"] < limits["collapse_depth"]:
        raise _fail(path, "[limits]", "needs 0 < test_depth < collapse_depth")

    hydro = _section(path, data, "hydrodynamics")
    coef = {}
    for key, raw in hydro.items():
        if key not in COEFFICIENTS:
            raise _fail(path, f"[hydrodynamics] {key}", f"unknown coefficient{_suggest(key, COEFFICIENTS)}")
        coef[key] = _quantity(path, "hydrodynamics", key, raw, "1")

    cross = None
    if "cross_flow" in data:
        cf = _quantities(path, data, "cross_flow")
        sec = data["cross_flow"]
        x, b, h = (_length_list(path, sec, k) for k in ("x", "breadth", "height"))
        if not len(x) == len(b) == len(h):
            raise _fail(path, "[cross_flow]", "x, breadth and height must have the same length")
        if any(x2 <= x1 for x1, x2 in zip(x, x[1:])):
            raise _fail(path, "[cross_flow] x", "stations must increase strictly")
        cross = CrossFlow(cf["Cdy"], cf["Cdz"], x, b, h)

    ballast = _ballast(path, data) if "ballast" in data else None

    inertia = np.array([
        [body["Ix"], -body.get("Ixy", 0.0), -body.get("Ixz", 0.0)],
        [-body.get("Ixy", 0.0), body["Iy"], -body.get("Iyz", 0.0)],
        [-body.get("Ixz", 0.0), -body.get("Iyz", 0.0), body["Iz"]],
    ])
    vehicle = Vehicle(
        name=str(name), path=path, description=str(head.get("description", "")),
        rho=env["rho"], g=env["g"], length=body["length"], mass=body["mass"],
        buoyancy=body["buoyancy"], inertia=inertia,
        r_b=(body.get("xB", 0.0), body.get("yB", 0.0), body["zB"]),
        stern_plane_rate=act["stern_plane_rate"], bow_plane_rate=act["bow_plane_rate"],
        rudder_rate=act["rudder_rate"], plane_limit=act["plane_limit"], dead_zone=act["dead_zone"],
        a1=prop["a1"], a2=prop["a2"], a3=prop["a3"], loading_factor=prop.get("loading_factor", 1.0),
        cross_flow=cross, coef=coef, sail_height=body.get("sail_height"), ballast=ballast,
        test_depth=limits.get("test_depth"), collapse_depth=limits.get("collapse_depth"),
    )
    _check_physics(vehicle)
    return vehicle


def _ballast(path: Path, data: dict) -> BallastData:
    """The [ballast] section and its tank sub-tables, each number checked (positive where it must be)."""
    system = _quantities(path, data, "ballast")
    for key, value in system.items():
        if value <= 0:
            raise _fail(path, f"[ballast] {key}", "must be positive")
    sec = data["ballast"]
    tanks = []
    for tank in BALLAST_TANKS:
        where = f"[ballast.{tank}]"
        raw = sec.get(tank)
        if raw is None:
            raise _fail(path, where, "section missing")
        if not isinstance(raw, dict):
            raise _fail(path, where, "must be a table")
        for key in raw:
            if key not in _TANK_SCHEMA:
                raise _fail(path, f"{where} {key}", f"unknown key{_suggest(key, _TANK_SCHEMA)}")
        q = {}
        for key, (si_unit, required) in _TANK_SCHEMA.items():
            if key in raw:
                q[key] = _quantity(path, f"ballast.{tank}", key, raw[key], si_unit)
            elif required:
                raise _fail(path, f"{where} {key}", "missing")
        if q["capacity"] <= 0:
            raise _fail(path, f"{where} capacity", "must be positive")
        trimmed = q.get("trimmed", 0.0)
        if not 0.0 <= trimmed <= q["capacity"]:
            raise _fail(path, f"{where} trimmed", f"must lie in 0 .. capacity ({q['capacity']!r} kg), got {trimmed!r} kg")
        tanks.append(TankData(q["x"], q.get("y", 0.0), q["z"], q["capacity"], trimmed))
    return BallastData(tuple(tanks), system["trim_pump_rate"], system["auxiliary_pump_rate"], system["blow_rate"],
                       system["air_bank_volume"], system["air_bank_pressure"], system["air_temperature"])


def _check_physics(v: Vehicle) -> None:
    path = v.path
    tuned = v.a1 + v.a2 + v.a3 + v.prime("Xuu")
    if abs(tuned) > 1e-12 * max(1.0, abs(v.a1) + abs(v.a2) + abs(v.a3)):
        raise _fail(path, "[propulsion]",
                    f"a1 + a2 + a3 + Xuu = {tuned:.3e}; it must be 0 so that n' = 1 holds u = u_c")
    eig = np.linalg.eigvalsh(0.5 * (v.mass_matrix() + v.mass_matrix().T))
    if eig.min() <= 0:
        raise _fail(path, "[hydrodynamics]", "mass plus added mass is not positive definite "
                    "(check the signs of the *dot coefficients)")
    if np.linalg.eigvalsh(v.inertia).min() <= 0:
        raise _fail(path, "[body]", "inertia tensor is not positive definite")
