"""Program GAIN of the thesis (Dockhorn 1976, sections II.B and III.A.1): LQR tracking gains for depth and pitch.

For a vehicle file and a speed u_a this module builds the linear two-degree-of-freedom model
x = [z, w, theta, q], u = [ds, db], xdot = G x + B u (THESIS UNITS: ft, ft/s, rad, rad/s, rad, u_a in ft/s),
solves the matrix Riccati equation (12) for Q = diag(w1, 0, w2, 0), S = diag(c1, c2), and collects the
steady-state gains F = -K B in the table FF(IU, IW1, IW2, I, J) that the controller firmware stores in ROM.

Sign convention (eq. 8 and 13): u* = -S^-1 B^T K y = S^-1 F^T y with F = -K B and y = x - r, so the
controller computes delta_J = (1/c_J) * sum_I F(I, J) * y_I exactly; no further sign.

The table comes from the algebraic Riccati equation at the nominal S = diag(10, 10): all entries at once from
the Hamiltonian's stable subspace plus Newton steps, scipy.linalg.solve_continuous_are for any entry whose
residual is not at round-off (single cases: scipy directly). The backward integration of (12) from K(t_f) = 0 over 200 s (batched fixed-step RK4) gives the
settle times and the plots, and the difference between its end value and the ARE is recorded per entry.
c1, c2 different from the nominal values at run time only scale the outputs (delta = S^-1 F^T y): the result
is then no longer the optimum for that S. See docs/gains.md for the derivation and the file format.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import time
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

import numpy as np
import scipy.linalg

from fmu_common.errors import InputError, ProjectError
from fmu_common.files import atomic_write
from plant_fmu.vehicle import DEFAULT_VEHICLE, VEHICLE_DIR, Vehicle, load_vehicle

FT = 0.3048            # m per ft (exact)
KNOT_FTPS = 1.689      # ft/s per knot, as the thesis (CONVENTIONS.md)
FORMAT = "dockhorn-gains/1"
C_NOMINAL = 10.0       # nominal c1 = c2 (dimensionless weight), the middle of the operator's 8..12
T_FINAL = 200.0        # s, length of the thesis's GAIN run
SETTLE_TOLERANCE = 0.01  # relative, per F entry
_MAX_STEP = 0.2        # s, largest RK4 step of the backward integration
_CTRB_TOL = 1e-9       # smallest/largest singular value of the scaled controllability matrix

STATE_NAMES = ("z", "w", "theta", "q")
STATE_UNITS = ("ft", "ft/s", "rad", "rad/s")
CONTROL_NAMES = ("stern_plane", "bow_plane")
# F(I, J) multiplies y_I (unit STATE_UNITS[I]) and, divided by c_J, gives delta_J in rad.
F_ROW_UNITS = ("rad/ft", "rad/(ft/s)", "rad/rad", "rad/(rad/s)")


class GainsError(InputError):
    """Program GAIN cannot serve the request; the message names the value."""


class VariantError(GainsError):
    """An unknown model-variant name."""


class WeightError(GainsError):
    """A weight that is not positive and finite, or not in the schedule."""


class ModelError(GainsError):
    """The linear model is degenerate (singular mass matrix, non-finite numbers, no stabilising solution)."""


class UncontrollableError(ModelError):
    """(G, B) is not controllable, so no steady-state gains exist."""


class GainsFileError(GainsError):
    """A gains.json file that cannot be read or does not follow the format."""


class OutputError(ProjectError):
    """The output file or plot directory cannot be written."""


class Variant(Enum):
    """Which linear model: the thesis's own, or the one that matches the plant's linearisation."""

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
            raise VariantError(f"model variant {value!r} is unknown; use one of: {names}") from None


def _positive(name: str, value, unit: str = "") -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise WeightError(f"{name} = {value!r} is not a number") from None
    if not math.isfinite(x) or x <= 0.0:
        suffix = f" {unit}" if unit else ""
        raise WeightError(f"{name} = {value!r}{suffix} must be positive and finite")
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
                raise WeightError(f"schedule: no {name} values")
            for v in values:
                _positive(name, v, unit)
            if any(b <= a for a, b in zip(values, values[1:])):
                raise WeightError(f"schedule: {name} values must increase strictly, got {list(values)}")

    @property
    def shape(self) -> tuple[int, int, int]:
        return (len(self.speeds_ftps), len(self.w1), len(self.w2))


# Thesis section III.A.1: u_a = 1.689 ... 30.402 ft/s (1 ... 18 kn), w1 and w2 five values each.
THESIS_SCHEDULE = Schedule(
    speeds_ftps=tuple(round(k * KNOT_FTPS, 6) for k in range(1, 19)),
    w1=(0.8, 0.9, 1.0, 1.1, 1.2),
    w2=(2400.0, 2700.0, 3000.0, 3300.0, 3600.0),
)


# ---------------------------------------------------------------------------------------------- the model

def _two_dof(vehicle: Vehicle, u_a: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Mass matrix M2, rate matrix R and control matrix D of M2 [wdot, qdot] = R [w, q] + D [ds, db].

    Heave and pitch (Gertler-Hagen, origin at the CG, linearised about u = u_c = u_a, w = q = 0, level)
    divided by rho/2 l^3 and rho/2 l^5; l in ft, u_a in ft/s. Rows in ft/s^2 and 1/s^2.
    """
    p = vehicle.prime
    l = vehicle.length / FT
    m, iy = vehicle.m_prime, vehicle.iy_prime
    m2 = np.array([[m - p("Zwdot"), -l * p("Zqdot")],
                   [-p("Mwdot") / l, iy - p("Mqdot")]])
    r = np.array([[u_a * p("Zw") / l, (m + p("Zq")) * u_a],
                  [u_a * p("Mw") / l ** 2, u_a * p("Mq") / l]])
    d = np.array([[u_a ** 2 * p("Zds") / l, u_a ** 2 * p("Zdb") / l],
                  [u_a ** 2 * p("Mds") / l ** 2, u_a ** 2 * p("Mdb") / l ** 2]])
    # hydrostatic pitch moment z_B B sin(theta) (z_B < 0: CB above CG, restoring), 1/s^2 per rad
    hydro = np.array([0.0, vehicle.r_b[2] * vehicle.buoyancy / (0.5 * vehicle.rho * vehicle.length ** 5)])
    return m2, r, d, hydro


