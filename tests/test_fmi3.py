"""The FMI 3.0 builds of the native units (fmus/fmi3/): valid, bit-identical to the FMI 2.0 native units
alone and through our master, FMU state replay, refused states and inputs with fmi3Error and a message,
valgrind clean."""

from __future__ import annotations

import math
import os
import shutil
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from controller_fmu.variables import CONTROLLER_VARIABLES
from fmu_common.build.fmi3 import fmi3_type
from orchestrator.master import run
from orchestrator.scenario import load_scenario
from plant_fmu.variables import PLANT_VARIABLES

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def fmi3_dir(tmp_path_factory) -> Path:
    from controller_fmu.build.native import build_native_fmi3 as controller
    from fmu_common.build.native import NativeSkipped
    from plant_fmu.build.native_fmu import build_native_fmi3 as plant
    out = tmp_path_factory.mktemp("fmus3")
    try:
        controller(out)
        plant(out)
    except NativeSkipped as exc:
        pytest.skip(f"FMI 3.0 units not buildable here: {exc}")
    return out / "fmi3"


@pytest.fixture(scope="module")
def controller3(fmi3_dir) -> Path:
    return fmi3_dir / "Controller8080.fmu"


@pytest.fixture(scope="module")
def plant3(fmi3_dir) -> Path:
    return fmi3_dir / "SubmarinePlant.fmu"


