"""The plant's depth and pitch sensors (plant_fmu/sensors.py, docs/plant.md "Sensors"): the noise's
statistics, its reproducibility from the seed and under FMU-state roll-back and reset, the C core's draws
equal to the Python's, both FMU builds equal in the closed loop, and zero noise giving the true values."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fmu_common.units import DEG, FT
from orchestrator.connections import Endpoint, default_map, resolve, resolve_signals
from orchestrator.fmu_instance import FmuInstance
from orchestrator.master import run
from orchestrator.scenario import load_scenario
from plant_fmu.sensors import CHANNELS, Sensor
from plant_fmu.build import native_plant
from plant_fmu.build.native_library import NativeLibrary

N = 40_000   # draws per statistic: the standard error of a mean is std / 200, of a std about std / 280


def draws(channel: str, std: float, bias: float, seed: int, n: int = N) -> np.ndarray:
    sensor = Sensor.of(channel, std, bias, seed)
    return np.array([sensor.measure(0.0, i) for i in range(n)])


@pytest.mark.parametrize("channel, std, bias", [("depth", 0.3, 0.5), ("pitch", 0.2 * DEG, -0.1 * DEG)])
def test_noise_has_the_bias_as_mean_and_the_standard_deviation_asked_for(channel, std, bias):
    x = draws(channel, std, bias, seed=11)
    assert abs(x.mean() - bias) < 4 * std / math.sqrt(N)
    assert x.std() == pytest.approx(std, rel=0.02)
    # Gaussian tails: P(|z| > 2) = 4.55 %, P(|z| > 3) = 0.27 %
    z = (x - bias) / std
    assert np.mean(np.abs(z) > 2) == pytest.approx(0.0455, abs=0.005)
    assert np.mean(np.abs(z) > 3) == pytest.approx(0.0027, abs=0.001)
    # white: no correlation from one instant to the next
    assert abs(np.corrcoef(z[:-1], z[1:])[0, 1]) < 4 / math.sqrt(N)


def test_channels_and_seeds_give_independent_streams():
    limit = 4 / math.sqrt(N)
    depth, pitch = draws("depth", 1.0, 0.0, 5), draws("pitch", 1.0, 0.0, 5)
    assert abs(np.corrcoef(depth, pitch)[0, 1]) < limit
    neighbour = draws("depth", 1.0, 0.0, 6)
    assert abs(np.corrcoef(depth, neighbour)[0, 1]) < limit
    # and no shifted copy of each other (SplitMix64 streams of neighbouring states are shifts)
    for lag in (1, 2, 3):
        assert abs(np.corrcoef(depth[lag:], neighbour[:-lag])[0, 1]) < limit
        assert abs(np.corrcoef(depth[lag:], pitch[:-lag])[0, 1]) < limit


def test_the_seed_reproduces_the_noise_and_another_seed_changes_it():
    a, b, c = draws("depth", 1.0, 0.0, 42, 100), draws("depth", 1.0, 0.0, 42, 100), draws("depth", 1.0, 0.0, 43, 100)
    assert np.array_equal(a, b)
    assert not np.any(a == c)


def test_zero_noise_is_the_true_value_itself():
    for true in (30.48, -0.0, 1e-300, 123.456789):
        for channel in CHANNELS:
            assert math.copysign(1, Sensor.of(channel, 0.0, 0.0, 1).measure(true, 7)) == math.copysign(1, true)
            assert Sensor.of(channel, 0.0, 0.0, 1).measure(true, 7) == true


@pytest.fixture(scope="module")
def lib(tmp_path_factory) -> NativeLibrary:
    try:
        return NativeLibrary(native_plant.build(tmp_path_factory.mktemp("sensor_core")))
    except native_plant.NativeBuildError as exc:
        pytest.skip(f"native core not buildable here: {exc}")


def test_the_c_core_draws_the_python_noise_bit_for_bit(lib):
    rng = np.random.default_rng(3)
    for _ in range(3000):
        seed = int(rng.integers(0, 2 ** 31 - 1))
        channel = int(rng.integers(0, 2))
        index = int(rng.integers(0, 10 ** 7))
        true, std, bias = float(rng.normal(30, 10)), float(rng.uniform(0, 2)), float(rng.normal(0, 1))
        python = Sensor.of(CHANNELS[channel], std, bias, seed).measure(true, index)
        assert lib.sensor_measure(true, std, bias, seed, channel, index) == python
    assert lib.sensor_measure(-0.0, 0.0, 0.0, 1, 0, 3) == 0.0
    assert math.copysign(1, lib.sensor_measure(-0.0, 0.0, 0.0, 1, 0, 3)) == -1.0


NOISE = {"depth_noise": 0.05, "pitch_noise": 0.02 * DEG, "depth_bias": 0.1, "pitch_bias": -0.01 * DEG,
         "noise_seed": 9}


def noisy(scenario_name: str = "thesis-depth-60ft"):
    s = load_scenario(scenario_name)
    return dataclasses.replace(s, plant_parameters={**s.plant_parameters, **NOISE})


def test_default_map_feeds_the_controller_from_the_sensors_but_reports_the_true_values(plant_fmu, native_fmu):
    from fmpy import read_model_description
    variables = {role: {v.name: v for v in read_model_description(str(f)).modelVariables}
                 for role, f in (("plant", plant_fmu), ("controller", native_fmu))}
    cmap = default_map()
    connections = resolve(cmap, variables)
    fed = {to: frm for frm, to in connections}
    assert fed[Endpoint("controller", "depth")] == Endpoint("plant", "measured_depth")
    assert fed[Endpoint("controller", "pitch")] == Endpoint("plant", "measured_pitch")
    assert fed[Endpoint("controller", "speed")] == Endpoint("plant", "speed")
    roles = resolve_signals(cmap, variables, connections)
    assert roles["depth"] == Endpoint("plant", "depth") and roles["pitch"] == Endpoint("plant", "pitch")


def test_both_builds_give_the_same_noisy_closed_loop_and_the_noise_reaches_the_controller(
        plant_fmu, native_plant_fmu, native_fmu):
    s = noisy()
    python = run(s, plant_fmu, native_fmu)
    native = run(s, native_plant_fmu, native_fmu)
    assert python.signals.keys() == native.signals.keys()
    for name in python.signals:
        assert np.array_equal(python[name], native[name]), name
    error = python["plant.measured_depth"] - python["plant.depth"]
    assert abs(error.mean() - NOISE["depth_bias"]) < 4 * NOISE["depth_noise"] / math.sqrt(len(error))
    assert error.std() == pytest.approx(NOISE["depth_noise"], rel=0.1)    # 801 instants: 2.5 % standard error
    pitch_error = python["plant.measured_pitch"] - python["plant.pitch"]
    assert pitch_error.std() == pytest.approx(NOISE["pitch_noise"], rel=0.1)
    # the controller sees it: its depth word (1 LSB = 1 inch) differs from the noise-free run's
    calm = run(load_scenario("thesis-depth-60ft"), native_plant_fmu, native_fmu)
    assert np.mean(python["controller.adc_depth"] != calm["controller.adc_depth"]) > 0.5
    # and the report's depth and pitch are the true ones
    assert python.roles["depth"] == "plant.depth" and python.roles["pitch"] == "plant.pitch"


@pytest.mark.parametrize("build", ["pythonfmu", "native"])
def test_zero_noise_gives_the_true_depth_and_pitch_in_the_closed_loop(build, plant_fmu, native_plant_fmu,
                                                                      native_fmu):
    result = run(load_scenario("thesis-depth-60ft"), plant_fmu if build == "pythonfmu" else native_plant_fmu,
                 native_fmu)
    assert np.array_equal(result["plant.measured_depth"], result["plant.depth"])
    assert np.array_equal(result["plant.measured_pitch"], result["plant.pitch"])


@pytest.mark.parametrize("build", ["pythonfmu", "native"])
def test_roll_back_and_reset_replay_the_same_noise(build, plant_fmu, native_plant_fmu):
    fmu = plant_fmu if build == "pythonfmu" else native_plant_fmu
    names = ("measured_depth", "measured_pitch")

    def steps(plant, t0, n):
        out = []
        for k in range(n):
            plant.do_step(t0 + k * 0.5, 0.5)
            out.append(tuple(plant.get(name) - plant.get(true) for name, true in zip(names, ("depth", "pitch"))))
        return out

    with FmuInstance(fmu) as plant:
        plant.initialize(parameters={**NOISE, "initial_depth": 100 * FT})
        at_start = [plant.get(n) - 100 * FT for n in names[:1]]
        first = steps(plant, 0.0, 4)
        saved = plant.get_state()
        after = steps(plant, 2.0, 4)
        plant.set_state(saved)
        assert steps(plant, 2.0, 4) == after
        plant.free_state(saved)
        plant.reset()
        plant.initialize(parameters={**NOISE, "initial_depth": 100 * FT})
        assert [plant.get(n) - 100 * FT for n in names[:1]] == at_start
        assert steps(plant, 0.0, 4) == first
    assert len(set(first + after)) == 8   # every instant its own draw


def test_an_outside_master_gets_the_same_noise_from_the_osp_system_structure(native_plant_fmu, native_fmu):
    """The noise lives in the plant FMU, so libcosim (from the OSP file our system description writes, which
    follows the default map) runs the noisy loop as our Jacobi master does."""
    pytest.importorskip("libcosimpy")
    from orchestrator.libcosim_runner import run_libcosim
    from orchestrator.master import Ordering
    s = dataclasses.replace(noisy(), duration=100.0)
    ours = run(s, native_plant_fmu, native_fmu, ordering=Ordering.JACOBI)
    names = ["depth", "measured_depth", "pitch", "measured_pitch", "stern_plane"]
    t, theirs, _ = run_libcosim(s, native_plant_fmu, native_fmu, {"plant": names})
    assert np.array_equal(t, ours.time)
    for name in names:   # libcosim's observer has no values before the first step
        assert np.array_equal(theirs[f"plant.{name}"][1:], ours[f"plant.{name}"][1:]), name
    assert not np.array_equal(ours["plant.measured_depth"], ours["plant.depth"])
