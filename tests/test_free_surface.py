"""The free surface (plant_fmu/wave_forces.py HullStrips.free_surface, FreeSurface; docs/plant.md "The free
surface"): the ellipse segment's closed form against numerical integration; a hull half out of calm water
loses half its buoyancy (closed form for the uniform hypothetical-sub); a pitched hull against a strip sum
integrated numerically; a dry hull feels no wave force; a calm free run started with the hull out of the
water sinks back until awash; periscope depth in sea state 5 stays bounded through the real FMUs while the
report still sees the broach; both plant builds bit-identical with sections out of the water."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import quad

from fmu_common.units import FT
from orchestrator.master import run
from orchestrator.report import summarize
from orchestrator.scenario import load_scenario
from plant_fmu.dynamics import PlantModel, derivatives
from plant_fmu.integrator import ActuatorSettings, PlantState, advance
from plant_fmu.seaway import Seaway, sea_spec
from plant_fmu.build import native_plant
from plant_fmu.build.native_library import NativeLibrary
from plant_fmu.vehicle import load_vehicle
from plant_fmu.wave_forces import HullStrips, SeaForces, emerged_fraction

SUB = load_vehicle("hypothetical-sub")
HULL = HullStrips(SUB)
HULL_HEIGHT = 30.0 * FT   # m: the hypothetical-sub's sections, 30 ft x 30 ft at every station


def _numerical_fraction(eta: float, a: float = 1.7, c: float = 0.6) -> float:
    """The share of an ellipse (semi-axes a, c) above the line eta c above its centre, by quadrature."""
    y0 = min(max(eta, -1.0), 1.0) * c
    area, _ = quad(lambda y: 2.0 * a * math.sqrt(max(0.0, 1.0 - (y / c) ** 2)), y0, c, epsabs=1e-13, epsrel=1e-13)
    return area / (math.pi * a * c)


@pytest.mark.parametrize("eta", [-1.5, -1.0, -0.999, -0.7, -0.3, -1e-3, 0.0, 0.2, 0.5, 0.9, 0.9999, 1.0, 3.0])
def test_the_segment_formula_is_the_integral(eta):
    assert emerged_fraction(eta) == pytest.approx(_numerical_fraction(eta), abs=1e-11)
    assert emerged_fraction(eta) + emerged_fraction(-eta) == pytest.approx(1.0, abs=1e-15)


def _surface_force(depth, theta=0.0, phi=0.0):
    return HULL.free_surface(depth, math.sin(theta), math.cos(theta), math.sin(phi), math.cos(phi), 0.0)


def test_a_hull_half_out_of_calm_water_has_lost_half_its_buoyancy():
    """Level, the section centres (the hull's axis, at the CB) on the surface: every section half out,
    so the lost buoyancy is B/2 downward at the stations' centroid x = 0 (equal sections on stations
    symmetric about the CG): Z = B/2, the other components 0."""
    depth = -HULL.centre_z                   # m: the CB 3.45 ft above the CG, on the surface
    wet, (X, Y, Z, K, M, N) = _surface_force(depth)
    assert wet == pytest.approx([0.5] * len(wet), abs=1e-15)
    assert Z == pytest.approx(SUB.buoyancy / 2.0, rel=1e-12)
    scale = SUB.buoyancy * SUB.length
    assert (X, Y, K, N) == (0.0, 0.0, 0.0, 0.0) or max(map(abs, (X, Y, K, N))) < 1e-12 * scale
    assert abs(M) < 1e-12 * scale
    # and as accelerations: the calm derivatives gain A^-1 (0, 0, B/2, 0, 0, 0)
    model = PlantModel.from_vehicle(SUB)
    state = [7.7, 0, 0, 0, 0, 0, 0, 0, depth, 0, 0, 0]
    inputs = (0.0, 0.0, 0.0, 7.7)
    gained = np.subtract(derivatives(0.0, state, inputs, model), model.rhs(state, inputs))[:6]
    expected = np.linalg.solve(SUB.mass_matrix(), [0.0, 0.0, SUB.buoyancy / 2.0, 0.0, 0.0, 0.0])
    assert gained == pytest.approx(expected, rel=1e-9, abs=1e-12 * np.max(np.abs(expected)))
    assert gained[2] > 0.0   # m/s^2: it sinks


def test_the_bow_out_of_the_water_pitches_it_down_as_a_strip_integral_says():
    """Pitched 10 deg bow up with the CG 20 ft down: the forward sections break the surface. The force
    and moment equal the strip sum with each section's emerged area integrated numerically."""
    depth, theta = 20.0 * FT, math.radians(10.0)
    st, ct = math.sin(theta), math.cos(theta)
    _, (X, _, Z, _, M, _) = _surface_force(depth, theta)
    loads = [w * _numerical_fraction((depth - x * st + HULL.centre_z * ct) / c)
             for x, w, c in zip(HULL.x, HULL.buoyancy, HULL.semi_height)]
    lost = sum(loads)
    moment = sum(x * load for x, load in zip(HULL.x, loads))
    assert 0.01 * SUB.buoyancy < lost < 0.5 * SUB.buoyancy   # some, not all of the hull out
    assert Z == pytest.approx(ct * lost, rel=1e-9)
    assert X == pytest.approx(-st * lost, rel=1e-9)
    assert M == pytest.approx(HULL.centre_z * X - ct * moment, rel=1e-9)
    assert M < 0.0   # N m: bow down


