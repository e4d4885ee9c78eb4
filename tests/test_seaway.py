"""The sea against closed forms: the elevation record's H_1/3 and peak, the decay with depth, the suction,
seed reproducibility, calm (a regular wave's loads on the hull: tests/test_sea_loads.py)."""

import dataclasses
import math

import numpy as np
import pytest

from fmu_common.errors import InputError
from fmu_common.units import FT
from plant_fmu.dynamics import PlantModel, derivatives
from plant_fmu.seaway import SEA_STATES, Seaway, Spectrum, sea_spec
from plant_fmu.vehicle import load_vehicle
from plant_fmu.wave_forces import SeaForces

VEHICLE = load_vehicle("hypothetical-sub")
G = VEHICLE.g


def record(seaway, duration, dt):
    t = np.arange(0.0, duration, dt)
    theta = seaway.omega[None, :] * t[:, None] + seaway.phase   # at the origin
    return t, np.cos(theta) @ seaway.amplitude


@pytest.mark.parametrize("spectrum", ["pierson-moskowitz", "jonswap"])
@pytest.mark.parametrize("code", [3, 4, 5])
def test_record_has_requested_height_and_peak(code, spectrum):
    hs, tp = SEA_STATES[code]
    sea = Seaway.from_spec(sea_spec(code, 0.0, 0.0, 0.0, 7, spectrum), G)
    t, zeta = record(sea, 4 * 3600.0, 0.5)      # 4 h: about 1600 waves
    assert abs(4.0 * zeta.std() / hs - 1.0) < 0.05
    # peak of the smoothed periodogram (Welch-like: 32 segments averaged) at the requested period
    seg = zeta.reshape(32, -1)
    power = (np.abs(np.fft.rfft(seg * np.hanning(seg.shape[1]), axis=1)) ** 2).mean(axis=0)
    w = 2 * math.pi * np.fft.rfftfreq(seg.shape[1], 0.5)
    smooth = np.convolve(power, np.ones(5) / 5, mode="same")
    assert abs(2 * math.pi / w[np.argmax(smooth)] / tp - 1.0) < 0.1


def test_record_does_not_repeat():
    sea = Seaway.from_spec(sea_spec(4, 0.0, 0.0, 0.0, 1), G)
    _, zeta = record(sea, 2000.0, 0.5)
    # equal bins would repeat after 2 pi / dw (about 480 s here): compare the first 100 s with every lag
    n = 200
    worst = max(np.corrcoef(zeta[:n], zeta[lag:lag + n])[0, 1] for lag in range(40, len(zeta) - n))
    assert worst < 0.9


def test_seed_reproduces_and_changes_realisation():
    a = Seaway.from_spec(sea_spec(4, 0.0, 0.0, 0.0, 42), G)
    b = Seaway.from_spec(sea_spec(4, 0.0, 0.0, 0.0, 42), G)
    c = Seaway.from_spec(sea_spec(4, 0.0, 0.0, 0.0, 43), G)
    assert a.elevation(123.4, 10.0, -5.0) == b.elevation(123.4, 10.0, -5.0)
    assert a.elevation(123.4, 10.0, -5.0) != c.elevation(123.4, 10.0, -5.0)


def test_parameters_choose_the_sea():
    assert sea_spec(0, 0.0, 0.0, 0.0, 1) is None
    assert sea_spec(4, 0.0, 0.0, 0.0, 1).significant_wave_height == 1.88
    own = sea_spec(0, 2.0, 9.0, 0.5, 1, "jonswap")
    assert (own.significant_wave_height, own.peak_period, own.spectrum) == (2.0, 9.0, Spectrum.JONSWAP)
    for bad in (dict(sea_state=1), dict(sea_state=9), dict(spectrum="bretschneider"),
                dict(significant_wave_height=2.0)):
        args = dict(sea_state=4, significant_wave_height=0.0, peak_period=0.0, wave_direction=0.0, seed=1)
        args.update(bad)
        with pytest.raises(InputError):
            sea_spec(**args)


def level_state(depth, heading=0.0):
    return [0.0] * 8 + [depth, 0.0, 0.0, heading]


def amplitude(forces, period, depth, index, heading=0.0):
    t = np.linspace(0.0, period, 2001)
    return max(abs(forces.generalised_force(ti, level_state(depth, heading))[index]) for ti in t)


