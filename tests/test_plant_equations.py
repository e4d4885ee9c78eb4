"""The plant's derivatives checked another way than the code computes them.

- closed-form identities: trim (straight and level at u = u_c: nothing changes), hydrostatics at rest
  (only the buoyancy couple acts: -BG W sin(theta) in pitch), port-starboard mirror symmetry;
- the kinematics against rotation matrices from scipy;
- the six Gertler-Hagen equations written out by hand (docs/plant.md: thesis App. A1-A2, Gertler & Hagen
  1967, with Healey & Lienard's 1993 cross-flow drag and propeller-loading terms), each coefficient with
  its own rho/2 L^k, the propulsion in the thesis's n' form, the cross-flow integral by numpy.trapezoid,
  the weight and buoyancy rotated into the body by scipy: the code's accelerations must satisfy them.
"""

import dataclasses
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from plant_fmu.dynamics import PlantModel, derivatives
from plant_fmu.vehicle import COEFFICIENTS, load_vehicle

VEHICLES = ("hypothetical-sub", "healey-lienard-sdv")


def cruise_speed(boat) -> float:
    """15 kn for the 300 ft boat, its Froude image 1.9 m/s for the 5.3 m SDV."""
    return 7.72 * math.sqrt(boat.length / 91.44)


def body_to_ned(phi, theta, psi) -> np.ndarray:
    return Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix()


def every_coefficient_non_zero(boat, seed=3):
    """The boat with every hydrodynamic (not added-mass) coefficient set, so that every term is exercised."""
    rng = np.random.default_rng(seed)
    coef = dict(boat.coef)
    for name, (_eq, _k, product) in COEFFICIENTS.items():
        if not product.endswith("dot"):
            coef[name] = coef.get(name) or float(rng.choice([-1, 1]) * rng.uniform(0.002, 0.05))
    return dataclasses.replace(boat, coef=coef)


def port_starboard_symmetric(boat):
    """The boat with what breaks the mirror symmetry removed: the products of inertia Ixy, Iyz (the bundled
    files carry HL93's -13.58 kg m^2 scaled), y_B, and the zero-angle terms Y*, K*, N* and K_db."""
    inertia = boat.inertia.copy()
    inertia[0, 1] = inertia[1, 0] = inertia[1, 2] = inertia[2, 1] = 0.0
    coef = {k: x for k, x in boat.coef.items() if k not in ("Ystar", "Kstar", "Nstar", "Kdb")}
    return dataclasses.replace(boat, inertia=inertia, r_b=(boat.r_b[0], 0.0, boat.r_b[2]), coef=coef)


def random_state(rng, boat):
    u0 = cruise_speed(boat)
    x = np.zeros(12)
    x[0] = u0 * rng.uniform(0.5, 1.3)
    x[1:3] = rng.normal(0.0, 0.05 * u0, 2)
    x[3:6] = rng.normal(0.0, 0.03, 3) * u0 / boat.length * 20
    x[6:9] = rng.normal(0.0, 100.0, 3)
    x[8] = 400.0 + abs(x[8])   # m: deep, so the free surface (docs/plant.md) takes no part
    x[9:12] = rng.uniform(-0.5, 0.5, 3)
    inputs = (*rng.uniform(-0.4, 0.4, 3), u0 * rng.uniform(0.6, 1.4))
    return x, inputs


# ------------------------------------------------------------------------------------ closed-form identities

