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
   (plant_fmu.equations) with (v + x r - v_f, w - x q - w_f) instead of (v + x r, w - x q), and the linear
   lift terms Yv, Nv, Zw, Mw with the hull mean of v_f, w_f; added as the difference to the calm terms.

Sections: the vehicle file gives breadth b and height h per cross-flow station. The section is the ellipse
in that box, areas scaled so that their sum over the hull is the displaced volume B / (rho g) (the bundled
files' boxes hold 22 % of it); its added mass per length rho pi b^2 / 4 (heave) and rho pi h^2 / 4 (sway)
(an ellipse, Newman 1977 Table 4.1), scaled so the hull sums equal the file's -Zwdot and -Yvdot, so a
neutrally buoyant boat at rest in a uniformly accelerating flow moves with it. The wave loads (1-3) are
taken at each section's centre, on the hull's axis at the CB's body z (not on the CG's line), and summed
with Simpson's weights (load_weights: 0.7 % of the continuous head-sea heave at 6 s where the trapezoidal
sum is 9 % short); the force through the centre gives the roll moment -z_B Y and the pitch moment z_B X.

The free surface (docs/plant.md "The free surface"): a section whose ellipse reaches above the local sea
surface loses the buoyancy of its emerged segment, rho g A_emerged dx, downward (earth frame) at the
section's centre; its wave forces (1-3) scale with its submerged fraction. The section is taken as the
vertical ellipse b x h at its centre's depth (a small-angle choice: the pitch does not tilt it). In calm
water too (FreeSurface); a hull wholly below the highest surface the sea can make computes nothing of it.
"""

from __future__ import annotations

import math

import numpy as np

from fmu_common.errors import InputError
from plant_fmu.hull import CROSS_FLOW_CUTOFF, cross_flow_stations, inverse_mass_rows
from plant_fmu.seaway import Seaway, StationLine
from plant_fmu.terms import EQUATIONS
from plant_fmu.vehicle import Vehicle


LIFT_TERMS = ("Yv", "Nv", "Zw", "Mw")   # the linear lift terms that see the hull mean of the orbital flow


def emerged_fraction(eta: float) -> float:
    """The share of an ellipse's area above a horizontal line eta semi-heights above its centre: the
    segment's area a c (acos eta - eta sqrt(1 - eta^2)) over the ellipse's pi a c (a, c the semi-axes;
    the share does not depend on the breadth)."""
    if eta >= 1.0:
        return 0.0
    if eta <= -1.0:
        return 1.0
    return (math.acos(eta) - eta * math.sqrt(1.0 - eta * eta)) / math.pi


def load_weights(x) -> list[float]:
    """Quadrature weights of the wave loads over stations at x (increasing, m): Simpson's rule on each
    pair of intervals (the quadratic through three stations; for unequal spacings h1, h2 the weights
    (h1 + h2)/6 (2 - h2/h1), (h1 + h2)^3 / (6 h1 h2), (h1 + h2)/6 (2 - h1/h2)), the trapezoidal rule on a
    last unpaired interval. A wave's flow varies along the hull as e^(ikx): the trapezoidal error is
    (kh)^2/12 of it, Simpson's (kh)^4/180 (docs/plant.md "Sections")."""
    w = [0.0] * len(x)
    i = 0
    while i + 2 < len(x):
        h1, h2 = x[i + 1] - x[i], x[i + 2] - x[i + 1]
        span = h1 + h2
        w[i] += span / 6.0 * (2.0 - h2 / h1)
        w[i + 1] += span * span * span / (6.0 * h1 * h2)
        w[i + 2] += span / 6.0 * (2.0 - h1 / h2)
        i += 2
    if i + 1 < len(x):
        half = 0.5 * (x[i + 1] - x[i])
        w[i] += half
        w[i + 1] += half
    return w


def _integral(weights, values) -> float:
    """sum w_i v_i, exactly rounded (math.fsum): numpy.dot is BLAS, whose kernel (chosen by the CPU) sums
    in another order, which gave the hull other last bits on other machines."""
    return math.fsum(float(w) * float(v) for w, v in zip(weights, values))