def test_force_decays_with_depth_as_exp_minus_kd():
    period = 8.8
    forces = SeaForces(VEHICLE, Seaway.regular(0.01, period, 0.0, G))
    k = (2 * math.pi / period) ** 2 / G
    shallow, deep = amplitude(forces, period, 60 * FT, 2), amplitude(forces, period, 400 * FT, 2)
    assert deep / shallow == pytest.approx(math.exp(-k * 340 * FT), rel=1e-3)


def test_irregular_sea_at_400_ft_is_a_small_fraction_of_periscope_depth():
    forces = SeaForces(VEHICLE, Seaway.from_spec(sea_spec(4, 0.0, 0.0, 0.0, 3), G))
    t = np.arange(0.0, 600.0, 1.0)
    rms = {d: math.sqrt(np.mean([forces.generalised_force(ti, level_state(d * FT))[2] ** 2 for ti in t]))
           for d in (60, 400)}
    assert rms[400] < 0.05 * rms[60]


def test_mean_suction_matches_second_order_bernoulli():
    # regular wave: |u_f| = A w e^(-kd) is constant, so Z holds a steady -(rho V + m_a) k A^2 w^2 e^(-2kd)
    # (upward) besides the first-order part, which averages to zero over a period; d the sections' centres'
    # depth (the hull's axis, z_B above the CG). The cross-flow drag of the orbital flow has a mean too:
    # left out here by a copy of the boat with C_d = 0 (u = 0: no lift).
    a, period, depth = 1.0, 8.8, 60 * FT
    no_drag = dataclasses.replace(VEHICLE, cross_flow=dataclasses.replace(VEHICLE.cross_flow, Cdy=0.0, Cdz=0.0))
    forces = SeaForces(no_drag, Seaway.regular(a, period, 0.0, G))
    w = 2 * math.pi / period
    k = w * w / G
    t = np.linspace(0.0, period, 400, endpoint=False)
    z = np.array([forces.generalised_force(ti, level_state(depth))[2] for ti in t])
    suction = (VEHICLE.buoyancy / G - VEHICLE.dimensional("Zwdot")) * k * a * a * w * w * math.exp(-2 * k * (depth + VEHICLE.r_b[2]))
    assert z.mean() == pytest.approx(-suction, rel=1e-9)
    # and it is second order: a tenth of the amplitude, a hundredth of the mean
    small = SeaForces(no_drag, Seaway.regular(0.1 * a, period, 0.0, G))
    z_small = np.array([small.generalised_force(ti, level_state(depth))[2] for ti in t])
    assert z_small.mean() == pytest.approx(0.01 * z.mean(), rel=1e-9)


def test_calm_model_has_no_sea_and_sea_changes_the_motion():
    """Calm water does not depend on time; a sea does, and moves the heave at a given instant."""
    model = PlantModel.from_vehicle(VEHICLE)
    state = [7.72] + [0.0] * 7 + [18.0, 0.0, 0.0, 0.0]
    inputs = (0.0, 0.0, 0.0, 7.72)
    assert model.sea is None
    assert derivatives(5.0, state, inputs, model) == derivatives(123.25, state, inputs, model)
    sea = PlantModel.from_vehicle(VEHICLE, Seaway.from_spec(sea_spec(4, 0, 0, 0, 1), G))
    assert derivatives(5.0, state, inputs, sea)[2] != derivatives(5.0, state, inputs, model)[2]
    assert derivatives(5.0, state, inputs, sea)[2] != derivatives(7.0, state, inputs, sea)[2]


def test_pm_spectrum_itself_holds_the_requested_m0():
    # the components are rescaled to H_1/3 exactly, so check the spectrum before that: its sum over the
    # bins must already give m0 = H_1/3^2 / 16, less the 0.49 % above 4 w_p
    from plant_fmu.seaway import W_HIGH, W_LOW, spectral_density
    hs, tp = SEA_STATES[4]
    wp = 2 * math.pi / tp
    w = wp * np.linspace(W_LOW, W_HIGH, 20001)
    m0 = np.trapezoid([spectral_density(x, hs, tp) for x in w], w)
    assert m0 / (hs * hs / 16) == pytest.approx(math.exp(-1.25 / W_HIGH ** 4), rel=1e-4)