class Unit:
    """An FMI 3.0 unit instantiated through fmpy's FMU3Slave, keeping its log."""

    def __init__(self, fmu: Path, folder: Path, name: str = "unit"):
        self.md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self.slave = FMU3Slave(guid=self.md.guid, unzipDirectory=extract(str(fmu), str(folder)),
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.slave.instantiate(logMessage=self._log)

    def _log(self, environment, status, category, message):
        self.messages.append((int(status), message.decode()))

    def start(self):
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()

    def floats(self, names):
        return self.slave.getFloat64([self.vr[n] for n in names])

    def refused(self, call, *args) -> str:
        """Make a call that must fail with fmi3Error; the message it logged."""
        self.messages.clear()
        with pytest.raises(FMICallException) as info:
            call(*args)
        assert info.value.status == 3, info.value
        assert self.messages and self.messages[-1][0] == 3, self.messages
        return self.messages[-1][1]

    def close(self):
        self.slave.freeInstance()


@pytest.fixture
def unit(tmp_path):
    opened = []

    def open_unit(fmu, name="unit"):
        u = Unit(fmu, tmp_path / f"{name}-{len(opened)}", name)
        opened.append(u)
        return u
    yield open_unit
    for u in opened:
        u.close()


# ----- the build -----

def test_each_unit_is_valid_fmi3_with_the_8080_widths(controller3, plant3):
    for fmu, table in ((controller3, CONTROLLER_VARIABLES), (plant3, PLANT_VARIABLES)):
        assert validate_fmu(str(fmu)) == []
        md = read_model_description(str(fmu))
        assert md.fmiVersion == "3.0"
        declared = {v.name: v.type for v in md.modelVariables if v.name != "gain_table"}
        assert declared == {**{v.name: fmi3_type(v) for v in table}, "time": "Float64"}
    types = {v.name: v.type for v in read_model_description(str(controller3)).modelVariables}
    assert [types[n] for n in ("adc_depth", "dac_stern", "cycles", "clamp_flags", "table_index")] == [
        "UInt16", "UInt16", "UInt64", "UInt16", "UInt8"]
    cs = read_model_description(str(controller3)).coSimulation
    assert float(cs.fixedInternalStepSize) == 0.5
    gains = next(v for v in read_model_description(str(controller3)).modelVariables if v.name == "gain_table")
    assert (gains.type, gains.causality, gains.variability, gains.shape) == (
        "Float64", "parameter", "fixed", (18, 5, 5, 4, 2))
    assert read_model_description(str(plant3)).coSimulation.fixedInternalStepSize is None


@pytest.mark.skipif(shutil.which("nm") is None, reason="nm not installed")
def test_each_binary_exports_the_fmi3_functions_only(controller3, plant3, tmp_path):
    for fmu in (controller3, plant3):
        folder = Path(extract(str(fmu), str(tmp_path / fmu.stem)))
        binary = folder / "binaries" / "x86_64-linux" / f"{fmu.stem}.so"
        done = subprocess.run(["nm", "-D", "--defined-only", str(binary)], capture_output=True, text=True, check=True)
        exported = {line.split()[-1] for line in done.stdout.splitlines() if " T " in line}
        assert "fmi3DoStep" in exported and "fmi3InstantiateCoSimulation" in exported
        assert all(name.startswith("fmi3") for name in exported), exported


def test_the_sources_in_each_fmu_build_a_working_binary_from_its_build_description(controller3, plant3, tmp_path):
    """sources/buildDescription.xml is complete: a user with only the FMU compiles a binary that gives the
    shipped one's outputs."""
    import xml.etree.ElementTree as ET
    import zipfile
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    cxx = shutil.which(os.environ.get("CXX", "g++")) or shutil.which("c++")
    if cc is None or cxx is None:
        pytest.skip("no C and C++ compiler")
    for fmu in (controller3, plant3):
        folder = tmp_path / fmu.stem
        with zipfile.ZipFile(fmu) as z:
            z.extractall(folder)
        src = folder / "sources"
        objects = []
        for source_set in ET.parse(src / "buildDescription.xml").iter("SourceFileSet"):
            compiler = [cxx, "-std=c++17"] if source_set.get("language").startswith("C++") else [cc, "-std=c99"]
            for f in source_set.iter("SourceFile"):
                obj = folder / (Path(f.get("name")).name + ".o")   # generated/x.c -> x.c.o
                subprocess.run([*compiler, "-O2", "-fPIC", "-ffp-contract=off", "-fvisibility=hidden", "-I", str(src),
                                "-c", str(src / f.get("name")), "-o", str(obj)], check=True, capture_output=True)
                objects.append(str(obj))
        binary = folder / "binaries" / "x86_64-linux" / f"{fmu.stem}.so"
        binary.unlink()
        subprocess.run([cxx, "-shared", "-o", str(binary), *objects, "-lm"], check=True, capture_output=True)
        rebuilt = tmp_path / f"rebuilt-{fmu.name}"
        with zipfile.ZipFile(rebuilt, "w") as z:
            for p in folder.rglob("*"):
                if p.is_file() and p.suffix != ".o":
                    z.write(p, p.relative_to(folder))
        options = dict(stop_time=20.0, output_interval=0.5, input=_ramp_inputs() if fmu == controller3 else _orders())
        _same_columns(simulate_fmu(str(fmu), **options), simulate_fmu(str(rebuilt), **options))


# ----- alone, against the FMI 2.0 native unit -----

def _same_columns(a, b):
    assert sorted(a.dtype.names) == sorted(b.dtype.names)   # fmpy orders the columns by type
    for name in a.dtype.names:
        assert np.array_equal(a[name].astype(float), b[name].astype(float)), name


def test_controller_alone_is_bit_identical_to_the_fmi2_native_controller(controller3, native_fmu):
    t = np.arange(0.0, 60.5, 0.5)
    # a depth ramp and a pitch wobble through every A/D path
    inputs = np.array(list(zip(t, 30.48 + 0.2 * t, 0.01 * np.sin(t / 7.0))),
                      dtype=[("time", float), ("depth", float), ("pitch", float)])
    options = dict(stop_time=60.0, output_interval=0.5, input=inputs)
    b = simulate_fmu(str(controller3), **options)
    _same_columns(simulate_fmu(str(native_fmu), **options), b)
    assert b["adc_depth"].dtype == np.uint16 and b["cycles"].dtype == np.uint64
    assert b["cycles"].max() > 0


def _orders():
    """Stern planes 5 deg from 5 s to 60 s."""
    t = np.arange(0.0, 121.0, 1.0)
    return np.array([(x, 0.087 if 5 <= x < 60 else 0.0) for x in t],
                    dtype=[("time", float), ("stern_plane_order", float)])


@pytest.mark.parametrize("start_values", [{}, {"sea_state": 4, "depth_noise": 0.05, "pitch_noise": 0.002}],
                         ids=["calm", "sea-state-4"])
def test_plant_alone_is_bit_identical_to_the_fmi2_native_plant(plant3, native_plant_fmu, start_values):
    options = dict(stop_time=120.0, output_interval=0.5, input=_orders(), start_values=start_values)
    a = simulate_fmu(str(native_plant_fmu), **options)
    _same_columns(a, simulate_fmu(str(plant3), **options))
    assert np.ptp(a["depth"]) > 0.1


def _ballast_orders():
    """Every variable-weight input and a jam (docs/plant.md "Variable weight"), one after another."""
    t = np.arange(0.0, 121.0, 1.0)
    return np.array([(x, 0.087 if x >= 5 else 0.0, 1.0 if 5 <= x < 50 else -0.5, -1.0 if x < 30 else 0.4,
                      300.0 if 20 <= x < 60 else 0.0, bool(40 <= x < 70), bool(10 <= x < 30)) for x in t],
                    dtype=[("time", float), ("stern_plane_order", float), ("trim_pump_order", float),
                           ("ballast_pump_order", float), ("flooding_rate", float), ("main_ballast_blow", bool),
                           ("stern_plane_jammed", bool)])


def test_the_plants_variable_weight_is_bit_identical_to_the_fmi2_native_plant(plant3, native_plant_fmu):
    options = dict(stop_time=120.0, output_interval=0.5, input=_ballast_orders(),
                   start_values={"initial_excess_weight": 1e5, "initial_excess_moment": -2e6})
    a = simulate_fmu(str(native_plant_fmu), **options)
    _same_columns(a, simulate_fmu(str(plant3), **options))
    assert a["main_ballast_water"][-1] < a["main_ballast_water"][0] and a["flooded_water"][-1] > 0.0


# ----- FMU state -----

def _six_steps(u: Unit, start: int, h: float, watched) -> list:
    got = []
    for k in range(start, start + 6):
        u.slave.doStep(k * h, h)
        got.append(u.floats(watched))
    return got


def test_state_get_set_and_serialized_replay_are_bit_identical(controller3, plant3, unit):
    for fmu, inputs, watched in ((controller3, {"depth": 31.0}, ("stern_plane_order", "bow_plane_order")),
                                 (plant3, {"stern_plane_order": 0.1}, ("depth", "pitch", "w"))):
        first = unit(fmu, "first")
        h = 0.5
        first.start()
        first.slave.setFloat64([first.vr[n] for n in inputs], list(inputs.values()))
        for k in range(6):
            first.slave.doStep(k * h, h)
        state = first.slave.getFMUState()
        blob = first.slave.serializeFMUState(state)
        reference = _six_steps(first, 6, h, watched)
        first.slave.setFMUState(state)                     # the same instance rolled back
        assert _six_steps(first, 6, h, watched) == reference
        other = unit(fmu, "other")                         # a fresh instance, never initialised
        restored = other.slave.deserializeFMUState(blob)
        other.slave.setFMUState(restored)
        assert _six_steps(other, 6, h, watched) == reference
        assert other.floats(["time"]) == [12 * h]          # the time came with the state
        first.slave.freeFMUState(state)
        other.slave.freeFMUState(restored)


def test_fmi2_and_foreign_states_are_refused(controller3, plant3, native_fmu, unit, tmp_path):
    controller = unit(controller3, "controller")
    plant = unit(plant3, "plant")
    plant.start()
    md2 = read_model_description(str(native_fmu))
    fmi2 = FMU2Slave(guid=md2.guid, unzipDirectory=extract(str(native_fmu), str(tmp_path / "fmi2")),
                     modelIdentifier="Controller8080", instanceName="fmi2")
    fmi2.instantiate()
    try:
        fmi2.setupExperiment(startTime=0.0)
        fmi2.enterInitializationMode()
        fmi2.exitInitializationMode()
        fmi2_state = fmi2.getFMUState()
        fmi2_blob = fmi2.serializeFMUState(fmi2_state)
        said = controller.refused(controller.slave.setFMUState, fmi2_state)   # a 2.0 handle
        assert said == "fmi3SetFMUState: not an FMI 3.0 FMU state of Controller8080"
        fmi2.freeFMUState(fmi2_state)
    finally:
        fmi2.terminate()
        fmi2.freeInstance()
    said = controller.refused(controller.slave.deserializeFMUState, fmi2_blob)
    assert "no serialized FMI 3.0 state of this Controller8080 build" in said and "FMI 2.0 state" in said
    plant_state = plant.slave.getFMUState()
    plant_blob = plant.slave.serializeFMUState(plant_state)
    said = controller.refused(controller.slave.deserializeFMUState, plant_blob)
    assert "no serialized FMI 3.0 state of this Controller8080 build" in said
    said = controller.refused(controller.slave.setFMUState, plant_state)     # another model's handle
    assert said == "fmi3SetFMUState: not an FMI 3.0 FMU state of Controller8080"
    said = plant.refused(plant.slave.deserializeFMUState, plant_blob[:-1])
    assert "damaged or truncated" in said
    said = plant.refused(plant.slave.deserializeFMUState, plant_blob + b"\0")
    assert "damaged or truncated" in said
    plant.slave.freeFMUState(plant_state)


def _value_offsets(u: Unit, n_table: int) -> dict[str, tuple[int, int]]:
    """Where each table variable's value sits in u's serialized state (fmi3_glue.c's format, documented
    there): (offset, size) by name. Strings hold their start values (these tests set none)."""
    md = u.md
    at = 8 + 4 + len(md.coSimulation.modelIdentifier) + 4 + len(md.guid) + 8 + 4 + 8 + 4 + 4 + 8
    offsets = {}
    for v in sorted(md.modelVariables, key=lambda v: v.valueReference)[:n_table]:
        size = 8 if v.type == "Float64" else 4 + len(v.start or "") if v.type == "String" else 4
        offsets[v.name] = (at, size)
        at += size
    return offsets


@pytest.mark.parametrize("name, forged, said", [
    ("stern_plane_order", struct.pack("<d", math.nan), "input 'stern_plane_order' must be finite"),
    ("stern_plane_order", struct.pack("<d", 1e6), "input 'stern_plane_order' = 1000000 rad is above its maximum"),
    ("plane_limits", struct.pack("<i", 7), "parameter 'plane_limits' = 7 is neither 0 (false) nor 1 (true)"),
    ("initial_depth", struct.pack("<d", -1e9), "parameter 'initial_depth' = -1000000000 m is below its minimum"),
])
def test_a_forged_state_is_refused_naming_the_variable(plant3, unit, name, forged, said):
    """The values of a deserialized state pass the checks they passed on their way in (as in FMI 2.0)."""
    plant = unit(plant3, "plant")
    plant.start()
    state = plant.slave.getFMUState()
    blob = bytearray(plant.slave.serializeFMUState(state))
    plant.slave.freeFMUState(state)
    at, size = _value_offsets(plant, len(PLANT_VARIABLES))[name]
    assert size == len(forged)
    plant.slave.deserializeFMUState(bytes(blob))             # the genuine bytes load
    blob[at:at + size] = forged
    message = plant.refused(plant.slave.deserializeFMUState, bytes(blob))
    assert said in message and "forged or damaged" in message, message


def test_a_state_of_another_build_with_the_same_token_is_refused(plant3, unit):
    plant = unit(plant3, "plant")
    plant.start()
    state = plant.slave.getFMUState()
    blob = bytearray(plant.slave.serializeFMUState(state))
    plant.slave.freeFMUState(state)
    tag_at = 8 + 4 + len("SubmarinePlant") + 4 + len(plant.md.guid)
    blob[tag_at] ^= 1                                        # another variable table would give another tag
    assert "a state of another build of SubmarinePlant" in plant.refused(plant.slave.deserializeFMUState, bytes(blob))


# ----- refused calls -----

def test_bad_inputs_and_calls_are_refused_with_fmi3error_and_a_message(controller3, plant3, unit):
    c = unit(controller3, "controller")
    depth = c.vr["depth"]
    said = c.refused(c.slave.setFloat64, [depth], [math.nan])
    assert said == "fmi3SetFloat64: input 'depth' must be finite, got nan; value refused, 'depth' keeps 30.48"
    assert c.slave.getFloat64([depth]) == [30.48]
    said = c.refused(c.slave.setFloat64, [depth], [-1e308])
    assert "is below its minimum" in said
    assert "is an output" in c.refused(c.slave.setUInt16, [c.vr["adc_depth"]], [1])
    assert "no Float64 variable has value reference" in c.refused(c.slave.getFloat64, [c.vr["adc_depth"]])
    assert "no UInt16 variable" in c.refused(c.slave.getUInt16, [c.vr["cycles"]])
    assert "not allowed in instantiated" in c.refused(c.slave.doStep, 0.0, 0.5)
    c.start()
    said = c.refused(c.slave.doStep, 0.0, 0.25)
    assert said.startswith("fmi3DoStep at t = 0 s: communication step 0.25 s differs from sample_period 0.5 s")
    said = c.refused(c.slave.setFloat64, [c.vr["sample_period"]], [0.1])
    assert said == "fmi3SetFloat64: parameter 'sample_period' is fixed: set it before fmi3ExitInitializationMode"
    assert "Co-Simulation FMU without event mode" in c.refused(c.slave.enterEventMode)

    p = unit(plant3, "plant")
    p.slave.setFloat64([p.vr["initial_speed"]], [40.0])        # a parameter: checked at exit
    p.slave.enterInitializationMode()
    said = p.refused(p.slave.exitInitializationMode)
    assert said == "fmi3ExitInitializationMode: parameter 'initial_speed' = 40 m/s is above its maximum 30 m/s"
    assert "fmi3ExitInitializationMode failed" in p.refused(p.slave.doStep, 0.0, 0.5)
    p.slave.reset()
    p.slave.setString([p.vr["vehicle"]], ["no-such-boat"])
    p.slave.enterInitializationMode()
    assert "vehicle 'no-such-boat'" in p.refused(p.slave.exitInitializationMode)
    p.slave.reset()
    p.start()
    assert "must be finite and positive" in p.refused(p.slave.doStep, 0.0, -1.0)


def test_event_mode_and_a_foreign_token_are_refused_at_instantiation(controller3, tmp_path):
    md = read_model_description(str(controller3))
    messages = []
    slave = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(controller3), str(tmp_path / "c")),
                      modelIdentifier="Controller8080", instanceName="c")
    with pytest.raises(Exception, match="Failed to instantiate"):
        slave.instantiate(eventModeUsed=True, logMessage=lambda e, s, c, m: messages.append(m.decode()))
    assert messages == ["fmi3InstantiateCoSimulation: Controller8080 has no event mode (hasEventMode is false)"]
    slave.guid = "{00000000-0000-0000-0000-000000000000}"
    with pytest.raises(Exception, match="Failed to instantiate"):
        slave.instantiate(logMessage=lambda e, s, c, m: messages.append(m.decode()))
    assert "is not this binary's" in messages[-1]
    slave.freeLibrary()