class HullStrips:
    """The per-station constants of one vehicle's hull that the sea needs (docstring above): computed once,
    here for the Python plant and at generation time for the native one (plant_fmu.build.native_plant
    writes these very numbers as C literals)."""

    def __init__(self, vehicle: Vehicle):
        cf = vehicle.cross_flow
        if cf is None:
            raise InputError(f"vehicle {vehicle.name!r} has no [cross_flow] stations: the sea needs them")
        self.line = StationLine(cf.x)
        wt = np.array(cf.trapezoid_weights())
        b, h = np.array(cf.breadth), np.array(cf.height)
        volume = vehicle.buoyancy / (vehicle.rho * vehicle.g)
        ellipse = math.pi * b * h / 4.0
        # the free surface's strips keep the trapezoidal weights of the calm cross-flow drag (the calm
        # runs' buoyancy); the wave loads have their own, Simpson's, each scaled to the same hull sums
        area = ellipse * (volume / _integral(wt, ellipse))
        wl = np.array(load_weights(cf.x))
        load_area = ellipse * (volume / _integral(wl, ellipse))
        mz = b * b * (-vehicle.dimensional("Zwdot") / _integral(wl, b * b))
        my = h * h * (-vehicle.dimensional("Yvdot") / _integral(wl, h * h))
        # per-station weights of the body-axis fluid acceleration (kg): FK (+ added mass)
        self.x = np.array(cf.x)
        self.cx = vehicle.rho * load_area * wl
        self.cy = (vehicle.rho * load_area + my) * wl
        self.cz = (vehicle.rho * load_area + mz) * wl
        self.drag = [(x, cy, cz) for x, cy, cz in cross_flow_stations(vehicle)]
        self.mean_weights = wl / math.fsum(wl.tolist())
        self.lift = {n: vehicle.dimensional(n) for n in LIFT_TERMS}
        self.inverse_mass = inverse_mass_rows(vehicle)
        # the free surface: section centres on the hull's axis, at the CB's body z (m); each strip's
        # buoyancy when wholly submerged, rho g A dx (N: they sum to B); the ellipse's semi-height (m)
        self.centre_z = float(vehicle.r_b[2])
        self.buoyancy = ((vehicle.rho * vehicle.g) * area * wt).tolist()
        self.semi_height = (0.5 * h).tolist()
        self.wet_all = [1.0] * len(cf.x)
        # the same constants as floats, for the per-station loop of SeaForces.generalised_force
        self.x_list, self.cx_list = self.x.tolist(), self.cx.tolist()
        self.cy_list, self.cz_list = self.cy.tolist(), self.cz.tolist()
        self.mean_weights_list = self.mean_weights.tolist()
        # no section's top rises above depth - reach |pitch| - top (|sin| <= |angle|): the cheap guard
        self.reach = float(np.max(np.abs(self.x)))
        self.top = abs(self.centre_z) + max(self.semi_height)

    def may_emerge(self, depth: float, theta: float, highest: float) -> bool:
        """False if every section's top is surely below a surface no higher than `highest` (m, up)."""
        return not depth - self.reach * abs(theta) - self.top > highest

    def free_surface(self, depth: float, st: float, ct: float, sp: float, cp: float, highest: float,
                     elevation=None) -> tuple[list[float], list[float]]:
        """Per station the submerged fraction of the section, and (X, Y, Z, K, M, N) (N, N m, body axes
        about the CG) of the buoyancy the emerged segments lose: rho g A_emerged dx downward at (x, 0,
        centre_z). elevation(i): the surface's elevation (m, up) at station i (None: calm, 0); a section
        whose top is below `highest` (m, up) is taken as submerged without asking it."""
        x, c, zc = self.x, self.semi_height, self.centre_z
        wet, lost, moment = [], 0.0, 0.0
        for i in range(len(c)):
            dc = depth - x[i] * st + zc * (ct * cp)   # the section centre's depth (m)
            f = 0.0
            if not dc - c[i] > highest:
                zeta = 0.0 if elevation is None else elevation(i)
                f = emerged_fraction((zeta + dc) / c[i])
            load = self.buoyancy[i] * f
            lost += load
            moment += x[i] * load
            wet.append(1.0 - f)
        fx, fy, fz = -st * lost, (ct * sp) * lost, (ct * cp) * lost
        return wet, [fx, fy, fz, -zc * fy, zc * fx - (ct * cp) * moment, (ct * sp) * moment]

    def add(self, force: list[float], d: list[float]) -> list[float]:
        """d plus A^-1 times the generalised force (X, Y, Z, K, M, N)."""
        force = dict(zip(EQUATIONS, force))
        out = list(d)
        for i, row in enumerate(self.inverse_mass):
            total = 0.0   # a plain loop: sum() of floats is compensated from Python 3.12 on, the C is not
            for c, n in row:
                total += c * force[n]
            out[i] += total
        return out


