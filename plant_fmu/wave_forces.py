"""Wave forces on the hull by strip theory: generalised forces added to the calm-water equations.

The calm-water hydrodynamics stay in plant_fmu.terms; the sea only adds (X, Y, Z, K, M, N) at each call,
turned into accelerations by the same A^-1 (docs/plant.md "The sea" derives each line):

1. first order, per unit length at section x (FK = Froude-Krylov, the pressure of the undisturbed wave;
   the added-mass term is the diffraction force of a slender section, Newman 1977 sec. 4.13 / 7.5):
       f = (rho S(x) + m_a(x)) a_f          (sway, heave; surge: rho S a_f only)
   with a_f the orbital acceleration at the section's depth, in body axes;
2. second order: the same coefficients times grad(|u_f|^2 / 2), the convective part of the fluid
   acceleration Du/Dt (G. I. Taylor 1928: a body in a non-uniform flow feels (rho V + m_a) Du/Dt); its
   mean is the suction toward the surface, rho S (1 + C_a) sum_j k_j A_j^2 w_j^2 e^(-2 k_j d) per length;
3. the orbital velocity in the relative-velocity terms: the cross-flow drag of each station
   (plant_fmu.dynamics) with (v + x r - v_f, w - x q - w_f) instead of (v + x r, w - x q), and the linear
   lift terms Yv, Nv, Zw, Mw with the hull mean of v_f, w_f; added as the difference to the calm terms.

Sections: the vehicle file gives breadth b and height h per cross-flow station. The section is the ellipse
in that box, areas scaled so that their trapezoidal sum is the displaced volume B / (rho g) (the bundled
files' boxes hold 22 % of it); its added mass per length rho pi b^2 / 4 (heave) and rho pi h^2 / 4 (sway)
(an ellipse, Newman 1977 Table 4.1), scaled so the hull sums equal the file's -Zwdot and -Yvdot, so a
neutrally buoyant boat at rest in a uniformly accelerating flow moves with it.
"""

from __future__ import annotations

import math

import numpy as np

from fmu_common.errors import InputError
from plant_fmu.dynamics import cross_flow_stations, inverse_mass_rows
from plant_fmu.seaway import Seaway, StationLine, sequential_sum
from plant_fmu.terms import EQUATIONS
from plant_fmu.vehicle import Vehicle


LIFT_TERMS = ("Yv", "Nv", "Zw", "Mw")   # the linear lift terms that see the hull mean of the orbital flow


class HullStrips:
    """The per-station constants of one vehicle's hull that the sea needs (docstring above): computed once,
    here for the Python plant and at generation time for the native one (plant_fmu.tools.native_plant
    writes these very numbers as C literals)."""

    def __init__(self, vehicle: Vehicle):
        cf = vehicle.cross_flow
        if cf is None:
            raise InputError(f"vehicle {vehicle.name!r} has no [cross_flow] stations: the sea needs them")
        self.line = StationLine(cf.x)
        wt = np.array(cf.trapezoid_weights())
        b, h = np.array(cf.breadth), np.array(cf.height)
        volume = vehicle.buoyancy / (vehicle.rho * vehicle.g)
        area = math.pi * b * h / 4.0
        area *= volume / float(np.dot(wt, area))
        mz = b * b * (-vehicle.dimensional("Zwdot") / float(np.dot(wt, b * b)))
        my = h * h * (-vehicle.dimensional("Yvdot") / float(np.dot(wt, h * h)))
        # per-station weights of the body-axis fluid acceleration (kg): FK (+ added mass)
        self.x = np.array(cf.x)
        self.cx = vehicle.rho * area * wt
        self.cy = (vehicle.rho * area + my) * wt
        self.cz = (vehicle.rho * area + mz) * wt
        self.drag = [(x, cy, cz) for x, cy, cz in cross_flow_stations(vehicle)]
        self.mean_weights = wt / wt.sum()
        self.lift = {n: vehicle.dimensional(n) for n in LIFT_TERMS}
        self.inverse_mass = inverse_mass_rows(vehicle)


