"""The native SubmarinePlant FMU (fmus/native/, plant_fmu/tools/native_fmu.py) against the pythonfmu one.

Same interface, bit-identical thesis runs through our master in every pairing (native/pythonfmu plant x
native/pythonfmu controller, both orderings), every bundled vehicle and a compiled-in user vehicle, the whole
plant in the FMU state, FMI errors naming the culprit, and a Python-free C master coupling the native pair
(under valgrind)."""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from controller_fmu.variables import CONTROLLER_VARIABLES
from _fmi_slave import LoggingSlave, value_references
from orchestrator.scenario import bundled_scenarios, load_scenario
from fmu_common.build.model_description import interface_differences
from plant_fmu.variables import PLANT_VARIABLES
from plant_fmu.vehicle import VEHICLE_DIR, bundled_vehicles

ROOT = Path(__file__).resolve().parent.parent
OUTPUTS = [v.name for v in PLANT_VARIABLES if v.causality.value == "output"]
VR, KIND = value_references(PLANT_VARIABLES)
# the bundled runs in calm water that change an order (the native plant refuses a sea so far; a run
# without a change holds trim: nothing to compare)
SCENARIOS = [name for name, path in bundled_scenarios().items()
             if load_scenario(path).sea_state == 0 and load_scenario(path).changes]


@pytest.fixture(scope="module")
def native_plant(native_plant_fmu) -> Path:
    """fmu_dir/native/SubmarinePlant.fmu (conftest: built once per session, skipped without a compiler)."""
    return native_plant_fmu


class Slave(LoggingSlave):
    table = PLANT_VARIABLES


def _status_error(call) -> Exception:
    with pytest.raises(Exception) as info:
        call()
    assert "status 3" in str(info.value), info.value
    return info.value