# ----- the gain table as an array parameter -----

def _ramp_inputs():
    t = np.arange(0.0, 60.5, 0.5)
    return np.array(list(zip(t, 30.48 + 0.2 * t, 0.01 * np.sin(t / 7.0))),
                    dtype=[("time", float), ("depth", float), ("pitch", float)])


def test_a_gain_table_set_as_start_value_runs_the_firmware_on_it(controller3, native_fmu):
    from controller_fmu import channels as ch
    from controller_fmu.build.roms import table_for
    options = dict(stop_time=60.0, output_interval=0.5, input=_ramp_inputs())
    thesis, full = (table_for(v).measured_gains() for v in (ch.GainVariant.THESIS, ch.GainVariant.FULL))
    thesis_rom = simulate_fmu(str(native_fmu), **options)
    full_rom = simulate_fmu(str(native_fmu), start_values={"gains": "full"}, **options)
    assert not np.array_equal(thesis_rom["stern_plane_order"], full_rom["stern_plane_order"])
    # the 'full' table on the 'thesis' ROM: what the 'full' ROM gives, so the rounding is the ROM build's
    got = simulate_fmu(str(controller3), start_values={"gain_table": full.reshape(-1)}, **options)
    _same_columns(full_rom, got)
    got = simulate_fmu(str(controller3), start_values={"gain_table": thesis.reshape(-1)}, **options)
    _same_columns(thesis_rom, got)


