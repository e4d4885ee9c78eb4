"""The plant's right-hand side as one list of statements, printed as Python here and as C by
plant_fmu/build/native_plant.py: one description, so the two back ends cannot drift apart.

`statements(vehicle)` writes d(state)/dt of one vehicle section by section, with the vehicle's constants
inlined and its zero terms left out: the inputs, the derived factors, the hydrodynamic terms of
plant_fmu.terms (each equation summed in table order), propulsion, cross-flow drag, hydrostatics, the
rigid-body terms, DOT = A^-1 Z and the kinematics (the physics: plant_fmu.dynamics's docstring).

Expressions are text in the syntax Python and C share (+ - * / and parentheses, the functions of
EXPRESSION_FUNCTIONS, `state[i]`, `inputs[i]`, one conditional `a if test else b`), numbers as the repr
of the very double to multiply by (repr round-trips), and the named constants of CONSTANTS by name. The
order of the statements and of each expression's operations fixes the floating-point result; both
printers keep it (C with -ffp-contract=off rounds after every operation as Python does).

`python_source(vehicle)` prints the statements as the source of one function `rhs(state, inputs)`,
which plant_fmu.dynamics compiles once per vehicle: dictionary look-ups and zero terms took most of the
time of a general version.
"""

from __future__ import annotations

from typing import NamedTuple, Union

from plant_fmu.hull import CROSS_FLOW_CUTOFF, cross_flow_stations, inverse_mass_rows
from plant_fmu.terms import EQUATIONS, TERMS, U_FLOOR, Term
from plant_fmu.vehicle import COEFFICIENTS, Vehicle

# Named constants the statements use by name; each printer defines them (Python: in the source; C: in
# plant_generated.h as PLANT_<name>).
CONSTANTS = {"U_FLOOR": U_FLOOR, "CROSS_FLOW_CUTOFF": CROSS_FLOW_CUTOFF}
# The functions an expression may call (each printer maps them to its language's own).
EXPRESSION_FUNCTIONS = ("abs", "sqrt", "sin", "cos")


class Comment(NamedTuple):
    """What the next statements compute."""
    text: str


class Let(NamedTuple):
    """A new local that is not changed afterwards: name = expr."""
    name: str
    expr: str


class Sum(NamedTuple):
    """A new local that later statements may add to: name = part + part + ... (0.0 without parts), the
    parts left to right; each part (expression, what it is)."""
    name: str
    parts: tuple[tuple[str, str], ...]


class Add(NamedTuple):
    """target += expr (op "+") or target -= expr (op "-")."""
    target: str
    op: str
    expr: str


class When(NamedTuple):
    """The body only if test holds."""
    test: str
    body: tuple["Statement", ...]


class Scope(NamedTuple):
    """The body's locals live only inside it (one cross-flow station's)."""
    body: tuple["Statement", ...]


class Result(NamedTuple):
    """d(state)/dt, one expression per state in plant_fmu.dynamics.STATE_NAMES's order."""
    exprs: tuple[str, ...]


Statement = Union[Comment, Let, Sum, Add, When, Scope, Result]


def factor_expressions(vehicle: Vehicle) -> dict[str, str]:
    """plant_fmu.terms.DERIVED_FACTORS as expressions over u v w p q r and uc (the command speed), in an
    order in which each needs only those before it."""
    return {
        "uu": "u * u",
        "abs_p": "abs(p)",
        "abs_w": "abs(w)",
        "vw": "sqrt(v * v + w * w)",
        "n1u": f"(uc - u) * {vehicle.loading_factor!r}",
        "n1": "n1u / (u if abs(u) > U_FLOOR else U_FLOOR)",
    }


def live_terms(vehicle: Vehicle) -> list[tuple[Term, float]]:
    """The terms of plant_fmu.terms whose coefficient is not zero, in table order, with their SI factor
    rho/2 L^k C'."""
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


def statements(vehicle: Vehicle) -> tuple[Statement, ...]:
    """d(state)/dt of this vehicle, section by section (module docstring)."""
    return (*_inputs(vehicle), *_hydrodynamics(vehicle), *_propulsion(vehicle), *_cross_flow(vehicle),
            *_hydrostatics(vehicle), *_rigid_body(vehicle), *_accelerations(vehicle), *_kinematics())


