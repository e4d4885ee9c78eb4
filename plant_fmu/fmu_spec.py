"""How to build fmus/SubmarinePlant.fmu."""

from pathlib import Path

from fmu_common.fmu_build import FmuSpec
from plant_fmu.variables import PLANT_VARIABLES

HERE = Path(__file__).resolve().parent

PLANT_SPEC = FmuSpec(
    model_name="SubmarinePlant",
    script=HERE / "submarine_plant_fmu.py",
    packages=(HERE, HERE.parent / "fmu_common"),
    variables=PLANT_VARIABLES,
    requirements=("numpy>=1.26,<3",),
)
