"""Build fmus/native/Controller8080.fmu: the same controller as a compiled FMI 2.0 binary (no Python inside).

What goes in, all taken at build time, none of it copied into this repository:

- the shared C glue (fmu_common/native/) and the controller (controller_fmu/native/controller.cpp);
- z80.h, the header-only core the z80 Python package is built from, out of that package's source
  distribution of the pinned version (`pip download --no-deps --no-binary :all: z80==1.2.0`, checked against
  its SHA-256, unpacked into a cache folder: $XDG_CACHE_HOME or ~/.cache, /submarine-autopilot/z80-1.2.0);
- the FMI 2.0 headers fmpy ships (fmpy/c-code/fmi2*.h; Modelica Association, 2-Clause BSD License);
- controller_model.h, generated here from the Python tables (variables, channel scales, ports, budgets);
- the bundled ROMs (controller_fmu/build/roms.py), the same bytes the pythonfmu FMU loads.

The FMU carries all sources under sources/ (listed in <SourceFiles>) so a user elsewhere can compile them;
the binary for this machine (binaries/linux64) is compiled with the system C and C++ compilers, and one
for each other platform whose cross compilers are installed (binaries/win64: fmu_common/build/platforms.py). The model
description is written from the variable table and checked against the pythonfmu FMU's.
A machine without a compiler (or offline, without the cached sdist) skips this FMU: NativeSkipped says why.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

from controller_fmu import channels as ch
from controller_fmu import cpu
from controller_fmu.i8080 import EMULATOR_EXTRA_T_STATE
from controller_fmu.variables import CONTROLLER_VARIABLES
from fmu_common.build.fmu_build import BuildError, project_version
from fmu_common.build.model_description import base_model_description, fixed_guid, patch_model_description
from fmu_common.build.native import (FMI2_GLUE_COMPILED, FMI2_GLUE_SOURCES, FMI_HEADERS, NATIVE_CO_SIMULATION,
                                     SANITIZER_FLAGS, NativeSkipped, c_double, c_string, c_variable,
                                     check_against, fmi_headers, run_compiler, sanitizers_missing, write_fmu)
from fmu_common.build import fmi3
from fmu_common.build.platforms import Target, fmi2_binaries, fmi3_binaries, host_target
from fmu_common.files import atomic_write
from fmu_common.variables import by_name

ROOT = Path(__file__).resolve().parents[2]
MODEL = "Controller8080"
GLUE_SOURCES = FMI2_GLUE_SOURCES
MODEL_SOURCES = ("controller.cpp",)
COMPILED = (*FMI2_GLUE_COMPILED, "controller.cpp")   # <SourceFiles>, in build order
Z80_VERSION = "1.2.0"
Z80_SDIST_SHA256 = "55631c306d731564a74bd4df00c51abec0d5d72a3afc3c039c7126d7c8cb924c"

# Plain ISO C / C++; no fast-math and no FMA contraction: the A/D scaling must round as Python's floats do.
CFLAGS = ("-O2", "-fPIC", "-fvisibility=hidden", "-ffp-contract=off", "-Wall", "-Wextra")
CXXFLAGS = CFLAGS + ("-std=c++17",)
# libstdc++ linked in: the .so then loads in any process, a plain C host included.
LDFLAGS = ("-shared", "-static-libstdc++", "-static-libgcc")


# --- inputs ------------------------------------------------------------------------------------------

def compilers(platform: Target | None = None) -> tuple[str, str]:
    """(C compiler, C++ compiler) for `platform` (default this machine: $CC / $CXX, else gcc/g++, ...)."""
    platform = platform or host_target()
    return platform.c_compiler(), platform.cxx_compiler()


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "submarine-autopilot" / f"z80-{Z80_VERSION}"


def z80_sources() -> Path:
    """The cache folder holding z80.h and LICENSE of z80 Z80_VERSION, downloaded once."""
    folder = cache_dir()
    if (folder / "z80.h").is_file() and (folder / "LICENSE").is_file():
        return folder
    with tempfile.TemporaryDirectory(prefix="z80-sdist-") as tmp:
        try:
            done = subprocess.run([sys.executable, "-m", "pip", "download", "--no-deps", "--no-binary", ":all:",
                                   "--disable-pip-version-check", "-q", "-d", tmp, f"z80=={Z80_VERSION}"],
                                  capture_output=True, text=True, timeout=300)
        except (OSError, subprocess.SubprocessError) as exc:
            raise NativeSkipped(f"cannot run pip to fetch the z80 {Z80_VERSION} sources: {exc}") from None
        sdist = Path(tmp) / f"z80-{Z80_VERSION}.tar.gz"
        if done.returncode != 0 or not sdist.is_file():
            last = (done.stderr.strip().splitlines() or ["no message"])[-1]
            raise NativeSkipped(f"pip download z80=={Z80_VERSION} (source distribution) failed: {last}")
        digest = hashlib.sha256(sdist.read_bytes()).hexdigest()
        if digest != Z80_SDIST_SHA256:
            raise BuildError(f"z80-{Z80_VERSION}.tar.gz has SHA-256 {digest}, expected {Z80_SDIST_SHA256}")
        # only the two files needed, by name: nothing else of the archive is unpacked
        with tarfile.open(sdist) as tar:
            files = {name: tar.extractfile(f"z80-{Z80_VERSION}/{name}").read() for name in ("z80.h", "LICENSE")}
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in files.items():
        atomic_write(folder / name, data)
    return folder


# --- generated header ----------------------------------------------------------------------------------

def model_header(guid: str) -> str:
    """controller_model.h: the variable table and every number the C++ controller shares with Python."""
    from controller_fmu import gain_computer as gcm
    from controller_fmu.build import gain_computer_rom as gcr
    table = CONTROLLER_VARIABLES
    vr = {v.name: i for i, v in enumerate(table)}
    analog = [c for c in ch.INPUTS if c.name not in ("iw1", "iw2")]
    ports = [c.port for c in ch.INPUTS]
    if ports != list(range(ports[0], ports[0] + 2 * len(ports), 2)) or [c.name for c in ch.INPUTS[-2:]] != [
            "iw1", "iw2"]:
        raise BuildError("channels.INPUTS must be consecutive even ports ending with iw1, iw2")
    if ch.STERN.lsb != ch.BOW.lsb:
        raise BuildError("the C controller assumes one D/A scale for both planes")
    if ch.TRIM_PUMP.lsb != ch.BALLAST_PUMP.lsb or not (ch.HEADING.wraps and ch.ORDERED_HEADING.wraps) or \
            ch.HEADING.lsb != ch.ORDERED_HEADING.lsb:
        raise BuildError("the C controller assumes one pump D/A scale and one wrapping heading scale")
    all_flags = sum(f.value for f in ch.ClampFlag)
    lines = [
        "/* Generated by controller_fmu/build/native.py from controller_fmu/variables.py, channels.py, cpu.py",
        "   and i8080.py - do not edit. */",
        "#ifndef CONTROLLER_MODEL_H", "#define CONTROLLER_MODEL_H", "",
        f"#define CTL_MODEL_IDENTIFIER {c_string(MODEL)}",
        f"#define CTL_GUID {c_string(guid)}",
        f"#define CTL_N_VARIABLES {len(table)}",
        "",
        "/* value reference = row */",
        *(f"#define CTL_VR_{v.name.upper()} {i}" for i, v in enumerate(table)),
        "",
        "static const glue_variable CTL_VARIABLES[CTL_N_VARIABLES] = {",
        *(c_variable(v) for v in table),
        "};",
        "",
        "/* A/D: the analogue inputs in port order, then the two selectors (channels.INPUTS) */",
        f"#define CTL_N_ANALOG {len(analog)}",
        f"#define CTL_N_ADC {len(ch.INPUTS)}",
        f"#define CTL_FIRST_ADC_PORT 0x{ports[0]:02X}",
        f"static const int CTL_ADC_VR[CTL_N_ANALOG] = {{{', '.join(str(vr[c.name]) for c in analog)}}};",
        f"static const double CTL_ADC_LSB[CTL_N_ANALOG] = {{{', '.join(c_double(c.lsb) for c in analog)}}};",
        f"#define CTL_ZERO_WORD 0x{ch.ZERO_WORD:04X}",
        f"#define CTL_SWITCH_PORT 0x{ch.SWITCH_PORT:02X}",
        f"#define CTL_SWITCH_LIMITER 0x{ch.SWITCH_LIMITER:02X}",
        f"#define CTL_STERN_PORT 0x{ch.STERN.port:02X}",
        f"#define CTL_BOW_PORT 0x{ch.BOW.port:02X}",
        f"#define CTL_DAC_LSB {c_double(ch.STERN.lsb)}",
        f"#define CTL_FLAGS_PORT 0x{ch.FLAGS_PORT:02X}",
        f"#define CTL_ALL_FLAGS 0x{all_flags:04X}",
        f"#define CTL_IU_PORT 0x{ch.IU_PORT:02X}",
        "/* heading words (binary angles, wrapping), the other switch bits, the rudder and pump D/A words */",
        f"#define CTL_HEADING_PORT 0x{ch.HEADING.port:02X}",
        f"#define CTL_ORDERED_HEADING_PORT 0x{ch.ORDERED_HEADING.port:02X}",
        f"#define CTL_HEADING_LSB {c_double(ch.HEADING.lsb)}",
        f"#define CTL_SWITCH_HEADING 0x{ch.SWITCH_HEADING:02X}",
        f"#define CTL_SWITCH_TRIM 0x{ch.SWITCH_TRIM:02X}",
        f"#define CTL_RUDDER_PORT 0x{ch.RUDDER.port:02X}",
        f"#define CTL_TRIM_PUMP_PORT 0x{ch.TRIM_PUMP.port:02X}",
        f"#define CTL_BALLAST_PUMP_PORT 0x{ch.BALLAST_PUMP.port:02X}",
        f"#define CTL_RUDDER_LSB {c_double(ch.RUDDER.lsb)}",
        f"#define CTL_PUMP_LSB {c_double(ch.TRIM_PUMP.lsb)}",
        f"#define CTL_RAM_RATE_SCALE 0x{ch.RAM_RATE_SCALE:04X}",
        f"#define CTL_DERIVATIVE_DIVISOR {c_double(ch.DERIVATIVE_DIVISOR)}",
        f"#define CTL_PASS_BUDGET {ch.PASS_BUDGET}u",
        f"#define CTL_INIT_BUDGET {ch.INIT_BUDGET}u",
        "#define CTL_FP24_BIAS 64",
        "#define CTL_FP24_MAX_EXP 127",
        f"#define CTL_ROM_MAX {0x8000}u",
        "",
        "/* the machine (cpu.py) */",
        f"#define CTL_STACK_TOP 0x{cpu.STACK_TOP:04X}",
        f"#define CTL_HLT 0x{cpu.HLT:02X}",
        f"#define CTL_RST_T_STATES {cpu.RST_T_STATES}",
        f"#define CTL_SAMPLING_RST {cpu.SAMPLING_RST}",
        "/* opcodes the z80 1.2.0 core charges one T-state over the data sheet (i8080.py) */",
        "static const unsigned CTL_EXTRA_T_STATE_OPCODES[] = {"
        + ", ".join(f"0x{op:02X}" for op in sorted(EMULATOR_EXTRA_T_STATE)) + "};",
        "",
        "/* bundled ROMs: resources/controller_<variant>.bin */",
        "static const char *const CTL_GAIN_VARIANTS[] = {"
        + ", ".join(c_string(g.value) for g in ch.GainVariant) + "};",
        "#define CTL_GAIN_VARIANT_LIST " + c_string(", ".join(repr(g.value) for g in ch.GainVariant)),
        "/* rate estimators: ROM file suffix (channels.rom_name) */",
        "static const char *const CTL_RATE_ESTIMATORS[] = {"
        + ", ".join(c_string(e.value) for e in ch.RateEstimator) + "};",
        "static const char *const CTL_RATE_ESTIMATOR_SUFFIXES[] = {"
        + ", ".join(c_string(ch.rom_name(ch.GainVariant.THESIS, e)[len("controller_thesis"):-len(".bin")])
                    for e in ch.RateEstimator) + "};",
        "#define CTL_N_RATE_ESTIMATORS " + str(len(ch.RateEstimator)),
        "#define CTL_RATE_ESTIMATOR_LIST " + c_string(", ".join(repr(e.value) for e in ch.RateEstimator)),
        f"#define CTL_N_GAIN_VARIANTS {len(ch.GainVariant)}",
        "",
        "/* gain_source = \"computed\": the gain computer (gain_computer.py, build/gain_computer_rom.py) */",
        f"#define CTL_GC_WINDOW 0x{gcm.WINDOW:04X}",
        f"#define CTL_GC_WINDOW_SIZE {gcm.WINDOW_SIZE}",
        f"#define CTL_GC_BANK_SIZE {gcm.WINDOW_BANKS[1] - gcm.WINDOW_BANKS[0]}",
        f"#define CTL_GC_SEQ_OFFSET {gcm.WINDOW_SEQ - gcm.WINDOW}",
        f"#define CTL_GC_SOLUTION_BUDGET {gcm.SOLUTION_BUDGET}u",
        f"#define CTL_GC_BUNDLE_DIR {c_string(gcm.BUNDLE_DIR)}",
        "static const int CTL_GC_INPUT_INDEX[] = {" + ", ".join(str(k) for k in gcm.INPUT_INDEX) + "};",
        "/* PC after the HLT that follows a post, per gain variant (CTL_GAIN_VARIANTS order) */",
        "static const unsigned CTL_GC_POSTED_PC[] = {"
        + ", ".join(f"0x{gcr.rom(g.value)[1]['POSTED'] + 2:04X}" for g in ch.GainVariant) + "};",
        "",
        "#endif",
    ]
    return "\n".join(lines) + "\n"


# --- model description ------------------------------------------------------------------------------



def model_description(version: str) -> str:
    from controller_fmu.controller8080_fmu import Controller8080  # its description and default experiment
    exp = Controller8080.default_experiment
    base = base_model_description(
        MODEL, CONTROLLER_VARIABLES, description=Controller8080.description, author=Controller8080.author,
        generation_tool=f"submarine-autopilot native build (z80 {Z80_VERSION} i8080 core)",
        co_simulation=NATIVE_CO_SIMULATION, default_experiment=(exp.start_time, exp.stop_time, exp.step_size),
        source_files=COMPILED)
    text = patch_model_description(base, CONTROLLER_VARIABLES, version)
    # not the pythonfmu FMU's GUID: same interface, different binary
    return text.replace(fixed_guid(MODEL, version), native_guid(version))


def native_guid(version: str) -> str:
    return fixed_guid(f"{MODEL}-native", version)


# --- build ---------------------------------------------------------------------------------------------

def stage_sources(folder: Path, guid: str) -> dict[str, bytes]:
    """sources/ of the FMU (archive name -> bytes), also written into `folder` for the compiler."""
    files = {}
    for name in GLUE_SOURCES:
        files[name] = (ROOT / "fmu_common" / "native" / name).read_bytes()
    for name in MODEL_SOURCES:
        files[name] = (ROOT / "controller_fmu" / "native" / name).read_bytes()
    headers = fmi_headers()
    for name in FMI_HEADERS:
        files[name] = (headers / name).read_bytes()
    files["z80.h"] = (z80_sources() / "z80.h").read_bytes()
    files["controller_model.h"] = model_header(guid).encode()
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in files.items():
        (folder / name).write_bytes(data)
    return {f"sources/{name}": data for name, data in files.items()}


def compile_binary(sources: Path, target: Path, extra_flags: tuple[str, ...] = (),
                   platform: Target | None = None, compiled: tuple[str, ...] = COMPILED) -> None:
    """Compile the controller's shared library `target` for `platform` (default: this machine) from the files
    `compiled` of `sources` (FMI3_COMPILED: the FMI 3.0 build); `extra_flags` go to every step
    (SANITIZER_FLAGS for the tests' sanitizer build)."""
    platform = platform or host_target()
    cc, cxx = compilers(platform)
    objects = []
    for name in compiled:
        obj = target.parent / (name + ".o")
        compiler, flags = (cxx, CXXFLAGS) if name.endswith(".cpp") else (cc, CFLAGS)
        run_compiler(MODEL, [*compiler.split(), *platform.compile_flags(flags), *extra_flags, "-I", str(sources), "-c", str(sources / name), "-o", str(obj)], sources)
        objects.append(str(obj))
    run_compiler(MODEL, [*cxx.split(), *platform.link_flags(LDFLAGS), *extra_flags, "-o", str(target), *objects, "-lm"], sources)


def _extra_files() -> dict[str, bytes]:
    """The pythonfmu FMU's resources (ROMs, gain tables, listing) and documentation, plus the licences."""
    from controller_fmu.build.fmu_spec import _files
    files = {name: data for name, data in _files().items()}
    files["documentation/licenses/z80-LICENSE.txt"] = (z80_sources() / "LICENSE").read_bytes()
    files["documentation/licenses/README.md"] = (
        b"sources/z80.h: z80 " + Z80_VERSION.encode() + b" by Ivan Kosarev, MIT License (z80-LICENSE.txt).\n"
        b"sources/fmi2*.h: FMI 2.0 headers, Modelica Association Project FMI, 2-Clause BSD License (in each "
        b"header), as shipped with fmpy.\n")
    return files


def build_native(out_dir: Path, pythonfmu_fmu: Path | None = None, version: str | None = None,
                 sanitize: bool = False) -> Path:
    """Build out_dir/native/Controller8080.fmu; NativeSkipped if this machine cannot, BuildError if it fails.

    `pythonfmu_fmu` (the pythonfmu Controller8080.fmu just built) is the reference the model description
    is checked against. `sanitize`: a binary with SANITIZER_FLAGS, for the tests (NativeSkipped if the
    compilers lack the sanitizers)."""
    cc, cxx = compilers()  # fail fast, before downloading anything
    extra_flags = ()
    if sanitize:
        missing = sanitizers_missing(cc) or sanitizers_missing(cxx)
        if missing:
            raise NativeSkipped(f"no sanitizer build: {missing}")
        extra_flags = SANITIZER_FLAGS
    version = version or project_version()
    final = Path(out_dir) / "native" / f"{MODEL}.fmu"
    xml = model_description(version)
    if pythonfmu_fmu is not None:
        check_against(MODEL, xml, Path(pythonfmu_fmu))
    with tempfile.TemporaryDirectory(prefix=f"build-native-{MODEL}-") as tmp:
        tmp = Path(tmp)
        files = {"modelDescription.xml": xml.encode()}
        files.update(stage_sources(tmp / "sources", native_guid(version)))
        files.update(fmi2_binaries(
            MODEL, lambda platform, binary: compile_binary(tmp / "sources", binary, extra_flags, platform),
            tmp / "bin", cross_compile=not sanitize))
        files.update(_extra_files())
        write_fmu(MODEL, files, final)
    return final


# --- FMI 3.0 build (fmus/fmi3/Controller8080.fmu): the same controller on the FMI 3.0 glue -------------

FMI3_MODEL_SOURCES = (*MODEL_SOURCES, "controller_gains.cpp")
FMI3_COMPILED = (*fmi3.GLUE_COMPILED, *FMI3_MODEL_SOURCES)


def fmi3_token(version: str) -> str:
    return fmi3.instantiation_token(native_guid(version), version)


def gain_table_array() -> fmi3.Fmi3Array:
    """The FMI 3.0 build's gain_table: FF as the firmware multiplies the measured signals by, start the
    thesis's table (what the bundled 'thesis' ROM holds, rounded)."""
    from controller_fmu.build.roms import table_for
    ff = table_for(ch.GainVariant.THESIS).measured_gains()
    return fmi3.Fmi3Array(
        "gain_table", "the gain table FF(IU, IW1, IW2, I, J) the firmware uses (row-major, "
        f"{' x '.join(str(n) for n in ff.shape)}; rows I: depth error rad/ft, depth rate rad/(ft/s), pitch error "
        "rad/rad, pitch rate rad/(rad/s); J: stern, bow plane); start: the thesis's table. Set before "
        "initialisation, it is rounded to fp24 into the bundled ROM's table (an entry that does not fit is "
        "refused); not set, the ROM keeps its own table ('gains')",
        tuple(ff.shape), tuple(float(x) for x in ff.reshape(-1)), "controller_load_gains")


def gains_header(resources: dict[str, bytes]) -> str:
    """controller_gains.h: where each bundled ROM holds its gain table and how roms.rom_gains scales it."""
    from controller_fmu.build.roms import STATE_LSB, table_blob, table_for
    shape = table_for(ch.GainVariant.THESIS).ff.shape
    addresses = []
    for estimator in ch.RateEstimator:
        # the table is where roms.table_blob put it, in every variant of this estimator's ROM
        found = {resources[f"resources/{ch.rom_name(v, estimator)}"].find(table_blob(table_for(v)))
                 for v in ch.GainVariant}
        if len(found) != 1 or -1 in found:
            raise BuildError(f"the {estimator.value} ROMs do not hold their gain tables at one address: {found}")
        addresses.append(found.pop())
    return "\n".join([
        "/* Generated by controller_fmu/build/native.py from controller_fmu/build/roms.py - do not edit. */",
        "#ifndef CONTROLLER_GAINS_H", "#define CONTROLLER_GAINS_H",
        f"#define GAINS_N_IU {shape[0]}", f"#define GAINS_N_W1 {shape[1]}", f"#define GAINS_N_W2 {shape[2]}",
        "#define GAINS_BYTES (3 * 8 * GAINS_N_IU * GAINS_N_W1 * GAINS_N_W2)",
        f"static const double GAINS_STATE_LSB[4] = {{{', '.join(c_double(x) for x in STATE_LSB)}}};",
        f"#define GAINS_DIVISOR {c_double(ch.WEIGHT_LSB * ch.DAC_LSB)}",
        "/* per rate estimator (CTL_RATE_ESTIMATORS): the address of GAINS in its ROMs */",
        f"static const unsigned GAINS_ADDRESS[CTL_N_RATE_ESTIMATORS] = {{{', '.join(f'0x{a:04X}u' for a in addresses)}}};",
        "#endif", ""])


def fmi3_model_description(version: str) -> str:
    from controller_fmu.controller8080_fmu import Controller8080  # its description and default experiment
    exp = Controller8080.default_experiment
    return fmi3.model_description(
        MODEL, CONTROLLER_VARIABLES, token=fmi3_token(version), version=version,
        description=Controller8080.description, author=Controller8080.author,
        generation_tool=f"submarine-autopilot native FMI 3.0 build (z80 {Z80_VERSION} i8080 core)",
        default_experiment=(exp.start_time, exp.stop_time, exp.step_size),
        # the firmware samples once per step: its default period is the one step it takes
        fixed_internal_step=by_name(CONTROLLER_VARIABLES)["sample_period"].start, arrays=(gain_table_array(),))


def build_native_fmi3(out_dir: Path, version: str | None = None) -> Path:
    """Build out_dir/fmi3/Controller8080.fmu (FMI 3.0 Co-Simulation) for this machine and every platform
    whose cross compilers are installed (platforms.fmi3_binaries); NativeSkipped if this machine cannot,
    BuildError if it fails."""
    compilers()
    version = version or project_version()
    final = Path(out_dir) / "fmi3" / f"{MODEL}.fmu"
    extra = _extra_files()
    with tempfile.TemporaryDirectory(prefix=f"build-fmi3-{MODEL}-") as tmp:
        sources = Path(tmp) / "sources"
        sources.mkdir()
        files = fmi3.glue_files()
        files.update({name: (ROOT / "controller_fmu" / "native" / name).read_bytes() for name in FMI3_MODEL_SOURCES})
        files["z80.h"] = (z80_sources() / "z80.h").read_bytes()
        files["controller_model.h"] = model_header(fmi3_token(version)).encode()
        files["controller_gains.h"] = gains_header(extra).encode()
        files["fmi3_types.c"] = fmi3.types_source(CONTROLLER_VARIABLES, (gain_table_array(),)).encode()
        files["buildDescription.xml"] = fmi3.build_description(
            MODEL, {"C99": fmi3.GLUE_COMPILED, "C++17": FMI3_MODEL_SOURCES}).encode()
        for name, data in files.items():
            (sources / name).write_bytes(data)
        archive = {"modelDescription.xml": fmi3_model_description(version).encode()}
        archive.update({f"sources/{name}": data for name, data in files.items()})
        archive.update(fmi3_binaries(
            MODEL, lambda platform, binary: compile_binary(sources, binary, platform=platform,
                                                           compiled=FMI3_COMPILED), Path(tmp) / "bin"))
        archive.update(extra)
        archive["documentation/licenses/README.md"] += fmi3.LICENSE_NOTE
        write_fmu(MODEL, archive, final)
    return final
