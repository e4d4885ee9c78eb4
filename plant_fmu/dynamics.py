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
    forces: object = None  # compiled (state, inputs) -> Z, see forces_source
    rhs: object = None     # compiled (state, inputs) -> d(state)/dt, see derivatives_source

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
        model = cls(
            vehicle=vehicle, a_inv=tuple(tuple(float(c) for c in row) for row in a_inv), d=d,
            loading_factor=vehicle.loading_factor,
            prop=(q2 * vehicle.a1, q2 * vehicle.a2, q2 * vehicle.a3),
            mass=vehicle.mass, weight=vehicle.weight, buoyancy=vehicle.buoyancy,
            inertia=tuple(tuple(float(c) for c in row) for row in vehicle.inertia),
            r_b=vehicle.r_b, cross_flow=stations)
        label = f"<plant equations of {vehicle.name}>"
        object.__setattr__(model, "forces", _compile(forces_source(model), "forces", label))
        object.__setattr__(model, "rhs", _compile(derivatives_source(model), "rhs", label))
        return model


# The hydrodynamic terms of each equation: (coefficient, the product it multiplies), in the local names of
# the generated force function: uu = u^2, vw = sqrt(v^2 + w^2), du = (u_c - u) * loading factor
# (= (n' - 1) u), n1 = du / u (= n' - 1). Written once here; PlantModel compiles them with the vehicle's
# constants inlined and its zero coefficients left out (profiling showed dictionary look-ups and zero
# terms taking most of the time of a hand-written version).
HYDRO_TERMS: dict[str, tuple[tuple[str, str], ...]] = {
    "X": (("Xpp", "p*p"), ("Xqq", "q*q"), ("Xrr", "r*r"), ("Xpr", "p*r"), ("Xwq", "w*q"), ("Xvp", "v*p"),
          ("Xvr", "v*r"), ("Xqds", "u*q*ds"), ("Xqdb", "u*q*db"), ("Xrdr", "u*r*dr"), ("Xuu", "uu"),
          ("Xvv", "v*v"), ("Xww", "w*w"), ("Xvdr", "u*v*dr"), ("Xwds", "u*w*ds"), ("Xwdb", "u*w*db"),
          ("Xdsds", "uu*ds*ds"), ("Xdbdb", "uu*db*db"), ("Xdrdr", "uu*dr*dr"), ("Xqdsn", "du*q*ds"),
          ("Xwdsn", "du*w*ds"), ("Xdsdsn", "du*u*ds*ds"), ("Xvvn", "n1*v*v"), ("Xwwn", "n1*w*w")),
    "Y": (("Ypq", "p*q"), ("Yqr", "q*r"), ("Ypabsp", "p*abs(p)"), ("Yp", "u*p"), ("Yr", "u*r"),
          ("Yvq", "v*q"), ("Ywp", "w*p"), ("Ywr", "w*r"), ("Ystar", "uu"), ("Yv", "u*v"), ("Yvw", "v*w"),
          ("Yvabsv", "v*vw"), ("Ydr", "uu*dr"), ("Yrn", "du*r"), ("Yvn", "du*v"), ("Ydrn", "du*u*dr")),
    "Z": (("Zpp", "p*p"), ("Zpr", "p*r"), ("Zrr", "r*r"), ("Zq", "u*q"), ("Zvp", "v*p"), ("Zvr", "v*r"),
          ("Zstar", "uu"), ("Zw", "u*w"), ("Zabsw", "u*abs(w)"), ("Zwabsw", "w*vw"), ("Zvv", "v*v"),
          ("Zds", "uu*ds"), ("Zdb", "uu*db"), ("Zqn", "du*q"), ("Zwn", "du*w"), ("Zdsn", "du*u*ds")),
    "K": (("Kpq", "p*q"), ("Kqr", "q*r"), ("Kpabsp", "p*abs(p)"), ("Kp", "u*p"), ("Kr", "u*r"),
          ("Kvq", "v*q"), ("Kwp", "w*p"), ("Kwr", "w*r"), ("Kstar", "uu"), ("Kv", "u*v"), ("Kvw", "v*w"),
          ("Kdb", "uu*db"), ("Kdr", "uu*dr"), ("Kpn", "du*p")),
    "M": (("Mpp", "p*p"), ("Mpr", "p*r"), ("Mrr", "r*r"), ("Mq", "u*q"), ("Mvp", "v*p"), ("Mvr", "v*r"),
          ("Mstar", "uu"), ("Mw", "u*w"), ("Mabsw", "u*abs(w)"), ("Mwabsw", "w*vw"), ("Mvv", "v*v"),
          ("Mds", "uu*ds"), ("Mdb", "uu*db"), ("Mqn", "du*q"), ("Mwn", "du*w"), ("Mdsn", "du*u*ds")),
    "N": (("Npq", "p*q"), ("Nqr", "q*r"), ("Np", "u*p"), ("Nr", "u*r"), ("Nvq", "v*q"), ("Nwp", "w*p"),
          ("Nwr", "w*r"), ("Nstar", "uu"), ("Nv", "u*v"), ("Nvw", "v*w"), ("Nvabsv", "v*vw"),
          ("Ndr", "uu*dr"), ("Nrn", "du*r"), ("Nvn", "du*v"), ("Ndrn", "du*u*dr")),
}


