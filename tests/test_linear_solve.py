"""plant_fmu.linear_solve: the plant's A^-1 in plain floats, the same bits whatever BLAS kernel runs."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from plant_fmu.hull import inverse_mass_rows
from plant_fmu.linear_solve import inverse
from plant_fmu.vehicle import load_vehicle

VEHICLES = ("hypothetical-sub", "healey-lienard-sdv")
# OpenBLAS kernels that run on any x86-64 (SSE3) and gave other bits from numpy.linalg.inv than Haswell/Zen
OTHER_KERNELS = ("Prescott", "Sandybridge", "Atom")


def _rows_hex(vehicle: str) -> list:
    return [[(c.hex(), n) for c, n in row] for row in inverse_mass_rows(load_vehicle(vehicle))]


def test_a_row_swap_is_needed_and_done():
    assert inverse([[0.0, 2.0], [4.0, 0.0]]) == [[0.0, 0.25], [0.5, 0.0]]


def test_a_singular_matrix_is_refused():
    with pytest.raises(ValueError, match="singular matrix: no pivot in column 1"):
        inverse([[1.0, 2.0], [2.0, 4.0]])


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_the_mass_matrix_inverse_is_an_inverse_with_lapacks_zero_pattern(vehicle):
    a = load_vehicle(vehicle).mass_matrix()
    inv = np.array(inverse(a.tolist()))
    assert np.max(np.abs(a @ inv - np.eye(6))) < 1e-14
    assert np.array_equal(inv == 0.0, np.linalg.inv(a) == 0.0)   # decoupled surge: exact zeros, left out
    assert np.max(np.abs(inv - np.linalg.inv(a))) <= 1e-15 * np.max(np.abs(inv))


@pytest.mark.parametrize("kernel", OTHER_KERNELS)
def test_the_plants_inverse_has_the_same_bits_under_other_blas_kernels(kernel):
    code = (f"import json; from tests.test_linear_solve import _rows_hex; "
            f"print(json.dumps([_rows_hex(v) for v in {VEHICLES!r}]))")
    env = dict(os.environ, OPENBLAS_CORETYPE=kernel)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120,
                          cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == [[list(map(list, row)) for row in _rows_hex(v)] for v in VEHICLES]