def _inputs(k: int) -> dict:
    """A plane-and-rudder manoeuvre with a speed change (deterministic, inside every bound)."""
    return {"stern_plane_order": 0.3 * math.sin(0.05 * k), "bow_plane_order": -0.2 * math.cos(0.07 * k),
            "rudder_order": 0.15 if (k // 40) % 2 else -0.1, "command_speed": 7.723632 + (1.5 if k > 60 else 0.0)}


def _trace(fmu: Path, steps: int, **parameters) -> list[tuple]:
    s = Slave(fmu)
    s.start(**parameters)
    rows = [s.outputs()]
    for k in range(steps):
        s.set(**_inputs(k))
        s.step(0.5 * k)
        rows.append(s.outputs())
    s.free()
    return rows


# --- interface ------------------------------------------------------------------------------------------

def test_native_plant_validates_and_declares_the_pythonfmu_interface(native_plant, fmu_dir):
    assert validate_fmu(str(native_plant)) == []
    with zipfile.ZipFile(native_plant) as z:
        names = set(z.namelist())
        native_xml = z.read("modelDescription.xml").decode()
    with zipfile.ZipFile(fmu_dir / "SubmarinePlant.fmu") as z:
        python_xml = z.read("modelDescription.xml").decode()
    assert interface_differences(python_xml, native_xml) == []
    md = read_model_description(str(native_plant))
    assert md.guid != read_model_description(str(fmu_dir / "SubmarinePlant.fmu")).guid
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert "binaries/linux64/SubmarinePlant.so" in names
    listed = {f for b in md.buildConfigurations for fs in b.sourceFileSets for f in fs.sourceFiles}
    assert listed == {"fmi2_glue.c", "fmi2_uri.c", "actuators.c", "format.c", "integrator.c", "plant.c", "seaway.c",
                      "sensors.c", "plant_model.c", "plant_fmu.c"}
    headers = {"fmi2_glue.h", "fmi2Functions.h", "plant.h", "model.h", "seaway.h", "splitmix.h", "format.h",
               "plant_generated.h", "plant_params.h", "plant_fmu_model.h"}
    assert {f"sources/{n}" for n in listed | headers} <= names


def test_the_binary_exports_only_the_fmi_functions(native_plant, tmp_path):
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("no nm")
    with zipfile.ZipFile(native_plant) as z:
        z.extract("binaries/linux64/SubmarinePlant.so", tmp_path)
    done = subprocess.run([nm, "-D", "--defined-only", str(tmp_path / "binaries/linux64/SubmarinePlant.so")],
                          capture_output=True, text=True, check=True)
    exported = {line.split()[-1] for line in done.stdout.splitlines() if " T " in line}
    assert exported and all(name.startswith("fmi2") for name in exported), exported


def test_the_sources_in_the_fmu_compile_elsewhere(native_plant, tmp_path):
    """<SourceFiles> is complete: a user with only the FMU builds a working binary from sources/."""
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    with zipfile.ZipFile(native_plant) as z:
        z.extractall(tmp_path / "fmu")
    src = tmp_path / "fmu" / "sources"
    files = [str(src / f) for f in ("fmi2_glue.c", "fmi2_uri.c", "actuators.c", "format.c", "integrator.c",
                                      "plant.c", "seaway.c", "sensors.c", "plant_model.c", "plant_fmu.c")]
    out = tmp_path / "fmu" / "binaries" / "linux64" / "SubmarinePlant.so"
    out.unlink()
    subprocess.run([cc, "-std=c99", "-O2", "-fPIC", "-ffp-contract=off", "-shared", "-I", str(src), *files,
                    "-o", str(out), "-lm"], check=True, capture_output=True)
    rebuilt = tmp_path / "rebuilt.fmu"
    with zipfile.ZipFile(rebuilt, "w") as z:
        for p in (tmp_path / "fmu").rglob("*"):
            if p.is_file():
                z.write(p, p.relative_to(tmp_path / "fmu"))
    assert _trace(rebuilt, 20) == _trace(native_plant, 20)


# --- agreement with the pythonfmu plant -----------------------------------------------------------------------

@pytest.mark.parametrize("vehicle", bundled_vehicles())
def test_every_bundled_vehicle_is_bit_identical_to_the_pythonfmu_plant(native_plant, fmu_dir, vehicle):
    native = _trace(native_plant, 160, vehicle=vehicle)
    python = _trace(fmu_dir / "SubmarinePlant.fmu", 160, vehicle=vehicle)
    assert native == python
    assert native[-1] != native[0]


@pytest.mark.parametrize("parameters", [
    {"plane_limits": False, "initial_depth": 50.0, "initial_speed": 5.0, "initial_heading": 1.0},
    {"plane_limit": 0.2, "dead_zone": 0.0, "plane_rate": 0.05, "rudder_rate": 0.3, "integration_step": 0.03}])
def test_the_parameters_act_as_in_the_pythonfmu_plant(native_plant, fmu_dir, parameters):
    assert _trace(native_plant, 80, **parameters) == _trace(fmu_dir / "SubmarinePlant.fmu", 80, **parameters)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_every_thesis_run_through_our_master_is_bit_identical_in_every_pairing(fmu_dir, native_plant,
                                                                               native_fmu, scenario):
    """native pair, native plant + pythonfmu controller, pythonfmu plant + native controller, against the
    pythonfmu pair: every recorded signal, both orderings."""
    from orchestrator.master import run
    from orchestrator.scenario import load_scenario
    py_plant, py_ctrl = fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu"
    for ordering in ("gauss-seidel", "jacobi"):
        # without plane limits, in Jacobi order, the boat leaves the model's range (u < 0, pitch past 90 deg,
        # planes past 400 deg) after its bow broke the surface, and diverges at 343 s: compare the 340 s before
        s = load_scenario(scenario, 340.0 if (scenario, ordering) == ("thesis-depth-60ft-unconstrained",
                                                                       "jacobi") else None)
        reference = run(s, py_plant, py_ctrl, ordering=ordering)
        for plant, ctrl in ((native_plant, native_fmu), (native_plant, py_ctrl), (py_plant, native_fmu)):
            other = run(s, plant, ctrl, ordering=ordering)
            assert sorted(other.signals) == sorted(reference.signals)
            for name in reference.signals:
                assert np.array_equal(reference[name], other[name]), (scenario, ordering, plant, ctrl, name)
        # the run manoeuvres (depth, heading or speed change): the comparison is not of constants
        assert max(np.ptp(reference[n]) for n in ("plant.depth", "plant.heading", "plant.speed")) > 0.1


def test_a_user_vehicle_compiled_in_is_selectable_and_agrees(fmu_dir, tmp_path):
    """build.py --native-vehicle FILE.toml: the file's name selects it; the pythonfmu plant reads the file."""
    from fmu_common.build.native import NativeSkipped
    from plant_fmu.tools.native_fmu import build_native
    text = (VEHICLE_DIR / "hypothetical-sub.toml").read_text()
    boat = tmp_path / "my-boat.toml"
    boat.write_text(text.replace('name = "hypothetical-sub"', 'name = "my-boat"'))
    try:
        fmu = build_native(tmp_path / "out", fmu_dir / "SubmarinePlant.fmu", extra_vehicles=(boat,))
    except NativeSkipped as exc:
        pytest.skip(str(exc))
    with zipfile.ZipFile(fmu) as z:
        assert "resources/vehicles/my-boat.toml" in z.namelist()
    assert read_model_description(str(fmu)).guid != read_model_description(
        str(fmu_dir / "native" / "SubmarinePlant.fmu")).guid
    assert _trace(fmu, 60, vehicle="my-boat") == _trace(fmu_dir / "SubmarinePlant.fmu", 60, vehicle=str(boat))


def test_build_py_native_vehicle_option_is_parsed_and_a_missing_file_is_an_error(tmp_path, capsys):
    import build
    assert build.main(["--out", str(tmp_path), "--native-vehicle", str(tmp_path / "none.toml")]) == 1
    assert "none.toml" in capsys.readouterr().err


# --- FMU state ------------------------------------------------------------------------------------------------

def test_replay_from_a_saved_and_a_serialized_state_is_bit_identical(native_plant):
    s = Slave(native_plant)
    s.start(vehicle="healey-lienard-sdv", initial_speed=2.0, plane_rate=0.2)
    for k in range(40):
        s.set(**_inputs(k))
        s.step(k * 0.5)
    state = s.fmu.getFMUState()
    blob = s.fmu.serializeFMUState(state)

    def rest(slave):
        rows = []
        for k in range(40, 100):
            slave.set(**_inputs(k))
            slave.step(k * 0.5)
            rows.append(slave.outputs())
        return rows

    first = rest(s)
    s.fmu.setFMUState(state)
    assert rest(s) == first
    s.fmu.freeFMUState(state)
    # a fresh instance with other parameters: vehicle, actuator settings, surfaces and inputs come with the bytes
    other = Slave(native_plant, "other")
    other.start()
    other.fmu.setFMUState(other.fmu.deserializeFMUState(blob))
    assert other.get("vehicle") in ("healey-lienard-sdv", b"healey-lienard-sdv")
    assert rest(other) == first
    # and one never initialised
    bare = Slave(native_plant, "bare")
    bare.fmu.setFMUState(bare.fmu.deserializeFMUState(blob))
    assert rest(bare) == first
    # without the state the same inputs give another trace
    fresh = Slave(native_plant, "fresh")
    fresh.start(vehicle="healey-lienard-sdv", initial_speed=2.0, plane_rate=0.2)
    assert rest(fresh) != first
    for x in (s, other, bare, fresh):
        x.free()


def test_damaged_state_bytes_are_refused(native_plant):
    s = Slave(native_plant)
    s.start()
    blob = s.fmu.serializeFMUState(s.fmu.getFMUState())
    for bad in (blob[:-1], blob + b"\0", b"x" + blob[1:]):
        _status_error(lambda: s.fmu.deserializeFMUState(bad))
    s.free()


# --- FMI errors -------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("parameters, said", [
    ({"initial_speed": -1.0}, "parameter 'initial_speed' = -1 m/s is below its minimum 0 m/s"),
    ({"integration_step": 0.0}, "parameter 'integration_step' = 0 s is below its minimum"),
    ({"initial_depth": math.nan}, "parameter 'initial_depth' must be finite"),
    ({"vehicle": "no-such-boat"}, "vehicle 'no-such-boat': not compiled into this native plant"),
    ({"jonswap_gamma": 11.0}, "parameter 'jonswap_gamma' = 11 is above its maximum 10"),
    # the sea's own refusals, with the Python plant's sentences: tests/test_native_sea.py
])
def test_a_bad_parameter_fails_exit_initialization_with_its_name(native_plant, parameters, said):
    s = Slave(native_plant)
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.set(**parameters)
    _status_error(s.fmu.exitInitializationMode)
    assert any(said in m for m in s.messages), s.messages
    _status_error(lambda: s.step(0.0))
    s.free()


