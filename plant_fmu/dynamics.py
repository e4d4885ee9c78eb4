"""The nonlinear six-degree-of-freedom submarine: a pure function of time, state, inputs and vehicle.

Equations: the Gertler-Hagen standard submarine equations as the thesis gives them (Dockhorn 1976,
Appendix A1-A2; Gertler & Hagen, NSRDC report 2510, 1967), written about body axes with the origin at the
centre of gravity, solved as A * DOT = Z:

- A: rigid-body mass and inertia plus the added-mass derivatives (constant, inverted once, in plain floats);
- Z: the remaining terms - the hydrodynamic terms rho/2 L^k C' (products) of the table plant_fmu.terms;
  propulsion (Fx)_P = rho/2 L^2 (a1 u^2 + a2 u u_c + a3 u_c^2), the thesis's rho/2 L^2 u^2 (a1 + a2 n' +
  a3 n'^2); strip-theory cross-flow drag; hydrostatics (weight at the CG, buoyancy at r_B); rigid-body
  terms m(vr - wq), ..., -omega x (I omega) moved to the right-hand side;
- earth-fixed kinematics with Euler angles (z-y-x: heading, pitch, roll).

Forward motion only (u > 0), as the thesis's propulsion data.

The sea (plant_fmu.wave_forces, docs/plant.md "The sea") is not part of these equations: `derivatives` adds
its generalised forces after them, and only when the model carries one.

State x (SI): [u, v, w, p, q, r, north, east, depth, roll, pitch, heading].
Inputs: (stern_plane, bow_plane, rudder) actual deflections in rad and command speed u_c in m/s.

Speed: per vehicle the equations are generated as the source of one Python function with the vehicle's
constants inlined and its zero terms left out (`python_source`), compiled once (`PlantModel.from_vehicle`):
dictionary look-ups and zero terms took most of the time of a general version.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from plant_fmu.linear_solve import inverse
from plant_fmu.terms import EQUATIONS, TERMS, U_FLOOR, Term
from plant_fmu.vehicle import Vehicle

STATE_NAMES = ("u", "v", "w", "p", "q", "r", "north", "east", "depth", "roll", "pitch", "heading")
N_STATES = len(STATE_NAMES)


def python_factors(vehicle: Vehicle) -> dict[str, str]:
    """plant_fmu.terms.DERIVED_FACTORS as Python expressions over the locals of the generated function
    (u v w p q r, uc = command speed), in an order in which each needs only those before it."""
    return {
        "uu": "u * u",
        "abs_p": "abs(p)",
        "abs_w": "abs(w)",
        "vw": "sqrt(v * v + w * w)",
        "n1u": f"(uc - u) * {vehicle.loading_factor!r}",
        "n1": f"n1u / (u if abs(u) > {U_FLOOR!r} else {U_FLOOR!r})",
    }


def python_source(vehicle: Vehicle) -> str:
    """The right-hand side d(state)/dt of this vehicle as the source of `rhs(state, inputs)`.

    One pass, section by section: the hydrodynamic terms of plant_fmu.terms (zero coefficients left out),
    propulsion, cross-flow drag, hydrostatics, the rigid-body terms, DOT = A^-1 Z and the kinematics.
    """
    return "\n".join([
        "def rhs(state, inputs):",
        "    u, v, w, p, q, r = state[0], state[1], state[2], state[3], state[4], state[5]",
        "    phi, theta = state[9], state[10]",
        "    ds, db, dr, uc = inputs",
        *_hydrodynamics(vehicle),
        *_propulsion(vehicle),
        *_cross_flow(vehicle),
        *_hydrostatics(vehicle),
        *_rigid_body(vehicle),
        *_accelerations(vehicle),
        *_kinematics(),
    ]) + "\n"


def live_terms(vehicle: Vehicle) -> list[tuple[Term, float]]:
    """The terms of plant_fmu.terms whose coefficient is not zero, in table order, with their SI factor
    rho/2 L^k C'. Every back end sums these, so all of them leave out the same terms."""
    terms = [(t, vehicle.dimensional(t.coefficient)) for t in TERMS]
    return [(t, c) for t, c in terms if c != 0.0]


def needed_factors(vehicle: Vehicle) -> set[str]:
    """The derived factors the live terms use, plus u^2 (propulsion shares it) and n1u when n1 is used."""
    needed = {"uu"} | {f for t, _ in live_terms(vehicle) for f in t.factors}
    if "n1" in needed:
        needed.add("n1u")  # n1 = n1u / u
    return needed