@pytest.mark.parametrize("name", VEHICLES)
@pytest.mark.parametrize("heading", [0.0, 0.7, -2.5])
def test_trimmed_straight_and_level_flight_changes_nothing(name, heading):
    """u = u_c, planes at zero, level: the propeller balances the resistance (a1 + a2 + a3 + Xuu = 0), the
    (n' - 1) terms vanish, W = B; the boat only runs along its heading."""
    boat = load_vehicle(name)
    u = cruise_speed(boat)
    x = [u, 0, 0, 0, 0, 0, 10.0, -20.0, 50.0, 0.0, 0.0, heading]
    d = derivatives(0.0, x, (0.0, 0.0, 0.0, u), PlantModel.from_vehicle(boat))
    neutral = abs(boat.weight - boat.buoyancy) / boat.mass  # m/s^2 left by rounding W = m g against B
    assert np.abs(d[:3]).max() <= 1e-12 + 2 * neutral
    assert np.abs(d[3:6]).max() <= 1e-15
    assert d[6:9] == pytest.approx([u * math.cos(heading), u * math.sin(heading), 0.0], abs=1e-12)
    assert np.abs(d[9:]).max() <= 1e-15


@pytest.mark.parametrize("name", VEHICLES)
def test_at_rest_only_the_buoyancy_couple_acts(name):
    """All velocities and the command speed zero: A * DOT is the weight at the CG and the buoyancy at r_B
    rotated into the body, nothing else; for the level-rolled boat the pitch moment is -BG W sin(theta)."""
    boat = load_vehicle(name)
    model = PlantModel.from_vehicle(boat)
    a = boat.mass_matrix()
    bg = -boat.r_b[2]
    assert bg > 0 and boat.r_b[:2] == (0.0, 0.0) and boat.weight == pytest.approx(boat.buoyancy, rel=1e-12)
    for phi, theta, psi in [(0.0, 0.3, 0.0), (0.0, -0.5, 1.0), (0.2, 0.1, -0.4), (-0.6, 0.0, 2.0)]:
        x = [0, 0, 0, 0, 0, 0, 0, 0, 200.0, phi, theta, psi]   # deep: no section near the surface
        d = np.array(derivatives(0.0, x, (0.0, 0.0, 0.0, 0.0), model))
        r = body_to_ned(phi, theta, psi)
        weight = r.T @ [0.0, 0.0, boat.weight]
        buoyancy = r.T @ [0.0, 0.0, -boat.buoyancy]
        expected = np.concatenate([weight + buoyancy, np.cross(boat.r_b, buoyancy)])
        np.testing.assert_allclose(a @ d[:6], expected, rtol=0, atol=1e-9 * boat.weight * boat.length)
        if phi == 0.0:
            assert (a @ d[:6])[4] == pytest.approx(-bg * boat.weight * math.sin(theta), rel=1e-9)
            assert math.copysign(1, (a @ d[:6])[4]) == -math.copysign(1, theta)  # it restores
        assert np.abs(d[6:]).max() == 0.0


MIRROR_STATE = np.array([1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1])   # u -v w -p q -r N -E D -phi theta -psi
MIRROR_INPUT = np.array([1, 1, -1, 1])                                 # ds db -dr uc


@pytest.mark.parametrize("name", VEHICLES)
def test_a_symmetric_boat_mirrors_port_and_starboard(name):
    """f(mirrored state, mirrored inputs) = mirrored f; a state in the vertical plane stays in it."""
    boat = port_starboard_symmetric(every_coefficient_non_zero(load_vehicle(name)))
    model = PlantModel.from_vehicle(boat)
    rng = np.random.default_rng(11)
    for _ in range(50):
        x, inputs = random_state(rng, boat)
        d = np.array(derivatives(0.0, x, inputs, model))
        dm = np.array(derivatives(0.0, MIRROR_STATE * x, MIRROR_INPUT * inputs, model))
        np.testing.assert_allclose(dm, MIRROR_STATE * d, rtol=1e-12, atol=1e-14)
        x[[1, 3, 5, 7, 9, 11]] = 0.0                      # v = p = r = 0, east = roll = heading = 0
        d = derivatives(0.0, x, (inputs[0], inputs[1], 0.0, inputs[3]), model)
        assert [d[i] for i in (1, 3, 5, 7, 9, 11)] == [0.0] * 6