def _inputs(vehicle: Vehicle) -> list[Statement]:
    """The body velocities and angles the equations read, and the inputs the live terms use."""
    used = {f for t, _ in live_terms(vehicle) for f in t.factors}
    return [
        Comment("state (u v w p q r, roll, pitch) and inputs (deflections the terms use, command speed)"),
        *(Let(name, f"state[{i}]") for i, name in enumerate(("u", "v", "w", "p", "q", "r"))),
        Let("phi", "state[9]"),
        Let("theta", "state[10]"),
        *(Let(name, f"inputs[{i}]") for i, name in enumerate(("ds", "db", "dr")) if name in used),
        Let("uc", "inputs[3]"),
    ]


def _hydrodynamics(vehicle: Vehicle) -> list[Statement]:
    """The derived factors the terms use (and u^2, which propulsion shares), each computed once; then
    X = sum of the X terms in table order, ..., N = ..."""
    live = live_terms(vehicle)
    needed = needed_factors(vehicle)
    out: list[Statement] = [Comment("derived factors (plant_fmu.terms.DERIVED_FACTORS), those the terms use")]
    out += [Let(name, expr) for name, expr in factor_expressions(vehicle).items() if name in needed]
    out.append(Comment("hydrodynamic terms rho/2 L^k C' (factors), table order, zero coefficients left out"))
    for eq in EQUATIONS:
        out.append(Sum(eq, tuple((f"{c!r} * {' * '.join(t.factors)}",
                                  f"{t.coefficient}: {COEFFICIENTS[t.coefficient][2]}")
                                 for t, c in live if t.equation == eq)))
    return out


def _propulsion(vehicle: Vehicle) -> list[Statement]:
    """(Fx)_P = rho/2 L^2 (a1 u^2 + a2 u u_c + a3 u_c^2): the thesis's form with n' = u_c/u multiplied out."""
    a1, a2, a3 = propulsion_constants(vehicle)
    return [Comment("propulsion (Fx)_P = rho/2 L^2 (a1 u^2 + a2 u u_c + a3 u_c^2)"),
            Add("X", "+", f"{a1!r} * uu + {a2!r} * u * uc + {a3!r} * uc * uc")]


def _cross_flow(vehicle: Vehicle) -> list[Statement]:
    """Strip-theory drag at each station x with local cross-flow (v + x r, w - x q) (Healey & Lienard 1993),
    per length 1/2 rho (Cdy h vl^2 + Cdz b wl^2) / |(vl, wl)| along -(vl, wl), trapezoidal weights."""
    stations = cross_flow_stations(vehicle)
    if not stations:
        return []
    out: list[Statement] = [Comment("strip-theory cross-flow drag per station x (m): local cross-flow "
                                    "(v + x r, w - x q), drag along -(vl, wl)")]
    for x, cy, cz in stations:
        out.append(Scope((
            Let("vl", f"v + {x!r} * r"),
            Let("wl", f"w - {x!r} * q"),
            Let("ucf", "sqrt(vl * vl + wl * wl)"),
            When("ucf > CROSS_FLOW_CUTOFF", (
                Let("drag", f"({cy!r} * vl * vl + {cz!r} * wl * wl) / ucf"),
                Let("fy", "-drag * vl"),
                Let("fz", "-drag * wl"),
                Add("Y", "+", "fy"),
                Add("Z", "+", "fz"),
                Add("M", "-", f"{x!r} * fz"),
                Add("N", "+", f"{x!r} * fy"),
            )),
        )))
    return out


def _hydrostatics(vehicle: Vehicle) -> list[Statement]:
    """Weight W at the CG, buoyancy B at r_B: F = (W - B)(-sin theta, cos theta sin phi, cos theta cos phi),
    moments r_B x F_B."""
    c = hydrostatic_constants(vehicle)
    return [
        Comment("hydrostatics: weight W at the CG, buoyancy B at r_B; F = (W - B)(-st, ct sp, ct cp), r_B x F_B"),
        Let("st", "sin(theta)"),
        Let("ct", "cos(theta)"),
        Let("sp", "sin(phi)"),
        Let("cp", "cos(phi)"),
        Add("X", "+", f"{c['X']!r} * st"),
        Add("Y", "+", f"{c['YZ']!r} * ct * sp"),
        Add("Z", "+", f"{c['YZ']!r} * ct * cp"),
        Add("K", "+", f"{c['K_cp']!r} * ct * cp + {c['K_sp']!r} * ct * sp"),
        Add("M", "+", f"{c['M_st']!r} * st + {c['M_cp']!r} * ct * cp"),
        Add("N", "+", f"{c['N_sp']!r} * ct * sp + {c['N_st']!r} * st"),
    ]