def test_the_gains_cli_writes_start_values_that_run_the_firmware_on_its_table(controller3, native_fmu, tmp_path,
                                                                             capsys):
    """`gains --variant full --fmi3-start-values F`: F as fmpy takes it (the text of --start-values) makes the
    FMI 3.0 controller on its 'thesis' ROM give the 'full' ROM's outputs."""
    from controller_fmu.design.gains import main
    values = tmp_path / "full.txt"
    assert main(["--variant", "full", "--out", str(tmp_path / "full.json"), "--fmi3-start-values", str(values)]) == 0
    assert f"wrote {values}: gain_table start value (3600 numbers)" in capsys.readouterr().out
    options = dict(stop_time=60.0, output_interval=0.5, input=_ramp_inputs())
    full_rom = simulate_fmu(str(native_fmu), start_values={"gains": "full"}, **options)
    _same_columns(full_rom, simulate_fmu(str(controller3), start_values={"gain_table": values.read_text()},
                                         **options))
    assert main(["--out", str(tmp_path / "t.json"), "--fmi3-start-values", str(tmp_path / "full.json" / "x")]) == 2
    assert capsys.readouterr().err.startswith(f"gains: error: --fmi3-start-values {tmp_path / 'full.json' / 'x'}: "
                                              "cannot write there")