def forces_source(model: PlantModel) -> str:
    """Python source of the force function for this vehicle: Z of A * DOT = Z without added mass.

    Besides the hydrodynamic terms above: propulsion rho/2 L^2 (a1 u^2 + a2 u u_c + a3 u_c^2); strip-theory
    cross-flow drag at each station x with local cross-flow (v + x r, w - x q) (Healey & Lienard 1993);
    hydrostatics, weight at the CG and buoyancy at r_B; rigid-body terms m(vr - wq, wp - ur, uq - vp) and
    -omega x (I omega) moved to the right-hand side.
    """
    d = model.d
    lines = [
        "def forces(state, inputs):",
        "    u, v, w, p, q, r = state[0], state[1], state[2], state[3], state[4], state[5]",
        "    phi, theta = state[9], state[10]",
        "    ds, db, dr, uc = inputs",
        "    uu = u * u",
        "    vw = sqrt(v * v + w * w)",
        f"    du = (uc - u) * {model.loading_factor!r}",
        f"    n1 = du / (u if abs(u) > {_U_FLOOR!r} else {_U_FLOOR!r})",
    ]
    for eq, terms in HYDRO_TERMS.items():
        parts = [f"{d[name]!r} * {product}" for name, product in terms if d[name] != 0.0]
        lines.append(f"    {eq} = " + (" + ".join(parts) if parts else "0.0"))
    a1, a2, a3 = model.prop
    lines.append(f"    X += {a1!r} * uu + {a2!r} * u * uc + {a3!r} * uc * uc")
    for x, cy, cz in model.cross_flow:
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
    wb = model.weight - model.buoyancy
    B = model.buoyancy
    xb, yb, zb = model.r_b
    lines += [
        "    st, ct = sin(theta), cos(theta)",
        "    sp, cp = sin(phi), cos(phi)",
        f"    X += {-wb!r} * st",
        f"    Y += {wb!r} * ct * sp",
        f"    Z += {wb!r} * ct * cp",
        f"    K += {-yb * B!r} * ct * cp + {zb * B!r} * ct * sp",
        f"    M += {zb * B!r} * st + {xb * B!r} * ct * cp",
        f"    N += {-xb * B!r} * ct * sp + {-yb * B!r} * st",
        f"    X += {model.mass!r} * (v * r - w * q)",
        f"    Y += {model.mass!r} * (w * p - u * r)",
        f"    Z += {model.mass!r} * (u * q - v * p)",
    ]
    (i11, i12, i13), (i21, i22, i23), (i31, i32, i33) = model.inertia
    lines += [
        f"    hx = {i11!r} * p + {i12!r} * q + {i13!r} * r",
        f"    hy = {i21!r} * p + {i22!r} * q + {i23!r} * r",
        f"    hz = {i31!r} * p + {i32!r} * q + {i33!r} * r",
        "    K -= q * hz - r * hy",
        "    M -= r * hx - p * hz",
        "    N -= p * hy - q * hx",
        "    return (X, Y, Z, K, M, N)",
    ]
    return "\n".join(lines) + "\n"


def derivatives_source(model: PlantModel) -> str:
    """Python source of the whole right-hand side: forces, DOT = A^-1 Z, and the kinematics."""
    body = forces_source(model).splitlines()[1:-1]  # without the def line and the return
    lines = ["def rhs(state, inputs):", *body]
    names = ("X", "Y", "Z", "K", "M", "N")
    for i, row in enumerate(model.a_inv):
        parts = [f"{c!r} * {n}" for c, n in zip(row, names) if c != 0.0]
        lines.append(f"    a{i} = " + (" + ".join(parts) if parts else "0.0"))
    lines += [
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
    return "\n".join(lines) + "\n"


def _compile(source: str, name: str, label: str):
    namespace = {"sqrt": math.sqrt, "sin": math.sin, "cos": math.cos, "abs": abs}
    exec(compile(source, label, "exec"), namespace)
    return namespace[name]


def forces(state, inputs, model: PlantModel) -> tuple[float, ...]:
    """The right-hand side Z (N, N m) of A * DOT = Z: everything but the added-mass terms."""
    return model.forces(state, inputs)


def derivatives(t: float, state, inputs, model: PlantModel) -> list[float]:
    """d(state)/dt for state [u v w p q r north east depth roll pitch heading] (SI) at time t (s).

    The equations do not depend on t explicitly; it is there for the integrator's sake.
    """
    return model.rhs(state, inputs)
