"""Every file a command or an FMU reads is read only if it is a regular file, and only up to a limit: a FIFO
would block forever, /dev/zero and /dev/urandom would fill the memory, a folder is no file. Each reader
refuses each of them with one line naming the file (fmu_common/files.py read_bounded and the FMUs' own
readers), and quickly: a reader that blocked or read without end would hit the timeout."""

import os
import subprocess
import sys
import threading
from contextlib import contextmanager, nullcontext
from pathlib import Path

import pytest

from controller_fmu.controller8080_fmu import MAX_ROM_IMAGE
from fmu_common.errors import InputError
from fmu_common.files import MAX_TEXT_INPUT, parse_toml, read_bounded, read_text
from orchestrator.connections import MapError, load_map
from orchestrator.fmu_instance import FmuCallError, FmuInstance
from orchestrator.scenario import MAX_EXTENDS, ScenarioError, load_scenario
from orchestrator.sweep import SpecError, load_spec
from plant_fmu.vehicle import MAX_VEHICLE_FILE, VehicleError, load_vehicle

ROOT = Path(__file__).resolve().parent.parent
KINDS = ["fifo", "zero", "urandom", "folder"]
DEEP = "a = " + "{ b = " * 2000 + "1" + " }" * 2000 + "\n"   # 2,000 inline tables inside one another


@pytest.fixture
def not_a_file(request, tmp_path) -> Path:
    kind = request.param
    if kind == "fifo":
        path = tmp_path / "pipe.toml"
        with _fifo(path):
            yield path
        return
    if kind == "folder":
        path = tmp_path / "folder.toml"
        path.mkdir()
        yield path
        return
    yield Path(f"/dev/{kind}")


@contextmanager
def _fifo(path: Path):
    """A FIFO nobody writes to: opening it to read would wait for ever. Should a reader block on it all the
    same, a writer opens it after 5 s, so the test fails (nothing refused) instead of hanging."""
    os.mkfifo(path)
    done = threading.Event()

    def unblock():
        if not done.wait(5.0):
            try:
                os.close(os.open(path, os.O_WRONLY | os.O_NONBLOCK))
            except OSError:
                pass   # no reader waiting
    thread = threading.Thread(target=unblock, daemon=True)
    thread.start()
    try:
        yield path
    finally:
        done.set()
        thread.join()


def _kind(path: Path) -> str:
    """What read_bounded says `path` is."""
    return "a folder" if path.is_dir() else "a character device" if path.parent == Path("/dev") \
        else "a FIFO (named pipe)"


@pytest.mark.parametrize("not_a_file", KINDS, indirect=True)
def test_read_bounded_reads_regular_files_only(not_a_file):
    with pytest.raises(InputError) as caught:
        read_bounded(not_a_file, 100, f"the input {not_a_file}")
    assert str(caught.value) == f"the input {not_a_file}: is {_kind(not_a_file)}, not a regular file"


def test_read_bounded_reads_a_regular_file_up_to_its_limit_and_refuses_a_longer_one(tmp_path):
    path = tmp_path / "data"
    path.write_bytes(b"x" * 100)
    assert read_bounded(path, 100, "data") == b"x" * 100
    with pytest.raises(InputError, match="^data: 100 bytes; at most 99 are read$"):
        read_bounded(path, 99, "data")
    with pytest.raises(InputError, match="^data: no such file$"):
        read_bounded(tmp_path / "none", 99, "data")
    path.write_bytes(b"ok = '\xff'\n")
    with pytest.raises(InputError, match=r"^data: not UTF-8 text \(byte 6: FFH\)$"):
        read_text(path, "data")


def test_deeply_nested_toml_is_one_error_not_a_recursion_error():
    with pytest.raises(ScenarioError, match="^f.toml: cannot be parsed: tables or arrays nested too deeply"):
        parse_toml(DEEP, "f.toml", ScenarioError)


READERS = {   # reader, the error it raises; each gets the path of the input it reads
    "map": (load_map, MapError),
    "scenario": (load_scenario, ScenarioError),
    "sweep spec": (load_spec, SpecError),
    "vehicle": (load_vehicle, VehicleError),
}


@pytest.mark.parametrize("not_a_file", KINDS, indirect=True)
@pytest.mark.parametrize("reader", READERS)
def test_every_reader_refuses_what_is_not_a_regular_file(reader, not_a_file):
    read, error = READERS[reader]
    with pytest.raises(error, match=f"{not_a_file}.*(not a regular file|is a folder)"):
        read(not_a_file)


@pytest.mark.parametrize("not_a_file", KINDS, indirect=True)
def test_a_scenarios_cards_file_and_extends_refuse_what_is_not_a_regular_file(not_a_file, tmp_path):
    head = "[scenario]\nduration_s = 10.0\nsample_period_s = 0.5\n"
    deck = tmp_path / "deck.toml"
    deck.write_text(f'cards_file = "{not_a_file}"\n{head}')
    with pytest.raises(ScenarioError, match=f"cards_file = '{not_a_file}'.*not a regular file"):
        load_scenario(deck)
    child = tmp_path / "child.toml"
    child.write_text(f'[scenario]\nextends = "{not_a_file}"\n')
    with pytest.raises(ScenarioError) as caught:
        load_scenario(child)
    said = f"{not_a_file}: is {_kind(not_a_file)}, not a regular file" if not_a_file.suffix == ".toml" \
        else "no .toml file of that name"   # /dev/zero is no .toml name: refused before it is opened
    assert said in str(caught.value)


