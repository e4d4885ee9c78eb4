"""How to build fmus/SubmarinePlant.fmu: the slave script and, one by one, the files it runs."""

from pathlib import Path

from fmu_common.build.fmu_build import FMU_COMMON_RUNTIME, ROOT, FmuSpec
from plant_fmu.variables import PLANT_VARIABLES

PACKAGE = Path(__file__).resolve().parents[1]

PLANT_SPEC = FmuSpec(
    model_name="SubmarinePlant",
    script=PACKAGE / "submarine_plant_fmu.py",
    runtime=FMU_COMMON_RUNTIME + tuple(f"plant_fmu/{name}" for name in (
        "__init__.py", "actuators.py", "ballast.py", "dynamics.py", "equations.py", "hull.py", "integrator.py", "linear_solve.py",
        "terms.py", "variables.py", "vehicle.py", "seaway.py", "wave_forces.py", "splitmix.py", "sensors.py"))
    + tuple(sorted(str(p.relative_to(ROOT)) for p in (PACKAGE / "vehicles").glob("*.toml"))),
    variables=PLANT_VARIABLES,
    requirements=("numpy>=1.26,<3",),
    extra_files=lambda: {"documentation/README.md": (PACKAGE / "README.md").read_bytes()},
)