def test_a_gain_table_that_does_not_fit_fp24_is_refused_naming_the_entry(controller3, unit):
    from controller_fmu import channels as ch
    from controller_fmu.build.roms import table_for
    table = table_for(ch.GainVariant.THESIS).measured_gains().copy()
    table[2, 0, 1, 3, 1] = 1e30
    c = unit(controller3, "controller")
    gains = c.vr["gain_table"]
    c.slave.setFloat64([gains], list(table.reshape(-1)))
    c.slave.enterInitializationMode()
    said = c.refused(c.slave.exitInitializationMode)
    assert said.startswith("fmi3ExitInitializationMode: parameter 'gain_table': FF(3, 1, 2, 4, 2) = 1e+30 gives the "
                           "ROM gain 2.56")
    assert "does not fit the 8080's fp24" in said
    c.slave.reset()
    table[2, 0, 1, 3, 1] = math.nan
    said = c.refused(c.slave.setFloat64, [gains], list(table.reshape(-1)))
    assert "value 416 of 3600 (row-major) must be finite, got nan" in said
    said = c.refused(c.slave.setFloat64, [gains], [1.0])
    assert said == "fmi3SetFloat64: 1 values for value references that take 3600"
    c.start()
    assert "'gain_table' is fixed" in c.refused(c.slave.setFloat64, [gains], list(table.reshape(-1)))