def test_the_bundled_products_of_inertia_do_couple_the_vertical_plane_into_roll_and_yaw():
    """Why the mirror test needs port_starboard_symmetric: the boat as bundled rolls and yaws from a pure
    pitch rate (omega x I omega with Ixy, Iyz), so the mirror check can fail."""
    boat = load_vehicle()
    u = cruise_speed(boat)
    d = derivatives(0.0, [u, 0, 0.2, 0, 0.01, 0, 0, 0, 30, 0, 0.05, 0], (0.1, 0, 0, u), PlantModel.from_vehicle(boat))
    assert abs(d[3]) > 1e-9 and abs(d[5]) > 1e-9


# ------------------------------------------------------------------------------------------- kinematics

@pytest.mark.parametrize("name", VEHICLES)
def test_kinematics_follow_the_rotation_of_the_body(name):
    """Earth velocity = R (u, v, w); the Euler-angle rates turn R as the body rates say: R^T dR/dt = [omega]x."""
    boat = load_vehicle(name)
    model = PlantModel.from_vehicle(boat)
    rng = np.random.default_rng(4)
    for _ in range(20):
        x, inputs = random_state(rng, boat)
        x[9:12] = rng.uniform(-1.2, 1.2, 3)
        d = np.array(derivatives(0.0, x, inputs, model))
        r = body_to_ned(*x[9:12])
        np.testing.assert_allclose(d[6:9], r @ x[:3], rtol=1e-12, atol=1e-12)
        h = 1e-6
        r_dot = (body_to_ned(*(x[9:12] + h * d[9:12])) - body_to_ned(*(x[9:12] - h * d[9:12]))) / (2 * h)
        omega = r.T @ r_dot
        p, q, rr = x[3:6]
        np.testing.assert_allclose(omega, [[0, -rr, q], [rr, 0, -p], [-q, p, 0]], atol=1e-8)


# ------------------------------------------------------------------------------- the equations by hand

