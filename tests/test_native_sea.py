"""The sea in the native plant (plant_fmu/native/seaway.c) against the Python plant's (plant_fmu/seaway.py,
wave_forces.py): the same derivatives bit for bit at random states, times and seas; the closed loop through
our master bit-identical in sea state 4, head and beam, over the 400 s depth change; FMU state roll-back and
fmi2Reset in a sea; the refusals, with the Python's sentences; valgrind on the core in a sea."""

from __future__ import annotations

import dataclasses
import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from _fmi_slave import LoggingSlave
from fmu_common.errors import InputError
from fmu_common.units import FT
from orchestrator.fmu_instance import FmuInstance
from orchestrator.master import run
from orchestrator.scenario import load_scenario
from plant_fmu.dynamics import PlantModel, derivatives
from plant_fmu.seaway import Seaway, sea_spec
from plant_fmu.build import native_plant
from plant_fmu.build.native_library import NativeLibrary, NativePlantError
from plant_fmu.variables import PLANT_VARIABLES
from plant_fmu.vehicle import load_vehicle
from plant_fmu.wave_forces import SeaForces
from test_native_plant import user_vehicles

ROOT = Path(__file__).resolve().parents[1]
SEAS = [  # sea_state, significant_wave_height, peak_period, wave_direction, wave_seed, spectrum
    (4, 0.0, 0.0, 0.0, 1, "pierson-moskowitz"),
    (6, 0.0, 0.0, 1.3, 77, "jonswap"),
    (2, 0.0, 0.0, -2.5, 5, "pierson-moskowitz"),
    (0, 2.5, 5.0, 0.7, 2147483647, "jonswap"),   # short waves: large k, the ratios far below 1
]


@pytest.fixture(scope="module")
def vehicle_files(tmp_path_factory):
    return user_vehicles(tmp_path_factory.mktemp("vehicles"))


@pytest.fixture(scope="module")
def lib(tmp_path_factory, vehicle_files) -> NativeLibrary:
    try:
        return NativeLibrary(native_plant.build(tmp_path_factory.mktemp("sea_core"), tuple(vehicle_files)))
    except native_plant.NativeBuildError as exc:
        pytest.skip(f"native core not buildable here: {exc}")


def python_sea_model(vehicle, sea):
    code, hs, tp, direction, seed, spectrum = sea
    spec = sea_spec(code, hs, tp, direction, seed, spectrum)
    return PlantModel.from_vehicle(vehicle, Seaway.from_spec(spec, vehicle.g))


def _random_point(rng, depths_m):
    """(state, inputs, t) near 7.7 m/s: small velocities and angles, any horizontal position, the depth uniform
    over depths_m (m), pitch of either sign, any heading; planes and rudder small, the ordered speed 7.7 m/s."""
    state = [7.7 + rng.normal(0, 0.3), *rng.normal(0, 0.1, 2), *rng.normal(0, 0.01, 3),
             *rng.uniform(-3000, 3000, 2), rng.uniform(*depths_m), rng.normal(0, 0.05),
             rng.normal(0, 0.3), rng.uniform(-4, 4)]
    return state, (*rng.normal(0, 0.1, 3), 7.7), float(rng.uniform(0, 2000))


def native_sea_plant(lib, name, sea):
    code, hs, tp, direction, seed, spectrum = sea
    return lib.create(name, sea_state=code, significant_wave_height=hs, peak_period=tp, wave_direction=direction,
                      wave_seed=seed, spectrum=spectrum)


@pytest.mark.parametrize("sea", SEAS)
@pytest.mark.parametrize("name", ["hypothetical-sub", "healey-lienard-sdv", "every-term"])
def test_the_sea_derivatives_are_the_pythons_bit_for_bit(lib, vehicle_files, name, sea):
    vehicle = load_vehicle({p.stem: p for p in vehicle_files}.get(name, name))
    model, plant = python_sea_model(vehicle, sea), native_sea_plant(lib, name, sea)
    rng = np.random.default_rng(abs(hash((name, sea))) % 2 ** 32)
    length = vehicle.length
    for _ in range(150):
        # depths from broaching (bow or stern above the surface) to deep; pitch of either sign, any heading
        state, inputs, t = _random_point(rng, (-0.1 * length, 2 * length))
        python = derivatives(t, state, inputs, model)
        assert plant.derivatives(state, inputs, t) == python
        assert python != model.rhs(state, inputs)   # the sea is really there


