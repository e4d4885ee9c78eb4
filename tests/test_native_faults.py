"""The native FMUs refuse what is not theirs and what they could never be in (docs/fmi-behaviour.md, "Native
FMUs"): the other native FMU's state or instance, a state of another build, serialized bytes with forged values,
truncated or with trailing bytes; each is fmi2Error with a message, and the instance goes on as before. Then the
FMI call sequences, state round trips and all of these faults from a C host (tests/native_faults_host.c), also
with both FMUs and the host built with -fsanitize=address,undefined (SANITIZER_FLAGS), where any invalid
access, leak or undefined behaviour fails the test."""

from __future__ import annotations

import math
import os
import shutil
import struct
import subprocess
import zipfile
from ctypes import byref, c_double, c_size_t
from pathlib import Path

import pytest
from fmpy.fmi2 import fmi2FMUstate, fmi2ValueReference

from _fmi_slave import LoggingSlave
from controller_fmu.variables import CONTROLLER_VARIABLES
from fmu_common.variables import Kind
from plant_fmu.variables import PLANT_VARIABLES

ROOT = Path(__file__).resolve().parent.parent


class Controller(LoggingSlave):
    table = CONTROLLER_VARIABLES


class Plant(LoggingSlave):
    table = PLANT_VARIABLES


def _refused(call) -> None:
    """`call` returns fmi2Error (fmpy raises, naming the status)."""
    with pytest.raises(Exception, match=r"status 3 \(error\)"):
        call()


def _started(cls, fmu: Path, name: str, steps: int = 2):
    s = cls(fmu, name)
    s.start()
    for k in range(steps):
        s.step(0.5 * k)
    return s


# --- the other native FMU's handles -------------------------------------------------------------------------

@pytest.fixture
def pair(native_fmu, native_plant_fmu):
    """A started controller and a started plant, freed afterwards."""
    c, p = _started(Controller, native_fmu, "ctrl"), _started(Plant, native_plant_fmu, "plant")
    yield c, p
    c.free()
    p.free()


@pytest.mark.parametrize("owner_is_controller", [True, False], ids=["controller-state-to-plant",
                                                                    "plant-state-to-controller"])
def test_a_state_of_the_other_native_fmu_is_refused_by_every_state_call(pair, owner_is_controller):
    owner, other = pair if owner_is_controller else pair[::-1]
    state = owner.fmu.getFMUState()
    said = "the FMU state was made by another FMU or another build"
    _refused(lambda: other.fmu.setFMUState(state))
    assert said in other.messages[-1]
    _refused(lambda: other.fmu.freeFMUState(state))
    _refused(lambda: other.fmu.serializeFMUState(state))   # fmi2SerializedFMUstateSize refuses first
    handle = state.value
    _refused(lambda: other.fmu.fmi2GetFMUstate(other.fmu.component, byref(state)))   # "overwrite" it
    own = other.fmu.getFMUState()
    blob = other.fmu.serializeFMUState(own)
    _refused(lambda: other.fmu.deSerializeFMUstate(blob, state))       # "re-use" it
    assert state.value == handle and all(said in m for m in other.messages[-4:])
    # both go on: the other steps, the owner takes its state back and frees it
    other.fmu.freeFMUState(own)
    other.step(1.0)
    owner.fmu.setFMUState(state)
    owner.step(1.0)
    owner.fmu.freeFMUState(state)


