"""Build every FMU of the project into fmus/ and validate each with fmpy.

    python build.py            # all FMUs into fmus/ (and the native controller into fmus/native/)
    python build.py --out DIR  # somewhere else
    python build.py --native-vehicle my-boat.toml   # also compile my-boat into the native plant

Fails (exit 1) with fmpy's validation messages if any FMU has a problem; a failed build leaves no
half-written FMU behind. Once both the plant and the controller are built it also writes the closed loop
as system descriptions another master can load: OspSystemStructure.xml (libcosim) and
SubmarineAutopilot.ssp (SSP 1.0 with both FMUs inside), sample period 0.5 s. It ends with the SHA-256 of
every file it wrote: the build is reproducible (fixed zip dates, modes and order; gain tables read from
checked-in data, no LAPACK), so the same commit gives the same bytes on every build.

Then it compiles the controller and the plant as native FMUs, fmus/native/Controller8080.fmu
(controller_fmu/build/native.py) and fmus/native/SubmarinePlant.fmu (plant_fmu/build/native_fmu.py): a machine
without a C/C++ compiler (or, for the controller, offline without the cached z80 sources) skips them and says
why; the pythonfmu FMUs are built all the same. The native plant's equations are compiled in, so it knows the
bundled vehicles and those given with --native-vehicle FILE.toml (repeatable; selected by the `vehicle`
parameter as the file's name without .toml); a vehicle file path given at run time is refused. With both
native FMUs built it writes the same system descriptions of the native pair beside them, in fmus/native/:
FMUs any FMI 2.0 host loads, with no Python.

Last it compiles the master's coupling loop in C (orchestrator/native/coupling.c) into build/coupling/, or says
why not (the master then steps in Python).
"""

from __future__ import annotations

import argparse
import hashlib
import signal
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT))

from fmu_common import thesis  # noqa: E402
from fmu_common.errors import ProjectError  # noqa: E402
from fmu_common.build.fmu_build import build_fmu, project_version  # noqa: E402
from plant_fmu.build.fmu_spec import PLANT_SPEC  # noqa: E402
from controller_fmu.build.fmu_spec import CONTROLLER_SPEC  # noqa: E402


def specs():
    """Every FMU the project builds, in build order."""
    return [PLANT_SPEC, CONTROLLER_SPEC]


def write_system_descriptions(plant: Path, controller: Path, out: Path) -> list[Path]:
    """The default closed loop for other masters (orchestrator.system_description)."""
    from orchestrator.system_description import ssp_archive, write_osp
    return [write_osp(plant, controller, thesis.SAMPLE_PERIOD, out),
            ssp_archive(plant, controller, thesis.SAMPLE_PERIOD, out / "SubmarineAutopilot.ssp")]


def build_native_controller(pythonfmu_fmu: Path, out: Path, version: str) -> Path | None:
    """fmus/native/Controller8080.fmu, or None (with the reason printed) where it cannot be compiled."""
    from controller_fmu.build.native import build_native
    from fmu_common.build.native import NativeSkipped
    from fmu_common.build.platforms import binaries_folders
    start = time.perf_counter()
    try:
        path = build_native(out, pythonfmu_fmu, version)
    except NativeSkipped as exc:
        print(f"skipped {out / 'native' / 'Controller8080.fmu'}: {exc}")
        return None
    print(f"built {path} ({path.stat().st_size / 1024:.0f} KiB, version {version}, "
          f"{time.perf_counter() - start:.1f} s, {' + '.join(binaries_folders(path))}): fmpy validate: no problems; "
          f"interface = {pythonfmu_fmu.name}'s")
    return path


def build_native_plant(pythonfmu_fmu: Path, out: Path, version: str, vehicles: tuple[Path, ...]) -> Path | None:
    """fmus/native/SubmarinePlant.fmu, or None (with the reason printed) where it cannot be compiled."""
    from fmu_common.build.native import NativeSkipped
    from fmu_common.build.platforms import binaries_folders
    from plant_fmu.build.native_fmu import build_native
    start = time.perf_counter()
    try:
        path = build_native(out, pythonfmu_fmu, version, vehicles)
    except NativeSkipped as exc:
        print(f"skipped {out / 'native' / 'SubmarinePlant.fmu'}: {exc}")
        return None
    extra = f", with {', '.join(p.stem for p in vehicles)}" if vehicles else ""
    print(f"built {path} ({path.stat().st_size / 1024:.0f} KiB, version {version}{extra}, "
          f"{time.perf_counter() - start:.1f} s, {' + '.join(binaries_folders(path))}): fmpy validate: no problems; "
          f"interface = {pythonfmu_fmu.name}'s")
    return path


