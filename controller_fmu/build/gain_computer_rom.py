"""Build the gain computer's ROM: gain_computer.asm + fp24.asm + the generated program and cell image.

The program (design/fp24_riccati.py) is generated from the bundled vehicle file for one gain variant; the
ROM scales are the control ROM's (build/roms.py), so the posted gains are the words the control CPU
multiplies by. `reference_gains` is the float64 design the computed gains are measured against.
"""

from __future__ import annotations

import functools

import numpy as np

from controller_fmu import channels as ch
from controller_fmu.build.roms import STATE_LSB, VEHICLE
from controller_fmu.design import fp24_riccati as fr
from controller_fmu.design.linear_model import linear_model
from controller_fmu.design.riccati import steady_gains
from controller_fmu.gain_table import Variant
from fmu_common.units import FT
from plant_fmu.vehicle import load_vehicle

ROM_SCALES = tuple(lsb / (ch.WEIGHT_LSB * ch.DAC_LSB) for lsb in STATE_LSB)
SPEED_LSB_FTPS = ch.SPEED_LSB / FT


@functools.lru_cache(maxsize=None)
def program_for(variant: Variant | str) -> fr.GainProgram:
    """The gain computer's program for the bundled vehicle and `variant`."""
    variant = Variant.parse(variant)
    hat = fr.hat_model(load_vehicle(VEHICLE))
    k_start = fr.initial_k_hat(hat, variant, *fr.RESET_POINT)
    return fr.build_program(hat, variant, ROM_SCALES, SPEED_LSB_FTPS, k_start)


def reference_gains(variant: Variant | str, speed_counts: int, c1_counts: int, c2_counts: int,
                    w1: float, w2: float) -> np.ndarray:
    """The 8 gains the gain computer should post, in float64: the repo's Riccati solution at the clamped
    inputs, F = -K B in the measured-rate form, times the control ROM's scales; G(1,1)..G(4,1), G(1,2)..."""
    variant = Variant.parse(variant)
    u = speed_counts * SPEED_LSB_FTPS
    g, b = linear_model(load_vehicle(VEHICLE), u, variant)
    f = steady_gains(g, b, w1, w2, c1_counts * ch.WEIGHT_LSB, c2_counts * ch.WEIGHT_LSB).copy()
    if variant is Variant.FULL:
        f[2] += u * f[1]
    return (f * np.array(ROM_SCALES)[:, None]).T.reshape(-1)
