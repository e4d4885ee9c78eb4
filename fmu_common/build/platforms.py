"""The platforms the native FMUs are compiled for: one Target per platform, the one place that knows them.

A Target names its compilers, what it adds to or drops from the native builds' flags, its shared-library
suffix, its folders under binaries/ (FMI 2.0: linux64, win64; FMI 3.0: the platform tuple, which is also
the target's name) and how a program built for it is run here (directly, under Wine, under qemu-user).

    host_target()        this machine (its compilers from $CC / $CXX or the first installed)
    cross_targets()      the others, compiled for where their cross compilers are installed
    target.missing()     why it cannot be built here (None: it can)
    target.run(exe, *a)  the command line that runs a program built for it

macOS has no Target: nothing here cross-compiles for it. A user there compiles an FMU's own sources/
(listed in <SourceFiles>), for example with FMPy's `fmpy.build.build_platform_binary`.
"""

from __future__ import annotations

import os
import platform
import shutil
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from fmu_common.build.native import NativeSkipped

AARCH64_SYSROOT = "/usr/aarch64-linux-gnu"   # Debian's libc6-arm64-cross: qemu-user's -L


@dataclass(frozen=True)
class Target:
    name: str                        # FMI 3.0's platform tuple: x86_64-linux, x86_64-windows, aarch64-linux
    fmi2_folder: str | None          # FMI 2.0's binaries/ folder; None: FMI 2.0 names none for it
    c_compilers: tuple[str, ...]     # the first one installed is used
    cxx_compilers: tuple[str, ...]
    windows: bool = False
    runner: tuple[str, ...] = ()     # what runs a program built for it on this machine (empty: directly)
    cross: bool = True

    @property
    def fmi3_folder(self) -> str:
        return self.name

    @property
    def suffix(self) -> str:
        """The shared library's file name ending."""
        return ".dll" if self.windows else ".so"

    @property
    def export_attribute(self) -> str:
        """What marks a function a shared library built with -fvisibility=hidden exports."""
        return "__declspec(dllexport)" if self.windows else '__attribute__((visibility("default")))'

    def compile_flags(self, flags: tuple[str, ...]) -> tuple[str, ...]:
        """A native build's compile flags for this target. A DLL needs no -fPIC (PE code is relocated). On
        Windows the printf family is mingw's C99 one (__USE_MINGW_ANSI_STDIO: %zu works, %.17g is exact, as
        with glibc) rather than msvcrt's; mingw's gcc still checks a format(printf) attribute against
        msvcrt's, so -Wno-format there: the formats are checked by the Linux build of the same sources."""
        if not self.windows:
            return flags
        return (*(f for f in flags if f != "-fPIC"), "-D__USE_MINGW_ANSI_STDIO=1", "-Wno-format")

    def link_flags(self, flags: tuple[str, ...]) -> tuple[str, ...]:
        """A native build's link flags for this target. A DLL links libgcc (and libstdc++) statically, so it
        needs only Windows' own DLLs beside it. It carries no link time stamp and a fixed preferred address
        (the automatic one hashes the file's path), so a rebuild gives the same bytes, and no debugging
        sections (mingw-w64's runtime brings its own)."""
        if not self.windows:
            return flags
        extra = ("-static-libgcc", "-Wl,--no-insert-timestamp", "-Wl,--disable-auto-image-base", "-s")
        return (*flags, *(f for f in extra if f not in flags))

    def c_compiler(self) -> str:
        return self._first(self.c_compilers, "CC", "C")

    def cxx_compiler(self) -> str:
        return self._first(self.cxx_compilers, "CXX", "C++")

    def _first(self, candidates: tuple[str, ...], variable: str, language: str) -> str:
        if not self.cross and os.environ.get(variable):
            chosen = os.environ[variable]
            if shutil.which(chosen.split()[0]):
                return chosen
            raise NativeSkipped(f"no {language} compiler found ({variable}={chosen} is not installed)")
        found = next((c for c in candidates if shutil.which(c)), None)
        if found is None:
            if self.cross:
                raise NativeSkipped(f"no {language} compiler for {self.name} (install {' or '.join(candidates)})")
            raise NativeSkipped(f"no {language} compiler found (set {variable}, or install {' or '.join(candidates)})")
        return found

    def missing(self, languages: tuple[str, ...] = ("C", "C++")) -> str | None:
        """Why this target cannot be compiled here, or None."""
        try:
            if "C" in languages:
                self.c_compiler()
            if "C++" in languages:
                self.cxx_compiler()
        except NativeSkipped as exc:
            return str(exc)
        return None

    def runner_missing(self) -> str | None:
        """Why a program built for this target cannot be run here, or None."""
        if self.runner and shutil.which(self.runner[0]) is None:
            return f"{self.runner[0]} is not installed (needed to run {self.name} programs here)"
        if self.name == "aarch64-linux" and self.cross and not Path(AARCH64_SYSROOT, "lib").is_dir():
            return f"no aarch64 C library in {AARCH64_SYSROOT} (install libc6-arm64-cross)"
        return None

    def path_argument(self, path: str | Path) -> str:
        """An absolute path of this machine as a program built for this target reads it: under Wine the Z:
        drive, which Wine maps to / (a Windows program then sees, and forms URIs from, a drive path)."""
        path = Path(path).resolve()
        return "Z:" + str(path).replace("/", "\\") if self.windows and self.runner else str(path)

    def run(self, program: str | Path, *args: str) -> list[str]:
        """The command that runs `program` (built for this target) with `args` on this machine."""
        return [*self.runner, str(program), *args]

    def run_environment(self, base: dict[str, str] | None = None) -> dict[str, str]:
        """The environment for run(): under Wine a quiet Wine with its own prefix ($WINEPREFIX, else a cache
        folder, created by Wine on first use)."""
        env = dict(base if base is not None else os.environ)
        if self.windows and self.runner:
            env.setdefault("WINEPREFIX", str(cache_dir() / "wine"))
            env.setdefault("WINEDEBUG", "-all")
            env.setdefault("HOME", os.environ.get("HOME", "/tmp"))
        return env


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "submarine-autopilot"


