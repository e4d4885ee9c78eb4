"""The gains the firmware stores act on what it measures: depth RATE dz/dt (from samples), not w."""

import numpy as np
import pytest

from controller_fmu.design.tabulate import gain_table
from controller_fmu.gain_table import Variant
from plant_fmu.vehicle import load_vehicle


@pytest.fixture(scope="module")
def tables():
    v = load_vehicle()
    return {variant: gain_table(v, variant, integrate=False) for variant in (Variant.THESIS, Variant.FULL)}


def test_full_table_gives_the_same_orders_from_dz_dt_as_the_design_from_w(tables):
    t = tables[Variant.FULL]
    rng = np.random.default_rng(5)
    for _ in range(50):
        iu, i1, i2 = rng.integers(0, 18), rng.integers(0, 5), rng.integers(0, 5)
        u = t.schedule.speeds_ftps[iu]
        z, w, theta, q = rng.normal(size=4) * (3.0, 0.5, 0.02, 0.005)
        x = np.array([z, w, theta, q])                 # the design's state
        y = np.array([z, w - u * theta, theta, q])     # what the controller measures: dz/dt = w - u theta
        design = t.ff[iu, i1, i2].T @ x
        measured = t.measured_gains()[iu, i1, i2].T @ y
        assert measured == pytest.approx(design, rel=1e-12, abs=1e-12)
