"""The plant's depth and pitch sensors: the measured outputs the controller reads (docs/plant.md "Sensors").

    measured = true + bias + std * z,   z standard normal

Each channel has its own stream of SplitMix64 (plant_fmu.splitmix), keyed by (noise_seed, channel), and
the draw of an output instant is the one numbered by the doSteps completed since initialisation (0 at
initialisation): a pure function of (seed, channel, index), so an FMU-state roll-back or a reset replays
the same noise, and the native build (plant_fmu/native/sensors.c) draws the same numbers. With std = 0 and
bias = 0 (the default) the measured value is the true one itself, no draw made.
"""

from __future__ import annotations

from dataclasses import dataclass

from plant_fmu.splitmix import standard_normal_at, word_at

CHANNELS = ("depth", "pitch")   # the channel numbers 0, 1: part of the definition of the noise


@dataclass(frozen=True)
class Sensor:
    """One channel: standard deviation and bias in the channel's unit (m, rad), and its stream key."""

    std: float
    bias: float
    key: int

    @classmethod
    def of(cls, channel: str, std: float, bias: float, seed: int) -> "Sensor":
        return cls(std, bias, channel_key(seed, channel))

    def measure(self, true: float, index: int) -> float:
        """The measured value at output instant `index` of a true value."""
        if self.std == 0.0 and self.bias == 0.0:
            return true
        return true + (self.bias + self.std * standard_normal_at(self.key, index))


def channel_key(seed: int, channel: str) -> int:
    """The stream of a channel: output number `channel` of SplitMix64 seeded with the seed, so that
    neighbouring seeds and the two channels start at unrelated places of the generator's cycle."""
    return word_at(seed, CHANNELS.index(channel))