def test_a_vehicle_file_path_is_refused_with_how_to_compile_it_in(native_plant):
    s = Slave(native_plant)
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.set(vehicle=str(VEHICLE_DIR / "hypothetical-sub.toml"))
    _status_error(s.fmu.exitInitializationMode)
    text = " ".join(s.messages)
    assert "fmi2ExitInitializationMode: vehicle '" in text and "cannot read a vehicle file" in text
    assert "python build.py --native-vehicle FILE.toml" in text
    s.free()


@pytest.mark.parametrize("name, value", [("command_speed", math.nan), ("command_speed", 31.0),
                                         ("stern_plane_order", math.inf), ("rudder_order", -11.0)])
def test_a_bad_input_is_refused_by_set_real_and_changes_nothing(native_plant, name, value):
    s = Slave(native_plant)
    s.start()
    before = s.get(name)
    _status_error(lambda: s.set(**{name: value}))
    assert s.get(name) == before
    assert any(f"fmi2SetReal: input '{name}'" in m and "value refused" in m for m in s.messages), s.messages
    s.step(0.0)   # the run goes on with the old value
    s.free()


def test_a_bad_step_is_an_error_and_changes_nothing(native_plant):
    s = Slave(native_plant)
    s.start()
    s.set(**_inputs(0))
    s.step(0.0)
    before = s.outputs()
    for h in (0.0, -0.5, math.nan, 4000.0):
        _status_error(lambda: s.step(0.5, h))
        assert s.outputs() == before
    assert any("4000" in m for m in s.messages), s.messages
    s.step(0.5)
    assert s.outputs() != before
    s.free()


