"""The gain table FF(IU, IW1, IW2, I, J) of program GAIN and its file `gains.json`: what a user needs to READ one.

numpy only (no scipy, no plant package), so an FMU or a tool that only applies the gains can bundle this
module with fmu_common's run-time modules alone (tests/conftest.py GAIN_TABLE_RUNTIME). The design that fills the table lives in `controller_fmu.design` (docs/gains.md).

Sign convention (thesis eqs. 8 and 13): u* = S^-1 F^T y with F = -K B and y = x - r, so a controller computes
delta_J = (1/c_J) * sum_I F(I, J) * y_I exactly; no further sign. Units are the thesis's: ft, ft/s, rad, rad/s.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

import numpy as np

from fmu_common.errors import InputError, ProjectError
from fmu_common.thesis import SPEED_STEP_FTPS
from fmu_common.files import atomic_write, read_text

FORMAT = "dockhorn-gains/1"
T_FINAL = 200.0          # s, length of the thesis's GAIN run (the backward Riccati integration)
SETTLE_TOLERANCE = 0.01  # relative, per F entry: what the table's settle times mean

STATE_NAMES = ("z", "w", "theta", "q")
STATE_UNITS = ("ft", "ft/s", "rad", "rad/s")
CONTROL_NAMES = ("stern_plane", "bow_plane")
# F(I, J) multiplies y_I (unit STATE_UNITS[I]) and, divided by c_J, gives delta_J in rad.
F_ROW_UNITS = ("rad/ft", "rad/(ft/s)", "rad/rad", "rad/(rad/s)")


# bytes: the most of a gain table file that is read (a bundled table's JSON is 134 KB)
MAX_GAIN_TABLE_FILE = 1 << 23


class GainsError(InputError):
    """A gain table or its design cannot serve the request: the message names the value, file or model."""


class Variant(Enum):
    """Which linear model the table was designed on: the thesis's own, or the plant's linearisation."""

    THESIS = "thesis"  # zdot = w, no hydrostatic pitch moment (eq. 2 as printed)
    FULL = "full"      # zdot = w - u_a theta, BG restoring moment in the pitch row

    @classmethod
    def parse(cls, value: "Variant | str") -> "Variant":
        if isinstance(value, cls):
            return value
        try:
            return cls(str(value).strip().lower())
        except ValueError:
            names = ", ".join(v.value for v in cls)
            raise GainsError(f"model variant {value!r} is unknown; use one of: {names}") from None


def positive(name: str, value, unit: str = "") -> float:
    """`value` as a float if it is positive and finite; GainsError naming it otherwise."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise GainsError(f"{name} = {value!r} is not a number") from None
    if not math.isfinite(x) or x <= 0.0:
        suffix = f" {unit}" if unit else ""
        raise GainsError(f"{name} = {value!r}{suffix} must be positive and finite")
    return x


@dataclass(frozen=True)
class Schedule:
    """The grid of the table: speeds (ft/s) for IU = 1.., weights w1 (1/ft^2) for IW1, w2 (1/rad^2) for IW2."""

    speeds_ftps: tuple[float, ...]
    w1: tuple[float, ...]
    w2: tuple[float, ...]

    def __post_init__(self):
        for name, values, unit in (("speed", self.speeds_ftps, "ft/s"), ("w1", self.w1, ""),
                                   ("w2", self.w2, "")):
            if not values:
                raise GainsError(f"schedule: no {name} values")
            for v in values:
                positive(name, v, unit)
            if any(b <= a for a, b in zip(values, values[1:])):
                raise GainsError(f"schedule: {name} values must increase strictly, got {list(values)}")

    @property
    def shape(self) -> tuple[int, int, int]:
        return (len(self.speeds_ftps), len(self.w1), len(self.w2))


# Thesis section III.A.1: u_a = 1 ... 18 times SPEED_STEP_FTPS (1 ... 18 kn), w1 and w2 five values each.
THESIS_SCHEDULE = Schedule(
    speeds_ftps=tuple(round(k * SPEED_STEP_FTPS, 6) for k in range(1, 19)),
    w1=(0.8, 0.9, 1.0, 1.1, 1.2),
    w2=(2400.0, 2700.0, 3000.0, 3300.0, 3600.0),
)