def gertler_hagen(boat, x, inputs, acc):
    """The six equations of motion about the CG, written out: per equation (left-hand terms, right-hand
    terms), in N and N m. `acc` = (udot, vdot, wdot, pdot, qdot, rdot)."""
    P = boat.prime
    q2, q3, q4, q5 = (0.5 * boat.rho * boat.length ** k for k in (2, 3, 4, 5))
    u, v, w, p, q, r = x[:6]
    phi, theta, psi = x[9:12]
    ds, db, dr, uc = inputs
    udot, vdot, wdot, pdot, qdot, rdot = acc
    n = uc / u                                   # propeller loading n' (forward motion)
    eps = (n - 1.0) * boat.loading_factor        # what the "...n" coefficients multiply
    vw = math.hypot(v, w)
    m = boat.mass

    # strip-theory cross-flow drag (Healey & Lienard 1993), integrated over the stations
    cf = boat.cross_flow
    xs = np.array(cf.x)
    vl, wl = v + xs * r, w - xs * q
    ucf = np.hypot(vl, wl)
    height, breadth = np.array(cf.height), np.array(cf.breadth)
    per_length = 0.5 * boat.rho * (cf.Cdy * height * vl ** 2 + cf.Cdz * breadth * wl ** 2) / ucf
    fy, fz = -per_length * vl, -per_length * wl
    y_cf, z_cf = np.trapezoid(fy, xs), np.trapezoid(fz, xs)
    m_cf, n_cf = -np.trapezoid(xs * fz, xs), np.trapezoid(xs * fy, xs)

    # weight at the CG, buoyancy at r_B, both vertical in the earth frame
    rot = body_to_ned(phi, theta, psi)
    f_w, f_b = rot.T @ [0.0, 0.0, boat.weight], rot.T @ [0.0, 0.0, -boat.buoyancy]
    m_b = np.cross(boat.r_b, f_b)

    inertia = boat.inertia
    omega = np.array([p, q, r])
    rotation = inertia @ np.array([pdot, qdot, rdot]) + np.cross(omega, inertia @ omega)

    surge = ([m * udot, -m * v * r, m * w * q], [
        q4 * P("Xpp") * p * p, q4 * P("Xqq") * q * q, q4 * P("Xrr") * r * r, q4 * P("Xpr") * p * r,
        q3 * P("Xudot") * udot, q3 * P("Xwq") * w * q, q3 * P("Xvp") * v * p, q3 * P("Xvr") * v * r,
        q3 * P("Xqds") * u * q * ds, q3 * P("Xqdb") * u * q * db, q3 * P("Xrdr") * u * r * dr,
        q2 * P("Xuu") * u * u, q2 * P("Xvv") * v * v, q2 * P("Xww") * w * w, q2 * P("Xvdr") * u * v * dr,
        q2 * P("Xwds") * u * w * ds, q2 * P("Xwdb") * u * w * db,
        q2 * P("Xdsds") * u * u * ds * ds, q2 * P("Xdbdb") * u * u * db * db, q2 * P("Xdrdr") * u * u * dr * dr,
        q3 * P("Xqdsn") * u * q * ds * eps, q2 * P("Xwdsn") * u * w * ds * eps,
        q2 * P("Xdsdsn") * u * u * ds * ds * eps, q2 * P("Xvvn") * v * v * eps, q2 * P("Xwwn") * w * w * eps,
        q2 * u * u * (boat.a1 + boat.a2 * n + boat.a3 * n * n),          # propulsion, thesis form
        f_w[0], f_b[0]])
    sway = ([m * vdot, m * u * r, -m * w * p], [
        q4 * P("Ypdot") * pdot, q4 * P("Yrdot") * rdot, q4 * P("Ypq") * p * q, q4 * P("Yqr") * q * r,
        q4 * P("Ypabsp") * p * abs(p),
        q3 * P("Yvdot") * vdot, q3 * P("Yp") * u * p, q3 * P("Yr") * u * r, q3 * P("Yvq") * v * q,
        q3 * P("Ywp") * w * p, q3 * P("Ywr") * w * r,
        q2 * P("Ystar") * u * u, q2 * P("Yv") * u * v, q2 * P("Yvw") * v * w, q2 * P("Yvabsv") * v * vw,
        q2 * P("Ydr") * u * u * dr,
        q3 * P("Yrn") * u * r * eps, q2 * P("Yvn") * u * v * eps, q2 * P("Ydrn") * u * u * dr * eps,
        y_cf, f_w[1], f_b[1]])
    heave = ([m * wdot, -m * u * q, m * v * p], [
        q4 * P("Zqdot") * qdot, q4 * P("Zpp") * p * p, q4 * P("Zpr") * p * r, q4 * P("Zrr") * r * r,
        q3 * P("Zwdot") * wdot, q3 * P("Zq") * u * q, q3 * P("Zvp") * v * p, q3 * P("Zvr") * v * r,
        q2 * P("Zstar") * u * u, q2 * P("Zw") * u * w, q2 * P("Zabsw") * u * abs(w), q2 * P("Zwabsw") * w * vw,
        q2 * P("Zvv") * v * v, q2 * P("Zds") * u * u * ds, q2 * P("Zdb") * u * u * db,
        q3 * P("Zqn") * u * q * eps, q2 * P("Zwn") * u * w * eps, q2 * P("Zdsn") * u * u * ds * eps,
        z_cf, f_w[2], f_b[2]])
    roll = ([rotation[0]], [
        q5 * P("Kpdot") * pdot, q5 * P("Krdot") * rdot, q5 * P("Kpq") * p * q, q5 * P("Kqr") * q * r,
        q5 * P("Kpabsp") * p * abs(p),
        q4 * P("Kvdot") * vdot, q4 * P("Kp") * u * p, q4 * P("Kr") * u * r, q4 * P("Kvq") * v * q,
        q4 * P("Kwp") * w * p, q4 * P("Kwr") * w * r,
        q3 * P("Kstar") * u * u, q3 * P("Kv") * u * v, q3 * P("Kvw") * v * w,
        q3 * P("Kdb") * u * u * db, q3 * P("Kdr") * u * u * dr,
        q4 * P("Kpn") * u * p * eps, m_b[0]])
    pitch = ([rotation[1]], [
        q5 * P("Mqdot") * qdot, q5 * P("Mpp") * p * p, q5 * P("Mpr") * p * r, q5 * P("Mrr") * r * r,
        q4 * P("Mwdot") * wdot, q4 * P("Mq") * u * q, q4 * P("Mvp") * v * p, q4 * P("Mvr") * v * r,
        q3 * P("Mstar") * u * u, q3 * P("Mw") * u * w, q3 * P("Mabsw") * u * abs(w), q3 * P("Mwabsw") * w * vw,
        q3 * P("Mvv") * v * v, q3 * P("Mds") * u * u * ds, q3 * P("Mdb") * u * u * db,
        q4 * P("Mqn") * u * q * eps, q3 * P("Mwn") * u * w * eps, q3 * P("Mdsn") * u * u * ds * eps,
        m_cf, m_b[1]])
    yaw = ([rotation[2]], [
        q5 * P("Npdot") * pdot, q5 * P("Nrdot") * rdot, q5 * P("Npq") * p * q, q5 * P("Nqr") * q * r,
        q4 * P("Nvdot") * vdot, q4 * P("Np") * u * p, q4 * P("Nr") * u * r, q4 * P("Nvq") * v * q,
        q4 * P("Nwp") * w * p, q4 * P("Nwr") * w * r,
        q3 * P("Nstar") * u * u, q3 * P("Nv") * u * v, q3 * P("Nvw") * v * w, q3 * P("Nvabsv") * v * vw,
        q3 * P("Ndr") * u * u * dr,
        q4 * P("Nrn") * u * r * eps, q3 * P("Nvn") * u * v * eps, q3 * P("Ndrn") * u * u * dr * eps,
        n_cf, m_b[2]])
    return surge, sway, heave, roll, pitch, yaw