def propulsion_constants(vehicle: Vehicle) -> tuple[float, float, float]:
    """rho/2 L^2 (a1, a2, a3): the factors of u^2, u u_c and u_c^2 in (Fx)_P."""
    q2 = 0.5 * vehicle.rho * vehicle.length ** 2
    return q2 * vehicle.a1, q2 * vehicle.a2, q2 * vehicle.a3


def cross_flow_stations(vehicle: Vehicle) -> list[tuple[float, float, float]]:
    """Per cross-flow station (x, cy, cz): drag per station 1/2 rho Cdy h w and 1/2 rho Cdz b w with the
    trapezoidal weight w; empty for a vehicle without cross-flow data."""
    cf = vehicle.cross_flow
    if cf is None:
        return []
    return [(x, 0.5 * vehicle.rho * cf.Cdy * h * weight, 0.5 * vehicle.rho * cf.Cdz * b * weight)
            for x, b, h, weight in zip(cf.x, cf.breadth, cf.height, cf.trapezoid_weights())]


def hydrostatic_constants(vehicle: Vehicle) -> dict[str, float]:
    """The factors of the hydrostatic terms: W - B and the buoyancy moments' B x_B, B y_B, B z_B."""
    wb = vehicle.weight - vehicle.buoyancy
    B = vehicle.buoyancy
    xb, yb, zb = vehicle.r_b
    return {"X": -wb, "YZ": wb, "K_cp": -yb * B, "K_sp": zb * B, "M_st": zb * B, "M_cp": xb * B,
            "N_sp": -xb * B, "N_st": -yb * B}


def inertia_rows(vehicle: Vehicle) -> tuple[tuple[float, ...], ...]:
    """The 3x3 inertia tensor about the CG as Python floats."""
    return tuple(tuple(float(c) for c in row) for row in vehicle.inertia)


def inverse_mass_rows(vehicle: Vehicle) -> list[list[tuple[float, str]]]:
    """A^-1, inverted once per vehicle in plain floats (linear_solve.inverse, not LAPACK: the same bits on
    every machine): per acceleration its non-zero (entry, equation) pairs. Back ends multiply these numbers,
    so none of them solves A * DOT = Z again (and all get the same bits)."""
    return [[(c, n) for c, n in zip(row, EQUATIONS) if c != 0.0]
            for row in inverse(vehicle.mass_matrix().tolist())]


def _hydrodynamics(vehicle: Vehicle) -> list[str]:
    """X = sum of the X terms in table order, ..., N = ...; first the derived factors they use (and u^2,
    which propulsion shares), each computed once."""
    live = live_terms(vehicle)
    needed = needed_factors(vehicle)
    lines = [f"    {name} = {expr}" for name, expr in python_factors(vehicle).items() if name in needed]
    for eq in EQUATIONS:
        parts = [f"{c!r} * {'*'.join(t.factors)}" for t, c in live if t.equation == eq]
        lines.append(f"    {eq} = " + (" + ".join(parts) if parts else "0.0"))
    return lines


def _propulsion(vehicle: Vehicle) -> list[str]:
    """(Fx)_P = rho/2 L^2 (a1 u^2 + a2 u u_c + a3 u_c^2): the thesis's form with n' = u_c/u multiplied out."""
    a1, a2, a3 = propulsion_constants(vehicle)
    return [f"    X += {a1!r} * uu + {a2!r} * u * uc + {a3!r} * uc * uc"]


def _cross_flow(vehicle: Vehicle) -> list[str]:
    """Strip-theory drag at each station x with local cross-flow (v + x r, w - x q) (Healey & Lienard 1993),
    per length 1/2 rho (Cdy h vl^2 + Cdz b wl^2) / |(vl, wl)| along -(vl, wl), trapezoidal weights."""
    lines = []
    for x, cy, cz in cross_flow_stations(vehicle):
        lines += [
            f"    vl = v + {x!r} * r",
            f"    wl = w - {x!r} * q",
            "    ucf = sqrt(vl * vl + wl * wl)",
            "    if ucf > 1e-9:",
            f"        drag = ({cy!r} * vl * vl + {cz!r} * wl * wl) / ucf",
            "        fy = -drag * vl",
            "        fz = -drag * wl",
            "        Y += fy",
            "        Z += fz",
            f"        M -= {x!r} * fz",
            f"        N += {x!r} * fy",
        ]
    return lines


