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
    from fmu_common.fmu_build import build_fmu

    out = tmp_path_factory.mktemp("fmus")
    for spec in build.specs():
        build_fmu(spec, out)
    return out


@pytest.fixture(scope="session")
def plant_fmu(fmu_dir) -> Path:
    return fmu_dir / "SubmarinePlant.fmu"
