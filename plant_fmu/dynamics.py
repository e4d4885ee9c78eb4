"""The nonlinear six-degree-of-freedom submarine: a pure function of time, state, inputs and vehicle.

Equations: the Gertler-Hagen standard submarine equations as the thesis gives them (Dockhorn 1976,
Appendix A1-A2; Gertler & Hagen, NSRDC report 2510, 1967), written about body axes with the origin at the
centre of gravity, solved as A * DOT = Z:

- A: rigid-body mass and inertia plus the added-mass derivatives (constant, inverted once);
- Z: the remaining terms - rigid-body Coriolis terms m(vr - wq), ..., -omega x (I omega); the
  hydrodynamic terms rho/2 L^k X' (products) listed in plant_fmu.vehicle.COEFFICIENTS; strip-theory
  cross-flow drag; hydrostatics (weight at the CG, buoyancy at r_B); propulsion
  (Fx)_P = rho/2 L^2 (a1 u^2 + a2 u u_c + a3 u_c^2), the thesis's rho/2 L^2 u^2 (a1 + a2 n' + a3 n'^2);
- earth-fixed kinematics with Euler angles (z-y-x: heading, pitch, roll).

The "(n' - 1)" propeller-loading terms are written as (u_c - u)/u so that u -> 0 does not divide by zero
where the product already contains u. Forward motion only (u > 0), as the thesis's propulsion data.

State x (SI): [u, v, w, p, q, r, north, east, depth, roll, pitch, heading].
Inputs: (stern_plane, bow_plane, rudder) actual deflections in rad and command speed u_c in m/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from plant_fmu.vehicle import COEFFICIENTS, Vehicle

STATE_NAMES = ("u", "v", "w", "p", "q", "r", "north", "east", "depth", "roll", "pitch", "heading")
N_STATES = len(STATE_NAMES)

# Below this forward speed (m/s) the v^2 (n'-1) and w^2 (n'-1) terms use it instead of u.
_U_FLOOR = 0.01


@dataclass(frozen=True)
class PlantModel:
    """A vehicle turned into SI constants for `derivatives`: built once, used millions of times."""

    vehicle: Vehicle
    a_inv: tuple[tuple[float, ...], ...]  # inverse of the 6x6 mass matrix A
    d: dict[str, float]                   # rho/2 L^k X' for every coefficient (0 where absent)
    loading_factor: float
    prop: tuple[float, float, float]      # rho/2 L^2 (a1, a2, a3)
    mass: float
    weight: float
    buoyancy: float
    inertia: tuple[tuple[float, ...], ...]
    r_b: tuple[float, float, float]
    cross_flow: tuple[tuple[float, float, float], ...]  # per station: (x, 0.5 rho Cdy h w, 0.5 rho Cdz b w)

    @classmethod
    def from_vehicle(cls, vehicle: Vehicle) -> "PlantModel":
        a_inv = np.linalg.inv(vehicle.mass_matrix())
        d = {name: vehicle.dimensional(name) for name in COEFFICIENTS}
        q2 = 0.5 * vehicle.rho * vehicle.length ** 2
        stations = ()
        cf = vehicle.cross_flow
        if cf is not None:
            stations = tuple(
                (x, 0.5 * vehicle.rho * cf.Cdy * h * w, 0.5 * vehicle.rho * cf.Cdz * b * w)
                for x, b, h, w in zip(cf.x, cf.breadth, cf.height, cf.trapezoid_weights()))
        return cls(
            vehicle=vehicle, a_inv=tuple(tuple(float(c) for c in row) for row in a_inv), d=d,
            loading_factor=vehicle.loading_factor,
            prop=(q2 * vehicle.a1, q2 * vehicle.a2, q2 * vehicle.a3),
            mass=vehicle.mass, weight=vehicle.weight, buoyancy=vehicle.buoyancy,
            inertia=tuple(tuple(float(c) for c in row) for row in vehicle.inertia),
            r_b=vehicle.r_b, cross_flow=stations)


def forces(state, inputs, model: PlantModel) -> tuple[float, ...]:
    """The right-hand side Z (N, N m) of A * DOT = Z: everything but the added-mass terms."""
    u, v, w, p, q, r = state[0], state[1], state[2], state[3], state[4], state[5]
    phi, theta = state[9], state[10]
    ds, db, dr, uc = inputs
    d = model.d
    m = model.mass

    uu = u * u
    vw_speed = math.sqrt(v * v + w * w)
    # propeller loading: (n' - 1) * u = u_c - u, scaled by the vehicle's loading factor
    du = (uc - u) * model.loading_factor
    u_safe = u if abs(u) > _U_FLOOR else math.copysign(_U_FLOOR, u if u != 0.0 else 1.0)
    n1 = du / u_safe

    a1, a2, a3 = model.prop
    X = (d["Xpp"] * p * p + d["Xqq"] * q * q + d["Xrr"] * r * r + d["Xpr"] * p * r
         + d["Xwq"] * w * q + d["Xvp"] * v * p + d["Xvr"] * v * r
         + u * (d["Xqds"] * q * ds + d["Xqdb"] * q * db + d["Xrdr"] * r * dr)
         + d["Xuu"] * uu + d["Xvv"] * v * v + d["Xww"] * w * w
         + u * (d["Xvdr"] * v * dr + d["Xwds"] * w * ds + d["Xwdb"] * w * db)
         + uu * (d["Xdsds"] * ds * ds + d["Xdbdb"] * db * db + d["Xdrdr"] * dr * dr)
         + du * (d["Xqdsn"] * q * ds + d["Xwdsn"] * w * ds + d["Xdsdsn"] * u * ds * ds)
         + n1 * (d["Xvvn"] * v * v + d["Xwwn"] * w * w)
         + a1 * uu + a2 * u * uc + a3 * uc * uc)
    Y = (d["Ypq"] * p * q + d["Yqr"] * q * r + d["Ypabsp"] * p * abs(p)
         + u * (d["Yp"] * p + d["Yr"] * r) + d["Yvq"] * v * q + d["Ywp"] * w * p + d["Ywr"] * w * r
         + d["Ystar"] * uu + d["Yv"] * u * v + d["Yvw"] * v * w + d["Yvabsv"] * v * vw_speed
         + d["Ydr"] * uu * dr
         + du * (d["Yrn"] * r + d["Yvn"] * v + d["Ydrn"] * u * dr))
    Z = (d["Zpp"] * p * p + d["Zpr"] * p * r + d["Zrr"] * r * r
         + d["Zq"] * u * q + d["Zvp"] * v * p + d["Zvr"] * v * r
         + d["Zstar"] * uu + d["Zw"] * u * w + d["Zabsw"] * u * abs(w) + d["Zwabsw"] * w * vw_speed
         + d["Zvv"] * v * v + uu * (d["Zds"] * ds + d["Zdb"] * db)
         + du * (d["Zqn"] * q + d["Zwn"] * w + d["Zdsn"] * u * ds))
    K = (d["Kpq"] * p * q + d["Kqr"] * q * r + d["Kpabsp"] * p * abs(p)
         + u * (d["Kp"] * p + d["Kr"] * r) + d["Kvq"] * v * q + d["Kwp"] * w * p + d["Kwr"] * w * r
         + d["Kstar"] * uu + d["Kv"] * u * v + d["Kvw"] * v * w + uu * (d["Kdb"] * db + d["Kdr"] * dr)
         + du * d["Kpn"] * p)
    M = (d["Mpp"] * p * p + d["Mpr"] * p * r + d["Mrr"] * r * r
         + d["Mq"] * u * q + d["Mvp"] * v * p + d["Mvr"] * v * r
         + d["Mstar"] * uu + d["Mw"] * u * w + d["Mabsw"] * u * abs(w) + d["Mwabsw"] * w * vw_speed
         + d["Mvv"] * v * v + uu * (d["Mds"] * ds + d["Mdb"] * db)
         + du * (d["Mqn"] * q + d["Mwn"] * w + d["Mdsn"] * u * ds))
    N = (d["Npq"] * p * q + d["Nqr"] * q * r
         + u * (d["Np"] * p + d["Nr"] * r) + d["Nvq"] * v * q + d["Nwp"] * w * p + d["Nwr"] * w * r
         + d["Nstar"] * uu + d["Nv"] * u * v + d["Nvw"] * v * w + d["Nvabsv"] * v * vw_speed
         + d["Ndr"] * uu * dr
         + du * (d["Nrn"] * r + d["Nvn"] * v + d["Ndrn"] * u * dr))

    # strip-theory cross-flow drag, local cross-flow velocity (v + x r, w - x q) at each station
    for x, cy, cz in model.cross_flow:
        vl = v + x * r
        wl = w - x * q
        ucf = math.sqrt(vl * vl + wl * wl)
        if ucf > 1e-9:
            drag = (cy * vl * vl + cz * wl * wl) / ucf
            fy = -drag * vl
            fz = -drag * wl
            Y += fy
            Z += fz
            M -= x * fz
            N += x * fy

    # hydrostatics: weight at the origin (CG), buoyancy at r_B
    st, ct = math.sin(theta), math.cos(theta)
    sp, cp = math.sin(phi), math.cos(phi)
    wb = model.weight - model.buoyancy
    B = model.buoyancy
    xb, yb, zb = model.r_b
    X += -wb * st
    Y += wb * ct * sp
    Z += wb * ct * cp
    K += -yb * B * ct * cp + zb * B * ct * sp
    M += zb * B * st + xb * B * ct * cp
    N += -xb * B * ct * sp - yb * B * st

    # rigid-body terms moved to the right: m (v r - w q, w p - u r, u q - v p), -omega x (I omega)
    X += m * (v * r - w * q)
    Y += m * (w * p - u * r)
    Z += m * (u * q - v * p)
    (i11, i12, i13), (i21, i22, i23), (i31, i32, i33) = model.inertia
    hx = i11 * p + i12 * q + i13 * r
    hy = i21 * p + i22 * q + i23 * r
    hz = i31 * p + i32 * q + i33 * r
    K -= q * hz - r * hy
    M -= r * hx - p * hz
    N -= p * hy - q * hx
    return (X, Y, Z, K, M, N)


def derivatives(t: float, state, inputs, model: PlantModel) -> list[float]:
    """d(state)/dt for state [u v w p q r north east depth roll pitch heading] (SI) at time t (s)."""
    f = forces(state, inputs, model)
    a = model.a_inv
    acc = [a[i][0] * f[0] + a[i][1] * f[1] + a[i][2] * f[2] + a[i][3] * f[3] + a[i][4] * f[4]
           + a[i][5] * f[5] for i in range(6)]

    u, v, w, p, q, r = state[0], state[1], state[2], state[3], state[4], state[5]
    phi, theta, psi = state[9], state[10], state[11]
    sphi, cphi = math.sin(phi), math.cos(phi)
    sth, cth = math.sin(theta), math.cos(theta)
    spsi, cpsi = math.sin(psi), math.cos(psi)
    north_dot = (u * cpsi * cth + v * (cpsi * sth * sphi - spsi * cphi)
                 + w * (spsi * sphi + cpsi * cphi * sth))
    east_dot = (u * spsi * cth + v * (cpsi * cphi + sphi * sth * spsi)
                + w * (sth * spsi * cphi - cpsi * sphi))
    depth_dot = -u * sth + v * cth * sphi + w * cth * cphi
    phi_dot = p + (q * sphi + r * cphi) * sth / cth
    theta_dot = q * cphi - r * sphi
    psi_dot = (q * sphi + r * cphi) / cth
    acc.extend((north_dot, east_dot, depth_dot, phi_dot, theta_dot, psi_dot))
    return acc
