"""Every input problem on the command line: one line naming the file, field or option, exit 2, no
traceback, nothing written, and found before anything is simulated. Real subprocesses: the exit code and
the absence of a traceback are the point."""

import ctypes
import os
import shutil
import struct
import subprocess
import sys
import typing
import warnings
import zipfile
from pathlib import Path

import pytest

from orchestrator.connections import MapError, load_map
from orchestrator.fmu_instance import (MAX_FMU_ENTRIES, FmuCallError, FmuFileError, FmuInstance, read_fmu,
                                       release_pythonfmu_state)
from orchestrator.scenario import ScenarioError, parse_toml
from plant_fmu.vehicle import VEHICLE_DIR, VehicleError, load_vehicle

ROOT = Path(__file__).resolve().parent.parent
LONG = "20000"   # s: about 20 s of wall time if it were simulated; each case must fail well before


def cli(*args, cwd: Path, prefix=(), timeout=8.0) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([*prefix, sys.executable, "-m", "orchestrator", *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)


def refused(proc: subprocess.CompletedProcess, *words: str) -> str:
    """Exit 2, one line on stderr containing `words`, nothing on stdout, no traceback."""
    assert proc.returncode == 2, proc.stderr
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    for word in words:
        assert word in lines[0], lines[0]
    return lines[0]


def _rezip(src: Path, dst: Path, drop: str | None = None, replace: dict | None = None) -> Path:
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            if info.filename == drop:
                continue
            zout.writestr(info.filename, (replace or {}).get(info.filename, zin.read(info)))
    return dst


def _bad_fmu(kind: str, plant_fmu: Path, tmp_path: Path) -> Path:
    bad = tmp_path / f"{kind}.fmu"
    if kind == "truncated":
        bad.write_bytes(plant_fmu.read_bytes()[:100_000])
    elif kind == "text":
        bad.write_text("this is not an FMU\n")
    elif kind == "no-model-description":
        _rezip(plant_fmu, bad, drop="modelDescription.xml")
    elif kind == "python-fails-to-import":
        _rezip(plant_fmu, bad, replace={"resources/submarine_plant_fmu.py": b"import no_such_module_xyz\n"})
    return bad


@pytest.mark.parametrize("kind, reason", [
    ("truncated", "not a readable zip archive"),
    ("text", "not a readable zip archive"),
    ("no-model-description", "no modelDescription.xml"),
    ("python-fails-to-import", "No module named 'no_such_module_xyz'"),   # the FMU's own logged reason
])
def test_an_unusable_fmu_is_one_line_exit_2(kind, reason, plant_fmu, fmu_dir, tmp_path):
    bad = _bad_fmu(kind, plant_fmu, tmp_path)
    out = tmp_path / "out"
    proc = cli("run", "thesis-depth-60ft", "--plant", bad, "--controller", fmu_dir / "Controller8080.fmu",
               "--out", out, cwd=tmp_path)
    refused(proc, str(bad), reason)
    assert not out.exists()


def _run(tmp_path, fmu_dir, *extra, out=None, prefix=()):
    return cli("run", *extra, "--plant", fmu_dir / "SubmarinePlant.fmu",
               "--controller", fmu_dir / "Controller8080.fmu", "--out", out or tmp_path / "out",
               cwd=tmp_path, prefix=prefix)


def test_out_naming_a_file_is_refused_before_simulating(fmu_dir, tmp_path):
    afile = tmp_path / "results.csv"
    afile.write_text("keep me\n")
    refused(_run(tmp_path, fmu_dir, "thesis-depth-60ft", "--duration", LONG, out=afile),
            f"--out {afile}", "not a folder")
    assert afile.read_text() == "keep me\n"


def test_out_naming_a_read_only_folder_is_refused_before_simulating(fmu_dir, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    prefix = ()
    if os.geteuid() == 0:  # root writes anywhere: drop the capability that lets it
        if shutil.which("setpriv") is None:
            pytest.skip("running as root without setpriv")
        prefix = ("setpriv", "--bounding-set=-dac_override,-dac_read_search")
    try:
        refused(_run(tmp_path, fmu_dir, "thesis-depth-60ft", "--duration", LONG, out=ro / "sub", prefix=prefix),
                f"--out {ro / 'sub'}", "Permission denied")
        refused(_run(tmp_path, fmu_dir, "thesis-depth-60ft", "--duration", LONG, out=ro, prefix=prefix),
                f"--out {ro}", "Permission denied")
        assert list(ro.iterdir()) == []
    finally:
        ro.chmod(0o755)


@pytest.mark.parametrize("value", ["0", "nan", "inf", "1e12", "-5"])
def test_an_impossible_duration_names_the_option_and_the_maximum(value, fmu_dir, tmp_path):
    refused(_run(tmp_path, fmu_dir, "thesis-depth-60ft", "--duration", value), "--duration", "86400] s")
    assert not (tmp_path / "out").exists()


def _scenario(tmp_path: Path, text: str, name="case.toml") -> Path:
    path = tmp_path / name
    path.write_text("[scenario]\nduration_s = 20000.0\nsample_period_s = 0.5\n" + text)
    return path


@pytest.mark.parametrize("text, words", [
    ("[plant]\nno_such_parameter = 1.0\n", ["[plant] no_such_parameter", "has no parameter"]),
    ("[controller]\nerror_limiter = \"no\"\n", ["[controller] error_limiter = 'no'", "true or false"]),
    ("[plant]\nplane_rate = true\n", ["[plant] plane_rate = True", "must be a number"]),
    ("[plant]\ndepth = 3.0\n", ["[plant] depth", "as an output"]),
])
def test_a_bad_fmu_parameter_in_a_scenario_names_file_and_key(text, words, fmu_dir, tmp_path):
    path = _scenario(tmp_path, text)
    refused(_run(tmp_path, fmu_dir, path), str(path), *words)
    assert not (tmp_path / "out").exists()


def test_a_string_where_toml_has_booleans_is_refused_not_read_as_true(fmu_dir, tmp_path):
    path = tmp_path / "lim.toml"
    path.write_text('[scenario]\nduration_s = 10.0\nsample_period_s = 0.5\nerror_limiter = "no"\n')
    refused(_run(tmp_path, fmu_dir, path), str(path), "[scenario] error_limiter = 'no'", "true or false")
    for value in ('"false"', "0", "1"):
        with pytest.raises(ScenarioError, match="plane_limits.*true or false"):
            parse_toml(f"[scenario]\nduration_s = 10.0\nsample_period_s = 0.5\nplane_limits = {value}\n", "s")
    with FmuInstance(fmu_dir / "Controller8080.fmu", "controller") as fmu:   # the library path too
        with pytest.raises(FmuCallError, match="error_limiter is a Boolean; 'no' is not true or false"):
            fmu.set("error_limiter", "no")


def test_a_scenario_name_never_becomes_a_path_outside_out(fmu_dir, tmp_path):
    (tmp_path / "work").mkdir()
    for name in ("../escaped", "/tmp/abs", "a/b", ".hidden", ""):
        path = tmp_path / "work" / "esc.toml"
        path.write_text(f'[scenario]\nname = "{name}"\nduration_s = 10.0\nsample_period_s = 0.5\n')
        refused(_run(tmp_path / "work", fmu_dir, path, out=tmp_path / "work" / "out"),
                "[scenario] name", "not a plain file name")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["work"]
    assert sorted(p.name for p in (tmp_path / "work").iterdir()) == ["esc.toml"]


def test_map_and_vehicle_files_refuse_values_of_the_wrong_type(tmp_path):
    m = tmp_path / "map.toml"
    m.write_text("[options]\nerror_limiter = false\n")   # meant "do not deliver": that is ""
    with pytest.raises(MapError, match=r"\[options\] error_limiter: False is not a string"):
        load_map(m)
    m.write_text("commands = 3\n")
    with pytest.raises(MapError, match=r"commands must be a \[commands\] section \(a table\)"):
        load_map(m)
    text = (VEHICLE_DIR / "hypothetical-sub.toml").read_text()
    v = tmp_path / "boat.toml"
    v.write_text(text.replace('name = "hypothetical-sub"', "name = true"))
    with pytest.raises(VehicleError, match=r"\[vehicle\] name: must be a string"):
        load_vehicle(v)
    v.write_text(text.replace('unit = "kg/m^3"', 'unit = ["kg/m^3"]'))
    with pytest.raises(VehicleError, match=r"\[environment\] rho: unit must be a string"):
        load_vehicle(v)


def _with_entry(src: Path, dst: Path, name: str, data: bytes, declared_size: int | None = None) -> Path:
    """`src` with one more entry; `declared_size`: the size its headers claim (a zip bomb's: far more than the
    few KB its data takes), patched into the local and the central header."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            zout.writestr(info.filename, zin.read(info))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)   # "Duplicate name": the point of one case
            zout.writestr(name, data)
    if declared_size is not None:
        raw = bytearray(dst.read_bytes())
        central = raw.rfind(b"PK\x01\x02")   # the last entry's central header: ours
        assert raw[central + 46:central + 46 + len(name)] == name.encode()
        local = struct.unpack_from("<I", raw, central + 42)[0]
        struct.pack_into("<I", raw, central + 24, declared_size)
        struct.pack_into("<I", raw, local + 22, declared_size)
        dst.write_bytes(bytes(raw))
    return dst


@pytest.mark.parametrize("name, data, declared, reason", [
    ("resources/bomb.bin", bytes(1 << 20), 2 << 30, "would unpack to 2148"),       # 2 GiB declared, 1 KB stored
    ("../../escaped.txt", b"x", None, "entry '../../escaped.txt' would land outside"),
    ("/etc/escaped.txt", b"x", None, "entry '/etc/escaped.txt' would land outside"),
    ("modelDescription.xml", b"<fmiModelDescription/>", None, "two entries named 'modelDescription.xml'"),
])
def test_an_fmu_that_would_unpack_badly_is_refused_before_unpacking(name, data, declared, reason, plant_fmu,
                                                                   fmu_dir, tmp_path):
    bad = _with_entry(plant_fmu, tmp_path / "bad.fmu", name, data, declared)
    assert bad.stat().st_size < 2 * plant_fmu.stat().st_size
    out = tmp_path / "out"
    proc = cli("run", "thesis-depth-60ft", "--plant", bad, "--controller", fmu_dir / "Controller8080.fmu",
               "--out", out, cwd=tmp_path)
    refused(proc, f"--plant {bad}", reason)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.fmu"]


@pytest.mark.parametrize("member", ["resources/vehicles/hypothetical-sub.toml", "modelDescription.xml"])
def test_a_member_that_fails_its_crc_check_is_refused_naming_it(native_plant_fmu, tmp_path, member):
    """FmuInstance unpacks without a separate CRC pass: each member it reads is checked as it is read."""
    stored = tmp_path / "stored.fmu"
    with zipfile.ZipFile(native_plant_fmu) as zin, zipfile.ZipFile(stored, "w", zipfile.ZIP_STORED) as zout:
        for info in zin.infolist():
            zout.writestr(info.filename, zin.read(info))
    raw = bytearray(stored.read_bytes())
    with zipfile.ZipFile(native_plant_fmu) as z:
        data = z.read(member)
    at = raw.index(data[200:260])   # inside the member's stored bytes
    raw[at] ^= 0x20
    bad = tmp_path / "bad.fmu"
    bad.write_bytes(bytes(raw))
    with pytest.raises(FmuFileError) as info:
        FmuInstance(bad, "plant")
    assert str(info.value).startswith(f"plant FMU {bad}: ")
    assert member in str(info.value) and "CRC" in str(info.value), str(info.value)


def test_an_fmu_of_too_many_entries_is_refused(plant_fmu, tmp_path):
    many = tmp_path / "many.fmu"
    with zipfile.ZipFile(plant_fmu) as zin, zipfile.ZipFile(many, "w") as zout:
        for info in zin.infolist():
            zout.writestr(info.filename, zin.read(info))
        for i in range(MAX_FMU_ENTRIES):
            zout.writestr(f"resources/e{i}", b"")
    with pytest.raises(FmuFileError, match=f"entries; at most {MAX_FMU_ENTRIES}$"):
        read_fmu(many)


def test_deeply_nested_toml_and_a_dangling_out_are_one_line_and_exit_2(fmu_dir, tmp_path):
    deep = _scenario(tmp_path, "[plant]\nx = " + "{ a = " * 2000 + "1" + " }" * 2000 + "\n")
    refused(_run(tmp_path, fmu_dir, deep), str(deep), "nested too deeply")
    link = tmp_path / "out-link"
    link.symlink_to(tmp_path / "nowhere")
    refused(_run(tmp_path, fmu_dir, "thesis-depth-60ft", "--duration", LONG, out=link),
            f"--out {link}: a symbolic link to {tmp_path / 'nowhere'}, which does not exist")
    assert not (tmp_path / "nowhere").exists()


@pytest.mark.parametrize("text, words", [
    ("[initial]\ndepth_ft = 1e300\n", ["plant.initial_depth = 3.04", "above the plant FMU's maximum, 11000 m"]),
    ("[plant]\ninitial_heading = 100.0\n", ["[plant] initial_heading = 100.0 rad", "maximum, 6.28319 rad"]),
])
def test_a_start_value_outside_the_fmus_bounds_is_refused_before_running(text, words, fmu_dir, tmp_path):
    path = _scenario(tmp_path, text)
    refused(_run(tmp_path, fmu_dir, path), str(path), *words)


@pytest.mark.parametrize("build", ["pythonfmu", "native"])
def test_both_plant_builds_refuse_a_start_depth_of_1e300_m(build, plant_fmu, request):
    fmu = plant_fmu if build == "pythonfmu" else request.getfixturevalue("native_plant_fmu")
    with FmuInstance(fmu, "plant") as plant:
        with pytest.raises(FmuCallError):
            plant.initialize(0.0, 10.0, {"initial_depth": 1e300})
            plant.do_step(0.0, 0.5)   # where a pythonfmu FMU says so
        assert any("parameter 'initial_depth' = 1" in m and "is above its maximum 11000" in m
                   for m in plant.errors()), plant.errors()


def test_release_pythonfmu_states_annotations_resolve():
    """The module imports what its annotations name (ctypes was used without an import)."""
    assert typing.get_type_hints(release_pythonfmu_state)["dll"] is ctypes.CDLL
