"""A scenario in SI: its commands, its changes, the sea and sensors it asks for, the options it sets."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from controller_fmu.channels import RateEstimator
from fmu_common import thesis
from fmu_common.units import DEG, FT, FT_LBF, LBF
from plant_fmu.variables import MAX_EXCESS_MOMENT, MAX_EXCESS_WEIGHT

# command name -> (TOML key, factor to SI, kind)
COMMANDS: dict[str, tuple[str, float, type]] = {
    "command_speed": ("command_speed_ftps", FT, float),
    "ordered_depth": ("ordered_depth_ft", FT, float),
    "ordered_pitch": ("ordered_pitch_deg", DEG, float),
    "rudder": ("rudder_deg", DEG, float),
    "c1": ("c1", 1.0, float),
    "c2": ("c2", 1.0, float),
    "iw1": ("iw1", 1, int),
    "iw2": ("iw2", 1, int),
    "ordered_heading": ("ordered_heading_deg", DEG, float),
}
# the [scenario] switches of the heading autopilot and the trim loop: commands at t = 0 (Scenario.initial),
# whose default map connections depend on them (orchestrator.connections.SWITCHED_OUTPUTS)
SWITCHES = ("heading_autopilot", "trim_control")


# sea_heading names -> where the waves come FROM, off the bow, clockwise (deg): relative to the boat's
# initial heading, so a head sea stays a head sea whatever the scenario's [plant] initial_heading
SEA_HEADINGS = {"head": 0.0, "bow": 45.0, "beam": 90.0, "quartering": 135.0, "following": 180.0}
DEFAULT_WAVE_SEED = 1    # the plant's own default (plant_fmu/variables.py wave_seed)
DEFAULT_SETTLING_ALLOWANCE = 150.0   # s: the 60 ft depth change settles in 116 s (docs/orchestrator.md)


@dataclass(frozen=True)
class SensorNoise:
    """White noise (standard deviations) and constant biases on the plant's measured depth and pitch (SI)."""

    depth: float = 0.0        # m
    pitch: float = 0.0        # rad
    depth_bias: float = 0.0   # m
    pitch_bias: float = 0.0   # rad
    seed: int = 1


# sensor_noise = true: our choice, not a measured sensor. Depth 0.1 ft (1.2 in, about one LSB of the
# thesis's 1-inch depth A/D): the accuracy class of a quartz pressure depth gauge, 0.01 % of a 1000 ft
# range. Pitch 0.05 deg: the accuracy class of a ship's gyro / inertial attitude reference. No biases: a
# bias is a calibration error a scenario states on purpose.
DEFAULT_SENSOR_NOISE = SensorNoise(depth=0.1 * FT, pitch=0.05 * DEG)
# the scenario options a run delivers only when the scenario uses them -> the scenario file's key that sets
# them (orchestrator.connections.OPTIONAL_OPTIONS routes them; an error names the key)
OPTION_KEYS = {"sea_state": "[scenario] sea_state", "wave_seed": "[scenario] wave_seed",
               "wave_direction": "[scenario] sea_heading", "depth_noise": "[scenario] sensor_noise",
               "pitch_noise": "[scenario] sensor_noise", "depth_bias": "[scenario] sensor_noise",
               "pitch_bias": "[scenario] sensor_noise", "noise_seed": "[scenario] sensor_noise",
               "rate_estimator": "[scenario] rate_estimator", "initial_heading": "[initial] heading_deg",
               "initial_excess_weight": "[initial] excess_weight_lb",
               "initial_excess_moment": "[initial] excess_moment_ftlb"}
# [initial] keys of the out-of-trim condition -> (Scenario field, factor to SI, SI unit, largest magnitude in
# SI: the plant's bound, plant_fmu/variables.py)
OUT_OF_TRIM_KEYS = {"excess_weight_lb": ("initial_excess_weight", LBF, "N", MAX_EXCESS_WEIGHT),
                    "excess_moment_ftlb": ("initial_excess_moment", FT_LBF, "N m", MAX_EXCESS_MOMENT)}


