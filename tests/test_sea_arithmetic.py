"""The sea's own arithmetic (plant_fmu/seaway.py): exp and cos/sin by IEEE operations alone against the C
library's (math.exp, math.cos, math.sin), the lanes' sums against a plain loop in their stated order, and
both builds bit-identical where the angles leave the polynomial's range (the libm fallback)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from plant_fmu.dynamics import derivatives
from plant_fmu.seaway import ANGLE_LIMIT, EXP_LOWEST, LANES, cos_sin, exp_of, lane_products_sums, lane_sums
from plant_fmu.vehicle import load_vehicle
from test_native_sea import lib, native_sea_plant, python_sea_model, vehicle_files  # noqa: F401 (fixtures)


def _ulps(a, b):
    return np.abs(a - b) / np.spacing(np.abs(b))


def test_exp_is_within_one_ulp_of_the_c_library():
    rng = np.random.default_rng(1)
    x = np.concatenate([-rng.random(20000) * 40.0, -rng.random(2000) * 700.0, [0.0, -0.0, -1e-300, -708.0]])
    reference = np.array([math.exp(v) for v in x])
    assert _ulps(exp_of(x), reference).max() <= 1.0
    # below the lowest argument the exponential is exp(-708) (2^k stays a normal number)
    assert exp_of(np.array([-5000.0]))[0] == exp_of(np.array([EXP_LOWEST]))[0] == math.exp(EXP_LOWEST)


def test_cos_sin_are_within_an_ulp_of_one_of_the_c_library():
    rng = np.random.default_rng(2)
    y = np.concatenate([(rng.random(20000) - 0.5) * 2e4, (rng.random(2000) - 0.5) * 2.0 * ANGLE_LIMIT,
                        [0.0, math.pi / 4, math.pi / 2, -math.pi, 1e3 * math.pi]])
    c, s = cos_sin(y)
    assert np.abs(c - np.array([math.cos(v) for v in y])).max() <= 2.0 ** -53
    assert np.abs(s - np.array([math.sin(v) for v in y])).max() <= 2.0 ** -53
    small = np.abs(y) < 1.0
    assert _ulps(s[small], np.array([math.sin(v) for v in y[small]])).max() <= 1.0


def test_angles_beyond_the_limit_are_the_c_librarys_exactly():
    y = np.array([1.5, ANGLE_LIMIT * 1.5, -3e9, 2.0])
    c, s = cos_sin(y)
    assert (c[1], s[1], c[2], s[2]) == (math.cos(y[1]), math.sin(y[1]), math.cos(y[2]), math.sin(y[2]))
    assert (c[0], s[0]) == tuple(v[0] for v in cos_sin(np.array([1.5])))


@pytest.mark.parametrize("n", [1, 4, 7, 200])
def test_lane_sums_are_the_stated_order(n):
    rng = np.random.default_rng(n)
    # terms of mixed signs and sizes: another order of the additions gives other last bits
    terms = rng.normal(size=(3, 5, n)) * 10.0 ** rng.integers(-8, 8, size=(3, 5, n))
    expected = np.empty((3, 5))
    for a in range(3):
        for b in range(5):
            lanes = [None] * LANES
            for j in range(n):
                lane = j % LANES
                lanes[lane] = terms[a, b, j] if lanes[lane] is None else lanes[lane] + terms[a, b, j]
            total = lanes[0]
            for v in lanes[1:]:
                total = total + (0.0 if v is None else v)
            expected[a, b] = total
    assert np.array_equal(lane_sums(terms), expected)
    if n % LANES == 0:
        weights = rng.normal(size=(2, n))
        a = terms[:, :, None, :]
        assert np.array_equal(lane_products_sums(a, weights), lane_sums(a * weights))


def test_both_builds_agree_bit_for_bit_far_away_and_late(lib):  # noqa: F811
    """Phases above ANGLE_LIMIT (the libm fallback) in some components, the polynomial in the others."""
    sea = (4, 0.0, 0.0, 0.3, 9, "pierson-moskowitz")
    vehicle = load_vehicle("hypothetical-sub")
    model, plant = python_sea_model(vehicle, sea), native_sea_plant(lib, "hypothetical-sub", sea)
    for t, north in ((4.0e5, 1.0e3), (10.0, -2.0e6), (3.0e6, 5.0e5)):
        state = [7.7, 0.1, 0.0, 0.0, 0.01, 0.0, north, 200.0, 25.0, 0.0, 0.05, 0.4]
        inputs = (0.05, 0.0, 0.0, 7.7)
        python = derivatives(t, state, inputs, model)
        assert plant.derivatives(state, inputs, t) == python