def _hydrostatics(vehicle: Vehicle) -> list[str]:
    """Weight W at the CG, buoyancy B at r_B: F = (W - B)(-sin theta, cos theta sin phi, cos theta cos phi),
    moments r_B x F_B."""
    c = hydrostatic_constants(vehicle)
    return [
        "    st, ct = sin(theta), cos(theta)",
        "    sp, cp = sin(phi), cos(phi)",
        f"    X += {c['X']!r} * st",
        f"    Y += {c['YZ']!r} * ct * sp",
        f"    Z += {c['YZ']!r} * ct * cp",
        f"    K += {c['K_cp']!r} * ct * cp + {c['K_sp']!r} * ct * sp",
        f"    M += {c['M_st']!r} * st + {c['M_cp']!r} * ct * cp",
        f"    N += {c['N_sp']!r} * ct * sp + {c['N_st']!r} * st",
    ]


def _rigid_body(vehicle: Vehicle) -> list[str]:
    """m (vr - wq, wp - ur, uq - vp) and -omega x (I omega), the full inertia tensor about the CG."""
    m = vehicle.mass
    (i11, i12, i13), (i21, i22, i23), (i31, i32, i33) = inertia_rows(vehicle)
    return [
        f"    X += {m!r} * (v * r - w * q)",
        f"    Y += {m!r} * (w * p - u * r)",
        f"    Z += {m!r} * (u * q - v * p)",
        f"    hx = {i11!r} * p + {i12!r} * q + {i13!r} * r",
        f"    hy = {i21!r} * p + {i22!r} * q + {i23!r} * r",
        f"    hz = {i31!r} * p + {i32!r} * q + {i33!r} * r",
        "    K -= q * hz - r * hy",
        "    M -= r * hx - p * hz",
        "    N -= p * hy - q * hx",
    ]


def _accelerations(vehicle: Vehicle) -> list[str]:
    """DOT = A^-1 Z, A^-1 inverted once per vehicle, its zero entries left out."""
    lines = []
    for i, row in enumerate(inverse_mass_rows(vehicle)):
        parts = [f"{c!r} * {n}" for c, n in row]
        lines.append(f"    a{i} = " + (" + ".join(parts) if parts else "0.0"))
    return lines


def _kinematics() -> list[str]:
    """North-east-down velocity from (u, v, w) by z-y-x Euler angles, and the Euler-angle rates."""
    return [
        "    psi = state[11]",
        "    spsi, cpsi = sin(psi), cos(psi)",
        "    qs_rc = q * sp + r * cp",
        "    return [a0, a1, a2, a3, a4, a5,",
        "            u * cpsi * ct + v * (cpsi * st * sp - spsi * cp) + w * (spsi * sp + cpsi * cp * st),",
        "            u * spsi * ct + v * (cpsi * cp + sp * st * spsi) + w * (st * spsi * cp - cpsi * sp),",
        "            -u * st + v * ct * sp + w * ct * cp,",
        "            p + qs_rc * st / ct,",
        "            q * cp - r * sp,",
        "            qs_rc / ct]",
    ]


def _compile(source: str, label: str) -> Callable:
    namespace = {"sqrt": math.sqrt, "sin": math.sin, "cos": math.cos, "abs": abs}
    exec(compile(source, label, "exec"), namespace)
    return namespace["rhs"]


@dataclass(frozen=True)
class PlantModel:
    """A vehicle's equations compiled for `derivatives`: built once, called millions of times."""

    vehicle: Vehicle
    source: str = field(repr=False)                       # python_source(vehicle), to read or print
    rhs: Callable = field(repr=False, compare=False)      # the compiled source: (state, inputs) -> d(state)/dt
    # plant_fmu.wave_forces.SeaForces or None (calm): adds the sea after the calm equations, so a calm run
    # computes exactly what it did before the sea existed
    sea: object = field(default=None, repr=False, compare=False)
    # plant_fmu.wave_forces.FreeSurface (the calm surface's lost buoyancy of emerged sections; a sea
    # carries its own) or None: a vehicle without cross-flow stations has no sections to emerge
    surface: object = field(default=None, repr=False, compare=False)

    @classmethod
    def from_vehicle(cls, vehicle: Vehicle) -> "PlantModel":
        from plant_fmu.wave_forces import FreeSurface   # it imports this module
        source = python_source(vehicle)
        surface = FreeSurface(vehicle) if vehicle.cross_flow is not None else None
        return cls(vehicle, source, _compile(source, f"<plant equations of {vehicle.name}>"), surface=surface)


def derivatives(t: float, state, inputs, model: PlantModel) -> list[float]:
    """d(state)/dt for state [u v w p q r north east depth roll pitch heading] (SI) at time t (s).

    In a calm the equations do not depend on t explicitly; the sea (model.sea) does.
    """
    if model.sea is None:
        d = model.rhs(state, inputs)
        return d if model.surface is None else model.surface.add(state, d)
    return model.sea.add(t, state, model.rhs(state, inputs))
