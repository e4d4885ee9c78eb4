"""How to build fmus/Controller8080.fmu: the slave script, the packages it needs, the bundled ROMs."""

from pathlib import Path

from controller_fmu.firmware_build import bundle
from controller_fmu.variables import CONTROLLER_VARIABLES
from fmu_common.fmu_build import FmuSpec

HERE = Path(__file__).resolve().parent

CONTROLLER_SPEC = FmuSpec(
    model_name="Controller8080",
    script=HERE / "controller8080_fmu.py",
    packages=(HERE, HERE.parent / "fmu_common"),
    variables=CONTROLLER_VARIABLES,
    requirements=("numpy>=1.26,<3", "z80==1.2.0"),
    extra_resources=bundle,
)