def test_a_dry_hull_feels_no_wave_force_only_its_lost_buoyancy():
    """The whole hull 100 m above a sea state 5 sea: no section is wet, so the wave forces (FK, added
    mass, suction, orbital drag and lift) are zero and what is left is the buoyancy B lost, downward."""
    sea = SeaForces(SUB, Seaway.from_spec(sea_spec(5, 0.0, 0.0, 0.0, 1), SUB.g))
    theta = 0.05
    state = [7.7, 0.1, 0.2, 0.0, 0.001, 0.001, 0.0, 0.0, -100.0, 0.0, theta, 0.3]
    X, Y, Z, K, M, N = sea.generalised_force(123.0, state)
    assert Z == pytest.approx(math.cos(theta) * SUB.buoyancy, rel=1e-12)
    assert X == pytest.approx(-math.sin(theta) * SUB.buoyancy, rel=1e-12)
    assert Y == K == N == 0.0
    # deep, nothing of it: the same force as without the free surface (no station's top can reach it)
    assert not sea.hull.may_emerge(200.0, theta, sea.highest)


def _calm_free_run(model, start_depth, seconds=600):
    act = ActuatorSettings((SUB.stern_plane_rate, SUB.bow_plane_rate, SUB.rudder_rate), SUB.dead_zone,
                           SUB.plane_limit)
    s = PlantState()
    s.body[0], s.body[8] = 25.34 * FT, start_depth
    depths = []
    for k in range(seconds):
        s = advance(s, 1.0, (0.0, 0.0, 0.0), 25.34 * FT, model, act, 0.1, float(k))
        depths.append(s.body[8])
    return s, np.array(depths)


def test_a_calm_free_run_started_out_of_the_water_sinks_back_until_awash():
    """CG 5 ft down, so the hull's top is 13.45 ft out of calm water (a neutral boat): it loses buoyancy,
    sinks and settles awash, the hull's top at the surface (the closed-form equilibrium of a neutral boat:
    no lost buoyancy, top = 3.45 + 15 = 18.45 ft above the CG). Without the free surface it would stay."""
    model = PlantModel.from_vehicle(SUB)
    final, depths = _calm_free_run(model, 5.0 * FT)
    top = HULL.top   # m: CG to the hull's top, level
    assert depths.min() >= 5.0 * FT                      # never rises
    assert depths.max() < 2.0 * top                      # bounded
    assert final.body[8] == pytest.approx(top, abs=0.5 * FT)
    assert abs(final.body[2]) < 0.05 * FT                # m/s: settled
    b = final.body
    lost = HULL.free_surface(b[8], math.sin(b[10]), math.cos(b[10]), 0.0, 1.0, 0.0)[1][2]
    assert lost < 1e-3 * SUB.buoyancy
    _, without = _calm_free_run(dataclasses.replace(model, surface=None), 5.0 * FT, 60)
    assert abs(without[-1] - 5.0 * FT) < 1.0 * FT        # the old model keeps it out of the water


