"""The hydrodynamic terms of the plant's equations as data: the one source every back end is generated from.

Each term adds  rho/2 L^k * C' * (product of its factors)  to the right-hand side of one equation of
A * DOT = Z (X, Y, Z forces, K, M, N moments; body axes, origin at the CG). C' is the prime coefficient named
as in the vehicle file; plant_fmu.vehicle.COEFFICIENTS gives its power k and Vehicle.dimensional(name) the
SI factor rho/2 L^k C'. The table names no language: plant_fmu.equations turns its rows into the
statements both back ends print (Python there, C in plant_fmu/build/native_plant.py).

A back end computes the derived factors below once per call and sums the terms of an equation in table
order (the order fixes the floating-point result; terms whose coefficient is zero may be left out).
"""

from __future__ import annotations

from typing import NamedTuple

EQUATIONS = ("X", "Y", "Z", "K", "M", "N")

# Body velocities (m/s, rad/s) and surface deflections (rad): the state and the inputs themselves.
PRIMARY_FACTORS = ("u", "v", "w", "p", "q", "r", "ds", "db", "dr")

# Factors computed from the primary ones (u_c = command speed, f = the vehicle's loading_factor):
DERIVED_FACTORS = {
    "uu": "u^2",
    "abs_p": "|p|",
    "abs_w": "|w|",
    "vw": "sqrt(v^2 + w^2), the cross-flow speed",
    "n1u": "(n' - 1) f u = (u_c - u) f, n' = u_c / u: written without the division, finite at u = 0",
    "n1": "(n' - 1) f = n1u / u, |u| floored to U_FLOOR (only in the v^2 and w^2 loading terms)",
}
U_FLOOR = 0.01  # m/s: below this forward speed n1 divides by it instead of u

# Coefficients of the vehicle file that no term names, and why: they multiply accelerations, so they are
# added mass and inertia in the matrix A (Vehicle.mass_matrix), not terms of Z.
ADDED_MASS = ("Xudot", "Yvdot", "Ypdot", "Yrdot", "Zwdot", "Zqdot", "Kpdot", "Krdot", "Kvdot", "Mwdot", "Mqdot",
              "Nvdot", "Npdot", "Nrdot")


class Term(NamedTuple):
    """rho/2 L^k * coefficient * product(factors), added to `equation`."""

    equation: str                 # one of EQUATIONS
    coefficient: str              # prime coefficient, named as in the vehicle file
    factors: tuple[str, ...]      # names from PRIMARY_FACTORS and DERIVED_FACTORS


