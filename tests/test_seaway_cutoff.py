"""The sea_cutoff approximation (plant_fmu.seaway.Seaway.kept_components, prefix; wave_forces.SeaForces): which
components it keeps, against e^(-k d) evaluated directly, and the flow it gives against the exact flow of all
200 components, within the bound its definition gives (every dropped term is below cutoff times its weight).
Both builds bit for bit with the cutoff on: tests/test_native_sea.py."""

import math

import numpy as np
import pytest

from plant_fmu.dynamics import PlantModel, derivatives
from plant_fmu.seaway import LANES, N_COMPONENTS, Seaway, StationLine, sea_spec
from plant_fmu.vehicle import load_vehicle

VEHICLE = load_vehicle("hypothetical-sub")


def sea(cutoff, code=4, seed=1):
    return Seaway.from_spec(sea_spec(code, 0.0, 0.0, 0.3, seed), VEHICLE.g, cutoff=cutoff)


@pytest.mark.parametrize("cutoff", [1e-8, 1e-4, 1e-2])
def test_the_kept_components_are_those_the_hull_feels_at_least_cutoff_of(cutoff):
    s = sea(cutoff)
    for depth in (0.5, 5.0, 18.0, 30.0, 50.0, 150.0, 1000.0):
        count = s.kept_components(depth)
        felt = [math.exp(-k * depth) >= cutoff for k in s.wavenumber.tolist()]
        first_dropped = felt.index(False) if False in felt else N_COMPONENTS
        assert all(felt[:first_dropped]) and not any(felt[first_dropped:])   # k grows: a prefix
        # the felt ones rounded up to whole lanes (at least one lane)
        assert count % LANES == 0 and max(LANES, first_dropped) <= count < max(LANES, first_dropped) + LANES
        assert all(math.exp(-k * depth) < cutoff for k in s.wavenumber[count:].tolist())
    assert s.kept_components(50.0) < s.kept_components(30.0) < N_COMPONENTS   # deeper: fewer
    assert s.kept_components(0.0) == s.kept_components(-2.0) == N_COMPONENTS   # at or above the surface: all


def test_a_prefix_is_the_sea_of_its_first_components():
    s = sea(1e-4)
    p = s.prefix(100)
    for name in ("amplitude", "omega", "wavenumber", "phase"):
        assert np.array_equal(getattr(p, name), getattr(s, name)[:100])
    assert s.prefix(N_COMPONENTS) is s and s.prefix(100) is p   # kept


@pytest.mark.parametrize("cutoff", [1e-6, 1e-2])
def test_the_cut_flow_is_the_exact_one_within_the_dropped_terms_bound(cutoff):
    """At random deep states the kept components' flow differs from all 200's by at most the dropped terms'
    bound, cutoff * sum of their weights (|e^(-k d)| < cutoff at every station), plus rounding."""
    s = sea(cutoff)
    line = StationLine(np.linspace(-45.72, 45.72, 11))
    rng = np.random.default_rng(11)
    dropped_somewhere = False
    for _ in range(200):
        depth, st = rng.uniform(12.0, 60.0), rng.normal(0.0, 0.1)
        along, s0, t = rng.uniform(-1.0, 1.0), rng.uniform(-3000.0, 3000.0), rng.uniform(0.0, 2000.0)
        order, _ = line.descending if st > 0.0 else line.ascending
        count = s.kept_components(depth - line.x[order[0]] * st)
        exact = s.line_kinematics(t, line, s0, depth, along, st)
        cut = s.prefix(count).line_kinematics(t, line, s0, depth, along, st)
        w_velocity, w_acceleration = (float(np.sum(s.weights[b, count:])) for b in (0, 1))
        for i, weight in enumerate((w_velocity, w_velocity, w_acceleration, w_acceleration)):
            scale = float(np.sum(s.weights[0 if i < 2 else 1]))   # the sums' size: rounding
            assert np.all(np.abs(cut[i] - exact[i]) <= cutoff * weight + 1e-13 * scale)
        dropped_somewhere |= count < N_COMPONENTS and not np.array_equal(cut[0], exact[0])
    assert dropped_somewhere


def test_cutoff_zero_is_the_exact_model_and_a_cutoff_changes_a_deep_boat_a_little():
    rng = np.random.default_rng(3)
    exact = PlantModel.from_vehicle(VEHICLE, sea(0.0))
    cut = PlantModel.from_vehicle(VEHICLE, sea(1e-4))
    same_seaway = PlantModel.from_vehicle(VEHICLE, Seaway.from_spec(sea_spec(4, 0.0, 0.0, 0.3, 1), VEHICLE.g))
    changes, shares = [], []
    for _ in range(50):
        state = [7.7, *rng.normal(0, 0.05, 2), *rng.normal(0, 0.005, 3), *rng.uniform(-500, 500, 2),
                 rng.uniform(25.0, 50.0), rng.normal(0, 0.02), rng.normal(0, 0.05), rng.uniform(-4, 4)]
        inputs, t = (0.05, 0.0, 0.01, 7.7), float(rng.uniform(0, 1000))
        a = derivatives(t, state, inputs, exact)
        assert derivatives(t, state, inputs, same_seaway) == a
        changes.append(np.subtract(derivatives(t, state, inputs, cut), a))
        shares.append(np.subtract(a, exact.rhs(state, inputs)))
    # per derivative, the largest change is far below the sea's largest share of it (over the 50 states)
    change, share = np.max(np.abs(changes), axis=0), np.max(np.abs(shares), axis=0)
    assert np.all(change <= 1e-3 * share) and np.any(change > 0.0)
