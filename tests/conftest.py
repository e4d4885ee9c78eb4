"""Shared fixtures: the real FMUs, built once per test session by the project's own build code."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    """A folder with every FMU built by build.py's specs (fresh, not the user's fmus/)."""
    import build
    from fmu_common.build.fmu_build import build_fmu

    out = tmp_path_factory.mktemp("fmus")
    for spec in build.specs():
        build_fmu(spec, out)
    return out


@pytest.fixture(scope="session")
def native_fmu(fmu_dir) -> Path:
    """fmu_dir/native/Controller8080.fmu, compiled by build.py's native build (skips without a compiler)."""
    from controller_fmu.build.native import build_native
    from fmu_common.build.native import NativeSkipped
    try:
        return build_native(fmu_dir, fmu_dir / "Controller8080.fmu")
    except NativeSkipped as exc:
        pytest.skip(f"native FMU not buildable here: {exc}")


@pytest.fixture(scope="session")
def native_plant_fmu(fmu_dir) -> Path:
    """fmu_dir/native/SubmarinePlant.fmu, compiled by build.py's native plant build (skips without a compiler)."""
    from fmu_common.build.native import NativeSkipped
    from plant_fmu.build.native_fmu import build_native
    try:
        return build_native(fmu_dir, fmu_dir / "SubmarinePlant.fmu")
    except NativeSkipped as exc:
        pytest.skip(f"native plant FMU not buildable here: {exc}")


@pytest.fixture(scope="session")
def plant_fmu(fmu_dir) -> Path:
    return fmu_dir / "SubmarinePlant.fmu"


FMU_TEST_DIR = ROOT / "tests" / "fmus"
# What a test FMU that reads a gain table runs: the table format (numpy only) and what it imports.
GAIN_TABLE_RUNTIME = ("fmu_common/__init__.py", "fmu_common/errors.py", "fmu_common/files.py",
                      "fmu_common/slave_base.py", "fmu_common/thesis.py", "fmu_common/units.py",
                      "fmu_common/variables.py", "controller_fmu/__init__.py",
                      "controller_fmu/gain_table.py")


@pytest.fixture(scope="session")
def float_lqr_fmu(tmp_path_factory) -> Path:
    """A float64 LQR controller FMU with its own variable names (thesis gains, hypothetical-sub)."""
    sys.path.insert(0, str(FMU_TEST_DIR))
    import float_lqr_controller
    from controller_fmu.design.tabulate import gain_table
    from controller_fmu.gain_table import Variant
    from fmu_common.build.fmu_build import FmuSpec, build_fmu
    from plant_fmu.vehicle import load_vehicle

    table = gain_table(load_vehicle(), Variant.THESIS, integrate=False)
    # gain_table.py (numpy only): the FMU reads the table without the plant package
    spec = FmuSpec("FloatLqrController", FMU_TEST_DIR / "float_lqr_controller.py", GAIN_TABLE_RUNTIME,
                   float_lqr_controller.FLOAT_LQR_VARIABLES, ("numpy>=1.26,<3",),
                   lambda: {"resources/gains.json": table.to_json().encode()})
    return build_fmu(spec, tmp_path_factory.mktemp("float_lqr"))


@pytest.fixture(scope="session")
def float_lqr_map() -> Path:
    return FMU_TEST_DIR / "float_lqr_map.toml"


@pytest.fixture(scope="session")
def linear_plant_fmu(tmp_path_factory) -> Path:
    """The thesis's linear heave-pitch model as an FMU with the plant's variable names."""
    sys.path.insert(0, str(FMU_TEST_DIR))
    import linear_plant
    from fmu_common.build.fmu_build import FmuSpec, build_fmu

    from plant_fmu.build.fmu_spec import PLANT_SPEC

    runtime = sorted(set(PLANT_SPEC.runtime + GAIN_TABLE_RUNTIME) | {
        "controller_fmu/design/__init__.py", "controller_fmu/design/linear_model.py"})
    spec = FmuSpec("LinearPlant", FMU_TEST_DIR / "linear_plant.py", tuple(runtime),
                   linear_plant.LINEAR_PLANT_VARIABLES, ("numpy>=1.26,<3", "scipy>=1.11,<2"))
    return build_fmu(spec, tmp_path_factory.mktemp("linear_plant"))


def _build_test_fmu(tmp_path_factory, model_name: str, module: str, table_name: str, requirements,
                    runtime: tuple[str, ...], extra_files=lambda: {}) -> Path:
    """Build tests/fmus/<module>.py with the project's build code into a temporary folder."""
    sys.path.insert(0, str(FMU_TEST_DIR))
    import importlib
    from fmu_common.build.fmu_build import FmuSpec, build_fmu

    table = getattr(importlib.import_module(module), table_name)
    spec = FmuSpec(model_name, FMU_TEST_DIR / f"{module}.py", runtime, table, tuple(requirements), extra_files)
    return build_fmu(spec, tmp_path_factory.mktemp(module))


@pytest.fixture(scope="session")
def foreign_plant_fmu(tmp_path_factory) -> Path:
    """VendorSubmarine: our plant model with no variable name in common with our FMUs and no units."""
    from plant_fmu.build.fmu_spec import PLANT_SPEC

    return _build_test_fmu(tmp_path_factory, "VendorSubmarine", "vendor_submarine",
                           "VENDOR_SUBMARINE_VARIABLES", ("numpy>=1.26,<3",), PLANT_SPEC.runtime)


@pytest.fixture(scope="session")
def foreign_plant_map() -> Path:
    """The map that runs VendorSubmarine with our Controller8080."""
    return FMU_TEST_DIR / "vendor_submarine_map.toml"


@pytest.fixture(scope="session")
def foreign_controller_fmu(tmp_path_factory) -> Path:
    """VendorAutopilot: a float64 LQR (thesis gains) with no variable name in common with our FMUs."""
    from controller_fmu.design.tabulate import gain_table
    from controller_fmu.gain_table import Variant
    from plant_fmu.vehicle import load_vehicle

    table = gain_table(load_vehicle(), Variant.THESIS, integrate=False)
    return _build_test_fmu(tmp_path_factory, "VendorAutopilot", "vendor_autopilot",
                           "VENDOR_AUTOPILOT_VARIABLES", ("numpy>=1.26,<3",), GAIN_TABLE_RUNTIME,
                           lambda: {"resources/gains.json": table.to_json().encode()})


@pytest.fixture(scope="session")
def foreign_controller_map() -> Path:
    """The map that runs our SubmarinePlant with VendorAutopilot."""
    return FMU_TEST_DIR / "vendor_autopilot_map.toml"