@pytest.mark.parametrize("cutoff", [1e-6, 1e-2])
@pytest.mark.parametrize("sea", SEAS[:2] + SEAS[3:])
@pytest.mark.parametrize("name", ["hypothetical-sub", "healey-lienard-sdv"])
def test_with_sea_cutoff_the_derivatives_are_the_pythons_bit_for_bit(lib, name, sea, cutoff):
    """The approximation decided and evaluated alike: deep states (components dropped) and shallow ones (the
    hull may emerge: every component)."""
    vehicle = load_vehicle(name)
    code, hs, tp, direction, seed, spectrum = sea
    seaway = Seaway.from_spec(sea_spec(code, hs, tp, direction, seed, spectrum), vehicle.g, cutoff=cutoff)
    model, exact = PlantModel.from_vehicle(vehicle, seaway), python_sea_model(vehicle, sea)
    plant = lib.create(name, sea_state=code, significant_wave_height=hs, peak_period=tp, wave_direction=direction,
                       wave_seed=seed, spectrum=spectrum, sea_cutoff=cutoff)
    rng = np.random.default_rng(abs(hash((name, sea, cutoff))) % 2 ** 32)
    dropped = 0
    for _ in range(100):
        state, inputs, t = _random_point(rng, (-0.1 * vehicle.length, 8 * vehicle.length))
        python = derivatives(t, state, inputs, model)
        assert plant.derivatives(state, inputs, t) == python
        dropped += python != derivatives(t, state, inputs, exact)
    assert dropped > 0   # the cutoff did leave components out


def test_a_sea_cutoff_beyond_its_bound_is_refused_naming_it(lib):
    with pytest.raises(NativePlantError, match="sea_cutoff"):
        lib.create("hypothetical-sub", sea_state=4, sea_cutoff=0.5)


def test_calm_derivatives_are_untouched_by_the_sea_code(lib):
    plant = lib.create("hypothetical-sub")
    state, inputs = [7.7, 0.1, 0.05, 0.0, 0.01, 0.0, 10.0, 5.0, 30.0, 0.0, 0.02, 0.3], (0.05, 0.0, 0.0, 7.7)
    assert plant.derivatives(state, inputs, 123.0) == plant.derivatives(state, inputs)


def test_the_sea_wants_cross_flow_stations_as_the_python_says(lib, vehicle_files):
    bare = load_vehicle(next(p for p in vehicle_files if p.stem == "no-cross-flow"))
    with pytest.raises(InputError) as python:
        SeaForces(bare, Seaway.from_spec(sea_spec(4, 0.0, 0.0, 0.0, 1), bare.g))
    with pytest.raises(NativePlantError) as native:
        lib.create("no-cross-flow", sea_state=4)
    # the vehicle's name in the file is the SDV's; the native plant names it as it is selected
    assert str(native.value) == str(python.value).replace(repr(bare.name), "'no-cross-flow'")


# --- the FMU --------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("direction", [0.0, math.pi / 2], ids=["head", "beam"])
def test_the_closed_loop_in_sea_state_4_is_bit_identical_with_either_plant(plant_fmu, native_plant_fmu, native_fmu,
                                                                          direction):
    s = load_scenario("thesis-depth-60ft")
    s = dataclasses.replace(s, plant_parameters={"sea_state": 4, "wave_direction": direction})
    python = run(s, plant_fmu, native_fmu)
    native = run(s, native_plant_fmu, native_fmu)
    assert python.time[-1] == 400.0
    for name in python.signals:
        assert np.array_equal(python[name], native[name]), name
    # a real sea: the elevation has the sea state's H_1/3 = 1.88 m roughly, and the boat feels it
    assert 1.0 < 4 * python["plant.wave_elevation"].std() < 3.0
    calm = run(load_scenario("thesis-depth-60ft"), native_plant_fmu, native_fmu)
    assert np.max(np.abs(python["plant.pitch"] - calm["plant.pitch"])) > 1e-4