@dataclass(frozen=True)
class Change:
    """New command values (SI) from `time` (s) on; absent commands keep their value."""

    time: float
    values: dict[str, float | int]


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    duration: float            # s
    sample_period: float       # s
    initial_depth: float       # m
    initial_speed: float       # m/s
    initial: dict[str, float | int]  # command values at t = 0 (SI)
    changes: tuple[Change, ...]
    error_limiter: bool = True
    plane_limits: bool = True
    plant_parameters: dict = field(default_factory=dict)
    controller_parameters: dict = field(default_factory=dict)
    source: str = ""
    thesis_figure: int | None = None   # the thesis's figures k.1-k.5 show this run (plots say k.n)
    sea_state: int = 0                  # 0 calm, 2-8 (plant_fmu.seaway.SEA_STATES)
    wave_seed: int = DEFAULT_WAVE_SEED
    sea_heading: float = 0.0            # rad: waves come from this far off the bow, clockwise (0 head)
    sensor_noise: SensorNoise | None = None
    rate_estimator: str = RateEstimator.LSQ5.value
    settling_allowance: float = DEFAULT_SETTLING_ALLOWANCE   # s after the last order: the summary's window
    initial_heading: float | None = None   # rad ([initial] heading_deg); None: the plant's own start value
    initial_excess_weight: float = 0.0   # N, positive heavy ([initial] excess_weight_lb)
    initial_excess_moment: float = 0.0   # N m, positive bow heavy ([initial] excess_moment_ftlb)

    def options(self) -> dict[str, float | bool | int | str]:
        """The values a master sets as FMU parameters before initialisation (SI), by option name
        (orchestrator.connections.DEFAULT_OPTIONS says where each goes). The sea, the sensor noise, the
        rate estimator and the out-of-trim condition only when the scenario uses them (OPTION_KEYS): a run
        in calm water with exact sensors and a trimmed boat needs no FMU to have those parameters."""
        options = {"error_limiter": self.error_limiter, "plane_limits": self.plane_limits,
                   "initial_depth": self.initial_depth, "initial_speed": self.initial_speed,
                   "sample_period": self.sample_period}
        if self.initial_heading is not None:
            options["initial_heading"] = self.initial_heading
        if self.sea_state:
            heading = self.plant_parameters.get("initial_heading", self.initial_heading or 0.0)
            heading = heading if isinstance(heading, (int, float)) else 0.0   # check_parameters refuses it
            options.update(sea_state=self.sea_state, wave_seed=self.wave_seed,
                           wave_direction=(heading + self.sea_heading) % (2 * math.pi))
        if self.sensor_noise is not None:
            n = self.sensor_noise
            options.update(depth_noise=n.depth, pitch_noise=n.pitch, depth_bias=n.depth_bias,
                           pitch_bias=n.pitch_bias, noise_seed=n.seed)
        if self.rate_estimator != RateEstimator.LSQ5.value:
            options["rate_estimator"] = self.rate_estimator
        if self.initial_excess_weight:
            options["initial_excess_weight"] = self.initial_excess_weight
        if self.initial_excess_moment:
            options["initial_excess_moment"] = self.initial_excess_moment
        return options

    def switches(self) -> frozenset[str]:
        """The SWITCHES the scenario turns on."""
        return frozenset(k for k in SWITCHES if self.initial.get(k))

    def uses(self, key: str) -> bool:
        """Whether the command `key` ever has a value other than DEFAULT_INITIAL's (ordered_heading: other
        than the initial heading)."""
        default = (self.initial_heading or 0.0) if key == "ordered_heading" else DEFAULT_INITIAL.get(key)
        values = [self.initial.get(key, default)] + [c.values[key] for c in self.changes if key in c.values]
        return any(v != default for v in values)

    def measuring_window_start(self) -> float:
        """s: where the summary's RMS errors and plane activity start: the last depth or pitch order
        change (0 without one) plus the settling allowance."""
        last = max((c.time for c in self.changes if {"ordered_depth", "ordered_pitch"} & set(c.values)),
                   default=0.0)
        return last + self.settling_allowance

    def commands_at(self, t: float) -> dict[str, float | int]:
        """Every command's value at time t (s)."""
        values = dict(self.initial)
        for change in self.changes:
            if change.time <= t + 1e-9:
                values.update(change.values)
        return values


DEFAULT_INITIAL = {
    "command_speed": thesis.TRIM_SPEED, "ordered_depth": thesis.TRIM_DEPTH, "ordered_pitch": 0.0, "rudder": 0.0,
    "c1": thesis.NOMINAL_CONTROL_WEIGHT, "c2": thesis.NOMINAL_CONTROL_WEIGHT,
    "iw1": thesis.NOMINAL_WEIGHT_SELECTOR, "iw2": thesis.NOMINAL_WEIGHT_SELECTOR,
    "ordered_heading": 0.0, "heading_autopilot": False, "trim_control": False,
}


def trim_scenario(sample_period: float = thesis.SAMPLE_PERIOD, duration: float = 300.0) -> Scenario:
    """The default system as it stands: trimmed (fmu_common.thesis), the thesis's default orders
    (DEFAULT_INITIAL), nothing changing. What system descriptions bind the unconnected inputs to."""
    return Scenario(name="trim", description=f"trimmed at {thesis.TRIM_DEPTH_FT:g} ft, "
                    f"{thesis.TRIM_SPEED_FTPS} ft/s, no order changes",
                    duration=duration, sample_period=sample_period, initial_depth=thesis.TRIM_DEPTH,
                    initial_speed=thesis.TRIM_SPEED, initial=dict(DEFAULT_INITIAL), changes=())