def test_a_gain_table_with_computed_gains_is_refused_as_that_rom_has_no_table(controller3, unit):
    """gain_source = "computed" runs a control ROM without a gain table (gain_window.asm): a gain_table set
    would land on its code, so it is refused by name; not set, the computed ROM runs."""
    from controller_fmu import channels as ch
    from controller_fmu.build.roms import table_for
    table = table_for(ch.GainVariant.THESIS).measured_gains()
    c = unit(controller3, "controller")
    c.slave.setFloat64([c.vr["gain_table"]], list(table.reshape(-1)))
    c.slave.setString([c.vr["gain_source"]], ["computed"])
    c.slave.enterInitializationMode()
    said = c.refused(c.slave.exitInitializationMode)
    assert "'gain_table'" in said and "'gain_source' = 'computed'" in said and "no gain table" in said
    c.slave.reset()
    c.slave.setString([c.vr["gain_source"]], ["computed"])
    c.start()
    c.slave.doStep(0.0, 0.5)


def test_a_gain_table_set_through_our_master_runs_the_firmware_on_it(controller3, native_fmu):
    """FmuInstance.initialize(parameters={"gain_table": array}) on the 'thesis' ROM gives the 'full' ROM's
    orders; a table of the wrong size is an FmuCallError naming the variable and the FMU's reason."""
    from controller_fmu import channels as ch
    from controller_fmu.build.roms import table_for
    from orchestrator.fmu_instance import FmuCallError, FmuInstance
    full = table_for(ch.GainVariant.FULL).measured_gains()
    orders = []
    for fmu, parameters in ((native_fmu, {"gains": "full"}), (controller3, {"gain_table": full}),
                            (controller3, None)):
        with FmuInstance(fmu, "controller") as c:
            c.initialize(0.0, 30.0, parameters)
            write, read = c.writer(["depth", "pitch"]), c.reader(["stern_plane_order", "bow_plane_order"])
            got = []
            for n in range(60):
                write([30.48 + 0.2 * n, 0.01 * math.sin(n / 7.0)])
                c.do_step(n * 0.5, 0.5)
                got.append(read())
            orders.append(got)
    assert orders[1] == orders[0]            # bit for bit: Python floats compared exactly
    assert orders[2] != orders[0]            # the thesis table gives other orders
    with FmuInstance(controller3, "controller") as c:
        with pytest.raises(FmuCallError) as info:
            c.initialize(0.0, 30.0, {"gain_table": full.reshape(-1)[:10]})
    assert str(info.value).startswith("controller: setFloat64(gain_table) at t = 0 s failed")
    assert "10 values for value references that take 3600" in str(info.value)


