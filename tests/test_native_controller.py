"""The native Controller8080 (fmus/native/, controller_fmu/build/native.py) against the pythonfmu one.

Same interface, bit-identical outputs every step in both timing modes, the whole machine in the FMU state,
FMI errors with a message naming the culprit, the resource URI in every legal spelling, and a host with no
Python at all (dlopen from C, under valgrind)."""

from __future__ import annotations

import math
import os
import random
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
from fmu_common.build.model_description import interface_differences

ROOT = Path(__file__).resolve().parent.parent
OUTPUTS = [v for v in CONTROLLER_VARIABLES if v.causality.value == "output"]
VR, KIND = value_references(CONTROLLER_VARIABLES)


class Slave(LoggingSlave):
    table = CONTROLLER_VARIABLES


def _status_error(call) -> Exception:
    """The exception fmpy raises for a call that returned fmi2Error (it names the status)."""
    with pytest.raises(Exception) as info:
        call()
    assert "status 3" in str(info.value) or "fmi2Error" in str(info.value), info.value
    return info.value


# --- interface --------------------------------------------------------------------------------------------

def test_native_fmu_validates_and_declares_the_pythonfmu_interface(native_fmu, fmu_dir):
    assert validate_fmu(str(native_fmu)) == []
    with zipfile.ZipFile(native_fmu) as z:
        names = set(z.namelist())
        native_xml = z.read("modelDescription.xml").decode()
    with zipfile.ZipFile(fmu_dir / "Controller8080.fmu") as z:
        python_xml = z.read("modelDescription.xml").decode()
    assert interface_differences(python_xml, native_xml) == []
    md = read_model_description(str(native_fmu))
    assert md.guid != read_model_description(str(fmu_dir / "Controller8080.fmu")).guid
    assert md.coSimulation.needsExecutionTool is False
    # the binary, the sources a user elsewhere compiles (all listed ones present), the same ROMs
    assert "binaries/linux64/Controller8080.so" in names
    listed = {f for b in md.buildConfigurations for fs in b.sourceFileSets for f in fs.sourceFiles}
    assert listed == {"fmi2_glue.c", "glue_values.c", "fmi2_uri.c", "controller.cpp"}
    headers = {"z80.h", "fmi2Functions.h", "glue_values.h", "controller_model.h"}
    assert {f"sources/{n}" for n in listed | headers} <= names
    assert {"resources/controller_thesis.bin", "resources/controller_full.bin"} <= names


def test_the_interface_check_sees_a_unit_a_start_value_or_a_variable_that_differs(fmu_dir, native_fmu):
    with zipfile.ZipFile(native_fmu) as z:
        xml = z.read("modelDescription.xml").decode()
    for old, new in (('unit="m" displayUnit="ft"', 'unit="m"'), ('start="0.5"', 'start="0.25"'),
                     ('name="cycles"', 'name="t_states"')):
        assert old in xml
        assert interface_differences(xml, xml.replace(old, new, 1)), (old, new)


def test_no_third_party_source_is_in_the_repository():
    tracked = subprocess.run(["git", "-C", str(ROOT), "ls-files"], capture_output=True, text=True).stdout.split()
    assert not [p for p in tracked if Path(p).name in ("z80.h", "fmi2Functions.h", "fmi2FunctionTypes.h",
                                                        "fmi2TypesPlatform.h")]


# --- bit-identical to the pythonfmu controller -------------------------------------------------------------