def _rigid_body(vehicle: Vehicle) -> list[Statement]:
    """m (vr - wq, wp - ur, uq - vp) and -omega x (I omega), the full inertia tensor about the CG."""
    m = vehicle.mass
    (i11, i12, i13), (i21, i22, i23), (i31, i32, i33) = inertia_rows(vehicle)
    return [
        Comment("rigid body: m (vr - wq, wp - ur, uq - vp) and -omega x (I omega), inertia about the CG"),
        Add("X", "+", f"{m!r} * (v * r - w * q)"),
        Add("Y", "+", f"{m!r} * (w * p - u * r)"),
        Add("Z", "+", f"{m!r} * (u * q - v * p)"),
        Let("hx", f"{i11!r} * p + {i12!r} * q + {i13!r} * r"),
        Let("hy", f"{i21!r} * p + {i22!r} * q + {i23!r} * r"),
        Let("hz", f"{i31!r} * p + {i32!r} * q + {i33!r} * r"),
        Add("K", "-", "q * hz - r * hy"),
        Add("M", "-", "r * hx - p * hz"),
        Add("N", "-", "p * hy - q * hx"),
    ]


def _accelerations(vehicle: Vehicle) -> list[Statement]:
    """DOT = A^-1 Z, A^-1 inverted once per vehicle (plant_fmu.hull), its zero entries left out."""
    return [Comment("accelerations DOT = A^-1 Z (A^-1 once per vehicle, plant_fmu.hull), zero entries left out"),
            *(Sum(f"a{i}", tuple((f"{c!r} * {n}", f"A^-1[{i}][{n}]") for c, n in row))
              for i, row in enumerate(inverse_mass_rows(vehicle)))]


def _kinematics() -> list[Statement]:
    """North-east-down velocity from (u, v, w) by z-y-x Euler angles, and the Euler-angle rates."""
    return [
        Comment("kinematics (z-y-x Euler angles): north-east-down velocity and the Euler-angle rates"),
        Let("psi", "state[11]"),
        Let("spsi", "sin(psi)"),
        Let("cpsi", "cos(psi)"),
        Let("qs_rc", "q * sp + r * cp"),
        Result((
            "a0", "a1", "a2", "a3", "a4", "a5",
            "u * cpsi * ct + v * (cpsi * st * sp - spsi * cp) + w * (spsi * sp + cpsi * cp * st)",
            "u * spsi * ct + v * (cpsi * cp + sp * st * spsi) + w * (st * spsi * cp - cpsi * sp)",
            "-u * st + v * ct * sp + w * ct * cp",
            "p + qs_rc * st / ct",
            "q * cp - r * sp",
            "qs_rc / ct",
        )),
    ]


# ------------------------------------------------------------------------------------ the Python printer

def python_source(vehicle: Vehicle) -> str:
    """The statements of this vehicle as the source of `rhs(state, inputs)` -> d(state)/dt (a list); it
    needs sqrt, sin and cos (math's) and abs in its namespace. The named constants are its first locals (a
    local is read faster than a global, and the cross-flow reads one per station)."""
    lines = ["def rhs(state, inputs):", "    # named constants (plant_fmu.equations.CONSTANTS)"]
    lines += [f"    {name} = {value!r}" for name, value in CONSTANTS.items()]
    lines += _python_lines(statements(vehicle), "    ")
    return "\n".join(lines) + "\n"


def _python_lines(body, indent: str) -> list[str]:
    lines = []
    for s in body:
        if isinstance(s, Comment):
            lines.append(f"{indent}# {s.text}")
        elif isinstance(s, Let):
            lines.append(f"{indent}{s.name} = {s.expr}")
        elif isinstance(s, Sum):
            lines.append(f"{indent}{s.name} = " + (" + ".join(p for p, _ in s.parts) if s.parts else "0.0"))
        elif isinstance(s, Add):
            lines.append(f"{indent}{s.target} {s.op}= {s.expr}")
        elif isinstance(s, When):
            lines += [f"{indent}if {s.test}:", *_python_lines(s.body, indent + "    ")]
        elif isinstance(s, Scope):   # Python has no block scope: a later station assigns the same names anew
            lines += _python_lines(s.body, indent)
        elif isinstance(s, Result):
            lines.append(f"{indent}return [" + f",\n{indent}        ".join(s.exprs) + "]")
        else:
            raise TypeError(f"not a plant statement: {s!r}")
    return lines