@pytest.mark.parametrize("second", ["thesis-depth-60ft", "depth-60ft-ss4"])
def test_a_reset_fmi3_pair_runs_the_next_scenario_bit_identical_to_fresh_instances(plant3, controller3, second):
    from dataclasses import replace

    from orchestrator.fmu_instance import FmuInstance
    from orchestrator.master import run_instances
    first, scenario = (replace(load_scenario(n), duration=d) for n, d in (("thesis-turn", 80.0), (second, 130.0)))
    fresh = run(scenario, plant3, controller3)
    with FmuInstance(plant3, "plant") as p, FmuInstance(controller3, "controller") as c:
        run_instances(first, p, c)
        p.reset()
        c.reset()
        reused = run_instances(scenario, p, c)
    assert reused.signals.keys() == fresh.signals.keys()
    for name, values in fresh.signals.items():
        assert np.array_equal(reused[name], values), name


# ----- valgrind -----

@pytest.fixture(scope="module")
def fmi3_host(tmp_path_factory) -> Path:
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    from fmu_common.build.native import fmi_headers
    exe = tmp_path_factory.mktemp("host3") / "fmi3_host"
    subprocess.run([cc, "-O1", "-g", "-Wall", "-I", str(fmi_headers()), "-o", str(exe),
                    str(ROOT / "tests" / "fmi3_host.c"), "-ldl", "-lm"], check=True, capture_output=True, text=True)
    return exe


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")
@pytest.mark.parametrize("which, input_name, parameter, steps",
                         [("controller", "depth", "sample_period", 12), ("plant", "command_speed", "initial_speed", 20)])