@pytest.mark.parametrize("reader, limit", [("map", MAX_TEXT_INPUT), ("scenario", MAX_TEXT_INPUT),
                                           ("sweep spec", MAX_TEXT_INPUT), ("vehicle", MAX_VEHICLE_FILE)])
def test_every_reader_refuses_a_file_over_its_limit(reader, limit, tmp_path):
    read, error = READERS[reader]
    big = tmp_path / "big.toml"
    big.write_bytes(b"# " + b"x" * limit + b"\n")
    with pytest.raises(error, match=f"{big}.*{limit + 3} bytes; at most {limit} are read"):
        read(big)


@pytest.mark.parametrize("reader", ["map", "scenario", "vehicle"])
def test_every_toml_reader_refuses_deep_nesting_in_one_line(reader, tmp_path):
    read, error = READERS[reader]
    deep = tmp_path / "deep.toml"
    deep.write_text(DEEP)
    with pytest.raises(error, match=f"{deep}: cannot be parsed: tables or arrays nested too deeply"):
        read(deep)


@pytest.mark.parametrize("kind", ["fifo", "zero", "folder", "too-long"])
def test_the_controller_refuses_a_firmware_file_that_is_not_a_rom_image_file(kind, fmu_dir, tmp_path):
    path = {"fifo": tmp_path / "rom.bin", "zero": Path("/dev/zero"), "folder": tmp_path,
            "too-long": tmp_path / "long.bin"}[kind]
    if kind == "too-long":
        path.write_bytes(bytes(MAX_ROM_IMAGE + 1))
    reason = "32769 bytes; at most 32768 are read" if kind == "too-long" else "not a regular file"
    with _fifo(path) if kind == "fifo" else nullcontext(), \
            FmuInstance(fmu_dir / "Controller8080.fmu", "controller") as fmu:
        with pytest.raises(FmuCallError):
            fmu.initialize(0.0, 10.0, {"firmware": str(path)})   # a pythonfmu FMU says so at its doStep
            fmu.do_step(0.0, 0.5)
        assert any(f"'{path}'" in m and reason in m for m in fmu.errors()), fmu.errors()


@pytest.mark.parametrize("kind", ["fifo", "zero", "folder"])
def test_the_native_controller_refuses_a_firmware_file_that_is_not_a_regular_file(kind, native_fmu, tmp_path):
    path = {"fifo": tmp_path / "rom.bin", "zero": Path("/dev/zero"), "folder": tmp_path}[kind]
    with _fifo(path) if kind == "fifo" else nullcontext(), FmuInstance(native_fmu, "controller") as fmu:
        with pytest.raises(FmuCallError):
            fmu.initialize(0.0, 10.0, {"firmware": str(path)})   # the native FMU says so at initialisation
        assert any(f"'{path}': not a regular file" in m for m in fmu.errors()), fmu.errors()


@pytest.mark.parametrize("kind", ["fifo", "zero"])
def test_the_plant_refuses_a_vehicle_file_that_is_not_a_regular_file(kind, plant_fmu, tmp_path):
    path = tmp_path / "boat.toml" if kind == "fifo" else Path("/dev/zero")
    with _fifo(path) if kind == "fifo" else nullcontext(), FmuInstance(plant_fmu, "plant") as fmu:
        with pytest.raises(FmuCallError):
            fmu.initialize(0.0, 10.0, {"vehicle": str(path)})
            fmu.do_step(0.0, 0.5)
        assert any(f"vehicle '{path}': not a regular file" in m for m in fmu.errors()), fmu.errors()


@pytest.mark.parametrize("not_a_file", KINDS, indirect=True)
def test_the_command_refuses_such_a_map_with_one_line_and_exit_2(not_a_file, fmu_dir, tmp_path):
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "run", "thesis-depth-60ft", "--map",
                           str(not_a_file), "--plant", str(fmu_dir / "SubmarinePlant.fmu"),
                           "--controller", str(fmu_dir / "Controller8080.fmu"), "--out", str(out)],
                          env=dict(os.environ, PYTHONPATH=str(ROOT)), capture_output=True, text=True,
                          timeout=20)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr == f"orchestrator: error: map file {not_a_file}: is {_kind(not_a_file)}, not a regular file\n"
    assert proc.stdout == "" and not out.exists()


def test_a_chain_of_extends_is_bounded(tmp_path):
    for i in range(MAX_EXTENDS + 1):   # s0 extends s1 extends ... one file too many
        text = "[scenario]\nduration_s = 10.0\nsample_period_s = 0.5\n" if i == MAX_EXTENDS else ""
        (tmp_path / f"s{i}.toml").write_text(f'[scenario]\nextends = "s{i + 1}.toml"\n' if not text else text)
    with pytest.raises(ScenarioError, match=f"more than {MAX_EXTENDS} files extend one another"):
        load_scenario(tmp_path / "s0.toml")
    assert load_scenario(tmp_path / "s1.toml").duration == 10.0   # one fewer is fine
