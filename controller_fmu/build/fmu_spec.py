"""How to build fmus/Controller8080.fmu: the slave script, one by one the files it runs, the bundled ROMs."""

from pathlib import Path

from controller_fmu.build.gain_computer_rom import bundle as gain_computer_bundle
from controller_fmu.build.roms import bundle
from controller_fmu.variables import CONTROLLER_VARIABLES
from fmu_common.build.fmu_build import FMU_COMMON_RUNTIME, FmuSpec

PACKAGE = Path(__file__).resolve().parents[1]


def _files() -> dict[str, bytes]:
    """ROM images (run; those of gain_source = "computed" in resources/gain_computer/), the gain tables,
    listing and symbol map they were built from (for the user), the firmware source and the readme
    (documentation)."""
    files = {f"resources/{name}": data for name, data in bundle().items()}
    files.update({f"resources/{name}": data for name, data in gain_computer_bundle().items()})
    files["documentation/README.md"] = (PACKAGE / "README.md").read_bytes()
    for source in sorted((PACKAGE / "firmware").glob("*.asm")):
        files[f"documentation/firmware/{source.name}"] = source.read_bytes()
    return files


CONTROLLER_SPEC = FmuSpec(
    model_name="Controller8080",
    script=PACKAGE / "controller8080_fmu.py",
    runtime=FMU_COMMON_RUNTIME + tuple(f"controller_fmu/{name}" for name in (
        "__init__.py", "channels.py", "cpu.py", "firmware_runner.py", "fp24.py", "gain_computer.py", "i8080.py",
        "variables.py")),
    variables=CONTROLLER_VARIABLES,
    requirements=("numpy>=1.26,<3", "z80==1.2.0"),
    extra_files=_files,
)