@pytest.mark.parametrize("name", VEHICLES)
@pytest.mark.parametrize("all_terms", [False, True], ids=["as bundled", "every coefficient non-zero"])
def test_the_accelerations_satisfy_the_equations_written_out_by_hand(name, all_terms):
    boat = load_vehicle(name)
    if all_terms:
        boat = every_coefficient_non_zero(boat)
    model = PlantModel.from_vehicle(boat)
    rng = np.random.default_rng(2)
    for _ in range(20):
        x, inputs = random_state(rng, boat)
        acc = derivatives(0.0, x, inputs, model)[:6]
        for label, (lhs, rhs) in zip("XYZKMN", gertler_hagen(boat, x, inputs, acc)):
            scale = sum(abs(t) for t in lhs) + sum(abs(t) for t in rhs)
            residual = sum(lhs) - sum(rhs)
            assert abs(residual) <= 1e-13 * scale, (label, residual, scale)


def test_the_hand_written_equations_see_a_single_wrong_term():
    """The check above can fail: one coefficient's product off by its own size (Zq doubled) breaks the heave
    equation by far more than the tolerance."""
    boat = load_vehicle()
    changed = dataclasses.replace(boat, coef={**boat.coef, "Zq": 2 * boat.prime("Zq")})
    x, inputs = random_state(np.random.default_rng(2), boat)
    acc = derivatives(0.0, x, inputs, PlantModel.from_vehicle(changed))[:6]
    lhs, rhs = gertler_hagen(boat, x, inputs, acc)[2]
    scale = sum(abs(t) for t in lhs) + sum(abs(t) for t in rhs)
    assert abs(sum(lhs) - sum(rhs)) > 1e-4 * scale
