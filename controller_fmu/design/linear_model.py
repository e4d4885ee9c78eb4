"""The thesis's linear two-degree-of-freedom model xdot = G x + B u of a vehicle file (eqs. 1-2, corrected).

x = [z, w, theta, q], u = [ds, db], THESIS UNITS: ft, ft/s, rad, rad/s, rad, speed u_a in ft/s. Two
variants (gain_table.Variant): the thesis's own and the full linearisation of the plant. docs/gains.md
section 1 derives it.
"""

from __future__ import annotations

import math

import numpy as np

from controller_fmu.gain_table import GainsError, Variant, positive
from fmu_common.units import FT
from plant_fmu.vehicle import Vehicle

_CTRB_TOL = 1e-9       # smallest/largest singular value of the scaled controllability matrix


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



def _inverse_mass(vehicle: Vehicle, m2: np.ndarray, plane: str, coefficients: str) -> np.ndarray:
    """M2^-1 of a 2-DOF model, or a GainsError naming the coefficients when M2 is singular or not positive
    (its determinant at most 1e-12 of the size of its terms)."""
    det = float(np.linalg.det(m2))
    scale = abs(m2[0, 0] * m2[1, 1]) + abs(m2[0, 1] * m2[1, 0])
    if not math.isfinite(det) or det <= 1e-12 * scale:
        raise GainsError(f"vehicle {vehicle.name!r}: {plane} mass matrix is singular or not positive "
                         f"(DET = {det:.3e}); check {coefficients}")
    return np.linalg.inv(m2)

def linear_model(vehicle: Vehicle, u_a_ftps: float, variant: Variant | str = Variant.THESIS
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(G, B) of xdot = G x + B u, x = [z ft, w ft/s, theta rad, q rad/s], u = [ds, db] rad, u_a in ft/s."""
    variant = Variant.parse(variant)
    u_a = positive("u_a", u_a_ftps, "ft/s")
    m2, r, d, hydro = _two_dof(vehicle, u_a)
    inv = _inverse_mass(vehicle, m2, "heave/pitch", "m', I'y, Zwdot, Zqdot, Mwdot, Mqdot")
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
        raise GainsError(f"vehicle {vehicle.name!r} at u_a = {u_a} ft/s: the linear model is not finite")
    return g, b


def check_controllable(g: np.ndarray, b: np.ndarray, what: str = "model") -> None:
    """Raise GainsError unless [B, GB, G^2B, G^3B] has full rank (after row/column scaling)."""
    n = g.shape[0]
    blocks, blk = [], b
    for _ in range(n):
        norm = np.linalg.norm(blk)
        blocks.append(blk / norm if norm > 0 else blk)
        blk = g @ blk
    c = np.hstack(blocks)
    rows = np.linalg.norm(c, axis=1)
    if np.any(rows == 0) or not np.all(np.isfinite(c)):
        raise GainsError(f"{what}: not controllable (a state is reached by no control)")
    s = np.linalg.svd(c / rows[:, None], compute_uv=False)
    if s[-1] < _CTRB_TOL * s[0]:
        raise GainsError(f"{what}: not controllable (controllability matrix singular value ratio "
                         f"{s[-1] / s[0]:.2e} < {_CTRB_TOL:.0e})")


# ------------------------------------------------------------------------------- the lateral (heading) model

def _sway_yaw(vehicle: Vehicle, u_a: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass matrix M2, rate matrix R and control column D of M2 [vdot, rdot] = R [v, r] + D dr.

    Sway and yaw (Gertler-Hagen, origin at the CG, linearised about u = u_c = u_a, v = r = 0, level, roll
    left out), divided by rho/2 l^3 and rho/2 l^5 as the heave/pitch model: sway m (vdot + u r) = Y gives
    (m' - Y'vdot) vdot - l Y'rdot rdot = (u Y'v / l) v + (Y'r - m') u r + (u^2 Y'dr / l) dr; yaw
    I'z rdot = N gives -(N'vdot / l) vdot + (I'z - N'rdot) rdot = (u N'v / l^2) v + (u N'r / l) r
    + (u^2 N'dr / l^2) dr. l in ft, u_a in ft/s."""
    p = vehicle.prime
    l = vehicle.length / FT
    m = vehicle.m_prime
    iz = float(vehicle.inertia[2, 2]) / (0.5 * vehicle.rho * vehicle.length ** 5)
    m2 = np.array([[m - p("Yvdot"), -l * p("Yrdot")],
                   [-p("Nvdot") / l, iz - p("Nrdot")]])
    r = np.array([[u_a * p("Yv") / l, (p("Yr") - m) * u_a],
                  [u_a * p("Nv") / l ** 2, u_a * p("Nr") / l]])
    d = np.array([u_a ** 2 * p("Ydr") / l, u_a ** 2 * p("Ndr") / l ** 2])
    return m2, r, d


def lateral_model(vehicle: Vehicle, u_a_ftps: float) -> tuple[np.ndarray, np.ndarray]:
    """(G, B) of xdot = G x + B dr, x = [v ft/s, r rad/s, psi rad], dr (rudder) rad, u_a in ft/s; psidot = r
    (level flight). The heading autopilot's design model (docs/gains.md section 8)."""
    u_a = positive("u_a", u_a_ftps, "ft/s")
    m2, r, d = _sway_yaw(vehicle, u_a)
    inv = _inverse_mass(vehicle, m2, "sway/yaw", "m', I'z, Yvdot, Yrdot, Nvdot, Nrdot")
    g = np.zeros((3, 3))
    g[:2, :2] = inv @ r
    g[2, 1] = 1.0                      # psidot = r
    b = np.zeros((3, 1))
    b[:2, 0] = inv @ d
    if not (np.all(np.isfinite(g)) and np.all(np.isfinite(b))):
        raise GainsError(f"vehicle {vehicle.name!r} at u_a = {u_a} ft/s: the lateral model is not finite")
    return g, b
