"""The native pair on the other platforms (fmu_common/build/platforms.py), each tested by running it.

Windows x86-64: the DLLs build.py puts in binaries/win64 of both native FMUs, coupled by
tests/native_pair_host.c cross-compiled with mingw-w64, under Wine. Linux aarch64: both units compiled from
their FMUs' own sources/ for aarch64-linux, coupled by the same host compiled for aarch64, under qemu-user.
Each run of the 60 ft depth change is compared with the same host's run on this machine (which
test_native_plant_fmu.py compares with our master): bit for bit. So is the plant core in a sea
(tests/native_sea_host.c), since the sea calls sin, cos, exp and pow, where mingw-w64's libm is not glibc's.
The FMI 3.0 units (fmus/fmi3/) carry binaries/x86_64-linux, x86_64-windows and aarch64-linux: the FMI 3.0
pair is coupled by tests/fmi3_host.c ("pair" mode) compiled for each, run directly, under Wine and under
qemu-user, and each run is compared with the FMI 2.0 pair's on this machine: bit for bit too.
Without a cross compiler, Wine or qemu-user the test of that platform is skipped and says which is missing.
"""

from __future__ import annotations

import dataclasses
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest

from controller_fmu.build import native as controller_native
from fmu_common.build import platforms
from fmu_common.build.native import fmi_headers
from fmu_common.build.platforms import AARCH64_LINUX, X86_64_WINDOWS, Target, host_target
from plant_fmu.build import native_fmu as plant_native
from plant_fmu.build import native_plant

