"""What both native FMU builds share (controller_fmu/build/native.py, plant_fmu/build/native_fmu.py).

The FMI 2.0 headers (taken from fmpy at build time), the C literals of the glue's variable table, the
check that a native model description declares the pythonfmu FMU's interface, running the compiler, and
packing, validating and placing the archive.
"""

from __future__ import annotations

import subprocess
import tempfile
import zipfile
from pathlib import Path

from fmu_common.build.fmu_build import BuildError
from fmu_common.build.model_description import interface_differences
from fmu_common.build.zips import write_zip
from fmu_common.files import atomic_write
from fmu_common.variables import Causality, Kind, Var

FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
# The FMI 2.0 glue's sources in every native FMU (fmu_common/native/): fmi2_glue.h the model interface,
# glue_values.[ch] what the FMI 2.0 and 3.0 glues share, fmi2_uri.c glue_strdup and the resource URI.
FMI2_GLUE_SOURCES = ("fmi2_glue.h", "glue_values.h", "fmi2_glue.c", "glue_values.c", "fmi2_uri.c")
FMI2_GLUE_COMPILED = ("fmi2_glue.c", "glue_values.c", "fmi2_uri.c")    # in build order

# The <CoSimulation> capabilities of every native FMU (the shared glue gives them all).
NATIVE_CO_SIMULATION = {
    "needsExecutionTool": "false", "canHandleVariableCommunicationStepSize": "true",
    "canInterpolateInputs": "false", "canBeInstantiatedOnlyOncePerProcess": "false",
    "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
    "canNotUseMemoryManagementFunctions": "true",
}


class NativeSkipped(Exception):
    """A native FMU cannot be built on this machine (no compiler, no headers, no third-party sources)."""


def fmi_headers() -> Path:
    """The folder with fmpy's FMI 2.0 headers."""
    try:
        import fmpy
    except ImportError:
        raise NativeSkipped("fmpy is not installed: its FMI 2.0 headers (fmpy/c-code) are needed") from None
    folder = Path(fmpy.__file__).parent / "c-code"
    missing = [h for h in FMI_HEADERS if not (folder / h).is_file()]
    if missing:
        raise NativeSkipped(f"fmpy {fmpy.__version__} has no {', '.join(missing)} in {folder}")
    return folder


def c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def c_double(x: float) -> str:
    """An exact C literal (hexadecimal floating point): the C code sees Python's very bits."""
    return float(x).hex()


def c_variable(var: Var) -> str:
    """One row of the glue's variable table (fmi2_glue.h glue_variable)."""
    kind = {Kind.REAL: "GLUE_REAL", Kind.INTEGER: "GLUE_INTEGER", Kind.BOOLEAN: "GLUE_BOOLEAN",
            Kind.STRING: "GLUE_STRING"}[var.kind]
    causality = {Causality.PARAMETER: "GLUE_PARAMETER", Causality.INPUT: "GLUE_INPUT",
                 Causality.OUTPUT: "GLUE_OUTPUT"}[var.causality]
    real = c_double(var.start) if var.kind is Kind.REAL else "0.0"
    integer = int(var.start) if var.kind in (Kind.INTEGER, Kind.BOOLEAN) else 0
    string = c_string(var.start) if var.kind is Kind.STRING else "NULL"
    unit = c_string(var.unit) if var.unit else "NULL"
    low = c_double(var.minimum) if var.minimum is not None else "0.0"
    high = c_double(var.maximum) if var.maximum is not None else "0.0"
    return (f"    {{{c_string(var.name)}, {kind}, {causality}, {real}, {integer}, {string}, {unit}, "
            f"{int(var.minimum is not None)}, {int(var.maximum is not None)}, {low}, {high}, "
            f"{int(var.tunable)}}},")


def check_against(model: str, native_xml: str, pythonfmu_fmu: Path) -> None:
    """Fail unless the native description declares the pythonfmu FMU's interface exactly."""
    with zipfile.ZipFile(pythonfmu_fmu) as z:
        reference = z.read("modelDescription.xml").decode("utf-8")
    problems = interface_differences(reference, native_xml)
    if problems:
        raise BuildError(f"native {model}: model description differs from {pythonfmu_fmu.name}'s:\n  "
                         + "\n  ".join(problems))


def platform_folder() -> str:
    """The FMI 2.0 binaries/ folder of this machine (linux64, darwin64, win64, ...)."""
    from fmu_common.build.platforms import host_target  # it imports this module
    return host_target().fmi2_folder


# A build for the tests only (build_native(..., sanitize=True)): every invalid memory access, leak and undefined
# behaviour an FMI call sequence reaches is reported. Its binary needs the compiler's sanitizer runtimes, and the
# host must be built with them too (or preload libasan): never shipped.
SANITIZER_FLAGS = ("-fsanitize=address,undefined,float-cast-overflow", "-fno-omit-frame-pointer", "-g", "-O1")


def sanitizers_missing(compiler: str) -> str | None:
    """Why `compiler` cannot build and run a program with SANITIZER_FLAGS, or None if it can."""
    with tempfile.TemporaryDirectory(prefix="sanitizer-probe-") as tmp:
        source, exe = Path(tmp) / "probe.c", Path(tmp) / "probe"
        source.write_text("int main(void) { return 0; }\n")
        try:
            done = subprocess.run([*compiler.split(), *SANITIZER_FLAGS, str(source), "-o", str(exe)],
                                  capture_output=True, text=True, timeout=120)
            if done.returncode == 0:
                done = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
        except (OSError, subprocess.SubprocessError) as exc:
            return f"{compiler}: {exc}"
        if done.returncode != 0:
            return f"{compiler} {' '.join(SANITIZER_FLAGS)}: " + (done.stderr.strip().splitlines() or ["failed"])[-1]
    return None


def run_compiler(model: str, command: list[str], cwd: Path, warnings_fail: bool = False) -> None:
    """Run one compile or link step; BuildError with the compiler's output if it fails (or, with
    `warnings_fail`, if it warns)."""
    done = subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=600)
    if done.returncode != 0:
        raise BuildError(f"native {model}: {' '.join(command)} failed:\n{done.stderr.strip()}")
    if warnings_fail and done.stderr.strip():
        raise BuildError(f"native {model}: {' '.join(command)} warned:\n{done.stderr.strip()}")


def write_fmu(model: str, files: dict[str, bytes], final: Path) -> Path:
    """Zip `files` (archive path -> bytes) reproducibly, validate with fmpy, and move the archive to `final` only then."""
    from fmpy.validation import validate_fmu

    with tempfile.TemporaryDirectory(prefix=f"pack-native-{model}-") as tmp:
        fmu = Path(tmp) / f"{model}.fmu"
        write_zip(fmu, files)
        problems = validate_fmu(str(fmu))
        if problems:
            raise BuildError(f"native {model}: fmpy validate found problems:\n  " + "\n  ".join(problems))
        final.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(final, fmu.read_bytes())
    return final
