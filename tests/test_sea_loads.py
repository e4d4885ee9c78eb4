"""The sea's loads where the hull is (at the sections' centres, with the roll moment), against closed forms written here, not the code's own
functions: a regular wave on the hypothetical-sub (uniform sections over [-L/2, L/2], centres on the hull's
axis z_B above the CG) in head and beam seas, at rest and at speed.

Each load's complex amplitude is its first Fourier coefficient over one period, sampled at 64 instants:
exact for the first-order part, while the suction (steady in a regular wave) drops out. The cross-flow drag
is quadratic in the flow (odd harmonics too): the boat here has C_d = 0, so only the first-order wave
loads and, at speed, the lift terms remain.
"""

import cmath
import dataclasses
import math

import numpy as np
import pytest

from fmu_common.units import FT
from plant_fmu.seaway import Seaway
from plant_fmu.vehicle import load_vehicle
from plant_fmu.wave_forces import SeaForces, load_weights

BOAT = load_vehicle("hypothetical-sub")
NO_DRAG = dataclasses.replace(BOAT, cross_flow=dataclasses.replace(BOAT.cross_flow, Cdy=0.0, Cdz=0.0))
G, RHO = BOAT.g, BOAT.rho
VOLUME = BOAT.buoyancy / (RHO * G)
HALF = BOAT.cross_flow.x[-1]     # m: the stations span [-L/2, L/2]
LENGTH = 2 * HALF
Z_B = BOAT.r_b[2]                # m: the section centres' body z (-3.45 ft: above the CG)
DEPTH = 60 * FT                  # m: the CG's
AXIS_DEPTH = DEPTH + Z_B         # m: where the sections' centres are
AMPLITUDE = 1.0                  # m
X, Y, Z, K, M, N = range(6)


def complex_amplitude(vehicle, period, heading, speed=0.0, phase=0.0):
    """The six loads' complex amplitudes F with load(t) = Re(F e^(i w t)), the CG at DEPTH, level, at
    `speed` (m/s) on `heading`, in a regular wave from the north (wave_direction 0)."""
    forces = SeaForces(vehicle, Seaway.regular(AMPLITUDE, period, 0.0, G, phase))
    w = 2 * math.pi / period
    t = np.arange(64) * (period / 64)
    state = [speed] + [0.0] * 7 + [DEPTH, 0.0, 0.0, heading]
    loads = np.array([forces.generalised_force(ti, state) for ti in t])
    return (2 / 64) * (np.exp(-1j * w * t) @ loads)


def wave(period):
    w = 2 * math.pi / period
    k = w * w / G
    return w, k, AMPLITUDE * w * w * math.exp(-k * AXIS_DEPTH)   # the acceleration's amplitude at the axis


# Head sea (heading north, waves from the north travel south): the section at x sees the downward
# acceleration a cos(w t + k x) and the along-x one a sin(w t + k x). Per length the heave load is
# (rho S + m33) times the first and the surge load rho S times the second, so with uniform sections
# (c = (rho V + m33) / L, c_x = rho V / L):
#   Z = c a int e^(ikx) dx        = c a 2 sin(kL/2) / k
#   X = -i c_x a 2 sin(kL/2) / k
#   M = z_B X - int x f_z dx      = z_B X - i c a 2 (sin(kL/2) / k^2 - (L/2) cos(kL/2) / k)
# (the force of each section acts at its centre (x, 0, z_B): (r x f)_y = z_B f_x - x f_z).
HEAD_PERIODS = [6.0, 7.0, 8.0, 9.0, 10.0, 12.0, 15.0]   # s: away from the nulls at 6.4 s (M) and 7.65 s (Z)


def head_sea_closed_form(period):
    _, k, a = wave(period)
    c = (VOLUME * RHO - NO_DRAG.dimensional("Zwdot")) / LENGTH
    cx = VOLUME * RHO / LENGTH
    shape = 2 * math.sin(k * HALF) / k
    heave = c * a * shape
    surge = -1j * cx * a * shape
    pitch = Z_B * surge - 1j * c * a * 2 * (math.sin(k * HALF) / k ** 2 - HALF * math.cos(k * HALF) / k)
    return surge, heave, pitch


@pytest.mark.parametrize("period", HEAD_PERIODS)
def test_head_sea_heave_and_pitch_within_3_percent_of_the_continuous_strip_integral(period):
    f = complex_amplitude(NO_DRAG, period, heading=0.0)
    surge, heave, pitch = head_sea_closed_form(period)
    assert abs(f[Z] - heave) < 0.03 * abs(heave)
    assert abs(f[M] - pitch) < 0.03 * abs(pitch)
    assert abs(f[X] - surge) < 0.03 * abs(surge)
    # a head sea has no sway, roll or yaw
    assert max(abs(f[Y]), abs(f[K]), abs(f[N])) < 1e-9 * abs(heave)


def test_head_sea_pitch_includes_the_surge_force_at_the_axis():
    # the part z_B X of M: its share measured against the whole closed form, at 15 s where the heave
    # part is small next to |Z| L / 2 (so a wrong sign of z_B X would show beyond the 3 %)
    f = complex_amplitude(NO_DRAG, 15.0, heading=0.0)
    surge, _, pitch = head_sea_closed_form(15.0)
    without = pitch - Z_B * surge
    assert abs(f[M] - pitch) < 0.1 * abs(Z_B * surge)
    assert abs(f[M] - without) > 0.5 * abs(Z_B * surge)