X86_64_LINUX = Target("x86_64-linux", "linux64", ("x86_64-linux-gnu-gcc",), ("x86_64-linux-gnu-g++",))
# -win32 threads (the default name): no libwinpthread DLL to ship; nothing here uses threads.
X86_64_WINDOWS = Target("x86_64-windows", "win64", ("x86_64-w64-mingw32-gcc",), ("x86_64-w64-mingw32-g++",),
                        windows=True, runner=("wine",))
AARCH64_LINUX = Target("aarch64-linux", None, ("aarch64-linux-gnu-gcc",), ("aarch64-linux-gnu-g++",),
                       runner=("qemu-aarch64", "-L", AARCH64_SYSROOT))
TARGETS = {t.name: t for t in (X86_64_LINUX, X86_64_WINDOWS, AARCH64_LINUX)}


def host_target() -> Target:
    """This machine: its system compilers ($CC / $CXX, else gcc, cc, clang), programs run directly."""
    system, machine = platform.system(), platform.machine().lower()
    arch = {"amd64": "x86_64", "arm64": "aarch64"}.get(machine, machine)
    os_name = {"Linux": "linux", "Darwin": "darwin", "Windows": "windows"}.get(system)
    if os_name is None:
        raise NativeSkipped(f"no FMI platform for {system}")
    bits = "64" if arch in ("x86_64", "aarch64") else "32"
    fmi2 = {"linux": "linux", "darwin": "darwin", "windows": "win"}[os_name] + bits
    return Target(f"{arch}-{os_name}", fmi2, ("gcc", "cc", "clang"), ("g++", "c++", "clang++"),
                  windows=os_name == "windows", cross=False)


def cross_targets() -> tuple[Target, ...]:
    """Every known target other than this machine's."""
    host = host_target().name
    return tuple(t for t in TARGETS.values() if t.name != host)


def fmi2_cross_targets() -> tuple[Target, ...]:
    """The cross targets an FMI 2.0 FMU gets a binaries/ folder for (those FMI 2.0 has a folder name for)."""
    return _cross_targets_with(lambda t: t.fmi2_folder)


def fmi3_cross_targets() -> tuple[Target, ...]:
    """The cross targets an FMI 3.0 FMU gets a binaries/ folder for (all: FMI 3.0 names every platform)."""
    return _cross_targets_with(lambda t: t.fmi3_folder)


def _cross_targets_with(folder_of: Callable[[Target], str | None]) -> tuple[Target, ...]:
    host = folder_of(host_target())
    return tuple(t for t in cross_targets() if folder_of(t) is not None and folder_of(t) != host)


def fmi2_binaries(model: str, compile_for: Callable[[Target, Path], None], folder: Path,
                  languages: tuple[str, ...] = ("C", "C++"), cross_compile: bool = True) -> dict[str, bytes]:
    """binaries/ of an FMI 2.0 FMU (archive name -> bytes): this machine's, then every FMI 2.0 cross target's
    whose compilers are installed (for each other one it prints "skipped win64 of MODEL: <why>").
    `compile_for(target, path)` compiles the model's binary for `target` into `path`; `folder` holds the
    binaries meanwhile. `cross_compile` False: this machine's only (a build for the tests, e.g. sanitized)."""
    cross = fmi2_cross_targets() if cross_compile else ()
    return _binaries(model, compile_for, folder, languages, cross, lambda t: t.fmi2_folder)


def fmi3_binaries(model: str, compile_for: Callable[[Target, Path], None], folder: Path,
                  languages: tuple[str, ...] = ("C", "C++"), cross_compile: bool = True) -> dict[str, bytes]:
    """fmi2_binaries for an FMI 3.0 FMU: binaries/x86_64-linux, x86_64-windows, aarch64-linux."""
    cross = fmi3_cross_targets() if cross_compile else ()
    return _binaries(model, compile_for, folder, languages, cross, lambda t: t.fmi3_folder)


def _binaries(model: str, compile_for: Callable[[Target, Path], None], folder: Path, languages: tuple[str, ...],
              cross: tuple[Target, ...], folder_of: Callable[[Target], str]) -> dict[str, bytes]:
    files = {}
    for target in (host_target(), *cross):
        if target.cross:
            why = target.missing(languages)
            if why is not None:
                print(f"skipped {folder_of(target)} of {model}: {why}")
                continue
        out = folder / folder_of(target) / f"{model}{target.suffix}"
        out.parent.mkdir(parents=True, exist_ok=True)
        compile_for(target, out)
        files[f"binaries/{folder_of(target)}/{out.name}"] = out.read_bytes()
    return files


def binaries_folders(fmu: Path) -> list[str]:
    """The binaries/ folders an FMU archive carries (linux64, win64, ...), for build.py's report."""
    with zipfile.ZipFile(fmu) as z:
        return sorted({n.split("/")[1] for n in z.namelist() if n.startswith("binaries/") and n.count("/") >= 2})