def _random_inputs(n: int, seed: int) -> list[dict]:
    """Plausible and implausible-but-accepted values: beyond the A/D range (saturation), negative speed, weights
    and selectors outside the firmware's clamps, exact half-LSB ties."""
    rng = random.Random(seed)
    rows = []
    for k in range(n):
        wide = k % 7 == 0
        rows.append({
            "depth": rng.uniform(-2000, 2000) if wide else rng.uniform(0.0, 120.0),
            "pitch": rng.uniform(-5, 5) if wide else rng.uniform(-0.4, 0.4),
            "speed": rng.uniform(-20, 150) if wide else rng.uniform(0.0, 16.0),
            "ordered_depth": (k // 5) * 0.0254 * 0.5 if k % 11 == 0 else rng.uniform(0.0, 120.0),  # ties
            "ordered_pitch": rng.uniform(-0.2, 0.2),
            "c1": rng.uniform(6.0, 14.0), "c2": rng.uniform(6.0, 14.0),
            "iw1": rng.randint(-2, 8), "iw2": rng.randint(-2, 8),
            # many turns either way (the heading words wrap), ties at half a count, the laws switched on and off
            "heading": rng.uniform(-60.0, 60.0) if wide else (k // 3) * math.pi / 65536 if k % 13 == 0
            else rng.uniform(-3.5, 3.5),
            "ordered_heading": rng.uniform(-7.0, 7.0),
            "heading_autopilot": k % 5 != 0, "trim_control": k % 7 not in (1, 2)})
    return rows


def _thesis_inputs(fmu_dir) -> list[dict]:
    """The controller's inputs of the thesis 60 ft depth change (pythonfmu controller, our master)."""
    from orchestrator.master import run
    from orchestrator.scenario import load_scenario
    scenario = load_scenario("thesis-depth-60ft")
    r = run(scenario, fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu")
    rows = []
    for k, t in enumerate(r.time[:-1]):
        ordered = scenario.initial["ordered_depth"] if t < 100.0 else 48.768
        rows.append({"depth": r["plant.depth"][k], "pitch": r["plant.pitch"][k], "speed": r["plant.speed"][k],
                     "ordered_depth": ordered})
    return rows


def _side_by_side(fmu_dir, native_fmu, rows, **parameters) -> int:
    py, nat = Slave(fmu_dir / "Controller8080.fmu", "py"), Slave(native_fmu, "native")
    try:
        for s in (py, nat):
            s.start(**parameters)
        assert py.outputs() == nat.outputs()  # start values
        for k, row in enumerate(rows):
            for s in (py, nat):
                s.set(**row)
                s.step(k * 0.5)
            assert py.outputs() == nat.outputs(), (k, row, py.outputs(), nat.outputs())
        return len(rows)
    finally:
        py.free()
        nat.free()


@pytest.mark.parametrize("exact_timing", [False, True])
def test_outputs_are_bit_identical_on_the_thesis_run(fmu_dir, native_fmu, exact_timing):
    rows = _thesis_inputs(fmu_dir)
    assert _side_by_side(fmu_dir, native_fmu, rows, exact_timing=exact_timing) == 800


@pytest.mark.parametrize("estimator", ["lsq5", "kalman"])
def test_computed_gains_are_bit_identical_on_the_thesis_run(fmu_dir, native_fmu, estimator):
    """gain_source = "computed": both 8080s in both builds, the gain computer's outputs included."""
    rows = _thesis_inputs(fmu_dir)
    assert _side_by_side(fmu_dir, native_fmu, rows, gain_source="computed", rate_estimator=estimator) == 800


@pytest.mark.parametrize("parameters", [{"exact_timing": False}, {"exact_timing": True},
                                        {"exact_timing": True, "error_limiter": False, "gains": "full"},
                                        {"rate_estimator": "kalman"}, {"rate_estimator": "kalman", "gains": "full",
                                                                       "exact_timing": True},
                                        {"sample_period": 0.25, "clock_frequency": 1.0e6},
                                        {"gain_source": "computed"},
                                        {"gain_source": "computed", "gains": "full", "exact_timing": True},
                                        {"gain_source": "computed", "rate_estimator": "kalman"}])
def test_outputs_are_bit_identical_on_random_inputs(fmu_dir, native_fmu, parameters):
    h = parameters.get("sample_period", 0.5)
    py, nat = Slave(fmu_dir / "Controller8080.fmu", "py"), Slave(native_fmu, "native")
    try:
        for s in (py, nat):
            s.start(**parameters)
        cycles = set()
        for k, row in enumerate(_random_inputs(300, seed=len(str(parameters)))):
            for s in (py, nat):
                s.set(**row)
                s.step(k * h, h)
            assert py.outputs() == nat.outputs(), (k, row)
            cycles.add(nat.get("cycles"))
        assert len(cycles) > 10  # the passes really differ: the comparison covers many paths
    finally:
        py.free()
        nat.free()


def test_the_error_limiter_is_tunable_in_both_builds(fmu_dir, native_fmu):
    """error_limiter is a tunable parameter: thrown during the run, both builds accept it and agree bit for
    bit, and the next pass obeys it (a 30 ft depth error: limited to 4 ft with the switch on)."""
    big_error = {"depth": 130 * 0.3048, "ordered_depth": 100 * 0.3048}
    rows = [big_error] * 4 + [{"error_limiter": False, **big_error}] * 4
    assert _side_by_side(fmu_dir, native_fmu, rows) == 8
    s = Slave(native_fmu)
    try:
        s.start()
        stern = []
        for k, limiter in enumerate((True, True, False, False)):
            s.set(error_limiter=limiter, **big_error)
            s.step(k * 0.5)
            stern.append(s.fmu.getReal([VR["stern_plane_order"]])[0])
        assert stern[0] == stern[1] and abs(stern[3]) > abs(stern[1])   # the unlimited error orders more
    finally:
        s.free()


def test_exact_timing_reports_fewer_t_states(native_fmu):
    counts = []
    for exact in (False, True):
        s = Slave(native_fmu)
        s.start(exact_timing=exact)
        s.step(0.0)
        counts.append(s.get("cycles"))
        s.free()
    assert counts[1] < counts[0]


def test_thesis_depth_change_through_our_master_is_bit_identical(fmu_dir, native_fmu):
    from orchestrator.master import run
    from orchestrator.scenario import load_scenario
    scenario = load_scenario("thesis-depth-60ft")
    python = run(scenario, fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu")
    native = run(scenario, fmu_dir / "SubmarinePlant.fmu", native_fmu)
    assert sorted(python.signals) == sorted(native.signals)
    for name in python.signals:
        assert np.array_equal(python[name], native[name]), name
    depth = native["plant.depth"]
    assert depth[-1] - depth[0] > 15.0  # the run really dives (60 ft = 18.3 m)


def test_the_kalman_depth_change_through_our_master_is_bit_identical(fmu_dir, native_fmu):
    import dataclasses
    from orchestrator.master import run
    from orchestrator.scenario import load_scenario
    lsq = load_scenario("thesis-depth-60ft")
    scenario = dataclasses.replace(lsq, controller_parameters={"rate_estimator": "kalman"})
    python = run(scenario, fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu")
    native = run(scenario, fmu_dir / "SubmarinePlant.fmu", native_fmu)
    for name in python.signals:
        assert np.array_equal(python[name], native[name]), name
    before = run(lsq, fmu_dir / "SubmarinePlant.fmu", native_fmu)   # and it is another estimator
    assert not np.array_equal(before["controller.stern_plane_order"], native["controller.stern_plane_order"])


# --- FMU state ----------------------------------------------------------------------------------------------

def test_replay_from_a_saved_and_a_serialized_state_is_bit_identical(native_fmu):
    rows = _random_inputs(80, seed=7)
    s = Slave(native_fmu)
    s.start(exact_timing=True)
    for k, row in enumerate(rows[:40]):
        s.set(**row)
        s.step(k * 0.5)
    state = s.fmu.getFMUState()
    blob = s.fmu.serializeFMUState(state)
    first = []
    for k, row in enumerate(rows[40:], start=40):
        s.set(**row)
        s.step(k * 0.5)
        first.append(s.outputs())
    s.fmu.setFMUState(state)
    replay = []
    for k, row in enumerate(rows[40:], start=40):
        s.set(**row)
        s.step(k * 0.5)
        replay.append(s.outputs())
    s.fmu.freeFMUState(state)
    assert replay == first
    # into a fresh instance of the same FMU: the whole machine (RAM history) travels in the bytes
    other = Slave(native_fmu, "other")
    other.start()  # default parameters; the state brings exact_timing with it
    other.fmu.setFMUState(other.fmu.deserializeFMUState(blob))
    again = []
    for k, row in enumerate(rows[40:], start=40):
        other.set(**row)
        other.step(k * 0.5)
        again.append(other.outputs())
    assert again == first
    # the derivative history is in RAM: without the state the same inputs give other orders
    fresh = Slave(native_fmu, "fresh")
    fresh.start(exact_timing=True)
    fresh.set(**rows[40])
    fresh.step(20.0)
    assert fresh.outputs() != first[0]
    for x in (s, other, fresh):
        x.free()


def test_computed_gains_replay_from_a_serialized_state_mid_solution(native_fmu):
    """gain_source = "computed": the gain computer's RAM, schedule and window travel in the state bytes."""
    rows = [{"depth": 48.768, "ordered_depth": 45.72, "speed": 6.0 + 0.5 * (k // 6)} for k in range(16)]
    s = Slave(native_fmu)
    s.start(gain_source="computed")
    s.set(**rows[0])
    s.step(0.0)
    assert s.get("gain_computer_busy")                                  # solving at the saved state
    blob = s.fmu.serializeFMUState(s.fmu.getFMUState())
    first = []
    for k, row in enumerate(rows[1:], start=1):
        s.set(**row)
        s.step(k * 0.5)
        first.append(s.outputs())
    other = Slave(native_fmu, "other")
    other.start(gain_source="computed")
    other.fmu.setFMUState(other.fmu.deserializeFMUState(blob))
    again = []
    for k, row in enumerate(rows[1:], start=1):
        other.set(**row)
        other.step(k * 0.5)
        again.append(other.outputs())
    assert again == first and s.get("gain_solutions") >= 2
    for x in (s, other):
        x.free()


def test_damaged_state_bytes_are_refused(native_fmu):
    s = Slave(native_fmu)
    s.start()
    blob = s.fmu.serializeFMUState(s.fmu.getFMUState())
    for bad in (b"not a state", blob[:-1], blob + b"\0"):
        _status_error(lambda bad=bad: s.fmu.deserializeFMUState(bad))
    assert "no serialized state" in s.messages[0] and "damaged or truncated" in s.messages[-1]
    s.step(0.0)  # the instance is unharmed
    s.free()


# --- FMI errors -----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("parameters, said", [
    ({"firmware": "/no/such/rom.bin"}, "parameter 'firmware' = '/no/such/rom.bin': no such ROM image file"),
    ({"firmware": "{empty}"}, "the ROM image is empty"),
    ({"firmware": "{rst7}"}, "the ROM did not reach its idle HLT after reset: program exceeded its budget"),
    ({"firmware": "{hlt}"}, "after reset without EI / HLT"),
    ({"sample_period": 0.0}, "parameter 'sample_period' = 0 s is below its minimum 0.001"),
    ({"sample_period": -1.0}, "parameter 'sample_period' = -1 s is below its minimum"),
    ({"sample_period": math.nan}, "parameter 'sample_period' must be finite"),
    ({"sample_period": math.inf}, "parameter 'sample_period' must be finite"),
    ({"clock_frequency": math.nan}, "parameter 'clock_frequency' must be finite"),
    ({"gains": "nope"}, "parameter 'gains' = 'nope' is unknown; use one of 'thesis', 'full'"),
    ({"rate_estimator": "ekf"}, "parameter 'rate_estimator' = 'ekf' is unknown; use one of 'lsq5', 'kalman'"),
])
def test_a_bad_parameter_fails_exit_initialization_with_its_name(native_fmu, tmp_path, parameters, said):
    roms = {"{empty}": b"", "{rst7}": b"\xff" * 64, "{hlt}": b"\x76"}  # RST 7 at 38H recurses for ever
    for key, data in roms.items():
        (tmp_path / f"{key[1:-1]}.bin").write_bytes(data)
    parameters = {k: (str(tmp_path / f"{v[1:-1]}.bin") if v in roms else v) for k, v in parameters.items()}
    s = Slave(native_fmu)
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.set(**parameters)
    _status_error(s.fmu.exitInitializationMode)
    assert any(said in m for m in s.messages), s.messages
    _status_error(lambda: s.step(0.0))  # no step after a failed initialisation
    assert "fmi2ExitInitializationMode failed" in s.messages[-1]
    s.free()


@pytest.mark.parametrize("name, value", [("depth", math.nan), ("pitch", math.inf), ("speed", -math.inf),
                                         ("depth", 1e9), ("c1", -1e6), ("ordered_pitch", 2001.0)])
def test_a_bad_input_is_refused_by_set_real_and_changes_nothing(native_fmu, name, value):
    s, reference = Slave(native_fmu, "s"), Slave(native_fmu, "ref")
    for x in (s, reference):
        x.start()
    before = s.get(name)
    _status_error(lambda: s.set(**{name: value}))
    assert name in s.messages[-1] and "value refused" in s.messages[-1]
    assert s.get(name) == before
    s.step(0.0)
    reference.step(0.0)
    assert s.outputs() == reference.outputs()
    s.free()
    reference.free()


def test_host_mistakes_are_errors_with_a_message(native_fmu):
    s = Slave(native_fmu)
    _status_error(lambda: s.step(0.0))
    assert "not allowed in instantiated" in s.messages[-1]
    s.start()
    _status_error(lambda: s.step(0.0, 0.25))
    assert "communication step 0.25 s differs from sample_period 0.5 s" in s.messages[-1]
    _status_error(lambda: s.step(0.0, -0.5))
    assert "must be finite and positive" in s.messages[-1]
    _status_error(lambda: s.set(cycles=3))
    assert "'cycles' is an output" in s.messages[-1]
    _status_error(lambda: s.set(sample_period=1.0))
    assert "parameter 'sample_period' is fixed" in s.messages[-1]
    _status_error(lambda: s.fmu.setReal([VR["iw1"]], [1.0]))
    assert f"no Real variable has value reference {VR['iw1']}" in s.messages[-1]
    _status_error(lambda: s.fmu.getInteger([999], ))
    s.step(0.0)  # none of it harmed the instance
    assert s.get("cycles") > 0
    s.free()


# --- resource URI ---------------------------------------------------------------------------------------------

def _escaped(path: str, every: bool = False) -> str:
    return "".join(c if not every and (c.isalnum() or c in "/-._") else f"%{ord(c):02x}" for c in path)


def test_every_legal_resource_uri_finds_the_bundled_rom(native_fmu, tmp_path):
    plain, percent = tmp_path / "with space", tmp_path / "100%_sure"  # a percent sign must be escaped
    for folder in (plain, percent):
        with zipfile.ZipFile(native_fmu) as z:
            z.extractall(folder)
    p, q = str(plain / "resources"), str(percent / "resources")
    uris = [f"file:{p}", f"file://{p}", f"file://localhost{p}", f"file:///{p.lstrip('/')}/", p,
            f"file://{_escaped(q)}", f"FILE://LOCALHOST{_escaped(q)}",
            "file:///" + _escaped(q.lstrip("/"), every=True).upper().replace("%2F", "/")]
    for uri in uris:
        s = Slave(native_fmu, resource_uri=uri)
        s.start()
        s.step(0.0)
        assert s.get("table_index") > 0, uri
        assert not s.messages, (uri, s.messages)
        s.free()


@pytest.mark.parametrize("uri", ["file://otherhost/tmp/r", "http://x/y", "file:relative/r", "file:///a%zz",
                                 "file:///a%00b", "file:///a%4", ""])
def test_an_unusable_resource_uri_is_a_warning_then_an_init_error(native_fmu, uri):
    s = Slave(native_fmu, resource_uri=uri)
    assert "no local file URI" in s.messages[-1]
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    _status_error(s.fmu.exitInitializationMode)
    assert "no usable fmuResourceLocation" in s.messages[-1]
    s.free()


# --- a host without Python ------------------------------------------------------------------------------------

HOST_STEPS = 40


def _host_inputs(k: int) -> tuple[float, float, float, float]:
    """The C host's fixed inputs at step k (tests/native_host.c computes the same, in the same order)."""
    return (30.48 + 0.05 * k, 0.002 * (k % 9) - 0.008, 7.723632 - 0.01 * k, 48.768)


@pytest.fixture(scope="module")
def c_host(tmp_path_factory) -> Path:
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    from fmu_common.build.native import fmi_headers
    # the value references native_host.c hard-codes
    assert [VR[n] for n in ("depth", "pitch", "speed", "ordered_depth", "stern_plane_order", "bow_plane_order",
                            "cycles", "dac_stern", "dac_bow", "clamp_flags", "sample_period", "exact_timing")] == [
        0, 1, 2, 3, 9, 10, 11, 17, 18, 19, 24, 26]
    exe = tmp_path_factory.mktemp("host") / "native_host"
    subprocess.run([cc, "-O1", "-g", "-Wall", "-ffp-contract=off", "-I", str(fmi_headers()), "-o", str(exe),
                    str(ROOT / "tests" / "native_host.c"), "-ldl"], check=True, capture_output=True, text=True)
    return exe


def _expected_host_output(fmu_dir) -> list[str]:
    s = Slave(fmu_dir / "Controller8080.fmu", "py")
    s.start(exact_timing=True)
    lines = []
    for k in range(HOST_STEPS):
        depth, pitch, speed, ordered = _host_inputs(k)
        s.set(depth=depth, pitch=pitch, speed=speed, ordered_depth=ordered)
        s.step(k * 0.5)
        lines.append(f"{k} {s.get('stern_plane_order'):.17g} {s.get('bow_plane_order'):.17g} {s.get('cycles')} "
                     f"{s.get('dac_stern')} {s.get('dac_bow')} {s.get('clamp_flags')}")
    s.free()
    return lines


def _unzip(native_fmu, tmp_path) -> Path:
    folder = tmp_path / "fmu"
    with zipfile.ZipFile(native_fmu) as z:
        z.extractall(folder)
    return folder


def test_a_c_host_without_python_steps_it_like_the_pythonfmu_controller(native_fmu, fmu_dir, c_host, tmp_path):
    folder = _unzip(native_fmu, tmp_path)
    done = subprocess.run([str(c_host), str(folder), str(HOST_STEPS)], env={}, capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == _expected_host_output(fmu_dir)
    assert "python" not in done.stderr.lower()


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")
def test_valgrind_finds_no_leak_and_no_invalid_access_in_the_c_host(native_fmu, c_host, tmp_path):
    folder = _unzip(native_fmu, tmp_path)
    done = subprocess.run(["valgrind", "--error-exitcode=1", "--leak-check=full", "--errors-for-leak-kinds=all",
                           str(c_host), str(folder), "12", "--errors"], env={}, capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in done.stderr
    assert "definitely lost: 0" in done.stderr or "All heap blocks were freed" in done.stderr