def test_periscope_depth_in_sea_state_5_broaches_but_does_not_fly(fmu_dir):
    """300 s of periscope-depth-ss5-head through the pythonfmu pair: the sail breaks the surface (the
    report says so) but the CG stays below the mean surface, never a hull height above the local one."""
    sc = load_scenario("periscope-depth-ss5-head", 300.0)
    r = run(sc, fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu")
    s = summarize(r)
    depth = r["plant.depth"]
    wave = r["plant.wave_elevation"]
    assert s.broach_s > 0.0 and s.least_submergence_ft < 0.0
    assert np.min(depth + wave) > -HULL_HEIGHT              # CG under the local surface minus a hull height
    assert np.min(depth) > 0.0                              # and under the mean surface
    assert np.max(np.abs(r["plant.pitch"])) < math.radians(20.0)


# ---------------------------------------------------------------- both builds
@pytest.fixture(scope="module")
def lib(tmp_path_factory) -> NativeLibrary:
    try:
        return NativeLibrary(native_plant.build(tmp_path_factory.mktemp("surface_core")))
    except native_plant.NativeBuildError as exc:
        pytest.skip(f"native core not buildable here: {exc}")


@pytest.mark.parametrize("sea", [None, (5, 0.0), (4, 1.3), (0, 2.5)])   # calm; (code or 0 with H_1/3 m, direction)
def test_both_builds_agree_bit_for_bit_with_the_hull_out_of_the_water(lib, sea):
    if sea is None:
        model, plant = PlantModel.from_vehicle(SUB), lib.create("hypothetical-sub")
    else:
        code, direction = sea
        hs, tp = (0.0, 0.0) if code else (4.0, 8.0)
        spec = sea_spec(code, hs, tp, direction, 9)
        model = PlantModel.from_vehicle(SUB, Seaway.from_spec(spec, SUB.g))
        plant = lib.create("hypothetical-sub", sea_state=code, significant_wave_height=hs, peak_period=tp,
                           wave_direction=direction, wave_seed=9)
    rng = np.random.default_rng(11 if sea is None else 12 + sea[0])
    partly = 0
    for _ in range(200):
        # CG from 30 ft above to 60 ft below the mean surface, pitch up to +-30 deg, some roll
        state = [7.7 + rng.normal(0, 0.3), *rng.normal(0, 0.1, 2), *rng.normal(0, 0.01, 3),
                 *rng.uniform(-3000, 3000, 2), rng.uniform(-30 * FT, 60 * FT), rng.normal(0, 0.1),
                 rng.uniform(-0.5, 0.5), rng.uniform(-4, 4)]
        inputs = (*rng.normal(0, 0.1, 3), 7.7)
        t = float(rng.uniform(0, 2000))
        python = derivatives(t, state, inputs, model)
        assert plant.derivatives(state, inputs, t) == python
        wet = HULL.free_surface(state[8], math.sin(state[10]), math.cos(state[10]), math.sin(state[9]),
                                math.cos(state[9]), 0.0)[0]
        partly += any(0.0 < w < 1.0 for w in wet)
    assert partly > 50   # many states with sections in the surface


def test_the_closed_loop_broaching_in_sea_state_5_is_bit_identical_with_either_plant(plant_fmu, native_plant_fmu,
                                                                                     native_fmu):
    sc = load_scenario("periscope-depth-ss5-head", 150.0)
    python = run(sc, plant_fmu, native_fmu)
    native = run(sc, native_plant_fmu, native_fmu)
    assert summarize(python).broach_s > 0.0
    for name, values in python.signals.items():
        assert np.array_equal(native[name], np.asarray(values), equal_nan=True), name