def test_an_instance_of_the_other_native_fmu_is_refused_by_every_call(pair, native_fmu):
    c, p = pair
    twin = _started(Controller, native_fmu, "twin")
    foreign = c.fmu.component            # the controller's instance, handed to the plant's library
    value, size, state = c_double(1.0), c_size_t(), fmi2FMUstate()
    refs = (fmi2ValueReference * 1)(0)
    calls = {
        "fmi2DoStep": lambda: p.fmu.fmi2DoStep(foreign, 1.0, 0.5, 1),
        "fmi2SetReal": lambda: p.fmu.fmi2SetReal(foreign, refs, 1, byref(value)),
        "fmi2GetReal": lambda: p.fmu.fmi2GetReal(foreign, refs, 1, byref(value)),
        "fmi2GetFMUstate": lambda: p.fmu.fmi2GetFMUstate(foreign, byref(state)),
        "fmi2SerializedFMUstateSize": lambda: p.fmu.fmi2SerializedFMUstateSize(foreign, state, byref(size)),
        "fmi2Reset": lambda: p.fmu.fmi2Reset(foreign),
        "fmi2Terminate": lambda: p.fmu.fmi2Terminate(foreign),
        "fmi2EnterInitializationMode": lambda: p.fmu.fmi2EnterInitializationMode(foreign),
    }
    for name, call in calls.items():
        _refused(call)
        # told through the controller's own logger, naming both FMUs
        assert c.messages[-1].startswith(f"{name}: the component 'ctrl' is an instance of Controller8080"), \
            c.messages[-1]
        assert "not of this SubmarinePlant" in c.messages[-1]
    p.fmu.fmi2FreeInstance(foreign)      # must free nothing of the controller's
    assert "fmi2FreeInstance: the component 'ctrl' is an instance of Controller8080" in c.messages[-1]
    assert state.value is None
    for x in (c, twin):                  # the controller is whole, in step mode and as its twin
        x.set(depth=40.0)
        x.step(1.0)
    assert c.outputs() == twin.outputs()
    p.step(1.0)
    twin.free()


# --- another build of the same model ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def other_controller_build(tmp_path_factory, native_fmu) -> Path:
    """Controller8080 built at another version: same model and table, another GUID."""
    from controller_fmu.build.native import build_native
    return build_native(tmp_path_factory.mktemp("other-build"), version="0.0.0+other-build")


def test_a_state_of_another_build_of_the_same_model_is_refused(native_fmu, other_controller_build):
    here, there = _started(Controller, native_fmu, "here"), _started(Controller, other_controller_build, "there")
    assert here.fmu.guid != there.fmu.guid
    state = there.fmu.getFMUState()
    _refused(lambda: here.fmu.setFMUState(state))
    assert "made by another FMU or another build" in here.messages[-1]
    blob = there.fmu.serializeFMUState(state)
    _refused(lambda: here.fmu.deserializeFMUState(blob))
    assert "no serialized state of this Controller8080 build" in here.messages[-1]
    # the same GUID with another build tag (another variable table or state layout under one version)
    own = bytearray(here.fmu.serializeFMUState(here.fmu.getFMUState()))
    own[_layout(bytes(own), CONTROLLER_VARIABLES)["<build>"]] ^= 1
    _refused(lambda: here.fmu.deserializeFMUState(bytes(own)))
    assert "a state of another build of Controller8080 with this GUID" in here.messages[-1]
    there.fmu.freeFMUState(state)
    here.step(1.0)
    here.free()
    there.free()


# --- forged bytes ---------------------------------------------------------------------------------------------

def _layout(blob: bytes, table) -> dict[str, int]:
    """Where each header field and each variable's value sit in serialized state bytes (fmi2_glue.c's format:
    magic, GUID, build tag, counts, phase, init_failed, time, the values in table order, the model's bytes)."""
    at = {"<guid>": 12}
    (guid_length,) = struct.unpack_from("=I", blob, 8)
    at["<build>"] = 12 + guid_length
    at["<phase>"] = at["<build>"] + 8 + 4 + 8
    at["<time>"] = at["<phase>"] + 8
    offset = at["<time>"] + 8
    for v in table:
        at[v.name] = offset
        if v.kind is Kind.REAL:
            offset += 8
        elif v.kind is Kind.STRING:
            offset += 4 + struct.unpack_from("=I", blob, offset)[0]
        else:
            offset += 4
    at["<state>"] = offset
    (state_size,) = struct.unpack_from("=Q", blob, at["<build>"] + 8 + 4)
    assert offset + state_size == len(blob)      # the layout read is the whole of the bytes
    return at


def _forged(blob: bytes, table, field: str, value) -> bytes:
    at = _layout(blob, table)[field]
    kinds = {v.name: v.kind for v in table}
    form = "=d" if field in ("<time>", "<state>") or kinds.get(field) is Kind.REAL else "=i"
    out = bytearray(blob)
    struct.pack_into(form, out, at, value)
    return bytes(out)