def _runaway(native_plant) -> Slave:
    """Full orders at 30 m/s with 10 s RK4 steps: the state grows without bound within a few steps."""
    s = Slave(native_plant)
    s.start(integration_step=10.0, initial_speed=30.0)
    s.set(stern_plane_order=10.0, bow_plane_order=-10.0, rudder_order=10.0, command_speed=30.0)
    return s


def test_a_step_to_a_non_finite_state_is_a_discard_once_the_run_is_under_way(native_plant):
    s = _runaway(native_plant)
    t = 0.0
    with pytest.raises(Exception) as info:
        for _ in range(10):
            s.step(t, 10.0)
            before, t = s.outputs(), t + 10.0
    assert "status 2" in str(info.value), info.value   # fmi2Discard
    assert t > 0.0 and s.outputs() == before and all(math.isfinite(x) for x in before)
    assert f"fmi2DoStep at t = {t:g} s: the state became non-finite; the step is discarded" in s.messages[-1]
    s.free()


def test_a_first_step_to_a_non_finite_state_is_an_error(native_plant):
    s = _runaway(native_plant)
    start = s.outputs()
    _status_error(lambda: s.step(0.0, 30.0))   # no step has succeeded: the run cannot start
    assert s.outputs() == start and "non-finite" in s.messages[-1]
    s.free()


def test_a_parameter_is_fixed_after_initialisation(native_plant):
    s = Slave(native_plant)
    s.start()
    _status_error(lambda: s.set(initial_depth=10.0))
    assert any("parameter 'initial_depth' is fixed" in m for m in s.messages)
    s.free()


# --- a master without Python ------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def pair_host(tmp_path_factory) -> Path:
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    from fmu_common.build.native import fmi_headers
    exe = tmp_path_factory.mktemp("pair_host") / "native_pair_host"
    subprocess.run([cc, "-O1", "-g", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off", "-I", str(fmi_headers()),
                    "-o", str(exe), str(ROOT / "tests" / "native_pair_host.c"), "-ldl"],
                   check=True, capture_output=True, text=True)
    return exe


def test_the_pair_host_runs_the_scenario_the_master_runs():
    """The constants tests/native_pair_host.c hard-codes are thesis-depth-60ft's and the tables' rows."""
    from orchestrator.connections import default_map
    from orchestrator.master import command_schedule
    from orchestrator.scenario import load_scenario
    source = (ROOT / "tests" / "native_pair_host.c").read_text()
    s = load_scenario("thesis-depth-60ft")
    schedule = command_schedule(s, default_map(), s.sample_period, 800)
    assert s.duration == 400.0 and s.sample_period == 0.5 and sorted(schedule) == [0, 200]
    assert schedule[200] == {("controller", "ordered_depth"): 48.768}
    assert schedule[0][("plant", "command_speed")] == 7.723632 == s.options()["initial_speed"]
    assert s.options() == {"error_limiter": True, "plane_limits": True, "initial_depth": 30.48,
                           "initial_speed": 7.723632, "sample_period": 0.5}
    assert not s.plant_parameters and not s.controller_parameters
    # every command of step 0 and every option is set by the host, on the right value reference
    for role, name in list(schedule[0]) + [("controller", "error_limiter"), ("plant", "plane_limits"),
                                           ("plant", "initial_depth"), ("plant", "initial_speed"),
                                           ("controller", "sample_period")]:
        key = ("P_" if role == "plant" else "C_") + name.upper()
        assert re.search(rf"set_\w+\(&{'plant' if role == 'plant' else 'ctrl'}, {key},", source), key
    ctrl = {v.name: i for i, v in enumerate(CONTROLLER_VARIABLES)}
    entries = re.findall(r"\b([PC])_([A-Z0-9_]+) = (\d+)", source)
    assert len(entries) == 25
    for prefix, name, vr in entries:
        assert (VR if prefix == "P" else ctrl)[name.lower()] == int(vr), (prefix, name)
    # the controller reads what the default map connects: the plant's sensors for depth and pitch
    from orchestrator.connections import SENSED
    plant_out = re.search(r"plant_out\[3\] = \{(.*?)\}", source).group(1).split(", ")
    ctrl_in = re.search(r"ctrl_in\[3\] = \{(.*?)\}", source).group(1).split(", ")
    assert [p[2:].lower() for p in plant_out] == [SENSED.get(c[2:].lower(), c[2:].lower()) for c in ctrl_in]


