"""SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014): the
plant's one random-number generator, written out in a few lines so the native build (plant_fmu/native/
splitmix.h) draws the same numbers.

The n-th output (n = 0, 1, ...) of the generator seeded with `state` is mix(state + (n + 1) * GAMMA) mod
2^64, so any output can be drawn on its own (`uniform_at`): the sensor noise uses that to make each draw a
pure function of (seed, channel, instant).
"""

from __future__ import annotations

import math

MASK = (1 << 64) - 1
GAMMA = 0x9E3779B97F4A7C15     # the golden-ratio increment of the Weyl sequence
MIX1 = 0xBF58476D1CE4E5B9      # the output function's multipliers (Stafford's "Mix13")
MIX2 = 0x94D049BB133111EB
UNIT = 2.0 ** -53               # uniform doubles from the top 53 bits


def mix(z: int) -> int:
    """SplitMix64's output function of a 64-bit word."""
    z = ((z ^ (z >> 30)) * MIX1) & MASK
    z = ((z ^ (z >> 27)) * MIX2) & MASK
    return z ^ (z >> 31)


def word_at(state: int, n: int) -> int:
    """The n-th 64-bit output of SplitMix64 seeded with `state`."""
    return mix((state + (n + 1) * GAMMA) & MASK)


def uniform_at(state: int, n: int) -> float:
    """The n-th output as a double uniform on [0, 1)."""
    return (word_at(state, n) >> 11) * UNIT


def splitmix64(seed: int):
    """Uniform doubles on [0, 1), one after the other: uniform_at(seed, 0), uniform_at(seed, 1), ..."""
    n = 0
    while True:
        yield uniform_at(seed & MASK, n)
        n += 1


def standard_normal_at(state: int, n: int) -> float:
    """A standard normal number, the n-th of the stream `state`: Box-Muller (Box & Muller 1958) from the
    outputs 2n and 2n + 1, sqrt(-2 ln(1 - u1)) cos(2 pi u2); 1 - u1 lies in (0, 1], so the log is finite
    (|z| <= 8.6). math.log and math.cos are the C library's log and cos, which the native build calls."""
    u1 = uniform_at(state, 2 * n)
    u2 = uniform_at(state, 2 * n + 1)
    return math.sqrt(-2.0 * math.log(1.0 - u1)) * math.cos(math.tau * u2)