def test_valgrind_finds_no_leak_and_no_invalid_access(controller3, plant3, fmi3_host, tmp_path, which, input_name,
                                                     parameter, steps):
    fmu = controller3 if which == "controller" else plant3
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    # the controller's gain table set (to its start): the glue's arrays and the model's fp24 loader run too
    array = [str(vr["gain_table"]), str(18 * 5 * 5 * 4 * 2)] if which == "controller" else []
    folder = Path(extract(str(fmu), str(tmp_path / which)))
    binary = folder / "binaries" / "x86_64-linux" / f"{md.coSimulation.modelIdentifier}.so"
    done = subprocess.run(["valgrind", "--error-exitcode=1", "--leak-check=full", "--errors-for-leak-kinds=all",
                           str(fmi3_host), str(binary), md.guid, str(folder / "resources") + "/", "0.5", str(steps),
                           str(vr[input_name]), str(vr[parameter]), *array], env={}, capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in done.stderr
    assert "definitely lost: 0" in done.stderr or "All heap blocks were freed" in done.stderr
    assert f"input '{input_name}' must be finite, got nan" in done.stderr   # the refused paths did run


# ----- through our master -----

@pytest.mark.parametrize("scenario", ["thesis-depth-60ft", "thesis-speed-change", "thesis-turn", "depth-60ft-ss4"])
def test_the_fmi3_pair_through_our_master_is_bit_identical_to_the_fmi2_native_pair(
        plant3, controller3, native_plant_fmu, native_fmu, scenario):
    sc = load_scenario(scenario)
    reference = run(sc, native_plant_fmu, native_fmu)
    for plant, controller in ((plant3, controller3), (plant3, native_fmu), (native_plant_fmu, controller3)):
        got = run(sc, plant, controller)
        assert got.signals.keys() == reference.signals.keys()
        for name, values in reference.signals.items():
            assert np.array_equal(got.signals[name], values), (plant.parent.name, controller.parent.name, name)
    assert max(np.ptp(v) for k, v in reference.signals.items() if k.startswith("plant.")) > 0.1   # a manoeuvre


def test_a_refusal_through_our_master_names_the_fmu_the_call_and_the_fmus_message(plant3, controller3):
    from orchestrator.fmu_instance import FmuCallError
    from orchestrator.scenario import parse_toml
    sc = parse_toml('[scenario]\nname = "short"\ndescription = "d"\nduration_s = 5.0\nsample_period_s = 0.5\n'
                    '[initial]\ndepth_ft = 100.0\nspeed_ftps = 25.34\n[plant]\ninitial_speed = 40.0\n', "s.toml")
    with pytest.raises(FmuCallError) as info:
        run(sc, plant3, controller3)
    assert str(info.value) == ("plant: exitInitializationMode at t = 0 s failed (fmi3ExitInitializationMode failed "
                               "with status 3 (error).): fmi3ExitInitializationMode: parameter 'initial_speed' = 40 "
                               "m/s is above its maximum 30 m/s")


def test_the_commands_default_to_the_fastest_pair_built_and_name_it_first(plant3, controller3, native_plant_fmu,
                                                                          native_fmu, fmu_dir, tmp_path, capsys,
                                                                          monkeypatch):
    """run without --plant / --controller: the native FMI 2.0 pair if built, else the FMI 3.0 pair, else the
    pythonfmu pair (orchestrator/__main__.py BUILT_PAIRS); the first line says which; the numbers are the same."""
    import shutil as sh

    from orchestrator.__main__ import main
    monkeypatch.chdir(tmp_path)
    (tmp_path / "fmus" / "fmi3").mkdir(parents=True)
    for fmu in (fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu"):
        sh.copy(fmu, tmp_path / "fmus")
    csvs = []
    for label, pair in (("pythonfmu pair", None), ("FMI 3.0 pair", (plant3, controller3)),
                        ("native FMI 2.0 pair", (native_plant_fmu, native_fmu))):
        if pair is not None:
            folder = tmp_path / "fmus" / pair[0].parent.name
            folder.mkdir(exist_ok=True)
            for fmu in pair:
                sh.copy(fmu, folder)
        out = tmp_path / label.replace(" ", "-")
        assert main(["run", "thesis-depth-60ft", "--duration", "30", "--no-plots", "--out", str(out)]) == 0
        first = capsys.readouterr().out.splitlines()[0]
        assert first.startswith("pair: fmus/") and first.endswith(f"(the {label}, the fastest one built)"), first
        csvs.append((out / "thesis-depth-60ft.csv").read_text())
    assert csvs[0] == csvs[1] == csvs[2]
    # given, they still choose (here a mixed pair)
    assert main(["run", "thesis-depth-60ft", "--duration", "30", "--no-plots", "--out", str(tmp_path / "given"),
                 "--plant", str(plant3)]) == 0
    assert capsys.readouterr().out.splitlines()[0] == (f"pair: {plant3} + fmus/native/Controller8080.fmu "
                                                       "(--plant as given, the other from the native FMI 2.0 pair)")
