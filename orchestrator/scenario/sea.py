"""The [scenario] keys of the sea, the sensors and the rate estimator, checked (a sweep varies them too)."""

from __future__ import annotations

from dataclasses import replace

from controller_fmu.channels import RateEstimator
from fmu_common.units import DEG, FT
from orchestrator.scenario.checks import ScenarioError, _number
from orchestrator.scenario.model import DEFAULT_SENSOR_NOISE, SEA_HEADINGS, Scenario, SensorNoise
from plant_fmu.seaway import SEA_STATES

# sensor_noise table key -> (SensorNoise field, factor to SI)
_NOISE_KEYS = {"depth_ft": ("depth", FT), "pitch_deg": ("pitch", DEG), "depth_bias_ft": ("depth_bias", FT),
               "pitch_bias_deg": ("pitch_bias", DEG), "seed": ("seed", 1)}


def _sea_heading(where: str, value) -> float:
    """rad from a sea_heading name or a number of degrees off the bow (where the waves come from)."""
    if isinstance(value, str) and value in SEA_HEADINGS:
        return SEA_HEADINGS[value] * DEG
    if isinstance(value, (int, float)) and not isinstance(value, bool) and -360.0 <= value <= 360.0:
        return float(value) * DEG
    raise ScenarioError(f"{where} sea_heading = {value!r}: give one of {', '.join(map(repr, SEA_HEADINGS))} "
                        f"or the degrees off the bow, clockwise, the waves come from (-360 to 360)")


def _sensor_noise(where: str, value) -> SensorNoise | None:
    key = f"{where} sensor_noise"
    if isinstance(value, bool):
        return DEFAULT_SENSOR_NOISE if value else None
    if not isinstance(value, dict):
        raise ScenarioError(f"{key} = {value!r}: give true, false or a table with "
                            f"{', '.join(_NOISE_KEYS)}")
    fields = {}
    for name, raw in value.items():
        if name not in _NOISE_KEYS:
            raise ScenarioError(f"{key}: unknown key {name!r} (known: {', '.join(_NOISE_KEYS)})")
        target, factor = _NOISE_KEYS[name]
        if target == "seed":
            if isinstance(raw, bool) or not isinstance(raw, int) or not 0 <= raw <= 2**31 - 1:
                raise ScenarioError(f"{key}.seed = {raw!r}: must be an integer in 0..2147483647")
            fields[target] = raw
            continue
        number = _number(key, name, raw)
        if target in ("depth", "pitch") and number < 0:
            raise ScenarioError(f"{key}.{name} = {raw!r}: a standard deviation must not be negative")
        fields[target] = number * factor
    noise = SensorNoise(**fields)
    if not (noise.depth or noise.pitch or noise.depth_bias or noise.pitch_bias):
        raise ScenarioError(f"{key}: every level is 0; give depth_ft, pitch_deg, depth_bias_ft or "
                            f"pitch_bias_deg, or write sensor_noise = false")
    return noise


def _sea_and_sensors(where: str, head: dict) -> dict:
    """The Scenario fields of [scenario] sea_state, wave_seed, sea_heading, sensor_noise, rate_estimator,
    settling_allowance_s, checked."""
    out = {}
    if "sea_state" in head:
        code = _number(where, "sea_state", head["sea_state"], int)
        if code != 0 and code not in SEA_STATES:
            raise ScenarioError(f"{where} sea_state = {code}: use 0 (calm) or {min(SEA_STATES)}-"
                                f"{max(SEA_STATES)} (Bales 1983; code 1 has no period in the table: give "
                                f"[plant] significant_wave_height and peak_period)")
        out["sea_state"] = code
    for key in ("wave_seed", "sea_heading"):
        if key in head and not out.get("sea_state"):
            raise ScenarioError(f"{where} {key}: means nothing in calm water; give sea_state (2-8) too")
    if "wave_seed" in head:
        seed = _number(where, "wave_seed", head["wave_seed"], int)
        if not 0 <= seed <= 2**31 - 1:
            raise ScenarioError(f"{where} wave_seed = {seed}: must be in 0..2147483647")
        out["wave_seed"] = seed
    if "sea_heading" in head:
        out["sea_heading"] = _sea_heading(where, head["sea_heading"])
    if "sensor_noise" in head:
        out["sensor_noise"] = _sensor_noise(where, head["sensor_noise"])
    if "rate_estimator" in head:
        known = [e.value for e in RateEstimator]
        if head["rate_estimator"] not in known:
            raise ScenarioError(f"{where} rate_estimator = {head['rate_estimator']!r}: use one of "
                                f"{', '.join(map(repr, known))}")
        out["rate_estimator"] = head["rate_estimator"]
    if "settling_allowance_s" in head:
        allowance = _number(where, "settling_allowance_s", head["settling_allowance_s"])
        if allowance < 0:
            raise ScenarioError(f"{where} settling_allowance_s = {allowance}: must not be negative")
        out["settling_allowance"] = allowance
    return out


SEA_AND_SENSOR_KEYS = ("sea_state", "wave_seed", "sea_heading", "sensor_noise", "rate_estimator")


def with_sea_and_sensors(base: Scenario, fields: dict, where: str) -> Scenario:
    """`base` with [scenario]-style sea, sensor and estimator keys (SEA_AND_SENSOR_KEYS) replaced, checked
    as in a scenario file (a sweep varies them); the base's sea state stands unless `fields` gives one."""
    head = dict(fields)
    if "sea_state" not in head and base.sea_state:
        head["sea_state"] = base.sea_state
    return replace(base, **_sea_and_sensors(where, head))