def build_fmi3(out: Path, version: str, vehicles: tuple[Path, ...]) -> list[Path]:
    """fmus/fmi3/Controller8080.fmu and SubmarinePlant.fmu (FMI 3.0), each skipped with the reason printed;
    the ones built."""
    from controller_fmu.build.native import build_native_fmi3 as controller
    from fmu_common.build.native import NativeSkipped
    from fmu_common.build.platforms import binaries_folders
    from plant_fmu.build.native_fmu import build_native_fmi3 as plant
    built = []
    for name, build in (("Controller8080", lambda: controller(out, version)),
                        ("SubmarinePlant", lambda: plant(out, version, vehicles))):
        try:
            built.append(build())
            print(f"built {built[-1]} (FMI 3.0, version {version}, {' + '.join(binaries_folders(built[-1]))}): "
                  "fmpy validate: no problems")
        except NativeSkipped as exc:
            print(f"skipped {out / 'fmi3' / (name + '.fmu')}: {exc}")
    return built


def build_coupling_loop() -> None:
    """The master's C coupling loop (orchestrator/coupling.py), into build/coupling/; where it cannot be
    compiled the master runs its Python loop: the reason printed."""
    from orchestrator import coupling
    try:
        print(f"built {coupling.build()} (the master's C coupling loop)")
    except ProjectError as exc:
        print(f"skipped the master's C coupling loop ({coupling.SOURCE.name}): {exc}; the Python loop runs")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "fmus", help="output folder (default: fmus/)")
    parser.add_argument("--native-vehicle", action="append", default=[], type=Path, metavar="FILE.toml",
                        help="also compile this vehicle file into fmus/native/SubmarinePlant.fmu (repeatable; "
                             "selected by the file's name without .toml)")
    args = parser.parse_args(argv)
    version = project_version()
    try:
        built = {}
        for spec in specs():
            start = time.perf_counter()
            path = build_fmu(spec, args.out, version)
            built[spec.model_name] = path
            print(f"built {path} ({path.stat().st_size / 1024:.0f} KiB, version {version}, "
                  f"{time.perf_counter() - start:.1f} s): fmpy validate: no problems")
        outputs = list(built.values())
        if {"SubmarinePlant", "Controller8080"} <= set(built):
            for path in write_system_descriptions(built["SubmarinePlant"], built["Controller8080"], args.out):
                print(f"wrote {path}")
                outputs.append(path)
        if "Controller8080" in built:
            outputs.append(build_native_controller(built["Controller8080"], args.out, version))
        if "SubmarinePlant" in built:
            outputs.append(build_native_plant(built["SubmarinePlant"], args.out, version,
                                              tuple(args.native_vehicle)))
        native_plant, native_controller = (args.out / "native" / f"{m}.fmu" for m in ("SubmarinePlant", "Controller8080"))
        if native_plant in outputs and native_controller in outputs:
            for path in write_system_descriptions(native_plant, native_controller, args.out / "native"):
                print(f"wrote {path}")
                outputs.append(path)
        outputs += build_fmi3(args.out, version, tuple(args.native_vehicle))
        build_coupling_loop()
    except ProjectError as exc:
        print(f"build.py: error: {exc}", file=sys.stderr)
        return 1
    # in sha256sum's format: `sha256sum -c` checks another build of the same commit against these lines
    print("SHA-256 (the same commit builds the same bytes):")
    for path in outputs:
        if path is not None:
            print(f"{hashlib.sha256(path.read_bytes()).hexdigest()}  {path}")
    return 0


if __name__ == "__main__":
    # SIGTERM as SystemExit, so the finally blocks remove the temporary files (no FMU code runs here)
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
    sys.exit(main())