def _unzip(fmu: Path, folder: Path) -> Path:
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    return folder


def test_a_c_master_without_python_runs_the_native_pair_like_our_jacobi_master(native_plant, native_fmu,
                                                                               pair_host, tmp_path):
    from orchestrator.master import run
    from orchestrator.scenario import load_scenario
    plant = _unzip(native_plant, tmp_path / "plant")
    ctrl = _unzip(native_fmu, tmp_path / "ctrl")
    done = subprocess.run([str(pair_host), str(plant), str(ctrl)], env={}, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    rows = [tuple(float(x) for x in line.split()) for line in done.stdout.splitlines()]
    reference = run(load_scenario("thesis-depth-60ft"), native_plant, native_fmu, ordering="jacobi")
    assert len(rows) == 801
    assert np.array_equal([t for t, _ in rows], reference.time)
    assert np.array_equal([d for _, d in rows], reference["plant.depth"])
    assert rows[-1][1] - rows[0][1] > 15.0   # it really dives 60 ft (18.3 m)
    assert "python" not in done.stderr.lower()


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")
def test_valgrind_finds_nothing_in_the_c_master_over_the_whole_thesis_run(native_plant, native_fmu, pair_host,
                                                                         tmp_path):
    plant = _unzip(native_plant, tmp_path / "plant")
    ctrl = _unzip(native_fmu, tmp_path / "ctrl")
    done = subprocess.run(["valgrind", "--error-exitcode=1", "--leak-check=full", "--errors-for-leak-kinds=all",
                           str(pair_host), str(plant), str(ctrl)], env={}, capture_output=True, text=True,
                          timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    assert len(done.stdout.splitlines()) == 801
    assert "ERROR SUMMARY: 0 errors" in done.stderr
    assert "definitely lost: 0" in done.stderr or "All heap blocks were freed" in done.stderr


# --- libcosim's C library (libcosimc, from the libcosimpy wheel) ------------------------------------------------

def _libcosimc() -> Path:
    try:
        import libcosimpy
    except ImportError:
        pytest.skip("libcosimpy not installed")
    lib = Path(libcosimpy.__file__).parent / "libcosimc" / "libcosimc.so"
    if not lib.is_file():
        pytest.skip(f"no {lib}")
    return lib


def test_libcosimc_from_c_runs_the_native_pair_from_an_osp_file_like_our_jacobi_master(
        native_plant, native_fmu, tmp_path):
    """tests/libcosim_pair_host.c: libcosim's C API, no Python in the process, the OSP file our build writes."""
    import shutil as sh
    from orchestrator.connections import Endpoint, default_map
    from orchestrator.master import command_schedule, run
    from orchestrator.scenario import load_scenario
    from orchestrator.system_description import write_osp
    lib = _libcosimc()
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    exe = tmp_path / "libcosim_pair_host"
    subprocess.run([cc, "-O1", "-Wall", "-Wextra", "-Werror", "-o", str(exe),
                    str(ROOT / "tests" / "libcosim_pair_host.c"), "-L", str(lib.parent), "-l:libcosimc.so",
                    f"-Wl,-rpath,{lib.parent}"],
                   check=True, capture_output=True, text=True)
    s, cmap = load_scenario("thesis-depth-60ft"), default_map()
    initial = {cmap.options[k]: v for k, v in s.options().items() if cmap.options[k] is not None}
    initial.update({Endpoint(r, n): v for (r, n), v in command_schedule(s, cmap, 0.5, 800)[0].items()})
    work = tmp_path / "osp"
    work.mkdir()
    write_osp(Path(sh.copy(native_plant, work)), Path(sh.copy(native_fmu, work)), 0.5, work, initial, cmap)
    done = subprocess.run([str(exe), str(work)], env={}, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:] + done.stdout[-3000:]
    rows = [tuple(float(x) for x in line.split()) for line in done.stdout.splitlines()]
    reference = run(s, native_plant, native_fmu, ordering="jacobi")
    assert len(rows) == 800
    assert np.array_equal([t for t, _ in rows], reference.time[1:])
    assert np.array_equal([d for _, d in rows], reference["plant.depth"][1:])
    assert rows[-1][1] - reference["plant.depth"][0] > 15.0