def linear_model(vehicle: Vehicle, u_a_ftps: float, variant: Variant | str = Variant.THESIS
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(G, B) of xdot = G x + B u, x = [z ft, w ft/s, theta rad, q rad/s], u = [ds, db] rad, u_a in ft/s."""
    variant = Variant.parse(variant)
    u_a = _positive("u_a", u_a_ftps, "ft/s")
    m2, r, d, hydro = _two_dof(vehicle, u_a)
    det = float(np.linalg.det(m2))
    scale = abs(m2[0, 0] * m2[1, 1]) + abs(m2[0, 1] * m2[1, 0])
    if not math.isfinite(det) or det <= 1e-12 * scale:
        raise ModelError(f"vehicle {vehicle.name!r}: heave/pitch mass matrix is singular or not positive "
                         f"(DET = {det:.3e}); check m', I'y, Zwdot, Zqdot, Mwdot, Mqdot")
    inv = np.linalg.inv(m2)
    a = inv @ r
    b2 = inv @ d
    g = np.zeros((4, 4))
    b = np.zeros((4, 2))
    g[0, 1] = 1.0                      # zdot = w
    g[2, 3] = 1.0                      # thetadot = q
    g[1, [1, 3]], g[3, [1, 3]] = a[0], a[1]
    b[1], b[3] = b2[0], b2[1]
    if variant is Variant.FULL:
        g[0, 2] = -u_a                 # zdot = w cos(theta) - u sin(theta), linearised
        h = inv @ hydro
        g[1, 2], g[3, 2] = h[0], h[1]
    if not (np.all(np.isfinite(g)) and np.all(np.isfinite(b))):
        raise ModelError(f"vehicle {vehicle.name!r} at u_a = {u_a} ft/s: the linear model is not finite")
    return g, b


def check_controllable(g: np.ndarray, b: np.ndarray, what: str = "model") -> None:
    """Raise UncontrollableError unless [B, GB, G^2B, G^3B] has full rank (after row/column scaling)."""
    n = g.shape[0]
    blocks, blk = [], b
    for _ in range(n):
        norm = np.linalg.norm(blk)
        blocks.append(blk / norm if norm > 0 else blk)
        blk = g @ blk
    c = np.hstack(blocks)
    rows = np.linalg.norm(c, axis=1)
    if np.any(rows == 0) or not np.all(np.isfinite(c)):
        raise UncontrollableError(f"{what}: not controllable (a state is reached by no control)")
    s = np.linalg.svd(c / rows[:, None], compute_uv=False)
    if s[-1] < _CTRB_TOL * s[0]:
        raise UncontrollableError(f"{what}: not controllable (controllability matrix singular value ratio "
                                  f"{s[-1] / s[0]:.2e} < {_CTRB_TOL:.0e})")


def weights(w1: float, w2: float, c1: float = C_NOMINAL, c2: float = C_NOMINAL
            ) -> tuple[np.ndarray, np.ndarray]:
    """Q = diag(w1, 0, w2, 0) and S = diag(c1, c2), checked (Q >= 0 with w1, w2 > 0; S positive definite)."""
    w1, w2 = _positive("w1", w1), _positive("w2", w2)
    try:
        c1 = _positive("c1", c1)
        c2 = _positive("c2", c2)
    except WeightError as exc:
        raise WeightError(f"{exc} (S = diag(c1, c2) must be positive definite)") from None
    return np.diag([w1, 0.0, w2, 0.0]), np.diag([c1, c2])


def steady_riccati(g, b, w1, w2, c1=C_NOMINAL, c2=C_NOMINAL, what: str = "model") -> np.ndarray:
    """K of 0 = -KG - G^T K - Q + K B S^-1 B^T K (stabilising solution), symmetric 4x4."""
    q, s = weights(w1, w2, c1, c2)
    check_controllable(g, b, what)
    return _solve_are(g, b, q, s, what)


def _solve_are(g, b, q, s, what: str) -> np.ndarray:
    try:
        k = scipy.linalg.solve_continuous_are(g, b, q, s)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ModelError(f"{what}: the algebraic Riccati equation has no stabilising solution ({exc})") from None
    k = 0.5 * (k + k.T)
    if not np.all(np.isfinite(k)):
        raise ModelError(f"{what}: the Riccati solution is not finite")
    return k


def gains_from_k(k: np.ndarray, b: np.ndarray) -> np.ndarray:
    """F = -K B (eq. 13), 4x2; works on stacks of matrices too."""
    return -(k @ b)


def steady_gains(g, b, w1, w2, c1=C_NOMINAL, c2=C_NOMINAL, what: str = "model") -> np.ndarray:
    """Steady-state F = -K B (4x2) for Q = diag(w1, 0, w2, 0), S = diag(c1, c2); delta = S^-1 F^T y."""
    k = steady_riccati(g, b, w1, w2, c1, c2, what)
    f = gains_from_k(k, b)
    acl = closed_loop(g, b, f, c1, c2)
    worst = float(np.max(np.linalg.eigvals(acl).real))
    if not worst < 0.0:
        raise ModelError(f"{what}: the closed loop is not stable (largest real part {worst:.3e} 1/s)")
    return f


def _are_residual(k, g, r, q):
    """|0 = KG + G^T K - K R K + Q| relative to the size of its terms, per matrix of a stack."""
    res = riccati_rhs(k, g, r, q)
    kg = np.abs(k @ g).max(axis=(-2, -1))
    size = 2.0 * kg + np.abs(k @ r @ k).max(axis=(-2, -1)) + np.abs(q).max(axis=(-2, -1))
    return np.abs(res).max(axis=(-2, -1)) / size


def _batched_are(g, b, q, r, s, describe) -> np.ndarray:
    """Stabilising ARE solutions for stacks of (G, R = B S^-1 B^T, Q) at once.

    The stable invariant subspace [U1; U2] of the Hamiltonian [[G, -R], [-Q, -G^T]] gives K = U2 U1^-1
    (batched numpy eig: ~100x faster than one scipy call per entry), two Newton-Kleinman steps
    (A^T K' + K' A = -(Q + K R K), A = G - R K) polish it to round-off; an entry whose residual stays
    above 1e-10 is solved again by scipy.linalg.solve_continuous_are. Tests compare every entry to scipy."""
    n = g.shape[-1]
    ham = np.block([[g, -r], [-q, -np.swapaxes(g, -1, -2)]])
    lam, vec = np.linalg.eig(ham)
    order = np.argsort(lam.real, axis=-1)
    split_ok = (np.take_along_axis(lam.real, order[:, n - 1:n], -1)[:, 0] < 0) & \
               (np.take_along_axis(lam.real, order[:, n:n + 1], -1)[:, 0] > 0)
    u = np.take_along_axis(vec, order[:, None, :n], axis=-1)
    with np.errstate(all="ignore"):
        k = np.where(split_ok[:, None, None],
                     np.real(u[:, n:] @ np.linalg.pinv(u[:, :n])), 0.0)
        eye = np.eye(n)
        for _ in range(2):
            at = np.swapaxes(g - r @ k, -1, -2)
            lyap = (np.einsum("mij,kl->mikjl", at, eye) + np.einsum("ij,mkl->mikjl", eye, at)).reshape(-1, n * n,
                                                                                                      n * n)
            rhs = -(q + k @ r @ k).reshape(-1, n * n)
            k = np.linalg.solve(lyap, rhs[..., None])[..., 0].reshape(-1, n, n)
            k = 0.5 * (k + np.swapaxes(k, -1, -2))
        bad = ~(split_ok & np.all(np.isfinite(k), axis=(-2, -1)) & (_are_residual(k, g, r, q) < 1e-10))
    for m in np.nonzero(bad)[0]:
        k[m] = _solve_are(g[m], b[m], q[m], s, describe(m))
    return k


def closed_loop(g, b, f, c1=C_NOMINAL, c2=C_NOMINAL) -> np.ndarray:
    """G + B S^-1 F^T: the closed-loop matrix of ydot = G y + B u with u = S^-1 F^T y."""
    return g + b @ np.diag([1.0 / c1, 1.0 / c2]) @ np.swapaxes(f, -1, -2)


# ------------------------------------------------------------------------------- the backward integration

def riccati_rhs(k, g, r, q):
    """d K / d tau for tau = t_f - t (eq. 12 times -1): K G + G^T K - K R K + Q, R = B S^-1 B^T; stacks ok."""
    kg = k @ g
    return kg + np.swapaxes(kg, -1, -2) - k @ r @ k + q


def _step_size(t_final: float, mats) -> tuple[float, int]:
    """A fixed RK4 step: at most 0.2 s and dt * 2 |lambda|max <= 0.5, lambda over the open and closed loops
    (2 lambda: the Riccati flow near K linearises to A^T dK + dK A)."""
    lam = float(np.max(np.abs(np.linalg.eigvals(np.asarray(mats)))))
    dt = min(_MAX_STEP, 0.25 / max(lam, 1e-12))
    n = max(1, math.ceil(t_final / dt - 1e-9))
    return t_final / n, n


def _rk4(k, g, r, q, dt):
    k1 = riccati_rhs(k, g, r, q)
    k2 = riccati_rhs(k + 0.5 * dt * k1, g, r, q)
    k3 = riccati_rhs(k + 0.5 * dt * k2, g, r, q)
    k4 = riccati_rhs(k + dt * k3, g, r, q)
    k = k + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return 0.5 * (k + np.swapaxes(k, -1, -2))  # keep it exactly symmetric against round-off


@dataclass(frozen=True)
class RiccatiHistory:
    """K and F = -K B along tau = t_f - t (s), from K(tau = 0) = 0."""

    tau: np.ndarray  # (n+1,) s
    k: np.ndarray    # (n+1, 4, 4)
    f: np.ndarray    # (n+1, 4, 2)


def riccati_history(g, b, w1, w2, c1=C_NOMINAL, c2=C_NOMINAL, t_final: float = T_FINAL
                    ) -> RiccatiHistory:
    """Integrate (12) backwards from K(t_f) = 0 over t_final seconds (fixed-step RK4); every step kept."""
    q, s = weights(w1, w2, c1, c2)
    t_final = _positive("t_final", t_final, "s")
    r = b @ np.linalg.inv(s) @ b.T
    f_ss = steady_gains(g, b, w1, w2, c1, c2)
    dt, n = _step_size(t_final, [g, closed_loop(g, b, f_ss, c1, c2)])
    ks = np.empty((n + 1, 4, 4))
    ks[0] = 0.0
    for i in range(n):
        ks[i + 1] = _rk4(ks[i], g, r, q, dt)
    if not np.all(np.isfinite(ks)):
        raise ModelError("the backward Riccati integration diverged")
    return RiccatiHistory(tau=np.linspace(0.0, t_final, n + 1), k=ks, f=gains_from_k(ks, b))


def settle_ratio(f: np.ndarray, f_ss: np.ndarray, tol: float = SETTLE_TOLERANCE) -> np.ndarray:
    """max over I, J of |F_IJ - F_IJ_ss| / (tol |F_IJ_ss|) per sample: <= 1 means every entry is within tol."""
    return np.max(np.abs(f - f_ss) / (tol * np.abs(f_ss)), axis=(-2, -1))


def settle_from_ratio(tau: np.ndarray, ratio: np.ndarray) -> float:
    """The settle time (s): the last crossing of ratio = 1, linearly interpolated between samples.

    0 if the ratio never exceeds 1, nan if it still does at the last sample (not settled within the run)."""
    out = ratio > 1.0
    if out[-1]:
        return math.nan
    bad = np.nonzero(out)[0]
    if not bad.size:
        return 0.0
    k = bad[-1]
    frac = (ratio[k] - 1.0) / (ratio[k] - ratio[k + 1])
    return float(tau[k] + frac * (tau[k + 1] - tau[k]))


def settle_time(tau: np.ndarray, f: np.ndarray, f_ss: np.ndarray, tol: float = SETTLE_TOLERANCE) -> float:
    """Smallest tau_s (s) with |F_IJ(tau) - F_IJ_ss| <= tol |F_IJ_ss| for every I, J and every tau >= tau_s
    up to the end of the integration (interpolated between samples); nan if never settled."""
    return settle_from_ratio(tau, settle_ratio(f, f_ss, tol))


# ------------------------------------------------------------------------------------------------ the table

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
            "speeds_kn": [round(u / KNOT_FTPS, 6) for u in self.schedule.speeds_ftps],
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
        """Write atomically: a temporary file in the same folder, then rename over the target."""
        path = Path(path)
        text = self.to_json()
        try:
            atomic_write(path, text)
        except OSError as exc:
            raise OutputError(f"{path}: cannot write the gain table: {exc}") from None
        return path

    @classmethod
    def from_json(cls, path: str | Path) -> "GainTable":
        path = Path(path)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError) as exc:
            raise GainsFileError(f"{path}: cannot read: {exc}") from None
        except json.JSONDecodeError as exc:
            raise GainsFileError(f"{path}: not valid JSON: {exc}") from None
        return cls.from_dict(data, str(path))

    @classmethod
    def from_dict(cls, data: dict, where: str = "gains") -> "GainTable":
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            got = data.get("format") if isinstance(data, dict) else type(data).__name__
            raise GainsFileError(f"{where}: format {got!r} is not {FORMAT!r}")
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
            raise GainsFileError(f"{where}: malformed gain table ({type(exc).__name__}: {exc})") from None
        if ff.shape != schedule.shape + (4, 2) or not np.all(np.isfinite(ff)):
            raise GainsFileError(f"{where}: ff has shape {ff.shape}, expected {schedule.shape + (4, 2)} "
                                 "of finite numbers")
        return table


def _vehicle_file(vehicle: Vehicle) -> tuple[str, str | None]:
    path = Path(vehicle.path)
    try:
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        digest = None
    bundled = path.parent.resolve() == VEHICLE_DIR.resolve()
    return (path.name if bundled else str(path)), digest


def gain_table(vehicle: Vehicle, variant: Variant | str = Variant.THESIS, *, c1: float = C_NOMINAL,
               c2: float = C_NOMINAL, schedule: Schedule = THESIS_SCHEDULE, t_final: float = T_FINAL,
               integrate: bool = True) -> GainTable:
    """The whole table FF for a vehicle: ARE gains per (speed, w1, w2) and, if `integrate`, the settle
    times from the backward Riccati integration (all entries integrated together)."""
    variant = Variant.parse(variant)
    t_final = _positive("t_final", t_final, "s")
    _, s = weights(schedule.w1[0], schedule.w2[0], c1, c2)  # checks c1, c2 before any work
    s_inv = np.linalg.inv(s)
    ns, n1, n2 = schedule.shape
    gs, bs = zip(*(linear_model(vehicle, u, variant) for u in schedule.speeds_ftps))
    gs, bs = np.array(gs), np.array(bs)

    t0 = time.perf_counter()
    for iu, u in enumerate(schedule.speeds_ftps):
        check_controllable(gs[iu], bs[iu], f"vehicle {vehicle.name!r}, {variant.value} model, u_a = {u} ft/s")
    reps = n1 * n2
    g_all = np.repeat(gs, reps, axis=0)   # entry m = (iu * n1 + i1) * n2 + i2
    b_all = np.repeat(bs, reps, axis=0)
    r_all = b_all @ s_inv @ np.swapaxes(b_all, 1, 2)
    w1s, w2s = np.meshgrid(schedule.w1, schedule.w2, indexing="ij")
    q_all = np.zeros((ns * reps, 4, 4))
    q_all[:, 0, 0] = np.tile(w1s.ravel(), ns)
    q_all[:, 2, 2] = np.tile(w2s.ravel(), ns)

    def describe(m):
        iu, rest = divmod(int(m), reps)
        i1, i2 = divmod(rest, n2)
        return (f"vehicle {vehicle.name!r}, {variant.value} model, u_a = {schedule.speeds_ftps[iu]} ft/s, "
                f"w1 = {schedule.w1[i1]}, w2 = {schedule.w2[i2]}")

    k_all = _batched_are(g_all, b_all, q_all, r_all, s, describe)
    ff = gains_from_k(k_all, b_all).reshape(ns, n1, n2, 4, 2)
    acl = closed_loop(gs[:, None, None], bs[:, None, None], ff, c1, c2)
    worst = np.max(np.linalg.eigvals(acl).real, axis=-1)
    if not np.all(worst < 0.0):
        iu, i1, i2 = np.argwhere(~(worst < 0.0))[0]
        raise ModelError(f"vehicle {vehicle.name!r}, u_a = {schedule.speeds_ftps[iu]} ft/s, "
                         f"w1 = {schedule.w1[i1]}, w2 = {schedule.w2[i2]}: closed loop not stable "
                         f"(largest real part {worst[iu, i1, i2]:.3e} 1/s)")
    t_are = time.perf_counter() - t0

    settle = end_diff = step = None
    t_ric = 0.0
    if integrate:
        t0 = time.perf_counter()
        f_ss = ff.reshape(-1, 4, 2)
        acl = closed_loop(g_all, b_all, f_ss, c1, c2)
        step, n = _step_size(t_final, np.concatenate([gs, acl]))
        settle, f_end = _batched_settle_steps(g_all, b_all, q_all, r_all, f_ss, step, n, SETTLE_TOLERANCE)
        end_diff = np.max(np.abs(f_end - f_ss) / np.abs(f_ss), axis=(1, 2)).reshape(ns, n1, n2)
        settle = settle.reshape(ns, n1, n2)
        t_ric = time.perf_counter() - t0

    name, digest = _vehicle_file(vehicle)
    return GainTable(ff=ff, k=k_all.reshape(ns, n1, n2, 4, 4), schedule=schedule, variant=variant, vehicle_name=vehicle.name,
                     vehicle_file=name, vehicle_sha256=digest, c1=float(c1), c2=float(c2), g=gs, b=bs,
                     settle_times=settle, end_rel_diff=end_diff, t_final=t_final, step=step,
                     timings={"are_s": t_are, "riccati_s": t_ric})


def _batched_settle_steps(g, b, q, r, f_ss, dt, n, tol):
    """RK4 of many Riccati equations at once (stacks of 4x4); keeps only the settle ratio per step.

    Returns settle times (s, nan = still outside at the end) and F at the end of the integration."""
    k = np.zeros_like(g)
    ratio = np.empty((n + 1, g.shape[0]))
    ratio[0] = 1.0 / tol  # F(0) = 0: every entry 100 % off
    for i in range(1, n + 1):
        k = _rk4(k, g, r, q, dt)
        ratio[i] = settle_ratio(gains_from_k(k, b), f_ss, tol)
    if not np.all(np.isfinite(k)):
        raise ModelError("the backward Riccati integration diverged")
    tau = np.linspace(0.0, n * dt, n + 1)
    settle = np.array([settle_from_ratio(tau, ratio[:, m]) for m in range(g.shape[0])])
    return settle, gains_from_k(k, b)


def _index(name: str, value, size: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 1 <= value <= size:
        raise GainsError(f"{name} = {value!r} is out of range (1..{size}, thesis 1-based index)")
    return int(value) - 1


def gain_set(table: GainTable, iu: int, iw1: int, iw2: int) -> np.ndarray:
    """F (4x2) for thesis 1-based indices IU (speed), IW1, IW2; a copy."""
    ns, n1, n2 = table.schedule.shape
    return table.ff[_index("IU", iu, ns), _index("IW1", iw1, n1), _index("IW2", iw2, n2)].copy()


def weight_indices(w1: float, w2: float, schedule: Schedule = THESIS_SCHEDULE) -> tuple[int, int]:
    """(IW1, IW2), 1-based, of weights that are in the schedule; WeightError naming the value otherwise."""
    out = []
    for name, value, grid in (("w1", w1, schedule.w1), ("w2", w2, schedule.w2)):
        hits = [i for i, x in enumerate(grid) if math.isclose(float(value), x, rel_tol=1e-9)]
        if not hits:
            raise WeightError(f"{name} = {value!r} is not in the schedule ({', '.join(f'{x:g}' for x in grid)})")
        out.append(hits[0] + 1)
    return out[0], out[1]


# -------------------------------------------------------------------------------------------------- plots

PLOT_SPEEDS_FTPS = (5.07, 25.35)  # thesis Figs. 4.1-4.8 and 5.1-5.8


def plot_histories(vehicle: Vehicle, variant: Variant | str, out_dir: str | Path, *,
                   speeds_ftps=PLOT_SPEEDS_FTPS, w1: float = 1.0, w2: float = 3000.0,
                   c1: float = C_NOMINAL, c2: float = C_NOMINAL, t_final: float = T_FINAL) -> list[Path]:
    """One PNG per speed, eight panels F(I, J) versus tau = t_f - t, as the thesis's Figs. 4 and 5."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    variant = Variant.parse(variant)
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{out_dir}: cannot create the plot folder: {exc}") from None
    paths = []
    for u in speeds_ftps:
        g, b = linear_model(vehicle, u, variant)
        f_ss = steady_gains(g, b, w1, w2, c1, c2)
        hist = riccati_history(g, b, w1, w2, c1, c2, t_final)
        ts = settle_time(hist.tau, hist.f, f_ss)
        fig, axes = plt.subplots(4, 2, figsize=(10, 11), sharex=True)
        for i in range(4):
            for j in range(2):
                ax = axes[i, j]
                ax.plot(hist.tau, hist.f[:, i, j], color="black", lw=1.2)
                ax.axhline(f_ss[i, j], color="tab:blue", ls="--", lw=0.8)
                if math.isfinite(ts):
                    ax.axvline(ts, color="tab:red", ls=":", lw=0.8)
                ax.set_title(f"F({i + 1},{j + 1}) vs time   [{F_ROW_UNITS[i]}]", fontsize=10)
                ax.grid(True, alpha=0.3)
                if i == 3:
                    ax.set_xlabel("integration time tau = t_f - t (s)")
        settle_txt = f"{ts:.1f} s" if math.isfinite(ts) else f"not within {t_final:g} s"
        fig.suptitle(f"UA = {u:.2f} FT/SEC   {vehicle.name}, {variant.value} model, w1 = {w1:g}, w2 = {w2:g}, "
                     f"c1 = {c1:g}, c2 = {c2:g}\ndashed: steady state (ARE); dotted: 1 % settle time "
                     f"{settle_txt}", fontsize=10)
        fig.tight_layout(rect=(0, 0, 1, 0.95))
        path = out_dir / f"gains_{vehicle.name}_{variant.value}_u{u:.2f}.png"
        try:
            fig.savefig(path, dpi=90)
        except OSError as exc:
            raise OutputError(f"{path}: cannot write the plot: {exc}") from None
        finally:
            plt.close(fig)
        paths.append(path)
    return paths


# ---------------------------------------------------------------------------------------------------- CLI

class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit code 2, as for every other bad input
        self.exit(2, f"{self.prog}: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="python -m controller_fmu.gains",
        description="Program GAIN (Dockhorn 1976): steady-state LQR depth/pitch gains F = -K B for every "
                    "speed 1..18 kn (1.689..30.402 ft/s), w1 in {0.8..1.2}, w2 in {2400..3600}, written as "
                    "the table FF[IU][IW1][IW2][I][J] in JSON (see docs/gains.md). The controller applies "
                    "delta = S^-1 F^T y; c1, c2 other than the nominal values only scale the outputs.")
    p.add_argument("--vehicle", default=DEFAULT_VEHICLE,
                   help=f"bundled vehicle name or path to a vehicle file (default {DEFAULT_VEHICLE})")
    p.add_argument("--out", default="gains.json", help="output JSON file, written atomically (default "
                   "gains.json)")
    p.add_argument("--variant", default=Variant.THESIS.value,
                   help="linear model: 'thesis' (zdot = w, no BG moment, as the thesis) or 'full' (adds "
                        "-u_a theta to zdot and the BG restoring moment) (default thesis)")
    p.add_argument("--c1", type=float, default=C_NOMINAL,
                   help=f"nominal stern-plane control weight for the table (default {C_NOMINAL:g})")
    p.add_argument("--c2", type=float, default=C_NOMINAL,
                   help=f"nominal bow-plane control weight for the table (default {C_NOMINAL:g})")
    p.add_argument("--t-final", type=float, default=T_FINAL,
                   help=f"length of the backward Riccati integration in s (default {T_FINAL:g})")
    p.add_argument("--plot", metavar="DIR",
                   help="also write F(I,J) vs time PNGs at u_a = 5.07 and 25.35 ft/s (w1 = 1, w2 = 3000)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        vehicle = load_vehicle(args.vehicle)
        variant = Variant.parse(args.variant)
        table = gain_table(vehicle, variant, c1=args.c1, c2=args.c2, t_final=args.t_final)
        path = table.write_json(args.out)
        print(f"wrote {path}: FF{list(table.ff.shape)} for {vehicle.name}, {variant.value} model, "
              f"c1 = {table.c1:g}, c2 = {table.c2:g} "
              f"(ARE {table.timings['are_s']:.2f} s, Riccati integration {table.timings['riccati_s']:.2f} s)")
        i1, i2 = weight_indices(1.0, 3000.0, table.schedule)
        print("settle time (1 %, w1 = 1, w2 = 3000) per speed:")
        for u, ts in zip(table.schedule.speeds_ftps, table.settle_times[:, i1 - 1, i2 - 1]):
            txt = f"{ts:6.1f} s" if math.isfinite(ts) else f"> {table.t_final:g} s"
            print(f"  u_a = {u:7.3f} ft/s ({u / KNOT_FTPS:4.1f} kn): {txt}")
        if args.plot:
            for p in plot_histories(vehicle, variant, args.plot, c1=args.c1, c2=args.c2, t_final=args.t_final):
                print(f"wrote {p}")
    except ProjectError as exc:
        print(f"gains: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