@pytest.mark.parametrize("field, value, said", [
    ("depth", math.nan, "input 'depth' must be finite, got nan"),
    ("depth", 1e308, "input 'depth' = 1e+308 m is above its maximum 832282 m"),
    ("depth", -1e308, "input 'depth' = -1e+308 m is below its minimum -832307 m"),
    ("pitch", math.inf, "input 'pitch' must be finite, got inf"),
    ("ordered_depth", 1e9, "input 'ordered_depth' = 1000000000 m is above its maximum"),
    ("sample_period", 0.0, "parameter 'sample_period' = 0 s is below its minimum 0.001 s"),
    ("clock_frequency", math.nan, "parameter 'clock_frequency' must be finite, got nan"),
    ("exact_timing", 7, "parameter 'exact_timing' = 7 is neither 0 (false) nor 1 (true)"),
    ("overrun", -1, "output 'overrun' = -1 is neither 0 (false) nor 1 (true)"),
    ("<time>", math.nan, "its time nan is not finite"),
])
def test_forged_controller_bytes_are_refused_naming_what_is_wrong(native_fmu, field, value, said):
    s, reference = _started(Controller, native_fmu, "s"), _started(Controller, native_fmu, "ref")
    blob = s.fmu.serializeFMUState(s.fmu.getFMUState())
    forged = _forged(blob, CONTROLLER_VARIABLES, field, value)
    _refused(lambda: s.fmu.deserializeFMUState(forged))
    assert said in s.messages[-1] and "state refused" in s.messages[-1], s.messages[-1]
    # nothing changed: the instance steps as its twin (before the fix: fmi2OK, both orders -8 rad)
    for x in (s, reference):
        x.set(depth=40.0)
        x.step(1.0)
    assert s.outputs() == reference.outputs()
    s.free()
    reference.free()


@pytest.mark.parametrize("field, value, said", [
    ("command_speed", math.nan, "input 'command_speed' must be finite, got nan"),
    ("stern_plane_order", 1e308, "input 'stern_plane_order' = 1e+308 rad is above its maximum 10 rad"),
    ("initial_speed", 40.0, "parameter 'initial_speed' = 40 m/s is above its maximum 30 m/s"),
    ("integration_step", 0.0, "parameter 'integration_step' = 0 s is below its minimum 1.0000000000000001e-05 s"),
    ("sea_state", 99, "parameter 'sea_state' = 99 is outside 0..8"),
    ("plane_limits", 2, "parameter 'plane_limits' = 2 is neither 0 (false) nor 1 (true)"),
    ("<state>", math.nan, "plant state element 0 is nan, not finite"),
])
def test_forged_plant_bytes_are_refused_naming_what_is_wrong(native_plant_fmu, field, value, said):
    s, reference = _started(Plant, native_plant_fmu, "s"), _started(Plant, native_plant_fmu, "ref")
    blob = s.fmu.serializeFMUState(s.fmu.getFMUState())
    forged = _forged(blob, PLANT_VARIABLES, field, value)
    _refused(lambda: s.fmu.deserializeFMUState(forged))
    assert said in s.messages[-1] and "state refused" in s.messages[-1], s.messages[-1]
    for x in (s, reference):
        x.step(1.0)
    assert s.outputs() == reference.outputs()
    s.free()
    reference.free()


def test_a_state_in_initialisation_holds_parameters_as_set_real_takes_them(native_fmu):
    """Before exitInitializationMode a host may set any parameter value (it is checked there): a state taken
    then is taken back as it is, and exitInitializationMode refuses the value as it would have."""
    s = Controller(native_fmu, "init")
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.set(sample_period=0.0)
    blob = s.fmu.serializeFMUState(s.fmu.getFMUState())
    other = Controller(native_fmu, "other")
    other.fmu.setFMUState(other.fmu.deserializeFMUState(blob))
    _refused(other.fmu.exitInitializationMode)
    assert "parameter 'sample_period' = 0 s is below its minimum 0.001 s" in other.messages[-1]
    s.free()
    other.free()


# --- the C host, as built and under the sanitizers ------------------------------------------------------------

def _compiler() -> str:
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    return cc