# Gertler & Hagen (1967) standard equations as the thesis gives them (App. A1-A2), with Healey & Lienard's
# (1993) cross-flow and propeller-loading forms; the coefficients' products as in plant_fmu.vehicle.
TERMS: tuple[Term, ...] = (
    # X: surge force
    Term("X", "Xpp",     ("p", "p")),
    Term("X", "Xqq",     ("q", "q")),
    Term("X", "Xrr",     ("r", "r")),
    Term("X", "Xpr",     ("p", "r")),
    Term("X", "Xwq",     ("w", "q")),
    Term("X", "Xvp",     ("v", "p")),
    Term("X", "Xvr",     ("v", "r")),
    Term("X", "Xqds",    ("u", "q", "ds")),
    Term("X", "Xqdb",    ("u", "q", "db")),
    Term("X", "Xrdr",    ("u", "r", "dr")),
    Term("X", "Xuu",     ("uu",)),
    Term("X", "Xvv",     ("v", "v")),
    Term("X", "Xww",     ("w", "w")),
    Term("X", "Xvdr",    ("u", "v", "dr")),
    Term("X", "Xwds",    ("u", "w", "ds")),
    Term("X", "Xwdb",    ("u", "w", "db")),
    Term("X", "Xdsds",   ("uu", "ds", "ds")),
    Term("X", "Xdbdb",   ("uu", "db", "db")),
    Term("X", "Xdrdr",   ("uu", "dr", "dr")),
    Term("X", "Xqdsn",   ("n1u", "q", "ds")),
    Term("X", "Xwdsn",   ("n1u", "w", "ds")),
    Term("X", "Xdsdsn",  ("n1u", "u", "ds", "ds")),
    Term("X", "Xvvn",    ("n1", "v", "v")),
    Term("X", "Xwwn",    ("n1", "w", "w")),
    # Y: sway force
    Term("Y", "Ypq",     ("p", "q")),
    Term("Y", "Yqr",     ("q", "r")),
    Term("Y", "Ypabsp",  ("p", "abs_p")),
    Term("Y", "Yp",      ("u", "p")),
    Term("Y", "Yr",      ("u", "r")),
    Term("Y", "Yvq",     ("v", "q")),
    Term("Y", "Ywp",     ("w", "p")),
    Term("Y", "Ywr",     ("w", "r")),
    Term("Y", "Ystar",   ("uu",)),
    Term("Y", "Yv",      ("u", "v")),
    Term("Y", "Yvw",     ("v", "w")),
    Term("Y", "Yvabsv",  ("v", "vw")),
    Term("Y", "Ydr",     ("uu", "dr")),
    Term("Y", "Yrn",     ("n1u", "r")),
    Term("Y", "Yvn",     ("n1u", "v")),
    Term("Y", "Ydrn",    ("n1u", "u", "dr")),
    # Z: heave force
    Term("Z", "Zpp",     ("p", "p")),
    Term("Z", "Zpr",     ("p", "r")),
    Term("Z", "Zrr",     ("r", "r")),
    Term("Z", "Zq",      ("u", "q")),
    Term("Z", "Zvp",     ("v", "p")),
    Term("Z", "Zvr",     ("v", "r")),
    Term("Z", "Zstar",   ("uu",)),
    Term("Z", "Zw",      ("u", "w")),
    Term("Z", "Zabsw",   ("u", "abs_w")),
    Term("Z", "Zwabsw",  ("w", "vw")),
    Term("Z", "Zvv",     ("v", "v")),
    Term("Z", "Zds",     ("uu", "ds")),
    Term("Z", "Zdb",     ("uu", "db")),
    Term("Z", "Zqn",     ("n1u", "q")),
    Term("Z", "Zwn",     ("n1u", "w")),
    Term("Z", "Zdsn",    ("n1u", "u", "ds")),
    # K: roll moment
    Term("K", "Kpq",     ("p", "q")),
    Term("K", "Kqr",     ("q", "r")),
    Term("K", "Kpabsp",  ("p", "abs_p")),
    Term("K", "Kp",      ("u", "p")),
    Term("K", "Kr",      ("u", "r")),
    Term("K", "Kvq",     ("v", "q")),
    Term("K", "Kwp",     ("w", "p")),
    Term("K", "Kwr",     ("w", "r")),
    Term("K", "Kstar",   ("uu",)),
    Term("K", "Kv",      ("u", "v")),
    Term("K", "Kvw",     ("v", "w")),
    Term("K", "Kdb",     ("uu", "db")),
    Term("K", "Kdr",     ("uu", "dr")),
    Term("K", "Kpn",     ("n1u", "p")),
    # M: pitch moment
    Term("M", "Mpp",     ("p", "p")),
    Term("M", "Mpr",     ("p", "r")),
    Term("M", "Mrr",     ("r", "r")),
    Term("M", "Mq",      ("u", "q")),
    Term("M", "Mvp",     ("v", "p")),
    Term("M", "Mvr",     ("v", "r")),
    Term("M", "Mstar",   ("uu",)),
    Term("M", "Mw",      ("u", "w")),
    Term("M", "Mabsw",   ("u", "abs_w")),
    Term("M", "Mwabsw",  ("w", "vw")),
    Term("M", "Mvv",     ("v", "v")),
    Term("M", "Mds",     ("uu", "ds")),
    Term("M", "Mdb",     ("uu", "db")),
    Term("M", "Mqn",     ("n1u", "q")),
    Term("M", "Mwn",     ("n1u", "w")),
    Term("M", "Mdsn",    ("n1u", "u", "ds")),
    # N: yaw moment
    Term("N", "Npq",     ("p", "q")),
    Term("N", "Nqr",     ("q", "r")),
    Term("N", "Np",      ("u", "p")),
    Term("N", "Nr",      ("u", "r")),
    Term("N", "Nvq",     ("v", "q")),
    Term("N", "Nwp",     ("w", "p")),
    Term("N", "Nwr",     ("w", "r")),
    Term("N", "Nstar",   ("uu",)),
    Term("N", "Nv",      ("u", "v")),
    Term("N", "Nvw",     ("v", "w")),
    Term("N", "Nvabsv",  ("v", "vw")),
    Term("N", "Ndr",     ("uu", "dr")),
    Term("N", "Nrn",     ("n1u", "r")),
    Term("N", "Nvn",     ("n1u", "v")),
    Term("N", "Ndrn",    ("n1u", "u", "dr")),
)