ROOT = Path(__file__).resolve().parent.parent
PAIR_HOST = ROOT / "tests" / "native_pair_host.c"
SEA_HOST = ROOT / "tests" / "native_sea_host.c"
FMI3_HOST = ROOT / "tests" / "fmi3_host.c"
UNITS = (plant_native, controller_native)   # in the host's argument order: plant, controller
HOST_FLAGS = ("-O1", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off")


def _require(target: Target, languages: tuple[str, ...] = ("C",)) -> None:
    why = target.missing(languages) or target.runner_missing()
    if why is not None:
        pytest.skip(f"{target.name} not testable here: {why}")


def _compile(target: Target, exe: Path, sources: list[Path], *flags: str) -> Path:
    libraries = () if target.windows else ("-ldl", "-lm")
    subprocess.run([*target.c_compiler().split(), *HOST_FLAGS, *target.compile_flags(flags), "-o", str(exe),
                    *map(str, sources), *target.link_flags(()), *libraries],
                   check=True, capture_output=True, text=True, timeout=300)
    return exe


def _run(target: Target, exe: Path, *folders: Path, timeout: float = 300) -> list[str]:
    """The program's output lines; one process (under Wine: one Wine session for the whole run)."""
    done = subprocess.run(target.run(exe, *map(target.path_argument, folders)),
                          env=target.run_environment({}), capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, f"{target.name}: exit {done.returncode}\n{done.stderr[-3000:]}"
    return done.stdout.splitlines()   # a Windows program ends its lines with \r\n


def _pair_host(target: Target, folder: Path, platform_folder: str | None = None) -> Path:
    flags = [f'-DFMU_PLATFORM="{platform_folder}"'] if platform_folder else []
    return _compile(target, folder / f"native_pair_host{'.exe' if target.windows else ''}", [PAIR_HOST],
                    "-I", str(fmi_headers()), *flags)


@pytest.fixture(scope="module")
def pair(native_plant_fmu, native_fmu, tmp_path_factory) -> tuple[Path, Path]:
    """The unzipped native plant and controller FMUs (build.py's native builds)."""
    folders = []
    for fmu in (native_plant_fmu, native_fmu):
        folder = tmp_path_factory.mktemp(fmu.stem)
        with zipfile.ZipFile(fmu) as z:
            z.extractall(folder)
        folders.append(folder)
    return folders[0], folders[1]


@pytest.fixture(scope="module")
def linux_pair_run(pair, tmp_path_factory) -> list[str]:
    host = host_target()
    _require(host)
    lines = _run(host, _pair_host(host, tmp_path_factory.mktemp("pair_host")), *pair)
    assert len(lines) == 801 and float(lines[-1].split()[1]) - float(lines[0].split()[1]) > 15.0  # it dives
    return lines


def _assert_same_run(lines: list[str], reference: list[str], target: Target) -> None:
    """Bit for bit: %.17g prints every double so that it reads back as the same double."""
    assert len(lines) == len(reference), f"{target.name}: {len(lines)} lines, {len(reference)} on this machine"
    first = next((k for k, (a, b) in enumerate(zip(lines, reference)) if a != b), None)
    assert first is None, (f"{target.name} departs from this machine's run at line {first}: {lines[first]!r} "
                           f"against {reference[first]!r} (docs/fmi-behaviour.md#platforms: where the maths "
                           f"libraries differ)")


def test_the_win64_dlls_couple_under_wine_bit_for_bit_as_on_linux(pair, linux_pair_run, tmp_path):
    _require(X86_64_WINDOWS)
    for folder, unit in zip(pair, UNITS):   # build.py compiled them into the FMUs
        assert (folder / "binaries" / "win64" / f"{unit.MODEL}.dll").is_file(), unit.MODEL
    lines = _run(X86_64_WINDOWS, _pair_host(X86_64_WINDOWS, tmp_path), *pair)
    _assert_same_run(lines, linux_pair_run, X86_64_WINDOWS)


def test_each_native_fmu_carries_a_binary_for_every_platform_compiled_here(native_plant_fmu, native_fmu):
    expected = {f"binaries/{t.fmi2_folder}" for t in (host_target(), *platforms.fmi2_cross_targets())
                if not t.cross or t.missing() is None}
    for fmu, unit in ((native_plant_fmu, plant_native), (native_fmu, controller_native)):
        with zipfile.ZipFile(fmu) as z:
            binaries = sorted(n for n in z.namelist() if n.startswith("binaries/"))
        assert binaries == sorted(f"{folder}/{unit.MODEL}{'.dll' if 'win' in folder else '.so'}"
                                  for folder in expected), fmu.name


@pytest.mark.parametrize("fmi", ["2.0", "3.0"])
def test_the_windows_dlls_export_only_fmi_functions_and_need_only_windows_own_dlls(fmi, request):
    _require(X86_64_WINDOWS)
    objdump = shutil.which("x86_64-w64-mingw32-objdump")
    if objdump is None:
        pytest.skip("no x86_64-w64-mingw32-objdump (binutils-mingw-w64-x86-64)")
    folders, binaries, prefix = ((request.getfixturevalue("pair"), "win64", "fmi2") if fmi == "2.0" else
                                 (request.getfixturevalue("fmi3_pair"), X86_64_WINDOWS.fmi3_folder, "fmi3"))
    for folder, unit in zip(folders, UNITS):
        dump = subprocess.run([objdump, "-p", str(folder / "binaries" / binaries / f"{unit.MODEL}.dll")],
                              capture_output=True, text=True, check=True).stdout
        imports = set(re.findall(r"DLL Name: (\S+)", dump))
        table = dump[dump.index("[Ordinal/Name Pointer] Table"):]
        exported = set(re.findall(r"^\s+\[\s*\d+\] (\w+)$", table.split("\n\n")[0], re.MULTILINE))
        assert imports == {"KERNEL32.dll", "msvcrt.dll"}, (unit.MODEL, imports)
        assert len(exported) > 20 and all(name.startswith(prefix) for name in exported), (unit.MODEL, exported)


def test_the_win64_plant_dll_rebuilt_from_the_fmus_sources_elsewhere_is_the_same_bytes(pair, tmp_path):
    """No time stamp, no path-derived load address: a DLL is reproducible from the FMU's own sources/."""
    _require(X86_64_WINDOWS)
    plant, _ = pair
    dll = tmp_path / "elsewhere" / "SubmarinePlant.dll"
    dll.parent.mkdir()
    plant_native.compile_binary(plant / "sources", dll, platform=X86_64_WINDOWS)
    assert dll.read_bytes() == (plant / "binaries" / "win64" / "SubmarinePlant.dll").read_bytes()


def test_the_aarch64_pair_from_the_fmus_sources_couples_under_qemu_bit_for_bit_as_on_linux(
        pair, linux_pair_run, tmp_path):
    _require(AARCH64_LINUX, ("C", "C++"))
    for folder, unit in zip(pair, UNITS):
        build = tmp_path / unit.MODEL
        build.mkdir()
        unit.compile_binary(folder / "sources", build / f"{unit.MODEL}{AARCH64_LINUX.suffix}",
                            platform=AARCH64_LINUX)
        binaries = folder / "binaries" / AARCH64_LINUX.fmi3_folder
        binaries.mkdir(exist_ok=True)
        (binaries / f"{unit.MODEL}.so").write_bytes((build / f"{unit.MODEL}.so").read_bytes())
    lines = _run(AARCH64_LINUX, _pair_host(AARCH64_LINUX, tmp_path, AARCH64_LINUX.fmi3_folder), *pair)
    _assert_same_run(lines, linux_pair_run, AARCH64_LINUX)


@pytest.fixture(scope="module")
def fmi3_pair(tmp_path_factory) -> tuple[Path, Path]:
    """The unzipped FMI 3.0 plant and controller (their builds, with every platform compiled here)."""
    from fmu_common.build.native import NativeSkipped
    out = tmp_path_factory.mktemp("fmus3")
    try:
        fmus = [plant_native.build_native_fmi3(out), controller_native.build_native_fmi3(out)]
    except NativeSkipped as exc:
        pytest.skip(f"FMI 3.0 units not buildable here: {exc}")
    folders = []
    for fmu in fmus:
        folder = tmp_path_factory.mktemp(f"{fmu.stem}3")
        with zipfile.ZipFile(fmu) as z:
            z.extractall(folder)
        folders.append(folder)
    return folders[0], folders[1]


def test_each_fmi3_unit_carries_a_binary_for_every_platform_compiled_here(fmi3_pair):
    expected = {t.fmi3_folder: t.suffix for t in (host_target(), *platforms.fmi3_cross_targets())
                if not t.cross or t.missing() is None}
    for folder, unit in zip(fmi3_pair, UNITS):
        binaries = sorted(p.relative_to(folder).as_posix() for p in (folder / "binaries").rglob("*") if p.is_file())
        assert binaries == sorted(f"binaries/{name}/{unit.MODEL}{suffix}" for name, suffix in expected.items())


@pytest.mark.parametrize("target", [host_target(), X86_64_WINDOWS, AARCH64_LINUX], ids=lambda t: t.name)
def test_the_fmi3_pair_on_each_platform_is_bit_for_bit_the_fmi2_pair_on_linux(target, fmi3_pair, linux_pair_run,
                                                                              tmp_path):
    """The FMI 3.0 binaries build.py ships, coupled by the same FMI 3.0 host compiled for each platform."""
    _require(target)
    for folder, unit in zip(fmi3_pair, UNITS):
        assert (folder / "binaries" / target.fmi3_folder / f"{unit.MODEL}{target.suffix}").is_file(), unit.MODEL
    exe = _compile(target, tmp_path / f"fmi3_host{'.exe' if target.windows else ''}", [FMI3_HOST],
                   "-I", str(fmi_headers()))
    done = subprocess.run(target.run(exe, "pair", *map(target.path_argument, fmi3_pair)),
                          env=target.run_environment({}), capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, f"{target.name}: exit {done.returncode}\n{done.stderr[-3000:]}"
    _assert_same_run(done.stdout.splitlines(), linux_pair_run, target)


def _sea_run(target: Target, folder: Path) -> list[str]:
    """tests/native_sea_host.c linked to the plant core library native_plant.build compiles for `target`."""
    library = native_plant.build(folder, platform=target)
    exe = _compile(target, folder / f"native_sea_host{'.exe' if target.windows else ''}", [SEA_HOST, library],
                   "-std=c99", "-DPLANT_API=", f"-I{native_plant.NATIVE_DIR}", f"-I{folder}",
                   f"-Wl,-rpath,{folder}")   # the DLL: beside the program, where Windows looks first
    return _run(target, exe)


@pytest.mark.parametrize("target", [X86_64_WINDOWS, AARCH64_LINUX], ids=lambda t: t.name)
def test_the_plant_core_library_in_a_sea_gives_the_same_bits_as_on_linux(target, tmp_path):
    _require(host_target())
    _require(target)
    reference = _sea_run(host_target(), tmp_path / "here")
    depth, elevation = (float(x) for x in reference[0].split())
    assert len(reference) == 1 and elevation != 0.0   # there is a sea
    _assert_same_run(_sea_run(target, tmp_path / target.name), reference, target)


def test_a_platform_without_its_cross_compiler_is_skipped_with_the_reason(monkeypatch, capsys, tmp_path):
    """build.py's native FMUs get binaries/win64 only where mingw-w64 is installed, and say why not."""
    absent = dataclasses.replace(X86_64_WINDOWS, c_compilers=("no-such-mingw-gcc",))
    monkeypatch.setitem(platforms.TARGETS, X86_64_WINDOWS.name, absent)
    built = []

    def compile_for(target: Target, path: Path) -> None:
        built.append(target.name)
        path.write_bytes(b"binary")

    files = platforms.fmi2_binaries("Model", compile_for, tmp_path, languages=("C",))
    host = host_target()
    assert built == [host.name] and list(files) == [f"binaries/{host.fmi2_folder}/Model{host.suffix}"]
    assert ("skipped win64 of Model: no C compiler for x86_64-windows (install no-such-mingw-gcc)"
            in capsys.readouterr().out)
    # and a test of a platform whose programs cannot run here says what is missing
    no_wine = dataclasses.replace(X86_64_WINDOWS, runner=("no-such-wine",))
    assert no_wine.runner_missing() == "no-such-wine is not installed (needed to run x86_64-windows programs here)"


def test_an_fmi3_fmu_gets_every_platform_fmi3_names(tmp_path, capsys):
    """FMI 3.0 names aarch64 too (FMI 2.0 does not): the FMI 3.0 builds ask for all three where installed."""
    built = []

    def compile_for(target: Target, path: Path) -> None:
        built.append(path.parent.name)
        path.write_bytes(b"binary")

    files = platforms.fmi3_binaries("Model", compile_for, tmp_path, languages=("C",))
    expected = [host_target().name] + [t.name for t in platforms.cross_targets() if t.missing(("C",)) is None]
    assert built == expected and set(platforms.TARGETS) >= set(built)
    assert sorted(files) == sorted(f"binaries/{name}/Model{'.dll' if 'windows' in name else '.so'}"
                                   for name in expected)
    skipped = [line for line in capsys.readouterr().out.splitlines() if line.startswith("skipped ")]
    assert len(skipped) == len(platforms.cross_targets()) - (len(expected) - 1)
    built.clear()   # a build for the tests only (sanitized, say): this machine's binary alone
    files = platforms.fmi3_binaries("Model", compile_for, tmp_path / "host", languages=("C",), cross_compile=False)
    assert built == [host_target().name] and len(files) == 1