# Beam sea (heading east: waves from the north cross the hull from port to starboard): every section sees
# the same flow, the downward acceleration a cos(w t) and the starboard one -a sin(w t) (the rate of the
# horizontal velocity A w e^(-kd) cos(w t) along the travel direction, south: starboard), so
#   Z = (rho V + m33) a,   Y = i (rho V + m22) a,   K = -z_B Y   (the sway force at the axis, above the CG).
# For a slender body of revolution m33 = m22 = rho V (each circular section's added mass is its displaced
# mass, Newman 1977 sec. 4.13): Z = 2 rho V a.
def body_of_revolution(vehicle):
    """The vehicle with the added masses of a slender body of revolution of its volume: -Zwdot = -Yvdot =
    rho V (the prime coefficients that give it)."""
    prime = -VOLUME * RHO / (0.5 * RHO * vehicle.length ** 3)
    return dataclasses.replace(vehicle, coef={**vehicle.coef, "Zwdot": prime, "Yvdot": prime})


@pytest.mark.parametrize("period", [5.0, 8.0, 12.0])
def test_beam_sea_heave_of_a_body_of_revolution_and_the_roll_moment(period):
    revolution = body_of_revolution(NO_DRAG)
    f = complex_amplitude(revolution, period, heading=math.pi / 2)
    _, _, a = wave(period)
    assert f[Z] == pytest.approx(2 * RHO * VOLUME * a, rel=1e-9)
    assert f[Y] == pytest.approx(1j * 2 * RHO * VOLUME * a, rel=1e-9)
    assert f[K] == pytest.approx(-Z_B * 1j * 2 * RHO * VOLUME * a, rel=1e-9)
    # a beam sea has no surge force and, on a hull symmetric fore and aft, no pitch or yaw moment
    assert max(abs(f[X]), abs(f[M]), abs(f[N])) < 1e-9 * abs(f[Z])


def test_beam_sea_roll_moment_of_the_bundled_hull():
    # the file's own added masses: m22 = -Yvdot
    f = complex_amplitude(NO_DRAG, 9.0, heading=math.pi / 2)
    _, _, a = wave(9.0)
    sway = 1j * (RHO * VOLUME - NO_DRAG.dimensional("Yvdot")) * a
    assert f[Y] == pytest.approx(sway, rel=1e-9)
    assert f[K] == pytest.approx(-Z_B * sway, rel=1e-9)
    # the roll moment turns the boat: static heel K / (B BG) radians per metre of wave (some 2 degrees)
    heel = abs(f[K]) / (BOAT.buoyancy * -Z_B)
    assert 1.0 < math.degrees(heel) < 3.0


# At speed U the lift terms see the orbital flow. Salvesen, Tuck & Faltinsen (1970), the exciting pitch
# moment: F5 = -rho zeta int [x (f3 + h3) + U / (i w) h3] dx (x forward, z up, pitch bow down, e^(i w t)),
# with the diffraction force per length h3 ~ m33 i w w_up in a long wave. Its speed term is
# -U int m33 w_up dx bow down, i.e. in our axes (M bow up, w_f downward)
#   M_U = -U int m33(x) w_f(x) dx.
# (The same from slender-body theory: the section force D/Dt (m33 w_f) with D/Dt = d/dt - U d/dx, its
# x-moment integrated by parts.) The plant's M_U = -Mw U w_mean, with Mw the file's (Munk) derivative,
# Healey's M'w = 0.1 against the slender body's -Z'wdot = 0.24: the same sign, 0.42 of the size.
@pytest.mark.parametrize("heading", [0.0, math.pi / 2, math.pi / 4])
def test_lift_term_pitch_moment_has_the_sign_of_the_stf_speed_term(heading):
    speed, period = 7.72, 8.8
    w, k, _ = wave(period)
    m33 = -NO_DRAG.dimensional("Zwdot") / LENGTH
    moving = complex_amplitude(NO_DRAG, period, heading, speed=speed)
    resting = complex_amplitude(NO_DRAG, period, heading)
    # w_f at the section x, downward, with the CG at the origin: A w e^(-k d) sin(w t + k x cos(heading))
    # (the phase a head sea gives, the along-wave distance shortened by the heading)
    x = np.linspace(-HALF, HALF, 4001)
    w_f = AMPLITUDE * w * math.exp(-k * AXIS_DEPTH) * -1j * np.exp(1j * k * x * math.cos(heading))
    stf = -speed * m33 * np.trapezoid(w_f, x)
    plant = moving[M] - resting[M]
    assert abs(cmath.phase(plant / stf)) < 0.05                     # the same sign (and phase)
    expected = NO_DRAG.dimensional("Mw") / -NO_DRAG.dimensional("Zwdot")
    assert abs(plant) / abs(stf) == pytest.approx(expected, rel=0.03)


def test_load_weights_integrate_quadratics_over_unequal_stations():
    # Simpson's rule on pairs of unequal intervals is exact for quadratics: int_0^7 (1 + x + x^2) dx over
    # stations 0, 1, 3, 4, 7 (pairs (1, 2) and (1, 3)); an odd last interval takes the trapezoid, exact for
    # lines: int_0^8 (2 - x) dx over 0, 1, 3, 8
    x = [0.0, 1.0, 3.0, 4.0, 7.0]
    w = load_weights(x)
    assert sum(wi * (1 + xi + xi * xi) for wi, xi in zip(w, x)) == pytest.approx(7 + 49 / 2 + 343 / 3, rel=1e-14)
    x = [0.0, 1.0, 3.0, 8.0]
    w = load_weights(x)
    assert sum(wi * (2 - xi) for wi, xi in zip(w, x)) == pytest.approx(16 - 32, rel=1e-14)
    # the bundled stations: h/3 (1, 4, 2, ..., 4, 1)
    h = BOAT.cross_flow.x[1] - BOAT.cross_flow.x[0]
    assert load_weights(BOAT.cross_flow.x) == pytest.approx([h / 3 * c for c in (1, 4, 2, 4, 2, 4, 2, 4, 2, 4, 1)],
                                                            rel=1e-12)
