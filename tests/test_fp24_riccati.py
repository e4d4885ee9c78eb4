"""The gain computer's numerics on the fp24 model: FDIV, the speed-free model, the Newton-Kleinman program
against the float64 design (controller_fmu/design/fp24_riccati.py, docs/gains.md section 8)."""

from __future__ import annotations

import random
from fractions import Fraction

import numpy as np
import pytest

from controller_fmu import fp24
from controller_fmu.build.gain_computer_rom import program_for, reference_gains
from controller_fmu.design import fp24_riccati as fr
from controller_fmu.design.linear_model import linear_model
from controller_fmu.gain_table import THESIS_SCHEDULE, Variant
from plant_fmu.vehicle import load_vehicle


def _exact_round(q: Fraction) -> bytes:
    """q rounded to float24 (nearest, ties away from zero), from exact rational arithmetic."""
    if q == 0:
        return fp24.ZERO
    mag, e = abs(q), 0
    while mag >= 1:
        mag, e = mag / 2, e + 1
    while mag < Fraction(1, 2):
        mag, e = mag * 2, e - 1
    scaled = mag * 65536
    m = int(scaled)
    if scaled - m >= Fraction(1, 2):
        m += 1
    if m == 0x10000:
        m, e = 0x8000, e + 1
    return fp24.pack(q < 0, m, e + fp24.BIAS)


def test_fdiv_is_correctly_rounded():
    rng = random.Random(7)
    for _ in range(3000):
        x = fp24.pack(rng.randint(0, 1), rng.randint(0x8000, 0xFFFF), rng.randint(40, 90))
        y = fp24.pack(rng.randint(0, 1), rng.randint(0x8000, 0xFFFF), rng.randint(40, 90))
        q = Fraction(fp24.to_float(x)) / Fraction(fp24.to_float(y))
        assert fp24.fdiv(x, y) == _exact_round(q), (x.hex(), y.hex())
    one = fp24.from_float(1.0)
    assert fp24.fdiv(fp24.ZERO, one) == fp24.ZERO
    assert fp24.to_float(fp24.fdiv(fp24.from_float(-3.0), fp24.ZERO)) == -0xFFFF * 2.0 ** 47


@pytest.mark.parametrize("variant", list(Variant))
def test_speed_free_model_gives_the_linear_model(variant):
    vehicle = load_vehicle("hypothetical-sub")
    hat = fr.hat_model(vehicle)
    for u in (1.689, 5.07, 25.35, 30.402):
        g_hat, b_hat = (np.array(m) for m in fr.hat_matrices(hat, u, variant))
        t = np.diag([1.0, u, 1.0, u])
        g, b = linear_model(vehicle, u, variant)
        assert np.allclose(u * t @ g_hat @ np.linalg.inv(t), g, rtol=1e-12, atol=1e-15)
        assert np.allclose(u * t @ b_hat, b, rtol=1e-12, atol=1e-15)


def random_inputs(rng: random.Random):
    """Clamped inputs as the gain computer sees them: speed counts 1000..18000 (1-18 kn), c 8..12 in
    counts, w1, w2 of the schedule."""
    return (rng.randint(1000, 18000), rng.randint(8192, 12288), rng.randint(8192, 12288),
            rng.choice(THESIS_SCHEDULE.w1), rng.choice(THESIS_SCHEDULE.w2))


def run_model(program, memory, inputs) -> list[float]:
    for k, v in enumerate(inputs):
        memory[program.inputs + 3 * k:program.inputs + 3 * k + 3] = fp24.from_float(v)
    fr.run_program(program, memory)
    return fr.to_float_list(memory, [program.post + 3 * k for k in range(8)])


@pytest.mark.parametrize("variant", list(Variant))
def test_fp24_newton_kleinman_meets_the_float64_design(variant):
    """From reset (the cold start) and then warm from each previous solution, at seeded random points."""
    program = program_for(variant)
    rng = random.Random(11)
    memory = fr.fresh_memory(program)
    for _ in range(4):
        inputs = random_inputs(rng)
        got = run_model(program, memory, inputs)
        want = reference_gains(variant, *inputs)
        # the order error at the worst corner of the input box, against the order that corner gives
        error, order = fr.order_error_bound(got, want), fr.order_error_bound(want, [0.0] * 8)
        assert max(e / o for e, o in zip(error, order)) < 3e-4, (inputs, error, order)