def test_the_closed_loop_with_sea_cutoff_is_bit_identical_with_either_plant_and_close_to_the_exact(
        plant_fmu, native_plant_fmu, native_fmu):
    s = load_scenario("thesis-depth-60ft")
    sea = dataclasses.replace(s, plant_parameters={"sea_state": 4})
    cut = dataclasses.replace(s, plant_parameters={"sea_state": 4, "sea_cutoff": 1e-4})
    python, native = run(cut, plant_fmu, native_fmu), run(cut, native_plant_fmu, native_fmu)
    for name in python.signals:
        assert np.array_equal(python[name], native[name]), name
    exact = run(sea, native_plant_fmu, native_fmu)
    depth = np.max(np.abs(native["plant.depth"] - exact["plant.depth"]))
    assert 0.0 < depth < 1e-3 * FT   # changed, by less than a millimetre (docs/plant.md: the measured errors)


@pytest.mark.parametrize("build", ["plant_fmu", "native_plant_fmu"])
def test_state_roll_back_and_reset_in_a_sea_replay_the_waves(build, request):
    """Both builds: a restored FMU state restores the waves' time, and a reset starts the same sea again."""
    names = ("depth", "pitch", "w", "q", "v", "heading", "wave_elevation")
    parameters = {"sea_state": 5, "wave_direction": 1.0, "initial_depth": 60 * FT}
    with FmuInstance(request.getfixturevalue(build)) as plant:
        plant.initialize(parameters=parameters)
        start = [plant.get(n) for n in names]
        plant.do_step(0.0, 5.0)
        saved = plant.get_state()
        at_save = plant.get("wave_elevation")
        plant.do_step(5.0, 5.0)
        first = [plant.get(n) for n in names]
        plant.set_state(saved)
        assert plant.get("wave_elevation") == at_save   # the elevation of t = 5 s, not of t = 10 s
        plant.do_step(5.0, 5.0)
        assert [plant.get(n) for n in names] == first
        plant.free_state(saved)
        plant.reset()
        plant.initialize(parameters=parameters)
        assert [plant.get(n) for n in names] == start
        plant.do_step(0.0, 5.0)
        assert plant.get("wave_elevation") == at_save
    assert first[-1] != at_save


class Slave(LoggingSlave):
    table = PLANT_VARIABLES


def python_refusal(**sea) -> str:
    args = dict(sea_state=0, significant_wave_height=0.0, peak_period=0.0, wave_direction=0.0, seed=1)
    args.update(sea)
    with pytest.raises(InputError) as exc:
        sea_spec(**args)
    return str(exc.value)


@pytest.mark.parametrize("parameters", [
    {"sea_state": 1}, {"sea_state": 4, "spectrum": "bretschneider"}, {"significant_wave_height": 2.0},
    {"significant_wave_height": 2.0, "peak_period": 9.0, "spectrum": "Jonswap"},
])
def test_a_sea_the_table_cannot_make_is_fmi2error_with_the_pythons_sentence(native_plant_fmu, parameters):
    said = python_refusal(**parameters)
    s = Slave(native_plant_fmu)
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.set(**parameters)
    with pytest.raises(FMICallException):   # fmi2Error
        s.fmu.exitInitializationMode()
    assert any(m.endswith(said) and "fmi2ExitInitializationMode" in m for m in s.messages), (said, s.messages)
    s.free()


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")
def test_valgrind_finds_nothing_in_the_core_in_a_sea(tmp_path):
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    sources = [p for p in native_plant.c_sources(tmp_path / "core") if p.suffix == ".c"]
    exe = tmp_path / "native_sea_host"
    subprocess.run([cc, "-std=c99", "-O1", "-g", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off", "-DPLANT_API=",
                    f"-I{native_plant.NATIVE_DIR}", f"-I{tmp_path / 'core'}", str(ROOT / "tests" / "native_sea_host.c"),
                    *map(str, sources), "-o", str(exe), "-lm"], check=True, capture_output=True, text=True)
    done = subprocess.run(["valgrind", "--error-exitcode=1", "--leak-check=full", "--errors-for-leak-kinds=all",
                           str(exe)], env={}, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in done.stderr and "All heap blocks were freed" in done.stderr
    depth, elevation = (float(x) for x in done.stdout.split())
    assert math.isfinite(depth) and elevation != 0.0