class FreeSurface:
    """The calm sea's surface (depth 0) for a vehicle with cross-flow stations: the lost buoyancy of
    emerged sections, nothing computed while the hull is below the surface."""

    def __init__(self, vehicle: Vehicle):
        self.hull = HullStrips(vehicle)

    def add(self, state, d: list[float]) -> list[float]:
        depth, phi, theta = state[8], state[9], state[10]
        if not self.hull.may_emerge(depth, theta, 0.0):
            return d
        st, ct, sp, cp = math.sin(theta), math.cos(theta), math.sin(phi), math.cos(phi)
        return self.hull.add(self.hull.free_surface(depth, st, ct, sp, cp, 0.0)[1], d)


class SeaForces:
    """The sea acting on one vehicle: built once per run, called at every right-hand-side evaluation."""

    def __init__(self, vehicle: Vehicle, seaway: Seaway):
        self.hull = HullStrips(vehicle)
        self.seaway = seaway
        self.highest = seaway.elevation_bound()   # m: no surface the sum makes is higher

    def generalised_force(self, t: float, state) -> list[float]:
        """(X, Y, Z, K, M, N) of the sea (N, N m) in body axes about the CG at time t (s).

        Every operation as plant_fmu/native/seaway.c does it: per-station arithmetic elementwise, every sum
        over the stations left to right."""
        hull, sea = self.hull, self.seaway
        u, v, w, _p, q, r = state[0:6]
        north, east, depth, phi, theta, psi = state[6:12]
        sp, cp, st, ct = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta)
        ss, cs = math.sin(psi), math.cos(psi)
        # body = R^T ned, R the z-y-x rotation body -> earth: row i of R^T is body axis i in NED
        r00, r01, r02 = cs * ct, ss * ct, -st
        r10, r11, r12 = cs * st * sp - ss * cp, ss * st * sp + cs * cp, ct * sp
        r20, r21, r22 = cs * st * cp + ss * sp, ss * st * cp - cs * sp, ct * cp
        # the centre of section x, body (x, 0, z_c), lies at along-travel distance s0 + x along and depth
        # d0 - x st, s0 and d0 those of the axis point (0, 0, z_c)
        zc = hull.centre_z
        along = r00 * sea.cos_chi + r01 * sea.sin_chi
        s0 = sea.along(north, east) + zc * (r20 * sea.cos_chi + r21 * sea.sin_chi)
        d0 = depth + zc * r22
        emerging = hull.may_emerge(depth, theta, self.highest)
        # with sea_cutoff, a hull no section of which can emerge sums only the components it feels: those
        # attenuated at least to the cutoff at its shallowest section (the first the line visits)
        flow = sea
        if sea.cutoff > 0.0 and not emerging:
            order, _ = hull.line.descending if st > 0.0 else hull.line.ascending
            flow = sea.prefix(sea.kept_components(d0 - hull.line.x[order[0]] * st))
        uh, wd, ah, ad, grad_down, elevation = flow.line_kinematics(t, hull.line, s0, d0, along, st, emerging)
        # the submerged fraction of each section (1: no water above it) and the buoyancy emerged ones lose
        wet, lost = hull.wet_all, None
        if emerging:
            wet, lost = hull.free_surface(depth, st, ct, sp, cp, self.highest, elevation.tolist().__getitem__)
        # per station in floats (numpy's cost is per call, for 11 numbers each): NED velocity and
        # acceleration (+ grad(|u|^2/2) downward) into body axes; no water, no wave force: FK, added mass
        # and suction of a section times its submerged fraction; each section's force acts at its centre
        # (x, 0, z_c): moment (x, 0, z_c) x (f_x, f_y, f_z); the sums over the stations left to right
        cos_chi, sin_chi = sea.cos_chi, sea.sin_chi
        X = Y = Z = xfz = N = vm = wm = None
        drag = []
        for xs, cx, cy, cz, mw, s, uh_i, wd_i, ah_i, ad_i, gd_i in zip(
                hull.x_list, hull.cx_list, hull.cy_list, hull.cz_list, hull.mean_weights_list, wet,
                uh.tolist(), wd.tolist(), ah.tolist(), ad.tolist(), grad_down.tolist()):
            vn, ve = uh_i * cos_chi, uh_i * sin_chi
            an, ae, adown = ah_i * cos_chi, ah_i * sin_chi, ad_i + gd_i
            fx = cx * (r00 * an + r01 * ae + r02 * adown) * s
            fy = cy * (r10 * an + r11 * ae + r12 * adown) * s
            fz = cz * (r20 * an + r21 * ae + r22 * adown) * s
            vb1 = r10 * vn + r11 * ve + r12 * wd_i
            vb2 = r20 * vn + r21 * ve + r22 * wd_i
            mz, my = xs * fz, xs * fy
            v1, v2 = mw * vb1 * s, mw * vb2 * s
            if X is None:   # the first station's terms start the sums (as sequential_sum does)
                X, Y, Z, xfz, N, vm, wm = fx, fy, fz, mz, my, v1, v2
            else:
                X, Y, Z, xfz, N, vm, wm = X + fx, Y + fy, Z + fz, xfz + mz, N + my, vm + v1, wm + v2
            drag.append((vb1, vb2, s))
        K = -zc * Y
        M = zc * X - xfz
        # relative velocity in the cross-flow drag: the difference to the calm drag, on the CG's line as the
        # calm drag it corrects (so no roll moment), with the flow at the section's centre
        for (xs, cy, cz), (vf, wf, s) in zip(hull.drag, drag):
            vl, wl = v + xs * r, w - xs * q
            dy, dz = _drag(cy, cz, vl - vf, wl - wf)
            cy0, cz0 = _drag(cy, cz, vl, wl)
            ey, ez = (dy - cy0) * s, (dz - cz0) * s
            Y += ey
            Z += ez
            M -= xs * ez
            N += xs * ey
        # and in the linear lift terms, with the hull mean of the orbital velocity (dry sections: none)
        Y -= hull.lift["Yv"] * u * vm
        N -= hull.lift["Nv"] * u * vm
        Z -= hull.lift["Zw"] * u * wm
        M -= hull.lift["Mw"] * u * wm
        if lost is not None:
            X, Y, Z = X + lost[0], Y + lost[1], Z + lost[2]
            K, M, N = K + lost[3], M + lost[4], N + lost[5]
        return [X, Y, Z, K, M, N]

    def add(self, t: float, state, d: list[float]) -> list[float]:
        """d(state)/dt of the calm equations plus A^-1 times the sea's generalised force."""
        return self.hull.add(self.generalised_force(t, state), d)

    def elevation(self, t: float, north: float, east: float) -> float:
        return self.seaway.elevation(t, north, east)


def _drag(cy: float, cz: float, vl: float, wl: float) -> tuple[float, float]:
    """The cross-flow drag of one station (plant_fmu.equations._cross_flow) at local flow (vl, wl)."""
    ucf = math.sqrt(vl * vl + wl * wl)
    if ucf <= CROSS_FLOW_CUTOFF:
        return 0.0, 0.0
    drag = (cy * vl * vl + cz * wl * wl) / ucf
    return -drag * vl, -drag * wl
