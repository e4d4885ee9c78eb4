"""Each FMU archive carries what runs inside it and nothing else (plus documentation for its user).

The lists are written out here on purpose, not derived from the build specs: a module that starts being
shipped, or stops, must be a visible change to this file."""

from __future__ import annotations

import zipfile

PYTHONFMU_RUNTIME = ["resources/pythonfmu/" + n for n in (
    "__init__.py", "_version.py", "builder.py", "default_experiment.py", "enums.py", "fmi2slave.py", "logmsg.py",
    "osutil.py", "variables.py")]
FMU_COMMON = ["resources/fmu_common/" + n for n in ("__init__.py", "errors.py", "files.py", "slave_base.py", "thesis.py",
                                                    "units.py", "variables.py")]
PYTHONFMU_FILES = ["modelDescription.xml", "resources/requirements.txt", "resources/slavemodule.txt"]

PLANT = sorted(PYTHONFMU_RUNTIME + FMU_COMMON + PYTHONFMU_FILES + [
    "binaries/linux64/SubmarinePlant.so", "binaries/win64/SubmarinePlant.dll",
    "documentation/README.md",
    "resources/submarine_plant_fmu.py",
    *("resources/plant_fmu/" + n for n in ("__init__.py", "actuators.py", "ballast.py", "dynamics.py", "equations.py",
                                           "hull.py", "integrator.py", "linear_solve.py", "terms.py",
                                           "variables.py", "vehicle.py", "seaway.py", "wave_forces.py",
                                           "splitmix.py", "sensors.py")),
    "resources/plant_fmu/vehicles/healey-lienard-sdv.toml", "resources/plant_fmu/vehicles/hypothetical-sub.toml",
])

CONTROLLER = sorted(PYTHONFMU_RUNTIME + FMU_COMMON + PYTHONFMU_FILES + [
    "binaries/linux64/Controller8080.so", "binaries/win64/Controller8080.dll",
    "documentation/README.md", "documentation/firmware/controller.asm", "documentation/firmware/fp24.asm",
    "documentation/firmware/fp24_harness.asm", "documentation/firmware/heading.asm",
    "documentation/firmware/kalman.asm", "documentation/firmware/trim.asm",
    "resources/controller8080_fmu.py",
    *("resources/controller_fmu/" + n for n in ("__init__.py", "channels.py", "cpu.py", "firmware_runner.py",
                                                "fp24.py", "i8080.py", "variables.py")),
    "resources/controller_thesis.bin", "resources/controller_full.bin",                 # the ROMs it runs
    "resources/gains_thesis.json", "resources/gains_full.json",                         # what they hold
    "resources/controller.lst", "resources/controller.sym.json",                        # listing, symbols
    "resources/controller_thesis_kalman.bin", "resources/controller_full_kalman.bin",   # rate_estimator kalman
    "resources/controller_kalman.lst", "resources/controller_kalman.sym.json",
    # gain_source "computed": the gain computer's module, its ROMs and symbols, the control ROMs that read it
    "documentation/firmware/gain_computer.asm", "documentation/firmware/gain_window.asm",
    "resources/controller_fmu/gain_computer.py",
    *(f"resources/gain_computer/{n}_{v}.{e}" for v in ("thesis", "full")
      for n, e in (("controller_computed", "bin"), ("gain_computer", "bin"), ("gain_computer", "json"))),
    *(f"resources/gain_computer/controller_computed_{v}_kalman.bin" for v in ("thesis", "full")),
])


def _names(fmu) -> list[str]:
    with zipfile.ZipFile(fmu) as z:
        return sorted(z.namelist())


def test_the_plant_archive_holds_exactly_its_run_time_files(fmu_dir):
    assert _names(fmu_dir / "SubmarinePlant.fmu") == PLANT


def test_the_controller_archive_holds_exactly_its_run_time_files(fmu_dir):
    assert _names(fmu_dir / "Controller8080.fmu") == CONTROLLER


def test_the_controller_runs_without_design_code_scipy_or_the_plant(fmu_dir, tmp_path):
    """The slave imported from the unpacked archive alone, in a fresh interpreter, pulls in no design or
    build module, no scipy and nothing of plant_fmu."""
    import subprocess
    import sys

    with zipfile.ZipFile(fmu_dir / "Controller8080.fmu") as z:
        z.extractall(tmp_path)
    code = ("import sys; import controller8080_fmu; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('plant_fmu', 'scipy', 'matplotlib', 'fmpy') or m.startswith(('controller_fmu.design', "
            "'controller_fmu.build', 'fmu_common.build'))))")
    out = subprocess.run([sys.executable, "-I", "-c", f"import sys; sys.path.insert(0, 'resources'); {code}"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"