class SeaForces:
    """The sea acting on one vehicle: built once per run, called at every right-hand-side evaluation."""

    def __init__(self, vehicle: Vehicle, seaway: Seaway):
        self.hull = HullStrips(vehicle)
        self.seaway = seaway

    def generalised_force(self, t: float, state) -> list[float]:
        """(X, Y, Z, K, M, N) of the sea (N, N m) in body axes about the CG at time t (s).

        Every operation as plant_fmu/native/seaway.c does it: per-station arithmetic elementwise, every sum
        over the stations left to right."""
        hull, sea = self.hull, self.seaway
        u, v, w, _p, q, r = state[0:6]
        north, east, depth, phi, theta, psi = state[6:12]
        sp, cp, st, ct = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta)
        ss, cs = math.sin(psi), math.cos(psi)
        # station x (x, 0, 0) lies at along-travel distance s0 + x along and depth depth - x st
        along = (cs * ct) * sea.cos_chi + (ss * ct) * sea.sin_chi
        uh, wd, ah, ad, grad_down = sea.line_kinematics(t, hull.line, sea.along(north, east), depth, along, st)
        # NED velocity and acceleration (+ grad(|u|^2/2) downward) into body axes: body = R^T ned, R the
        # z-y-x rotation body -> earth
        vn, ve = uh * sea.cos_chi, uh * sea.sin_chi
        an, ae, adown = ah * sea.cos_chi, ah * sea.sin_chi, ad + grad_down
        r00, r01, r02 = cs * ct, ss * ct, -st
        r10, r11, r12 = cs * st * sp - ss * cp, ss * st * sp + cs * cp, ct * sp
        r20, r21, r22 = cs * st * cp + ss * sp, ss * st * cp - cs * sp, ct * cp
        ab0 = r00 * an + r01 * ae + r02 * adown
        ab1 = r10 * an + r11 * ae + r12 * adown
        ab2 = r20 * an + r21 * ae + r22 * adown
        vb1 = (r10 * vn + r11 * ve + r12 * wd).tolist()
        vb2 = (r20 * vn + r21 * ve + r22 * wd).tolist()
        fy, fz = hull.cy * ab1, hull.cz * ab2
        X = sequential_sum((hull.cx * ab0).tolist())
        Y = sequential_sum(fy.tolist())
        Z = sequential_sum(fz.tolist())
        M = -sequential_sum((hull.x * fz).tolist())
        N = sequential_sum((hull.x * fy).tolist())
        # relative velocity in the cross-flow drag: the difference to the calm drag
        for (xs, cy, cz), vf, wf in zip(hull.drag, vb1, vb2):
            vl, wl = v + xs * r, w - xs * q
            dy, dz = _drag(cy, cz, vl - vf, wl - wf)
            cy0, cz0 = _drag(cy, cz, vl, wl)
            Y += dy - cy0
            Z += dz - cz0
            M -= xs * (dz - cz0)
            N += xs * (dy - cy0)
        # and in the linear lift terms, with the hull mean of the orbital velocity
        vm = sequential_sum((hull.mean_weights * vb1).tolist())
        wm = sequential_sum((hull.mean_weights * vb2).tolist())
        Y -= hull.lift["Yv"] * u * vm
        N -= hull.lift["Nv"] * u * vm
        Z -= hull.lift["Zw"] * u * wm
        M -= hull.lift["Mw"] * u * wm
        return [X, Y, Z, 0.0, M, N]   # K: every section force passes through the hull's axis

    def add(self, t: float, state, d: list[float]) -> list[float]:
        """d(state)/dt of the calm equations plus A^-1 times the sea's generalised force."""
        force = dict(zip(EQUATIONS, self.generalised_force(t, state)))
        out = list(d)
        for i, row in enumerate(self.hull.inverse_mass):
            total = 0.0   # a plain loop: sum() of floats is compensated from Python 3.12 on, the C is not
            for c, n in row:
                total += c * force[n]
            out[i] += total
        return out

    def elevation(self, t: float, north: float, east: float) -> float:
        return self.seaway.elevation(t, north, east)


def _drag(cy: float, cz: float, vl: float, wl: float) -> tuple[float, float]:
    """The cross-flow drag of one station (plant_fmu.dynamics._cross_flow) at local flow (vl, wl)."""
    ucf = math.sqrt(vl * vl + wl * wl)
    if ucf <= 1e-9:
        return 0.0, 0.0
    drag = (cy * vl * vl + cz * wl * wl) / ucf
    return -drag * vl, -drag * wl