def _faults_host(folder: Path, flags: tuple[str, ...] = ()) -> Path:
    from fmu_common.build.native import fmi_headers
    exe = folder / "native_faults_host"
    subprocess.run([_compiler(), "-O1", "-g", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off", *flags, "-I",
                    str(fmi_headers()), "-o", str(exe), str(ROOT / "tests" / "native_faults_host.c"), "-ldl",
                    "-lm"], check=True, capture_output=True, text=True)
    return exe


def _unzipped(fmu: Path, folder: Path) -> Path:
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    return folder


def _run_host(exe: Path, controller: Path, plant: Path, folder: Path, env: dict) -> subprocess.CompletedProcess:
    done = subprocess.run([str(exe), str(_unzipped(controller, folder / "ctrl")),
                           str(_unzipped(plant, folder / "plant"))], env=env, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert done.stdout.splitlines()[-1].endswith(" checks, 0 failed"), done.stdout[-3000:]
    return done


def test_the_c_host_sees_every_call_sequence_and_fault_handled(native_fmu, native_plant_fmu, tmp_path):
    done = _run_host(_faults_host(tmp_path), native_fmu, native_plant_fmu, tmp_path, env={})
    checks = int(done.stdout.splitlines()[-1].split()[0])
    assert checks > 5000
    # the byte flips reach both outcomes: refused, and accepted states that are then stepped
    for line in done.stdout.splitlines()[:-1]:
        accepted, of = (int(w) for w in line.split(":")[1].split()[0:3:2])
        assert 0 < accepted < of, line


@pytest.fixture(scope="module")
def sanitized_fmus(tmp_path_factory) -> tuple[Path, Path, tuple[str, ...]]:
    """Both native FMUs built by the native build code with SANITIZER_FLAGS (once per module), and the flags."""
    from controller_fmu.build import native as controller_native
    from fmu_common.build.native import SANITIZER_FLAGS, NativeSkipped
    from plant_fmu.build import native_fmu as plant_native
    out = tmp_path_factory.mktemp("sanitized")
    try:
        return (controller_native.build_native(out, sanitize=True), plant_native.build_native(out, sanitize=True),
                SANITIZER_FLAGS)
    except NativeSkipped as exc:
        pytest.skip(f"no sanitizer build here: {exc}")


SANITIZER_ENV = {"ASAN_OPTIONS": "detect_leaks=1:halt_on_error=1:abort_on_error=0",
                 "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"}


def test_the_call_sequences_and_faults_run_clean_under_address_and_undefined_sanitizers(sanitized_fmus, tmp_path):
    controller, plant, flags = sanitized_fmus
    for fmu in (controller, plant):      # really the sanitizer builds
        with zipfile.ZipFile(fmu) as z:
            binary = z.read(f"binaries/linux64/{fmu.stem}.so")
        assert b"libasan" in binary and b"libubsan" in binary, fmu
    done = _run_host(_faults_host(tmp_path, flags), controller, plant, tmp_path, env=SANITIZER_ENV)
    assert "Sanitizer" not in done.stderr and "runtime error" not in done.stderr, done.stderr[-3000:]


def test_the_closed_loop_runs_clean_under_the_sanitizers(sanitized_fmus, tmp_path):
    """tests/native_pair_host.c (the thesis depth change, Jacobi, with a state round trip) on the sanitizer build."""
    from fmu_common.build.native import fmi_headers
    controller, plant, flags = sanitized_fmus
    exe = tmp_path / "native_pair_host"
    subprocess.run([_compiler(), "-O1", "-g", "-ffp-contract=off", *flags, "-I", str(fmi_headers()), "-o", str(exe),
                    str(ROOT / "tests" / "native_pair_host.c"), "-ldl"], check=True, capture_output=True, text=True)
    done = subprocess.run([str(exe), str(_unzipped(plant, tmp_path / "plant")),
                           str(_unzipped(controller, tmp_path / "ctrl"))], env=SANITIZER_ENV, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-3000:]
    assert len(done.stdout.splitlines()) == 801
    assert "Sanitizer" not in done.stderr and "runtime error" not in done.stderr, done.stderr[-3000:]


def test_a_compiler_without_the_sanitizers_gives_the_reason_to_skip():
    from fmu_common.build.native import sanitizers_missing
    assert sanitizers_missing("false").startswith("false -fsanitize=address,undefined")   # it cannot compile
    assert "/no/such/cc" in sanitizers_missing("/no/such/cc")