def _write_json(path: str | Path, text: str, what: str) -> Path:
    """Write a table file atomically, with ordinary permissions (fmu_common.files)."""
    path = Path(path)
    try:
        atomic_write(path, text)
    except OSError as exc:
        raise ProjectError(f"{path}: cannot write the {what}: {exc}") from None
    return path


def _read_json(path: str | Path):
    """A table file's JSON value (its size bounded by MAX_GAIN_TABLE_FILE), or a GainsError naming the file."""
    path = Path(path)
    try:
        return json.loads(read_text(path, f"{path}: cannot read", GainsError, limit=MAX_GAIN_TABLE_FILE))
    except json.JSONDecodeError as exc:
        raise GainsError(f"{path}: not valid JSON: {exc}") from None


@dataclass
class GainTable:
    """FF[IU-1, IW1-1, IW2-1, I-1, J-1] (F(I, J) of eq. 13 at nominal S) with what it was made from."""

    ff: np.ndarray                  # (n_speeds, n_w1, n_w2, 4, 2), F row I in F_ROW_UNITS[I]
    schedule: Schedule
    variant: Variant
    vehicle_name: str
    vehicle_file: str
    vehicle_sha256: str | None
    c1: float
    c2: float
    g: np.ndarray                   # (n_speeds, 4, 4) G per speed, thesis units
    b: np.ndarray                   # (n_speeds, 4, 2)
    settle_times: np.ndarray | None  # (n_speeds, n_w1, n_w2) s, nan = not settled in t_final
    end_rel_diff: np.ndarray | None  # (n_speeds, n_w1, n_w2) max_IJ |F(t_f-horizon) - F_ARE| / |F_ARE|
    t_final: float = T_FINAL
    step: float | None = None       # s, RK4 step
    k: np.ndarray | None = field(default=None, compare=False, repr=False)  # Riccati K per entry, not in the file
    timings: dict[str, float] = field(default_factory=dict, compare=False)  # s, not written to the file

    def measured_gains(self) -> np.ndarray:
        """FF for what the controller measures: y = [depth error, depth RATE dz/dt, pitch error, pitch rate].

        The controller differentiates depth samples, so its second signal is dz/dt, not w. In the thesis
        model dz/dt = w, so the table is used as it is (the thesis's own simplification, kept visible). In
        the full model dz/dt = w - u_a theta, so w = dz/dt + u_a theta and, with F acting on x = [z, w,
        theta, q], delta = S^-1 F^T T^-1 y: the pitch row becomes F(3, .) + u_a F(2, .) (u_a the table
        speed, ft/s).
        """
        if self.variant is Variant.THESIS:
            return self.ff
        f = self.ff.copy()
        f[..., 2, :] += np.asarray(self.schedule.speeds_ftps)[:, None, None, None] * self.ff[..., 1, :]
        return f

    def to_dict(self) -> dict:
        def nan_to_none(a):
            return None if a is None else [[[None if math.isnan(x) else float(x) for x in row2]
                                             for row2 in row1] for row1 in a.tolist()]
        return {
            "format": FORMAT,
            "description": "Dockhorn (1976) program GAIN: steady-state LQR gains F = -K B, table "
                           "FF[IU][IW1][IW2][I][J] (0-based here, thesis IU, IW1, IW2, I, J minus 1).",
            "vehicle": {"name": self.vehicle_name, "file": self.vehicle_file, "sha256": self.vehicle_sha256},
            "variant": self.variant.value,
            "control_law": "delta_J = (1/c_J) * sum_I F[I][J] * y_I, y = x - r = [z - z_ordered, w, "
                           "theta - theta_ordered, q]; delta in rad (J = 0 stern plane, 1 bow plane)",
            "state": [{"name": n, "unit": u} for n, u in zip(STATE_NAMES, STATE_UNITS)],
            "controls": [{"name": n, "unit": "rad"} for n in CONTROL_NAMES],
            "f_row_units": list(F_ROW_UNITS),
            "index_order": ["IU", "IW1", "IW2", "I", "J"],
            "speeds_ftps": list(self.schedule.speeds_ftps),
            "speeds_kn": [round(u / SPEED_STEP_FTPS, 6) for u in self.schedule.speeds_ftps],
            "w1": list(self.schedule.w1),
            "w1_unit": "1/ft^2 (weight on depth error squared)",
            "w2": list(self.schedule.w2),
            "w2_unit": "1/rad^2 (weight on pitch error squared)",
            "c1_nominal": self.c1,
            "c2_nominal": self.c2,
            "c_caveat": (f"The table is optimal for S = diag({self.c1:g}, {self.c2:g}) only. Other c1, c2 "
                         "applied at run time through S^-1 only scale the plane orders; the result is then "
                         "no longer the optimum for that S."),
            "source": "algebraic Riccati equation (batched Hamiltonian stable subspace + 2 Newton-Kleinman steps, "
                      "scipy.linalg.solve_continuous_are where the residual exceeds 1e-10)",
            "riccati_integration": {
                "method": "fixed-step RK4 of eq. (12) backwards from K(t_f) = 0",
                "t_final_s": self.t_final, "step_s": self.step,
                "settle_tolerance": SETTLE_TOLERANCE,
                "settle_definition": "smallest tau = t_f - t (s) after which every F(I,J) stays within "
                                     "1 % of its steady value up to tau = t_final; null = not settled",
                "settle_times_s": nan_to_none(self.settle_times),
                "end_rel_diff": None if self.end_rel_diff is None else self.end_rel_diff.tolist(),
            },
            "G": self.g.tolist(),
            "B": self.b.tolist(),
            "ff": self.ff.tolist(),
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=1) + "\n"

    def write_json(self, path: str | Path) -> Path:
        return _write_json(path, self.to_json(), "gain table")

    @classmethod
    def from_json(cls, path: str | Path) -> "GainTable":
        return cls.from_dict(_read_json(path), str(path))

    @classmethod
    def from_dict(cls, data: dict, where: str = "gains") -> "GainTable":
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            got = data.get("format") if isinstance(data, dict) else type(data).__name__
            raise GainsError(f"{where}: format {got!r} is not {FORMAT!r}")
        try:
            schedule = Schedule(tuple(data["speeds_ftps"]), tuple(data["w1"]), tuple(data["w2"]))
            ff = np.array(data["ff"], dtype=float)
            integ = data.get("riccati_integration") or {}
            settle = integ.get("settle_times_s")
            settle = None if settle is None else np.array(
                [[[math.nan if x is None else x for x in r2] for r2 in r1] for r1 in settle], dtype=float)
            end = integ.get("end_rel_diff")
            table = cls(
                ff=ff, schedule=schedule, variant=Variant.parse(data["variant"]),
                vehicle_name=data["vehicle"]["name"], vehicle_file=data["vehicle"]["file"],
                vehicle_sha256=data["vehicle"].get("sha256"),
                c1=float(data["c1_nominal"]), c2=float(data["c2_nominal"]),
                g=np.array(data["G"], dtype=float), b=np.array(data["B"], dtype=float),
                settle_times=settle, end_rel_diff=None if end is None else np.array(end, dtype=float),
                t_final=float(integ.get("t_final_s", T_FINAL)), step=integ.get("step_s"))
        except (KeyError, TypeError, ValueError) as exc:
            raise GainsError(f"{where}: malformed gain table ({type(exc).__name__}: {exc})") from None
        if ff.shape != schedule.shape + (4, 2) or not np.all(np.isfinite(ff)):
            raise GainsError(f"{where}: ff has shape {ff.shape}, expected {schedule.shape + (4, 2)} "
                             "of finite numbers")
        return table


