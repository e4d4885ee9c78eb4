"""The plant's equations in-process: the RK4 integrator against scipy on the same derivatives, and the
linearised heave-pitch response against the thesis's equation (1) built from the same vehicle file. The
derivatives themselves are checked another way in test_plant_equations.py."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from plant_fmu.actuators import plan_motion
from plant_fmu.dynamics import PlantModel, derivatives
from plant_fmu.integrator import ActuatorSettings, PlantState, advance
from plant_fmu.vehicle import load_vehicle

from fmu_common.thesis import TRIM_SPEED as U0
from fmu_common.units import FT


@pytest.fixture(scope="module")
def model():
    return PlantModel.from_vehicle(load_vehicle("hypothetical-sub"))


def _start():
    s = PlantState()
    s.body[0] = U0
    s.body[8] = 100 * FT
    return s


def test_rk4_agrees_with_solve_ivp_through_a_plane_and_rudder_manoeuvre(model):
    """Stern plane 3 deg and rudder 10 deg ordered at t = 0; 5 deg/s surfaces; 60 s."""
    orders = (math.radians(3.0), 0.0, math.radians(10.0))
    rate = math.radians(5.0)
    act = ActuatorSettings((rate, rate, rate), 0.0, math.radians(36.0))
    T = 60.0
    s = _start()
    for k in range(60):
        s = advance(s, 1.0, orders, U0, model, act, h=0.05, t0=float(k))
    # reference: the same exact surface motion, integrated by DOP853 at tight tolerance, split at the kinks
    motions = [plan_motion(0.0, orders[i], rate, 0.0, act.limit, T) for i in range(3)]

    def rhs(t, x):
        return derivatives(t, x, (motions[0].at(t), motions[1].at(t), motions[2].at(t), U0), model)

    kinks = sorted({0.0, T, *(m.duration for m in motions if 0 < m.duration < T)})
    x = np.array(_start().body)
    for a, b in zip(kinks, kinks[1:]):
        sol = solve_ivp(rhs, (a, b), x, method="DOP853", rtol=1e-11, atol=1e-12)
        assert sol.success
        x = sol.y[:, -1]
    got = np.array(s.body)
    scale = np.maximum(np.abs(x), [1, 1, 1, 0.01, 0.01, 0.01, 1, 1, 1, 0.01, 0.01, 0.01])
    assert np.max(np.abs(got - x) / scale) < 1e-6
    assert s.surfaces == pytest.approx([motions[0].end, 0.0, motions[2].end], abs=1e-15)


def _equation_1(v, u):
    """Thesis eq. (1) derived from the Gertler-Hagen heave and pitch equations (rho/2 l^3, rho/2 l^5):
    M [wdot, qdot] = R [w, q] + C [ds, db], and the BG moment the thesis drops."""
    P, l = v.prime, v.length
    M = np.array([[v.m_prime - P("Zwdot"), -l * P("Zqdot")], [-P("Mwdot") / l, v.iy_prime - P("Mqdot")]])
    R = np.array([[u * P("Zw") / l, (v.m_prime + P("Zq")) * u], [u * P("Mw") / l ** 2, u * P("Mq") / l]])
    C = np.array([[u * u * P("Zds") / l, u * u * P("Zdb") / l],
                  [u * u * P("Mds") / l ** 2, u * u * P("Mdb") / l ** 2]])
    k_theta = v.buoyancy * v.r_b[2] / (0.5 * v.rho * l ** 5)  # zB < 0: restoring
    return M, R, C, k_theta


@pytest.mark.parametrize("vehicle_name", ["hypothetical-sub", "healey-lienard-sdv"])
@pytest.mark.parametrize("plane", [0, 1])
def test_small_plane_step_follows_the_linearised_equation_1(vehicle_name, plane):
    v = load_vehicle(vehicle_name)
    model = PlantModel.from_vehicle(v)
    u = U0 if vehicle_name == "hypothetical-sub" else 1.9
    M, R, C, k_theta = _equation_1(v, u)
    delta = np.zeros(2)
    delta[plane] = math.radians(0.5)
    # state [w, q, theta]: eq. (1) plus the hydrostatic moment (only it separates the two)
    A = np.zeros((3, 3))
    A[:2, :2] = np.linalg.solve(M, R)
    A[:2, 2] = np.linalg.solve(M, [0.0, k_theta])
    A[2, 1] = 1.0
    Bm = np.vstack([np.linalg.solve(M, C), [0.0, 0.0]])
    A_thesis = A[:2, :2]
    act = ActuatorSettings((10.0, 10.0, 10.0), 0.0, None)
    s = PlantState()
    s.body[0], s.body[8] = u, 30.0
    s.surfaces[plane] = delta[plane]
    orders = (delta[0], delta[1], 0.0)
    horizon = 20.0 * (v.length / (300 * FT)) ** 0.5  # Froude-scaled time
    n = 40
    dt = horizon / n
    peak_w = peak_q = 0.0
    worst_w = worst_q = 0.0
    for k in range(1, n + 1):
        s = advance(s, dt, orders, u, model, act, h=dt / 4)
        t = k * dt
        big = np.zeros((5, 5))
        big[:3, :3], big[:3, 3:] = A * t, Bm * t
        w_lin, q_lin, _ = expm(big)[:3, 3:] @ delta
        peak_w, peak_q = max(peak_w, abs(w_lin)), max(peak_q, abs(q_lin))
        worst_w = max(worst_w, abs(s.body[2] - w_lin))
        worst_q = max(worst_q, abs(s.body[4] - q_lin))
        if t <= horizon / 5:  # early on, the thesis's eq. (1) alone (no BG moment) is as good
            x2 = np.linalg.solve(A_thesis, (expm(A_thesis * t) - np.eye(2)) @ Bm[:2] @ delta)
            assert x2[0] == pytest.approx(s.body[2], rel=0.03, abs=1e-9)
            assert x2[1] == pytest.approx(s.body[4], rel=0.03, abs=1e-9)
    assert worst_w < 0.01 * peak_w
    assert worst_q < 0.01 * peak_q


def test_default_internal_step_is_converged_for_the_default_vehicle(model):
    """The 0.1 s default RK4 step against 0.01 s over 100 s of plane and rudder work."""
    from plant_fmu.variables import DEFAULT_STEP
    v = model.vehicle
    act = ActuatorSettings((v.stern_plane_rate, v.bow_plane_rate, v.rudder_rate), v.dead_zone, v.plane_limit)
    finals = []
    for h in (DEFAULT_STEP, 0.01):
        s = _start()
        for k in range(100):
            orders = (math.radians(3.0 if k < 40 else -3.0), math.radians(2.0), math.radians(15.0 if k > 50 else 0))
            s = advance(s, 1.0, orders, U0, model, act, h, float(k))
        finals.append(np.array(s.body))
    scale = np.maximum(np.abs(finals[1]), [1, 1, 1, 0.01, 0.01, 0.01, 1, 1, 1, 0.01, 0.01, 0.01])
    assert np.max(np.abs(finals[0] - finals[1]) / scale) < 1e-8
