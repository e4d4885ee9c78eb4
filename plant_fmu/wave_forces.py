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
from plant_fmu.seaway import Seaway
from plant_fmu.terms import EQUATIONS
from plant_fmu.vehicle import Vehicle


class SeaForces:
    """The sea acting on one vehicle: built once per run, called at every right-hand-side evaluation."""

    def __init__(self, vehicle: Vehicle, seaway: Seaway):
        cf = vehicle.cross_flow
        if cf is None:
            raise InputError(f"vehicle {vehicle.name!r} has no [cross_flow] stations: the sea needs them")
        self.seaway = seaway
        self.x = np.array(cf.x)
        wt = np.array(cf.trapezoid_weights())
        b, h = np.array(cf.breadth), np.array(cf.height)
        volume = vehicle.buoyancy / (vehicle.rho * vehicle.g)
        area = math.pi * b * h / 4.0
        area *= volume / float(np.dot(wt, area))
        mz = b * b * (-vehicle.dimensional("Zwdot") / float(np.dot(wt, b * b)))
        my = h * h * (-vehicle.dimensional("Yvdot") / float(np.dot(wt, h * h)))
        # per-station weights of the body-axis fluid acceleration (kg): FK (+ added mass)
        self.cx = vehicle.rho * area * wt
        self.cy = (vehicle.rho * area + my) * wt
        self.cz = (vehicle.rho * area + mz) * wt
        self.drag = [(x, cy, cz) for x, cy, cz in cross_flow_stations(vehicle)]
        self.mean_weights = wt / wt.sum()
        self.lift = {n: vehicle.dimensional(n) for n in ("Yv", "Nv", "Zw", "Mw")}
        self.inverse_mass = inverse_mass_rows(vehicle)

    def generalised_force(self, t: float, state) -> list[float]:
        """(X, Y, Z, K, M, N) of the sea (N, N m) in body axes about the CG at time t (s)."""
        u, v, w, _p, q, r = state[0:6]
        north, east, depth, phi, theta, psi = state[6:12]
        sp, cp, st, ct = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta)
        ss, cs = math.sin(psi), math.cos(psi)
        x = self.x
        # the stations (x, 0, 0) in the earth; above the surface the flow is taken as at the surface
        sn = north + x * (cs * ct)
        se = east + x * (ss * ct)
        sd = np.maximum(depth - x * st, 0.0)
        vel, acc, grad_down = self.seaway.kinematics(t, sn, se, sd)
        total = acc.copy()
        total[2] += grad_down
        # body = R^T ned, R the z-y-x rotation body -> earth
        rot = np.array([[cs * ct, ss * ct, -st],
                        [cs * st * sp - ss * cp, ss * st * sp + cs * cp, ct * sp],
                        [cs * st * cp + ss * sp, ss * st * cp - cs * sp, ct * cp]])
        ab = rot @ total
        vb = rot @ vel
        fx, fy, fz = self.cx * ab[0], self.cy * ab[1], self.cz * ab[2]
        X, Y, Z = float(fx.sum()), float(fy.sum()), float(fz.sum())
        M = -float(np.dot(x, fz))
        N = float(np.dot(x, fy))
        # relative velocity in the cross-flow drag: the difference to the calm drag
        for (xs, cy, cz), vf, wf in zip(self.drag, vb[1].tolist(), vb[2].tolist()):
            vl, wl = v + xs * r, w - xs * q
            dy, dz = _drag(cy, cz, vl - vf, wl - wf)
            cy0, cz0 = _drag(cy, cz, vl, wl)
            Y += dy - cy0
            Z += dz - cz0
            M -= xs * (dz - cz0)
            N += xs * (dy - cy0)
        # and in the linear lift terms, with the hull mean of the orbital velocity
        vm, wm = float(np.dot(self.mean_weights, vb[1])), float(np.dot(self.mean_weights, vb[2]))
        Y -= self.lift["Yv"] * u * vm
        N -= self.lift["Nv"] * u * vm
        Z -= self.lift["Zw"] * u * wm
        M -= self.lift["Mw"] * u * wm
        return [X, Y, Z, 0.0, M, N]   # K: every section force passes through the hull's axis

    def add(self, t: float, state, d: list[float]) -> list[float]:
        """d(state)/dt of the calm equations plus A^-1 times the sea's generalised force."""
        force = dict(zip(EQUATIONS, self.generalised_force(t, state)))
        out = list(d)
        for i, row in enumerate(self.inverse_mass):
            out[i] += sum(c * force[n] for c, n in row)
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