def _index(name: str, value, size: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 1 <= value <= size:
        raise GainsError(f"{name} = {value!r} is out of range (1..{size}, thesis 1-based index)")
    return int(value) - 1


def gain_set(table: GainTable, iu: int, iw1: int, iw2: int) -> np.ndarray:
    """F (4x2) for thesis 1-based indices IU (speed), IW1, IW2; a copy."""
    ns, n1, n2 = table.schedule.shape
    return table.ff[_index("IU", iu, ns), _index("IW1", iw1, n1), _index("IW2", iw2, n2)].copy()


def weight_indices(w1: float, w2: float, schedule: Schedule = THESIS_SCHEDULE) -> tuple[int, int]:
    """(IW1, IW2), 1-based, of weights that are in the schedule; GainsError naming the value otherwise."""
    out = []
    for name, value, grid in (("w1", w1, schedule.w1), ("w2", w2, schedule.w2)):
        hits = [i for i, x in enumerate(grid) if math.isclose(float(value), x, rel_tol=1e-9)]
        if not hits:
            raise GainsError(f"{name} = {value!r} is not in the schedule ({', '.join(f'{x:g}' for x in grid)})")
        out.append(hits[0] + 1)
    return out[0], out[1]


# --------------------------------------------------------------------------------- the heading autopilot's table

HEADING_FORMAT = "dockhorn-heading-gains/1"
HEADING_STATE_NAMES = ("v", "r", "psi")
HEADING_STATE_UNITS = ("ft/s", "rad/s", "rad")
HEADING_F_ROW_UNITS = ("rad/(ft/s)", "rad/(rad/s)", "rad/rad")


@dataclass
class HeadingTable:
    """F[IU-1, I] of the rudder law dr = (1/c_r) sum_I F(I) y_I, y = [v, r, psi - psi_ordered] per speed,
    with the design's weights (Q = diag(0, w_r, w_psi), S = c_r) and the closed-loop poles of the law the
    firmware applies (v not measured: F(1) left out, docs/gains.md section 8)."""

    ff: np.ndarray                 # (n_speeds, 3): F(v), F(r), F(psi) in HEADING_F_ROW_UNITS
    speeds_ftps: tuple[float, ...]
    w_r: float                     # (s/rad)^2
    w_psi: float                   # 1/rad^2
    c_r: float
    vehicle_name: str
    vehicle_file: str
    vehicle_sha256: str | None
    g: np.ndarray                  # (n_speeds, 3, 3) thesis units
    b: np.ndarray                  # (n_speeds, 3, 1)
    poles: np.ndarray              # (n_speeds, 3) complex: eig(G + B F_out^T / c_r), F_out = (0, F(r), F(psi))

    def to_dict(self) -> dict:
        return {
            "format": HEADING_FORMAT,
            "description": "heading autopilot: steady-state LQR gains F = -K B of the sway/yaw/heading model "
                           "per speed, FF[IU][I] (0-based)",
            "vehicle": {"name": self.vehicle_name, "file": self.vehicle_file, "sha256": self.vehicle_sha256},
            "control_law": "dr = (1/c_r) * (F[1] r + F[2] (psi - psi_ordered)); F[0] (sway v) is not applied: "
                           "v is not measured",
            "state": [{"name": n, "unit": u} for n, u in zip(HEADING_STATE_NAMES, HEADING_STATE_UNITS)],
            "f_row_units": list(HEADING_F_ROW_UNITS),
            "speeds_ftps": list(self.speeds_ftps),
            "w_r": self.w_r, "w_psi": self.w_psi, "c_r": self.c_r,
            "G": self.g.tolist(), "B": self.b.tolist(),
            "poles_applied_law": [[[float(p.real), float(p.imag)] for p in row] for row in self.poles],
            "ff": self.ff.tolist(),
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=1) + "\n"

    def write_json(self, path: str | Path) -> Path:
        return _write_json(path, self.to_json(), "heading gain table")

    @classmethod
    def from_json(cls, path: str | Path) -> "HeadingTable":
        path = Path(path)
        data = _read_json(path)
        if not isinstance(data, dict) or data.get("format") != HEADING_FORMAT:
            got = data.get("format") if isinstance(data, dict) else type(data).__name__
            raise GainsError(f"{path}: format {got!r} is not {HEADING_FORMAT!r}")
        try:
            ff = np.array(data["ff"], dtype=float)
            table = cls(ff=ff, speeds_ftps=tuple(data["speeds_ftps"]), w_r=float(data["w_r"]),
                        w_psi=float(data["w_psi"]), c_r=float(data["c_r"]),
                        vehicle_name=data["vehicle"]["name"], vehicle_file=data["vehicle"]["file"],
                        vehicle_sha256=data["vehicle"].get("sha256"), g=np.array(data["G"], dtype=float),
                        b=np.array(data["B"], dtype=float),
                        poles=np.array([[complex(re, im) for re, im in row]
                                        for row in data["poles_applied_law"]]))
        except (KeyError, TypeError, ValueError) as exc:
            raise GainsError(f"{path}: malformed heading gain table ({type(exc).__name__}: {exc})") from None
        if ff.shape != (len(table.speeds_ftps), 3) or not np.all(np.isfinite(ff)):
            raise GainsError(f"{path}: ff has shape {ff.shape}, expected ({len(table.speeds_ftps)}, 3) of "
                             "finite numbers")
        return table
